"""Any creature (issue 14): the shipped dog's feet are reached (reach error below 1 cm in
walk, trot and pursuit), the hexapod's tripod is reported statically stable, and a
swaying gait's forward speed is its displacement over time; the gallery's cat and horse walk
and trot 20 s at their commanded speed with every foot within reach."""
from __future__ import annotations

import numpy as np
import pytest

from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.solvers.simulate import simulate


@pytest.mark.parametrize("name", ["dog_walk", "dog_trot", "dog_pursuit"])
def test_the_dogs_feet_are_within_reach(name):
    r = simulate(load_diagram(name), progress=False)
    m = r.metrics
    assert r.status == "ok" and not m["fell"] and m["fall"] is None
    assert m["reach_error_m"]["max"] < 0.01, m["reach_error_m"]
    assert np.max(r["legs.reach_error"]) < 0.01


def test_the_hexapod_tripod_is_reported_statically_stable():
    m = simulate(load_diagram("hexapod_tripod"), progress=False).metrics
    assert set(m["static_stability"]) == {"tripod"}
    assert m["static_stability"]["tripod"] >= 0.95
    assert m["static_stability_fraction"] == m["static_stability"]["tripod"]
    assert m["no_foot_down_s"] == 0.0


def test_forward_speed_of_the_swaying_wave_gait_is_its_displacement_over_time():
    """The hexapod's wave gait (duty 0.83) sways the body toward each next support: its
    path speed is more than its forward speed, which is what the heading gained."""
    d = load_diagram("hexapod_tripod", {"gait.start_gait": 0, "command.speed": [[0.0, 0.1]]}, duration=12.0)
    r = simulate(d, progress=False)
    m = r.metrics
    assert r.status == "ok" and set(m["static_stability"]) == {"wave"}
    steady = r.t >= 2.0
    x, t = r["body.c"][steady, 0], r.t[steady]
    assert np.max(np.abs(r["body.rpy"][steady, 2])) < 0.02          # heading held: forward is +x
    displacement = (x[-1] - x[0]) / (t[-1] - t[0])
    assert m["forward_speed"] == pytest.approx(displacement, rel=2e-3)
    assert m["mean_speed"] > m["forward_speed"]
    assert m["speed_error_pct"] == pytest.approx(abs(m["forward_speed"] - 0.1) / 0.1 * 100)


#: The gallery (issue 14): each walks or trots 20 s on flat ground at its Froude-scaled command.
GALLERY = {"cat_walk": 0.75, "cat_trot": 0.5, "horse_walk": 0.75, "horse_trot": 0.5}


@pytest.mark.parametrize("name", sorted(GALLERY))
def test_the_gallery_walks_at_its_commanded_speed_within_reach(name):
    """20 s without falling, forward speed within 5 % of the command, every foot reached
    within 1 cm, the gait's duty factor on every leg."""
    r = simulate(load_diagram(name, duration=20.0), progress=False)
    m = r.metrics
    assert r.status == "ok" and not m["fell"] and m["fall"] is None, r.message
    assert r.t[-1] == pytest.approx(20.0)
    assert m["speed_error_pct"] < 5.0, (m["forward_speed"], m["commanded_speed"])
    assert abs(m["forward_speed"] - m["commanded_speed"]) / m["commanded_speed"] < 0.05
    assert m["reach_error_m"]["max"] < 0.01 and np.max(r["legs.reach_error"]) < 0.01
    assert all(d == pytest.approx(GALLERY[name], abs=0.02) for d in m["duty_factor"].values()), m["duty_factor"]
    assert np.min(r["body.c"][:, 2]) > 0.8 * r.diagram.params["creature"]["body"]["height"]
