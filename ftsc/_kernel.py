"""The one simulator kernel: zero-order-hold control, fixed-step integration.

Every simulation in ftsc runs the loop written once in :func:`_run_source`; the
state of a trajectory is a (4, n) array with rows x1, x2, z0, z1.  The loop calls
the plant functions and the control law by the global names ``F0``, ``G0F``,
``DIST`` and ``LAW``:

* :data:`run_builtin` binds them to the built-in plants and laws (selected by a
  code in the last entry of each parameter array) and is compiled once and
  cached on disk;
* :func:`kernel_for` binds them to a user's functions: Numba-compiled ones give
  a compiled loop (compiled on first use in each process; Numba cannot cache
  code specialised on other jitted functions across processes), plain Python
  ones run the same source in the interpreter.
"""

from __future__ import annotations

import math
import types

import numba

import numpy as np

from ._jit import njit, njit_leaf
from .observer import _observer_component

STATUS_SUCCESS = 0
STATUS_DIVERGED = 1
STATUS_SINGULAR = 2

METHOD_EULER = 0
METHOD_RK4 = 1

_SINGULAR_RTOL = 1e-13


@njit_leaf(inline="always")
def _solve_neg(G, v, u, LU):
    """Solve ``G u = -v`` by Gaussian elimination with partial pivoting.

    Returns False (and leaves u undefined) when G is numerically singular
    (a pivot below 1e-13 times the largest entry) or not finite.
    """
    n = v.shape[0]
    diagonal = True
    for i in range(n):
        for j in range(n):
            if i != j and G[i, j] != 0.0:
                diagonal = False
    if diagonal:
        gmax = 0.0
        for i in range(n):
            a = abs(G[i, i])
            if not (a <= 1e300):
                return False
            if a > gmax:
                gmax = a
        for i in range(n):
            if not (abs(G[i, i]) > _SINGULAR_RTOL * gmax):
                return False
            u[i] = -v[i] / G[i, i]
        return True
    gmax = 0.0
    for i in range(n):
        u[i] = -v[i]
        for j in range(n):
            LU[i, j] = G[i, j]
            a = abs(G[i, j])
            if not (a <= 1e300):
                return False
            if a > gmax:
                gmax = a
    if gmax == 0.0:
        return False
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
            return False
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
    return True


@njit_leaf
def _diagonal_inverse(G, ginv):
    """If G is diagonal and not singular (as judged by :func:`_solve_neg`), write 1/G_ii; else False."""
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
def _deriv(Ys, s_in, fv, G, d, u, og, K, s_out):
    """d/dt [x1, x2, z0, z1] of plant (7) and observer (13) with u held.

    Reads the state ``Ys[s_in]`` (rows x1, x2, z0, z1), writes ``K[s_out]``;
    fv = f0, G = G0 and d = Delta sampled at that state.  Element-wise, so no
    array views are created in the loop.
    """
    n = fv.shape[0]
    for i in range(n):
        acc = fv[i]
        for j in range(n):
            acc += G[i, j] * u[j]
        x2i = Ys[s_in, 1, i]
        K[s_out, 0, i] = x2i
        K[s_out, 1, i] = acc + d[i]
        dz0, dz1 = _observer_component(Ys[s_in, 2, i] - x2i, Ys[s_in, 3, i], acc, og[0], og[1], og[2], og[3])
        K[s_out, 2, i] = dz0
        K[s_out, 3, i] = dz1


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


# Bound per variant by _clone (see the module docstring); None in the plain source.
F0 = G0F = DIST = LAW = LOOP = None


