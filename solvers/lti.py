"""Linear time-invariant models: what a linearised diagram is, and what a control course
asks of it — poles and zeros, DC gain, frequency response, stability margins, step
response, sampling, and python-control interop.

Continuous time: x' = A x + B u, y = C x + D u. Discrete time (``dt`` = the period):
x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k]. Everything is computed here with numpy
and scipy; python-control is the cross-check in tests and an optional interop target
(:meth:`StateSpace.to_control`), never needed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq


@dataclass
class StateSpace:
    """An LTI model with named states, inputs and outputs."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float | None = None
    state_names: list[str] = field(default_factory=list)
    input_names: list[str] = field(default_factory=list)
    output_names: list[str] = field(default_factory=list)

    def __post_init__(self):
        n = np.asarray(self.A).shape[0] if np.size(self.A) else 0
        self.A = np.asarray(self.A, float).reshape(n, n)
        self.B = np.asarray(self.B, float).reshape(n, -1) if n else np.asarray(self.B, float).reshape(0, np.shape(self.D)[1] if np.ndim(self.D) == 2 else 1)
        self.D = np.atleast_2d(np.asarray(self.D, float))
        self.C = np.asarray(self.C, float).reshape(self.D.shape[0], n)
        if self.B.shape[1] != self.D.shape[1]:
            raise ValueError(f"B has {self.B.shape[1]} inputs, D has {self.D.shape[1]}")
        self.state_names = list(self.state_names) or [f"x{i}" for i in range(n)]
        self.input_names = list(self.input_names) or [f"u{i}" for i in range(self.n_inputs)]
        self.output_names = list(self.output_names) or [f"y{i}" for i in range(self.n_outputs)]

    # ---- sizes ----------------------------------------------------------------------------
    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        return self.D.shape[1]

    @property
    def n_outputs(self) -> int:
        return self.D.shape[0]

    @property
    def is_discrete(self) -> bool:
        return self.dt is not None

    # ---- figures ----------------------------------------------------------------------------
    def poles(self) -> np.ndarray:
        """Eigenvalues of A, sorted by real part then imaginary part."""
        return _sorted(np.linalg.eigvals(self.A)) if self.n_states else np.zeros(0, complex)

    def zeros(self) -> np.ndarray:
        """Transmission zeros: the finite generalised eigenvalues of the Rosenbrock pencil
        [[A, B], [C, D]] - s [[I, 0], [0, 0]] (square systems)."""
        n, m, p = self.n_states, self.n_inputs, self.n_outputs
        if m != p:
            raise ValueError("zeros() needs as many inputs as outputs")
        M = np.block([[self.A, self.B], [self.C, self.D]])
        N = np.zeros_like(M)
        N[:n, :n] = np.eye(n)
        w = sla.eigvals(M, N)
        w = w[np.isfinite(w)]
        return _sorted(w[np.abs(w) < 1e12])

    def dcgain(self) -> np.ndarray:
        """The steady-state gain: G(0) (continuous) or G(1) (discrete); inf where a pole
        sits at s = 0 (z = 1)."""
        s = 1.0 if self.is_discrete else 0.0
        try:
            return self.evaluate(s).real
        except np.linalg.LinAlgError:
            return np.full((self.n_outputs, self.n_inputs), np.inf)

    def evaluate(self, s: complex) -> np.ndarray:
        """G(s) = C (s I - A)^-1 B + D, an (outputs, inputs) complex array."""
        n = self.n_states
        if n == 0:
            return self.D.astype(complex)
        X = np.linalg.solve(s * np.eye(n) - self.A, self.B.astype(complex))
        if not np.all(np.isfinite(X)):
            raise np.linalg.LinAlgError("singular")
        return self.C @ X + self.D

    def frequency_response(self, omega) -> np.ndarray:
        """G at s = j omega (continuous) or z = exp(j omega dt) (discrete): (len(omega),
        outputs, inputs)."""
        omega = np.asarray(omega, float)
        pts = np.exp(1j * omega * self.dt) if self.is_discrete else 1j * omega
        return np.array([self.evaluate(s) for s in pts])

    def transfer_function(self, output: int = 0, input: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Numerator and denominator coefficients (highest power first) of one channel."""
        from scipy.signal import ss2tf
        if self.n_states == 0:
            return np.array([self.D[output, input]]), np.array([1.0])
        num, den = ss2tf(self.A, self.B, self.C, self.D, input=input)
        return np.trim_zeros(num[output], "f") if np.any(num[output]) else np.array([0.0]), den

    def damping(self) -> list[dict]:
        """Natural frequency and damping ratio of each pole (continuous, or of the
        equivalent continuous pole log(z)/dt)."""
        out = []
        for p in self.poles():
            s = np.log(p) / self.dt if self.is_discrete else p
            wn = abs(s)
            out.append({"pole": complex(p), "wn": float(wn), "zeta": float(-s.real / wn) if wn > 0 else 1.0})
        return out

    def modes(self, output: int = 0, input: int = 0) -> list[dict]:
        """The poles ranked by how much of the step response from ``input`` to ``output``
        each carries: its residue r = (C v)(w* B)/(w* v) over |s| (|1 - z| discrete), so
        that the modes a state vector holds but this channel cannot see come last. Each:
        ``pole``, the equivalent continuous pole ``s``, ``weight``."""
        import scipy.linalg as sla
        if self.n_states == 0:
            return []
        z, W, V = sla.eig(self.A, left=True, right=True)
        out = []
        for i, p in enumerate(z):
            r = (self.C[output] @ V[:, i]) * (W[:, i].conj() @ self.B[:, input]) / (W[:, i].conj() @ V[:, i])
            if self.is_discrete:
                s = np.log(complex(p)) / self.dt if p != 0 else complex(-np.inf)
                weight = abs(r) / max(abs(1 - p), 1e-300)
            else:
                s, weight = complex(p), abs(r) / max(abs(p), 1e-300)
            out.append({"pole": complex(p), "s": complex(s), "weight": float(weight)})
        return sorted(out, key=lambda m: -m["weight"])

    # ---- transformations ---------------------------------------------------------------------
    def sample(self, period: float) -> StateSpace:
        """The zero-order-hold discretisation at ``period`` (exact for piecewise-constant
        inputs): [[Ad, Bd], [0, I]] = expm([[A, B], [0, 0]] period)."""
        if self.is_discrete:
            raise ValueError("the model is already discrete")
        n, m = self.n_states, self.n_inputs
        M = np.zeros((n + m, n + m))
        M[:n, :n], M[:n, n:] = self.A, self.B
        E = sla.expm(M * period)
        return StateSpace(E[:n, :n], E[:n, n:], self.C, self.D, float(period),
                          self.state_names, self.input_names, self.output_names)

    def feedback(self, sign: float = -1.0) -> StateSpace:
        """The loop closed from every output to the input of the same index: u = r + sign y."""
        if self.n_inputs != self.n_outputs:
            raise ValueError("feedback() needs as many inputs as outputs")
        K = np.linalg.inv(np.eye(self.n_outputs) - sign * self.D)
        A = self.A + sign * self.B @ K @ self.C
        B = self.B @ (np.eye(self.n_inputs) + sign * K @ self.D)
        return StateSpace(A, B, K @ self.C, K @ self.D, self.dt,
                          self.state_names, self.input_names, self.output_names)

    def step_response(self, t, input: int = 0) -> np.ndarray:
        """The response of every output to a unit step on one input at t = 0, from x = 0,
        at the times t (exact: the ZOH discretisation between samples), (len(t), outputs)."""
        t = np.asarray(t, float)
        n = self.n_states
        y = np.zeros((len(t), self.n_outputs))
        if self.is_discrete:
            x = np.zeros(n)
            k_of = np.floor(t / self.dt + 1e-9).astype(int)
            ys, x = [], np.zeros(n)
            for _k in range(int(k_of.max()) + 1 if len(t) else 0):
                ys.append(self.C @ x + self.D[:, input])
                x = self.A @ x + self.B[:, input]
            return np.array([ys[k] for k in k_of]) if ys else y
        x = np.zeros(n)
        prev = 0.0
        for i, ti in enumerate(t):
            h = ti - prev
            if h > 0 and n:
                Ad = self.sample(h) if h > 0 else None
                x = Ad.A @ x + Ad.B[:, input]
            prev = ti
            y[i] = self.C @ x + self.D[:, input]
        return y

    def to_control(self):
        """The same model as a python-control ``StateSpace`` (``pip install control``)."""
        try:
            import control
        except ImportError:
            raise ImportError("to_control() needs python-control: pip install 'gaitflow[control]'") from None
        kw = {} if self.dt is None else {"dt": self.dt}
        return control.ss(self.A, self.B, self.C, self.D, **kw)

    @classmethod
    def from_control(cls, system) -> StateSpace:
        """A python-control ``StateSpace`` or ``TransferFunction`` as a StateSpace."""
        import control
        ss = control.ss(system)
        dt = None if not ss.dt else float(ss.dt)
        return cls(np.asarray(ss.A), np.asarray(ss.B), np.asarray(ss.C), np.asarray(ss.D), dt)

    # ---- display -----------------------------------------------------------------------------
    def __repr__(self) -> str:
        kind = f"discrete, dt={self.dt:g} s" if self.is_discrete else "continuous"
        return (f"StateSpace({kind}: {self.n_states} states {self.state_names}, "
                f"inputs {self.input_names}, outputs {self.output_names})")

    def _repr_html_(self) -> str:   # Jupyter
        def table(name, M, rows, cols):
            head = "".join(f"<th>{c}</th>" for c in cols)
            body = "".join(f"<tr><th>{r}</th>" + "".join(f"<td>{v:.6g}</td>" for v in row) + "</tr>"
                           for r, row in zip(rows, M))
            return f"<b>{name}</b><table><tr><th></th>{head}</tr>{body}</table>"
        poles = ", ".join(f"{p:.5g}" for p in self.poles())
        return (f"<div><p>{self!r}</p><p>poles: {poles}</p>"
                + table("A", self.A, self.state_names, self.state_names)
                + table("B", self.B, self.state_names, self.input_names)
                + table("C", self.C, self.output_names, self.state_names)
                + table("D", self.D, self.output_names, self.input_names) + "</div>")

    def as_dict(self) -> dict:
        """Plain data (JSON): the matrices, names, period, poles and zeros."""
        def cplx(z):
            return [[float(v.real), float(v.imag)] for v in z]
        out = {"A": self.A.tolist(), "B": self.B.tolist(), "C": self.C.tolist(), "D": self.D.tolist(),
               "dt": self.dt, "states": self.state_names, "inputs": self.input_names,
               "outputs": self.output_names, "poles": cplx(self.poles())}
        if self.n_inputs == self.n_outputs:
            out["zeros"] = cplx(self.zeros())
        return out


def _sorted(z: np.ndarray) -> np.ndarray:
    z = np.asarray(z, complex)
    return z[np.lexsort((z.imag, z.real))]


def as_block(system) -> tuple[str, dict]:
    """The block type and parameters that put an LTI model into a diagram: a
    :class:`StateSpace`, or a python-control ``StateSpace`` or ``TransferFunction``
    (``continuous.StateSpace``; ``discrete.StateSpace`` at the model's period)::

        type_name, params = as_block(control.tf([1], [1, 0.5, 2]))
        builder.add("plant", type_name, **params)
    """
    if not isinstance(system, StateSpace):
        system = StateSpace.from_control(system)
    params = {"A": system.A.tolist() or [[0.0]], "B": system.B.tolist() or [[0.0]],
              "C": system.C.tolist() or [[0.0]], "D": system.D.tolist()}
    if system.n_states == 0:   # a pure gain: one inert state keeps the block regular
        params.update(A=[[0.0]], B=[[0.0] * system.n_inputs], C=[[0.0]] * system.n_outputs)
    if system.is_discrete:
        return "discrete.StateSpace", {**params, "period": float(system.dt)}
    return "continuous.StateSpace", params


# ---- stability margins ------------------------------------------------------------------------
@dataclass
class Margins:
    """Gain and phase margins of a loop transfer function L (the loop is 1 + L = 0).

    ``gain_margin`` is a factor (inf when the phase never crosses -180 deg), at the phase
    crossover ``phase_crossover`` (rad/s); ``phase_margin`` in degrees at the gain
    crossover ``gain_crossover`` (rad/s; inf margin when |L| never crosses 1)."""

    gain_margin: float
    phase_margin: float
    phase_crossover: float
    gain_crossover: float

    @property
    def gain_margin_db(self) -> float:
        return 20 * math.log10(self.gain_margin) if 0 < self.gain_margin < math.inf else math.inf

    def as_dict(self) -> dict:
        def f(v):
            return None if not math.isfinite(v) else float(v)
        return {"gain_margin": f(self.gain_margin), "gain_margin_db": f(self.gain_margin_db),
                "phase_margin_deg": f(self.phase_margin), "phase_crossover_rad_s": f(self.phase_crossover),
                "gain_crossover_rad_s": f(self.gain_crossover)}


def frequency_grid(system: StateSpace, n: int = 2000) -> np.ndarray:
    """A log-spaced grid two decades either side of the poles' and zeros' frequencies."""
    corners = [abs(p) for p in system.poles() if abs(p) > 1e-9]
    if system.n_inputs == system.n_outputs:
        corners += [abs(z) for z in system.zeros() if abs(z) > 1e-9]
    if system.is_discrete:
        corners = [abs(np.log(complex(c))) / system.dt for c in corners if abs(np.log(complex(c))) > 1e-9]
    lo = min(corners) / 100 if corners else 1e-2
    hi = max(corners) * 100 if corners else 1e2
    if system.is_discrete:
        hi = min(hi, math.pi / system.dt)
    return np.logspace(math.log10(lo), math.log10(hi), n)


def margins(loop: StateSpace, omega=None) -> Margins:
    """Stability margins of a SISO loop: the smallest gain margin over the phase crossovers
    (Im L = 0, Re L < 0) and the smallest phase margin over the gain crossovers (|L| = 1),
    each crossing refined by root finding between grid points."""
    if loop.n_inputs != 1 or loop.n_outputs != 1:
        raise ValueError("margins() needs a single-input single-output loop")
    w = frequency_grid(loop, 4000) if omega is None else np.asarray(omega, float)

    def L(x):
        return complex(loop.frequency_response([x])[0, 0, 0])

    vals = np.array([L(x) for x in w])
    gm, w_pc = math.inf, math.nan
    im = vals.imag
    for k in np.flatnonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0):
        wc = brentq(lambda x: L(x).imag, w[k], w[k + 1], xtol=1e-12)
        val = L(wc)
        if val.real < 0:
            g = 1.0 / abs(val)
            if g < gm:
                gm, w_pc = g, wc
    pm, w_gc = math.inf, math.nan
    mag = np.abs(vals) - 1.0
    for k in np.flatnonzero(np.sign(mag[:-1]) * np.sign(mag[1:]) < 0):
        wc = brentq(lambda x: abs(L(x)) - 1.0, w[k], w[k + 1], xtol=1e-12)
        phase = math.degrees(np.angle(L(wc)))       # (-180, 180]
        margin = (phase + 180.0) % 360.0
        margin = margin - 360.0 if margin > 180.0 else margin
        if abs(margin) < abs(pm):
            pm, w_gc = margin, wc
    return Margins(gm, pm, w_pc, w_gc)


def unwrapped_phase_deg(response: np.ndarray) -> np.ndarray:
    """The phase of a frequency response in degrees, unwrapped, starting in (-360, 0] for
    a loop that starts with a negative or integrating phase."""
    return np.degrees(np.unwrap(np.angle(response)))
