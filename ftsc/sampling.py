"""Sampled-data study: the explicit and the implicit discretization of the laws at control periods h.

A digital controller computes u every h and holds it.  The paper's simulation
holds the continuous-time laws evaluated at the sample (``explicit``); the
backward-Euler discretization (``implicit``, :mod:`ftsc.implicit`) keeps the
direction of s and x1 at every step, cannot overshoot, and resolves the
observer's sign term by projection.  :func:`sampling_study` runs both on the
paper's plant for both controllers at several h, with the plant integrated by
RK4 with substeps (so the comparison is of the controllers, not of the
integrator), and the deadline design of ``ftsc design --deadline 0.3`` at
h = 1e-4 from a ball of radius 1e3, by Monte Carlo.  ``ftsc study sampling``
writes it as a table, a figure and JSON; ``make reproduce`` includes it in the
report.
"""

from __future__ import annotations

import math
import time

import numpy as np

from . import _checks as C
from .controllers import table2_controller
from .metrics import relative_settling_times, summarize, sync_spread
from .params import table2
from .plants import table2_plant
from .simulate import simulate

__all__ = ["sampling_study", "plot_sampling", "SAMPLING_TARGETS", "sampling_report"]

#: the targets the study checks, each with its reason
SAMPLING_TARGETS = {
    "chattering_ratio": (10.0, "at h = 1e-3 the implicit synchronized loop's chattering index on the second half "
                               "is at least 10x smaller than the explicit one's"),
    "accuracy_ratio": (10.0, "at h = 1e-3 its steady-state accuracy (max ||x1|| over the last 10 %) is at least "
                             "10x better"),
    "deadline_diverged": (0, "with the D = 0.3 s design gains at h = 1e-4 from R = 1e3, no implicit trajectory "
                             "diverges"),
}


def _row(r, h, kind, disc, T):
    s = summarize(r)
    rel = relative_settling_times(r, 1e-3) if r.success else np.full(r.n, np.nan)
    return {"h": h, "controller": kind, "discretization": disc, "status": str(r.status),
            "settling_time": s["settling_time"], "spread_relative": None if not r.success else
            (lambda v: None if not math.isfinite(v) else v)(sync_spread(rel)),
            "energy": s["energy"], "chattering_index": s["chattering_index"],
            "chattering_index_second_half": s["chattering_index_second_half"],
            "steady_state_max_x1": s["steady_state_max_x1"]}


def sampling_study(*, periods=(1e-2, 1e-3, 1e-4), T=10.0, substeps=10, method="rk4", x1_0=(1.0, 2.0, 3.0),
                   deadline=0.3, deadline_n=200, deadline_radius=1e3, deadline_h=1e-4, progress=None) -> dict:
    """Explicit against implicit on the paper's plant; returns rows, the runs for the figure and the design case.

    Parameters
    ----------
    periods : control periods h to compare.
    T, substeps, method : horizon, and the plant's integration per period (RK4 with 10 substeps by default).
    x1_0 : the initial x1 (x2(0) = 0, observer from z0(0) = x2(0), z1(0) = 0).
    deadline, deadline_n, deadline_radius, deadline_h : the gain design checked by Monte Carlo.
    """
    from .design import design_for_deadline
    from .montecarlo import run_montecarlo

    say = progress or (lambda *a: None)
    p = table2()
    plant = table2_plant()
    rows, runs = [], {}
    for h in periods:
        h = C.positive_number("h", h)
        for kind in ("sync", "elementwise"):
            for disc in ("explicit", "implicit"):
                t0 = time.perf_counter()
                r = simulate(plant, table2_controller(kind, p), p.observer, list(x1_0), [0.0, 0.0, 0.0], T=T, dt=h,
                             method=method, substeps=substeps, discretization=disc,
                             save_every=max(1, int(round(1e-3 / h))))
                rows.append(dict(_row(r, h, kind, disc, T), wall_s=time.perf_counter() - t0))
                if kind == "sync":
                    runs[(h, disc)] = r
        say(f"      h = {h:g} s: both controllers, explicit and implicit")
    d = design_for_deadline(p, deadline)
    design = {"deadline": deadline, "h": deadline_h, "radius": deadline_radius, "n": deadline_n,
              "controller_scale": d.controller_scale, "observer_scale": d.observer_scale}
    T_d = math.ceil(1.4 * deadline / deadline_h) * deadline_h
    for disc in ("explicit", "implicit"):
        s = run_montecarlo(plant, "sync", d.params, deadline_n, deadline_radius, T=T_d, dt=deadline_h,
                           bound=deadline, discretization=disc, progress=None).summary()
        design[disc] = {k: s[k] for k in ("max_settling_time", "violations", "diverged", "failures")}
    say(f"      the D = {deadline:g} s design at h = {deadline_h:g} s from R = {deadline_radius:g}: Monte Carlo done")
    # what the disturbance itself asks of u = -(f0 + Delta)/G0 at the origin on the second half
    t = np.linspace(T / 2, T, 20001)
    need = float(np.sum(np.linalg.norm(np.diff(np.array([plant.eval_disturbance(v) for v in t]) / 2.0, axis=0),
                                       axis=1)) / (T / 2))
    return {"rows": rows, "runs": runs, "design": design, "disturbance_chattering": need,
            "settings": {"T": T, "substeps": substeps, "method": method, "x1_0": list(x1_0), "periods": list(periods)}}


