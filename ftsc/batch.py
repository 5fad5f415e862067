"""Batch simulation: many trajectories of one closed loop, in parallel.

Each trajectory runs the very loop of :func:`ftsc.simulate` (``_run_source`` in
``ftsc._kernel``); trajectories are spread over the cores with Numba's
``prange``.  By default only per-trajectory metrics are kept (settling time per
component, spread, energy, path length, observer settling time, status);
decimated states can be kept for a subset.

References
----------
Theorem 3 of [1]: T_c (37) bounds the settling time for every initial state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from . import _kernel as K
from ._jit import njit, prange
from .observer import observer_gains_array
from .plants import AffinePlant
from .simulate import METHODS, SimulationResult, _check_horizon, _check_positive_number, _resolve, _STATUS

__all__ = ["simulate_batch", "BatchResult"]


RUN = None  # bound per variant by ftsc._kernel._clone


def _batch_source(f0p, g0p, DP, CP, og, use_obs, g0_const, Y0, dt, nsteps, method, tol, obs_tol,
                  slot, save_k, Tk, Yk, Uk, Dk, Ek, Lk, status, kfail, last_above, scalars):
    """Run trajectory b = 0..B-1 (in parallel); ``slot[b] >= 0`` keeps its decimated states."""
    B = Y0.shape[0]
    n = Y0.shape[2]
    no_k = np.empty(0, np.int64)
    for b in prange(B):
        dp = DP[b] if DP.shape[0] > 1 else DP[0]
        cp = CP[b] if CP.shape[0] > 1 else CP[0]
        m = slot[b]
        if m >= 0:
            st, kf, _ = RUN(f0p, g0p, dp, cp, og, use_obs, g0_const, Y0[b], dt, nsteps, method, save_k,
                            Tk[m], Yk[m], Uk[m], Dk[m], Ek[m], Lk[m], tol, obs_tol, last_above[b], scalars[b])
        else:
            st, kf, _ = RUN(f0p, g0p, dp, cp, og, use_obs, g0_const, Y0[b], dt, nsteps, method, no_k,
                            np.empty(0), np.empty((0, 4, n)), np.empty((0, n)), np.empty((0, n)),
                            np.empty(0), np.empty(0), tol, obs_tol, last_above[b], scalars[b])
        status[b] = st
        kfail[b] = kf


batch_builtin = njit(parallel=True)(K._clone(_batch_source, RUN=K.run_builtin))
_BATCH: dict = {}


def _batch_kernel(run):
    if run is K.run_builtin:
        return batch_builtin
    fn = _BATCH.get(run)
    if fn is None:
        if isinstance(run, numba.core.registry.CPUDispatcher):
            fn = numba.njit(parallel=True, error_model="numpy")(K._clone(_batch_source, RUN=run))
        else:  # interpreted plant: the same source, sequentially
            fn = K._clone(_batch_source, RUN=run, prange=range)
        _BATCH[run] = fn
    return fn


@dataclass
class BatchResult:
    """Per-trajectory outcomes of :func:`simulate_batch`.

    Attributes
    ----------
    settling_times : (B, n) first time after which |x1_i| <= tol until T (NaN: not settled by T)
    observer_settling_time : (B,) first time after which ||z1 - Delta|| <= observer_tol
    energy, path_length : (B,)
    status : (B,) array of "success" / "diverged" / "singular_G0"
    t_fail : (B,) time of failure (NaN on success)
    kept : dict index -> SimulationResult for the trajectories asked for with ``keep``
    """

    settling_times: np.ndarray
    observer_settling_time: np.ndarray
    energy: np.ndarray
    path_length: np.ndarray
    status: np.ndarray
    t_fail: np.ndarray
    tol: float
    observer_tol: float
    dt: float
    T: float
    kept: dict

    @property
    def settling_time(self) -> np.ndarray:
        """(B,) latest component settling time (NaN if any component did not settle)."""
        return self.settling_times.max(axis=1)

    @property
    def sync_spread(self) -> np.ndarray:
        """(B,) max - min of the component settling times at the absolute tolerance."""
        return self.settling_times.max(axis=1) - self.settling_times.min(axis=1)

    @property
    def diverged(self) -> np.ndarray:
        return self.status != "success"


def _times(last, nsteps, dt):
    t = (last.astype(float) + 1.0) * dt
    t[last < 0] = 0.0
    t[last >= nsteps] = np.nan
    return t


def simulate_batch(plant: AffinePlant | None = None, controller=None, observer=None, x1_0=None, x2_0=None, *,
                   T: float, dt: float, z0_0=None, z1_0=None, method: str = "euler", tol: float = 1e-4,
                   observer_tol: float = 1e-2, disturbance_params=None, controller_params=None,
                   keep=(), save_every: int = 100) -> BatchResult:
    """Simulate B trajectories of one closed loop in parallel.

    Parameters
    ----------
    plant, controller, observer, T, dt, method
        As for :func:`ftsc.simulate`.
    x1_0, x2_0 : array_like, shape (B, n)
        Initial states; ``z0_0``/``z1_0`` (B, n) default to x2_0 and 0.
    tol, observer_tol : float
        Tolerances of the per-trajectory settling times.
    disturbance_params : array_like, shape (B, L), optional
        Per-trajectory disturbance parameters (e.g. other phases), same layout as
        ``plant.disturbance_params``.
    controller_params : array_like, shape (B, Lc), optional
        Per-trajectory controller constants (``controller.cp`` layout).
    keep : sequence of int
        Trajectories whose states are kept, every ``save_every`` steps.

    Returns
    -------
    BatchResult
    """
    plant, controller, observer = _resolve(plant, controller, observer)
    n = plant.n
    X1 = _mat("x1_0", x1_0, n)
    B = X1.shape[0]
    X2 = _mat("x2_0", x2_0, n, B)
    Z0 = X2.copy() if z0_0 is None else _mat("z0_0", z0_0, n, B)
    Z1 = np.zeros((B, n)) if z1_0 is None else _mat("z1_0", z1_0, n, B)
    T, dt, N = _check_horizon(T, dt, method)
    tol = _check_positive_number("tol", tol)
    observer_tol = _check_positive_number("observer_tol", observer_tol)
    run, f0p, g0p, dp, code = K.kernel_for(plant, controller.law)
    DP = np.atleast_2d(np.asarray(dp, float)) if disturbance_params is None else _rows(
        "disturbance_params", disturbance_params, B, plant.disturbance_params.shape[0])
    if disturbance_params is not None and code is not None:
        DP = np.concatenate([DP, np.full((B, 1), dp[-1])], axis=1)
    cp0 = controller.cp
    CP = np.atleast_2d(cp0) if controller_params is None else _rows("controller_params", controller_params, B, cp0.shape[0])
    if code is not None:
        CP = np.concatenate([CP, np.full((CP.shape[0], 1), code)], axis=1)
    CP = np.ascontiguousarray(CP)
    DP = np.ascontiguousarray(DP)
    use_obs = observer is not False
    og = observer_gains_array(observer) if use_obs else np.array([0.0, 0.0, 0.0, 2.0])
    Y0 = np.ascontiguousarray(np.stack([X1, X2, Z0, Z1], axis=1))
    keep = [int(k) for k in keep]
    for k in keep:
        if not 0 <= k < B:
            raise ValueError(f"keep index {k} out of range for B = {B}")
    slot = np.full(B, -1, np.int64)
    for m, k in enumerate(keep):
        slot[k] = m
    save_k = np.arange(0, N + 1, save_every, dtype=np.int64)
    if save_k[-1] != N:
        save_k = np.append(save_k, N)
    nk, ns = len(keep), len(save_k)
    Tk, Yk = np.full((nk, ns), np.nan), np.full((nk, ns, 4, n), np.nan)
    Uk, Dk = np.full((nk, ns, n), np.nan), np.full((nk, ns, n), np.nan)
    Ek, Lk = np.full((nk, ns), np.nan), np.full((nk, ns), np.nan)
    status = np.empty(B, np.int64)
    kfail = np.empty(B, np.int64)
    last = np.empty((B, n + 1), np.int64)
    scal = np.empty((B, 2))
    _batch_kernel(run)(f0p, g0p, DP, CP, og, use_obs, bool(plant.G0_constant), Y0, dt, N, METHODS[method], np.full(n, tol), observer_tol,
                       slot, save_k, Tk, Yk, Uk, Dk, Ek, Lk, status, kfail, last, scal)
    st = _times(last[:, :n], N, dt)
    ot = _times(last[:, n], N, dt)
    ok = status == K.STATUS_SUCCESS
    st[~ok] = np.nan
    ot[~ok] = np.nan
    kept = {}
    for m, k in enumerate(keep):
        nsaved = int(np.sum(np.isfinite(Tk[m])))
        Y = Yk[m, :nsaved]
        kept[k] = SimulationResult(
            t=Tk[m, :nsaved].copy(), x1=Y[:, 0].copy(), x2=Y[:, 1].copy(), z0=Y[:, 2].copy(), z1=Y[:, 3].copy(),
            u=Uk[m, :nsaved].copy(), delta=Dk[m, :nsaved].copy(), energy=Ek[m, :nsaved].copy(),
            path_length=Lk[m, :nsaved].copy(), status=_STATUS[int(status[k])], message="batch trajectory",
            t_fail=float("nan") if ok[k] else float(kfail[k]) * dt, dt=dt, method=method,
            save_every=int(save_every), controller=controller.name, meta={"batch_index": k})
    return BatchResult(settling_times=st, observer_settling_time=ot, energy=scal[:, 0].copy(),
                       path_length=scal[:, 1].copy(), status=np.array([_STATUS[int(s)] for s in status]),
                       t_fail=np.where(ok, np.nan, kfail * dt), tol=tol, observer_tol=observer_tol, dt=dt, T=T,
                       kept=kept)


def _mat(name, a, n, B=None):
    if a is None:
        raise TypeError(f"simulate_batch() needs {name}")
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be an array of numbers") from None
    if arr.ndim != 2 or arr.shape[1] != n or (B is not None and arr.shape[0] != B) or arr.shape[0] == 0:
        want = f"({'B' if B is None else B}, {n})"
        raise ValueError(f"{name} must have shape {want} with B >= 1, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return np.ascontiguousarray(arr)


def _rows(name, a, B, L):
    arr = np.asarray(a, dtype=float)
    if arr.ndim != 2 or arr.shape != (B, L):
        raise ValueError(f"{name} must have shape ({B}, {L}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr
