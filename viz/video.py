"""Videos and filmstrips of a recorded run, rendered off-screen.

* ``write_video(run, "dog.mp4", fps=30, size=(640, 480))``: MP4 (H.264 through the ffmpeg
  that imageio-ffmpeg carries) or, for a ``.gif`` path, an animated GIF (Pillow). Frame k
  shows the run at t = start + k / fps, for every such t up to ``end``:
  ``frame_count = floor((end - start) * fps) + 1``. A progress bar (tqdm) on stderr.
* ``write_filmstrip(run, "strip.png")``: a row of snapshots over one stride, like the
  paper's Figure 5, each labelled with its time and the legs on the ground.

Every file is written to a temporary name in its folder, then renamed (a crash leaves no
half-written video). ``run`` is a run folder or a ``Recording``.
"""
from __future__ import annotations

import io
import math
import sys
from pathlib import Path

import numpy as np

from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.viz.recording import Recording, load_recording
from gaitflow.viz.scene import OVERLAYS, Scene


def _recording(run) -> Recording:
    return run if isinstance(run, Recording) else load_recording(run)


def even_size(size) -> tuple[int, int]:
    """(width, height) rounded up to even numbers (H.264 with yuv420p needs them)."""
    w, h = (int(v) for v in size)
    if w < 16 or h < 16:
        raise GaitflowError(f"video size {w}x{h} is too small (at least 16x16)")
    return w + (w % 2), h + (h % 2)


def parse_size(text: str) -> tuple[int, int]:
    """'640x480' -> (640, 480)."""
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise GaitflowError(f"size {text!r}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    return even_size((w, h))


def frame_times(rec: Recording, fps: float, start: float | None = None, end: float | None = None) -> np.ndarray:
    """t_k = start + k / fps for k = 0, 1, ... while t_k <= end (the run's span by default)."""
    if not fps > 0:
        raise GaitflowError(f"fps must be positive, got {fps}")
    t0 = float(rec.t[0]) if start is None else max(float(start), float(rec.t[0]))
    t1 = float(rec.t[-1]) if end is None else min(float(end), float(rec.t[-1]))
    if t1 < t0:
        raise GaitflowError(f"empty time window: start {t0:g} s is after end {t1:g} s")
    n = int(math.floor((t1 - t0) * fps + 1e-9)) + 1
    return t0 + np.arange(n) / fps


def _progress(total: int, desc: str, enabled: bool | None):
    from tqdm import tqdm
    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(total=total, desc=desc, unit="frame", disable=not enabled, leave=False)


def write_video(run, path: str | Path, fps: float = 30.0, size=(640, 480), start: float | None = None,
                end: float | None = None, overlays=OVERLAYS, view: str = "follow", antialias: bool = False,
                progress: bool | None = None, quality: float = 6.0) -> Path:
    """Render the run to ``path`` (.mp4 or .gif); returns the path."""
    rec = _recording(run)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    kind = path.suffix.lower()
    if kind not in (".mp4", ".gif"):
        raise GaitflowError(f"{path}: a video is .mp4 or .gif")
    size = even_size(size)
    times = frame_times(rec, fps, start, end)
    scene = Scene(rec, size=size, overlays=overlays, view=view, antialias=antialias)
    bar = _progress(len(times), path.name, progress)
    try:
        if kind == ".mp4":
            _write_mp4(scene, times, path, fps, size, bar, quality)
        else:
            _write_gif(scene, times, path, fps, bar)
    finally:
        bar.close()
        scene.close()
    return path


def _write_mp4(scene: Scene, times, path: Path, fps, size, bar, quality) -> None:
    import imageio_ffmpeg

    from gaitflow.solvers.files import atomic_path
    with atomic_path(path) as tmp:
        writer = imageio_ffmpeg.write_frames(str(tmp), size, fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                             macro_block_size=2, quality=quality, ffmpeg_log_level="error",
                                             output_params=["-preset", "veryfast", "-movflags", "+faststart"])
        writer.send(None)
        try:
            for t in times:
                writer.send(np.ascontiguousarray(scene.frame(float(t))))
                bar.update(1)
        finally:
            writer.close()


def _write_gif(scene: Scene, times, path: Path, fps, bar) -> None:
    from PIL import Image

    from gaitflow.solvers.files import atomic_write
    frames = []
    for t in times:
        img = Image.fromarray(scene.frame(float(t)))
        frames.append(img.quantize(colors=128, method=Image.Quantize.MEDIANCUT))
        bar.update(1)
    buf = io.BytesIO()
    frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:], duration=round(1000.0 / fps),
                   loop=0, optimize=False, disposal=1)
    atomic_write(path, lambda fh: fh.write(buf.getvalue()), binary=True)


# ---- filmstrip ------------------------------------------------------------------------------
def stride_window(rec: Recording, t0: float | None = None) -> tuple[float, float]:
    """(start, period) of one stride: from the first touch-down of the first leg at or after
    t0 (default: 40 % into the run, after the start-up), period 1 / gait.stride_frequency."""
    t = rec.t
    if t0 is None:
        t0 = float(t[0] + 0.4 * (t[-1] - t[0]))
    freq = rec.get("gait.stride_frequency")
    contact = rec.get("gait.contact")
    k0 = rec.index(t0)
    f = float(np.ravel(freq[k0])[0]) if freq is not None else 0.0
    period = 1.0 / f if f > 0 else 1.0
    start = float(t[k0])
    if contact is not None:
        c = contact[:, 0].astype(bool)
        down = np.nonzero(c[1:] & ~c[:-1])[0] + 1
        later = down[down >= k0]
        if len(later):
            start = float(t[later[0]])
    if start + period > t[-1]:          # too late in the run: go back one stride
        start = max(float(t[0]), float(t[-1]) - period)
    return start, period


def write_filmstrip(run, path: str | Path, n: int = 5, t0: float | None = None, size=(320, 260),
                    view: str = "side", overlays=("support", "forces"), antialias: bool = True) -> Path:
    """A PNG row of ``n`` snapshots evenly over one stride (see stride_window); returns the path."""
    from PIL import Image, ImageDraw, ImageFont

    from gaitflow.solvers.files import atomic_write
    rec = _recording(run)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if n < 1:
        raise GaitflowError(f"a filmstrip needs at least one snapshot, got {n}")
    start, period = stride_window(rec, t0)
    times = start + period * np.arange(n) / n
    w, h = even_size(size)
    scene = Scene(rec, size=(w, h), overlays=overlays, view=view, caption=False, antialias=antialias)
    try:
        shots = [scene.frame(float(t)) for t in times]
    finally:
        scene.close()
    label_h = 22
    sheet = Image.new("RGB", (n * w + (n - 1) * 4, h + label_h), "white")
    draw = ImageDraw.Draw(sheet)
    try:
        font = ImageFont.load_default(size=13)
    except TypeError:                      # an old Pillow without scalable default font
        font = ImageFont.load_default()
    contact = rec.get("gait.contact")
    names = rec.leg_names
    for i, (t, img) in enumerate(zip(times, shots)):
        x = i * (w + 4)
        sheet.paste(Image.fromarray(img), (x, label_h))
        label = f"({chr(ord('a') + i)})  t = {t:.2f} s"
        if contact is not None:
            down = [names[j] for j in np.nonzero(contact[rec.index(t)])[0]]
            label += "   down: " + (" ".join(down) if down else "none")
        draw.text((x + 4, 4), label, fill=(20, 20, 20), font=font)
    buf = io.BytesIO()
    sheet.save(buf, format="PNG", optimize=True)
    atomic_write(path, lambda fh: fh.write(buf.getvalue()), binary=True)
    return path
