"""Whole diagrams of the body (issue 3): controllers against their ideal plants, the free
body's invariants, the standing dog's recovery, and standing on a ramp."""
from __future__ import annotations

import numpy as np
import pytest

from gaitflow.blocks.kernels.step_response import step_response_figures
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.diagram import DiagramBuilder
from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.solvers.simulate import simulate

DIAGRAMS = shipped.ROOT


def _builder(name, duration, step=1e-3, solver="rk4"):
    b = DiagramBuilder(name)
    b.settings = b.settings.replace(duration=duration, step=step, solver=solver)
    return b


def test_double_integral_controller_with_its_ideal_plant_gives_eq3_step_response():
    b = _builder("dic", 6.0)
    b.add("sd", "sources.Step", height=1.0)
    b.add("ctl", "control.DoubleIntegralController", u=0.707, w=3.14)
    b.add("v", "continuous.Integrator")
    b.add("s", "continuous.Integrator", role="position")
    for c in ("sd.y -> ctl.s_d", "s.y -> ctl.s", "v.y -> ctl.s_dot", "ctl.a -> v.u", "v.y -> s.u"):
        b.connect(*c.split(" -> "))
    b.log("s.y")
    r = simulate(b.build(), progress=False)
    f = step_response_figures(r.t, r["s.y"], 1.0)
    assert f["overshoot_pct"] == pytest.approx(4.33, abs=0.1)
    assert f["peak_time_s"] == pytest.approx(1.415, abs=0.02)
    assert f["settling_time_s"] == pytest.approx(1.90, abs=0.05)


def test_single_integral_controller_with_its_ideal_plant_gives_eq3_step_response():
    b = _builder("sic", 6.0)
    b.add("vd", "sources.Step", height=1.0)
    b.add("ctl", "control.SingleIntegralController", u=0.707, w=3.14)
    b.add("v", "continuous.Integrator")
    for c in ("vd.y -> ctl.v_d", "v.y -> ctl.v", "ctl.a -> v.u"):
        b.connect(*c.split(" -> "))
    b.log("v.y")
    r = simulate(b.build(), progress=False)
    f = step_response_figures(r.t, r["v.y"], 1.0)
    assert f["overshoot_pct"] == pytest.approx(4.33, abs=0.1)
    assert f["peak_time_s"] == pytest.approx(1.415, abs=0.02)
    assert f["settling_time_s"] == pytest.approx(1.90, abs=0.05)


def _free_body(step, inertia, omega, duration=10.0):
    b = _builder("free", duration, step)
    b.add("f", "sources.Constant", k=np.zeros((1, 3)))
    b.add("p", "sources.Constant", k=np.zeros((1, 3)))
    b.add("body", "body.RigidBody", mass=2.0, inertia=inertia, gravity=[0, 0, 0], c_start=[0, 0, 1],
          v_start=[0.3, -0.2, 0.1], omega_start=omega, rpy_start=[0.1, 0.2, 0.3])
    b.connect("f.y", "body.f_feet")
    b.connect("p.y", "body.p_feet")
    b.log("body.c")
    b.log("body.c_dot")
    b.log("body.omega")
    b.log("body.R")
    return simulate(b.build(), progress=False)


def _invariants(r, inertia, mass=2.0):
    I = np.asarray(inertia, float)
    w = r["body.omega"]
    L_W = np.einsum("nij,jk,nk->ni", r["body.R"], I, w)
    energy = 0.5 * np.einsum("ni,ij,nj->n", w, I, w)
    return mass * r["body.c_dot"], L_W, energy


@pytest.mark.parametrize("inertia,omega", [
    ([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]], [0.0, 0.0, 2.0]),
    ([[0.8, 0.05, 0.02], [0.05, 1.2, -0.03], [0.02, -0.03, 1.9]], [0.02, 3.0, 0.03]),  # tumbling
])
def test_free_body_conserves_momentum_angular_momentum_and_energy(inertia, omega):
    r = _free_body(1e-3, inertia, omega)
    p, L, E = _invariants(r, inertia)
    assert np.abs(p - p[0]).max() < 1e-12
    assert np.abs(L - L[0]).max() / np.linalg.norm(L[0]) < 1e-8
    assert np.abs(E - E[0]).max() / E[0] < 1e-8
    # the position is exactly ballistic without gravity
    np.testing.assert_allclose(r["body.c"][-1], np.array([0, 0, 1.0]) + 10.0 * np.array([0.3, -0.2, 0.1]), atol=1e-9)


def test_free_body_error_shrinks_at_the_integrators_order():
    inertia = [[0.8, 0.05, 0.02], [0.05, 1.2, -0.03], [0.02, -0.03, 1.9]]
    errs = []
    for h in (0.02, 0.01):
        _, L, E = _invariants(_free_body(h, inertia, [0.02, 3.0, 0.03], duration=4.0), inertia)
        errs.append(np.abs(L - L[0]).max())
    order = np.log2(errs[0] / errs[1])
    assert 3.5 < order < 5.5


@pytest.fixture(scope="module")
def standing():
    return simulate(load_diagram(DIAGRAMS / "dog_stand.yaml"), progress=False)


def test_dog_stand_shares_its_weight_60_40_at_rest(standing):
    r = standing
    i = np.searchsorted(r.t, 1.5)
    fz = r["contact.f_feet"][i, :, 2]
    weight = 30.0 * 9.81
    np.testing.assert_allclose(fz, [0.3 * weight, 0.3 * weight, 0.2 * weight, 0.2 * weight], rtol=0.01)


def test_dog_stand_recovers_from_the_push_and_turns_to_the_yaw_command(standing):
    r = standing
    assert r.status == "ok"
    push = r["push_dir.y"][:, 1]
    assert push.max() > 0, "the push happened"
    late = r.t >= 2.2 + 3.0                      # 3 s after the push ends
    height = r["body.c"][late, 2]
    rpy = np.degrees(r["body.rpy"][late])
    assert np.abs(height - 0.5).max() < 0.01
    assert np.abs(rpy[:, :2]).max() < 1.0
    # mid-push the body was really disturbed
    assert np.abs(np.degrees(r["body.rpy"][:, 0])).max() > 0.5
    # the yaw step of 0.3 rad at t = 5 s is reached
    assert np.degrees(r["body.rpy"][-1, 2]) == pytest.approx(np.degrees(0.3), abs=1.0)


def _ramp(mu, slope_deg=15.0, duration=2.0):
    d = load_diagram(DIAGRAMS / "dog_stand_ramp.yaml",
                     overrides={"slope": float(np.radians(slope_deg)),
                                "friction": {"kind": "uniform", "mu": mu}}, duration=duration)
    return simulate(d, progress=False)


def test_standing_on_a_ramp_holds_when_tan_theta_is_below_mu_and_slides_above():
    tan = np.tan(np.radians(15.0))
    hold, slide = _ramp(mu=tan + 0.05), _ramp(mu=tan - 0.05)
    drift = lambda r: np.linalg.norm(r["body.c"][-1] - r["body.c"][0])  # noqa: E731
    assert hold.status == "ok" and drift(hold) < 0.01
    assert hold["lp.residual"].max() < 1e-6
    assert drift(slide) > 0.05 or slide.status != "ok"
    assert slide["lp.residual"].max() > 1.0
