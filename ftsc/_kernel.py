"""The seam between the drivers and the compiled loop: :class:`Kernel`.

The step loop is written once (:func:`_loop_source`) and specialised by binding
the plant functions and the control law to the global names ``F0``, ``G0F``,
``DIST`` and ``LAW`` of a copy of the template (:func:`_clone`); that is the one
way that keeps Numba's disk cache, inlining and a loop without reference
counting.  Three kinds of binding exist:

* **built-in**: every slot is a built-in plant function or law, dispatched on an
  integer code; one loop, compiled once per install and cached on disk;
* **compiled**: a slot holds a user's ``numba.njit`` function (called through a
  thin adapter); the loop gets its own cache identity -- a qualname tagged with a
  hash of the bound functions' module, qualname and source -- so two bindings
  never share machine code, and a second process loads it from disk;
* **python**: a slot holds a plain Python function; the same source runs in the
  interpreter.

Drivers (``simulate``, ``simulate_batch``, Monte Carlo) talk only to
:class:`Kernel`, which packs the parameters, owns the built-in codes, runs the
loop in segments of bounded wall time (so Ctrl-C stops a run within about a
second and keeps what it computed) and prints one line when a compile starts.
Nothing outside this module knows the loop's argument order.
"""

from __future__ import annotations

import enum
import hashlib
import inspect
import math
import os
import sys
import time
import types

import numba
import numpy as np
from numba.core import event as _event

from ._jit import is_compiled, njit, njit_leaf
from ._simd import LANES, simd_blocks
from .observer import _observer_component, _observer_implicit_component

__all__ = ["Kernel", "Status", "METHODS", "is_compiled"]


class Status(enum.StrEnum):  # numpydoc ignore=PR01
    """Outcome of a trajectory (a ``str``: JSON keeps the plain string)."""

    SUCCESS = "success"
    DIVERGED = "diverged"  #: non-finite state or control
    SINGULAR_G0 = "singular_G0"  #: G0 numerically singular, (7) needs it invertible
    NONFINITE_G0 = "nonfinite_G0"  #: G0 has a non-finite entry
    PLANT_ERROR = "plant_error"  #: a plant function raised
    CONTROLLER_ERROR = "controller_error"  #: the control law raised
    INTERRUPTED = "interrupted"  #: stopped by Ctrl-C (SIGINT)


# integer status codes of the compiled loop, in the order of _STATUS_OF
ST_SUCCESS, ST_DIVERGED, ST_SINGULAR, ST_NONFINITE_G0, ST_PLANT, ST_LAW, ST_INTERRUPTED = range(7)
_STATUS_OF = (
    Status.SUCCESS,
    Status.DIVERGED,
    Status.SINGULAR_G0,
    Status.NONFINITE_G0,
    Status.PLANT_ERROR,
    Status.CONTROLLER_ERROR,
    Status.INTERRUPTED,
)
# which function failed (W_*), for the message
W_NONE, W_F0, W_G0, W_DIST, W_LAW = range(5)
_WHERE = {W_F0: "f0", W_G0: "G0", W_DIST: "disturbance", W_LAW: "the control law"}

METHOD_EULER = 0
METHOD_RK4 = 1
METHODS = {"euler": METHOD_EULER, "rk4": METHOD_RK4}

# layout of the integer options ``ip`` and float options ``fp`` of the loop
(
    IP_USE_OBS,
    IP_G0_CONST,
    IP_METHOD,
    IP_NSTEPS,
    IP_K1,
    IP_F0,
    IP_G0,
    IP_DIST,
    IP_LAW,
    IP_SUBSTEPS,
    IP_OBS_IMPLICIT,
    IP_K_TV2,
    IP_K_SS,
    IP_ONLINE,
    IP_NREF,
) = range(15)
IP_LEN = 15
FP_DT, FP_OBS_TOL = range(2)
FP_LEN = 2
DISCRETIZATIONS = ("explicit", "implicit")
# per-trajectory carry between segments: integers ``ic`` and floats ``fc``
IC_K, IC_STATUS, IC_KFAIL, IC_WHERE, IC_SAVED, IC_GDIAG = range(6)
IC_LEN = 6
FC_ENERGY, FC_LENGTH, FC_TV, FC_TV2, FC_XMAX = range(5)
FC_LEN = 5

_SINGULAR_RTOL = 1e-13
_SOLVE_OK, _SOLVE_SINGULAR, _SOLVE_NONFINITE = 0, 1, 2


# ------------------------------------------------------------------ helpers


@njit_leaf
def _solve_neg(G, v, u, LU):
    """Solve ``G u = -v`` by Gaussian elimination with partial pivoting.

    Returns 0 on success, 1 when G is numerically singular (a pivot below 1e-13
    times the largest entry), 2 when G has a non-finite entry (u is then undefined).
    """
    n = v.shape[0]
    diagonal = True
    for i in range(n):
        for j in range(n):
            if not (abs(G[i, j]) <= 1e300):
                return _SOLVE_NONFINITE
            if i != j and G[i, j] != 0.0:
                diagonal = False
    if diagonal:
        gmax = 0.0
        for i in range(n):
            a = abs(G[i, i])
            if a > gmax:
                gmax = a
        for i in range(n):
            if not (abs(G[i, i]) > _SINGULAR_RTOL * gmax):
                return _SOLVE_SINGULAR
            u[i] = -v[i] / G[i, i]
        return _SOLVE_OK
    gmax = 0.0
    for i in range(n):
        u[i] = -v[i]
        for j in range(n):
            LU[i, j] = G[i, j]
            a = abs(G[i, j])
            if a > gmax:
                gmax = a
    tol = _SINGULAR_RTOL * gmax
    for k in range(n):
        p = k
        best = abs(LU[k, k])
        for i in range(k + 1, n):
            a = abs(LU[i, k])
            if a > best:
                best = a
                p = i
        if best <= tol:
            return _SOLVE_SINGULAR
        if p != k:
            for j in range(n):
                tmp = LU[k, j]
                LU[k, j] = LU[p, j]
                LU[p, j] = tmp
            tmp = u[k]
            u[k] = u[p]
            u[p] = tmp
        piv = LU[k, k]
        for i in range(k + 1, n):
            f = LU[i, k] / piv
            if f != 0.0:
                for j in range(k + 1, n):
                    LU[i, j] -= f * LU[k, j]
                u[i] -= f * u[k]
    for k in range(n - 1, -1, -1):
        acc = u[k]
        for j in range(k + 1, n):
            acc -= LU[k, j] * u[j]
        u[k] = acc / LU[k, k]
    return _SOLVE_OK


@njit_leaf
def _diagonal_inverse(G, ginv):
    """1/G_ii into ginv if G is diagonal, finite and not singular (as judged by :func:`_solve_neg`)."""
    n = G.shape[0]
    gmax = 0.0
    for i in range(n):
        for j in range(n):
            if i != j and G[i, j] != 0.0:
                return False
        a = abs(G[i, i])
        if not (a <= 1e300):
            return False
        gmax = max(gmax, a)
    for i in range(n):
        if not (abs(G[i, i]) > _SINGULAR_RTOL * gmax):
            return False
        ginv[i] = 1.0 / G[i, i]
    return True


