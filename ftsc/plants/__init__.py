"""Second-order affine plants (7) and disturbance signals.

.. math::  \\dot x_1 = x_2,\\quad \\dot x_2 = f_0(x_1, x_2, t) + G_0(x_1, x_2, t) u + \\Delta(t)

A plant is three functions with one in-place calling convention::

    f0(x1, x2, t, p, out)        # writes f0 into out, shape (n,)
    G0(x1, x2, t, p, out)        # writes G0 into out, shape (n, n)
    disturbance(t, p, out)       # writes Delta(t) into out, shape (n,)
    disturbance(x1, x2, t, p, out)   # or: a disturbance that depends on the state too

(e.g. a disturbance torque tau_d(t) acting through M(q)^-1 on an arm, or an
unmodelled part of the dynamics)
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

from .. import _checks as C
from .._callcheck import _n_params, check_out_function
from .._checks import InputTypeError, InputValueError
from .._jit import is_compiled, njit_leaf

__all__ = [
    "AffinePlant",
    "SinusoidalDisturbance",
    "linear_plant",
    "table2_plant",
    "table2_disturbance",
    "is_compiled",
]

# (is_compiled lives in ftsc._jit; re-exported here for plant authors)


# ------------------------------------------------------------ built-ins


@njit_leaf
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


#: built-in plant functions and their integer codes in the built-in loop (see ftsc._kernel)
BUILTIN_F0 = {_diag_f0: 0, _linear_f0: 1}
BUILTIN_G0 = {_const_G0: 0}
BUILTIN_DIST = {_sinusoid: 0}

#: number of parameters each built-in reads, for a plant of dimension n
_BUILTIN_PARAMS = {
    _diag_f0: lambda n: 3 * n,
    _linear_f0: lambda n: 2 * n * n + n,
    _const_G0: lambda n: n * n,
    _sinusoid: lambda n: 4 * n,
}


# ------------------------------------------------------------ disturbance


@dataclass(frozen=True)
class SinusoidalDisturbance:
    """Delta_i(t) = offset_i + amplitude_i sin(omega_i t + phase_i).

    Its Assumption-1 constants are exact: ``||Delta(0)||`` and
    ``sup ||dDelta/dt|| <= ||amplitude * omega||``.

    Parameters
    ----------
    offset, amplitude, omega, phase : array_like, shape (n,) or (1,)
        Per-component constants (length-1 arrays broadcast to n).

    Raises
    ------
    ValueError
        Arrays of different lengths, or non-finite values.
    """

    offset: np.ndarray
    amplitude: np.ndarray
    omega: np.ndarray
    phase: np.ndarray

    def __post_init__(self):
        names = ("offset", "amplitude", "omega", "phase")
        arrs = [np.atleast_1d(C.real(f"disturbance {f}", getattr(self, f))) for f in names]
        n = max(a.shape[0] for a in arrs)
        for name, a in zip(names, arrs):
            if a.ndim != 1 or a.shape[0] not in (1, n):
                raise InputValueError(f"disturbance {name} must have length 1 or {n}, got shape {a.shape}")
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
        """``||Delta(0)||``: sigma of Assumption 1 when the observer starts from z1(0) = 0."""
        return float(np.linalg.norm(self(0.0)))


def table2_disturbance() -> SinusoidalDisturbance:
    """Delta(t) = [2, 3 sin(0.02 pi t), 4 sin(0.05 pi t + pi/2)] of Table 2.

    Returns
    -------
    SinusoidalDisturbance
        ``offset = [2, 0, 0]``, ``amplitude = [0, 3, 4]``, ``omega = [0, 0.02 pi, 0.05 pi]``,
        ``phase = [0, 0, pi/2]``.
    """
    return SinusoidalDisturbance(
        offset=np.array([2.0, 0.0, 0.0]),
        amplitude=np.array([0.0, 3.0, 4.0]),
        omega=np.array([0.0, 0.02 * math.pi, 0.05 * math.pi]),
        phase=np.array([0.0, 0.0, math.pi / 2]),
    )


# ------------------------------------------------------------ plant


_RETURNING_HINT = "for a function that returns its value, build the plant with AffinePlant.from_functions"


def disturbance_takes_state(fn) -> bool:
    """True for a disturbance ``d(x1, x2, t, p, out)`` (5 arguments), False for ``d(t, p, out)``."""
    return _n_params(fn) == 5


@dataclass(frozen=True)
class AffinePlant:
    """The second-order affine plant (7) in dimension n.

    Parameters
    ----------
    n : int
        Dimension of x1 (and x2, u).
    f0, G0 : callables ``f(x1, x2, t, p, out)``
        Known drift and input matrix, writing into ``out`` (shape (n,) and (n, n)).
        Compile them with ``numba.njit(cache=True)`` for full speed and a loop
        that is compiled once and loaded from disk in later processes.
    disturbance : callable ``d(t, p, out)`` or ``d(x1, x2, t, p, out)``
        The unknown Delta (unknown to the controller; used only by the plant),
        a function of time, or of the state and time.
    f0_params, G0_params, disturbance_params : float arrays passed as ``p``.
    delta_bound : float or None
        delta of Assumption 1: a known bound on sup_t ||dDelta/dt||.  Monte Carlo
        and the deadline design refuse parameters whose delta is smaller; ``None``
        means "not declared" (nothing is checked).  ||Delta(0)|| is computed from
        the disturbance itself.
    name : str
    G0_constant : bool
        Declare that G0 does not depend on (x1, x2, t): it is then sampled once
        per run (and a diagonal G0 is inverted once).

    Raises
    ------
    InputValueError, InputTypeError
        A non-callable function, a dimension that is not a positive integer, or a
        built-in function with a parameter array of the wrong length.

    References
    ----------
    (7) and Assumption 1 of [1].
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
        object.__setattr__(self, "n", C.integer("plant dimension n", self.n, lo=1))
        for nm in ("f0", "G0", "disturbance"):
            if not callable(getattr(self, nm)):
                raise InputTypeError(f"plant {nm} must be callable, got {type(getattr(self, nm)).__name__}")
        nd = _n_params(self.disturbance)
        if nd not in (None, 3, 5):
            raise InputTypeError(
                f"plant disturbance must be disturbance(t, p, out) or disturbance(x1, x2, t, p, out), "
                f"writing into out; it takes {nd} arguments"
            )
        for nm in ("f0_params", "G0_params", "disturbance_params"):
            a = C.real(
                nm,
                np.atleast_1d(getattr(self, nm))
                if not isinstance(getattr(self, nm), (str, bytes))
                else getattr(self, nm),
            )
            if a.ndim != 1:
                raise InputValueError(f"{nm} must be a 1-D float array, got shape {a.shape}")
            object.__setattr__(self, nm, np.ascontiguousarray(a))
        for fn, nm in ((self.f0, "f0_params"), (self.G0, "G0_params"), (self.disturbance, "disturbance_params")):
            need = _BUILTIN_PARAMS.get(fn)
            if need is not None and getattr(self, nm).shape[0] != need(self.n):
                raise InputValueError(
                    f"{nm} of the built-in {fn.__name__.lstrip('_')} must have {need(self.n)} "
                    f"entries for n = {self.n}, got {getattr(self, nm).shape[0]}"
                )
        if self.delta_bound is not None:
            object.__setattr__(self, "delta_bound", C.nonnegative_number("delta_bound", self.delta_bound))
        if not isinstance(self.name, str):
            raise InputTypeError(f"plant name must be a string, got {self.name!r}")
        object.__setattr__(self, "G0_constant", C.boolean("G0_constant", self.G0_constant))

    def __repr__(self) -> str:
        def fname(f):
            py = getattr(f, "py_func", f)
            return getattr(py, "__qualname__", type(f).__name__) + (" [njit]" if is_compiled(f) else "")

        db = "not declared" if self.delta_bound is None else f"{self.delta_bound:.6g}"
        return (
            f"AffinePlant({self.name!r}, n={self.n}, f0={fname(self.f0)}, G0={fname(self.G0)}"
            f"{' (constant)' if self.G0_constant else ''}, disturbance={fname(self.disturbance)}, "
            f"sup||dDelta/dt|| {db})"
        )

    @property
    def compiled(self) -> bool:
        """True when f0, G0 and the disturbance are all Numba-compiled (or built-in)."""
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

    @property
    def disturbance_takes_state(self) -> bool:
        """True when the disturbance is ``d(x1, x2, t, p, out)`` (depends on the state)."""
        return disturbance_takes_state(self.disturbance)

    def eval_disturbance(self, t, x1=None, x2=None, p=None):
        """Delta at time t (and at the state (x1, x2), needed when the disturbance depends on it)."""
        out = np.empty(self.n)
        p = self.disturbance_params if p is None else p
        if self.disturbance_takes_state:
            if x1 is None or x2 is None:
                raise InputTypeError(f"plant {self.name!r}: the disturbance depends on the state; give x1 and x2")
            self.disturbance(np.ascontiguousarray(x1, float), np.ascontiguousarray(x2, float), float(t), p, out)
        else:
            self.disturbance(float(t), p, out)
        return out

    def initial_disturbance_norm(self, x1=None, x2=None) -> float:
        """||Delta(0)||: with z1(0) = 0 this is the initial estimate error sigma must bound (Assumption 1)."""
        return float(np.linalg.norm(self.eval_disturbance(0.0, x1, x2)))

    def check(self, x1=None, x2=None, t: float = 0.0, disturbance_params=None) -> None:
        """Call f0, G0 and the disturbance once at ``(x1, x2, t)`` and raise on the first problem.

        Reports, in one line naming the function: a wrong signature, a function
        that returns its value instead of writing ``out``, an output of the wrong
        shape (an index outside ``out``, or entries left unwritten), a non-finite
        output, or the exception the function raised.  Every driver calls this
        before its loop, at the run's initial state.
        """
        n = self.n
        x1 = np.linspace(0.3, 0.9, n) if x1 is None else np.ascontiguousarray(x1, float)
        x2 = np.linspace(-0.2, 0.4, n) if x2 is None else np.ascontiguousarray(x2, float)
        t = float(t)
        dp = self.disturbance_params if disturbance_params is None else disturbance_params
        check_out_function(
            self.f0,
            f"plant {self.name!r} f0",
            (x1.copy(), x2.copy(), t, self.f0_params, np.empty(n)),
            "f0(x1, x2, t, p, out)",
            _RETURNING_HINT,
        )
        check_out_function(
            self.G0,
            f"plant {self.name!r} G0",
            (x1.copy(), x2.copy(), t, self.G0_params, np.empty((n, n))),
            "G0(x1, x2, t, p, out)",
            _RETURNING_HINT,
        )
        if self.disturbance_takes_state:
            check_out_function(
                self.disturbance,
                f"plant {self.name!r} disturbance",
                (x1.copy(), x2.copy(), t, dp, np.empty(n)),
                "disturbance(x1, x2, t, p, out)",
                _RETURNING_HINT,
            )
        else:
            check_out_function(
                self.disturbance,
                f"plant {self.name!r} disturbance",
                (t, dp, np.empty(n)),
                "disturbance(t, p, out)",
                _RETURNING_HINT,
            )

    def with_disturbance(self, disturbance: SinusoidalDisturbance) -> AffinePlant:
        """The same f0 and G0 with another sinusoidal disturbance (its delta declared).

        Parameters
        ----------
        disturbance : SinusoidalDisturbance
            Of the plant's dimension.

        Returns
        -------
        AffinePlant
        """
        if not isinstance(disturbance, SinusoidalDisturbance):
            raise InputTypeError(f"disturbance must be a SinusoidalDisturbance, got {type(disturbance).__name__}")
        if disturbance.n != self.n:
            raise InputValueError(f"disturbance has {disturbance.n} components, plant has n = {self.n}")
        return AffinePlant(
            self.n,
            self.f0,
            self.G0,
            _sinusoid,
            self.f0_params,
            self.G0_params,
            disturbance.params,
            disturbance.derivative_bound(),
            self.name,
            self.G0_constant,
        )

    @classmethod
    def from_functions(cls, n, f0, G0, disturbance=None, *, delta_bound=None, name="python plant", G0_constant=False):
        """Plant from plain Python functions in the returning form.

        ``f0(x1, x2, t) -> (n,)``, ``G0(x1, x2, t) -> (n, n)``, ``disturbance(t) -> (n,)``
        or ``disturbance(x1, x2, t) -> (n,)`` (default zero).  Runs the simulator loop in Python: correct but slow
        (about 10-50 us per step); a returned value of the wrong shape stops the
        run with a message.
        """
        n = C.integer("plant dimension n", n, lo=1)
        for nm, f in (("f0", f0), ("G0", G0), ("disturbance", disturbance)):
            if f is not None and not callable(f):
                raise InputTypeError(f"{nm} must be callable, got {type(f).__name__}")
        if disturbance is None:

            def disturbance(t):
                return np.zeros(n)

        def _put(name, value, out):
            val = np.asarray(value, dtype=float)
            if val.shape != out.shape:
                raise InputValueError(f"{name} returned shape {val.shape}, expected {out.shape}")
            out[...] = val

        def f0_(x1, x2, t, p, out):
            _put("f0", f0(x1, x2, t), out)

        def G0_(x1, x2, t, p, out):
            _put("G0", G0(x1, x2, t), out)

        def d_state(x1, x2, t, p, out):
            _put("disturbance", disturbance(x1, x2, t), out)

        def d_time(t, p, out):
            _put("disturbance", disturbance(t), out)

        d_ = d_state if _n_params(disturbance) == 3 else d_time

        for wrapped, user in ((f0_, f0), (G0_, G0), (d_, disturbance)):
            wrapped.__qualname__ = getattr(user, "__qualname__", wrapped.__qualname__)
        return cls(n, f0_, G0_, d_, delta_bound=delta_bound, name=name, G0_constant=G0_constant)


