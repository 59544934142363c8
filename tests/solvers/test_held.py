"""Held outputs: a sampled block's answer is kept whole in one slot of H between its hits
and read back output by output where only some are needed."""
from __future__ import annotations

import numpy as np

from gaitflow.blocks.framework.block import Block, Port, SampleTime
from gaitflow.blocks.framework.registry import all_blocks, register
from gaitflow.diagrams.model.diagram import DiagramBuilder
from gaitflow.solvers.compile import CompiledSystem
from gaitflow.solvers.simulate import simulate


class Counter2(Block):
    """Test-only: sampled every 0.02 s, outputs (n, 2 n) at its n-th hit, as a list."""

    outputs = (Port("a", ()), Port("b", ()))
    uses_time = True

    def sample_time(self):
        return SampleTime(0.02)

    def output(self, t, u, x, s):
        n = round(t / 0.02)
        return [float(n), 2.0 * n]


if "test.Counter2" not in all_blocks():
    register("test.Counter2")(Counter2)


def test_held_outputs_read_one_by_one_between_hits():
    """A sampled block with two outputs (returned as a list) held between its hits; an
    integrator reads only the second, at every RK4 stage (from H, by position): it
    integrates the staircase exactly."""
    b = DiagramBuilder("held_two")
    b.add("c", "test.Counter2")
    b.add("i", "continuous.Integrator")
    b.connect("c.b", "i.u")
    b.log("c.a")
    b.log("c.b")
    b.log("i.y")
    b.settings = b.settings.replace(duration=0.2, step=0.01, solver="rk4")
    d = b.build()
    system = CompiledSystem(d)
    assert "c__b = H[0][1]" in system.sources["deriv"]
    r = simulate(d, system=system)
    assert r.status == "ok", r.message
    n = np.floor(np.round(r.t / 0.01) / 2)   # the hit in effect at each step
    np.testing.assert_array_equal(r["c.a"], n)
    np.testing.assert_array_equal(r["c.b"], 2 * n)
    exact = np.concatenate([[0.0], np.cumsum(0.01 * 2 * n[:-1])])   # step m holds 2 floor(m / 2)
    np.testing.assert_allclose(r["i.y"], exact, rtol=0, atol=1e-12)
