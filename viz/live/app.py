"""The live lab: a stepping session (solvers/session.py) in a local web page (trame).

    gaitflow live dog_live [--host 127.0.0.1] [--port 8080]

The page shows the 3D animal with the camera following (the same viz.scene.Scene the
videos use, rendered off-screen in a thread of its own and streamed as JPEGs), in a
pursuit the ball put where the ground is clicked; the simulation paced to the
wall clock (speed 0.25x..4x), pause, single step and reset; the arrow keys or W/A/S/D
hold the user command's throttle and steer (gait.UserCommand: a held key ramps the
desired speed and turns the heading); the commanded and actual speed and heading;
sliders and choices for the diagram's ``live:`` knobs (nothing else can be changed from
the page); strip charts at 5 Hz (speed against command, leg forces, footfalls, the LP
residual); and a save button (and on exit) that writes the session as a run folder plus
inputs.jsonl, so ``gaitflow render`` draws it and ``gaitflow run --replay`` repeats it.
"""
from __future__ import annotations

import asyncio
import math
import time
from pathlib import Path

import numpy as np

from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.diagrams.model.loader import diagram_to_dict
from gaitflow.solvers.session import Session
from gaitflow.viz.live.charts import footfall, panel
from gaitflow.viz.recording import Recording
from gaitflow.viz.scene import VIEWS, Scene, framing

FPS = 24.0            # frames the page is sent at most, per second
SLICE_S = 0.01        # the simulation is advanced at least this often (s of wall time)
JPEG_QUALITY = 70     # of the frames streamed to the page (about 20 kB at 720x480)
CHART_HZ = 5.0        # strip chart updates per second
WINDOW_S = 6.0        # seconds the charts show
SPEEDS = (0.25, 0.5, 1.0, 2.0, 4.0)
#: key -> (external input key, value while held)
KEYS = {"ArrowUp": ("throttle", 1.0), "w": ("throttle", 1.0), "W": ("throttle", 1.0),
        "ArrowDown": ("throttle", -1.0), "s": ("throttle", -1.0), "S": ("throttle", -1.0),
        "ArrowLeft": ("steer", 1.0), "a": ("steer", 1.0), "A": ("steer", 1.0),
        "ArrowRight": ("steer", -1.0), "d": ("steer", -1.0), "D": ("steer", -1.0)}

KEY_SCRIPT = """
(function () {
  const keys = %s;
  const held = new Set();
  function send(e, down) {
    if (!(e.key in keys)) return;
    e.preventDefault();
    if (down && held.has(e.key)) return;   // the browser's auto-repeat
    if (down) held.add(e.key); else held.delete(e.key);
    window.trame.trigger("live_key", [e.key, down ? 1 : 0]);
  }
  window.addEventListener("keydown", (e) => send(e, true));
  window.addEventListener("keyup", (e) => send(e, false));
  // a click on the 3D view: the pixel, for the ball (the view's own mouse handling,
  // which would turn a camera that follows the animal anyway, does not get it)
  let down = null;
  function view(e) { return e.target.closest && e.target.closest("#view3d"); }
  for (const type of ["pointerdown", "mousedown", "pointerup", "mouseup", "wheel", "pointermove", "mousemove"]) {
    window.addEventListener(type, (e) => {
      const el = view(e);
      if (!el) return;
      e.stopPropagation();
      const r = el.getBoundingClientRect();
      if (type === "pointerdown") down = [e.clientX, e.clientY];
      if (type === "pointerup" && down && Math.hypot(e.clientX - down[0], e.clientY - down[1]) < 6) {
        window.trame.trigger("live_click", [e.clientX - r.left, e.clientY - r.top, r.width, r.height]);
        down = null;
      }
    }, true);
  }
})();
"""


