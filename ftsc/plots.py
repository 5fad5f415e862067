"""Matplotlib figures taking result objects: any run (:func:`plot_response`) and the paper's Figs. 1-7.

Every function returns a :class:`matplotlib.figure.Figure`; nothing is shown or
saved here, and the matplotlib backend is left as the user set it.
"""

from __future__ import annotations

import itertools

import matplotlib.pyplot as plt
import numpy as np

from ._checks import InputTypeError, InputValueError

__all__ = [
    "plot_response",
    "plot_states",
    "plot_abs_states",
    "plot_inputs",
    "plot_energy_and_ratios",
    "plot_trajectories",
    "plot_bounds",
    "plot_bound_ratio",
]

SYNC_LABEL = "synchronized controller (28)"
EW_LABEL = "element-wise controller (44)"
_COLORS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]


def _c(i):
    return _COLORS[i % len(_COLORS)]


def _thin(res, max_points=8000):
    """Every k-th saved sample so a line has at most ``max_points`` points (plots only)."""
    k = max(1, len(res.t) // max_points)
    return slice(None, None, k)


_STYLES = ["-", "--", ":", "-."]


def _results(results):
    from .simulate import SimulationResult

    if isinstance(results, SimulationResult):
        return [results]
    try:
        out = list(results)
    except TypeError:
        out = None
    if not out or not all(isinstance(r, SimulationResult) for r in out):
        raise InputTypeError(f"results must be a SimulationResult or a non-empty list of them, got {results!r}")
    return out


def plot_response(results, labels=None, *, tol=1e-4, t_max=None):
    """Any run, or several, of any dimension n: x1, |x1| (log) with the tolerance, u, and the observer error.

    Parameters
    ----------
    results : SimulationResult or list of SimulationResult
        E.g. ``simulate(...)`` or ``list(batch.kept.values())``; each run is drawn
        with its own line style, each component in its own colour.
    labels : list of str, optional
        One label per run (default: the controller name and the plant).
    tol : float
        Settling tolerance drawn on the |x1| panel; the legend gives each
        component's settling time at it.
    t_max : float, optional
        Right end of the time axis.

    Returns
    -------
    matplotlib.figure.Figure
    """
    runs = _results(results)
    if labels is None:
        labels = [f"{r.controller} ({r.meta.get('plant', 'plant')})" for r in runs]
    if len(labels) != len(runs):
        raise InputValueError(f"labels has {len(labels)} entries for {len(runs)} runs")
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True, constrained_layout=True)
    (ax_x, ax_abs), (ax_u, ax_ob) = axes
    for m, (r, lab) in enumerate(zip(runs, labels)):
        k = _thin(r)
        ls = _STYLES[m % len(_STYLES)]
        st = r.settling_times(tol)
        for i in range(r.n):
            tag = f"{lab}: " if len(runs) > 1 else ""
            ax_x.plot(r.t[k], r.x1[k, i], color=_c(i), ls=ls, label=f"{tag}$x_{{1,{i + 1}}}$")
            arr = "not settled" if not np.isfinite(st[i]) else f"{st[i]:.3f} s"
            ax_abs.semilogy(r.t[k], np.maximum(np.abs(r.x1[k, i]), 1e-16), color=_c(i), ls=ls,
                            label=f"{tag}$|x_{{1,{i + 1}}}|$ ({arr})")
            ax_u.plot(r.t[k], r.u[k, i], color=_c(i), ls=ls, label=f"{tag}$u_{{{i + 1}}}$")
        if r.meta.get("observer") is None and "observer" in r.meta:
            ax_ob.text(0.5, 0.5 - 0.08 * m, f"{lab}: ideal estimate (no observer)", transform=ax_ob.transAxes,
                       ha="center", fontsize=8)
        else:
            err = np.linalg.norm(r.z1 - r.delta, axis=1)
            ax_ob.semilogy(r.t[k], np.maximum(err[k], 1e-16), color="k", ls=ls, label=lab)
        if not r.success:
            for ax in axes.flat:
                ax.axvline(r.t_fail, color="tab:red", ls=ls, lw=0.8)
    ax_abs.axhline(tol, color="k", ls=":", lw=0.8, label=f"tol {tol:g}")
    ax_x.set_ylabel("$x_1$")
    ax_abs.set_ylabel("$|x_{1,i}|$ (legend: settling time)")
    ax_u.set_ylabel("held control $u$")
    ax_ob.set_ylabel(r"$\|z_1 - \Delta\|$ (observer error)")
    for ax in axes[1]:
        ax.set_xlabel("time t (s)")
    for ax in axes.flat:
        ax.grid(alpha=0.3, which="both")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="best", ncol=1 + (len(runs) * runs[0].n > 6))
    if t_max is not None:
        ax_x.set_xlim(0, t_max)
    title = "closed-loop response" + (f": {labels[0]}" if len(runs) == 1 else f" ({len(runs)} runs)")
    fig.suptitle(title)
    return fig


