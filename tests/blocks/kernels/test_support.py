"""Static stability: the c.o.g. inside the support polygon (kernels/support.py), the one
test that the gait figures and the video's marker share."""
import numpy as np

from gaitflow.blocks.kernels.support import EDGE_TOL, point_in_support, support_mask

SQUARE = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)


def test_point_in_support():
    assert point_in_support(np.array([0.5, 0.5]), SQUARE)
    assert point_in_support(np.array([0.5, 0.5]), SQUARE[::-1])     # either winding
    assert point_in_support(np.array([1.0, 0.5]), SQUARE)           # on an edge
    assert not point_in_support(np.array([1.01, 0.5]), SQUARE)
    assert not point_in_support(np.array([0.5, 0.5]), SQUARE[:2])   # two feet
    line = np.array([[0, 0], [1, 1], [2, 2]], float)                # collinear: no area
    assert not point_in_support(np.array([1.0, 1.0]), line)
    tri = np.array([[0, 0], [2, 0], [0, 2], [0.5, 0.5]], float)     # interior point ignored
    assert point_in_support(np.array([0.9, 0.9]), tri)
    assert not point_in_support(np.array([1.1, 1.1]), tri)


def test_the_edge_tolerance_is_a_distance():
    """Where the video's old marker and the figure disagreed: the marker tested the cross
    product (edge length x distance) against 1e-12, the figure the distance against 1e-9 m.
    A c.o.g. 5e-10 m outside a 1 m edge was red in the video and inside in the figure; one
    2e-9 m outside a 0.1 mm edge the other way round. The tolerance is now a distance at
    every scale, with the feet in any order."""
    for scale in (1e-4, 1.0, 100.0):
        feet = SQUARE * scale
        for out, inside in ((0.5 * EDGE_TOL, True), (2 * EDGE_TOL, False)):
            for p in ([scale + out, 0.5 * scale], [0.3 * scale, -out], [-out, 0.7 * scale]):
                assert point_in_support(np.array(p), feet) is inside, (scale, p)
                assert point_in_support(np.array(p), feet[[2, 0, 3, 1]]) is inside, (scale, p)


def test_support_mask_counts_only_the_feet_down():
    """Per sample, the hull of the feet that are down: a diagonal pair alone (a trot) is no
    polygon; three feet make a triangle, and the c.o.g. is inside it or not."""
    feet = np.repeat(SQUARE[None], 4, axis=0)
    down = np.array([[1, 1, 1, 1], [1, 0, 1, 0], [1, 1, 0, 1], [0, 1, 1, 1]], bool)
    point = np.array([[0.5, 0.5], [0.5, 0.5], [0.25, 0.25], [0.25, 0.25]])
    np.testing.assert_array_equal(support_mask(point, feet, down), [True, False, True, False])
    # a sample with a NaN c.o.g. is outside, not an error
    point[0] = np.nan
    assert not support_mask(point, feet, down)[0]
