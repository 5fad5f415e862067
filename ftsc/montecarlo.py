"""Monte Carlo certification of the settling-time bound T_c (37) of [1].

Initial states are drawn per trajectory from its own random stream
(``SeedSequence(seed, spawn_key=(i,))``), so the sample of trajectory i -- and
every result -- is the same however the run is split into chunks or workers.

* x1(0), x2(0): uniform in the ball (or on the sphere) of radius R (x2: radius
  ``x2_radius``, default R);
* z0(0) = x2(0); z1(0) = Delta(0) + e with e uniform in the ball of radius sigma,
  so Assumption 1 holds with the sigma used for the bound.

A run reports the settling times against T_c and T_c-bar, the tightness
(max observed / T_c), every violation (a component not settled by T_c), and the
runs that diverged.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from .batch import simulate_batch
from .controllers import ElementwiseController, SynchronizedController
from .params import FTSCParams, table2
from .plants import table2_plant
from .metrics import observer_tolerance
from .simulate import _check_positive_number

__all__ = ["sample_initial_states", "run_montecarlo", "MonteCarloResult", "radius_sweep"]


def _check_int(name, v, lo=1):
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise TypeError(f"{name} must be an integer, got {v!r}")
    if v < lo:
        raise ValueError(f"{name} must be >= {lo}, got {name} = {v}")
    return int(v)


def _ball(rng, n, radius, sphere):
    d = rng.standard_normal(n)
    d /= np.linalg.norm(d)
    r = radius if sphere else radius * rng.uniform() ** (1.0 / n)
    return r * d


def sample_initial_states(n_traj, radius, *, seed=0, start=0, sphere=False, x2_radius=None, sigma=0.0,
                          delta0=None, n=3):
    """Initial states of trajectories ``start .. start + n_traj - 1``: (x1, x2, z0, z1), each (n_traj, n)."""
    n_traj = _check_int("n", n_traj)
    radius = _check_positive_number("radius", radius)
    x2r = radius if x2_radius is None else float(x2_radius)
    if not (x2r >= 0 and math.isfinite(x2r)):
        raise ValueError(f"x2_radius must be finite and >= 0, got {x2_radius!r}")
    seed = _check_int("seed", seed, lo=0)
    delta0 = np.zeros(n) if delta0 is None else np.asarray(delta0, float)
    X1 = np.empty((n_traj, n))
    X2 = np.empty((n_traj, n))
    Z1 = np.empty((n_traj, n))
    for j in range(n_traj):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(start + j,)))
        X1[j] = _ball(rng, n, radius, sphere)
        X2[j] = _ball(rng, n, x2r, sphere) if x2r > 0 else 0.0
        Z1[j] = delta0 + (_ball(rng, n, sigma, False) if sigma > 0 else 0.0)
    return X1, X2, X2.copy(), Z1


@dataclass
class MonteCarloResult:
    """Per-trajectory results and the certification summary of :func:`run_montecarlo`."""

    x1_0: np.ndarray
    x2_0: np.ndarray
    z1_0: np.ndarray
    settling_times: np.ndarray
    observer_settling_time: np.ndarray
    energy: np.ndarray
    status: np.ndarray
    bound: float
    T_c: float
    T_c_classical: float
    settings: dict = field(default_factory=dict)
    gamma_c1: float = float("nan")
    gamma_c2: float = float("nan")

    @property
    def settling_time(self) -> np.ndarray:
        return self.settling_times.max(axis=1)

    def violations(self) -> list[dict]:
        """Trajectories with a component not settled by the bound (settled later, or not by T)."""
        out = []
        st = self.settling_time
        for i in np.flatnonzero((self.status == "success") & ~(st <= self.bound)):
            out.append({"index": int(i), "x1_0": self.x1_0[i].tolist(), "x2_0": self.x2_0[i].tolist(),
                        "z1_0": self.z1_0[i].tolist(),
                        "settling_time": None if not np.isfinite(st[i]) else float(st[i])})
        return out

    def summary(self) -> dict:
        ok = self.status == "success"
        st = self.settling_time[ok]
        fin = st[np.isfinite(st)]
        q = {f"q{int(p * 100)}": float(np.quantile(fin, p)) for p in (0.5, 0.9, 0.99)} if fin.size else {}
        mx = float(fin.max()) if fin.size else None
        viol = self.violations()
        return {
            "n": int(len(self.status)),
            "max_settling_time": mx,
            "min_settling_time": float(fin.min()) if fin.size else None,
            "mean_settling_time": float(fin.mean()) if fin.size else None,
            "quantiles": q,
            "not_settled_by_T": int(np.sum(ok & ~np.isfinite(self.settling_time))),
            "T_c": self.T_c,
            "T_c_classical": self.T_c_classical,
            "gamma_c1": self.gamma_c1,
            "gamma_c2": self.gamma_c2,
            "bound": self.bound,
            "tightness": None if mx is None else mx / self.T_c,
            "tightness_classical": None if mx is None else mx / self.T_c_classical,
            "violations": len(viol),
            "violation_list": viol[:100],
            "diverged": int(np.sum(~ok)),
            "max_sync_spread": float(np.nanmax(self.settling_times.max(1) - self.settling_times.min(1))) if fin.size else None,
            "max_observer_settling_time": float(np.nanmax(self.observer_settling_time)) if ok.any() else None,
            "settings": self.settings,
        }


class _Progress:
    def __init__(self, total, chunks, stream, label):
        self.total, self.chunks, self.stream, self.label = total, chunks, stream, label
        self.t0 = time.perf_counter()
        self.base = 0

    def start(self, reused_traj, reused_chunks):
        self.base = reused_traj
        if self.stream is not None and reused_chunks:
            self.stream.write(f"{self.label}: resuming, {reused_chunks}/{self.chunks} chunks already done\n")

    def __call__(self, done, chunks_done):
        if self.stream is None:
            return
        el = time.perf_counter() - self.t0
        new = done - self.base
        rate = new / el if el > 0 and new > 0 else float("nan")
        eta = (self.total - done) / rate if rate > 0 else float("nan")
        self.stream.write(f"\r{self.label}: chunk {chunks_done}/{self.chunks}, {done}/{self.total} trajectories, "
                          f"{rate:.0f}/s, ETA {eta:.0f} s   ")
        if done >= self.total:
            self.stream.write("\n")
        self.stream.flush()


def _run_spec(n, radius, controller, params, T, dt, seed, sphere, x2_radius, tol, chunk):
    return {"n": n, "radius": radius, "controller": controller, "params": params.to_flat(), "T": T, "dt": dt,
            "seed": seed, "sphere": bool(sphere), "x2_radius": radius if x2_radius is None else float(x2_radius),
            "tol": tol, "chunk": chunk, "plant": "Table 2 plant", "ftsc_sampling": 1}


def run_chunk(spec: dict, start: int, m: int) -> dict:
    """Simulate trajectories ``start .. start + m - 1`` of a run (top-level: runs on Dask workers too)."""
    params = FTSCParams.from_flat(**spec["params"])
    plant = table2_plant()
    cls = SynchronizedController if spec["controller"] == "sync" else ElementwiseController
    X1, X2, Z0, Z1 = sample_initial_states(m, spec["radius"], seed=spec["seed"], start=start,
                                           sphere=spec["sphere"], x2_radius=spec["x2_radius"],
                                           sigma=params.disturbance.sigma, delta0=plant.eval_disturbance(0.0),
                                           n=plant.n)
    obs_tol = observer_tolerance(params.observer.k3, spec["dt"])
    br = simulate_batch(plant, cls.from_params(params), params.observer, X1, X2, z0_0=Z0, z1_0=Z1,
                        T=spec["T"], dt=spec["dt"], tol=spec["tol"], observer_tol=obs_tol)
    return {"x1_0": X1, "x2_0": X2, "z1_0": Z1, "settling_times": br.settling_times,
            "observer_settling_time": br.observer_settling_time, "energy": br.energy,
            "status": br.status.astype("U12")}


def run_montecarlo(n, radius, *, controller="sync", params: FTSCParams | None = None, T=10.0, dt=1e-4,
                   seed=0, sphere=False, x2_radius=None, tol=1e-4, bound=None, chunk=1000,
                   progress=sys.stderr, out=None, scheduler=None) -> MonteCarloResult:
    """Certify T_c for the Table 2 plant over ``n`` random initial states of radius ``radius``.

    (For other plants, use :func:`ftsc.batch.simulate_batch` directly.)

    ``bound`` (default T_c of (37) for ``params``) is the bound checked; a
    settling time above it -- or no settling by T -- is a violation.

    The run is split into chunks of ``chunk`` trajectories.  With ``out``, every
    finished chunk is written atomically into ``out/chunks`` beside a manifest of
    the run's parameters; running again skips finished chunks (a corrupt chunk is
    recomputed, a different manifest is refused).  ``scheduler`` is a Dask
    scheduler address (``"tcp://host:port"``) or ``"local"`` for a LocalCluster;
    ``None`` runs in this process.
    """
    from .checkpoint import ChunkStore

    n = _check_int("n", n)
    radius = _check_positive_number("radius", radius)
    chunk = _check_int("chunk", chunk)
    params = params or table2()
    if controller not in ("sync", "elementwise"):
        raise ValueError(f"controller must be 'sync' or 'elementwise', got {controller!r}")
    T = _check_positive_number("T", T)
    dt = _check_positive_number("dt", dt)
    cb, cl = params.controller_bound(), params.classical_controller_bound()
    bound = cb.T_c if bound is None else _check_positive_number("bound", bound)
    spec = _run_spec(n, radius, controller, params, T, dt, seed, sphere, x2_radius, tol, chunk)
    starts = list(range(0, n, chunk))
    sizes = [min(chunk, n - s) for s in starts]
    store = ChunkStore(out, spec) if out is not None else None
    results: dict[int, dict] = {}
    if store is not None:
        for c in range(len(starts)):
            data = store.load(c)
            if data is not None:
                results[c] = data
    prog = _Progress(n, len(starts), progress, f"monte carlo ({controller}, R = {radius:g})")
    prog.start(sum(sizes[c] for c in results), len(results))
    pending = [c for c in range(len(starts)) if c not in results]

    def finished(c, data):
        if store is not None:
            store.save(c, data)
        results[c] = data
        prog(sum(sizes[k] for k in results), len(results))

    if scheduler is None:
        for c in pending:
            finished(c, run_chunk(spec, starts[c], sizes[c]))
    else:
        from .distributed import map_chunks
        map_chunks(scheduler, spec, [(c, starts[c], sizes[c]) for c in pending], finished)
    parts = [results[c] for c in range(len(starts))]
    cat = lambda k: np.concatenate([p[k] for p in parts])
    settings = dict(spec, observer_tol=observer_tolerance(params.observer.k3, dt), sigma=params.disturbance.sigma,
                    chunks=len(starts), chunks_reused=len(starts) - len(pending))
    return MonteCarloResult(x1_0=cat("x1_0"), x2_0=cat("x2_0"), z1_0=cat("z1_0"),
                            settling_times=cat("settling_times"),
                            observer_settling_time=cat("observer_settling_time"),
                            energy=cat("energy"), status=cat("status"),
                            bound=bound, T_c=cb.T_c, T_c_classical=cl.T_c, settings=settings,
                            gamma_c1=cb.gamma_c1, gamma_c2=cb.gamma_c2)


def radius_sweep(radii, n, out=None, **kw) -> list[dict]:
    """Worst observed settling time for each radius (the LUB is approached as ||x0|| grows).

    With ``out``, each radius checkpoints into ``out/R<radius>``.
    """
    from pathlib import Path

    rows = []
    for R in radii:
        res = run_montecarlo(n, R, out=None if out is None else Path(out) / f"R{R:g}", **kw)
        s = res.summary()
        rows.append({"radius": float(R), **{k: s[k] for k in ("max_settling_time", "tightness", "violations",
                                                               "diverged", "T_c", "T_c_classical", "gamma_c1",
                                                               "gamma_c2")}})
    return rows


def plot_histogram(res: MonteCarloResult):
    """Histogram of the settling times with T_c (37) and T_c-bar (50) marked."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    st = res.settling_time[np.isfinite(res.settling_time)]
    fig, ax = plt.subplots(figsize=(8, 4.5), constrained_layout=True)
    ax.hist(st, bins=60, color="tab:blue", alpha=0.8, label=f"{len(st)} trajectories")
    ax.axvline(res.T_c, color="tab:green", ls="--", label=f"$T_c$ (37) = {res.T_c:.3f} s")
    ax.axvline(res.T_c_classical, color="tab:red", ls="-.", label=r"$\bar T_c$ (50) = " + f"{res.T_c_classical:.3f} s")
    if st.size:
        ax.axvline(st.max(), color="k", ls=":", label=f"max observed {st.max():.3f} s")
    s = res.settings
    ax.set_xlabel(f"settling time at tol {s['tol']:g} (s)")
    ax.set_ylabel("count")
    ax.set_title(f"Monte Carlo: {s['controller']} controller, |x(0)| <= {s['radius']:g}, dt = {s['dt']:g}")
    ax.legend(fontsize=8)
    return fig