def _find(rows, h, kind, disc):
    return next(r for r in rows if r["h"] == h and r["controller"] == kind and r["discretization"] == disc)


def sampling_verdicts(study) -> list[dict]:
    """The targets of :data:`SAMPLING_TARGETS`, each with the measured numbers."""
    rows = study["rows"]
    out = []
    if 1e-3 in study["settings"]["periods"]:
        e, i = _find(rows, 1e-3, "sync", "explicit"), _find(rows, 1e-3, "sync", "implicit")
        for key, field, label in (("chattering_ratio", "chattering_index_second_half", "chattering index TV(u)/T"),
                                  ("accuracy_ratio", "steady_state_max_x1", "max ‖x1‖ over the last 10 %")):
            ratio = (e[field] / i[field]) if e[field] and i[field] else None
            target = SAMPLING_TARGETS[key][0]
            out.append({"claim": f"h = 1e-3, (28): {label}, explicit / implicit >= {target:g}",
                        "ours": f"{e[field]:.3g} / {i[field]:.3g} = {ratio:.1f}" if ratio else "n/a",
                        "holds": ratio is not None and ratio >= target})
    dz = study["design"]
    imp, exp_ = dz["implicit"], dz["explicit"]
    ok = imp["diverged"] == 0 and imp["violations"] == 0
    out.append({"claim": f"D = {dz['deadline']:g} s design, h = {dz['h']:g} s, R = {dz['radius']:g}, {dz['n']} "
                         "trajectories: implicit, 0 diverged and every settling time <= D",
                "ours": f"implicit: {imp['diverged']} diverged, {imp['violations']} late, worst "
                        f"{imp['max_settling_time']:.3f} s; explicit: {exp_['diverged']} of {dz['n']} diverged",
                "holds": ok})
    return out


def plot_sampling(study):
    """u(t) and ||x1|| (log) of the synchronized loop, explicit against implicit, one column per period h."""
    import matplotlib.pyplot as plt

    hs = study["settings"]["periods"]
    fig, axes = plt.subplots(2, len(hs), figsize=(4.2 * len(hs), 6.5), constrained_layout=True, squeeze=False)
    for c, h in enumerate(hs):
        for disc, color in (("explicit", "tab:red"), ("implicit", "tab:blue")):
            r = study["runs"][(h, disc)]
            k = r.t > 0
            axes[0, c].plot(r.t, r.u[:, 2], color=color, lw=0.8, label=disc)
            axes[1, c].semilogy(r.t[k], np.maximum(np.linalg.norm(r.x1[k], axis=1), 1e-16), color=color, lw=0.8,
                                label=disc)
        axes[0, c].set_ylim(-3.0, 1.0)
        axes[0, c].set_title(f"h = {h:g} s", fontsize=10)
        axes[0, c].set_ylabel("$u_3$ (input units; zoomed)")
        axes[1, c].set_ylabel(r"$\|x_1\|$ (position units)")
        axes[1, c].set_xlabel("time t (s)")
        for ax in axes[:, c]:
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=8, loc="upper right")
    fig.suptitle("synchronized controller (28) on a digital controller: explicit vs implicit discretization "
                 "(plant by RK4, 10 substeps per period)", fontsize=10)
    return fig


def sampling_report(study, figure=None) -> str:
    """The study as Markdown: the table, the verdicts, and what the numbers mean."""
    rows = study["rows"]
    L = ["## Sampled-data study: explicit against implicit discretization\n",
         f"Paper's plant from x1(0) = {tuple(study['settings']['x1_0'])}, T = {study['settings']['T']:g} s, the plant "
         f"integrated by {study['settings']['method'].upper()} with {study['settings']['substeps']} substeps per "
         "control period h (the explicit observer on those substeps too; the implicit observer updates once per "
         "period). Chattering index: TV(u)/T, TV the path length of the control vector; the disturbance itself "
         f"asks {study['disturbance_chattering']:.3f} /s of u = -Delta/2 on the second half.\n",
         "| h (s) | controller | discretization | status | settling (s) | spread at relative tol (s) | energy | "
         "TV(u)/T | TV(u)/T, 2nd half | max ‖x1‖, last 10 % |", "|---|---|---|---|---|---|---|---|---|---|"]

    def f(v, spec):
        return "n/a" if v is None else format(v, spec)
    for r in rows:
        L.append(f"| {r['h']:g} | {r['controller']} | {r['discretization']} | {r['status']} | "
                 f"{f(r['settling_time'], '.3f')} | {f(r['spread_relative'], '.3g')} | {f(r['energy'], '.1f')} | "
                 f"{f(r['chattering_index'], '.3g')} | {f(r['chattering_index_second_half'], '.3g')} | "
                 f"{f(r['steady_state_max_x1'], '.2e')} |")
    L.append("")
    L.append("| target | ours | verdict |")
    L.append("|---|---|---|")
    for v in sampling_verdicts(study):
        L.append(f"| {v['claim']} | {v['ours']} | {'holds' if v['holds'] else '**does not hold**'} |")
    L.append("")
    if figure:
        L.append(f"![sampled-data study]({figure})\n")
    return "\n".join(L)
