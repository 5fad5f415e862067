"""Validation of every condition the paper states (Table 2, (13), (16), (24), (28), (36))."""

import dataclasses

import pytest

from ftsc import FTSCParams, InputTypeError, ObserverGains, table2


@pytest.mark.parametrize(
    "override,pattern",
    [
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
    ],
)
def test_each_violated_condition_is_named(override, pattern):
    with pytest.raises(ValueError, match=pattern):
        table2().replace(**override)


def test_table2_preset_values():
    p = table2()
    f = p.to_flat()
    assert f == pytest.approx(
        dict(
            k1=10,
            k2=50,
            k3=20,
            lam=11 / 9,
            alpha1=1,
            beta1=0.2,
            p1=7 / 13,
            g1=15 / 9,
            eps=1e-4,
            alpha2=5,
            beta2=0.2,
            p2=7 / 13,
            g2=15 / 9,
            sigma=0.6486,
            delta=0.657,
        )
    )


def test_non_numbers_are_type_errors():
    with pytest.raises(InputTypeError, match="k1 must be a real number"):
        ObserverGains(k1="ten", k2=50, k3=20, lam=1.2)
    with pytest.raises(InputTypeError, match="k1 must be a real number"):
        ObserverGains(k1=True, k2=50, k3=20, lam=1.2)
    with pytest.raises(InputTypeError, match="k1 must be a real number, got a complex"):
        ObserverGains(k1=10 + 1j, k2=50, k3=20, lam=1.2)
    with pytest.raises(InputTypeError, match="unknown parameter"):
        table2().replace(kk=1)
    p = table2()
    with pytest.raises(InputTypeError, match="observer must be a ObserverGains"):
        FTSCParams(observer=1, manifold=p.manifold, reaching=p.reaching, disturbance=p.disturbance)


def test_no_silent_defaults_parameters_need_every_value():
    # the Table 2 preset comes from table2() only; a partial set is refused with the names missing
    with pytest.raises(TypeError):
        ObserverGains(k1=10.0)
    with pytest.raises(InputTypeError, match="missing parameter.*k2, k3, lam"):
        FTSCParams.from_flat(**{k: v for k, v in table2().to_flat().items() if k not in ("k2", "k3", "lam")})


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        table2().observer.k1 = 3.0


def test_readable_reprs():
    p = table2()
    assert repr(p.observer) == "ObserverGains(k1=10, k2=50, k3=20, lam=1.22222)"
    assert "manifold: alpha1=1, beta1=0.2, p1=0.538462" in repr(p)
    assert "sigma=0.6486, delta=0.657" in repr(p)
