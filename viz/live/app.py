"""The live lab: a stepping session (solvers/session.py) in a local web page (trame).

    gaitflow live dog_live [--host 127.0.0.1] [--port 8080]

The page shows the 3D animal with the camera following (the same viz.scene.Scene the
videos use, rendered off-screen in a process of its own, viz/live/frames.py, and pulled
by the page as JPEGs, one as soon as the last is shown), in a pursuit the ball put where
the ground is clicked; the simulation paced to the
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
from gaitflow.viz.live.frames import FRAME_WINDOW_S, JPEG_QUALITY, LiveView
from gaitflow.viz.recording import Recording
from gaitflow.viz.scene import Scene, Shot, ground_height

FPS = 24.0            # frames rendered at most, per second
SLICE_S = 0.005       # the simulation is advanced at least this often (s of wall time)
TICK_BUDGET_S = 0.02  # and for at most this much CPU at a time (the web socket's keys wait meanwhile)
FRAME_URL = "/gaitflow-frame"
CHART_HZ = 5.0        # strip chart updates per second
READOUT_HZ = 10.0     # updates of the numbers below the view per second
MIN_FPS = 2.0         # frames a second when the server is short of CPU (the simulation first)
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
        const img = el.querySelector("img");
        window.trame.trigger("live_click", [e.clientX - r.left, e.clientY - r.top, r.width, r.height,
                                            img ? +(img.dataset.frame || 0) : 0]);
        down = null;
      }
    }, true);
  }
  // the frames: the newest JPEG fetched as soon as the last one is shown (the server
  // answers when one newer than ours is ready)
  (async function frames() {
    let number = 0, url = null;
    const pause = (ms) => new Promise((done) => setTimeout(done, ms));
    for (;;) {
      const img = document.querySelector("#view3d img");
      if (!img) { await pause(50); continue; }
      try {
        const r = await fetch("%s?after=" + number, {cache: "no-store"});
        if (r.status !== 200) { await pause(r.status === 204 ? 0 : 200); continue; }
        const next = URL.createObjectURL(await r.blob());
        await new Promise((done) => { img.onload = img.onerror = done; img.src = next; });
        number = +r.headers.get("X-Frame");
        img.dataset.frame = number;
        if (url) URL.revokeObjectURL(url);
        url = next;
      } catch (err) { await pause(200); }
    }
  })();
})();
"""