def plot_sweep(rows):
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    R = [r["radius"] for r in rows]
    worst = [np.nan if r["max_settling_time"] is None else r["max_settling_time"] for r in rows]
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    ax.semilogx(R, worst, "o-", label="worst observed settling time")
    ax.axhline(rows[0]["T_c"], color="tab:green", ls="--", label=f"$T_c$ (37) = {rows[0]['T_c']:.3f} s")
    ax.axhline(rows[0]["T_c_classical"], color="tab:red", ls="-.", label=r"$\bar T_c$ (50)")
    g1, g2 = rows[0]["gamma_c1"], rows[0]["gamma_c2"]
    ax.axhline(g1 + g2, color="tab:purple", ls=":", label=r"$\gamma_{c1}+\gamma_{c2}$" + f" = {g1 + g2:.3f} s")
    ax.axhline(g1, color="tab:gray", ls=":", label=r"$\gamma_{c1}$ (sliding stage, Lemma 3)" + f" = {g1:.3f} s")
    ax.set_xlabel("radius R of the initial states")
    ax.set_ylabel("settling time (s)")
    ax.set_title("worst settling time against the radius")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="center right", fontsize=8)
    return fig


def write_outputs(out, res: MonteCarloResult, summary: dict) -> None:
    from pathlib import Path
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "montecarlo.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n")
    tmp.replace(out / "montecarlo.json")
    fig = plot_histogram(res)
    fig.savefig(out / "montecarlo_hist.png", dpi=150)
    plt.close(fig)
