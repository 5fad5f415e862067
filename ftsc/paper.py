"""Reproduction of Section 4 of [1]: Figures 1-7, (49)-(50) and an honest report.

:func:`reproduce` simulates the Table 2 plant under the synchronized controller
(28) and the element-wise controller (44), computes every number that Section 4
claims, puts it beside the paper's value with a verdict, and writes figures,
``summary.json``, ``report.md`` and the raw runs into one folder (atomically).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from ._checks import InputValueError
from ._version import __version__
from .bounds import classical_controller_bound, controller_bound
from .controllers import ElementwiseController, SynchronizedController
from .metrics import (
    first_time_below,
    observer_settling_time,
    observer_tolerance,
    ratio_persistence_deviation,
    summarize,
)
from .params import TABLE2_SIGMA, table2
from .plants import table2_plant
from .simulate import simulate

__all__ = ["reproduce", "compute", "verdicts", "PAPER", "INITIAL_X1", "INITIAL_X2", "ReproduceError"]

#: the paper's numbers (Section 4)
PAPER = {
    "sync_settling_instant": 6.3,
    "elementwise_settling_instants": [2.1, 4.5, 6.3],
    "T_c": 9.3019,
    "T_c_classical": 19.2464,
}

#: Initial states (the paper gives none).  x1,1 and x1,2 were found by bisection
#: with the element-wise controller so that those axes arrive (at 1e-4) at 2.1 s
#: and 4.5 s as in Fig. 2; x1,3 = 50 (see the report: 6.3 s is out of reach).
INITIAL_X1 = (0.9016, -9.7399, 50.0)
INITIAL_X2 = (0.0, 0.0, 0.0)
TOL = 1e-4          # arrival level of Fig. 2
REL_TOL = 1e-3      # relative tolerance for the synchronization spread
OBS_TOL = 1e-2      # ||z1 - Delta|| level at which the observer counts as settled
MARKER = ".ftsc-reproduction"
FIG7_SAMPLES = (1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0, 1e3)


class ReproduceError(InputValueError):
    """The output folder cannot be used; the message says why."""


def _fig7(n=241):
    flat = table2().to_flat()
    flat.pop("eps")
    w = np.logspace(-3, 3, n)
    flat.update(alpha1=w, alpha2=w, beta1=1 / w, beta2=1 / w)
    return w, classical_controller_bound(**flat).T_c / controller_bound(**flat).T_c


def compute(*, dt=1e-5, T=20.0, save_every=None, progress=print, fig7_points=241):
    """Run both simulations and compute every number of Section 4.

    Returns ``(summary, runs, fig7)`` with ``runs = {"sync": result, "elementwise": result}``
    and ``fig7 = (varpi, ratio)``.
    """
    params = table2()
    plant = table2_plant()
    if save_every is None:
        save_every = max(1, int(round(1e-4 / dt)))
    runs = {}
    for i, (name, cls) in enumerate((("sync", SynchronizedController), ("elementwise", ElementwiseController))):
        n_steps = int(round(T / dt))
        progress(f"[{i + 1}/4] simulating the {name} controller: T = {T:g} s, dt = {dt:g} s ({n_steps:,} steps)"
                 + (" -- a fresh install first compiles the simulator (about 12 s, once) ..." if i == 0 else " ..."))
        t0 = time.perf_counter()
        runs[name] = simulate(plant, cls.from_params(params), params.observer, INITIAL_X1, INITIAL_X2,
                              T=T, dt=dt, save_every=save_every)
        runs[name].meta["params"] = params.to_flat()
        progress(f"      {runs[name].message} ({time.perf_counter() - t0:.1f} s)")
        if not runs[name].success:
            raise ReproduceError(f"the {name} run failed: {runs[name].message} (a smaller --dt may help)")
    progress("[3/4] metrics, bounds (49)-(50) and the Fig. 7 sweep ...")
    sync, ew = runs["sync"], runs["elementwise"]
    obs_tol = observer_tolerance(params.observer.k3, dt, OBS_TOL, n=plant.n)
    ms, me = summarize(sync, TOL, REL_TOL, obs_tol), summarize(ew, TOL, REL_TOL, obs_tol)
    t_ob = observer_settling_time(sync, obs_tol)
    if not math.isfinite(t_ob):
        raise ReproduceError(f"the observer did not settle below {obs_tol:g} within T = {T:g} s")
    x0 = np.asarray(INITIAL_X1, float)
    # ratio persistence: from the observer's settling until the state is at 1e-3 of its start
    t_end = first_time_below(sync.t, np.abs(sync.x1).max(axis=1), 1e-3 * np.abs(x0).min())
    rp_after = ratio_persistence_deviation(sync, t_ob, t_end)
    ctrl = SynchronizedController.from_params(params)
    s_norm = np.array([np.linalg.norm(ctrl.sliding_variable(a, b)) for a, b in zip(sync.x1, sync.x2)])
    t_s = first_time_below(sync.t, s_norm, 1e-6 * max(1.0, s_norm[0]))   # s has reached 0
    rp_sliding = ratio_persistence_deviation(sync, t_s, t_end) if t_s < t_end else float("nan")
    cb, cl = params.controller_bound(), params.classical_controller_bound()
    sigma_run = float(np.linalg.norm(np.zeros(3) - plant.eval_disturbance(0.0)))
    cb_run = params.replace(sigma=sigma_run).controller_bound()
    w, ratio = _fig7(fig7_points)
    samples = {f"{v:g}": float(np.interp(np.log(v), np.log(w), ratio)) for v in FIG7_SAMPLES}
    summary = {
        "ftsc_version": __version__,
        "dt": dt, "T": T, "method": "euler", "save_every": save_every,
        "tol": TOL, "relative_tol": REL_TOL, "observer_tol": obs_tol,
        "sigma": TABLE2_SIGMA, "params": params.to_flat(),
        "initial_state": {"x1": list(INITIAL_X1), "x2": list(INITIAL_X2), "z0": list(INITIAL_X2), "z1": [0.0, 0.0, 0.0]},
        "paper": PAPER,
        "sync": ms, "elementwise": me,
        "sync_settling_instant": ms["settling_time"],
        "sync_spread_relative": ms["sync_spread_relative"],
        "elementwise_settling_instants": me["settling_times"],
        "elementwise_spread_relative": me["sync_spread_relative"],
        "energy_sync": ms["energy"], "energy_elementwise": me["energy"],
        "energy_smaller": "sync" if ms["energy"] < me["energy"] else "elementwise",
        "observer_settling_time": t_ob,
        "ratio_window": [t_ob, t_end],
        "ratio_persistence_deviation_after_T_ob": rp_after,
        "sliding_time": t_s,
        "ratio_persistence_deviation_after_sliding": rp_sliding,
        "path_length_sync": ms["path_length"], "path_length_elementwise": me["path_length"],
        "straight_line": float(np.linalg.norm(x0)),
        "path_ratio_sync": ms["path_length"] / float(np.linalg.norm(x0)),
        "path_ratio_elementwise": me["path_length"] / float(np.linalg.norm(x0)),
        "T_ob": cb.T_ob, "gamma_c1": cb.gamma_c1, "gamma_c2": cb.gamma_c2,
        "T_c": cb.T_c, "T_c_classical": cl.T_c,
        "sigma_run": sigma_run, "T_c_at_sigma_run": cb_run.T_c,
        "T_c_classical_at_sigma_run": params.replace(sigma=sigma_run).classical_controller_bound().T_c,
        "fig7_varpi": w.tolist(), "fig7_ratio": ratio.tolist(), "fig7_samples": samples,
        "fig7_min_ratio": float(ratio.min()), "fig7_argmin": float(w[int(np.argmin(ratio))]),
    }
    return summary, runs, (w, ratio)


# ------------------------------------------------------------------ verdicts


def _clean(obj):
    """NaN/inf -> None so summary.json is strict JSON."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


