"""Your own plant: a planar two-link arm under the synchronized controller (28) with observer (13).

    M(q) q'' + C(q, q') q' + g(q) = tau + tau_d(t)

in the form (7): x1 = q, x2 = q', f0 = -M^-1 (C q' + g), G0 = M^-1 and the
disturbance Delta = M(q)^-1 tau_d(t), unknown to the controller (a disturbance
that depends on the state: ``arm_disturbance(x1, x2, t, p, out)``).  Point masses
m1, m2 at the ends of links of lengths l1, l2; gravity acts along -y.

Run it:  python examples/own_plant_arm.py [--fast]

It prints the Assumption-1 constants it computed for the arm, simulates one
motion, runs a Monte Carlo check of T_c (37) and saves ``arm_response.png``.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numba
import numpy as np

import ftsc

# m1, m2 [kg], l1, l2 [m], gravity [m/s^2]
ARM = np.array([3.0, 2.0, 0.8, 0.6, 9.81])
# tau_d(t) = a * sin(w t + phi) [N m] per joint: a1, a2, w1, w2, phi1, phi2
TORQUE = np.array([0.5, 0.3, 0.5, 0.8, 0.0, 1.0])


@numba.njit(cache=True)
def _mass(q2, p):
    m1, m2, l1, l2 = p[0], p[1], p[2], p[3]
    c2 = math.cos(q2)
    M11 = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c2
    M12 = m2 * l2 * l2 + m2 * l1 * l2 * c2
    M22 = m2 * l2 * l2
    return M11, M12, M22


@numba.njit(cache=True)
def arm_f0(x1, x2, t, p, out):
    """f0 = -M(q)^-1 (C(q, q') q' + g(q)): the known drift."""
    m1, m2, l1, l2, grav = p[0], p[1], p[2], p[3], p[4]
    M11, M12, M22 = _mass(x1[1], p)
    h = m2 * l1 * l2 * math.sin(x1[1])
    b1 = (
        -h * (2.0 * x2[0] * x2[1] + x2[1] * x2[1])
        + (m1 + m2) * grav * l1 * math.cos(x1[0])
        + m2 * grav * l2 * math.cos(x1[0] + x1[1])
    )
    b2 = h * x2[0] * x2[0] + m2 * grav * l2 * math.cos(x1[0] + x1[1])
    det = M11 * M22 - M12 * M12
    out[0] = -(M22 * b1 - M12 * b2) / det
    out[1] = -(-M12 * b1 + M11 * b2) / det


@numba.njit(cache=True)
def arm_G0(x1, x2, t, p, out):
    """G0 = M(q)^-1."""
    M11, M12, M22 = _mass(x1[1], p)
    det = M11 * M22 - M12 * M12
    out[0, 0] = M22 / det
    out[0, 1] = -M12 / det
    out[1, 0] = -M12 / det
    out[1, 1] = M11 / det


@numba.njit(cache=True)
def arm_disturbance(x1, x2, t, p, out):
    """Delta = M(q)^-1 tau_d(t): a disturbance torque seen as an acceleration (p = ARM then TORQUE)."""
    M11, M12, M22 = _mass(x1[1], p)
    det = M11 * M22 - M12 * M12
    d1 = p[5] * math.sin(p[7] * t + p[9])
    d2 = p[6] * math.sin(p[8] * t + p[10])
    out[0] = (M22 * d1 - M12 * d2) / det
    out[1] = (-M12 * d1 + M11 * d2) / det


def delta_bound(v_max: float, samples: int = 200) -> float:
    """delta of Assumption 1 for this arm: sup ||d/dt (M^-1 tau_d)|| over all q and |q2'| <= v_max.

    d/dt (M^-1 tau_d) = -M^-1 (dM/dq2 q2') M^-1 tau_d + M^-1 tau_d'; M depends on q2 only.  The
    supremum over time is bounded by taking |tau_d| and |tau_d'| at their amplitudes.
    """
    m1, m2, l1, l2, _ = ARM
    a = TORQUE[:2]
    aw = TORQUE[:2] * TORQUE[2:4]
    worst = 0.0
    for q2 in np.linspace(-math.pi, math.pi, samples):
        M = np.array(_mass(q2, ARM)).take([0, 1, 1, 2]).reshape(2, 2)
        Minv = np.linalg.inv(M)
        dM = -m2 * l1 * l2 * math.sin(q2) * np.array([[2.0, 1.0], [1.0, 0.0]])
        A = Minv @ dM @ Minv
        for s1 in (-1, 1):
            for s2 in (-1, 1):
                tau = a * [s1, s2]
                dtau = aw * [s1, s2]
                for sv in (-1, 1):
                    worst = max(worst, float(np.linalg.norm(A @ tau * sv * v_max) + np.linalg.norm(Minv @ dtau)))
    return worst


V_MAX = 2.0  # rad/s: the bound delta holds while |q2'| stays below this (checked after the run)


def arm_plant() -> ftsc.AffinePlant:
    return ftsc.AffinePlant(
        2,
        arm_f0,
        arm_G0,
        arm_disturbance,
        ARM,
        ARM,
        np.concatenate([ARM, TORQUE]),
        delta_bound=delta_bound(V_MAX),
        name="two-link arm",
    )


DEADLINE = 5.0  # s: the settling-time bound we want


def main(fast: bool = False, out: Path | None = None) -> dict:
    plant = arm_plant()
    q0, dq0 = np.array([0.8, -0.5]), np.zeros(2)
    # sigma bounds ||z1(0) - Delta(0)||: with z1(0) = 0 that is ||M(q0)^-1 tau_d(0)||, for every start q0
    sigma = max(plant.initial_disturbance_norm(np.array([0.0, q2]), dq0) for q2 in np.linspace(-math.pi, math.pi, 721))
    params = ftsc.table2().replace(sigma=sigma, delta=plant.delta_bound)
    print(
        f"Assumption 1 for the arm: sigma = {sigma:.4f} (max ||M^-1 tau_d(0)||), delta = {plant.delta_bound:.4f} "
        f"(for |q2'| <= {V_MAX:g} rad/s); with Table 2 gains T_ob (14) = {params.observer_bound().T_ob:.3f} s, "
        f"T_c (37) = {params.controller_bound().T_c:.3f} s"
    )
    design = ftsc.design.design_for_deadline(params, DEADLINE, plant=plant)
    print(
        f"design for T_c = {DEADLINE:g} s: controller gains x {design.controller_scale:.3f}, observer gains x "
        f"{design.observer_scale:.3f} (T_ob = {design.T_ob:.3f} s)"
    )
    ctrl = design.controller("sync")
    t0 = time.perf_counter()
    r = ftsc.simulate(plant, ctrl, design.params.observer, q0, dq0, T=8.0, dt=1e-4, save_every=10)
    t_run = time.perf_counter() - t0
    st = ftsc.metrics.relative_settling_times(r, 1e-3)
    vmax = float(np.abs(r.x2[:, 1]).max())
    print(
        f"simulate: {r.message} in {t_run:.2f} s (a first compile, or a load from the cache, included); joints "
        f"arrive at {st[0]:.3f} and {st[1]:.3f} s (tolerance 1e-3 of their size); max |q2'| = {vmax:.2f} rad/s"
    )
    n_mc = 8 if fast else 200
    t0 = time.perf_counter()
    s = design.verify(plant, n_mc, 1.0, dt=1e-4, progress=None).summary()
    print(
        f"Monte Carlo, {n_mc} starts with ||q(0)||, ||q'(0)||, ||z0(0) - q'(0)|| <= 1: worst settling "
        f"{s['max_settling_time']:.3f} s against T_c = {s['T_c']:.3f} s, failures {s['failures']} "
        f"({time.perf_counter() - t0:.1f} s)"
    )
    fig = ftsc.plots.plot_response(r, labels=["two-link arm, synchronized (28)"], tol=1e-3)
    path = Path(out or ".") / "arm_response.png"
    fig.savefig(path, dpi=120)
    print(f"saved {path}")
    return {"result": r, "summary": s, "sigma": sigma, "max_dq2": vmax, "settling": st, "design": design}


if __name__ == "__main__":
    main(fast="--fast" in sys.argv[1:])
