"""An interactive window on a recorded run: play/pause and a time slider (needs a display).

    gaitflow render runs/dog_trot --interactive
    Player(load_recording("runs/dog_trot")).show()

The button at the lower left plays and pauses; the slider scrubs through the run; the
space bar toggles play too. Without a display (no DISPLAY or WAYLAND_DISPLAY, or
PYVISTA_OFF_SCREEN=true) ``show`` refuses with a GaitflowError; the player can still be
built off-screen (``off_screen=True``), which the tests do.
"""
from __future__ import annotations

import os
import sys

from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.viz.recording import Recording
from gaitflow.viz.scene import OVERLAYS, Scene


def has_display() -> bool:
    if os.environ.get("PYVISTA_OFF_SCREEN", "").lower() == "true":
        return False
    if sys.platform in ("win32", "darwin"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class Player:
    """A Scene in a window with a play/pause button and a time slider."""

    def __init__(self, rec: Recording, size=(960, 720), fps: float = 30.0, overlays=OVERLAYS, view: str = "follow",
                 speed: float = 1.0, off_screen: bool | None = None):
        if off_screen is None:
            off_screen = not has_display()
        self.rec = rec
        self.fps = float(fps)
        self.speed = float(speed)
        self.scene = Scene(rec, size=size, overlays=overlays, view=view, off_screen=off_screen,
                           antialias=not off_screen)
        self.t0, self.t1 = float(rec.t[0]), float(rec.t[-1])
        self.time = self.t0
        self.playing = False
        p = self.scene.plotter
        self.slider = p.add_slider_widget(self._on_slider, rng=(self.t0, self.t1), value=self.t0, title="time [s]",
                                          pointa=(0.12, 0.07), pointb=(0.96, 0.07), style="modern",
                                          interaction_event="always", fmt="%.2f")
        self.button = p.add_checkbox_button_widget(self._on_button, value=False, position=(10, 10), size=36,
                                                   color_on="#2ca02c", color_off="#888888")
        self._timer = False
        self.scene.set_time(self.t0)

    # ---- callbacks ----------------------------------------------------------------------
    def _on_slider(self, value: float) -> None:
        self.seek(float(value))

    def _on_button(self, state: bool) -> None:
        self.playing = bool(state)

    def toggle(self) -> None:
        self.playing = not self.playing
        self.button.GetRepresentation().SetState(int(self.playing))

    def seek(self, t: float) -> None:
        self.time = min(max(float(t), self.t0), self.t1)
        self.scene.set_time(self.time)
        self.scene.plotter.render()

    def step(self, *_args) -> None:
        """One timer tick: advance by speed / fps while playing (wraps at the end)."""
        if not self.playing:
            return
        t = self.time + self.speed / self.fps
        if t > self.t1:
            t = self.t0
        self.slider.GetRepresentation().SetValue(t)
        self.seek(t)

    # ---- window -------------------------------------------------------------------------
    def show(self) -> None:
        if not has_display():
            raise GaitflowError("no display for an interactive window (DISPLAY is not set)",
                                hint="write a video instead: gaitflow render RUN_DIR --video")
        p = self.scene.plotter
        p.add_key_event("space", self.toggle)
        if not self._timer:
            p.add_timer_event(max_steps=10 ** 9, duration=max(1, int(1000 / self.fps)), callback=self.step)
            self._timer = True
        p.show(title=f"gaitflow: {self.rec.name}")