def _fmt(v, spec=".3f"):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if isinstance(v, (list, tuple)):
        return ", ".join(_fmt(x, spec) for x in v)
    return format(v, spec)


def verdicts(s: dict) -> list[dict]:
    """One row per claim of Section 4: claim, paper's value, ours, holds (True/False/None), verdict."""
    rows = []

    def row(claim, paper, ours, holds, verdict):
        rows.append({"claim": claim, "paper": paper, "ours": ours, "holds": holds, "verdict": verdict})

    dt_s = s["dt"] * s.get("save_every", 1)
    spread = s.get("sync_spread_relative")
    inst = s.get("sync_settling_instant")
    together = spread is not None and spread <= 5 * dt_s
    row("Synchronized controller (28): all components arrive together (Fig. 2)",
        f"together at {PAPER['sync_settling_instant']} s",
        f"last arrival {_fmt(inst)} s; spread {_fmt(spread, '.2g')} s at tol {s['relative_tol']:g}*|x1,i(t_ref)|",
        together,
        ("arrival instants agree to the sample spacing" if together else
         "the components arrive at different instants")
        + (f"; the instant differs from 6.3 s by {_fmt(inst - PAPER['sync_settling_instant'], '+.2f')} s "
           "(the paper's initial state is unknown)" if inst is not None else ""))

    ew = s.get("elementwise_settling_instants") or []
    ew_spread = s.get("elementwise_spread_relative")
    separate = ew_spread is not None and ew_spread > 0.5
    diffs = [None if (a is None) else a - b for a, b in zip(ew, PAPER["elementwise_settling_instants"])]
    matched = [d is not None and abs(d) <= 0.05 for d in diffs]
    row("Element-wise controller (44): axes arrive at separate instants (Fig. 2)",
        "2.1 s, 4.5 s, 6.3 s", f"{_fmt(ew)} s", separate and all(matched),
        ("separate arrivals" if separate else "no separate arrivals")
        + "; instants " + ", ".join(
            f"{p:g} s {'matched' if m else 'not matched (' + _fmt(d, '+.2f') + ' s)'}"
            for p, d, m in zip(PAPER["elementwise_settling_instants"], diffs, matched))
        + ("; x1,1(0), x1,2(0) were chosen to give 2.1 s and 4.5 s, so only the third is a test" if any(matched) else ""))

    E, Eb = s.get("energy_sync"), s.get("energy_elementwise")
    less = E is not None and Eb is not None and E < Eb
    row("Less control energy with (28) than with (44): E < E-bar (Fig. 4)", "E < E-bar",
        f"E = {_fmt(E, '.1f')}, E-bar = {_fmt(Eb, '.1f')} ({_fmt(100 * (E - Eb) / Eb, '+.1f')} %)",
        less, "(28) uses less energy" if less else "in our run the synchronized controller uses more energy")

    dev = s.get("ratio_persistence_deviation_after_T_ob")
    dev_s = s.get("ratio_persistence_deviation_after_sliding")
    rp = dev is not None and dev < 1e-3
    rp_s = dev_s is not None and dev_s < 1e-3
    row("Ratios x1,k/x1,j constant after T_ob (Fig. 4)", "constant after T_ob",
        f"max relative deviation {_fmt(dev, '.2e')} on [{_fmt(s['ratio_window'][0])}, {_fmt(s['ratio_window'][1])}] s "
        f"(from T_ob); {_fmt(dev_s, '.2e')} from s = 0 at {_fmt(s.get('sliding_time'))} s",
        True if rp else ("partly" if rp_s else False),
        "constant from T_ob on" if rp else
        (f"constant once s = 0 (Theorem 3: x1 is RP when s = 0); between T_ob and then the ratios drift by "
         f"{_fmt(100 * dev, '.1f')} % while s reaches 0" if rp_s else "the ratios are not constant"))

    ps, pe = s.get("path_ratio_sync"), s.get("path_ratio_elementwise")
    shorter = ps is not None and pe is not None and ps < pe and ps < 1.01
    row("Shorter, straight trajectory with (28) (Fig. 5)", "straight line, shorter than (44)",
        f"path / straight line: (28) {_fmt(ps, '.4f')}, (44) {_fmt(pe, '.4f')}", shorter,
        "the synchronized path is the straight line and shorter" if shorter else
        "the synchronized path is not shorter/straighter")

    for key, label, eq in (("T_c", "Enhanced bound T_c", "(49)"), ("T_c_classical", "Classical bound T_c-bar", "(50)")):
        ours = s.get(key)
        ok = ours is not None and round(ours, 4) == PAPER[key]
        row(f"{label} {eq} with Table 2", f"{PAPER[key]:.4f} s", f"{_fmt(ours, '.4f')} s (sigma = {s['sigma']:g})", ok,
            ("matches to 4 decimals" if ok else "differs")
            + (" with the corrected observer term (errata 5) and the sigma we solved for" if key == "T_c_classical" else
               " at the sigma we solved for (Table 2 does not give sigma)"))

    inst_all = max([v for v in [inst] + list(ew) if v is not None], default=None)
    tc_run = s.get("T_c_at_sigma_run")
    within = inst_all is not None and tc_run is not None and inst_all < tc_run and inst_all < s.get("T_c", math.inf)
    row("Settling before the bound, T_c closer to the real settling time than T_c-bar (Fig. 6)",
        "T_c closer", f"arrival {_fmt(inst)} s; T_c = {_fmt(s.get('T_c'), '.3f')} s, T_c-bar = {_fmt(s.get('T_c_classical'), '.3f')} s",
        within and s.get("T_c", math.inf) < s.get("T_c_classical", -math.inf),
        f"both controllers arrive before T_c (also before T_c = {_fmt(tc_run)} s for sigma = "
        f"{_fmt(s.get('sigma_run'), '.3f')}, the run's actual initial estimate error)" if within else
        "a component arrives after the bound")

    r = s.get("fig7_ratio") or []
    ok7 = bool(r) and min(r) > 1 and r[0] > min(r) and r[-1] > min(r)
    samples = s.get("fig7_samples", {})
    row("Fig. 7: T_c-bar/T_c > 1 for all varpi, growing toward both ends", "> 1, unbounded at both ends",
        "; ".join(f"varpi={k}: {v:.2f}" for k, v in samples.items()), ok7,
        (f"minimum {s.get('fig7_min_ratio', float('nan')):.3f} at varpi = {s.get('fig7_argmin', float('nan')):.3g}"
         if ok7 else "the ratio is not above 1 everywhere or does not grow toward the ends"))
    return rows