@njit_leaf(inline="always")
def _deriv(Y, fv, G, d, u, og, K, s, obs_on):
    """d/dt [x1, x2, z0, z1] of plant (7) and observer (13) with u held, into ``K[s]``.

    ``Y`` is the (4, n) state (rows x1, x2, z0, z1); fv = f0, G = G0 and
    d = Delta sampled at that state.  ``obs_on`` False: the observer is updated
    at the sampling instants instead (implicit discretization), so z0, z1 are
    constant over the period.
    """
    n = fv.shape[0]
    for i in range(n):
        acc = fv[i]
        for j in range(n):
            acc += G[i, j] * u[j]
        x2i = Y[1, i]
        K[s, 0, i] = x2i
        K[s, 1, i] = acc + d[i]
        if obs_on:
            dz0, dz1 = _observer_component(Y[2, i] - x2i, Y[3, i], acc, og[0], og[1], og[2], og[3])
            K[s, 2, i] = dz0
            K[s, 3, i] = dz1
        else:
            K[s, 2, i] = 0.0
            K[s, 3, i] = 0.0


@njit_leaf
def _observer_implicit_step(Y, kn, dt, og):
    """The implicit observer's update over one period from the measurement x2 = Y[1] (called, not inlined:
    compiled once for every plant)."""
    for i in range(Y.shape[1]):
        Y[2, i], Y[3, i] = _observer_implicit_component(
            Y[2, i], Y[3, i], Y[1, i], kn[i], dt, og[0], og[1], og[2], og[3]
        )


@njit_leaf(inline="always")
def _finite(a):
    for i in range(a.shape[0]):
        if not (abs(a[i]) <= 1e300):
            return False
    return True


@njit_leaf(inline="always")
def _finite2(a):
    for r in range(a.shape[0]):
        for i in range(a.shape[1]):
            if not (abs(a[r, i]) <= 1e300):
                return False
    return True


@njit_leaf
def _save(j, t, Y, u, d, energy, length, T_out, Y_out, U_out, D_out, E_out, L_out):
    T_out[j] = t
    for r in range(4):
        for i in range(Y.shape[1]):
            Y_out[j, r, i] = Y[r, i]
    for i in range(Y.shape[1]):
        U_out[j, i] = u[i]
        D_out[j, i] = d[i]
    E_out[j] = energy
    L_out[j] = length


# ------------------------------------------------------------ the template

# Bound per variant by _clone; None in the plain source.
F0 = G0F = DIST = LAW = LOOP = PERIOD = None


def _loop_source(
    f0p,
    g0p,
    dp,
    cp,
    og,
    ip,
    fp,
    tol,
    Y,
    G,
    ginv,
    ic,
    fc,
    last_above,
    up,
    lw,
    save_k,
    T_out,
    Y_out,
    U_out,
    D_out,
    E_out,
    L_out,
    fv,
    LU,
    d,
    v,
    u,
    K,
    Yt,
    kn,
):
    """Advance one trajectory from step ``ic[IC_K]`` up to step ``ip[IP_K1]`` (exclusive).

    Sampled data: at step k (t_k = k dt, dt the control period) the plant
    functions and the law are sampled at (x(t_k), t_k) and u = -G0^-1 v is held
    over [t_k, t_k + dt], over which plant (and the explicit observer) advance
    by ``ip[IP_SUBSTEPS]`` Euler or RK4 substeps; an implicit observer is then
    updated once from the measurement x2(t_k + dt).  Step ``nsteps`` only samples
    (the final state).  Everything a later segment needs is carried in ``Y``
    (state), ``G``/``ginv`` (a constant G0), ``up`` (the previous u), ``ic``/``fc``
    (step, status, saved count, energy, path length, total variation of u,
    steady-state max ||x1||), ``lw`` (a workspace of the implicit laws: the
    radius roots last found, to warm-start the next) and ``last_above`` (online settling metrics: the
    last step at which |x1_i| > tol_i, and at which ||z1 - Delta|| > obs_tol), so
    splitting a run into segments does not change a bit of it.  On a failure
    while sampling step k (a function raised, G0 singular or not finite, u not
    finite) the sample at t_k is saved as the last one (u and Delta as far as
    computed, NaN beyond).
    """
    n = Y.shape[1]
    use_obs = ip[IP_USE_OBS] != 0
    g0_const = ip[IP_G0_CONST] != 0
    nstages = 1 if ip[IP_METHOD] == METHOD_EULER else 4
    nsteps = ip[IP_NSTEPS]
    k1 = ip[IP_K1]
    cf0 = ip[IP_F0]
    cg0 = ip[IP_G0]
    cdist = ip[IP_DIST]
    claw = ip[IP_LAW]
    msub = ip[IP_SUBSTEPS]
    obs_implicit = ip[IP_OBS_IMPLICIT] != 0
    obs_on = not obs_implicit
    k_tv2 = ip[IP_K_TV2]
    k_ss = ip[IP_K_SS]
    online = ip[IP_ONLINE] != 0
    nref = ip[IP_NREF]  # reference tracking: the table x_d, dx_d/dt, d2x_d/dt2 at t_k follows fp[FP_LEN:]
    dt = fp[FP_DT]
    obs_tol = fp[FP_OBS_TOL]
    hs = dt / msub
    x1 = Y[0]
    x2 = Y[1]
    z1 = Y[3]
    ex1 = x1  # what the law and the settling metrics see: x1, x2, f0, or the errors e1, e2 and f0 - d2x_d/dt2
    ex2 = x2
    efv = fv
    gdiag = ic[IC_GDIAG] != 0
    energy = fc[FC_ENERGY]
    length = fc[FC_LENGTH]
    tv = fc[FC_TV]
    tv2 = fc[FC_TV2]
    xmax = fc[FC_XMAX]
    j = ic[IC_SAVED]
    nsave = save_k.shape[0]
    status = ST_SUCCESS
    where = W_NONE
    stage = 0  # how far the sampling of step k got (for the failure sample)
    k = ic[IC_K]
    while k < k1:
        t = k * dt
        # ---- sample and hold the controller
        stage = 0
        failed = False
        try:
            F0(cf0, x1, x2, t, f0p, fv)
        except Exception:  # noqa: BLE001 - a user function; reported with its message by the driver
            failed = True
        if failed:
            status = ST_PLANT
            where = W_F0
            break
        stage = 1
        if k == 0 or not g0_const:
            try:
                G0F(cg0, x1, x2, t, g0p, G)
            except Exception:  # noqa: BLE001
                failed = True
            if failed:
                status = ST_PLANT
                where = W_G0
                break
            gdiag = g0_const and _diagonal_inverse(G, ginv)
        stage = 2
        try:
            DIST(cdist, x1, x2, t, dp, d)
        except Exception:  # noqa: BLE001
            failed = True
        if failed:
            status = ST_PLANT
            where = W_DIST
            break
        stage = 3
        if nref > 0:  # e1 = x1 - x_d, e2 = x2 - dx_d/dt, and d2x_d/dt2 fed forward (Yt is free until PERIOD)
            base = FP_LEN + (k if k < nref else nref - 1) * 3 * n
            ex1 = Yt[0]
            ex2 = Yt[1]
            efv = Yt[2]
            for i in range(n):
                ex1[i] = x1[i] - fp[base + i]
                ex2[i] = x2[i] - fp[base + n + i]
                efv[i] = fv[i] - fp[base + 2 * n + i]
        try:
            if use_obs:
                LAW(claw, ex1, ex2, z1, efv, cp, v, lw)
            else:
                LAW(claw, ex1, ex2, d, efv, cp, v, lw)  # ideal estimate: the true Delta
        except Exception:  # noqa: BLE001
            failed = True
        if failed:
            status = ST_LAW
            where = W_LAW
            break
        stage = 4
        if gdiag:
            for i in range(n):
                u[i] = -v[i] * ginv[i]
        else:
            solved = _solve_neg(G, v, u, LU)
            if solved != _SOLVE_OK:
                status = ST_SINGULAR if solved == _SOLVE_SINGULAR else ST_NONFINITE_G0
                break
        stage = 5
        if not _finite(u):
            status = ST_DIVERGED
            break
        # ---- online metrics and saving
        ee = 0.0
        for i in range(n):
            if abs(ex1[i]) > tol[i]:
                last_above[i] = k
            e = z1[i] - d[i]
            ee += e * e
        if ee > obs_tol * obs_tol:
            last_above[n] = k
        if online:  # chattering index and steady-state accuracy, when the samples will not be kept
            if k > 0:
                du = 0.0
                for i in range(n):
                    q = u[i] - up[i]
                    du += q * q
                du = math.sqrt(du)
                tv += du
                if k > k_tv2:
                    tv2 += du
            for i in range(n):
                up[i] = u[i]
            if k >= k_ss:
                xx = 0.0
                for i in range(n):
                    xx += ex1[i] * ex1[i]
                if xx > xmax:
                    xmax = xx
        if j < nsave and k == save_k[j]:
            _save(j, t, Y, u, d, energy, length, T_out, Y_out, U_out, D_out, E_out, L_out)
            j += 1
        if k == nsteps:
            k += 1
            break
        uu = 0.0
        for i in range(n):
            uu += u[i] * u[i]
        energy += uu * dt
        if obs_implicit:  # the known part f0 + G0 u at t_k, for the observer's update at t_k + dt
            for i in range(n):
                acc = fv[i]
                for jj in range(n):
                    acc += G[i, jj] * u[jj]
                kn[i] = acc
        # ---- integrate plant (and an explicit observer) over [t, t + dt] with u held
        stage = 6
        if nstages == 1 and msub == 1:  # the default, one Euler step: written out here, the hot path
            vv = 0.0
            for i in range(n):
                vv += x2[i] * x2[i]
            length += math.sqrt(vv) * dt
            _deriv(Y, fv, G, d, u, og, K, 0, obs_on)
            for r in range(4):
                for i in range(n):
                    Y[r, i] += dt * K[0, r, i]
        else:
            where, dlen = PERIOD(
                cf0, cg0, cdist, f0p, g0p, dp, g0_const, nstages, msub, t, hs, Y, Yt, fv, G, d, u, og, K, obs_on
            )
            length += dlen
            failed = where != W_NONE
        if failed:
            status = ST_PLANT
            break
        if not _finite2(Y):
            status = ST_DIVERGED
            stage = 7
            k += 1
            break
        if obs_implicit and use_obs:
            _observer_implicit_step(Y, kn, dt, og)
        k += 1
    if status != ST_SUCCESS and stage < 6 and j < T_out.shape[0]:
        # the state at t_k is intact: keep it as the last sample
        for i in range(n):
            if stage < 5:
                u[i] = np.nan
            if stage < 3:
                d[i] = np.nan
        _save(j, k * dt, Y, u, d, energy, length, T_out, Y_out, U_out, D_out, E_out, L_out)
        j += 1
    ic[IC_K] = k
    ic[IC_STATUS] = status
    ic[IC_KFAIL] = k if status != ST_SUCCESS else -1
    ic[IC_WHERE] = where
    ic[IC_SAVED] = j
    ic[IC_GDIAG] = 1 if gdiag else 0
    fc[FC_ENERGY] = energy
    fc[FC_LENGTH] = length
    fc[FC_TV] = tv
    fc[FC_TV2] = tv2
    fc[FC_XMAX] = xmax