def _need_pair(sync, ew, fig):
    for r in (sync, ew):
        _results(r)
    if sync.n != ew.n:
        raise InputValueError(f"{fig} compares two runs of one plant; got n = {sync.n} and n = {ew.n}")


def plot_states(sync, ew, t_max=None):
    """Fig. 1: x1 and x2 under both controllers (time axis up to ``t_max``); for one run use :func:`plot_response`."""
    _need_pair(sync, ew, "Fig. 1")
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True, constrained_layout=True)
    for row, (res, label) in enumerate(((sync, SYNC_LABEL), (ew, EW_LABEL))):
        k = _thin(res)
        for col, (sub, data) in enumerate((("1", res.x1), ("2", res.x2))):
            ax = axes[row, col]
            for i in range(res.n):
                ax.plot(res.t[k], data[k, i], color=_c(i), label=f"$x_{{{sub},{i + 1}}}$")
            ax.set_title(f"{label}: $x_{sub}$")
            ax.set_ylabel("$x_1$ (position units)" if col == 0 else "$x_2$ (position units/s)")
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("time t (s)")
    if t_max is not None:
        axes[0, 0].set_xlim(0, t_max)
    fig.suptitle("Fig. 1 - system states (Table 2 plant)")
    return fig


def _arrival_inset(ax, res, times, level):
    finite = [t for t in times if np.isfinite(t)]
    if not finite:
        return
    lo, hi = min(finite), max(finite)
    pad = max(0.05 * (hi - lo), 0.02)
    ins = ax.inset_axes([0.66, 0.3, 0.32, 0.55])
    k = (res.t >= lo - pad) & (res.t <= hi + pad)
    for i in range(res.n):
        ins.plot(res.t[k], np.abs(res.x1[k, i]), color=_c(i), lw=1)
    ins.axhline(level, color="k", ls=":", lw=0.8)
    ins.set_ylim(0, 3 * level)
    ins.set_xlim(lo - pad, hi + pad)
    ins.set_title(f"zoom: arrival at the {level:g} level", fontsize=7, pad=12)
    ins.tick_params(labelsize=6)
    ins.ticklabel_format(axis="y", style="sci", scilimits=(0, 0))


def plot_abs_states(sync, ew, tol=1e-4, t_max=None):
    """Fig. 2: |x1,j| on a log scale with a zoom around the arrival instants at ``tol``."""
    fig, axes = plt.subplots(2, 1, figsize=(9, 7.5), sharex=True, constrained_layout=True)
    for ax, res, label in ((axes[0], sync, SYNC_LABEL), (axes[1], ew, EW_LABEL)):
        st = res.settling_times(tol)
        k = _thin(res)
        for i in range(res.n):
            ax.semilogy(res.t[k], np.maximum(np.abs(res.x1[k, i]), 1e-16), color=_c(i),
                        label=f"$|x_{{1,{i + 1}}}|$ (arrives {st[i]:.3f} s)")
        ax.axhline(tol, color="k", ls=":", lw=0.8, label=f"level {tol:g}")
        ax.set_ylim(1e-10, None)
        ax.set_ylabel("$|x_{1,j}|$")
        ax.set_title(label)
        ax.grid(alpha=0.3, which="both")
        ax.legend(loc="lower left", fontsize=8)
        _arrival_inset(ax, res, st, tol)
    axes[1].set_xlabel("time t (s)")
    if t_max is not None:
        axes[0].set_xlim(0, t_max)
    fig.suptitle("Fig. 2 - $|x_{1,j}|$, log scale")
    return fig