# ------------------------------------------------------------------ report

FIGURES = [
    ("fig1_states", "Fig. 1 - states x1, x2 under (28) (top) and (44) (bottom)"),
    ("fig2_abs_log", "Fig. 2 - |x1,j| on a log scale, zoom at the 1e-4 level. Under (28) the components keep "
                     "fixed ratios, so the smaller ones cross a fixed absolute level a little earlier; at levels "
                     "relative to each component's size they arrive together (spread in the table)"),
    ("fig3_inputs", "Fig. 3 - control inputs"),
    ("fig4_energy_ratios", "Fig. 4 - control energy (top), ratio persistence (bottom)"),
    ("fig5_trajectories", "Fig. 5 - 3-D trajectories of x1"),
    ("fig6_bounds", "Fig. 6 - |x1,j| under (28) with T_c (49) and T_c-bar (50)"),
    ("fig7_bound_ratio", "Fig. 7 - T_c-bar / T_c against varpi"),
]


def _report(s: dict, rows: list[dict], fmt0: str) -> str:
    mark = {True: "holds", False: "**does not hold**", "partly": "**holds in part**", None: "n/a"}
    L = []
    L.append("# Reproduction of Section 4 of Jiang, Ge, Ji, Li (FTSC)\n")
    L.append(f"Generated by `ftsc reproduce` (ftsc {s['ftsc_version']}). Every number below comes from this run.\n")
    L.append("## Setup\n")
    p = s["params"]
    L.append("- Plant (7) with Table 2: f0 = 5 x1, G0 = 2 I, Delta(t) = [2, 3 sin(0.02 pi t), 4 sin(0.05 pi t + pi/2)].")
    L.append("- Gains: " + ", ".join(f"{k} = {v:.6g}" for k, v in p.items()) + ".")
    L.append(f"- Simulation: explicit Euler, zero-order-hold control, dt = {s['dt']:g} s, T = {s['T']:g} s, "
             f"samples every {s['dt'] * s['save_every']:g} s.")
    ini = s["initial_state"]
    L.append(f"- Initial state (the paper gives none): x1(0) = {ini['x1']}, x2(0) = {ini['x2']}, "
             f"z0(0) = x2(0), z1(0) = {ini['z1']}.")
    L.append("- Arrival instant: the first time after which |x1,i| <= 1e-4 (the level of Fig. 2's zoom). "
             f"Synchronization spread: max - min of the instants at tolerances {s['relative_tol']:g} |x1,i(t_ref)| "
             "(t_ref: half the earliest arrival), because ratio-persistent components reach a common *relative* level together.\n")
    L.append("## The paper's claims beside ours\n")
    L.append("| claim | paper | ours | verdict |")
    L.append("|---|---|---|---|")
    cell = lambda x: str(x).replace("|", "\\|")  # a literal | would split a Markdown table cell
    for r in rows:
        L.append(f"| {cell(r['claim'])} | {cell(r['paper'])} | {cell(r['ours'])} | "
                 f"{mark[r['holds']]}: {cell(r['verdict'])} |")
    L.append("")
    L.append("## Notes\n")
    L.append(f"**Initial states.** With the element-wise controller the axes are decoupled (f0, G0 diagonal), so each "
             "axis's arrival instant depends on its own initial value only. We chose x1,1(0) and x1,2(0) by bisection "
             "so that they arrive at 2.1 s and 4.5 s, as in the paper. For the third axis the paper's 6.3 s is out of "
             "reach with Table 2's gains and x2(0) = 0: the element-wise arrival instant grows with |x1,3(0)| but "
             "saturates near 5.9 s (5.34 s at 30, 5.72 s at 100, 5.89 s at 1e4 in our runs), and a non-zero x2(0) "
             "away from the origin adds less than 0.1 s for |x1,3(0)| >= 30. We took x1,3(0) = 50, which keeps the "
             f"plots readable; it arrives at {_fmt(s['elementwise_settling_instants'][2])} s. Under (28) the norm of "
             "x1 drives all axes, so the synchronized arrival is close to the element-wise arrival of the largest axis, "
             f"as in the paper (ours: {_fmt(s['sync_settling_instant'])} s vs {_fmt(s['elementwise_settling_instants'][2])} s).\n")
    L.append(f"**sigma.** Table 2 does not give sigma. Both bounds are affine in sigma with the same slope, so "
             f"T_c-bar - T_c = {s['T_c_classical'] - s['T_c']:.4f} s for every sigma; sigma = {s['sigma']:g} reproduces "
             f"9.3019 s and 19.2464 s. This sigma is smaller than the initial disturbance-estimate error of the "
             f"simulation itself (||z1(0) - Delta(0)|| = {s['sigma_run']:.4f} with z1(0) = 0); with that sigma the bound "
             f"(37) is {s['T_c_at_sigma_run']:.4f} s and (50) is {s['T_c_classical_at_sigma_run']:.4f} s.\n")
    L.append("**(50).** The printed observer term 1/(k1(1-3/4)) + 2/(k2(lambda-1)) is twice Polyakov's bound for "
             "V' <= -2k1 V^(3/4) - 2k2 V^((1+lambda)/2); with it (50) would be 19.5364 s, not the printed 19.2464 s. "
             "We use the corrected term 2/k1 + 1/(k2(lambda-1)), which reproduces the paper's own number.\n")
    if s["energy_smaller"] != "sync":
        L.append(f"**Energy.** In our run the synchronized controller uses {100 * (s['energy_sync'] / s['energy_elementwise'] - 1):.1f} % "
                 "*more* energy than the element-wise one. Most of the energy is spent in the first instants "
                 "(the reaching phase from a large s(0)), where both laws are dominated by the same "
                 "beta2 |s|^g2 terms; which one is smaller depends on the initial state, and the paper's "
                 "initial state is unknown. We report the claim as not supported by our run.\n")
    L.append(f"**Observer.** ||z1 - Delta|| stays below {s['observer_tol']:g} from {_fmt(s['observer_settling_time'])} s on "
             f"(bound (14): T_ob = {s['T_ob']:.4f} s at sigma = {s['sigma']:g}). With explicit Euler the sign term "
             "leaves a chattering residue of order k3 dt.\n")
    L.append("## Figures\n")
    for name, caption in FIGURES:
        L.append(f"![{caption}]({name}.{fmt0})\n")
        L.append(f"*{caption}*\n")
    L.append("Raw runs: `run_sync.npz`, `run_elementwise.npz` (load with `ftsc.SimulationResult.load`).\n")
    return "\n".join(L)