def _period_source(cf0, cg0, cdist, f0p, g0p, dp, g0_const, nstages, msub, t, hs, Y, Yt, fv, G, d, u, og, K, obs_on):
    """Integrate plant (and an explicit observer) over one control period in ``msub`` Euler or RK4 substeps.

    u is held; f0, G0 (unless constant) and Delta are sampled again at every
    substep and stage.  Returns (which function failed, W_NONE if none, the
    path length over the period).  fv, G, d hold the samples at t on entry.
    """
    n = Y.shape[1]
    yt1 = Yt[0]
    yt2 = Yt[1]
    length = 0.0
    for q in range(msub):
        tq = t + q * hs
        vv = 0.0
        for i in range(n):
            vv += Y[1, i] * Y[1, i]
        length += math.sqrt(vv) * hs
        for s in range(nstages):
            # the point of stage s: Y itself (s = 0), else Y + h K[s-1]; one evaluation site, so each user
            # function is compiled into this function once
            h = 0.0 if s == 0 else (hs if s == 3 else 0.5 * hs)
            for r in range(4):
                for i in range(n):
                    Yt[r, i] = Y[r, i] if s == 0 else Y[r, i] + h * K[s - 1, r, i]
            if q > 0 or s > 0:  # (at q = s = 0, fv, G, d hold the samples at t already)
                try:
                    F0(cf0, yt1, yt2, tq + h, f0p, fv)
                except Exception:  # noqa: BLE001 - reported by the driver with the user's message
                    return W_F0, length
                if not g0_const:
                    try:
                        G0F(cg0, yt1, yt2, tq + h, g0p, G)
                    except Exception:  # noqa: BLE001
                        return W_G0, length
                try:
                    DIST(cdist, yt1, yt2, tq + h, dp, d)
                except Exception:  # noqa: BLE001
                    return W_DIST, length
            _deriv(Yt, fv, G, d, u, og, K, s, obs_on)
        if nstages == 1:
            for r in range(4):
                for i in range(n):
                    Y[r, i] += hs * K[0, r, i]
        else:
            for r in range(4):
                for i in range(n):
                    Y[r, i] += hs / 6.0 * (K[0, r, i] + 2.0 * K[1, r, i] + 2.0 * K[2, r, i] + K[3, r, i])
        if not _finite2(Y):
            break
    return W_NONE, length


