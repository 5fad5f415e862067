"""Gain design for a required settling time, from the bound T_c (37) of [1].

The bound is ``T_c = T_ob + gamma_c1 + gamma_c2``.  Lemma 1's integral scales
exactly in time: ``gamma(k alpha, k beta, p, g, 1) = gamma(alpha, beta, p, g, 1) / k``,
so multiplying ``alpha1, beta1, alpha2, beta2`` by ``kappa`` divides
``gamma_c1 + gamma_c2`` by ``kappa`` and leaves the exponents, eps and the
observer alone.  ``T_ob`` (14) is not a pure scaling of the gains (conditions
(16) involve delta), but it decreases monotonically when ``k1, k2, k3`` are all
multiplied by the same factor, so that factor is found by bisection.

References
----------
Lemma 1, Theorems 2-3, (14)-(16), (37) of [1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import _checks as C
from ._checks import InputTypeError, InputValueError
from .params import FTSCParams

__all__ = ["design_for_deadline", "Design"]


@dataclass(frozen=True)
class Design:
    """Result of :func:`design_for_deadline`."""

    params: FTSCParams
    deadline: float
    T_c: float
    T_ob: float
    controller_scale: float
    observer_scale: float

    def as_dict(self) -> dict:
        return {"deadline": self.deadline, "T_c": self.T_c, "T_ob": self.T_ob,
                "controller_scale": self.controller_scale, "observer_scale": self.observer_scale,
                "params": self.params.to_flat()}

    def controller(self, kind: str = "sync"):
        """The designed controller: ``"sync"`` (28) or ``"elementwise"`` (44) with the scaled gains."""
        from .controllers import table2_controller

        return table2_controller(kind, self.params)

    def verify(self, plant, n: int, radius: float, *, controller: str = "sync", T=None, dt=1e-4, **kw):
        """Monte Carlo check of the design on ``plant``: :func:`ftsc.montecarlo.run_montecarlo` with these gains.

        ``T`` defaults to the deadline rounded up to a multiple of ``dt`` (at least 1.1 x deadline).
        """
        from .montecarlo import run_montecarlo

        if T is None:
            dt = C.positive_number("dt", dt)
            T = math.ceil(1.1 * self.deadline / dt) * dt
        return run_montecarlo(plant, controller, self.params, n, radius, T=T, dt=dt, **kw)


def _scale_observer(p: FTSCParams, s: float) -> FTSCParams:
    o = p.observer
    return p.replace(k1=s * o.k1, k2=s * o.k2, k3=s * o.k3)


def _t_ob(p: FTSCParams, s: float) -> float:
    try:
        return _scale_observer(p, s).observer_bound().T_ob
    except ValueError:  # (16) fails at this scale
        return math.inf


def design_for_deadline(params: FTSCParams, deadline: float, *, observer_share: float = 0.25,
                        plant=None) -> Design:
    """Scale the gains of ``params`` so that the bound T_c (37) equals ``deadline``.

    The observer gets at most ``observer_share`` of the deadline: if its bound
    T_ob (14) is larger, ``k1, k2, k3`` are multiplied by a common factor (found by
    bisection) until ``T_ob = observer_share * deadline``; it is never slowed
    down.  Then ``alpha1, beta1, alpha2, beta2`` are multiplied by
    ``kappa = (gamma_c1 + gamma_c2) / (deadline - T_ob)`` (below 1 for a loose
    deadline), so that ``T_c = deadline`` exactly.  Exponents, eps, sigma and delta
    are kept.

    With ``plant``, the plant's declared sup ||dDelta/dt|| is checked against
    delta first (Assumption 1): a design for a disturbance the bound does not
    cover is refused.

    Raises
    ------
    InputValueError
        ``deadline`` not finite and > 0, ``observer_share`` not in (0, 1), or a
        plant whose disturbance the parameters do not bound.
    """
    if not isinstance(params, FTSCParams):
        raise InputTypeError(f"params must be FTSCParams (e.g. ftsc.table2()), got {params!r}")
    D = C.positive_number("deadline", deadline)
    share = C.positive_number("observer_share", observer_share)
    if not share < 1:
        raise InputValueError(f"observer_share must satisfy 0 < observer_share < 1, got {observer_share!r}")
    if plant is not None:
        params.check_plant(plant)
    cb = params.controller_bound()
    s_obs = 1.0
    p_obs = params
    target = share * D
    if cb.T_ob > target:  # speed the observer up to its share of the deadline
        lo, hi = 1.0, 2.0
        while _t_ob(params, hi) > target:
            hi *= 2.0
            if hi > 1e12:
                raise InputValueError(f"no observer gains reach T_ob = {target:g} s (deadline {D:g} s)")
        for _ in range(200):
            mid = math.sqrt(lo * hi)
            if _t_ob(params, mid) > target:
                lo = mid
            else:
                hi = mid
        s_obs = hi
        p_obs = _scale_observer(params, s_obs)
    T_ob = p_obs.observer_bound().T_ob
    kappa = (cb.gamma_c1 + cb.gamma_c2) / (D - T_ob)
    m, r = p_obs.manifold, p_obs.reaching
    out = p_obs.replace(alpha1=kappa * m.alpha1, beta1=kappa * m.beta1,
                        alpha2=kappa * r.alpha2, beta2=kappa * r.beta2)
    return Design(params=out, deadline=D, T_c=out.controller_bound().T_c, T_ob=T_ob,
                  controller_scale=kappa, observer_scale=s_obs)
