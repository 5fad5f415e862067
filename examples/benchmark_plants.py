"""The built-in benchmark plants under the synchronized controller (28) with observer (13).

    python examples/benchmark_plants.py attitude [--fast] [--out DIR]
    python examples/benchmark_plants.py chain [--fast] [--out DIR]

For the plant it takes: its Assumption-1 constants, gains designed for a
deadline D (``design_for_deadline``), one simulation from a large initial error
(the axes' arrival times at a tolerance relative to their size: together), the
same against the element-wise controller (44) (apart), a Monte Carlo check of
the bound, and a figure ``<plant>_response.png``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import ftsc
from ftsc.plants.attitude import assumption1, rigid_body_attitude
from ftsc.plants.chain import mass_chain

CASES = {
    # plant factory, x1(0), deadline D (s), the Monte Carlo radius, what x1 is
    "attitude": (rigid_body_attitude, np.array([0.4, -0.25, 0.15]), 6.0, 0.4, "MRP attitude error"),
    "chain": (mass_chain, np.array([0.3, -0.2, 0.25]), 3.0, 0.5, "displacements (m)"),
}


def main(name: str, fast: bool = False, out: Path | None = None) -> dict:
    factory, x1_0, deadline, radius, what = CASES[name]
    plant = factory()
    if name == "attitude":
        sigma, _ = assumption1()
    else:
        sigma = float(np.linalg.norm(plant.eval_disturbance(0.0)))
    params = ftsc.table2().replace(sigma=max(sigma, 1e-3), delta=max(plant.delta_bound, 1e-3))
    print(f"{plant.name}: sigma = {params.disturbance.sigma:.4g}, delta = {params.disturbance.delta:.4g}")
    design = ftsc.design_for_deadline(params, deadline, plant=plant)
    print(
        f"design for T_c = {deadline:g} s: controller gains x {design.controller_scale:.3f}, observer gains x "
        f"{design.observer_scale:.3f} (T_ob = {design.T_ob:.3f} s)"
    )
    runs = {}
    for kind in ("sync", "elementwise"):
        t0 = time.perf_counter()
        r = ftsc.simulate(
            plant,
            design.controller(kind),
            design.params.observer,
            x1_0,
            np.zeros(plant.n),
            T=deadline,
            dt=1e-4,
            save_every=10,
        )
        rel = ftsc.metrics.relative_settling_times(r, 1e-3)
        runs[kind] = r
        print(
            f"{kind}: {r.message} in {time.perf_counter() - t0:.2f} s; arrivals at 1e-3 of each axis's size: "
            f"{', '.join(f'{v:.3f}' for v in rel)} s (spread {rel.max() - rel.min():.4f} s)"
        )
    n_mc = 8 if fast else 200
    t0 = time.perf_counter()
    s = design.verify(plant, n_mc, radius, dt=1e-4, progress=None).summary()
    print(
        f"Monte Carlo, {n_mc} starts within radius {radius:g}: worst settling {s['max_settling_time']:.3f} s "
        f"against T_c = {s['T_c']:.3f} s, failures {s['failures']} ({time.perf_counter() - t0:.1f} s)"
    )
    fig = ftsc.plots.plot_response(
        [runs["sync"], runs["elementwise"]], labels=["synchronized (28)", "element-wise (44)"], tol=1e-4
    )
    fig.suptitle(f"{plant.name}: x1 = {what}, gains for T_c = {deadline:g} s")
    path = Path(out or ".") / f"{name}_response.png"
    fig.savefig(path, dpi=110)
    print(f"saved {path}")
    return {"runs": runs, "summary": s, "design": design}


if __name__ == "__main__":
    args = sys.argv[1:]
    if not args or args[0] not in CASES:
        print(f"usage: python examples/benchmark_plants.py {{{','.join(CASES)}}} [--fast] [--out DIR]", file=sys.stderr)
        sys.exit(2)
    out = Path(args[args.index("--out") + 1]) if "--out" in args else None
    main(args[0], fast="--fast" in args, out=out)
