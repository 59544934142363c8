"""Continuous: blocks with continuous state (Modelica.Blocks.Continuous)."""
from __future__ import annotations

import numpy as np

from gaitflow.blocks.framework.block import Block, Port
from gaitflow.blocks.framework.params import Param, ParamError
from gaitflow.blocks.framework.registry import register

_U = Port("u", None, doc="input")
_Y = Port("y", None, doc="output")


class _LinearStateBlock(Block):
    """Shared shape handling for blocks whose state has the shape of their input."""

    inputs = (_U,)
    outputs = (_Y,)

    def output_shapes(self, in_shapes):
        # y_start fixes a size too, so a feedback loop through this block resolves
        known = [s for s in in_shapes if s is not None] + [self.p.y_start.shape]
        return [tuple(np.broadcast_shapes(*known))]

    def _state_shape(self):
        return self.out_shapes[0]

    def _start(self, value: np.ndarray) -> np.ndarray:
        shape = self._state_shape()
        try:
            return np.broadcast_to(value, shape).astype(float).ravel()
        except ValueError:
            raise ParamError(f"start value of shape {value.shape} does not fit a signal of shape {shape}") from None


@register("continuous.Integrator")
class Integrator(_LinearStateBlock):
    """y = integral of k u dt, y(0) = y_start. ``role: position`` marks the state as a
    position for semi-implicit Euler (updated after the velocities).

    Reset (``reset: rising | falling | either``): when the ``reset`` input crosses zero in
    that direction the state jumps to the ``x_reset`` input at the located crossing time
    (a zero-crossing event, see solvers.events) — the bouncing ball's velocity."""

    params = (Param("k", "float", 1.0, "gain"),
              Param("y_start", "array", 0.0, "start value"),
              Param("role", "str", "velocity", "for semi-implicit Euler: position or velocity",
                    choices=("position", "velocity")),
              Param("reset", "str", "none", "reset the state when the reset input crosses zero this way",
                    choices=("none", "rising", "falling", "either")))
    feedthrough = False

    def declare_ports(self):
        if self.p.reset == "none":
            return (_U,), (_Y,)
        return ((_U, Port("reset", (), doc="the state resets when this crosses zero"),
                 Port("x_reset", None, doc="the state's value after a reset")), (_Y,))

    @property
    def event_names(self):
        return () if self.p.reset == "none" else ("reset",)

    @property
    def event_directions(self):
        return ({"rising": 1, "falling": -1, "either": 0}[self.p.reset],) if self.p.reset != "none" else ()

    def initial_continuous_state(self):
        return self._start(self.p.y_start)

    def position_mask(self):
        return np.full(int(np.prod(self._state_shape())), self.p.role == "position")

    def output(self, t, u, x, s):
        shape = self._state_shape()
        return (float(x[0]) if shape == () else x.reshape(shape),)

    def derivative(self, t, u, x, s):
        return self.p.k * np.ravel(u.u)

    def events(self, t, u, x, s):
        return (u[1],)

    def on_event(self, t, u, x, s, k, direction):
        return np.broadcast_to(np.asarray(u[2], float), x.shape).copy(), None

    def emit_output(self, e, t, u, x, y):
        return [f"{y[0]} = {x}"]

    def emit_derivative(self, e, t, u, x, dx):
        k = self.p.k
        return [f"{dx} = {u[0]}" if k == 1.0 else f"{dx} = {e.const(k)} * {u[0]}"]


@register("continuous.FirstOrder")
class FirstOrder(_LinearStateBlock):
    """First-order lag: T dy/dt + y = k u."""

    params = (Param("k", "float", 1.0, "gain"),
              Param("T", "float", 1.0, "time constant", "s", bounds=(1e-12, None)),
              Param("y_start", "array", 0.0, "start value"))
    feedthrough = False

    def initial_continuous_state(self):
        return self._start(self.p.y_start)

    def output(self, t, u, x, s):
        shape = self._state_shape()
        return (float(x[0]) if shape == () else x.reshape(shape),)

    def derivative(self, t, u, x, s):
        return (self.p.k * np.ravel(u.u) - x) / self.p.T

    def emit_output(self, e, t, u, x, y):
        return [f"{y[0]} = {x}"]

    def emit_derivative(self, e, t, u, x, dx):
        return [f"{dx} = ({e.const(self.p.k)} * {u[0]} - {x}) * {e.const(1.0 / self.p.T)}"]


