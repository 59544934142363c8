"""Force distribution (paper §5; docs/design.md §4): the required wrench shared among the
legs in contact by linear programming, with a persistent HiGHS model."""
from __future__ import annotations

from gaitflow.blocks.framework.block import Block, Port, SampleTime
from gaitflow.blocks.framework.params import Param, ParamError
from gaitflow.blocks.framework.registry import register
from gaitflow.blocks.kernels.force_distributor import ForceLP

STATUS_CODES = {"optimal": 0}   # anything else: 1, the last good forces are held


@register("forces.ForceDistributor")
class ForceDistributor(Block):
    """Minimise C = sum_k c^k |R_k - A_k| over the six wrench components (eq. 6),
    F = sum f_l (eq. 4), T = sum d_l x f_l with d_l = p_l - c (eq. 5 in docs/design.md's
    sign convention), subject to the force limits (eq. 7).

    ``mode: paper`` is the paper's program as written; ``mode: friction`` (the default)
    adds f_normal >= 0, the friction cone linearised (an inscribed octagon) with mu at each
    foot, and a small
    secondary cost on tangential force so forces are balanced. Only legs in contact get
    force. A failed or infeasible solve holds the last good forces and notes it.
    """

    params = (Param("mode", "str", "friction", "friction (default) or paper", choices=("friction", "paper")),
              Param("weights", "array", [1.0, 1.0, 1.0, 1.0, 1.0, 1.0], "c^1..c^6 of eq. 6", shape=(6,)),
              Param("f_max", "float", 600.0, "force limit per leg (eq. 7)", "N", bounds=(0.0, None)),
              Param("tangential_weight", "float", 1e-3, "secondary cost on tangential force (friction mode)",
                    bounds=(0.0, None)),
              Param("balance_weight", "float", 1e-3, "secondary cost on unequal normal forces (friction mode)",
                    bounds=(0.0, None)),
              Param("period", "float", 0.005, "sample period", "s", bounds=(1e-6, None)),
              Param("offset", "float", 0.0, "first sample", "s", bounds=(0.0, None)))
    inputs = (Port("F_r", (3,), unit="N", doc="required force, world"),
              Port("T_r", (3,), unit="N m", doc="required torque about the c.o.g., world"),
              Port("p_feet", None, unit="m", doc="foot positions, world (n, 3)"),
              Port("c", (3,), unit="m", doc="c.o.g. position, world"),
              Port("contact", None, "bool", doc="legs in contact (n)"),
              Port("mu", None, doc="friction coefficient under each foot (n)"),
              Port("normal", None, doc="ground normal under each foot (n, 3)"))
    outputs = (Port("f_cmd", None, unit="N", doc="force each leg should get from the ground, world (n, 3)"),
               Port("residual", (), unit="N", doc="C of eq. 6 (wrench error)"),
               Port("status", (), "int", doc="0 optimal, 1 not solved: last good forces held"),
               Port("solve_time", (), unit="s", doc="wall time of the solve"))

    def __init__(self, name, p):
        try:  # check the parameters now; the solver itself is made per run (make_cache)
            ForceLP(1, p.mode, f_max=p.f_max, weights=p.weights, tangential_weight=p.tangential_weight,
                    balance_weight=p.balance_weight)
        except ValueError as exc:
            raise ParamError(str(exc)) from None
        super().__init__(name, p)

    def output_shapes(self, in_shapes):
        shape = in_shapes[2]
        if shape is None or len(shape) != 2 or shape[1] != 3:
            raise ParamError(f"p_feet must have shape (n_legs, 3), got {shape}")
        return [shape, (), (), ()]

    def sample_time(self):
        return SampleTime(self.p.period, self.p.offset)

    def make_cache(self):
        p = self.p
        return ForceLP(self.in_shapes[2][0], p.mode, f_max=p.f_max, weights=p.weights,
                       tangential_weight=p.tangential_weight, balance_weight=p.balance_weight)

    def output(self, t, u, x, s):
        res = s.cache.solve(u.F_r, u.T_r, u.p_feet, u.contact, mu=u.mu, normals=u.normal, cog=u.c)
        code = STATUS_CODES.get(res.status, 1)
        if code:
            s.note(t, f"LP {res.status}: holding the last good forces")
        return res.forces, res.residual, code, res.solve_time_s
