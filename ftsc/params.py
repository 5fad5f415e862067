"""Validated parameter sets of [1] and the Table 2 preset.

Every condition the paper states is checked once, at construction, and a
violation raises :class:`ValueError` naming the parameter, the condition (with
its equation number) and the offending values.  Nothing downstream re-checks.

Exponents are plain positive reals.  The paper writes them as ratios of odd
integers (after (24) and (28)) so that ``x^p`` is real for negative ``x``; here
``sig_c``/``sig_n`` are defined through absolute values and norms, so that form
is not needed (a fraction such as ``7/13`` is still accepted on the CLI).

References
----------
[1] Jiang, Ge, Ji, Li, "Time-synchronized control with the least upper bound of
    fixed settling time".  Table 2; (13), (16), (24), (28), (29), (36).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

__all__ = [
    "ObserverGains",
    "SlidingManifold",
    "ReachingLaw",
    "DisturbanceBounds",
    "FTSCParams",
    "table2",
    "TABLE2_SIGMA",
    "parse_number",
    "FLAT_NAMES",
]

#: sigma for which (49) gives T_c = 9.3019 s and (50) gives 19.2464 s with Table 2
#: (solved from the linear dependence of both bounds on sigma; sigma = 0.6485 and
#: 0.6486 reproduce both printed values to 4 decimals, 0.6484 and 0.6487 do not).
TABLE2_SIGMA = 0.6486


def parse_number(text) -> float:
    """Parse ``"0.5"``, ``"7/13"`` or ``"1e-4"`` into a float (``ValueError`` otherwise)."""
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        return float(text)
    s = str(text).strip()
    try:
        return float(s)
    except ValueError:
        pass
    try:
        return float(Fraction(s))
    except (ValueError, ZeroDivisionError):
        raise ValueError(f"not a number: {text!r} (write e.g. 0.5, 1e-4 or 7/13)") from None


# ---------------------------------------------------------------- checks ----
# Vectorised: they accept scalars or arrays and report the first offending value.


def _bad(ok, *arrays):
    """Values of ``arrays`` at the first place where ``ok`` is False (None if all ok)."""
    shape = np.broadcast_shapes(np.shape(ok), *(np.shape(a) for a in arrays))
    okb = np.broadcast_to(ok, shape)
    if okb.all():
        return None
    i = tuple(np.argwhere(~okb)[0])
    return [float(np.broadcast_to(np.asarray(a, float), shape)[i]) for a in arrays]


def _check_real(name: str, value):
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a real number, got {value!r}") from None
    bad = _bad(np.isfinite(arr), arr)
    if bad is not None:
        raise ValueError(f"{name} must be finite, got {name} = {bad[0]:g}")
    return arr


def check_positive(name: str, value, where: str):
    arr = _check_real(name, value)
    bad = _bad(arr > 0, arr)
    if bad is not None:
        raise ValueError(f"{name} = {bad[0]:.6g} must be > 0 ({where})")
    return arr


def check_nonnegative(name: str, value, where: str):
    arr = _check_real(name, value)
    bad = _bad(arr >= 0, arr)
    if bad is not None:
        raise ValueError(f"{name} = {bad[0]:.6g} must be >= 0 ({where})")
    return arr


def check_open_interval(name: str, value, lo: float, hi: float, where: str, lo_txt=None):
    arr = _check_real(name, value)
    bad = _bad((arr > lo) & (arr < hi), arr)
    if bad is not None:
        lo_s = lo_txt or f"{lo:g}"
        cond = f"{lo_s} < {name} < {hi:g}" if math.isfinite(hi) else f"{name} > {lo_s}"
        raise ValueError(f"{name} = {bad[0]:.6g} must satisfy {cond} ({where})")
    return arr


def observer_constants(k1, k3, delta):
    """M, m and h of (15); e is Euler's number (DESIGN.md errata 7)."""
    k1 = np.asarray(k1, float)
    M = np.asarray(k3, float) + delta
    m = np.asarray(k3, float) - delta
    h = 1.0 / k1 + np.cbrt(2.0 * math.e / (m * k1))
    return M, m, h