class LiveLab:
    """The session and what the page shows, independent of the web layer (the tests and
    benchmarks/live.py drive it directly too). Its frames are a FrameProcess's in the
    server; ``frame_scene`` and ``image`` draw them here (a LiveView of its own)."""

    def __init__(self, diagram, out_dir: str | Path, size=(720, 480)):
        self.diagram = diagram
        self.diagram_dict = diagram_to_dict(diagram)   # what a Recording carries (creature, ground)
        self._ground = Recording(Path(diagram.name), np.zeros(0), {}, {}, self.diagram_dict)
        self.out_dir = Path(out_dir)
        self.size = size
        self.knobs = {k.path: k for k in diagram.live}
        self.speed = 1.0
        self.paused = False
        self.view: LiveView | None = None   # frames drawn here (frame_scene)
        self.shots: dict[int, Shot] = {}    # the cameras of the frames the frame process drew, by number
        self.reset()
        blocks = self.session.system.blocks
        self.command = next((b.name for b in blocks if b.type_name == "gait.UserCommand"), None)
        self.ball = next((b.name for b in blocks if b.type_name == "world.Ball"), None)

    def reset(self) -> None:
        self.session = Session(self.diagram)
        self._wall = time.perf_counter()
        self._sim_at_wall = self.session.t
        self.lag_s = 0.0
        self.fresh = True    # the next frame builds the scene anew (where the animal starts)
        if self.view is not None:
            self.view.fresh()

    # ---- driving ------------------------------------------------------------------
    def key(self, key: str, down: bool) -> None:
        """A key pressed or released: the user command's throttle or steer."""
        if self.command is None or key not in KEYS or self.session.status != "ok":
            return
        what, value = KEYS[key]
        self.session.set_input(f"{self.command}.{what}", value if down else 0.0)

    def click(self, x: float, y: float, width: float, height: float, frame: int | None = None):
        """A click at (x, y) on the page's 3D view of ``width`` x ``height`` (CSS pixels),
        on ``frame`` (its number; default the newest): in a pursuit the ball is put on the
        ground seen there (Shot.ground_point with the camera of that frame); the point, or
        None (no ball, no frame yet, the sky, the run over)."""
        shot = self.shot(frame)
        if self.ball is None or shot is None or self.session.status != "ok" or width <= 0 or height <= 0:
            return None
        w, h = shot.size
        point = shot.ground_point((x + 0.5) * w / width - 0.5, (y + 0.5) * h / height - 0.5,
                                  lambda gx, gy: ground_height(self._ground, gx, gy))
        if point is not None:
            self.session.set_input(self.ball, [round(float(point[0]), 4), round(float(point[1]), 4)])
        return point

    def shot(self, frame: int | None = None) -> Shot | None:
        """The camera of a frame: the scene drawn here as it is now, or the frame process's
        frame ``frame`` (or its newest)."""
        if self.scene is not None:
            return self.scene.shot()
        if frame in self.shots:
            return self.shots[frame]
        return self.shots[max(self.shots)] if self.shots else None

    def drawn(self, number: int, shot: Shot) -> None:
        """The frame process drew frame ``number`` with camera ``shot`` (the last 32 kept)."""
        if shot is None:
            return
        self.shots[number] = shot
        for old in [k for k in self.shots if k <= number - 32]:
            del self.shots[old]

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
        self.sync()
        self.speed = min(max(float(speed), SPEEDS[0]), SPEEDS[-1])

    def pause(self, paused: bool) -> None:
        self.sync()
        self.paused = bool(paused)

    def single_step(self) -> None:
        self.session.step(self.session.h * max(1, self.diagram.settings.log_every))
        self.sync()

    def sync(self) -> None:
        """The clock: the session's time now is the wall clock's now."""
        self._wall = time.perf_counter()
        self._sim_at_wall = self.session.t

    def tick(self, budget_s: float = TICK_BUDGET_S) -> None:
        """Advance the session toward the wall clock times the speed (at most ``budget_s``
        of this thread's CPU time: on a busy machine the wall clock also runs while the
        process waits for a core; what could not be done is ``lag_s``)."""
        if self.paused or self.session.status != "ok":
            self.sync()
            return
        target = self._sim_at_wall + (time.perf_counter() - self._wall) * self.speed
        start = time.thread_time()
        s = self.session
        while s.status == "ok" and time.thread_time() - start < budget_s:
            n = s.n
            s.advance_to(min(target, s.t + 0.01))
            if s.n == n:   # no whole step due yet (the target is within the next step)
                break
        self.lag_s = max(0.0, target - s.t)
        if self.lag_s > 0.25:   # cannot keep up: let the clock slip rather than pile up
            self.sync()

    # ---- what the page shows ----------------------------------------------------------
    def readout(self) -> dict:
        t, sig = self.session.window(0.01)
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

    # ---- the 3D view (drawn here: the tests; the server's are a FrameProcess's) -------------
    @property
    def scene(self) -> Scene | None:
        return None if self.view is None else self.view.scene

    def recording(self, seconds: float = FRAME_WINDOW_S) -> Recording:
        t, sig = self.session.window(seconds)
        return Recording(Path(self.diagram.name), t, sig, {"metrics": {}}, self.diagram_dict)

    def frame_scene(self, rec: Recording | None = None) -> Scene:
        """The scene posed at the end of ``rec`` (default: the session now), drawn here."""
        return self._view().pose(self.recording() if rec is None else rec)

    def image(self, rec: Recording | None = None, quality: int = JPEG_QUALITY) -> bytes:
        """The 3D view at the end of ``rec`` (default: now) as a JPEG, drawn here."""
        return self._view().image(self.recording() if rec is None else rec, quality)

    def _view(self) -> LiveView:
        if self.view is None:
            self.view = LiveView(self.diagram_dict, self.size)
        return self.view

    # ---- saving ------------------------------------------------------------------------
    def save(self) -> Path:
        return self.session.save(self.out_dir)


def frame_after(query) -> int | None:
    """The frame route's ``after`` (the number of the frame the page shows; 0 if absent),
    or None when it is not a whole number."""
    try:
        return int(query.get("after", "0"))
    except ValueError:   # not a number, or more digits than int() takes
        return None


