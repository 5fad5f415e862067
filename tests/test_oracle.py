"""ftsc against an independent NumPy implementation of the paper's equations (tests/oracle.py)."""

import numpy as np
import oracle
import pytest

import ftsc

P = ftsc.table2()
PLANT = ftsc.table2_plant()
SYNC = ftsc.table2_controller("sync")


def _compare(ctrl, law, x1, x2, steps=3000, dt=1e-4):
    o = oracle.run(law, x1, x2, dt=dt, steps=steps)
    r = ftsc.simulate(PLANT, ctrl, P.observer, x1, x2, T=steps * dt, dt=dt)
    for k in ("x1", "x2", "z0", "z1", "u"):
        a, b = getattr(r, k), o[k]
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12 * np.abs(b).max(), err_msg=k)


@pytest.mark.parametrize(
    "x1,x2",
    [
        ([1.0, 2.0, 3.0], [0.0, 0.0, 0.0]),  # outer branch of (29), the reaching phase
        ([30.0, -20.0, 10.0], [1.0, -2.0, 0.5]),
        ([3e-5, -2e-5, 1e-5], [1e-4, 0.0, -1e-4]),  # ||x1|| < eps: the inner branch (35)-(36)
    ],
)
@pytest.mark.parametrize("kind", ["sync", "elementwise"])
def test_eq28_eq44_closed_loop_agrees_with_the_independent_numpy_oracle(kind, x1, x2):
    law = oracle.sync_law if kind == "sync" else oracle.elementwise_law
    _compare(ftsc.table2_controller(kind), law, x1, x2)


def test_eq41_eq43_start_on_the_manifold_agrees_with_the_oracle():
    x1 = np.array([0.5, -1.0, 2.0])
    _compare(SYNC, oracle.sync_law, x1, SYNC.manifold_velocity(x1))