def check_observer_conditions(k1, k3, delta):
    """Conditions (16): k3 > delta and k1 > M h.  Returns (M, m, h)."""
    bad = _bad(np.asarray(k3) > np.asarray(delta), k3, delta)
    if bad is not None:
        raise ValueError(f"k3 = {bad[0]:.6g} must exceed delta = {bad[1]:.6g} (condition (16))")
    M, m, h = observer_constants(k1, k3, delta)
    bad = _bad(np.asarray(k1) > M * h, k1, M * h)
    if bad is not None:
        raise ValueError(
            f"k1 = {bad[0]:.6g} must exceed M*h = {bad[1]:.6g} (condition (16); "
            "M = k3 + delta, m = k3 - delta, h = 1/k1 + (2e/(m k1))^(1/3))"
        )
    return M, m, h


# ------------------------------------------------------------ dataclasses ----


def _scalar(name, value):
    arr = _check_real(name, value)
    if arr.ndim != 0:
        raise TypeError(f"{name} must be a scalar, got shape {arr.shape}")
    return float(arr)


@dataclass(frozen=True)
class ObserverGains:
    """Gains of the fixed-time disturbance observer (13): k1, k2, k3 > 0, lam > 1."""

    k1: float = 10.0
    k2: float = 50.0
    k3: float = 20.0
    lam: float = 11.0 / 9.0

    def __post_init__(self):
        for f in ("k1", "k2", "k3", "lam"):
            object.__setattr__(self, f, _scalar(f, getattr(self, f)))
        for f in ("k1", "k2", "k3"):
            check_positive(f, getattr(self, f), "observer gains of (13)")
        check_open_interval("lam", self.lam, 1.0, math.inf, "observer (13)")


@dataclass(frozen=True)
class SlidingManifold:
    """Sliding manifold (24)/(29): alpha1, beta1 > 0, 1/2 < p1 < 1, 1 < g1 < 4, eps > 0."""

    alpha1: float = 1.0
    beta1: float = 0.2
    p1: float = 7.0 / 13.0
    g1: float = 15.0 / 9.0
    eps: float = 1e-4

    def __post_init__(self):
        for f in ("alpha1", "beta1", "p1", "g1", "eps"):
            object.__setattr__(self, f, _scalar(f, getattr(self, f)))
        check_positive("alpha1", self.alpha1, "manifold (24)")
        check_positive("beta1", self.beta1, "manifold (24)")
        check_open_interval("p1", self.p1, 0.5, 1.0, "range after (36)", lo_txt="1/2")
        check_open_interval("g1", self.g1, 1.0, 4.0, "range after (36)")
        check_positive("eps", self.eps, "switching radius of (29)")


@dataclass(frozen=True)
class ReachingLaw:
    """Reaching law of (28): alpha2, beta2 > 0, 0 < p2 < 1 < g2."""

    alpha2: float = 5.0
    beta2: float = 0.2
    p2: float = 7.0 / 13.0
    g2: float = 15.0 / 9.0

    def __post_init__(self):
        for f in ("alpha2", "beta2", "p2", "g2"):
            object.__setattr__(self, f, _scalar(f, getattr(self, f)))
        check_positive("alpha2", self.alpha2, "reaching law (28)")
        check_positive("beta2", self.beta2, "reaching law (28)")
        check_open_interval("p2", self.p2, 0.0, 1.0, "after (28)")
        check_open_interval("g2", self.g2, 1.0, math.inf, "after (28)")


@dataclass(frozen=True)
class DisturbanceBounds:
    """Assumption 1: sigma bounds the initial disturbance-estimate error, delta bounds ||dDelta/dt||.

    In the proof of Theorem 2, sigma bounds the initial error of the disturbance
    estimate (T_ob0 <= sigma/m), not only ||Delta(0)|| (DESIGN.md errata 6).
    """

    sigma: float = TABLE2_SIGMA
    delta: float = 0.657

    def __post_init__(self):
        for f in ("sigma", "delta"):
            object.__setattr__(self, f, _scalar(f, getattr(self, f)))
        check_nonnegative("sigma", self.sigma, "Assumption 1")
        check_nonnegative("delta", self.delta, "Assumption 1")