class LiveLab:
    """The session, its 3D scene and what the page shows, independent of the web layer
    (the tests and benchmarks/live.py drive it directly too)."""

    def __init__(self, diagram, out_dir: str | Path, size=(720, 480)):
        self.diagram = diagram
        self._diagram_dict = diagram_to_dict(diagram)   # what a Recording carries (creature, ground)
        self.out_dir = Path(out_dir)
        self.size = size
        self.knobs = {k.path: k for k in diagram.live}
        self.speed = 1.0
        self.paused = False
        self.reset()
        blocks = self.session.system.blocks
        self.command = next((b.name for b in blocks if b.type_name == "gait.UserCommand"), None)
        self.ball = next((b.name for b in blocks if b.type_name == "world.Ball"), None)

    def reset(self) -> None:
        self.session = Session(self.diagram)
        self._wall = time.perf_counter()
        self._sim_at_wall = self.session.t
        self.lag_s = 0.0
        self.scene = getattr(self, "scene", None)
        self._fresh = True    # the next frame builds the scene anew (where the animal starts)

    # ---- driving ------------------------------------------------------------------
    def key(self, key: str, down: bool) -> None:
        """A key pressed or released: the user command's throttle or steer."""
        if self.command is None or key not in KEYS or self.session.status != "ok":
            return
        what, value = KEYS[key]
        self.session.set_input(f"{self.command}.{what}", value if down else 0.0)

    def click(self, x: float, y: float, width: float, height: float):
        """A click at (x, y) on the page's 3D view of ``width`` x ``height`` (CSS pixels):
        in a pursuit the ball is put on the ground seen there (Scene.ground_point with the
        camera of the frame shown); the point, or None (no ball, the sky, the run over)."""
        if self.ball is None or self.scene is None or self.session.status != "ok" or width <= 0 or height <= 0:
            return None
        w, h = self.scene.plotter.window_size
        point = self.scene.ground_point((x + 0.5) * w / width - 0.5, (y + 0.5) * h / height - 0.5)
        if point is not None:
            self.session.set_input(self.ball, [round(float(point[0]), 4), round(float(point[1]), 4)])
        return point

    def turn(self, path: str, value) -> str:
        """A knob turned on the page: only the live: section's; '' or the refusal."""
        knob = self.knobs.get(path)
        if knob is None:
            return f"{path} is not among this diagram's live: knobs"
        if knob.choices:
            if value not in knob.choices:
                return f"{path}: {value!r} is not one of {list(knob.choices)}"
        else:
            value = min(max(float(value), knob.low), knob.high)
        try:
            self.session.set(path, value)
        except GaitflowError as exc:
            return exc.format().removeprefix("error: ")
        return ""

    def set_speed(self, speed: float) -> None:
        self._sync()
        self.speed = min(max(float(speed), SPEEDS[0]), SPEEDS[-1])

    def pause(self, paused: bool) -> None:
        self._sync()
        self.paused = bool(paused)

    def single_step(self) -> None:
        self.session.step(self.session.h * max(1, self.diagram.settings.log_every))
        self._sync()

    def _sync(self) -> None:
        self._wall = time.perf_counter()
        self._sim_at_wall = self.session.t

    def tick(self, budget_s: float = 0.2) -> None:
        """Advance the session toward the wall clock times the speed (at most ``budget_s``
        of wall time; what could not be done is ``lag_s``). The frames take what is left."""
        if self.paused or self.session.status != "ok":
            self._sync()
            return
        target = self._sim_at_wall + (time.perf_counter() - self._wall) * self.speed
        start = time.perf_counter()
        s = self.session
        while s.t + 0.5 * s.h < target and time.perf_counter() - start < budget_s and s.status == "ok":
            s.advance_to(min(target, s.t + 0.01))
        self.lag_s = max(0.0, target - s.t)
        if self.lag_s > 0.25:   # cannot keep up: let the clock slip rather than pile up
            self._sync()

    # ---- what the page shows ----------------------------------------------------------
    def readout(self) -> dict:
        t, sig = self.session.window(0.05)
        out = {"t": round(self.session.t, 3), "status": self.session.status, "message": self.session.message,
               "lag": round(self.lag_s, 3), "speed_x": self.speed}
        if len(t):
            c_dot, rpy = sig.get("body.c_dot"), sig.get("body.rpy")
            if c_dot is not None:
                out["speed"] = round(float(np.hypot(*c_dot[-1, :2])), 3)
            if rpy is not None:
                out["heading"] = round(math.degrees(float(rpy[-1, 2])), 1)
            if self.command is not None:
                d = self.session.context.states[self.session.system.index[self.command]].d
                out["speed_cmd"] = round(float(d["speed_cmd"]), 3)
                out["heading_cmd"] = round(math.degrees(float(d["heading_cmd"])), 1)
        return out

    def charts(self) -> str:
        t, sig = self.session.window(WINDOW_S)
        parts = []
        cd = sig.get("body.c_dot")
        speed_cmd = sig.get(f"{self.command}.speed") if self.command else None
        if speed_cmd is None:
            v_d = next((sig[k] for k in ("command.v_d", "planner.v_d") if k in sig), None)
            speed_cmd = None if v_d is None else np.hypot(*v_d.T)
        lines = []
        if cd is not None:
            lines.append(("speed", np.hypot(cd[:, 0], cd[:, 1])))
        if speed_cmd is not None:
            lines.append(("command", speed_cmd))
        parts.append(panel("speed m/s", t, lines, lo=0.0))
        f = sig.get("contact.f_feet")
        if f is not None:
            names = list(self._leg_names())
            parts.append(panel("leg forces f_z N", t, [(names[k] if k < len(names) else str(k), f[:, k, 2])
                                                      for k in range(f.shape[1])], lo=0.0))
        parts.append(footfall(t, sig.get("gait.contact"), list(self._leg_names())))
        res = sig.get("lp.residual")
        if res is not None:
            parts.append(panel("LP residual", t, [("residual", np.asarray(res, float).reshape(len(t), -1).max(axis=1))]))
        return "".join(f"<div>{p}</div>" for p in parts)

    def _leg_names(self):
        gait = self.diagram.blocks.get("gait")
        creature = getattr(gait, "creature", None)
        return [leg.name for leg in creature.legs] if creature is not None else []

    # ---- the 3D view -------------------------------------------------------------------
    def recording(self, seconds: float = 1.0) -> Recording:
        t, sig = self.session.window(seconds)
        return Recording(Path(self.diagram.name), t, sig, {"metrics": {}}, self._diagram_dict)

    def frame_scene(self, rec: Recording | None = None) -> Scene:
        """The scene posed at the end of ``rec`` (default: the session now), the camera
        following smoothly."""
        rec = self.recording() if rec is None else rec
        if self._fresh:
            if self.scene is not None:
                self.scene.close()
            self.scene, self._cam, self._fresh = None, None, False
        if self.scene is None:
            self.scene = self._new_scene(rec)
        sc = self.scene
        c, rpy, t = rec.get("body.c"), rec.get("body.rpy"), rec.t
        yaw = float(rpy[-1, 2])
        g = sc.track.geometry
        aim, size = framing(g)   # the scene's aim and framing size: the creature's standing box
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
            return self.frame_scene(rec)
        return sc

    def image(self, rec: Recording | None = None, quality: int = JPEG_QUALITY) -> bytes:
        """The 3D view at the end of ``rec`` (default: now), as a JPEG: the scene posed
        (frame_scene), rendered, read back."""
        import io

        from PIL import Image
        sc = self.frame_scene(rec)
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
        self._uniform_ground = bool(np.ptp(np.asarray(rec.terrain.height(*q), float)) == 0.0 and
                                    np.ptp(np.asarray(rec.friction.mu(*q), float) * np.ones(400)) == 0.0)
        box = np.array([[12.0, 12.0, 0.0], [-12.0, -12.0, 0.0]])
        signals = {k: np.repeat(v[-1:], 2, 0) for k, v in rec.signals.items()}
        signals["body.c"] = c + box
        if "ball.position" in signals:   # (at the dog: the ground is framed for the dog, not the gap)
            signals["ball.position"] = signals["body.c"]
        plan = Recording(rec.path, np.array([0.0, 1.0]), signals, rec.summary, rec.diagram)
        return Scene(plan, size=self.size, overlays=("forces", "support", "heading"))

    # ---- saving ------------------------------------------------------------------------
    def save(self) -> Path:
        return self.session.save(self.out_dir)


