"""The live lab's frames drawn in a process of their own (viz/live/frames.py): the JPEG and
the camera that come back are those of the same scene drawn here, and a click on a frame
the process drew puts the ball on the ground point seen at that pixel of that frame (the
point projected with the in-process camera, an independent path: Scene.project)."""
from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.viz.live.app import LiveLab
from gaitflow.viz.live.frames import FRAME_WINDOW_S, FrameProcess

SIZE = (480, 320)


@pytest.fixture(scope="module")
def frames():
    diagram = load_diagram("dog_live_pursuit")
    here = LiveLab(diagram, "unused", size=SIZE)          # draws its frames here
    there = LiveLab(diagram, "unused", size=SIZE)         # gets them from a FrameProcess
    process = FrameProcess(there.diagram_dict, SIZE)
    try:
        yield here, there, process
    finally:
        process.close()
        if here.scene is not None:
            here.scene.close()


def test_the_frame_process_draws_what_is_drawn_here_and_a_click_on_its_frame_finds_the_ground(frames):
    here, there, process = frames
    for t in (0.3, 0.6):        # the first frame builds the scene, the second follows
        for lab in (here, there):
            lab.session.advance_to(t)
        jpeg_here = here.image()
        number = process.request(*there.session.window(FRAME_WINDOW_S), fresh=t == 0.3)
        got, jpeg, shot = process.receive(timeout=300.0)
        assert got == number and jpeg[:2] == b"\xff\xd8" and shot.size == SIZE
        there.drawn(number, shot)
    np.testing.assert_allclose(shot.matrix, here.scene.shot().matrix, rtol=1e-9, atol=1e-9)
    a, b = (np.asarray(Image.open(io.BytesIO(j)).convert("RGB"), float) for j in (jpeg_here, jpeg))
    assert a.shape == (SIZE[1], SIZE[0], 3) and a.std() > 10
    assert np.abs(a - b).mean() < 1.0         # the same picture (both JPEGs, the same renderer)

    # a ground point ahead-left of the dog, projected with the camera drawn here
    c = there.session.window(0.01)[1]["body.c"][-1]
    target = np.array([c[0] + 2.0, c[1] + 0.6, 0.0])
    (u, v), = here.scene.project([target])
    assert 0 <= u < SIZE[0] and 0 <= v < SIZE[1], "the test point is not in view"
    point = there.click(u, v, *SIZE, frame=number)     # no scene here: the process's frame
    assert there.scene is None
    np.testing.assert_allclose(point, target, atol=2e-3)
    # the page shows the view at 1.5x: the same pixel in its CSS pixels
    big = there.click((u + 0.5) * 1.5 - 0.5, (v + 0.5) * 1.5 - 0.5, 1.5 * SIZE[0], 1.5 * SIZE[1], frame=number)
    np.testing.assert_allclose(big, point, atol=1e-6)
    assert there.session.inputs[-1]["input"] == "ball"
    assert there.session.inputs[-1]["value"] == pytest.approx(list(target[:2]), abs=2e-3)
