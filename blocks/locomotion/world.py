"""Things in the dog's world besides the ground: the red ball of §8.

"A little red ball was the target our dog was trying to catch ... when the dog would get
too close to the ball, the ball would roll to a different position."
"""
from __future__ import annotations

import math

import numpy as np

from gaitflow.blocks.framework.block import Block, Port, SampleTime, State
from gaitflow.blocks.framework.params import Param
from gaitflow.blocks.framework.registry import register
from gaitflow.blocks.locomotion.ground import TERRAIN, make_terrain

G = 9.81


@register("world.Ball")
class Ball(Block):
    """A ball rolling on the terrain G(x, y) with rolling friction (§8). When the dog's
    c.o.g. comes within ``catch_radius`` (horizontally) the ball is caught: it is kicked
    toward a new place, seeded, ``roll_distance`` away, and rolls there.

    Rolling sphere on a slope: a = -(5/7) g grad G - mu_r g v/|v| (the slope term of a
    solid ball rolling without slipping; the friction term stops it).

    ``place`` (x, y) is set from outside while the diagram runs (a stepping session's
    ``set_input("ball", [x, y])``, a click on the ground in ``gaitflow live``): when it
    changes, the ball is put down there, at rest, inside the arena.
    """

    params = (TERRAIN,
              Param("radius", "float", 0.06, "ball radius", "m", bounds=(1e-3, None)),
              Param("start", "array", [6.0, 2.0], "start position (x, y)", "m", shape=(2,)),
              Param("catch_radius", "float", 0.6, "horizontal distance from the dog's c.o.g. that counts as a catch",
                    "m", bounds=(0.0, None)),
              Param("rolling_friction", "float", 0.08, "rolling resistance coefficient", bounds=(0.0, None)),
              Param("roll_distance", "array", [4.0, 9.0], "a caught ball rolls this far (uniform between)", "m",
                    shape=(2,)),
              Param("arena", "array", [-15.0, 15.0, -15.0, 15.0], "where the ball may roll to: x_min, x_max, y_min, y_max",
                    "m", shape=(4,)),
              Param("cooldown", "float", 1.0, "time after a catch before the next can count", "s", bounds=(0.0, None)),
              Param("period", "float", 0.01, "sample period", "s", bounds=(1e-6, None)))
    inputs = (Port("dog", (3,), unit="m", doc="the dog's c.o.g., world"),)
    outputs = (Port("position", (3,), unit="m", doc="centre of the ball, world"),
               Port("velocity", (3,), unit="m/s", doc="velocity of the ball, world"),
               Port("catches", (), "int", doc="times the dog has caught the ball"))
    discrete_states = (State("p", (3,), unit="m", doc="centre of the ball, world"),
                       State("v", (3,), unit="m/s", doc="velocity of the ball, world"),
                       State("n_caught", doc="times the dog has caught the ball"),
                       State("since", unit="s", doc="time since the last catch"),
                       State("place", (2,), unit="m", doc="where the ball is put (x, y; set from outside)"),
                       State("placed", (2,), unit="m", doc="the place last acted on"))
    external_inputs = ("place",)
    feedthrough = False

    def __init__(self, name, p):
        self._terrain = make_terrain(dict(p.terrain))
        super().__init__(name, p)

    def sample_time(self):
        return SampleTime(self.p.period)

    def _on_ground(self, x, y):
        return np.array([x, y, float(self._terrain.height(x, y)) + self.p.radius])

    def initial_discrete_state(self):
        x, y = self.p.start
        return {"p": self._on_ground(x, y), "v": np.zeros(3), "n_caught": np.array(0.0),
                "since": np.array(1e9), "place": np.array([x, y], float), "placed": np.array([x, y], float)}

    def output(self, t, u, x, s):
        d = s.d
        return d["p"], d["v"], int(d["n_caught"])

    def update(self, t, u, x, s):
        p, h = self.p, self.p.period
        d = s.d
        px, py = float(d["p"][0]), float(d["p"][1])
        vx, vy = float(d["v"][0]), float(d["v"][1])
        catches, since = float(d["n_caught"]), float(d["since"]) + h
        x_min, x_max, y_min, y_max = p.arena
        place = d["place"]
        if not np.array_equal(place, d["placed"]):        # put down by hand, at rest
            px, py = min(max(float(place[0]), x_min), x_max), min(max(float(place[1]), y_min), y_max)
            vx = vy = 0.0
            s.note(t, f"the ball put at ({px:.2f}, {py:.2f})")
        dog = u.dog
        if math.hypot(dog[0] - px, dog[1] - py) < p.catch_radius and since >= p.cooldown:
            catches += 1
            since = 0.0
            vx, vy = self._kick(px, py, dog, s.rng)
            s.note(t, f"caught the ball ({int(catches)})")
        gx, gy = self._terrain.gradient(px, py)
        ax, ay = -5.0 / 7.0 * G * float(gx), -5.0 / 7.0 * G * float(gy)
        speed = math.hypot(vx, vy)
        stop = p.rolling_friction * G * h
        if speed <= stop and math.hypot(ax, ay) <= p.rolling_friction * G:
            vx = vy = 0.0                       # friction holds it
        else:
            if speed > 0:
                vx -= stop * vx / speed
                vy -= stop * vy / speed
            vx += ax * h
            vy += ay * h
        px, py = px + vx * h, py + vy * h
        if not x_min <= px <= x_max:            # the arena's walls bounce it back
            px, vx = min(max(px, x_min), x_max), -0.5 * vx
        if not y_min <= py <= y_max:
            py, vy = min(max(py, y_min), y_max), -0.5 * vy
        pos = self._on_ground(px, py)
        vz = float(gx) * vx + float(gy) * vy
        return {"p": pos, "v": np.array([vx, vy, vz]), "n_caught": np.array(catches), "since": np.array(since),
                "place": place, "placed": place.copy()}

    def _kick(self, px, py, dog, rng):
        """Velocity that rolls the ball roll_distance away, away from the dog give or take
        60 degrees, stopped by rolling friction (v0 = sqrt(2 mu_r g d))."""
        p = self.p
        away = math.atan2(py - dog[1], px - dog[0])
        for _ in range(20):
            heading = away + rng.uniform(-math.pi / 3, math.pi / 3)
            dist = rng.uniform(*p.roll_distance)
            tx, ty = px + dist * math.cos(heading), py + dist * math.sin(heading)
            x_min, x_max, y_min, y_max = p.arena
            if x_min + 1 <= tx <= x_max - 1 and y_min + 1 <= ty <= y_max - 1:
                break
        v0 = math.sqrt(2.0 * p.rolling_friction * G * dist)
        return v0 * math.cos(heading), v0 * math.sin(heading)