def _run_source(f0p, g0p, dp, cp, og, use_obs, g0_const, y0, dt, nsteps, method, save_k,
         T_out, Y_out, U_out, D_out, E_out, L_out, tol, obs_tol, last_above, out_scalars):
    """Simulate one trajectory: the single loop behind every simulator in ftsc.

    Zero-order hold: at each step the plant functions and the law are sampled at
    (x, t_k), u = -G0^-1 v is held, and [x1, x2, z0, z1] advance by Euler
    (method 0) or RK4 (method 1).  The plant functions and the law are called
    here directly (not through helpers) so Numba compiles them into the loop.

    ``y0`` is (4, n): rows x1, x2, z0, z1.  Saves at the step indices ``save_k``
    (increasing) into ``T_out``, ``Y_out`` (n_saved, 4, n), ``U_out``, ``D_out``,
    ``E_out``, ``L_out``.  Online metrics (for runs that save nothing):
    ``last_above[i]`` is the last step at which |x1_i| > tol[i] (-1 if never),
    ``last_above[n]`` the last step at which ||z1 - Delta|| > obs_tol;
    ``out_scalars`` receives [energy, path length] at the end.

    Returns ``(status, k, n_saved)``: k is the step at which a failure happened.
    """
    n = y0.shape[1]
    # YS[0] is the state, YS[1] the RK4 stage state; all work arrays are made here, once,
    # so the loop itself allocates nothing (it is compiled without reference counting).
    YS = np.empty((2, 4, n))
    YS[0] = y0
    return LOOP(f0p, g0p, dp, cp, og, use_obs, g0_const, YS, dt, nsteps, method, save_k,
                T_out, Y_out, U_out, D_out, E_out, L_out, tol, obs_tol, last_above, out_scalars,
                np.empty(n), np.empty((n, n)), np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n),
                np.empty((4, 4, n)), np.empty(n))


def _loop_source(f0p, g0p, dp, cp, og, use_obs, g0_const, YS, dt, nsteps, method, save_k,
                 T_out, Y_out, U_out, D_out, E_out, L_out, tol, obs_tol, last_above, out_scalars,
                 fv, G, LU, d, v, u, K, ginv):
    """The step loop of :func:`_run_source` (work arrays passed in).

    With ``g0_const`` (a plant whose G0 does not change) G0 is sampled once; if
    it is diagonal its reciprocal is kept and u = -v * G0^-1 costs n products.
    """
    gdiag = False
    n = YS.shape[2]
    Y = YS[0]
    x1 = YS[0, 0]
    x2 = YS[0, 1]
    z1 = YS[0, 3]
    yt1 = YS[1, 0]
    yt2 = YS[1, 1]
    nstages = 1 if method == 0 else 4
    for i in range(n + 1):
        last_above[i] = -1
    energy = 0.0
    length = 0.0
    j = 0
    status = STATUS_SUCCESS
    kfail = nsteps
    for k in range(nsteps + 1):
        t = k * dt
        # ---- sample and hold the controller
        F0(x1, x2, t, f0p, fv)
        if k == 0 or not g0_const:
            G0F(x1, x2, t, g0p, G)
            gdiag = g0_const and _diagonal_inverse(G, ginv)
        DIST(t, dp, d)
        if use_obs:
            LAW(x1, x2, z1, fv, cp, v)
        else:
            LAW(x1, x2, d, fv, cp, v)  # ideal estimate: the true Delta
        if gdiag:
            for i in range(n):
                u[i] = -v[i] * ginv[i]
        elif not _solve_neg(G, v, u, LU):
            status = STATUS_SINGULAR
            kfail = k
            break
        if not _finite(u):
            status = STATUS_DIVERGED
            kfail = k
            break
        # ---- online metrics and saving
        ee = 0.0
        for i in range(n):
            if abs(x1[i]) > tol[i]:
                last_above[i] = k
            e = z1[i] - d[i]
            ee += e * e
        if ee > obs_tol * obs_tol:
            last_above[n] = k
        if j < save_k.shape[0] and k == save_k[j]:
            T_out[j] = t
            for r in range(4):
                for i in range(n):
                    Y_out[j, r, i] = YS[0, r, i]
            for i in range(n):
                U_out[j, i] = u[i]
                D_out[j, i] = d[i]
            E_out[j] = energy
            L_out[j] = length
            j += 1
        if k == nsteps:
            break
        uu = 0.0
        vv = 0.0
        for i in range(n):
            uu += u[i] * u[i]
            vv += x2[i] * x2[i]
        energy += uu * dt
        length += math.sqrt(vv) * dt
        # ---- integrate plant and observer over [t, t + dt] with u held
        _deriv(YS, 0, fv, G, d, u, og, K, 0)
        for s in range(1, nstages):
            h = dt if s == 3 else 0.5 * dt
            for r in range(4):
                for i in range(n):
                    YS[1, r, i] = YS[0, r, i] + h * K[s - 1, r, i]
            F0(yt1, yt2, t + h, f0p, fv)
            if not g0_const:
                G0F(yt1, yt2, t + h, g0p, G)
            DIST(t + h, dp, d)
            _deriv(YS, 1, fv, G, d, u, og, K, s)
        if nstages == 1:
            for r in range(4):
                for i in range(n):
                    YS[0, r, i] += dt * K[0, r, i]
        else:
            for r in range(4):
                for i in range(n):
                    YS[0, r, i] += dt / 6.0 * (K[0, r, i] + 2.0 * K[1, r, i] + 2.0 * K[2, r, i] + K[3, r, i])
        if not _finite2(Y):
            status = STATUS_DIVERGED
            kfail = k + 1
            break
    out_scalars[0] = energy
    out_scalars[1] = length
    return status, kfail, j