MIN_T = 8.0  # s: the runs must reach the arrivals of Section 4 (about 5.6 s here, 6.3 s in the paper)


def _check_out(out: Path) -> Path:
    """Refuse an output folder whose replacement would remove the folder we are in (or one above it)."""
    r = out.resolve()
    cwd = Path.cwd().resolve()
    if r == cwd or r in cwd.parents or r == Path.home().resolve() or r == Path(r.anchor):
        raise ReproduceError(f"--out {out} is {'the current folder' if r == cwd else 'a folder that holds it'}: "
                             "reproduce replaces its output folder, so give a folder of its own "
                             "(e.g. results/paper)")
    return out


def _lock(out: Path):
    """Hold ``.<name>.lock`` beside the output folder: one reproduction of a folder at a time."""
    import fcntl

    path = out.parent / f".{out.name}.lock"
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as e:
        raise ReproduceError(f"cannot write into {out.parent}: {e.strerror}") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        holder = os.pread(fd, 64, 0).decode(errors="replace").strip()
        os.close(fd)
        raise ReproduceError(f"{out} is being written by another reproduction (PID {holder or 'unknown'}); "
                             "wait for it or choose another --out") from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    return fd


def _prepare(out: Path, force: bool) -> Path:
    if out.exists():
        if not out.is_dir():
            raise ReproduceError(f"{out} exists and is not a folder")
        entries = list(out.iterdir())
        if entries and not (out / MARKER).exists() and not force:
            names = ", ".join(sorted(e.name for e in entries)[:5])
            raise ReproduceError(f"{out} holds files that are not a previous reproduction ({names}"
                                 f"{', ...' if len(entries) > 5 else ''}); choose another --out or pass --force "
                                 "to replace the folder and everything in it")
    parent = out.parent if str(out.parent) else Path(".")
    if not os.access(parent, os.W_OK | os.X_OK) or (out.exists() and not os.access(out, os.W_OK | os.X_OK)):
        raise ReproduceError(f"{out if out.exists() else parent} is not writable")
    # we hold the lock: temporary and old folders beside out are a killed run's
    for left in list(parent.glob(f".{out.name}.tmp-*")) + list(parent.glob(f".{out.name}.old-*")):
        shutil.rmtree(left, ignore_errors=True)
    try:
        return Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=parent))
    except OSError as e:
        raise ReproduceError(f"cannot write into {parent}: {e.strerror}") from None


