"""Rigid-body attitude with modified Rodrigues parameters (MRP): all three axes arriving together.

    sigma' = B(sigma) omega / 4,    J omega' = -omega x (J omega) + tau + tau_d(t),
    B(sigma) = (1 - sigma^T sigma) I + 2 [sigma x] + 2 sigma sigma^T,

in the form (7) with x1 = sigma (the attitude error, a 3-vector; |sigma| <= 1
covers every rotation up to 180 degrees) and x2 = sigma':

    sigma'' = B'(sigma, sigma') omega / 4 - B J^-1 (omega x J omega) / 4 + B J^-1 tau / 4 + B J^-1 tau_d / 4,

so f0 = (B' omega - B J^-1 (omega x J omega)) / 4, G0 = B J^-1 / 4 and the
disturbance Delta = B J^-1 tau_d(t) / 4, with omega = 4 B^T sigma' / (1 + sigma^T sigma)^2
(B B^T = (1 + sigma^T sigma)^2 I).  J is diagonal (principal axes) and tau_d a
sinusoidal torque.  Checked against a SymPy derivation from the kinematics and
Euler's equations and for the conservation of the rotational energy
omega^T J omega / 2 with no torque (tests/test_plants.py).

Reference: H. Schaub and J. L. Junkins, *Analytical Mechanics of Space Systems*,
AIAA, 2003 (MRP kinematics, section 3.7).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import AffinePlant

__all__ = [
    "INERTIA",
    "TORQUE",
    "attitude_f0",
    "attitude_G0",
    "attitude_disturbance",
    "rigid_body_attitude",
    "omega_of",
    "assumption1",
]

#: principal moments of inertia J1, J2, J3 [kg m^2] (a small satellite)
INERTIA = np.array([1.2, 0.9, 0.6])
#: tau_d(t) = a sin(w t + phi) [N m] per axis: a1..3, w1..3, phi1..3
TORQUE = np.array([0.02, 0.015, 0.01, 0.3, 0.5, 0.7, 0.0, 1.0, 2.0])


@numba.njit(cache=True)
def _B(s, out):
    ss = s[0] * s[0] + s[1] * s[1] + s[2] * s[2]
    a = 1.0 - ss
    out[0, 0] = a + 2.0 * s[0] * s[0]
    out[0, 1] = 2.0 * (s[0] * s[1] - s[2])
    out[0, 2] = 2.0 * (s[0] * s[2] + s[1])
    out[1, 0] = 2.0 * (s[1] * s[0] + s[2])
    out[1, 1] = a + 2.0 * s[1] * s[1]
    out[1, 2] = 2.0 * (s[1] * s[2] - s[0])
    out[2, 0] = 2.0 * (s[2] * s[0] - s[1])
    out[2, 1] = 2.0 * (s[2] * s[1] + s[0])
    out[2, 2] = a + 2.0 * s[2] * s[2]
    return ss


@numba.njit(cache=True)
def _omega(s, ds, Bm, w):
    """omega = 4 B^T sigma' / (1 + sigma^T sigma)^2."""
    ss = _B(s, Bm)
    c = 4.0 / ((1.0 + ss) * (1.0 + ss))
    for i in range(3):
        w[i] = c * (Bm[0, i] * ds[0] + Bm[1, i] * ds[1] + Bm[2, i] * ds[2])


@numba.njit(cache=True)
def attitude_f0(x1, x2, t, p, out):
    """f0 = (B'(sigma, sigma') omega - B J^-1 (omega x J omega)) / 4."""
    Bm = np.empty((3, 3))
    w = np.empty(3)
    _omega(x1, x2, Bm, w)
    J0, J1, J2 = p[0], p[1], p[2]
    # Euler's gyroscopic term J^-1 (omega x J omega)
    g0 = (w[1] * J2 * w[2] - w[2] * J1 * w[1]) / J0
    g1 = (w[2] * J0 * w[0] - w[0] * J2 * w[2]) / J1
    g2 = (w[0] * J1 * w[1] - w[1] * J0 * w[0]) / J2
    sd = x1[0] * x2[0] + x1[1] * x2[1] + x1[2] * x2[2]
    for i in range(3):
        # B' omega = -2 (sigma . sigma') omega + 2 sigma' x omega + 2 (sigma' sigma^T + sigma sigma'^T) omega
        sw = x1[0] * w[0] + x1[1] * w[1] + x1[2] * w[2]
        dw = x2[0] * w[0] + x2[1] * w[1] + x2[2] * w[2]
        if i == 0:
            cr = x2[1] * w[2] - x2[2] * w[1]
        elif i == 1:
            cr = x2[2] * w[0] - x2[0] * w[2]
        else:
            cr = x2[0] * w[1] - x2[1] * w[0]
        bdw = -2.0 * sd * w[i] + 2.0 * cr + 2.0 * (x2[i] * sw + x1[i] * dw)
        out[i] = 0.25 * (bdw - (Bm[i, 0] * g0 + Bm[i, 1] * g1 + Bm[i, 2] * g2))


