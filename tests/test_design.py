"""Gain design for a deadline from T_c (37), using Lemma 1's time scaling."""

import json

import pytest

from ftsc import gamma, table2, table2_plant
from ftsc.cli import main
from ftsc.design import design_for_deadline
from ftsc.montecarlo import run_montecarlo


@pytest.mark.parametrize("deadline", [40.0, 9.3, 5.0, 3.0, 1.0, 0.3])
def test_eq37_designed_bound_equals_deadline(deadline):
    p = table2()
    d = design_for_deadline(p, deadline)
    assert d.T_c == pytest.approx(deadline, rel=1e-9)
    assert d.params.controller_bound().T_c == pytest.approx(deadline, rel=1e-9)  # valid params (16) etc.
    assert d.observer_scale >= 1.0  # the observer is never slowed down
    assert d.T_ob <= max(0.25 * deadline, p.observer_bound().T_ob) * (1 + 1e-9)
    q = d.params.to_flat()
    for k in ("p1", "g1", "p2", "g2", "eps", "lam", "sigma", "delta"):
        assert q[k] == p.to_flat()[k]


def test_lemma1_time_scaling_used_for_the_controller_stages():
    p = table2()
    d = design_for_deadline(p, 5.0)
    m = d.params.manifold
    c1 = gamma(2 * m.alpha1, 2 * m.beta1, (1 + m.p1) / 2, (1 + m.g1) / 2)
    assert c1 == pytest.approx(p.controller_bound().gamma_c1 / d.controller_scale, rel=1e-12)


def test_theorem3_designed_gains_meet_the_deadline_in_simulation():
    d = design_for_deadline(table2(), 3.0)
    s = run_montecarlo(table2_plant(), "sync", d.params, 12, 100.0, T=4.0, dt=1e-4, progress=None).summary()
    assert s["violations"] == 0 and s["diverged"] == 0 and s["max_settling_time"] < 3.0


@pytest.mark.parametrize(
    "kw,msg",
    [
        (dict(deadline=0.0), "deadline must be finite and > 0"),
        (dict(deadline=float("nan")), "deadline must be finite"),
        (dict(deadline=3.0, observer_share=1.0), "observer_share"),
    ],
)
def test_bad_input(kw, msg):
    with pytest.raises(ValueError, match=msg):
        design_for_deadline(table2(), **kw)


def test_cli_design_json(capsys):
    assert main(["design", "--deadline", "3", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["T_c"] == pytest.approx(3.0) and d["params"]["alpha1"] > 1.0
    assert main(["design", "--deadline", "-1"]) == 2