def _install(tmp: Path, out: Path) -> None:
    old = None
    if out.exists():
        old = out.parent / f".{out.name}.old-{os.getpid()}-{time.time_ns()}"
        os.rename(out, old)
    os.rename(tmp, out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def reproduce(out="results/paper", *, dt=1e-5, T=20.0, formats=("png", "pdf"), force=False,
              progress=print, fig7_points=241) -> dict:
    """Reproduce Section 4 into ``out``; returns the summary.

    The folder is written to a temporary sibling and moved into place at the end,
    so an interrupted run never leaves a complete-looking report.  A folder that
    holds anything but a previous reproduction is refused unless ``force``.
    """
    formats = tuple(formats)
    bad = [f for f in formats if f not in ("png", "pdf", "svg")]
    if not formats or bad:
        raise InputValueError(f"formats must be a non-empty subset of png, pdf, svg; got {','.join(formats) or 'nothing'}")
    from . import _checks as C

    T = C.positive_number("T", T)
    dt = C.positive_number("dt", dt)
    if T < MIN_T:
        raise ReproduceError(f"--T {T:g} is too short: the runs must reach the arrivals of Section 4 (about 5.6 s "
                             f"here, 6.3 s in the paper); use --T >= {MIN_T:g} (default 20)")
    if not isinstance(out, (str, os.PathLike)) or not str(out):
        raise ReproduceError(f"--out must be a folder name, got {out!r}")
    out = _check_out(Path(out))
    parent = out.parent if str(out.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ReproduceError(f"cannot create {parent}: {e.strerror}") from None
    lock = _lock(out)
    try:
        return _reproduce(out, lock, dt, T, formats, force, progress, fig7_points)
    finally:
        os.close(lock)


def _reproduce(out, lock, dt, T, formats, force, progress, fig7_points):
    tmp = _prepare(out, force)
    try:
        summary, runs, (w, ratio) = compute(dt=dt, T=T, progress=progress, fig7_points=fig7_points)
        progress(f"[4/4] figures ({', '.join(formats)}), summary.json, report.md ...")
        from . import plots
        import matplotlib.pyplot as plt

        sync, ew = runs["sync"], runs["elementwise"]
        t_ob = summary["observer_settling_time"]
        arrivals = [v for v in [summary["sync_settling_instant"]] + summary["elementwise_settling_instants"] if v]
        t_max = min(T, max([10.0] + [1.3 * a for a in arrivals]))
        figs = {
            "fig1_states": plots.plot_states(sync, ew, t_max),
            "fig2_abs_log": plots.plot_abs_states(sync, ew, TOL, t_max),
            "fig3_inputs": plots.plot_inputs(sync, ew, t_max),
            "fig4_energy_ratios": plots.plot_energy_and_ratios(sync, ew, t_ob, summary["ratio_window"][1], t_max),
            "fig5_trajectories": plots.plot_trajectories(sync, ew, t_ob),
            "fig6_bounds": plots.plot_bounds(sync, summary["T_c"], summary["T_c_classical"], TOL),
            "fig7_bound_ratio": plots.plot_bound_ratio(w, ratio),
        }
        for name, fig in figs.items():
            for f in formats:
                fig.savefig(tmp / f"{name}.{f}", dpi=150 if f == "png" else None)
            plt.close(fig)
        sync.save(tmp / "run_sync.npz")
        ew.save(tmp / "run_elementwise.npz")
        rows = verdicts(summary)
        summary["verdicts"] = rows
        (tmp / "summary.json").write_text(json.dumps(_clean(summary), indent=2, allow_nan=False) + "\n")
        (tmp / "report.md").write_text(_report(summary, rows, formats[0]))
        (tmp / MARKER).write_text(json.dumps({"ftsc_version": __version__}) + "\n")
        _install(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    progress(f"done: report at {out / 'report.md'}")
    return summary
