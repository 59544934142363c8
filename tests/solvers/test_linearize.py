"""Linearisation against analytic poles and python-control (issue 13)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.solvers.linearize import linearize, loop_transfer, root_locus
from gaitflow.solvers.lti import StateSpace, margins

control = pytest.importorskip("control")


@pytest.mark.parametrize("u,w", [(0.707, 3.14), (0.3, 1.0), (0.9, 7.5)])
def test_ideal_loop_poles(u, w):
    """The ideal controller's loop (docs/design.md §3) has poles -u w +- j w sqrt(1 - u^2)."""
    d = load_diagram("second_order", [f"u={u}", f"w={w}"])
    lin = linearize(d, ["setpoint.y"], ["position.y"])
    expected = np.array([complex(-u * w, -w * math.sqrt(1 - u * u)), complex(-u * w, w * math.sqrt(1 - u * u))])
    np.testing.assert_allclose(lin.poles(), expected, atol=1e-6)
    assert lin.dcgain()[0, 0] == pytest.approx(1.0, abs=1e-9)
    assert lin.state_names == ["velocity", "position"]
    assert lin.input_names == ["setpoint.y"] and lin.output_names == ["position.y"]


def _pid_loop():
    s = control.tf("s")
    C = 8.0 + 4.0 / s + 1.5 * s / (1 + s / 50.0)
    P = 1 / (1.0 * s**2 + 0.5 * s + 2.0)
    return C, P


def test_pid_loop_matches_python_control_feedback():
    """A, B, C, D of the closed loop r -> y give the transfer function of
    feedback(C P, 1): same poles, zeros, DC gain and frequency response to 1e-6."""
    d = load_diagram("pid_mass_spring_damper")
    lin = linearize(d, ["setpoint.y"], ["plant.y"])
    C, P = _pid_loop()
    T = control.feedback(C * P, 1)
    np.testing.assert_allclose(np.sort_complex(lin.poles()), np.sort_complex(control.poles(T)), atol=1e-6)
    np.testing.assert_allclose(np.sort_complex(lin.zeros()), np.sort_complex(control.zeros(T)), atol=1e-6)
    w = np.logspace(-2, 3, 60)
    ours = lin.frequency_response(w)[:, 0, 0]
    theirs = np.array([complex(T(1j * x)) for x in w])
    np.testing.assert_allclose(ours, theirs, rtol=1e-6, atol=1e-9)
    ctl = lin.to_control()
    np.testing.assert_allclose(np.sort_complex(control.poles(ctl)), np.sort_complex(lin.poles()), atol=1e-9)


def test_pid_loop_margins_match_python_control():
    """The loop opened at the PID's measurement input is L = C P: its gain and phase
    margins and crossovers equal python-control's margin(C P) to 1e-3."""
    d = load_diagram("pid_mass_spring_damper")
    L = loop_transfer(d, "pid.u_m")
    C, P = _pid_loop()
    gm, pm, wpc, wgc = control.margin(C * P)
    m = margins(L)
    assert m.phase_margin == pytest.approx(pm, abs=1e-3)
    assert m.gain_crossover == pytest.approx(wgc, abs=1e-3)
    assert math.isinf(m.gain_margin) == math.isinf(gm)
    # a loop with a finite gain margin too: a lag through a third-order plant
    s = control.tf("s")
    third = 5 / (s * (s + 1) * (s + 2))
    m3 = margins(StateSpace.from_control(third))
    gm3, pm3, wpc3, wgc3 = control.margin(third)
    assert (m3.gain_margin, m3.phase_margin, m3.phase_crossover, m3.gain_crossover) == pytest.approx(
        (gm3, pm3, wpc3, wgc3), abs=1e-3)


def test_root_locus_over_a_gain_matches_closed_loop_poles():
    d = load_diagram("pid_mass_spring_damper")
    kps = np.array([0.5, 2.0, 8.0, 20.0])
    _, poles = root_locus(d, ["setpoint.y"], ["plant.y"], "pid.Kp", kps)
    s = control.tf("s")
    P = 1 / (s**2 + 0.5 * s + 2.0)
    for kp, row in zip(kps, poles):
        C = kp + 4.0 / s + 1.5 * s / (1 + s / 50.0)
        np.testing.assert_allclose(np.sort_complex(row), np.sort_complex(control.poles(control.feedback(C * P, 1))),
                                   atol=1e-6)