def _clone(fn, **bind):
    g = dict(fn.__globals__)
    g.update(bind)
    return types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)


# ---------------------------------------------------------------- built-ins
# Imported here (not at the top) to keep the plant/controller modules free of
# kernel imports; they only hold laws and plant functions.
from .controllers import BUILTIN_LAWS, _ew_law, _sync_law, _zero_law  # noqa: E402
from .plants import BUILTIN_F0, BUILTIN_G0, BUILTIN_DIST, _const_G0, _diag_f0, _linear_f0, _sinusoid  # noqa: E402


# The code of each built-in is the *last* entry of its parameter array; the
# built-in functions index their parameters from the front, so the full array is
# passed on unchanged (no slicing in the loop).


@njit_leaf(inline="always")
def _builtin_f0(x1, x2, t, p, out):
    if p[p.shape[0] - 1] == 0.0:
        _diag_f0(x1, x2, t, p, out)
    else:
        _linear_f0(x1, x2, t, p, out)


@njit_leaf(inline="always")
def _builtin_G0(x1, x2, t, p, out):
    _const_G0(x1, x2, t, p, out)


@njit_leaf(inline="always")
def _builtin_dist(t, p, out):
    _sinusoid(t, p, out)


@njit_leaf(inline="always")
def _builtin_law(x1, x2, zhat, f0v, cp, v):
    code = cp[cp.shape[0] - 1]
    if code == 0.0:
        _sync_law(x1, x2, zhat, f0v, cp, v)
    elif code == 1.0:
        _ew_law(x1, x2, zhat, f0v, cp, v)
    else:
        _zero_law(x1, x2, zhat, f0v, cp, v)


#: the built-in loop, compiled without NRT reference counting (it allocates nothing; see ftsc._jit)
loop_builtin = njit_leaf(_clone(_loop_source, F0=_builtin_f0, G0F=_builtin_G0, DIST=_builtin_dist,
                                LAW=_builtin_law))
run_builtin = njit(_clone(_run_source, LOOP=loop_builtin))

_KERNELS: dict = {}


def is_builtin(plant, law) -> bool:
    return (plant.f0 in BUILTIN_F0 and plant.G0 in BUILTIN_G0 and plant.disturbance in BUILTIN_DIST
            and law in BUILTIN_LAWS)


def kernel_for(plant, law):
    """``(run, f0p, g0p, dp, law_code)``: the loop for this plant and law and how to pack parameters.

    Built-in plant and law: the cached :data:`run_builtin`, with each parameter
    array suffixed by its code.  Otherwise a variant bound to the user's
    functions (compiled if they all are, else interpreted), memoised per process.
    """
    if is_builtin(plant, law):
        return (run_builtin,
                np.concatenate([plant.f0_params, [BUILTIN_F0[plant.f0]]]),
                np.concatenate([plant.G0_params, [BUILTIN_G0[plant.G0]]]),
                np.concatenate([plant.disturbance_params, [BUILTIN_DIST[plant.disturbance]]]),
                BUILTIN_LAWS[law])
    compiled = plant.compiled and isinstance(law, numba.core.registry.CPUDispatcher)
    key = (plant.f0, plant.G0, plant.disturbance, law, compiled)
    run = _KERNELS.get(key)
    if run is None:
        loop = _clone(_loop_source, F0=plant.f0, G0F=plant.G0, DIST=plant.disturbance, LAW=law)
        if compiled:  # user functions may allocate: keep reference counting on
            loop = numba.njit(error_model="numpy")(loop)
        run = _clone(_run_source, LOOP=loop)
        if compiled:
            run = numba.njit(error_model="numpy")(run)
        _KERNELS[key] = run
    return run, plant.f0_params, plant.G0_params, plant.disturbance_params, None