def linear_plant(
    A1, A2=None, c=None, G0=None, disturbance: SinusoidalDisturbance | None = None, name="linear plant"
) -> AffinePlant:
    """Plant with ``f0 = A1 x1 + A2 x2 + c`` and constant ``G0`` (compiled, built-in).

    ``A1``/``A2`` may be scalars (times the identity), vectors (diagonal) or n x n
    matrices; ``G0`` defaults to the identity; the disturbance defaults to zero.
    The dimension n is taken from the first of A1, A2, c, G0 that is not a scalar.

    Parameters
    ----------
    A1, A2 : float, array_like (n,) or (n, n)
        The gains of ``x1`` and ``x2`` in f0 (``A2`` default 0).
    c : float or array_like (n,), optional
        Constant term of f0 (default 0).
    G0 : float, array_like (n,) or (n, n), optional
        Constant input matrix, invertible (default the identity).
    disturbance : SinusoidalDisturbance, optional
        Delta(t) (default zero); its Assumption-1 constants become the plant's.
    name : str, optional
        Name shown in results and messages.

    Returns
    -------
    AffinePlant
        A plant of the built-in compiled functions (it runs on every kernel, the
        vectorized batch kernel included when G0 is diagonal).

    Raises
    ------
    ValueError
        Shapes that disagree, a singular G0, or a disturbance of another dimension.
    """
    given = {"A1": A1, "A2": A2, "c": c, "G0": G0}
    arrs = {k: (None if v is None else C.real(k, v)) for k, v in given.items()}
    n = None
    for v in arrs.values():
        if v is not None and v.ndim >= 1:
            n = v.shape[0]
            break
    if n is None:
        n = disturbance.n if disturbance is not None else 1
    if n < 1:
        raise InputValueError(f"the plant dimension taken from A1, A2, c or G0 must be >= 1, got {n}")

    def mat(key, default):
        a = arrs[key]
        if a is None:
            return default * np.eye(n)
        if a.ndim == 0:
            return float(a) * np.eye(n)
        if a.ndim == 1:
            if a.shape != (n,):
                raise InputValueError(f"{key} must have length {n} (a diagonal), got shape {a.shape}")
            return np.diag(a)
        if a.shape != (n, n):
            raise InputValueError(f"{key} must have shape ({n}, {n}), got {a.shape}")
        return a

    M1, M2, Gm = mat("A1", 0.0), mat("A2", 0.0), mat("G0", 1.0)
    cv = np.zeros(n)
    if arrs["c"] is not None:
        if arrs["c"].shape not in ((), (n,)):
            raise InputValueError(f"c must be a scalar or have length {n}, got shape {arrs['c'].shape}")
        cv = np.broadcast_to(arrs["c"], (n,)).copy()
    if disturbance is None:
        disturbance = SinusoidalDisturbance(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))
    if not isinstance(disturbance, SinusoidalDisturbance):
        raise InputTypeError(f"disturbance must be a SinusoidalDisturbance, got {type(disturbance).__name__}")
    if disturbance.n != n:
        raise InputValueError(f"disturbance has {disturbance.n} components, plant has n = {n}")
    rank = np.linalg.matrix_rank(Gm)
    if rank < n:
        raise InputValueError(f"G0 must be invertible (G0 != 0 in (7)), got rank {rank} < n = {n}")
    if np.count_nonzero(M1 - np.diag(np.diag(M1))) == 0 and np.count_nonzero(M2 - np.diag(np.diag(M2))) == 0:
        f0, fp = _diag_f0, np.concatenate([np.diag(M1), np.diag(M2), cv])
    else:
        f0, fp = _linear_f0, np.concatenate([M1.ravel(), M2.ravel(), cv])
    return AffinePlant(
        n,
        f0,
        _const_G0,
        _sinusoid,
        fp,
        Gm.ravel().copy(),
        disturbance.params,
        disturbance.derivative_bound(),
        name,
        G0_constant=True,
    )


def table2_plant(disturbance: SinusoidalDisturbance | None = None, f0_gain: float = 5.0) -> AffinePlant:
    """The plant of Table 2: n = 3, f0 = 5 x1 ("f0 = 5x", read as 5 x1), G0 = 2 I, Delta of Table 2.

    Parameters
    ----------
    disturbance : SinusoidalDisturbance, optional
        Delta(t) (default :func:`table2_disturbance`).
    f0_gain : float, optional
        The gain of f0 = f0_gain x1 (default 5).

    Returns
    -------
    AffinePlant
        The plant (7) of Section 4 with n = 3.
    """
    return linear_plant(
        A1=f0_gain * np.ones(3),
        G0=2.0 * np.ones(3),
        disturbance=disturbance or table2_disturbance(),
        name="Table 2 plant",
    )