def _many_source(
    f0p, g0p, DP, CP, og, ip, fp, tol, Y, G, ginv, IC, FC, LAST, UP, LW, slot, save_k, Tk, Yk, Uk, Dk, Ek, Lk, b0, b1
):
    """Advance trajectories b0 .. b1-1 by one segment (compiled ``nogil``: threads run blocks in parallel).

    ``slot[b] >= 0`` keeps trajectory b's samples in row ``slot[b]`` of the save
    arrays.  The work arrays are made here, per block, so the loop itself
    allocates nothing.  One dispatcher serves ``simulate`` (one trajectory) and
    ``simulate_batch`` (blocks of trajectories on threads): one compile for both.
    """
    n = Y.shape[2]
    no_k = np.empty(0, np.int64)
    fv = np.empty(n)
    LU = np.empty((n, n))
    d = np.empty(n)
    v = np.empty(n)
    u = np.empty(n)
    K = np.empty((4, 4, n))
    Yt = np.empty((4, n))
    kn = np.empty(n)
    e0 = np.empty(0)
    e1 = np.empty((0, n))
    e3 = np.empty((0, 4, n))
    for b in range(b0, b1):
        if IC[b, IC_STATUS] != ST_SUCCESS or IC[b, IC_K] >= ip[IP_K1]:
            continue
        dp = DP[b] if DP.shape[0] > 1 else DP[0]
        cp = CP[b] if CP.shape[0] > 1 else CP[0]
        m = slot[b]
        if m >= 0:
            LOOP(
                f0p,
                g0p,
                dp,
                cp,
                og,
                ip,
                fp,
                tol,
                Y[b],
                G[b],
                ginv[b],
                IC[b],
                FC[b],
                LAST[b],
                UP[b],
                LW[b],
                save_k,
                Tk[m],
                Yk[m],
                Uk[m],
                Dk[m],
                Ek[m],
                Lk[m],
                fv,
                LU,
                d,
                v,
                u,
                K,
                Yt,
                kn,
            )
        else:
            LOOP(
                f0p,
                g0p,
                dp,
                cp,
                og,
                ip,
                fp,
                tol,
                Y[b],
                G[b],
                ginv[b],
                IC[b],
                FC[b],
                LAST[b],
                UP[b],
                LW[b],
                no_k,
                e0,
                e3,
                e1,
                e1,
                e0,
                e0,
                fv,
                LU,
                d,
                v,
                u,
                K,
                Yt,
                kn,
            )


def _clone(fn, tag=None, **bind):
    """A copy of ``fn`` whose global names ``bind`` are rebound; ``tag`` gives it its own qualname.

    Numba's disk cache is indexed by the defining file and the qualname, so every
    cached clone must carry a distinct qualname, or two bindings of one template
    would load each other's machine code.
    """
    g = dict(fn.__globals__)
    g.update(bind)
    f = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
    f.__qualname__ = fn.__qualname__ if tag is None else f"{fn.__qualname__}_{tag}"
    f.__module__ = fn.__module__
    f.__doc__ = fn.__doc__
    return f


# ---------------------------------------------------------------- built-ins
# Imported here (not at the top) to keep the plant/controller modules free of
# kernel imports; they only hold laws and plant functions.
from .controllers import (  # noqa: E402
    BUILTIN_LAWS,
    IMPLICIT_CODE,
    LW_PER,
    _ew_law,
    _ew_law_implicit,
    _sync_law,
    _sync_law_implicit,
    _zero_law,
)
from .plants import (  # noqa: E402
    BUILTIN_DIST,
    BUILTIN_F0,
    BUILTIN_G0,
    _const_G0,
    _diag_f0,
    _linear_f0,
    _sinusoid,
    disturbance_takes_state,
)


@njit_leaf(inline="always")
def _builtin_f0(code, x1, x2, t, p, out):
    if code == 0:
        _diag_f0(x1, x2, t, p, out)
    else:
        _linear_f0(x1, x2, t, p, out)


@njit_leaf(inline="always")
def _builtin_G0(code, x1, x2, t, p, out):
    _const_G0(x1, x2, t, p, out)


@njit_leaf(inline="always")
def _builtin_dist(code, x1, x2, t, p, out):
    _sinusoid(t, p, out)


@njit_leaf(inline="always")
def _builtin_law(code, x1, x2, zhat, f0v, cp, v, lw):
    if code == 0:
        _sync_law(x1, x2, zhat, f0v, cp, v)
    elif code == 1:
        _ew_law(x1, x2, zhat, f0v, cp, v)
    elif code == 3:
        _sync_law_implicit(x1, x2, zhat, f0v, cp, v, lw)
    elif code == 4:
        _ew_law_implicit(x1, x2, zhat, f0v, cp, v, lw)
    else:
        _zero_law(x1, x2, zhat, f0v, cp, v)


# adapters from the code-first calling convention of the loop to a user's function
USER = None


def _user_f0_source(code, x1, x2, t, p, out):
    USER(x1, x2, t, p, out)


def _user_dist_source(code, x1, x2, t, p, out):
    USER(t, p, out)


def _user_state_dist_source(code, x1, x2, t, p, out):
    USER(x1, x2, t, p, out)


def _user_law_source(code, x1, x2, zhat, f0v, cp, v, lw):
    USER(x1, x2, zhat, f0v, cp, v)


_SLOTS = (  # (name in the template, built-in table, built-in dispatcher, adapter source)
    ("F0", BUILTIN_F0, _builtin_f0, _user_f0_source),
    ("G0F", BUILTIN_G0, _builtin_G0, _user_f0_source),
    ("DIST", BUILTIN_DIST, _builtin_dist, _user_dist_source),
    ("LAW", BUILTIN_LAWS, _builtin_law, _user_law_source),
)

#: the built-in loop, compiled without NRT reference counting (it allocates nothing; see ftsc._jit)
_BUILTIN_BIND = dict(F0=_builtin_f0, G0F=_builtin_G0, DIST=_builtin_dist, LAW=_builtin_law)
period_builtin = njit_leaf(_clone(_period_source, "builtin", **_BUILTIN_BIND))
loop_builtin = njit_leaf(_clone(_loop_source, "builtin", PERIOD=period_builtin, **_BUILTIN_BIND))
many_builtin = njit(nogil=True)(_clone(_many_source, "builtin", LOOP=loop_builtin))


# ------------------------------------------------------- cache identities


def _function_identity(fn) -> str | None:
    """A string that changes whenever the function's behaviour may: file, qualname, source, closure.

    The source of the defining module is included too, so an edit to a helper
    the function calls (in the same file) gives a new identity.  None when no
    stable identity exists (no source available, or closure values that cannot
    be hashed): such a binding is compiled in every process.
    """
    py = getattr(fn, "py_func", fn)
    h = hashlib.sha256()
    # the defining file, not the module name: a plant file imported as a module and run as a script
    # (__main__) is one identity, so it is compiled once for both
    h.update(str(getattr(py, "__qualname__", "?")).encode())
    try:
        h.update(inspect.getsource(py).encode())
    except (OSError, TypeError):
        return None
    try:
        path = inspect.getsourcefile(py)
        if path and os.path.isfile(path):
            h.update(os.path.abspath(path).encode())
            with open(path, "rb") as f:
                h.update(f.read())
        else:
            h.update(str(path).encode())
    except (OSError, TypeError):
        pass
    code = getattr(py, "__code__", None)
    if code is not None:
        h.update(code.co_code)
        h.update(repr(code.co_consts).encode())
    for cell in getattr(py, "__closure__", None) or ():
        try:
            val = cell.cell_contents
        except ValueError:
            return None
        if isinstance(val, np.ndarray):
            h.update(val.tobytes())
            h.update(str(val.dtype).encode())
        elif isinstance(val, (int, float, complex, str, bytes, bool, type(None), tuple)):
            h.update(repr(val).encode())
        else:
            return None
    h.update(repr(getattr(fn, "targetoptions", {})).encode())
    return h.hexdigest()