def serve(lab: LiveLab, host: str = "127.0.0.1", port: int = 0, announce=print) -> None:
    """The trame page for a LiveLab, served until interrupted; saves on exit. The frames
    are a FrameProcess's, fetched by the page from FRAME_URL (not through trame's state:
    the web socket carries keys, clicks, knobs and the numbers)."""
    import json

    from aiohttp import web
    from trame.app import get_server
    from trame.ui.vuetify3 import SinglePageLayout
    from trame.widgets import client, html
    from trame.widgets import vuetify3 as v3

    from gaitflow.viz.live.frames import FrameProcess, render_size

    frames = FrameProcess(lab.diagram_dict, render_size(lab.size))   # (it starts while the page is built)
    frames.request(*lab.session.window(FRAME_WINDOW_S), fresh=True)
    lab.fresh = False
    server = get_server("gaitflow-live", client_type="vue3")
    state, ctrl = server.state, server.controller
    state.trame__title = f"gaitflow live: {lab.diagram.name}"
    state.readout = lab.readout()
    state.charts = ""
    state.knob_error = ""
    state.saved = ""
    state.speed_x = 1.0
    state.paused = False
    knobs = list(lab.knobs.values())
    for k, knob in enumerate(knobs):
        state[f"knob{k}"] = lab.session.value(knob.path)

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
            client.Script(KEY_SCRIPT % (json.dumps({k: 1 for k in KEYS}), FRAME_URL))
            with v3.VContainer(fluid=True, classes="pa-1"):
                with v3.VRow(dense=True):
                    with v3.VCol(cols=7):
                        with html.Div(style=f"width: {lab.size[0]}px; height: {lab.size[1]}px; cursor: crosshair",
                                      id="view3d"):
                            # the frames: JPEGs rendered off-screen (viz.scene.Scene), fetched by the script
                            html.Img(width=lab.size[0], height=lab.size[1], draggable="false",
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
    def _click(x, y, width, height, frame=0):
        point = lab.click(float(x), float(y), float(width), float(height), int(frame) or None)
        if point is not None:
            state.saved = f"ball put at ({point[0]:.2f}, {point[1]:.2f})"

    # the last frame drawn, for the page: the first, once the frame process is up (then the
    # address is announced and the clock starts: the page shows the animal from the start)
    number, jpeg, shot = frames.receive(timeout=300.0)
    lab.drawn(number, shot)
    newest = {"number": number, "jpeg": jpeg, "arrived": None}

    async def frame(request):
        """The newest frame, once it is newer than the page's ``after`` (204 after 5 s without)."""
        after = frame_after(request.query)
        if after is None:   # the query is the page's to send, and anyone's to forge: no traceback
            return web.Response(status=400, text="after: the number of the frame shown, a whole number")
        if newest["number"] <= after:
            try:
                await asyncio.wait_for(asyncio.shield(newest["arrived"].wait()), 5.0)
            except asyncio.TimeoutError:
                return web.Response(status=204)
        return web.Response(body=newest["jpeg"], content_type="image/jpeg",
                            headers={"X-Frame": str(newest["number"]), "Cache-Control": "no-store"})

    @ctrl.add("on_server_bind")
    def _bind(wslink_server):
        wslink_server.app.router.add_get(FRAME_URL, frame)

    def drawn():
        number, jpeg, shot = frames.receive()
        if jpeg is None:
            return
        lab.drawn(number, shot)
        newest.update(number=number, jpeg=jpeg)
        arrived, newest["arrived"] = newest["arrived"], asyncio.Event()
        arrived.set()

    async def loop():
        newest["arrived"] = asyncio.Event()
        asyncio.get_running_loop().add_reader(frames.fileno(), drawn)
        next_frame = next_readout = next_chart = 0.0
        shown = None
        interval = 1.0 / FPS   # between frames: longer while this loop wakes late or the simulation lags
        late, short = 0.0, False
        lab.sync()
        while True:
            lab.tick()
            now = time.perf_counter()
            short = short or late > 0.1 or lab.lag_s > 0.05   # since the last frame (a core taken away)
            # a frame asked for when one is due, the last is back and the scene changed
            scene_now = (id(lab.session), lab.session.n, len(lab.session.inputs))
            if now >= next_frame and not frames.busy and scene_now != shown:
                # the cores were short: the frames give way (down to MIN_FPS), then come back
                interval = min(2.0 * interval, 1.0 / MIN_FPS) if short else max(0.9 * interval, 1.0 / FPS)
                short = False
                next_frame = max(next_frame + interval, now)
                shown = scene_now
                fresh, lab.fresh = lab.fresh, False
                frames.request(*lab.session.window(FRAME_WINDOW_S), fresh=fresh)
            if now >= next_readout:
                next_readout = max(next_readout + 1.0 / READOUT_HZ, now)
                with state:
                    state.readout = lab.readout()
                    if now >= next_chart:
                        state.charts = lab.charts()
                        next_chart = max(next_chart + 1.0 / CHART_HZ, now)
            # the web socket's turn: keys, clicks and knobs are handled while this waits
            wake = max(time.perf_counter() + 0.001, min(next_frame, now + SLICE_S))
            await asyncio.sleep(wake - time.perf_counter())
            late = time.perf_counter() - wake

    @ctrl.add("on_server_ready")
    def _ready(**_):
        asyncio.get_event_loop().create_task(loop())
        announce(f"gaitflow live: http://{host}:{server.port}/ (Ctrl-C to stop; the session is saved to {lab.out_dir})")

    try:
        server.start(host=host, port=port, open_browser=False, show_connection_info=False, timeout=0)
    finally:
        frames.close()
        lab.save()