@register("continuous.SecondOrder")
class SecondOrder(Block):
    """Second-order system: y'' = w^2 (k u - y) - 2 D w y' (scalar)."""

    params = (Param("k", "float", 1.0, "gain"),
              Param("w", "float", 1.0, "angular frequency", "rad/s", bounds=(0.0, None)),
              Param("D", "float", 1.0, "damping ratio", bounds=(0.0, None)),
              Param("y_start", "float", 0.0, "start value"),
              Param("yd_start", "float", 0.0, "start derivative"))
    inputs = (Port("u", (), doc="input"),)
    outputs = (Port("y", (), doc="output"),)
    feedthrough = False

    def initial_continuous_state(self):
        return np.array([self.p.y_start, self.p.yd_start])

    def output(self, t, u, x, s):
        return (float(x[0]),)

    def derivative(self, t, u, x, s):
        p = self.p
        return np.array([x[1], p.w * p.w * (p.k * u.u - x[0]) - 2.0 * p.D * p.w * x[1]])


class LinearSystem(Block):
    """The matrices of a state-space block, checked once (:meth:`set_matrices`): ports sized
    by B and C, direct feedthrough when D is not zero. The base of the continuous and the
    sampled state-space and transfer-function blocks."""

    def set_matrices(self, A, B, C, D) -> None:
        A, B, C = np.atleast_2d(A), np.atleast_2d(B), np.atleast_2d(C)
        n = A.shape[0]
        if A.shape != (n, n) or B.shape[0] != n or C.shape[1] != n:
            raise ParamError(f"state-space sizes do not agree: A {A.shape}, B {B.shape}, C {C.shape}")
        D = np.asarray(D, float)
        D = np.zeros((C.shape[0], B.shape[1])) if D.shape == () and D == 0 else np.atleast_2d(D)
        if D.shape != (C.shape[0], B.shape[1]):
            raise ParamError(f"D has shape {D.shape}, expected {(C.shape[0], B.shape[1])}")
        self.abcd = (A, B, C, D)
        self._direct = bool(np.any(D))   # once, not at every output() call

    def set_transfer_function(self, b, a) -> None:
        """b(.)/a(.) in descending powers, realised in controllable canonical form."""
        from scipy.signal import tf2ss
        b, a = np.atleast_1d(b), np.atleast_1d(a)
        if a.size == 0 or a[0] == 0:
            raise ParamError("parameter 'a': the leading denominator coefficient must not be 0")
        if b.size > a.size:
            raise ParamError("the transfer function must be proper (len(b) <= len(a))")
        A, B, C, D = tf2ss(b, a)
        if A.size == 0:  # a pure gain: keep one inert state so the block stays regular
            A, B, C = np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1))
        self.set_matrices(A, B, C, D)

    @property
    def feedthrough(self):
        return self._direct

    def declare_ports(self):
        A, B, C, D = self.abcd
        m, q = B.shape[1], C.shape[0]
        return ((Port("u", () if m == 1 else (m,), doc="input"),),
                (Port("y", () if q == 1 else (q,), doc="output"),))

    def start_state(self) -> np.ndarray:
        return np.broadcast_to(self.p.x_start, (self.abcd[0].shape[0],)).astype(float).copy()

    def y(self, x, u):
        """C x + D u, a float for one output (without D, u may be None: not computed yet)."""
        A, B, C, D = self.abcd
        y = C @ x
        if self._direct:
            y = y + D @ np.atleast_1d(u)
        return float(y[0]) if y.size == 1 and self.output_ports[0].shape == () else y


@register("continuous.StateSpace")
class StateSpace(LinearSystem):
    """dx/dt = A x + B u, y = C x + D u (u and y vectors, or scalars for one column/row)."""

    params = (Param("A", "array", doc="state matrix (n x n)"),
              Param("B", "array", doc="input matrix (n x m)"),
              Param("C", "array", doc="output matrix (p x n)"),
              Param("D", "array", 0.0, "feedthrough matrix (p x m), 0 for none"),
              Param("x_start", "array", 0.0, "start state"))

    def __init__(self, name, p):
        self.set_matrices(p.A, p.B, p.C, p.D)
        super().__init__(name, p)

    def initial_continuous_state(self):
        return self.start_state()

    def output(self, t, u, x, s):
        return (self.y(x, u.u),)

    def derivative(self, t, u, x, s):
        A, B, C, D = self.abcd
        return A @ x + B @ np.atleast_1d(u.u)