def _canonical(fn):
    """ftsc's own module-level dispatcher for ``fn`` when ``fn`` is an unpickled copy of it.

    Numba pickles a dispatcher by value: on a Dask worker a built-in plant or law
    arrives as a new dispatcher that is not the one in ftsc's tables, and would run
    as a user function (another binding to compile, the scalar batch loop).  The
    module attribute of the same name and code is the built-in itself.
    """
    py = getattr(fn, "py_func", None)
    mod = getattr(py, "__module__", "") or ""
    if py is None or not (mod == "ftsc" or mod.startswith("ftsc.")):
        return fn
    cand = getattr(sys.modules.get(mod), py.__name__, None)
    cpy = getattr(cand, "py_func", None)
    if cand is fn or cpy is None:
        return fn
    a, b = cpy.__code__, py.__code__
    return cand if (a.co_code, a.co_consts, a.co_names) == (b.co_code, b.co_consts, b.co_names) else fn


class _Variant:
    """One binding of the loop template: the dispatcher that advances a block of trajectories."""

    def __init__(self, kind, many, label, cache_note=None, title=None):
        self.kind = kind  # "builtin", "compiled", "python" or "vector"
        self.many = many
        self.label = label
        self.cache_note = cache_note  # why this binding is not cached, if it is not
        self.title = title or f"the simulator loop for {label}"
        self.announced = set()


_VARIANTS: dict = {}
_BUILTIN = _Variant("builtin", many_builtin, "the built-in plants and laws")
_VECTOR = _Variant(
    "vector",
    simd_blocks,
    "the built-in plants and laws",
    title="the vectorized batch kernel for the built-in plants and laws",
)


def _variant_for(fns, label) -> _Variant:
    """The variant binding ``fns`` (f0, G0, disturbance, law), memoised per process."""
    if all(fn in table for fn, (_, table, _, _) in zip(fns, _SLOTS)):
        return _BUILTIN
    key = tuple(fns)
    var = _VARIANTS.get(key)
    if var is not None:
        return var
    compiled = all(fn in table or is_compiled(fn) for fn, (_, table, _, _) in zip(fns, _SLOTS))
    bind = {}
    ids: list[str | None] = []
    for fn, (name, table, builtin, adapter) in zip(fns, _SLOTS):
        if fn in table:
            bind[name] = builtin
            ids.append("builtin")
        else:
            if name == "DIST" and disturbance_takes_state(fn):
                adapter = _user_state_dist_source
            src = _clone(adapter, USER=fn)
            bind[name] = numba.njit(inline="always")(src) if compiled else src
            ids.append(_function_identity(fn) if compiled else "python")
    if not compiled:
        bind["PERIOD"] = _clone(_period_source, **bind)
        var = _Variant("python", _clone(_many_source, LOOP=_clone(_loop_source, **bind)), label)
    else:
        cache = all(i is not None for i in ids)
        note = (
            None
            if cache
            else (
                "a bound function has no source file or a closure over values that "
                "cannot be hashed, so it cannot be cached"
            )
        )
        tag = hashlib.sha256("|".join(i or "" for i in ids).encode()).hexdigest()[:16] if cache else None
        jit = dict(cache=cache, error_model="numpy")  # user functions may allocate: NRT stays on
        bind["PERIOD"] = numba.njit(**jit)(_clone(_period_source, tag, **bind))
        loop = numba.njit(**jit)(_clone(_loop_source, tag, **bind))
        var = _Variant("compiled", numba.njit(nogil=True, **jit)(_clone(_many_source, tag, LOOP=loop)), label, note)
    _VARIANTS[key] = var
    return var


def _label(plant, controller) -> str:
    """What a variant serves, for the compile notice (a built-in slot serves every built-in)."""
    user_plant = any(
        _canonical(f) not in t
        for f, t in ((plant.f0, BUILTIN_F0), (plant.G0, BUILTIN_G0), (plant.disturbance, BUILTIN_DIST))
    )
    plant_txt = f"plant {plant.name!r}" if user_plant else "the built-in plants"
    user_law = _canonical(controller.law) not in BUILTIN_LAWS
    law_txt = f"controller {controller.name!r}" if user_law else "the built-in controllers"
    return f"{plant_txt} with {law_txt}"


class _CompileNotice(_event.Listener):
    """Prints one line when Numba starts compiling a variant's dispatcher (not on a load from the cache)."""

    def __init__(self, variant, stream):
        self.variant, self.stream = variant, stream

    def on_start(self, event):
        disp = event.data["dispatcher"]
        if disp is not self.variant.many or self.variant.announced:
            return
        self.variant.announced.add(id(disp))
        if self.stream is None:
            return
        if self.variant.cache_note:
            tail = f"-- in every process: {self.variant.cache_note}"
        else:
            tail = f"-- once; later runs load it from {numba.config.CACHE_DIR or 'the Numba cache'}"
        self.stream.write(f"ftsc: compiling {self.variant.title} (about 10-20 s) {tail}\n")
        self.stream.flush()

    def on_end(self, event):
        pass


def default_threads() -> int:
    """Threads for a batch: ``NUMBA_NUM_THREADS`` if set, else the number of cores."""
    return max(1, int(numba.config.NUMBA_NUM_THREADS))


# -------------------------------------------------------------- the object


