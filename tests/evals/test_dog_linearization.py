"""The trotting dog's height loop, linearised (issue 13, lesson 6): through the sampled
controller, LP, contact and body it is the paper's ideal loop (eq. 3) sampled at the
controller's 5 ms period."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.solvers.linearize import linearize

U, W, T = 0.707, 3.14, 0.005


def sampled_ideal_loop_poles() -> np.ndarray:
    """The double-integral plant under a = w^2 (s_d - s) - 2 u w s_dot held over each 5 ms
    period: x[k+1] = (A - B K) x[k] with the plant's exact ZOH step; s = ln z / T."""
    A = np.array([[1.0, T], [0.0, 1.0]])
    B = np.array([[T * T / 2], [T]])
    K = np.array([[W * W, 2 * U * W]])
    z = np.linalg.eigvals(A - B @ K)
    return np.sort_complex(np.log(z.astype(complex)) / T)


@pytest.mark.slow
def test_the_trotting_dogs_height_loop_is_the_ideal_loop_sampled():
    lin = linearize(load_diagram("dog_trot"), ["height_cmd.y"], ["body.c[2]"], at=4.0)
    assert lin.dt == pytest.approx(T)
    top = lin.modes()[:2]              # the pair that carries the height's response
    s = np.sort_complex(np.array([m["s"] for m in top]))
    np.testing.assert_allclose(s, sampled_ideal_loop_poles(), atol=1e-6)
    design = complex(-U * W, W * math.sqrt(1 - U * U))
    assert abs(s[1] - design) / abs(design) < 0.01      # and within 1 % of the continuous design
    # every other mode is invisible in this channel
    assert all(m["weight"] < 1e-6 * top[0]["weight"] for m in lin.modes()[2:])
