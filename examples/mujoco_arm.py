"""ftsc's synchronized controller on MuJoCo's physics: the two-link arm at 1 kHz, zero-order hold.

    python examples/mujoco_arm.py [--fast] [--mjcf FILE] [--out DIR]

MuJoCo's model (``ftsc/interop/data/two_link_arm.xml``, or ``--mjcf``) is the true
plant, stepped at 1e-4 s; the controller runs every 1e-3 s with the nominal
M(q), C, g of ``ftsc.plants.arm`` and observer (13).  MuJoCo's joint damping,
armature and the masses' own inertia are left unmodelled, and a disturbance
torque acts on the joints: all of it is disturbance the observer must absorb.
Beside it, ftsc's own simulation of the nominal model at the same control rate.
Prints both joints' arrival times and saves ``mujoco_arm.png``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import ftsc


def main(fast: bool = False, mjcf=None, out: Path | None = None) -> dict:
    from ftsc.interop.mujoco import arm_demo

    T = 3.0 if fast else 6.0
    t0 = time.perf_counter()
    res = arm_demo(T=T, mjcf=mjcf)
    wall = time.perf_counter() - t0
    mj, own = res["mujoco"], res["ftsc"]
    for name, key, r in (("MuJoCo (true plant)", "mujoco", mj), ("ftsc (nominal model)", "ftsc", own)):
        rel, ab = res["arrivals"][key]["relative"], res["arrivals"][key]["absolute"]
        print(
            f"{name}: {r.message}; joints arrive at {rel[0]:.3f} and {rel[1]:.3f} s (1e-3 of their size; "
            f"spread {abs(rel[0] - rel[1]):.4f} s), at |q_i| <= 1e-3: {ab[0]:.3f} and {ab[1]:.3f} s"
        )
    eff = np.nanmax(np.linalg.norm(mj.delta, axis=1))
    print(
        f"T_c (37) = {res['T_c']:.3f} s; both runs {wall:.1f} s for {T:g} s ({mj.meta['physics']['engine']}, "
        f"physics dt {mj.meta['physics']['physics_dt']:g} s); largest effective disturbance the observer "
        f"absorbed {eff:.3f} rad/s^2"
    )
    fig = ftsc.plots.plot_response([mj, own], labels=["MuJoCo", "ftsc nominal"], tol=1e-3)
    fig.suptitle("two-link arm at 1 kHz: MuJoCo physics against ftsc's nominal model")
    path = Path(out or ".") / "mujoco_arm.png"
    fig.savefig(path, dpi=110)
    print(f"saved {path}")
    return res


if __name__ == "__main__":
    args = sys.argv[1:]
    mjcf = args[args.index("--mjcf") + 1] if "--mjcf" in args else None
    out = Path(args[args.index("--out") + 1]) if "--out" in args else None
    try:
        main(fast="--fast" in args, mjcf=mjcf, out=out)
    except (ftsc.InputError, ImportError) as e:
        print(f"mujoco_arm: error: {e}", file=sys.stderr)
        sys.exit(2)
