"""The one simulator kernel: zero-order-hold control, fixed-step integration.

Single-trajectory and batch simulators both advance a trajectory with
:func:`_controls` (sample the controller) and :func:`_advance` (integrate plant
and observer over one step with the control held).  The state of a trajectory is
one vector ``y = [x1, x2, z0, z1]`` of length 4n.

Plant functions and the control law are passed in as arguments (Numba
first-class dispatchers), so user plants compile into the same loop.  For plain
Python plant functions the same source runs uncompiled (:func:`python_version`).
"""

from __future__ import annotations

import math
import types

import numpy as np

from ._jit import njit, prange
from .observer import _observer_rhs

STATUS_SUCCESS = 0
STATUS_DIVERGED = 1
STATUS_SINGULAR = 2

METHOD_EULER = 0
METHOD_RK4 = 1

_SINGULAR_RTOL = 1e-13


@njit
def _solve_neg(G, v, u, LU):
    """Solve ``G u = -v`` by Gaussian elimination with partial pivoting.

    Returns False (and leaves u undefined) when G is numerically singular
    (a pivot below 1e-13 times the largest entry) or not finite.
    """
    n = v.shape[0]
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


@njit
def _controls(f0, f0p, G0, g0p, dist, dp, law, cp, use_obs, y, t, n, fv, G, d, v, u, LU):
    """Sample the plant functions and the controller at (y, t); writes u. False if G0 singular."""
    x1 = y[0:n]
    x2 = y[n:2 * n]
    f0(x1, x2, t, f0p, fv)
    G0(x1, x2, t, g0p, G)
    dist(t, dp, d)
    if use_obs:
        law(x1, x2, y[3 * n:4 * n], fv, cp, v)
    else:
        law(x1, x2, d, fv, cp, v)  # ideal estimate: the true Delta
    return _solve_neg(G, v, u, LU)


@njit
def _deriv(f0, f0p, G0, g0p, dist, dp, og, y, t, u, n, evaluate, fv, G, d, known, dy):
    """dy/dt of plant (7) and observer (13) with u held; f0/G0/Delta re-sampled if ``evaluate``."""
    x1 = y[0:n]
    x2 = y[n:2 * n]
    if evaluate:
        f0(x1, x2, t, f0p, fv)
        G0(x1, x2, t, g0p, G)
        dist(t, dp, d)
    for i in range(n):
        acc = fv[i]
        for j in range(n):
            acc += G[i, j] * u[j]
        known[i] = acc
        dy[i] = x2[i]
        dy[n + i] = acc + d[i]
    _observer_rhs(y[2 * n:3 * n], y[3 * n:4 * n], x2, known, og, dy[2 * n:3 * n], dy[3 * n:4 * n])


@njit
def _advance(f0, f0p, G0, g0p, dist, dp, og, y, t, dt, u, n, method, fv, G, d, known, k1, k2, k3, k4, ytmp):
    """Advance y by one step dt with u held (f0, G0, Delta at (y, t) already in fv, G, d)."""
    m = 4 * n
    _deriv(f0, f0p, G0, g0p, dist, dp, og, y, t, u, n, False, fv, G, d, known, k1)
    if method == 0:
        for i in range(m):
            y[i] += dt * k1[i]
        return
    h2 = 0.5 * dt
    for i in range(m):
        ytmp[i] = y[i] + h2 * k1[i]
    _deriv(f0, f0p, G0, g0p, dist, dp, og, ytmp, t + h2, u, n, True, fv, G, d, known, k2)
    for i in range(m):
        ytmp[i] = y[i] + h2 * k2[i]
    _deriv(f0, f0p, G0, g0p, dist, dp, og, ytmp, t + h2, u, n, True, fv, G, d, known, k3)
    for i in range(m):
        ytmp[i] = y[i] + dt * k3[i]
    _deriv(f0, f0p, G0, g0p, dist, dp, og, ytmp, t + dt, u, n, True, fv, G, d, known, k4)
    for i in range(m):
        y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit
def _finite(y):
    for i in range(y.shape[0]):
        if not (abs(y[i]) <= 1e300):
            return False
    return True


@njit
def _run(f0, f0p, G0, g0p, dist, dp, law, cp, og, use_obs, y0, dt, nsteps, method, save_k,
         T_out, Y_out, U_out, D_out, E_out, L_out):
    """Simulate one trajectory; save at the step indices ``save_k`` (increasing, last = nsteps).

    Returns ``(status, k, n_saved)``: k is the step at which a failure happened.
    """
    n = y0.shape[0] // 4
    y = y0.copy()
    fv = np.empty(n)
    G = np.empty((n, n))
    LU = np.empty((n, n))
    d = np.empty(n)
    v = np.empty(n)
    u = np.empty(n)
    known = np.empty(n)
    k1 = np.empty(4 * n)
    k2 = np.empty(4 * n)
    k3 = np.empty(4 * n)
    k4 = np.empty(4 * n)
    ytmp = np.empty(4 * n)
    energy = 0.0
    length = 0.0
    j = 0
    for k in range(nsteps + 1):
        t = k * dt
        ok = _controls(f0, f0p, G0, g0p, dist, dp, law, cp, use_obs, y, t, n, fv, G, d, v, u, LU)
        if not ok:
            return STATUS_SINGULAR, k, j
        if not _finite(u):
            return STATUS_DIVERGED, k, j
        if j < save_k.shape[0] and k == save_k[j]:
            T_out[j] = t
            for i in range(4 * n):
                Y_out[j, i] = y[i]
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
            vv += y[n + i] * y[n + i]
        energy += uu * dt
        length += math.sqrt(vv) * dt
        _advance(f0, f0p, G0, g0p, dist, dp, og, y, t, dt, u, n, method, fv, G, d, known, k1, k2, k3, k4, ytmp)
        if not _finite(y):
            return STATUS_DIVERGED, k + 1, j
    return STATUS_SUCCESS, nsteps, j


def python_version(fn, _cache={}):
    """The uncompiled source of a kernel function, calling uncompiled helpers.

    Used for plants whose functions are plain Python: the very same loop runs in
    the interpreter; compiled leaf laws (sign functions, observer, controller) are
    still called, with arrays only.
    """
    name = fn.py_func.__name__
    if name in _cache:
        return _cache[name]
    g = dict(fn.py_func.__globals__)
    for helper in ("_controls", "_deriv", "_advance", "_run_one"):
        if helper in fn.py_func.__code__.co_names:
            g[helper] = python_version(g[helper])
    py = types.FunctionType(fn.py_func.__code__, g, name, fn.py_func.__defaults__, fn.py_func.__closure__)
    _cache[name] = py
    return py
