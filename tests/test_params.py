"""Validation of every condition the paper states (Table 2, (13), (16), (24), (28), (36))."""

import pytest

from ftsc import FTSCParams, ObserverGains, table2


@pytest.mark.parametrize("override,pattern", [
    (dict(k1=0.0), r"k1 = 0 must be > 0 \(observer gains of \(13\)\)"),
    (dict(k2=-1.0), r"k2 = -1 must be > 0"),
    (dict(k3=0.0), r"k3 = 0 must be > 0"),
    (dict(lam=1.0), r"lam = 1 must satisfy lam > 1 \(observer \(13\)\)"),
    (dict(alpha1=0.0), r"alpha1 = 0 must be > 0 \(manifold \(24\)\)"),
    (dict(beta1=-0.2), r"beta1 = -0.2 must be > 0"),
    (dict(p1=0.5), r"p1 = 0.5 must satisfy 1/2 < p1 < 1 \(range after \(36\)\)"),
    (dict(p1=1.0), r"p1 = 1 must satisfy 1/2 < p1 < 1"),
    (dict(g1=1.0), r"g1 = 1 must satisfy 1 < g1 < 4"),
    (dict(g1=4.0), r"g1 = 4 must satisfy 1 < g1 < 4"),
    (dict(eps=0.0), r"eps = 0 must be > 0 \(switching radius of \(29\)\)"),
    (dict(alpha2=0.0), r"alpha2 = 0 must be > 0 \(reaching law \(28\)\)"),
    (dict(beta2=0.0), r"beta2 = 0 must be > 0"),
    (dict(p2=0.0), r"p2 = 0 must satisfy 0 < p2 < 1 \(after \(28\)\)"),
    (dict(p2=1.0), r"p2 = 1 must satisfy 0 < p2 < 1"),
    (dict(g2=1.0), r"g2 = 1 must satisfy g2 > 1 \(after \(28\)\)"),
    (dict(sigma=-1.0), r"sigma = -1 must be >= 0 \(Assumption 1\)"),
    (dict(delta=-0.1), r"delta = -0.1 must be >= 0"),
    (dict(k3=0.5), r"k3 = 0.5 must exceed delta = 0.657 \(condition \(16\)\)"),
    (dict(k1=5.0), r"k1 = 5 must exceed M\*h = 12.04\d* \(condition \(16\)"),
    (dict(k1=float("inf")), r"k1 must be finite"),
    (dict(p1=float("nan")), r"p1 must be finite"),
])
def test_each_violated_condition_is_named(override, pattern):
    with pytest.raises(ValueError, match=pattern):
        table2().replace(**override)


def test_table2_preset_values():
    p = table2()
    f = p.to_flat()
    assert f == pytest.approx(dict(k1=10, k2=50, k3=20, lam=11 / 9, alpha1=1, beta1=0.2, p1=7 / 13,
                                   g1=15 / 9, eps=1e-4, alpha2=5, beta2=0.2, p2=7 / 13, g2=15 / 9,
                                   sigma=0.6486, delta=0.657))


def test_non_numbers_are_type_errors():
    with pytest.raises(TypeError, match="k1 must be a real number"):
        ObserverGains(k1="ten")
    with pytest.raises(TypeError, match="k1 must be a real number"):
        ObserverGains(k1=True)
    with pytest.raises(TypeError, match="unknown parameter"):
        table2().replace(kk=1)
    with pytest.raises(TypeError, match="observer must be a ObserverGains"):
        FTSCParams(observer=1)


def test_frozen():
    with pytest.raises(Exception):
        table2().observer.k1 = 3.0
