"""An independent implementation of the closed loop, in plain NumPy, as a test oracle.

It is written from the paper's equations only -- (13) with the output error, (28)-(36) with
(41)-(43) and the -J form, (44)-(48) with the factor 2 of (46) -- and shares no code with ftsc:
the switching constants (35)-(36), (47)-(48) are computed here again.  The loop is the same
sampled-data scheme (zero-order hold, explicit Euler for plant and observer), so on the
Table 2 plant ftsc and this oracle must agree to rounding.  ``benchmarks/run.py`` times it
as the "plain NumPy step loop" baseline.
"""

from __future__ import annotations

import math

import numpy as np

# Table 2
K1, K2, K3, LAM = 10.0, 50.0, 20.0, 11.0 / 9.0
A1, B1, P1, G1, EPS = 1.0, 0.2, 7.0 / 13.0, 15.0 / 9.0, 1e-4
A2, B2, P2, G2 = 5.0, 0.2, 7.0 / 13.0, 15.0 / 9.0
F0_GAIN, G0_DIAG = 5.0, 2.0


def disturbance(t):
    return np.array([2.0, 3.0 * math.sin(0.02 * math.pi * t), 4.0 * math.sin(0.05 * math.pi * t + math.pi / 2)])


def sig(x, a):
    """sign(x) |x|^a, element-wise (4)."""
    return np.sign(x) * np.abs(x) ** a


def sync_law(x1, x2, zhat, f0, eps=EPS):
    """v of (28): u = -G0^-1 v, with the switching manifold (29)-(30) and (41)-(43)."""
    l1 = A1 * (4 / 3 - P1 / 3) * eps ** (P1 - 1) + B1 * (4 / 3 - G1 / 3) * eps ** (G1 - 1)  # (35)
    l2 = A1 * (P1 / 3 - 1 / 3) * eps ** (P1 - 4) + B1 * (G1 / 3 - 1 / 3) * eps ** (G1 - 4)  # (36)
    r = np.linalg.norm(x1)
    rho2 = A1 * r ** (P1 - 1) + B1 * r ** (G1 - 1) if r > 0 else 0.0  # (34)
    s_star = x2 + rho2 * x1  # (32)
    if np.all(s_star == 0):
        s_s = rho2 * x1
        J = (
            (A1**2 * P1 * r ** (2 * P1 - 2) + B1**2 * G1 * r ** (2 * G1 - 2) + A1 * B1 * (P1 + G1) * r ** (P1 + G1 - 2))
            * x1
            if r > 0
            else 0 * x1
        )  # (43)
        ds = -J  # (41), -J
    elif r > eps:
        rho1 = A1 * (P1 - 1) * r ** (P1 - 3) + B1 * (G1 - 1) * r ** (G1 - 3)  # (33)
        s_s = rho2 * x1  # (29)
        ds = rho1 * x1 * (x1 @ x2) + rho2 * x2  # (30)
    else:
        s_s = (l1 + l2 * r**3) * x1  # (29), inner
        ds = l1 * x2 + 3 * l2 * r * x1 * (x1 @ x2) + l2 * r**3 * x2  # (30), inner
    s = x2 + s_s  # (31)
    rs = np.linalg.norm(s)
    reach = (A2 * rs ** (P2 - 1) + B2 * rs ** (G2 - 1)) * s if rs > 0 else 0 * s
    return reach + ds + f0 + zhat


def elementwise_law(x1, x2, zhat, f0, eps=EPS):
    """v of (44) with the switching law (45)-(48), (46) with its factor 2."""
    l3 = (2 - P1) * A1 * eps ** (P1 - 1) + (2 - G1) * B1 * eps ** (G1 - 1)  # (47)
    l4 = (P1 - 1) * A1 * eps ** (P1 - 2) + (G1 - 1) * B1 * eps ** (G1 - 2)  # (48)
    v = np.empty_like(x1)
    for i, (x, y) in enumerate(zip(x1, x2)):
        s_out = A1 * sig(x, P1) + B1 * sig(x, G1)
        if y + s_out == 0:
            s_s = s_out
            ds = -(
                A1**2 * P1 * sig(x, 2 * P1 - 1)
                + B1**2 * G1 * sig(x, 2 * G1 - 1)
                + A1 * B1 * (P1 + G1) * sig(x, P1 + G1 - 1)
            )
        elif abs(x) > eps:
            s_s = s_out
            ds = (A1 * P1 * abs(x) ** (P1 - 1) + B1 * G1 * abs(x) ** (G1 - 1)) * y
        else:
            s_s = l3 * x + l4 * abs(x) * x
            ds = l3 * y + 2 * l4 * abs(x) * y
        si = y + s_s
        v[i] = A2 * sig(si, P2) + B2 * sig(si, G2) + ds + f0[i] + zhat[i]
    return v


def run(law, x1, x2, z0=None, z1=None, *, dt, steps, ref=None):
    """Euler, zero-order hold, on the Table 2 plant; returns arrays of x1, x2, z0, z1, u per step (steps + 1).

    ``ref(t) -> (x_d, dx_d/dt, d2x_d/dt2)``: track it, the law on the errors with the acceleration fed forward.
    """
    x1, x2 = np.array(x1, float), np.array(x2, float)
    z0 = x2.copy() if z0 is None else np.array(z0, float)
    z1 = np.zeros(3) if z1 is None else np.array(z1, float)
    out = {k: [] for k in ("x1", "x2", "z0", "z1", "u")}
    for k in range(steps + 1):
        t = k * dt
        f0 = F0_GAIN * x1
        if ref is None:
            u = -law(x1, x2, z1, f0) / G0_DIAG
        else:
            xd, vd, ad = ref(t)
            u = -law(x1 - xd, x2 - vd, z1, f0 - ad) / G0_DIAG
        for name, val in (("x1", x1), ("x2", x2), ("z0", z0), ("z1", z1), ("u", u)):
            out[name].append(val.copy())
        if k == steps:
            break
        known = f0 + G0_DIAG * u
        e = z0 - x2
        dz0 = -K1 * sig(e, 0.5) - K2 * sig(e, LAM) + known + z1  # (13), output error
        dz1 = -K3 * np.sign(e)
        x1, x2, z0, z1 = x1 + dt * x2, x2 + dt * (known + disturbance(t)), z0 + dt * dz0, z1 + dt * dz1
    return {k: np.array(v) for k, v in out.items()}
