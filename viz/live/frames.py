"""The live lab's 3D view: the frames the page shows, posed, rendered and JPEG-encoded.

``LiveView`` holds the Scene (viz.scene, the videos' own) and poses it at the end of
each window of the session's log, the camera following in simulated time.
``FrameProcess`` runs a LiveView in a process of its own (spawned), so that a frame's
render (about 30 ms of CPU in software) uses the other core and never holds the web
server's GIL: the server sends the last few logged rows (``request``), the process
sends back the JPEG and the camera it was taken with (``Shot``: a click on the page is
met with the ground here, with the camera of the frame the page showed).
"""
from __future__ import annotations

import io
import math
import os
from pathlib import Path

import numpy as np

from gaitflow.viz.recording import Recording
from gaitflow.viz.scene import VIEWS, Scene, framing

JPEG_QUALITY = 70     # of the frames streamed to the page (about 20 kB at 720x480)
#: the rows of the log a frame needs (the pose at the last, the camera's lead from the last two)
FRAME_WINDOW_S = 0.02
#: the renderer's threads (Mesa llvmpipe): one; the second core runs the simulation and the browser
RENDER_THREADS = "1"
#: the frames the server draws, per pixel of the page's view (the <img> scales them up): a
#: software render costs about its pixels (45 ms at 720x480, 33 ms at 576x384 on this machine)
RENDER_SCALE = 0.8


def render_size(size) -> tuple[int, int]:
    """The size frames are drawn at for a view of ``size`` on the page (even numbers)."""
    return tuple(2 * round(RENDER_SCALE * n / 2) for n in size)


class LiveView:
    """The Scene of a live session posed at the end of a window of its log (a Recording
    of the last rows), the camera following smoothly; ``fresh()`` starts anew (a reset)."""

    def __init__(self, diagram: dict, size=(720, 480)):
        self.diagram = diagram
        self.size = size
        self.scene: Scene | None = None
        self._cam = None

    def fresh(self) -> None:
        """The next frame builds the scene anew (where the animal starts)."""
        if self.scene is not None:
            self.scene.close()
        self.scene, self._cam = None, None

    def recording(self, t: np.ndarray, signals: dict) -> Recording:
        return Recording(Path(str(self.diagram.get("name", "live"))), t, signals, {"metrics": {}}, self.diagram)

    def pose(self, rec: Recording) -> Scene:
        """The scene posed at the end of ``rec``, the camera following smoothly."""
        if self.scene is None:
            self.scene = self._new_scene(rec)
        sc = self.scene
        c, rpy, t = rec.get("body.c"), rec.get("body.rpy"), rec.t
        yaw = float(rpy[-1, 2])
        aim, size = framing(sc.track.geometry)   # the scene's aim and framing size: the creature's standing box
        target = c[-1] + np.array([0.0, 0.0, aim[2]])
        if len(t) > 1 and t[-1] > t[-2]:   # aim where the body will be in 0.3 s
            v = (c[-1] - c[-2]) / (t[-1] - t[-2])
            target = target + 0.3 * np.array([v[0], v[1], 0.0])
        dist = VIEWS["follow"][2] * size
        ball = rec.get("ball.position")
        if ball is not None:   # a pursuit: the stretch between dog and ball in view, as Scene frames it
            gap = ball[-1, :2] - c[-1, :2]
            d = float(np.hypot(*gap))
            seen = min(d, 9.0)
            target = target + np.array([*(0.45 * seen / max(d, 1e-9) * gap), 0.0])
            yaw = math.atan2(gap[1], gap[0]) if d > 1.0 else yaw
            dist += 1.1 * seen
        if self._cam is None:
            self._cam = [target, yaw, dist, float(t[-1])]
        # first-order follows in simulated time (whatever the frame rate): the target within
        # 0.1 s (keeps a trotting dog in the frame), the heading 0.6 s, the distance 1 s
        dt = max(float(t[-1]) - self._cam[3], 0.0)
        self._cam[3] = float(t[-1])
        a = 1.0 - math.exp(-dt / 0.1)
        self._cam[0] = (1 - a) * self._cam[0] + a * target
        turn = math.atan2(math.sin(yaw - self._cam[1]), math.cos(yaw - self._cam[1]))
        self._cam[1] += (1.0 - math.exp(-dt / 0.6)) * turn
        self._cam[2] += (1.0 - math.exp(-dt / 1.0)) * (dist - self._cam[2])
        sc.follow(rec, *self._cam[:3])
        sc.set_time(float(t[-1]))
        c = c[-1]
        if np.max(np.abs(c[:2] - self._centre)) > self._reach:   # near the edge of the ground drawn
            if self._uniform_ground:   # the same ground everywhere: moved along by whole checker squares
                shift = np.round(c[:2] - self._centre)
                sc.terrain_mesh.points = sc.terrain_mesh.points + np.array([shift[0], shift[1], 0.0])
                self._centre = self._centre + shift
                return sc
            old, self.scene = sc, self._new_scene(rec)   # (a click meanwhile still finds a scene)
            old.close()
            return self.pose(rec)
        return sc

    def image(self, rec: Recording, quality: int = JPEG_QUALITY) -> bytes:
        """The 3D view at the end of ``rec`` as a JPEG: the scene posed, rendered, read back."""
        from PIL import Image
        sc = self.pose(rec)
        sc.plotter.render()
        rgb = sc.plotter.screenshot(return_img=True)[:, :, :3]
        out = io.BytesIO()
        Image.fromarray(rgb).save(out, format="JPEG", quality=quality)
        return out.getvalue()

    def _new_scene(self, rec: Recording) -> Scene:
        """A scene whose ground covers 12 m around where the animal is now."""
        c = rec.get("body.c")[-1]
        self._centre, self._reach = c[:2].copy(), 8.0
        # flat with one friction: the ground drawn (its 1 m checker) can follow by whole metres
        q = np.random.default_rng(0).uniform(-100.0, 100.0, (2, 400))
        flat = bool(np.ptp(np.asarray(rec.terrain.height(*q), float)) == 0.0)
        self._uniform_ground = flat and bool(np.ptp(np.asarray(rec.friction.mu(*q), float) * np.ones(400)) == 0.0)
        box = np.array([[12.0, 12.0, 0.0], [-12.0, -12.0, 0.0]])
        signals = {k: np.repeat(v[-1:], 2, 0) for k, v in rec.signals.items()}
        signals["body.c"] = c + box
        if "ball.position" in signals:   # (at the dog: the ground is framed for the dog, not the gap)
            signals["ball.position"] = signals["body.c"]
        plan = Recording(rec.path, np.array([0.0, 1.0]), signals, rec.summary, rec.diagram)
        # (flat: a 1 m grid, a quarter of the cells of the 0.5 m one, draws the same picture)
        scene = Scene(plan, size=self.size, overlays=("forces", "support", "heading"),
                      terrain_step=1.0 if flat else None)
        # one translucent layer (the support polygon): plain blending draws it the same as
        # VTK's order-independent pass, without that pass's full-screen buffers (7 ms a frame)
        scene.plotter.renderer.SetUseOIT(False)
        return scene


