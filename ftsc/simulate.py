"""Fixed-step closed-loop simulation of plant (7), observer (13) and a controller.

The controller is sampled every ``dt`` and held (zero-order hold), as on a
digital controller; plant and observer advance with the same fixed step, by
explicit Euler (default) or classical Runge-Kutta 4 with the control held.

References
----------
Section 4 of [1].
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from . import _kernel as K
from .controllers import ElementwiseController, SynchronizedController, _Controller
from .observer import observer_gains_array
from .params import ObserverGains, table2
from .plants import AffinePlant, table2_plant

__all__ = ["simulate", "SimulationResult", "METHODS"]

METHODS = {"euler": K.METHOD_EULER, "rk4": K.METHOD_RK4}
_STATUS = {K.STATUS_SUCCESS: "success", K.STATUS_DIVERGED: "diverged", K.STATUS_SINGULAR: "singular_G0"}
_FORMAT_VERSION = 1


@dataclass
class SimulationResult:
    """A closed-loop run.

    Attributes
    ----------
    t : (N,) saved times
    x1, x2, z0, z1, u, delta : (N, n) saved states, held control, observer
        states and the true disturbance at the saved times (``u[k]`` is the
        control held over the step that starts at ``t[k]``)
    energy, path_length : (N,) running integrals of ``||u||^2`` and ``||x2||``
        (exact for the held control; rectangle rule for the path length)
    status : ``"success"``, ``"diverged"`` or ``"singular_G0"``
    message : human-readable status
    t_fail : time of the failure (NaN on success)
    dt, method, save_every, controller : run settings
    meta : dict of JSON-able extras (parameters, plant name, ...)
    """

    t: np.ndarray
    x1: np.ndarray
    x2: np.ndarray
    z0: np.ndarray
    z1: np.ndarray
    u: np.ndarray
    delta: np.ndarray
    energy: np.ndarray
    path_length: np.ndarray
    status: str
    message: str
    t_fail: float
    dt: float
    method: str
    save_every: int
    controller: str
    meta: dict = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == "success"

    @property
    def n(self) -> int:
        return self.x1.shape[1]

    # ----------------------------------------------------------- metrics
    def settling_times(self, tol: float = 1e-4) -> np.ndarray:
        """Per-component settling time of x1 at ``tol`` (see :func:`ftsc.metrics.settling_times`)."""
        from .metrics import settling_times
        return settling_times(self.t, self.x1, tol)

    # ----------------------------------------------------------- storage
    _ARRAYS = ("t", "x1", "x2", "z0", "z1", "u", "delta", "energy", "path_length")

    def save(self, path) -> None:
        """Save to a compressed ``.npz`` (arrays plus a JSON header; lossless, no pickles)."""
        header = {k: getattr(self, k) for k in ("status", "message", "t_fail", "dt", "method",
                                                 "save_every", "controller", "meta")}
        header["format_version"] = _FORMAT_VERSION
        header["t_fail"] = None if math.isnan(self.t_fail) else self.t_fail
        np.savez_compressed(path, header=np.array(json.dumps(header)), **{k: getattr(self, k) for k in self._ARRAYS})

    @classmethod
    def load(cls, path) -> "SimulationResult":
        with np.load(path, allow_pickle=False) as z:
            header = json.loads(str(z["header"]))
            arrays = {k: z[k] for k in cls._ARRAYS}
        if header.get("format_version") != _FORMAT_VERSION:
            raise ValueError(f"{path}: unsupported result format {header.get('format_version')!r}")
        header.pop("format_version")
        header["t_fail"] = float("nan") if header["t_fail"] is None else header["t_fail"]
        return cls(**arrays, **header)


def _check_positive_number(name, v):
    if isinstance(v, bool):
        raise TypeError(f"{name} must be a number, got {v!r}")
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number, got {v!r}") from None
    if not math.isfinite(f) or f <= 0:
        raise ValueError(f"{name} must be finite and > 0, got {name} = {v!r}")
    return f


def _check_vec(name, v, n):
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be an array of numbers, got {v!r}") from None
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},) for a plant with n = {n}, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a}")
    return a


def _resolve(plant, controller, observer):
    if plant is None:
        plant = table2_plant()
    if not isinstance(plant, AffinePlant):
        raise TypeError(f"plant must be an AffinePlant, got {type(plant).__name__}")
    if controller is None or isinstance(controller, str):
        name = controller or "sync"
        kinds = {"sync": SynchronizedController, "elementwise": ElementwiseController}
        if name not in kinds:
            raise ValueError(f"controller must be one of {sorted(kinds)}, got {name!r}")
        controller = kinds[name].from_params(table2())
    if not isinstance(controller, _Controller):
        raise TypeError(f"controller must be a controller object or 'sync'/'elementwise', got {type(controller).__name__}")
    if observer is None:
        observer = table2().observer
    if observer is not False and not isinstance(observer, ObserverGains):
        raise TypeError(f"observer must be ObserverGains, False (ideal estimate) or None, got {type(observer).__name__}")
    return plant, controller, observer


def _check_horizon(T, dt, method):
    """Validate T, dt and method; returns (T, dt, number of steps)."""
    T = _check_positive_number("T", T)
    dt = _check_positive_number("dt", dt)
    if dt > T:
        raise ValueError(f"dt = {dt!r} must not exceed T = {T!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    return T, dt, _steps(T, dt)


def _steps(T, dt):
    N = T / dt
    Nr = round(N)
    if abs(N - Nr) > 1e-9 * max(1.0, N):
        raise ValueError(f"T = {T!r} must be an integer multiple of dt = {dt!r} (T/dt = {N!r})")
    return int(Nr)


def simulate(plant: AffinePlant | None = None, controller=None, observer=None, x1_0=None, x2_0=None, *,
             T: float, dt: float, z0_0=None, z1_0=None, method: str = "euler",
             save_every: int = 1) -> SimulationResult:
    """Simulate the closed loop of plant (7), observer (13) and a controller.

    Parameters
    ----------
    plant : AffinePlant, optional
        Default: the Table 2 plant.
    controller : SynchronizedController, ElementwiseController, ZeroInput, 'sync' or 'elementwise'
        Default ``'sync'`` with Table 2 gains.
    observer : ObserverGains or False, optional
        Observer gains (default Table 2).  ``False`` feeds the controller the true
        disturbance (an ideal estimate); z0 and z1 are then integrated with zero
        gains and play no part in the loop.
    x1_0, x2_0 : array_like, shape (n,)
        Initial state.
    T, dt : float
        Horizon and fixed step (T must be a multiple of dt).
    z0_0, z1_0 : array_like, optional
        Observer initial state; default ``z0(0) = x2(0)``, ``z1(0) = 0``.
    method : {'euler', 'rk4'}
        Integrator for plant and observer with the control held over the step.
    save_every : int
        Keep every ``save_every``-th step (the last step is always kept).

    Returns
    -------
    SimulationResult
        ``status`` is ``"diverged"`` (non-finite state or input) or
        ``"singular_G0"`` with ``t_fail`` and a message when the run stops early.

    References
    ----------
    (7), (13), (28), (44) of [1].
    """
    plant, controller, observer = _resolve(plant, controller, observer)
    n = plant.n
    if x1_0 is None or x2_0 is None:
        raise TypeError("simulate() needs x1_0 and x2_0")
    x1_0 = _check_vec("x1_0", x1_0, n)
    x2_0 = _check_vec("x2_0", x2_0, n)
    z0_0 = x2_0.copy() if z0_0 is None else _check_vec("z0_0", z0_0, n)
    z1_0 = np.zeros(n) if z1_0 is None else _check_vec("z1_0", z1_0, n)
    T, dt, N = _check_horizon(T, dt, method)
    if isinstance(save_every, bool) or not isinstance(save_every, (int, np.integer)) or save_every < 1:
        raise ValueError(f"save_every must be an integer >= 1, got {save_every!r}")
    save_k = np.arange(0, N + 1, save_every, dtype=np.int64)
    if save_k[-1] != N:
        save_k = np.append(save_k, N)
    ns = save_k.shape[0]
    T_out = np.empty(ns)
    Y_out = np.empty((ns, 4, n))
    U_out = np.empty((ns, n))
    D_out = np.empty((ns, n))
    E_out = np.empty(ns)
    L_out = np.empty(ns)
    y0 = np.stack([x1_0, x2_0, z0_0, z1_0])
    use_obs = observer is not False
    og = observer_gains_array(observer) if use_obs else np.array([0.0, 0.0, 0.0, 2.0])
    run, f0p, g0p, dp, code = K.kernel_for(plant, controller.law)
    cp = controller.cp if code is None else np.concatenate([controller.cp, [code]])
    status, kfail, nsaved = run(f0p, g0p, dp, cp, og, use_obs, bool(plant.G0_constant), y0, dt, N, METHODS[method],
                                save_k, T_out, Y_out, U_out, D_out, E_out, L_out,
                                np.full(n, np.inf), np.inf, np.empty(n + 1, np.int64), np.empty(2))
    status = int(status)
    t_fail = float("nan") if status == K.STATUS_SUCCESS else float(kfail) * dt
    msg = {K.STATUS_SUCCESS: f"reached T = {T:g} s in {N} steps of dt = {dt:g} s",
           K.STATUS_DIVERGED: f"stopped: non-finite state or input at t = {t_fail:.6g} s (step {kfail})",
           K.STATUS_SINGULAR: f"stopped: G0 is singular at t = {t_fail:.6g} s (step {kfail}); (7) needs G0 invertible"}[status]
    Y = Y_out[:nsaved]
    return SimulationResult(
        t=T_out[:nsaved].copy(), x1=Y[:, 0].copy(), x2=Y[:, 1].copy(), z0=Y[:, 2].copy(),
        z1=Y[:, 3].copy(), u=U_out[:nsaved].copy(), delta=D_out[:nsaved].copy(),
        energy=E_out[:nsaved].copy(), path_length=L_out[:nsaved].copy(), status=_STATUS[status], message=msg,
        t_fail=t_fail, dt=dt, method=method, save_every=int(save_every), controller=controller.name,
        meta={"plant": plant.name, "n": n, "T": T, "observer": (None if not use_obs else
              {"k1": observer.k1, "k2": observer.k2, "k3": observer.k3, "lam": observer.lam}),
              "controller_constants": controller.cp.tolist()},
    )