def test_a_sampled_loop_gives_the_discrete_model_at_its_period(tmp_path):
    """A zero-order hold at T = 0.01 s before an integrator, unity feedback: over one
    period x[k+1] = x[k] + T (r - x[k]) exactly, the model python-control's
    feedback(c2d(1/s, T), 1) gives."""
    f = tmp_path / "sampled.yaml"
    f.write_text("""
name: sampled
blocks:
  r: {type: sources.Step}
  e: {type: math.Sum, params: {signs: "+-"}}
  zoh: {type: discrete.ZeroOrderHold, params: {period: 0.01}}
  plant: {type: continuous.Integrator}
connections: [r.y -> e.u1, plant.y -> e.u2, e.y -> zoh.u, zoh.y -> plant.u]
simulation: {duration: 1.0, step: 0.001}
""")
    lin = linearize(load_diagram(f), ["r.y"], ["plant.y"], at=0.2)
    assert lin.dt == pytest.approx(0.01)
    ref = control.feedback(control.c2d(control.tf([1.0], [1.0, 0.0]), 0.01, "zoh"), 1)
    np.testing.assert_allclose(lin.poles(), control.poles(ref), atol=1e-9)
    assert lin.dcgain()[0, 0] == pytest.approx(1.0, abs=1e-9)
    assert any("discrete at 0.01 s" in n for n in lin.operating_point.notes)


def test_a_discrete_pid_on_a_continuous_plant_matches_the_z_domain_loop():
    """discrete.PID at T on 1/(s^2 + 0.5 s + 2): the closed loop's poles are those of the
    PID written in z with the ZOH-sampled plant (python-control), including its
    integrator and derivative-filter states."""
    from gaitflow.diagrams.model.diagram import DiagramBuilder
    T = 0.05
    b = DiagramBuilder("sampled_pid")
    b.add("r", "sources.Step", height=1.0)
    b.add("pid", "discrete.PID", Kp=8.0, Ki=4.0, Kd=1.5, N=50.0, period=T)
    b.add("plant", "continuous.TransferFunction", b=[1.0], a=[1.0, 0.5, 2.0])
    for src, dst in (("r.y", "pid.u_s"), ("plant.y", "pid.u_m"), ("pid.y", "plant.u")):
        b.connect(src, dst)
    lin = linearize(b.build(), ["r.y"], ["plant.y"], at=0.5)
    z = control.TransferFunction([1.0, 0.0], [1.0], T)
    C = 8.0 + 4.0 * T / (z - 1) + 1.5 * 50.0 * (z - 1) / ((1 + 50.0 * T) * z - 1)
    P = control.c2d(control.tf([1.0], [1.0, 0.5, 2.0]), T, "zoh")
    ref = np.sort_complex(control.poles(control.feedback(C * P, 1)))
    ours = np.sort_complex(lin.poles())
    # the model's state also holds d[k-1], a state of the realisation the z-domain loop cancels: a pole at 0
    ours = ours[np.abs(ours) > 1e-9]
    np.testing.assert_allclose(ours, ref, atol=1e-8)


def test_unknown_ports_get_hints():
    d = load_diagram("second_order")
    with pytest.raises(GaitflowError, match="no block named 'setpiont'") as info:
        linearize(d, ["setpiont.y"], ["position.y"])
    assert "setpoint" in info.value.hint
    with pytest.raises(GaitflowError, match="has no port 'z'"):
        linearize(d, ["setpoint.y"], ["position.z"])


def test_zoh_sampling_matches_python_control():
    s = control.tf("s")
    P = StateSpace.from_control(1 / (s**2 + 0.5 * s + 2.0))
    d = P.sample(0.1)
    ref = control.c2d(control.ss(P.A, P.B, P.C, P.D), 0.1, "zoh")
    np.testing.assert_allclose(d.A, ref.A, atol=1e-12)
    np.testing.assert_allclose(d.B, ref.B, atol=1e-12)


def test_a_python_control_model_goes_into_a_diagram_and_comes_back():
    """Interop both ways: a TransferFunction built with python-control becomes a block; the
    diagram's step response is control's; linearising it gives the model back."""
    from gaitflow.diagrams.model.diagram import DiagramBuilder
    from gaitflow.solvers.lti import as_block
    from gaitflow.solvers.simulate import simulate
    P = control.tf([2.0, 1.0], [1.0, 0.8, 4.0])
    b = DiagramBuilder("interop")
    b.add("r", "sources.Step", height=1.0)
    b.add("plant", *as_block(P)[:1], **as_block(P)[1])
    b.connect("r.y", "plant.u")
    b.log("plant.y")
    d = b.build()
    r = simulate(d, duration=5.0)
    np.testing.assert_allclose(r["plant.y"], control.step_response(P, r.t).outputs, atol=1e-8)
    lin = linearize(d, ["r.y"], ["plant.y"])
    w = np.logspace(-1, 2, 20)
    np.testing.assert_allclose(lin.frequency_response(w)[:, 0, 0], [complex(P(1j * x)) for x in w], rtol=1e-7)
    Pd = control.c2d(P, 0.1, "zoh")
    type_name, params = as_block(Pd)
    assert type_name == "discrete.StateSpace" and params["period"] == pytest.approx(0.1)
