"""Second-order affine plants (7) and disturbance signals.

.. math::  \\dot x_1 = x_2,\\quad \\dot x_2 = f_0(x_1, x_2, t) + G_0(x_1, x_2, t) u + \\Delta(t)

A plant is three functions with one in-place calling convention::

    f0(x1, x2, t, p, out)        # writes f0 into out, shape (n,)
    G0(x1, x2, t, p, out)        # writes G0 into out, shape (n, n)
    disturbance(t, p, out)       # writes Delta(t) into out, shape (n,)

where ``p`` is a float64 parameter array of the plant's choosing.  Functions
compiled with ``numba.njit`` run at full speed inside the compiled simulator;
plain Python functions are accepted too and run the same simulator loop in
Python (about 10-50 us per step).  :meth:`AffinePlant.from_functions` adapts
the friendlier returning form ``f0(x1, x2, t) -> array``.

References
----------
(7) and Table 2 of [1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba.core.registry import CPUDispatcher

from ._jit import njit_leaf

__all__ = [
    "AffinePlant",
    "SinusoidalDisturbance",
    "linear_plant",
    "table2_plant",
    "table2_disturbance",
    "is_compiled",
]


# ------------------------------------------------------------ built-ins


@njit_leaf(inline="always")
def _linear_f0(x1, x2, t, p, out):
    """f0 = A1 x1 + A2 x2 + c with p = [A1.ravel(), A2.ravel(), c]."""
    n = x1.shape[0]
    nn = n * n
    for i in range(n):
        acc = p[2 * nn + i]
        for j in range(n):
            acc += p[i * n + j] * x1[j] + p[nn + i * n + j] * x2[j]
        out[i] = acc


@njit_leaf(inline="always")
def _diag_f0(x1, x2, t, p, out):
    """f0 = a1 * x1 + a2 * x2 + c (diagonal, p = [a1(n), a2(n), c(n)])."""
    n = x1.shape[0]
    for i in range(n):
        out[i] = p[i] * x1[i] + p[n + i] * x2[i] + p[2 * n + i]


@njit_leaf(inline="always")
def _const_G0(x1, x2, t, p, out):
    """Constant G0 with p = G0.ravel()."""
    n = x1.shape[0]
    for i in range(n):
        for j in range(n):
            out[i, j] = p[i * n + j]


@njit_leaf(inline="always")
def _sinusoid(t, p, out):
    """Delta_i = c_i + a_i sin(w_i t + phi_i), p = [c, a, w, phi] (each length n)."""
    n = out.shape[0]
    for i in range(n):
        a = p[n + i]
        out[i] = p[i] + (a * math.sin(p[2 * n + i] * t + p[3 * n + i]) if a != 0.0 else 0.0)


#: built-in plant functions and their codes in the cached kernel (see ftsc._kernel)
BUILTIN_F0 = {_diag_f0: 0.0, _linear_f0: 1.0}
BUILTIN_G0 = {_const_G0: 0.0}
BUILTIN_DIST = {_sinusoid: 0.0}


def is_compiled(f) -> bool:
    """True for a ``numba.njit`` function (runs inside the compiled simulator)."""
    return isinstance(f, CPUDispatcher)


# ------------------------------------------------------------ disturbance


@dataclass(frozen=True)
class SinusoidalDisturbance:
    """Delta_i(t) = offset_i + amplitude_i sin(omega_i t + phase_i).

    Its Assumption-1 constants are exact: ``||Delta(0)||`` and
    ``sup ||dDelta/dt|| <= ||amplitude * omega||``.
    """

    offset: np.ndarray
    amplitude: np.ndarray
    omega: np.ndarray
    phase: np.ndarray

    def __post_init__(self):
        arrs = [np.atleast_1d(np.asarray(getattr(self, f), dtype=float)) for f in ("offset", "amplitude", "omega", "phase")]
        n = max(a.shape[0] for a in arrs)
        for name, a in zip(("offset", "amplitude", "omega", "phase"), arrs):
            if a.ndim != 1 or a.shape[0] not in (1, n):
                raise ValueError(f"disturbance {name} must have length 1 or {n}, got shape {a.shape}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"disturbance {name} must be finite, got {a}")
            object.__setattr__(self, name, np.broadcast_to(a, (n,)).copy())

    @property
    def n(self) -> int:
        return self.offset.shape[0]

    @property
    def params(self) -> np.ndarray:
        return np.concatenate([self.offset, self.amplitude, self.omega, self.phase])

    function = staticmethod(_sinusoid)

    def __call__(self, t) -> np.ndarray:
        out = np.empty(self.n)
        _sinusoid(float(t), self.params, out)
        return out

    def derivative_bound(self) -> float:
        """delta of Assumption 1: sup_t ||dDelta/dt|| (attained when all phases align; an upper bound)."""
        return float(np.linalg.norm(self.amplitude * self.omega))

    def initial_norm(self) -> float:
        return float(np.linalg.norm(self(0.0)))


def table2_disturbance() -> SinusoidalDisturbance:
    """Delta(t) = [2, 3 sin(0.02 pi t), 4 sin(0.05 pi t + pi/2)] of Table 2."""
    return SinusoidalDisturbance(offset=[2.0, 0.0, 0.0], amplitude=[0.0, 3.0, 4.0],
                                 omega=[0.0, 0.02 * math.pi, 0.05 * math.pi],
                                 phase=[0.0, 0.0, math.pi / 2])


# ------------------------------------------------------------ plant


@dataclass(frozen=True)
class AffinePlant:
    """The second-order affine plant (7) in dimension n.

    Parameters
    ----------
    n : int
        Dimension of x1 (and x2, u).
    f0, G0 : callables ``f(x1, x2, t, p, out)``
        Known drift and input matrix (numba.njit for full speed).
    disturbance : callable ``d(t, p, out)``
        The unknown Delta(t) (unknown to the controller; used only by the plant).
    f0_params, G0_params, disturbance_params : float arrays passed as ``p``.
    delta_bound : float or None
        A known bound on ||dDelta/dt|| (Assumption 1), if any.
    name : str
    G0_constant : bool
        Declare that G0 does not depend on (x1, x2, t): it is then sampled once
        per run (and a diagonal G0 is inverted once).
    """

    n: int
    f0: object
    G0: object
    disturbance: object
    f0_params: np.ndarray = field(default_factory=lambda: np.zeros(1))
    G0_params: np.ndarray = field(default_factory=lambda: np.zeros(1))
    disturbance_params: np.ndarray = field(default_factory=lambda: np.zeros(1))
    delta_bound: float | None = None
    name: str = "plant"
    G0_constant: bool = False

    def __post_init__(self):
        if isinstance(self.n, bool) or not isinstance(self.n, (int, np.integer)) or self.n < 1:
            raise ValueError(f"plant dimension n must be an integer >= 1, got {self.n!r}")
        object.__setattr__(self, "n", int(self.n))
        for nm in ("f0", "G0", "disturbance"):
            if not callable(getattr(self, nm)):
                raise TypeError(f"plant {nm} must be callable, got {type(getattr(self, nm)).__name__}")
        for nm in ("f0_params", "G0_params", "disturbance_params"):
            a = np.ascontiguousarray(np.atleast_1d(np.asarray(getattr(self, nm), dtype=float)))
            if a.ndim != 1:
                raise ValueError(f"{nm} must be a 1-D float array, got shape {a.shape}")
            object.__setattr__(self, nm, a)

    @property
    def compiled(self) -> bool:
        """True when f0, G0 and the disturbance are all Numba-compiled."""
        return all(is_compiled(f) for f in (self.f0, self.G0, self.disturbance))

    # convenience evaluations (Python level)
    def eval_f0(self, x1, x2, t=0.0):
        out = np.empty(self.n)
        self.f0(np.asarray(x1, float), np.asarray(x2, float), float(t), self.f0_params, out)
        return out

    def eval_G0(self, x1, x2, t=0.0):
        out = np.empty((self.n, self.n))
        self.G0(np.asarray(x1, float), np.asarray(x2, float), float(t), self.G0_params, out)
        return out

    def eval_disturbance(self, t):
        out = np.empty(self.n)
        self.disturbance(float(t), self.disturbance_params, out)
        return out

    def with_disturbance(self, disturbance: SinusoidalDisturbance) -> "AffinePlant":
        if disturbance.n != self.n:
            raise ValueError(f"disturbance has {disturbance.n} components, plant has n = {self.n}")
        return AffinePlant(self.n, self.f0, self.G0, _sinusoid, self.f0_params, self.G0_params,
                           disturbance.params, disturbance.derivative_bound(), self.name, self.G0_constant)

    @classmethod
    def from_functions(cls, n, f0, G0, disturbance=None, *, delta_bound=None, name="python plant"):
        """Plant from plain Python functions in the returning form.

        ``f0(x1, x2, t) -> (n,)``, ``G0(x1, x2, t) -> (n, n)``, ``disturbance(t) -> (n,)``
        (default zero).  Runs the simulator loop in Python: correct but slow.
        """
        if disturbance is None:
            def disturbance(t):
                return np.zeros(n)

        def f0_(x1, x2, t, p, out):
            out[:] = f0(x1, x2, t)

        def G0_(x1, x2, t, p, out):
            out[:, :] = G0(x1, x2, t)

        def d_(t, p, out):
            out[:] = disturbance(t)

        return cls(n, f0_, G0_, d_, delta_bound=delta_bound, name=name)


def linear_plant(A1, A2=None, c=None, G0=None, disturbance: SinusoidalDisturbance | None = None,
                 name="linear plant") -> AffinePlant:
    """Plant with ``f0 = A1 x1 + A2 x2 + c`` and constant ``G0`` (compiled).

    ``A1``/``A2`` may be scalars (times the identity), vectors (diagonal) or n x n
    matrices; ``G0`` defaults to the identity; the disturbance defaults to zero.
    """
    A1 = np.asarray(A1, dtype=float)
    n = None
    for a in (A1, A2, c, G0):
        if a is not None and np.ndim(a) >= 1:
            n = np.shape(a)[0]
            break
    if n is None:
        n = disturbance.n if disturbance is not None else 1
    def mat(a, default):
        if a is None:
            return default * np.eye(n)
        a = np.asarray(a, dtype=float)
        if a.ndim == 0:
            return float(a) * np.eye(n)
        if a.ndim == 1:
            if a.shape != (n,):
                raise ValueError(f"expected length {n}, got {a.shape}")
            return np.diag(a)
        if a.shape != (n, n):
            raise ValueError(f"expected shape ({n}, {n}), got {a.shape}")
        return a
    M1, M2, Gm = mat(A1, 0.0), mat(A2, 0.0), mat(G0, 1.0)
    cv = np.zeros(n) if c is None else np.broadcast_to(np.asarray(c, float), (n,))
    if disturbance is None:
        disturbance = SinusoidalDisturbance(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))
    if disturbance.n != n:
        raise ValueError(f"disturbance has {disturbance.n} components, plant has n = {n}")
    for nm, m in (("A1", M1), ("A2", M2), ("G0", Gm)):
        if not np.all(np.isfinite(m)):
            raise ValueError(f"{nm} must be finite")
    if np.linalg.matrix_rank(Gm) < n:
        raise ValueError(f"G0 must be invertible (G0 != 0 in (7)), got rank {np.linalg.matrix_rank(Gm)} < n = {n}")
    if np.count_nonzero(M1 - np.diag(np.diag(M1))) == 0 and np.count_nonzero(M2 - np.diag(np.diag(M2))) == 0:
        f0, fp = _diag_f0, np.concatenate([np.diag(M1), np.diag(M2), cv])
    else:
        f0, fp = _linear_f0, np.concatenate([M1.ravel(), M2.ravel(), cv])
    return AffinePlant(n, f0, _const_G0, _sinusoid, fp, Gm.ravel().copy(), disturbance.params,
                       disturbance.derivative_bound(), name, G0_constant=True)


def table2_plant(disturbance: SinusoidalDisturbance | None = None, f0_gain: float = 5.0) -> AffinePlant:
    """The plant of Table 2: n = 3, f0 = 5 x1 ("f0 = 5x", read as 5 x1), G0 = 2 I, Delta of Table 2."""
    return linear_plant(A1=f0_gain * np.ones(3), G0=2.0 * np.ones(3),
                        disturbance=disturbance or table2_disturbance(), name="Table 2 plant")