class FrameThread:
    """The lab's frames rendered off the web server's event loop (VTK lets go of the GIL
    while it renders), so that keys, clicks and the simulation's slices never wait for a
    frame: the loop hands over the latest recording window (``request``), and takes the
    newest JPEG once it is ready (``take``). Only this thread touches the scene's plotter."""

    def __init__(self, lab: LiveLab):
        import threading
        self.lab = lab
        self._cv = threading.Condition()
        self._wanted: Recording | None = None
        self._ready: bytes | None = None
        self.busy = False
        threading.Thread(target=self._run, name="gaitflow-live-frames", daemon=True).start()

    def request(self, rec: Recording) -> None:
        with self._cv:
            self._wanted, self.busy = rec, True
            self._cv.notify()

    def take(self) -> bytes | None:
        with self._cv:
            out, self._ready = self._ready, None
            return out

    def _run(self) -> None:
        while True:
            with self._cv:
                while self._wanted is None:
                    self._cv.wait()
                rec, self._wanted = self._wanted, None
            try:
                jpeg = self.lab.image(rec)
            except Exception as exc:   # noqa: BLE001 - a frame lost, the page goes on
                print(f"gaitflow live: a frame failed: {exc}", flush=True)
                jpeg = None
            with self._cv:
                self._ready = jpeg if jpeg is not None else self._ready
                self.busy = self._wanted is not None