def _render_loop(conn, diagram: dict, size, quality: int) -> None:
    """The frame process: requests in, (number, JPEG, Shot) out, the newest request
    first (older ones waiting are dropped); ends when the server's end of the pipe closes."""
    os.environ.setdefault("LP_NUM_THREADS", RENDER_THREADS)   # (read when the first frame loads Mesa)
    view = LiveView(diagram, size)
    while True:
        try:
            msg = conn.recv()
            fresh = msg is not None and msg[1]
            while msg is not None and conn.poll():      # only the newest is worth drawing
                msg = conn.recv()
                fresh = fresh or (msg is not None and msg[1])
        except (EOFError, OSError):
            return
        if msg is None:
            return
        number, _, t, signals = msg
        if fresh:
            view.fresh()
        try:
            jpeg = view.image(view.recording(t, signals), quality)
            shot = view.scene.shot()
        except Exception as exc:   # noqa: BLE001 - a frame lost, the page goes on
            print(f"gaitflow live: a frame failed: {exc}", flush=True)
            jpeg, shot = None, None
        try:
            conn.send((number, jpeg, shot))
        except (BrokenPipeError, OSError):
            return


class FrameProcess:
    """A LiveView in a spawned process: ``request`` a frame of a window of the log (one
    at a time: ``busy`` until it is back), ``receive`` it ((number, JPEG, Shot) or None)
    once ``fileno`` is readable."""

    def __init__(self, diagram: dict, size=(720, 480), quality: int = JPEG_QUALITY):
        import multiprocessing as mp
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_render_loop, args=(child, diagram, tuple(size), quality),
                                   name="gaitflow-live-frames", daemon=True)
        self.process.start()
        child.close()
        self.busy = False
        self._number = 0

    def fileno(self) -> int:
        return self._conn.fileno()

    def request(self, t: np.ndarray, signals: dict, fresh: bool = False) -> int:
        self._number += 1
        self._conn.send((self._number, fresh, t, signals))
        self.busy = True
        return self._number

    def receive(self, timeout: float | None = None):
        """The frame back: (number, JPEG bytes or None, Shot or None); waits at most
        ``timeout`` seconds (None: it is there, ``fileno`` said so)."""
        if timeout is not None and not self._conn.poll(timeout):
            raise RuntimeError(f"the frame process drew no frame in {timeout:g} s")
        out = self._conn.recv()
        self.busy = False
        return out

    def close(self) -> None:
        try:
            self._conn.send(None)
        except (BrokenPipeError, OSError):
            pass
        self._conn.close()
        self.process.join(5)
        if self.process.is_alive():
            self.process.terminate()