class Kernel:
    """The compiled loop for one plant and one controller, with its packed parameters.

    Parameters
    ----------
    plant : ftsc.AffinePlant
    controller : ftsc.Controller
        Any object with ``law``, ``cp`` and ``name`` (see :class:`ftsc.Controller`).
    observer_gains : (4,) array or None
        ``[k1, k2, k3, lam]`` of observer (13), or None for the ideal estimate
        (the law receives the true disturbance).
    method : {'euler', 'rk4'}
    notify : stream or None
        Where the one-line compile notice goes (default ``sys.stderr``).
    discretization, substeps
        As for :func:`ftsc.simulate`.
    reference : (N + 1, 3, n) array, optional
        x_d, dx_d/dt, d2x_d/dt2 at the control instants (``ftsc.Reference.table``):
        the law then runs on the tracking errors; None regulates to the origin.
    """

    segment_seconds = 0.25  # wall time per segment: Ctrl-C is answered within about this

    def __init__(
        self,
        plant,
        controller,
        observer_gains,
        method="euler",
        notify=sys.stderr,
        *,
        discretization="explicit",
        substeps=1,
        reference=None,
    ):
        self.plant = plant
        self.controller = controller
        #: (N + 1, 3, n) table of x_d, dx_d/dt, d2x_d/dt2 at the control instants, or None (regulation)
        self.reference = None if reference is None else np.ascontiguousarray(reference, float)
        fns = tuple(_canonical(f) for f in (plant.f0, plant.G0, plant.disturbance, controller.law))
        self.variant = _variant_for(fns, _label(plant, controller))
        self.codes = [int(table.get(fn, -1)) for fn, (_, table, _, _) in zip(fns, _SLOTS)]
        self.implicit = discretization == "implicit"
        if self.implicit:
            if self.codes[3] < 0:
                from ._checks import InputValueError

                raise InputValueError(
                    f"discretization='implicit' is built in for the paper's controllers; the "
                    f"law of controller {controller.name!r} is your own and runs as written "
                    "(use discretization='explicit')"
                )
            self.codes[3] = IMPLICIT_CODE[self.codes[3]]
        self.use_obs = observer_gains is not None
        self.og = np.ascontiguousarray(observer_gains, float) if self.use_obs else np.array([0.0, 0.0, 0.0, 2.0])
        self.method = METHODS[method]
        self.substeps = int(substeps)
        self.notify = notify

    @property
    def kind(self) -> str:
        """``"builtin"``, ``"compiled"`` or ``"python"``."""
        return self.variant.kind

    # ------------------------------------------------------------ packing
    def _options(self, dt, nsteps, obs_tol, online=False):
        ip = np.zeros(IP_LEN, np.int64)
        ip[IP_USE_OBS] = self.use_obs
        ip[IP_G0_CONST] = bool(self.plant.G0_constant)
        ip[IP_METHOD] = self.method
        ip[IP_NSTEPS] = nsteps
        ip[IP_F0 : IP_LAW + 1] = self.codes
        ip[IP_SUBSTEPS] = self.substeps
        ip[IP_OBS_IMPLICIT] = self.implicit
        ip[IP_K_TV2] = nsteps // 2  # chattering index over the second half
        ip[IP_K_SS] = int(math.ceil(0.9 * nsteps))  # steady-state accuracy over the last 10 %
        ip[IP_ONLINE] = bool(online)
        ref = self.reference
        fp = np.zeros(FP_LEN + (0 if ref is None else ref.size))
        fp[FP_DT] = dt
        fp[FP_OBS_TOL] = obs_tol
        if ref is not None:  # (N + 1, 3, n): x_d, dx_d/dt, d2x_d/dt2 at t_k = k dt
            ip[IP_NREF] = ref.shape[0]
            fp[FP_LEN:] = ref.ravel()
        return ip, fp

    def _constants(self, CP, dt):
        """The law's constants as the loop needs them: the implicit laws read h, log(h a), log(h b) after them."""
        CP = np.ascontiguousarray(np.atleast_2d(CP), float)
        if self.implicit and self.codes[3] != IMPLICIT_CODE[2]:
            extra = np.column_stack(
                [
                    np.full(CP.shape[0], dt),
                    np.log(dt * CP[:, 0]),
                    np.log(dt * CP[:, 1]),
                    np.log(dt * CP[:, 7]),
                    np.log(dt * CP[:, 8]),
                ]
            )
            CP = np.ascontiguousarray(np.concatenate([CP, extra], axis=1))
        return CP

    @staticmethod
    def _state(Y0):
        B, _, n = Y0.shape
        return types.SimpleNamespace(
            Y=np.ascontiguousarray(Y0, float).copy(),
            G=np.zeros((B, n, n)),
            ginv=np.zeros((B, n)),
            IC=np.zeros((B, IC_LEN), np.int64),
            FC=np.zeros((B, FC_LEN)),
            LAST=np.full((B, n + 1), -1, np.int64),
            UP=np.zeros((B, n)),
            LW=np.full((B, LW_PER * n), np.nan),
        )

    # ------------------------------------------------------------ running
    def _segments(self, total, seg, nblocks, threads, block, set_k1, alive, notice, snapshot=None) -> bool:
        """Run ``block(i)`` for i < nblocks, segment by segment up to step ``total``; True if Ctrl-C stopped it.

        ``set_k1(k1)`` sets the step the next segment runs to; segments grow or
        shrink to about :attr:`segment_seconds` of wall time, so Ctrl-C is answered
        at the next boundary.  ``snapshot()`` (optional) returns a function that
        undoes a segment interrupted midway.  Blocks run on ``threads`` threads.
        """
        pool = None
        if threads > 1:
            from concurrent.futures import ThreadPoolExecutor

            pool = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="ftsc")
        k_done = 0
        try:
            with _event.install_listener("numba:compile", notice):
                if pool is not None:
                    set_k1(0)
                    block(0)  # compile (or load) in this thread, before the threads start: a no-op run
                while k_done < total:
                    k1 = min(total, k_done + seg)
                    set_k1(k1)
                    restore = snapshot() if snapshot is not None else None
                    t0 = time.perf_counter()
                    try:
                        if pool is None:
                            for i in range(nblocks):
                                block(i)
                        else:
                            futs = [pool.submit(block, i) for i in range(nblocks)]
                            try:
                                for f in futs:
                                    f.result()
                            except KeyboardInterrupt:
                                for f in futs:  # let the running blocks end their segment
                                    _wait_ignoring_interrupts(f)
                                raise
                    except KeyboardInterrupt:
                        if restore is not None:
                            restore()
                        raise
                    el = time.perf_counter() - t0
                    k_done = k1
                    if not alive():
                        break
                    if el > 0:
                        seg = int(min(max(seg * min(8.0, max(0.5, self.segment_seconds / el)), 4), total))
        except KeyboardInterrupt:
            return True
        finally:
            if pool is not None:
                pool.shutdown(wait=True)
        return False

    def _go(self, Y0, DP, CP, dt, nsteps, tol, obs_tol, slot, save_k, out, threads, online=False):
        """Run every trajectory of ``Y0`` to the end, segment by segment, on ``threads`` threads.

        Each segment advances all unfinished trajectories by about
        :attr:`segment_seconds` of wall time, so Ctrl-C ends the run at the next
        segment boundary: unfinished trajectories get status ``interrupted`` and
        keep what they computed.  Splitting into segments and blocks does not
        change a bit of any trajectory.
        """
        st = self._state(Y0)
        B = Y0.shape[0]
        ip, fp = self._options(dt, nsteps, obs_tol, online)
        plant, many = self.plant, self.variant.many
        tolv = np.ascontiguousarray(tol, float)
        python = self.kind == "python"
        threads = 1 if python else max(1, min(threads, B))
        nblocks = 1 if threads == 1 else min(B, 4 * threads)
        edges = np.linspace(0, B, nblocks + 1).astype(int)
        CP = self._constants(CP, dt)
        args = (
            plant.f0_params,
            plant.G0_params,
            DP,
            CP,
            self.og,
            ip,
            fp,
            tolv,
            st.Y,
            st.G,
            st.ginv,
            st.IC,
            st.FC,
            st.LAST,
            st.UP,
            st.LW,
            slot,
            save_k,
            out.T,
            out.Y,
            out.U,
            out.D,
            out.E,
            out.L,
        )

        def block(i):
            if python:  # the interpreted loop's own overflow on a diverging run is reported as `diverged`
                with np.errstate(over="ignore", invalid="ignore"):
                    many(*args, edges[i], edges[i + 1])
            else:
                many(*args, edges[i], edges[i + 1])

        def set_k1(k1):
            ip[IP_K1] = k1

        def snapshot():  # an interpreted segment may stop mid-step: undo it on Ctrl-C
            saved = (st.Y.copy(), st.IC.copy(), st.FC.copy(), st.LAST.copy(), st.UP.copy(), st.LW.copy())

            def restore():
                st.Y[...], st.IC[...], st.FC[...], st.LAST[...], st.UP[...], st.LW[...] = saved

            return restore

        total = nsteps + 1
        interrupted = self._segments(
            total,
            16 if python else min(total, 4096 // B + 64),
            nblocks,
            threads,
            block,
            set_k1,
            lambda: np.any(st.IC[:, IC_STATUS] == ST_SUCCESS),
            _CompileNotice(self.variant, self.notify),
            snapshot if python else None,
        )
        if interrupted:
            live = st.IC[:, IC_STATUS] == ST_SUCCESS
            unfinished = live & (st.IC[:, IC_K] < total)
            st.IC[unfinished, IC_STATUS] = ST_INTERRUPTED
            st.IC[unfinished, IC_KFAIL] = st.IC[unfinished, IC_K]
        return self._finish(st, out, interrupted)

    def vector_reason(self):
        """Why the vectorized batch kernel (ftsc._simd) cannot run this loop, or None when it can."""
        f0c, g0c, dc, lawc = self.codes
        p = self.plant
        if min(self.codes) < 0:
            return "the plant or the law is your own (the vectorized kernel has the built-in ones)"
        if self.reference is not None:
            return "it tracks a reference (the vectorized kernel regulates to the origin)"
        if lawc not in (0, 1):
            return "the law is not one of the paper's explicit laws (28), (44)"
        if self.implicit or self.method != METHOD_EULER or self.substeps != 1:
            return "it runs explicit Euler, one step per control period, with the explicit laws"
        if not p.G0_constant:
            return "G0 is not declared constant"
        G = p.eval_G0(np.zeros(p.n), np.zeros(p.n))
        d = np.diag(G)
        if (
            np.count_nonzero(G - np.diag(d))
            or not np.all(np.isfinite(G))
            or not np.all(np.abs(d) > _SINGULAR_RTOL * np.max(np.abs(d)))
        ):
            return "G0 is not a finite, invertible diagonal matrix"
        return None

    def _go_vector(self, Y0, DP, CP, dt, nsteps, tol, obs_tol, threads, online=False):
        """:meth:`_go` on the vectorized kernel: blocks of LANES trajectories, lane-innermost (ftsc._simd)."""
        B, _, n = Y0.shape
        nb = -(-B // LANES)
        pad = nb * LANES - B

        def lanes(a):  # (B, ...) -> (nb, ..., LANES), the padding lanes copies of trajectory 0
            a = np.concatenate([a, np.repeat(a[:1], pad, axis=0)]) if pad else a
            a = a.reshape((nb, LANES) + a.shape[1:])
            return np.ascontiguousarray(np.moveaxis(a, 1, -1))

        S = lanes(np.ascontiguousarray(Y0, float))
        CPs = lanes(np.broadcast_to(CP, (B, CP.shape[1])) if CP.shape[0] == 1 else CP)
        dshared = DP.shape[0] == 1
        DPs = np.zeros((nb, 1, LANES)) if dshared else lanes(DP)
        ST = np.zeros((nb, LANES), np.int64)
        KF = np.full((nb, LANES), -1, np.int64)
        LAST = np.full((nb, n + 1, LANES), -1, np.int64)
        ACC = np.zeros((nb, 5, LANES))
        UP = np.zeros((nb, n, LANES))
        KB = np.zeros(nb, np.int64)
        gdiag = np.ascontiguousarray(np.diag(self.plant.eval_G0(np.zeros(n), np.zeros(n))), float)
        ginv = 1.0 / gdiag
        ip = np.array([self.use_obs, nsteps, bool(online), nsteps // 2, int(math.ceil(0.9 * nsteps))], np.int64)
        fp = np.array([dt, obs_tol], float)
        threads = max(1, min(threads, nb))
        nblocks = 1 if threads == 1 else min(nb, 4 * threads)
        edges = np.linspace(0, nb, nblocks + 1).astype(int)
        goal = [0]
        args = (
            ip,
            fp,
            self.plant.f0_params,
            self.codes[0],
            self.codes[3],
            dshared,
            DP[0],
            DPs,
            CPs,
            self.og,
            gdiag,
            ginv,
            np.ascontiguousarray(tol, float),
            S,
            ST,
            KF,
            LAST,
            ACC,
            UP,
            KB,
        )

        def block(i):
            simd_blocks(*args, goal[0], edges[i], edges[i + 1])

        def set_k1(k1):
            goal[0] = k1

        total = nsteps + 1
        interrupted = self._segments(
            total,
            min(total, 4096 // B + 64),
            nblocks,
            threads,
            block,
            set_k1,
            lambda: np.any(ST == ST_SUCCESS),
            _CompileNotice(_VECTOR, self.notify),
        )

        def back(a):  # (nb, ..., LANES) -> (B, ...)
            a = np.moveaxis(a, -1, 1)
            return np.ascontiguousarray(a.reshape((nb * LANES,) + a.shape[2:])[:B])

        st = self._state(Y0)
        st.Y[...] = back(S)
        kb = np.repeat(KB, LANES)[:B]
        status, kfail = back(ST), back(KF)
        if interrupted:
            unfinished = (status == ST_SUCCESS) & (kb < total)
            status[unfinished] = ST_INTERRUPTED
            kfail[unfinished] = kb[unfinished]
        st.IC[:, IC_K] = np.where(status == ST_SUCCESS, kb, kfail)
        st.IC[:, IC_STATUS] = status
        st.IC[:, IC_KFAIL] = np.where(status == ST_SUCCESS, -1, kfail)
        st.IC[:, IC_WHERE] = W_NONE
        acc = back(ACC)
        st.FC[:, FC_ENERGY], st.FC[:, FC_LENGTH], st.FC[:, FC_TV], st.FC[:, FC_TV2], st.FC[:, FC_XMAX] = acc.T
        st.LAST[...] = back(LAST)
        empty = types.SimpleNamespace(
            T=np.empty((0, 1)),
            Y=np.empty((0, 1, 4, n)),
            U=np.empty((0, 1, n)),
            D=np.empty((0, 1, n)),
            E=np.empty((0, 1)),
            L=np.empty((0, 1)),
        )
        return self._finish(st, empty, interrupted)

    def run(self, y0, *, dt, nsteps, save_k, tol, obs_tol, dp=None, cp=None, online=False):
        """Simulate one trajectory from ``y0`` (4, n); returns a namespace of raw outputs (batch of one)."""
        n = y0.shape[1]
        dp = self.plant.disturbance_params if dp is None else dp
        cp = self.controller.cp if cp is None else cp
        cap = save_k.shape[0] + 1
        out = types.SimpleNamespace(
            T=np.empty((1, cap)),
            Y=np.empty((1, cap, 4, n)),
            U=np.empty((1, cap, n)),
            D=np.empty((1, cap, n)),
            E=np.empty((1, cap)),
            L=np.empty((1, cap)),
        )
        raw = self._go(
            y0[None],
            np.ascontiguousarray(np.atleast_2d(dp), float),
            np.ascontiguousarray(np.atleast_2d(cp), float),
            dt,
            nsteps,
            tol,
            obs_tol,
            np.zeros(1, np.int64),
            save_k,
            out,
            1,
            online,
        )
        return raw

    def run_batch(
        self,
        Y0,
        *,
        dt,
        nsteps,
        tol,
        obs_tol,
        DP=None,
        CP=None,
        keep=(),
        save_k=None,
        threads=None,
        online=False,
        vectorized=None,
    ):
        """Simulate B trajectories from ``Y0`` (B, 4, n) on ``threads`` threads; returns raw outputs.

        ``vectorized``: None runs the vectorized kernel (ftsc._simd) whenever it can
        (:meth:`vector_reason`), True requires it, False runs the scalar loop.  Kept
        trajectories always run on the scalar loop (bit for bit :func:`ftsc.simulate`).
        ``raw.kernel`` says which ran: "vector", "scalar" or "vector+scalar".
        """
        B, _, n = Y0.shape
        DP = np.atleast_2d(self.plant.disturbance_params) if DP is None else DP
        CP = np.atleast_2d(self.controller.cp) if CP is None else CP
        DP, CP = np.ascontiguousarray(DP, float), np.ascontiguousarray(CP, float)
        threads = default_threads() if threads is None else threads
        reason = self.vector_reason()
        if vectorized and reason:
            from ._checks import InputValueError

            raise InputValueError(f"vectorized=True, but the vectorized batch kernel cannot run this loop: {reason}")
        save_k = np.empty(0, np.int64) if save_k is None else save_k
        keep = [int(k) for k in keep]
        if reason is not None or vectorized is False:
            raw = self._scalar_batch(Y0, DP, CP, dt, nsteps, tol, obs_tol, keep, save_k, threads, online)
            raw.kernel = "scalar"
            return raw
        if not keep:
            raw = self._go_vector(Y0, DP, CP, dt, nsteps, tol, obs_tol, threads, online)
            raw.kernel = "vector"
            return raw
        rest = np.setdiff1d(np.arange(B), keep)
        rows = lambda A, idx: A if A.shape[0] == 1 else np.ascontiguousarray(A[idx])  # noqa: E731
        sc = self._scalar_batch(
            Y0[keep],
            rows(DP, keep),
            rows(CP, keep),
            dt,
            nsteps,
            tol,
            obs_tol,
            list(range(len(keep))),
            save_k,
            threads,
            online,
        )
        if rest.size == 0:
            sc.kernel = "scalar"
            return sc
        ve = self._go_vector(
            np.ascontiguousarray(Y0[rest]), rows(DP, rest), rows(CP, rest), dt, nsteps, tol, obs_tol, threads, online
        )
        merged = types.SimpleNamespace(out=sc.out, interrupted=sc.interrupted or ve.interrupted, kernel="vector+scalar")
        for name in ("status", "kfail", "where", "saved", "energy", "length", "tv", "tv2", "xmax", "last_above", "Y"):
            a, b = getattr(sc, name), getattr(ve, name)
            m = np.empty((B,) + a.shape[1:], a.dtype)
            m[keep] = a
            m[rest] = b
            setattr(merged, name, m)
        return merged

    def _scalar_batch(self, Y0, DP, CP, dt, nsteps, tol, obs_tol, keep, save_k, threads, online):
        B, _, n = Y0.shape
        slot = np.full(B, -1, np.int64)
        for m, k in enumerate(keep):
            slot[k] = m
        nk, cap = len(keep), save_k.shape[0] + 1
        out = types.SimpleNamespace(
            T=np.full((nk, cap), np.nan),
            Y=np.full((nk, cap, 4, n), np.nan),
            U=np.full((nk, cap, n), np.nan),
            D=np.full((nk, cap, n), np.nan),
            E=np.full((nk, cap), np.nan),
            L=np.full((nk, cap), np.nan),
        )
        return self._go(Y0, DP, CP, dt, nsteps, tol, obs_tol, slot, save_k, out, threads, online)

    @staticmethod
    def _finish(st, out, interrupted):
        return types.SimpleNamespace(
            status=st.IC[:, IC_STATUS].copy(),
            kfail=st.IC[:, IC_KFAIL].copy(),
            where=st.IC[:, IC_WHERE].copy(),
            saved=st.IC[:, IC_SAVED].copy(),
            energy=st.FC[:, FC_ENERGY].copy(),
            length=st.FC[:, FC_LENGTH].copy(),
            tv=st.FC[:, FC_TV].copy(),
            tv2=st.FC[:, FC_TV2].copy(),
            xmax=np.sqrt(st.FC[:, FC_XMAX]),
            last_above=st.LAST,
            Y=st.Y,
            out=out,
            interrupted=interrupted,
        )

    # ------------------------------------------------------------ messages
    def failure_message(self, status, where, kfail, dt, y, dp=None, cp=None) -> str:
        """One line: what stopped trajectory and when; a user function's exception is re-raised to read it."""
        st = _STATUS_OF[int(status)]
        t = kfail * dt
        at = f"at t = {t:.6g} s (step {kfail})"
        if st is Status.DIVERGED:
            return f"stopped: non-finite state or input {at}"
        if st is Status.SINGULAR_G0:
            return f"stopped: G0 is singular {at}; (7) needs G0 invertible"
        if st is Status.NONFINITE_G0:
            return f"stopped: G0 has a non-finite entry {at}"
        if st is Status.INTERRUPTED:
            return f"interrupted (Ctrl-C) {at}; the samples computed so far are kept"
        name = _WHERE.get(int(where), "a function")
        detail = self._reraise(int(where), y, t, dp, cp)
        kind = "plant function" if st is Status.PLANT_ERROR else "controller"
        return f"stopped: the {kind} {name} raised {detail} {at}"

    def _reraise(self, where, y, t, dp, cp) -> str:
        """Call the failed function again at the failure state in Python to read its exception."""
        p, c = self.plant, self.controller
        n = p.n
        x1, x2 = np.array(y[0]), np.array(y[1])
        dp = p.disturbance_params if dp is None else dp
        cp = c.cp if cp is None else cp
        calls: dict[int, tuple] = {
            W_F0: (p.f0, (x1, x2, t, p.f0_params, np.empty(n))),
            W_G0: (p.G0, (x1, x2, t, p.G0_params, np.empty((n, n)))),
            W_DIST: (
                p.disturbance,
                ((x1, x2, t, dp, np.empty(n)) if p.disturbance_takes_state else (t, dp, np.empty(n))),
            ),
        }
        if where in calls:
            fn, args = calls[where]
        else:
            f0v = np.empty(n)
            try:
                p.f0(x1, x2, t, p.f0_params, f0v)
            except Exception:  # noqa: BLE001 - only a best effort for the message
                f0v[:] = 0.0
            fn, args = c.law, (x1, x2, np.array(y[3]), f0v, cp, np.empty(n))
        for f in (getattr(fn, "py_func", None), fn):
            if f is None:
                continue
            try:
                f(*args)
            except Exception as e:  # noqa: BLE001 - the user's own exception, reported verbatim
                return f"{type(e).__name__}: {e}"
        return "an exception (at an RK4 stage state; it does not recur at the step's state)"


def _wait_ignoring_interrupts(fut):
    while True:
        try:
            fut.result()
            return
        except KeyboardInterrupt:
            continue
        except Exception:  # noqa: BLE001 - the first error is re-raised by the caller
            return


def status_name(code) -> Status:
    return _STATUS_OF[int(code)]