def _data_url(jpeg: bytes) -> str:
    import base64
    return "data:image/jpeg;base64," + base64.b64encode(jpeg).decode("ascii")


def serve(lab: LiveLab, host: str = "127.0.0.1", port: int = 0, announce=print) -> None:
    """The trame page for a LiveLab, served until interrupted; saves on exit."""
    import json

    from trame.app import get_server
    from trame.ui.vuetify3 import SinglePageLayout
    from trame.widgets import client, html
    from trame.widgets import vuetify3 as v3

    server = get_server("gaitflow-live", client_type="vue3")
    state, ctrl = server.state, server.controller
    state.trame__title = f"gaitflow live: {lab.diagram.name}"
    state.readout = lab.readout()
    state.charts = ""
    state.knob_error = ""
    state.saved = ""
    state.speed_x = 1.0
    state.paused = False
    state.frames = 0
    knobs = list(lab.knobs.values())
    for k, knob in enumerate(knobs):
        state[f"knob{k}"] = lab.session.value(knob.path)
    state.frame = ""

    @ctrl.trigger("live_step")
    def single_step():
        lab.pause(True)
        state.paused = True
        lab.single_step()

    @ctrl.trigger("live_reset")
    def reset():
        lab.reset()
        for k, knob in enumerate(knobs):
            state[f"knob{k}"] = lab.session.value(knob.path)

    @ctrl.trigger("live_save")
    def save():
        state.saved = f"saved {lab.save()}"

    with SinglePageLayout(server) as layout:
        layout.title.set_text(f"gaitflow live — {lab.diagram.name}")
        with layout.toolbar:
            v3.VSpacer()
            v3.VBtn("pause", click="paused = !paused", id="pause")
            v3.VBtn("step", click="trigger('live_step')", id="step")
            v3.VBtn("reset", click="trigger('live_reset')", id="reset")
            v3.VSelect(v_model=("speed_x", 1.0), items=("speeds", list(SPEEDS)), label="speed", density="compact",
                       hide_details=True, style="max-width: 110px", id="speed")
            v3.VBtn("save", click="trigger('live_save')", id="save")
        with layout.content:
            client.Script(KEY_SCRIPT % json.dumps({k: 1 for k in KEYS}))
            with v3.VContainer(fluid=True, classes="pa-1"):
                with v3.VRow(dense=True):
                    with v3.VCol(cols=7):
                        with html.Div(style=f"width: {lab.size[0]}px; height: {lab.size[1]}px; cursor: crosshair",
                                      id="view3d"):
                            # the frames: JPEGs the server renders off-screen (viz.scene.Scene), as data URLs
                            html.Img(src=("frame",), width=lab.size[0], height=lab.size[1], draggable="false",
                                     style="display: block; user-select: none")
                        html.Div("t = {{ readout.t }} s · speed {{ readout.speed }} m/s (command {{ readout.speed_cmd }})"
                                 " · heading {{ readout.heading }}° (command {{ readout.heading_cmd }}°)"
                                 " · lag {{ readout.lag }} s · {{ readout.status }} {{ readout.message }}",
                                 id="readout")
                        html.Div("arrow keys or W/A/S/D: speed up, slow down, turn left, turn right. "
                                 "{{ saved }}", id="saved")
                    with v3.VCol(cols=5):
                        html.Div(v_html=("charts",), id="charts")
                        html.Div("{{ knob_error }}", style="color: #b00", id="knob_error")
                        for k, knob in enumerate(knobs):
                            if knob.choices:
                                v3.VSelect(v_model=(f"knob{k}",), items=(f"choices{k}", list(knob.choices)),
                                           label=knob.path, density="compact", hide_details=True, id=f"knob{k}")
                            else:
                                v3.VSlider(v_model=(f"knob{k}",), min=knob.low, max=knob.high,
                                           step=(knob.high - knob.low) / 200, label=knob.path, density="compact",
                                           hide_details=True, thumb_label=True, id=f"knob{k}")

    for k, knob in enumerate(knobs):
        def changed(k=k, knob=knob, **_):
            value = state[f"knob{k}"]
            if value == lab.session.value(knob.path):
                return
            state.knob_error = lab.turn(knob.path, value)
            if not state.knob_error:   # what the simulation now runs with, and since when
                state.saved = f"{knob.path} = {lab.session.value(knob.path)} from t = {lab.session.t:.2f} s"
        state.change(f"knob{k}")(changed)

    @state.change("speed_x")
    def _speed(speed_x, **_):
        lab.set_speed(speed_x)

    @state.change("paused")
    def _pause(paused, **_):
        lab.pause(paused)

    @ctrl.trigger("live_key")
    def _key(key, down):
        lab.key(key, bool(down))

    @ctrl.trigger("live_click")
    def _click(x, y, width, height):
        point = lab.click(float(x), float(y), float(width), float(height))
        if point is not None:
            state.saved = f"ball put at ({point[0]:.2f}, {point[1]:.2f})"

    async def loop():
        next_chart = next_frame = 0.0
        shown = None
        frames = FrameThread(lab)
        while True:
            lab.tick()
            now = time.perf_counter()
            jpeg = frames.take()
            if jpeg is not None:
                state.frame = _data_url(jpeg)
                state.flush()
            # a frame asked for when one is due, the last is done and the scene changed
            scene_now = (id(lab.session), lab.session.n, len(lab.session.inputs))
            if now >= next_frame and not frames.busy and scene_now != shown:
                next_frame = max(next_frame + 1.0 / FPS, now)
                shown = scene_now
                frames.request(lab.recording())
                with state:
                    state.readout = lab.readout()
                    state.frames += 1
                    if now >= next_chart:
                        state.charts = lab.charts()
                        next_chart = now + 1.0 / CHART_HZ
            # the web socket's turn: keys, clicks and knobs are handled while this waits
            await asyncio.sleep(max(0.003, min(next_frame, now + SLICE_S) - time.perf_counter()))

    @ctrl.add("on_server_ready")
    def _ready(**_):
        asyncio.get_event_loop().create_task(loop())
        announce(f"gaitflow live: http://{host}:{server.port}/ (Ctrl-C to stop; the session is saved to {lab.out_dir})")

    try:
        server.start(host=host, port=port, open_browser=False, show_connection_info=False, timeout=0)
    finally:
        lab.save()