@numba.njit(cache=True)
def attitude_G0(x1, x2, t, p, out):
    """G0 = B(sigma) J^-1 / 4."""
    _B(x1, out)
    for i in range(3):
        for j in range(3):
            out[i, j] = 0.25 * out[i, j] / p[j]


@numba.njit(cache=True)
def attitude_disturbance(x1, x2, t, p, out):
    """Delta = B(sigma) J^-1 tau_d(t) / 4 (p = J then a, w, phi)."""
    Bm = np.empty((3, 3))
    _B(x1, Bm)
    for i in range(3):
        acc = 0.0
        for j in range(3):
            acc += Bm[i, j] * p[3 + j] * math.sin(p[6 + j] * t + p[9 + j]) / p[j]
        out[i] = 0.25 * acc


def omega_of(sigma, dsigma) -> np.ndarray:
    """The body rate omega of an attitude sigma and its rate sigma' (arrays (..., 3)).

    Parameters
    ----------
    sigma, dsigma : array_like (..., 3)
        MRP attitudes and their rates.

    Returns
    -------
    ndarray (..., 3)
        ``4 B(sigma)^T sigma' / (1 + sigma^T sigma)^2``.
    """
    s, ds = np.atleast_2d(np.asarray(sigma, float)), np.atleast_2d(np.asarray(dsigma, float))
    out = np.empty_like(s)
    Bm, w = np.empty((3, 3)), np.empty(3)
    for k in range(s.shape[0]):
        _omega(s[k], ds[k], Bm, w)
        out[k] = w
    return out.reshape(np.shape(sigma))


def assumption1(inertia=INERTIA, torque=TORQUE, s_max: float = 1.0, w_max: float = 2.0) -> tuple[float, float]:
    """sigma and delta of Assumption 1, analytic bounds for ``|sigma| <= s_max``, ``||omega|| <= w_max``.

    ``||B|| = 1 + |sigma|^2``, ``||B'|| <= (2 + 6 |sigma|) ||sigma'||`` and
    ``||sigma'|| <= (1 + |sigma|^2) ||omega|| / 4``; with z1(0) = 0,
    ``sigma >= ||Delta(0)|| = ||B J^-1 tau_d(0)|| / 4``, and
    ``delta >= sup ||d/dt (B J^-1 tau_d / 4)||``.

    Parameters
    ----------
    inertia, torque : array_like, optional
        J1..3 and the disturbance torque's a1..3, w1..3, phi1..3.
    s_max, w_max : float, optional
        The region the bounds hold on (default ``|sigma| <= 1``, ``||omega|| <= 2`` rad/s).

    Returns
    -------
    sigma, delta : float
    """
    J = np.asarray(inertia, float)
    a, w, ph = np.asarray(torque, float).reshape(3, 3)
    jinv = 1.0 / J.min()
    nB = 1.0 + s_max**2
    v = nB * w_max / 4.0
    sigma = 0.25 * nB * float(np.linalg.norm(a * np.sin(ph) / J))
    delta = 0.25 * (
        (2.0 + 6.0 * s_max) * v * jinv * float(np.linalg.norm(a)) + nB * jinv * float(np.linalg.norm(a * w))
    )
    return sigma, delta


def rigid_body_attitude(inertia=INERTIA, torque=TORQUE, s_max: float = 1.0, w_max: float = 2.0) -> AffinePlant:
    """The rigid-body attitude plant (n = 3) with its declared delta (:func:`assumption1`).

    Parameters
    ----------
    inertia : array_like (3,), optional
        Principal moments of inertia (default :data:`INERTIA`).
    torque : array_like (9,), optional
        Disturbance torque a1..3, w1..3, phi1..3 (default :data:`TORQUE`).
    s_max, w_max : float, optional
        The region the declared delta holds on.

    Returns
    -------
    AffinePlant
    """
    J = np.ascontiguousarray(inertia, float)
    tq = np.ascontiguousarray(torque, float)
    _, delta = assumption1(J, tq, s_max, w_max)
    return AffinePlant(
        3,
        attitude_f0,
        attitude_G0,
        attitude_disturbance,
        J,
        J,
        np.concatenate([J, tq]),
        delta_bound=delta,
        name="rigid-body attitude (MRP)",
    )