@register("continuous.TransferFunction")
class TransferFunction(StateSpace):
    """y/u = b(s)/a(s), coefficients in descending powers of s (scalar in, scalar out)."""

    params = (Param("b", "array", doc="numerator coefficients"),
              Param("a", "array", doc="denominator coefficients"),
              Param("x_start", "array", 0.0, "start state"))

    def __init__(self, name, p):
        self.set_transfer_function(p.b, p.a)
        Block.__init__(self, name, p)


#: The parameters every PID shares (continuous.PID, discrete.PID).
PID_PARAMS = (Param("Kp", "float", 1.0, "proportional gain"),
              Param("Ki", "float", 0.0, "integral gain", "1/s"),
              Param("Kd", "float", 0.0, "derivative gain", "s"),
              Param("N", "float", 100.0, "derivative filter: the derivative acts below N rad/s", "rad/s",
                    bounds=(1e-9, None)),
              Param("b", "float", 1.0, "set-point weight of the proportional term"),
              Param("c", "float", 1.0, "set-point weight of the derivative term"),
              Param("y_min", "float", -np.inf, "lower output limit"),
              Param("y_max", "float", np.inf, "upper output limit"),
              Param("anti_windup", "str", "back_calculation", "how the integral stops winding up",
                    choices=("back_calculation", "clamping", "none")),
              Param("Tt", "float", 1.0, "tracking time constant of back-calculation (and of manual mode)", "s",
                    bounds=(1e-9, None)))


def pid_integral_rate(p, e: float, v: float, y: float) -> float:
    """dI/dt of a PID with error e, unlimited output v and limited output y, by its
    anti-windup scheme: back-calculation adds (y - v)/Tt; clamping stops while the output
    is limited and e would drive it further; none integrates regardless."""
    if p.anti_windup == "back_calculation":
        return p.Ki * e + (y - v) / p.Tt
    if p.anti_windup == "clamping" and ((v > p.y_max and e > 0) or (v < p.y_min and e < 0)):
        return 0.0
    return p.Ki * e


@register("continuous.PID")
class PID(Block):
    """PID controller in the standard (Åström–Hägglund) form with set-point weights:
    v = Kp (b r - m) + I + Kd D, I' = Ki (r - m), D = s/(1 + s/N) (c r - m);
    y = v limited to [y_min, y_max].

    Anti-windup (``anti_windup``): ``back_calculation`` adds (y - v)/Tt to I', ``clamping``
    stops integrating while the output is limited and the error would drive it further,
    ``none`` integrates regardless. Bumpless transfer: while ``manual`` is above 0.5 the output
    is ``track`` and I follows it (at rate 1/Tt), so switching back does not jump."""

    params = PID_PARAMS + (Param("I_start", "float", 0.0, "integral term at t = 0"),)
    inputs = (Port("u_s", (), doc="set-point r"),
              Port("u_m", (), doc="measurement m"),
              Port("track", (), doc="output while manual (bumpless transfer)", default=0.0),
              Port("manual", (), doc="above 0.5: output track, the integral follows it (manual mode)", default=0.0))
    outputs = (Port("y", (), doc="control output, limited to [y_min, y_max]"),
               Port("i_term", (), doc="the integral term I (to watch it wind up)"))
    feedthrough = {"y": ("u_s", "u_m", "track", "manual")}

    def __init__(self, name, p):
        if p.y_min > p.y_max:
            raise ParamError(f"y_min ({p.y_min:g}) is above y_max ({p.y_max:g})")
        super().__init__(name, p)

    def initial_continuous_state(self):
        return np.array([self.p.I_start, 0.0])       # I, the derivative filter's state

    def _v(self, u, x):
        p = self.p
        r, m = u[0], u[1]
        return p.Kp * (p.b * r - m) + x[0] + p.Kd * p.N * (p.c * r - m - x[1])

    def output(self, t, u, x, s):
        if u[3] > 0.5:
            return (float(u[2]), float(x[0]))
        return (float(min(max(self._v(u, x), self.p.y_min), self.p.y_max)), float(x[0]))

    def derivative(self, t, u, x, s):
        p = self.p
        r, m = u[0], u[1]
        e = r - m
        v = self._v(u, x)
        y = min(max(v, p.y_min), p.y_max)
        if u[3] > 0.5:
            di = (u[2] - v) / p.Tt
        else:
            di = pid_integral_rate(p, e, v, y)
        return np.array([di, p.N * (p.c * r - m - x[1])])