def plot_inputs(sync, ew, t_max=None):
    """Fig. 3: control inputs under both controllers."""
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True, constrained_layout=True)
    for ax, res, label in ((axes[0], sync, SYNC_LABEL), (axes[1], ew, EW_LABEL)):
        k = _thin(res)
        for i in range(res.n):
            ax.plot(res.t[k], res.u[k, i], color=_c(i), label=f"$u_{{{i + 1}}}$")
        ax.set_ylabel("u (input units)")
        ax.set_title(label)
        ax.set_yscale("symlog", linthresh=1.0)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[1].set_xlabel("time t (s)")
    if t_max is not None:
        axes[0].set_xlim(0, t_max)
    fig.suptitle("Fig. 3 - control inputs (symmetric log scale)")
    return fig


def plot_energy_and_ratios(sync, ew, t_ob=None, t_end=None, t_max=None):
    """Fig. 4: top, control energy E(t) of both; bottom, ratios x1,k/x1,j (sync) with T_ob marked."""
    fig, axes = plt.subplots(2, 1, figsize=(9, 7.5), constrained_layout=True)
    ax = axes[0]
    ks, ke = _thin(sync), _thin(ew)
    ax.plot(sync.t[ks], sync.energy[ks], color="tab:blue", label=f"$E$, {SYNC_LABEL}: {sync.energy[-1]:.1f}")
    ax.plot(ew.t[ke], ew.energy[ke], color="tab:red", ls="--", label=f"$\\bar E$, {EW_LABEL}: {ew.energy[-1]:.1f}")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(r"$\sum_i \int_0^t u_i^2\,d\tau$")
    ax.set_title("control energy")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    if t_max is not None:
        ax.set_xlim(0, t_max)
    ax = axes[1]
    t_end = sync.t[-1] if t_end is None else t_end
    k = np.zeros(len(sync.t), bool)
    k[_thin(sync)] = True
    k &= sync.t <= t_end
    for c, (a, b) in enumerate(itertools.combinations(range(sync.n), 2)):
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = sync.x1[k, a] / sync.x1[k, b]
        ax.plot(sync.t[k], ratio, color=_c(c), label=f"$x_{{1,{a + 1}}}/x_{{1,{b + 1}}}$")
    if t_ob is not None and np.isfinite(t_ob):
        ax.axvline(t_ob, color="k", ls=":", label=f"observer settled, {t_ob:.3f} s")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("ratio")
    ax.set_title(f"{SYNC_LABEL}: state ratios (until the state reaches ~1e-3 of its start)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=4, fontsize=8)
    if t_ob is not None and np.isfinite(t_ob):
        ins = ax.inset_axes([0.55, 0.56, 0.4, 0.3])
        kk = sync.t <= 3 * t_ob
        for c, (a, b) in enumerate(itertools.combinations(range(sync.n), 2)):
            ins.plot(sync.t[kk], sync.x1[kk, a] / sync.x1[kk, b], color=_c(c))
        ins.axvline(t_ob, color="k", ls=":")
        ins.set_title("initial period", fontsize=7)
        ins.tick_params(labelsize=6)
    fig.suptitle("Fig. 4 - energy (top) and ratio persistence (bottom)")
    return fig


def plot_trajectories(sync, ew, t_ob=None):
    """Fig. 5: 3-D trajectories of x1 under both controllers, with the straight line to the origin (n = 3)."""
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401

    _need_pair(sync, ew, "Fig. 5")
    if sync.n != 3:
        raise InputValueError(f"Fig. 5 draws 3-D trajectories and needs n = 3, got n = {sync.n}; "
                              "use plot_response for other dimensions")
    fig = plt.figure(figsize=(8, 7), constrained_layout=True)
    ax = fig.add_subplot(111, projection="3d")
    x0 = sync.x1[0]
    X, tt = sync.x1[_thin(sync)], sync.t[_thin(sync)]
    if t_ob is not None and np.isfinite(t_ob):
        k = sync.t < t_ob
        ax.plot(*sync.x1[k].T, color="tab:cyan", lw=2.5, label=f"{SYNC_LABEL}, t < T_ob")
        ax.plot(*X[tt >= t_ob].T, color="tab:blue", lw=1.5, label=f"{SYNC_LABEL}, t >= T_ob")
    else:
        ax.plot(*X.T, color="tab:blue", lw=1.5, label=SYNC_LABEL)
    ax.plot(*ew.x1[_thin(ew)].T, color="tab:red", lw=1.5, label=EW_LABEL)
    ax.plot([x0[0], 0], [x0[1], 0], [x0[2], 0], color="k", ls=":", lw=1, label="straight line to the origin")
    ax.scatter(*x0, color="k", s=15)
    ax.scatter(0, 0, 0, color="k", marker="x", s=30)
    ax.set_xlabel("$x_{1,1}$ (position units)")
    ax.set_ylabel("$x_{1,2}$ (position units)")
    ax.set_zlabel("$x_{1,3}$ (position units)")
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title("Fig. 5 - trajectories of $x_1$")
    return fig


def plot_bounds(sync, T_c, T_c_classical, tol=1e-4):
    """Fig. 6: |x1,j| under the synchronized controller with T_c (49) and T_c-bar (50)."""
    fig, ax = plt.subplots(figsize=(9, 4.8), constrained_layout=True)
    k = _thin(sync)
    for i in range(sync.n):
        ax.semilogy(sync.t[k], np.maximum(np.abs(sync.x1[k, i]), 1e-16), color=_c(i), label=f"$|x_{{1,{i + 1}}}|$")
    st = sync.settling_times(tol)
    if np.all(np.isfinite(st)):
        ax.axvline(st.max(), color="tab:gray", ls="-", lw=1, label=f"measured arrival at {tol:g}: {st.max():.3f} s")
    ax.axvline(T_c, color="tab:green", ls="--", lw=1.5, label=f"$T_c$ (49) = {T_c:.4f} s")
    ax.axvline(T_c_classical, color="tab:red", ls="-.", lw=1.5, label=r"$\bar T_c$ (50) = " + f"{T_c_classical:.4f} s")
    ax.set_xlim(0, max(T_c_classical * 1.05, sync.t[-1]))
    ax.set_ylim(1e-10, None)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("$|x_{1,j}|$")
    ax.set_title(f"Fig. 6 - {SYNC_LABEL} and the settling-time bounds")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="upper right", fontsize=8)
    return fig


def plot_bound_ratio(w, ratio):
    """Fig. 7: T_c-bar / T_c against varpi (alpha1 = alpha2 = varpi, beta1 = beta2 = 1/varpi)."""
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    ax.loglog(w, ratio, color="tab:blue")
    ax.axhline(1.0, color="k", ls=":", lw=0.8, label="ratio = 1")
    i = int(np.argmin(ratio))
    ax.scatter([w[i]], [ratio[i]], color="tab:red", zorder=3, label=f"minimum {ratio[i]:.3f} at $\\varpi$ = {w[i]:.3g}")
    ax.set_xlabel(r"$\varpi$  ($\alpha_1=\alpha_2=\varpi$, $\beta_1=\beta_2=1/\varpi$)")
    ax.set_ylabel(r"$\bar T_c / T_c$")
    ax.set_title("Fig. 7 - classical bound (50) over enhanced bound (49)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="upper center", fontsize=8)
    return fig