#: flag / keyword names, after the paper's symbols, and the part that holds each.
FLAT_NAMES = {
    "k1": "observer", "k2": "observer", "k3": "observer", "lam": "observer",
    "alpha1": "manifold", "beta1": "manifold", "p1": "manifold", "g1": "manifold", "eps": "manifold",
    "alpha2": "reaching", "beta2": "reaching", "p2": "reaching", "g2": "reaching",
    "sigma": "disturbance", "delta": "disturbance",
}


@dataclass(frozen=True)
class FTSCParams:
    """All parameters of the observer-based FTSC loop, with the coupling conditions (16).

    Use :func:`table2` for the paper's preset and :meth:`replace` to override
    parameters by their paper symbols, e.g. ``table2().replace(k1=12)``.
    """

    observer: ObserverGains = dataclasses.field(default_factory=ObserverGains)
    manifold: SlidingManifold = dataclasses.field(default_factory=SlidingManifold)
    reaching: ReachingLaw = dataclasses.field(default_factory=ReachingLaw)
    disturbance: DisturbanceBounds = dataclasses.field(default_factory=DisturbanceBounds)

    def __post_init__(self):
        for f, cls in (("observer", ObserverGains), ("manifold", SlidingManifold),
                       ("reaching", ReachingLaw), ("disturbance", DisturbanceBounds)):
            if not isinstance(getattr(self, f), cls):
                raise TypeError(f"{f} must be a {cls.__name__}, got {type(getattr(self, f)).__name__}")
        check_observer_conditions(self.observer.k1, self.observer.k3, self.disturbance.delta)

    # -- flat access by the paper's symbols
    def to_flat(self) -> dict:
        out = {}
        for name, part in FLAT_NAMES.items():
            out[name] = getattr(getattr(self, part), name)
        return out

    @classmethod
    def from_flat(cls, **values) -> "FTSCParams":
        unknown = set(values) - set(FLAT_NAMES)
        if unknown:
            raise TypeError(f"unknown parameter(s): {', '.join(sorted(unknown))}; known: {', '.join(FLAT_NAMES)}")
        parts = {"observer": {}, "manifold": {}, "reaching": {}, "disturbance": {}}
        for name, v in values.items():
            parts[FLAT_NAMES[name]][name] = v
        return cls(
            observer=ObserverGains(**parts["observer"]),
            manifold=SlidingManifold(**parts["manifold"]),
            reaching=ReachingLaw(**parts["reaching"]),
            disturbance=DisturbanceBounds(**parts["disturbance"]),
        )

    def replace(self, **overrides) -> "FTSCParams":
        flat = self.to_flat()
        unknown = set(overrides) - set(FLAT_NAMES)
        if unknown:
            raise TypeError(f"unknown parameter(s): {', '.join(sorted(unknown))}; known: {', '.join(FLAT_NAMES)}")
        flat.update({k: v for k, v in overrides.items() if v is not None})
        return FTSCParams.from_flat(**flat)

    # -- bounds
    def observer_bound(self):
        from .bounds import observer_bound
        return observer_bound(**self._kw("observer", "disturbance"))

    def controller_bound(self):
        from .bounds import controller_bound
        return controller_bound(**self._kw("observer", "disturbance", "manifold", "reaching"))

    def classical_controller_bound(self, **kw):
        from .bounds import classical_controller_bound
        return classical_controller_bound(**self._kw("observer", "disturbance", "manifold", "reaching"), **kw)

    def _kw(self, *parts):
        flat = self.to_flat()
        return {k: v for k, v in flat.items() if FLAT_NAMES[k] in parts and k != "eps"}


def table2(sigma: float = TABLE2_SIGMA) -> FTSCParams:
    """The simulation parameters of Table 2 of [1].

    theta = 1e-4 of Table 2 is the switching radius eps of (29)/(45); sigma is not
    given by the paper, and defaults to :data:`TABLE2_SIGMA`, the value for which
    (49) and (50) give the printed 9.3019 s and 19.2464 s.
    """
    return FTSCParams(disturbance=DisturbanceBounds(sigma=sigma, delta=0.657))
