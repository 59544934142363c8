"""Any creature (issue 14): the shipped dog's feet are reached (reach error below 1 cm in
walk, trot and pursuit), the hexapod's tripod is reported statically stable, a swaying
gait's forward speed is its displacement over time; the gallery's cat and horse walk and
trot, the eight-legged spider, the biped and the three-legged dog walk, 20 s each at their
commanded speed with every foot within reach."""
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


@pytest.mark.parametrize("gait, speed", [(1, None), (0, 0.08)])
def test_the_spider_walks_20_s_at_its_commanded_speed_with_its_feet_reached(gait, speed):
    """Issue 14's gallery: the eight-legged spider (sprawled four-segment legs, bend outward)
    walks 20 s on flat ground in its alternating tetrapod (spider_walk, 0.2 m/s) and in its
    wave gait, without falling, within 5 % of the commanded forward speed, every foot
    reached within 1 cm, statically stable (four or six feet down) and its knees up: the
    femur-tibia joint above the hip, outside it, at every sample."""
    changes = {"gait.start_gait": gait} | ({"command.speed": [[0.0, speed]]} if speed else {})
    d = load_diagram("spider_walk", changes)
    assert d.settings.duration == 20.0
    r = simulate(d, progress=False)
    m = r.metrics
    assert r.status == "ok" and not m["fell"] and m["fall"] is None
    commanded = speed or 0.2
    assert m["commanded_speed"] == pytest.approx(commanded)
    assert abs(m["forward_speed"] - commanded) / commanded < 0.05
    assert m["reach_error_m"]["max"] < 0.01 and np.max(r["legs.reach_error"]) < 0.01
    name = ("wave", "tetrapod")[gait]
    assert set(m["static_stability"]) == {name} and m["static_stability"][name] >= 0.95
    assert m["min_feet_down"] == (6, 4)[gait] and m["no_foot_down_s"] == 0.0
    points = r["legs.points"]
    assert points.shape[1:] == (8, 5, 3)
    hip, knee = points[:, :, 0], points[:, :, 2]
    c = r["body.c"][:, None, :]
    assert np.all(knee[..., 2] > hip[..., 2] + 0.01)
    # outside: farther from the body's centre, sideways to its heading, than the hip (and the foot's line)
    yaw = r["body.rpy"][:, 2][:, None]

    def lateral(p):
        return np.abs(-(p[..., 0] - c[..., 0]) * np.sin(yaw) + (p[..., 1] - c[..., 1]) * np.cos(yaw))
    assert np.all(lateral(knee) > lateral(hip) + 0.05)


def test_the_biped_walks_20_s_balanced_on_a_line_and_a_point_of_support():
    """balance: capture (issue 14): no fall, forward speed within 5 % of the command, every
    foot within 1 cm of reach, a foot always down; the lateral sway stays bounded."""
    r = simulate(load_diagram("biped_walk"), progress=False)
    m = r.metrics
    assert r.status == "ok" and r.t[-1] == pytest.approx(20.0) and not m["fell"]
    v = r["command.v_d"][-1, 0]
    assert abs(m["forward_speed"] - v) / v < 0.05, m["forward_speed"]
    assert m["reach_error_m"]["max"] < 0.01 and m["no_foot_down_s"] == 0.0
    assert np.ptp(r["body.c"][r.t >= 5.0, 1]) < 0.3                   # no sideways drift


@pytest.mark.parametrize("k_capture, k_int, within", [(1.08, None, True), (1.32, None, True),
                                                     (1.08, 0.0, False), (1.32, 0.0, False)])
def test_the_biped_speed_is_robust_to_its_placement_gain(k_capture, k_int, within):
    """The speed error's integral in the placement (gait's k_speed_integral) holds the
    biped within 5 % of its command with k_capture 10 % off the shipped 1.2 either way
    (10 s runs); without it the same gains walk more than 5 % off."""
    changes = {"gait.k_capture": k_capture} | ({} if k_int is None else {"gait.k_speed_integral": k_int})
    r = simulate(load_diagram("biped_walk", changes, duration=10.0), progress=False)
    m = r.metrics
    assert r.status == "ok" and not m["fell"]
    v = r["command.v_d"][-1, 0]
    assert (abs(m["forward_speed"] - v) / v < 0.05) == within, m["forward_speed"]


def test_the_three_legged_dog_walks_20_s_on_its_lines_of_support():
    """No fall in 20 s, forward speed within 5 % of the command, every foot within 1 cm of
    reach at every sample, no jam, a foot always down, its three legs lifting in turn."""
    r = simulate(load_diagram("tripod_dog_walk"), progress=False)
    m = r.metrics
    assert r.status == "ok" and r.t[-1] == pytest.approx(20.0) and not m["fell"]
    v = r["command.v_d"][-1, 0]
    assert abs(m["forward_speed"] - v) / v < 0.05, m["forward_speed"]
    assert m["reach_error_m"]["max"] < 0.01 and np.max(r["legs.reach_error"]) < 0.01
    assert r["gait.jams"][-1] <= 2 and m["no_foot_down_s"] == 0.0 and m["min_feet_down"] == 2
    assert m["lift_order"] == ["LF", "RF", "H"]


@pytest.mark.parametrize("changes, within", [
    ({"gait.k_body_speed_integral": 1.8}, True), ({"gait.k_body_speed_integral": 2.2}, True),
    ({"gait.weight_shift": 0.9}, True), ({"gait.weight_shift": 1.1}, True),
    ({"creature.body.mass": 25.2}, True), ({"creature.body.mass": 30.8}, True),
    ({"gait.k_body_speed_integral": 0.0}, False)])
def test_the_three_legged_dog_is_robust_to_its_gains_and_mass(changes, within):
    """Gains and mass 10 % off (10 s runs): no fall, feet within 1 cm of reach, within 5 %
    of the command; without the speed integral on the body's command it walks slow."""
    r = simulate(load_diagram("tripod_dog_walk", changes, duration=10.0), progress=False)
    m = r.metrics
    assert r.status == "ok" and not m["fell"] and np.max(r["legs.reach_error"]) < 0.01
    v = r["command.v_d"][-1, 0]
    assert (abs(m["forward_speed"] - v) / v < 0.05) == within, m["forward_speed"]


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
