"""Videos, filmstrips and plots of the shipped locomotion diagrams, off-screen (as in CI)."""
from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from gaitflow.viz.recording import load_recording
from gaitflow.viz.video import frame_times, stride_window, write_filmstrip, write_video

SIZE = (160, 120)
FPS = 10.0


def decode_mp4(path):
    import imageio_ffmpeg
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    frames = [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in reader]
    return meta, frames


@pytest.mark.parametrize("name", ["dog_trot", "dog_bump", "dog_pursuit", "hexapod_tripod"])
def test_video_filmstrip_and_plots(run_dirs, tmp_path, name):
    from gaitflow.viz.plots import plot_run
    rec = load_recording(run_dirs[name])
    mp4 = write_video(rec, tmp_path / "video.mp4", fps=FPS, size=SIZE, start=0.5, end=1.5, progress=False)
    meta, frames = decode_mp4(mp4)
    expected = len(frame_times(rec, FPS, 0.5, 1.5))
    assert expected == 11
    assert len(frames) == expected
    assert tuple(meta["size"]) == SIZE
    assert frames[0].shape == (SIZE[1], SIZE[0], 3)
    # the animal moves: first and last frames differ, and so do neighbours
    assert np.mean(np.abs(frames[0].astype(int) - frames[-1].astype(int))) > 1.0
    assert np.mean(np.abs(frames[4].astype(int) - frames[5].astype(int))) > 0.05
    # not a blank picture: the sky above, darker ground below
    assert frames[0].std() > 10

    n = 4
    strip = write_filmstrip(rec, tmp_path / "filmstrip.png", n=n, size=(120, 100))
    with Image.open(strip) as img:
        assert img.size == (n * 120 + (n - 1) * 4, 100 + 22)
        a = np.asarray(img.convert("RGB"), int)
    tiles = [a[22:, i * 124:i * 124 + 120] for i in range(n)]
    assert np.mean(np.abs(tiles[0] - tiles[2])) > 0.5     # snapshots over the stride differ

    written = plot_run(rec, tmp_path / "plots", formats=("png",))
    names = {p.stem for p in written}
    assert {"speed_heading", "posture", "leg_forces", "footfall", "lp_residual", "leg_states"} <= names
    assert ("pursuit" in names) == (name == "dog_pursuit")
    for p in written:
        with Image.open(p) as img:
            img.verify()


def test_gif(run_dirs, tmp_path):
    rec = load_recording(run_dirs["dog_trot"])
    gif = write_video(rec, tmp_path / "trot.gif", fps=FPS, size=(96, 72), end=0.6, progress=False)
    with Image.open(gif) as img:
        assert img.size == (96, 72)
        assert img.n_frames == len(frame_times(rec, FPS, None, 0.6)) == 7
        img.seek(0)
        first = np.asarray(img.convert("RGB"), int)
        img.seek(img.n_frames - 1)
        last = np.asarray(img.convert("RGB"), int)
    assert np.mean(np.abs(first - last)) > 0.5


def _median_rgb(img, u, v):
    i, j = int(round(v)), int(round(u))
    return np.median(img[i - 1:i + 2, j - 1:j + 2].reshape(-1, 3).astype(int), axis=0)


def test_ball_is_red_where_its_recorded_position_projects(run_dirs):
    from gaitflow.viz.scene import Scene
    rec = load_recording(run_dirs["dog_pursuit"])
    ball = rec.get("ball.position")
    with Scene(rec, size=(320, 240)) as scene:
        checked = 0
        for t in (0.5, 1.5, 2.4):
            img = scene.frame(t)
            u, v = scene.project(rec.at("ball.position", t))[0]
            assert 2 <= u < 318 and 2 <= v < 238, (t, u, v)
            r, g, b = _median_rgb(img, u, v)
            assert r > 120 and r > 2 * g and r > 2 * b, (t, (r, g, b))
            # and not red on the ground beside it (five radii to the side)
            beside = ball[rec.index(t)] + np.array([0.0, 5 * rec.ball_radius, -rec.ball_radius])
            u2, v2 = scene.project(beside)[0]
            r2, g2, b2 = _median_rgb(img, u2, v2)
            assert not (r2 > 120 and r2 > 2 * g2 and r2 > 2 * b2), (t, (r2, g2, b2))
            checked += 1
    assert checked == 3


def test_frame_times_and_stride_window(run_dirs):
    rec = load_recording(run_dirs["dog_trot"])
    t = frame_times(rec, 30.0)
    assert t[0] == rec.t[0] and t[-1] <= rec.t[-1] and len(t) == 61
    start, period = stride_window(rec)
    assert 0.3 < period < 0.6                          # a 2 m/s trot: about 2.2 strides a second
    assert rec.t[0] <= start and start + period <= rec.t[-1] + 1e-9
    k = rec.index(start)
    assert rec.get("gait.contact")[k, 0] and not rec.get("gait.contact")[k - 1, 0]   # LF just set down


def test_bad_requests_are_gaitflow_errors(run_dirs, tmp_path):
    from gaitflow.blocks.framework.errors import GaitflowError
    from gaitflow.viz.video import parse_size
    rec = load_recording(run_dirs["dog_trot"])
    with pytest.raises(GaitflowError):
        write_video(rec, tmp_path / "x.avi", progress=False)
    with pytest.raises(GaitflowError):
        frame_times(rec, 0.0)
    with pytest.raises(GaitflowError):
        parse_size("640by480")
    assert parse_size("161x121") == (162, 122)          # even, for H.264
    with pytest.raises(GaitflowError):
        load_recording(tmp_path / "nothing")
    assert not list(tmp_path.glob(".*tmp*"))          # no temporary file left behind
