"""The paper's "motion driving system" (§8): pursuit of what the vision sensor sees.

"The motion driving system commands the dog to head towards the ball and to move towards
it with a velocity proportional to the distance from the ball. We kinematically added a
motion of the head so that the dog is always looking in the direction of the ball."
"""
from __future__ import annotations

import math

import numpy as np

from gaitflow.blocks.framework.block import Block, Port, SampleTime, State
from gaitflow.blocks.framework.params import Param
from gaitflow.blocks.framework.registry import register
from gaitflow.blocks.kernels.rigid_body import wrap_angle


@register("planning.Pursuit")
class Pursuit(Block):
    """Head toward the target; speed k * distance, capped, with limited acceleration so
    the dog starts from rest, walks, then trots as it closes in; slow down to turn. When
    the target has not been seen for ``memory`` seconds, walk slowly and turn to search
    for it (toward where it was last seen). The head is told to look at the estimate.
    """

    params = (Param("gain", "float", 0.7, "desired speed per metre of distance", "1/s", bounds=(0.0, None)),
              Param("max_speed", "float", 2.5, "speed cap", "m/s", bounds=(0.0, None)),
              Param("max_accel", "float", 0.45, "largest speed-up", "m/s^2", bounds=(1e-6, None)),
              Param("max_decel", "float", 1.2, "largest slow-down", "m/s^2", bounds=(1e-6, None)),
              Param("max_turn_rate", "float", 1.0, "largest rate of the heading command", "rad/s",
                    bounds=(1e-6, None)),
              Param("memory", "float", 1.0, "how long an unseen target is still chased", "s", bounds=(0.0, None)),
              # a slow walk turning fast (long stances, each turned far) runs its feet out of reach
              Param("search_speed", "float", 0.6, "walking speed while searching", "m/s", bounds=(0.0, None)),
              Param("search_turn_rate", "float", 0.8, "turn rate while searching", "rad/s", bounds=(0.0, None)),
              Param("period", "float", 0.005, "sample period", "s", bounds=(1e-6, None)))
    inputs = (Port("visible", (), "bool", doc="the target is seen"),
              Port("estimate", (3,), unit="m", doc="where the target is, world"),
              Port("c", (3,), unit="m", doc="the dog's c.o.g., world"),
              Port("rpy", (3,), unit="rad", doc="the dog's roll, pitch, yaw"))
    outputs = (Port("v_d", (2,), unit="m/s", doc="desired velocity, world"),
               Port("yaw_d", (), unit="rad", doc="desired heading"),
               Port("speed", (), unit="m/s", doc="desired speed"),
               Port("a_d", (2,), unit="m/s^2", doc="desired acceleration, world"),
               Port("yaw_rate_d", (), unit="rad/s", doc="desired turn rate"),
               Port("look", (), "bool", doc="the head should look at look_at"),
               Port("look_at", (3,), unit="m", doc="where the head should look"),
               Port("searching", (), "bool", doc="the target is lost: searching"))
    discrete_states = (State("speed_cmd", unit="m/s", doc="commanded speed"),
                       State("heading_cmd", unit="rad", doc="commanded heading (NaN before the first hit)"),
                       State("last", (3,), unit="m", doc="where the target was last seen, world"),
                       State("unseen", unit="s", doc="time since the target was last seen"),
                       State("rate", unit="rad/s", doc="commanded turn rate"),
                       State("accel", unit="m/s^2", doc="commanded acceleration"),
                       State("search_dir", doc="direction of the search turn (+1 left, -1 right)"))
    feedthrough = False

    def sample_time(self):
        return SampleTime(self.p.period)

    def initial_discrete_state(self):
        return {"speed_cmd": np.array(0.0), "heading_cmd": np.array(np.nan), "last": np.zeros(3), "unseen": np.array(1e9),
                "rate": np.array(0.0), "accel": np.array(0.0), "search_dir": np.array(1.0)}

    def output(self, t, u, x, s):
        d = s.d
        speed = float(d["speed_cmd"])
        yaw_d = float(d["heading_cmd"])
        if math.isnan(yaw_d):
            yaw_d = float(u.rpy[2]) if u.rpy is not None else 0.0
        cy, sy = math.cos(yaw_d), math.sin(yaw_d)
        rate, accel = float(d["rate"]), float(d["accel"])
        searching = float(d["unseen"]) > self.p.memory
        a_d = np.array([accel * cy - speed * rate * sy, accel * sy + speed * rate * cy])
        return (np.array([speed * cy, speed * sy]), yaw_d, speed, a_d, rate,
                not searching, d["last"].copy(), searching)

    def update(self, t, u, x, s):
        p, d, h = self.p, s.d, self.p.period
        visible, estimate, c = u.visible, u.estimate, u.c
        yaw = float(u.rpy[2])
        yaw_d = float(d["heading_cmd"])
        if math.isnan(yaw_d):
            yaw_d = yaw
        unseen = 0.0 if visible else float(d["unseen"]) + h
        last = np.asarray(estimate, float) if visible else d["last"]
        speed = float(d["speed_cmd"])
        search_dir = float(d["search_dir"])
        if unseen <= p.memory:
            dx, dy = last[0] - c[0], last[1] - c[1]
            heading = math.atan2(dy, dx)
            turn = wrap_angle(heading - yaw_d)
            search_dir = 1.0 if wrap_angle(heading - yaw) >= 0 else -1.0
            rate = max(-p.max_turn_rate, min(p.max_turn_rate, turn / h))
            distance = math.hypot(dx, dy)
            # slow down to turn: full speed only when facing the target
            facing = max(math.cos(min(abs(wrap_angle(heading - yaw)), math.pi / 2)), 0.2)
            want = min(p.gain * distance, p.max_speed) * facing
        else:
            rate = search_dir * p.search_turn_rate
            want = p.search_speed
        yaw_d = wrap_angle(yaw_d + rate * h)
        accel = max(-p.max_decel, min(p.max_accel, (want - speed) / h))
        speed = max(speed + accel * h, 0.0)
        return {"speed_cmd": np.array(speed), "heading_cmd": np.array(yaw_d), "last": np.asarray(last, float).copy(),
                "unseen": np.array(unseen), "rate": np.array(rate), "accel": np.array(accel),
                "search_dir": np.array(search_dir)}
