"""Settling-time bounds: Lemma 1, Theorem 1-3, (49), (50), Fig. 7."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from ftsc import (
    TABLE2_SIGMA,
    classical_controller_bound,
    controller_bound,
    gamma,
    polyakov_bound,
    table2,
)


def _quad_lemma1(a, b, p, g, chi):
    # substitute x = xc e^u (xc: crossover a x^p = b x^g); the integrand then decays
    # exponentially on both sides, so plain quadrature is accurate.
    xc = (a / b) ** (1.0 / (g - p))

    def f(u):
        lx = math.log(xc) + u
        return math.exp(lx - chi * np.logaddexp(math.log(a) + p * lx, math.log(b) + g * lx))

    tot = 0.0
    for lo, hi in ((-2000.0, -20.0), (-20.0, 0.0), (0.0, 20.0), (20.0, 2000.0)):
        tot += quad(f, lo, hi, limit=400, epsrel=1e-12, epsabs=0)[0]
    return tot


@pytest.mark.parametrize("a", [1e-6, 1e-2, 1.0, 37.0, 1e6])
@pytest.mark.parametrize("b", [1e-6, 0.2, 1e6])
@pytest.mark.parametrize(
    "p,g,chi", [(0.5, 1.5, 1.0), (7 / 13, 15 / 9, 1.0), (0.3, 2.0, 1.5), (0.9, 3.0, 0.6), (0.75, 1.1111, 1.0)]
)
def test_gamma_lemma1_matches_quadrature(a, b, p, g, chi):
    assert gamma(a, b, p, g, chi) == pytest.approx(_quad_lemma1(a, b, p, g, chi), rel=1e-7)


@pytest.mark.parametrize("mu", [1.5, 2.0, 5.0, 13.0])
@pytest.mark.parametrize("a,b", [(1.0, 1.0), (2.0, 0.5), (1e-5, 1e5)])
def test_gamma_closed_form_symmetric_exponents(mu, a, b):
    # p = 1 - 1/mu, g = 1 + 1/mu: B(1/2, 1/2) = pi  =>  gamma = pi mu / (2 sqrt(a b))
    assert gamma(a, b, 1 - 1 / mu, 1 + 1 / mu) == pytest.approx(math.pi * mu / (2 * math.sqrt(a * b)), rel=1e-12)


@given(st.floats(1e-3, 1e3), st.floats(1e-3, 1e3), st.floats(0.05, 0.95), st.floats(1.05, 4.0), st.floats(1e-3, 1e3))
@settings(max_examples=200, deadline=None)
def test_gamma_time_scaling(a, b, p, g, k):
    # V' = -(k a V^p + k b V^g) runs k times faster
    assert gamma(k * a, k * b, p, g) == pytest.approx(gamma(a, b, p, g) / k, rel=1e-10)


@given(st.floats(1e-3, 1e3), st.floats(1e-3, 1e3), st.floats(0.501, 0.999), st.floats(1.001, 3.999))
@settings(max_examples=200, deadline=None)
def test_gamma_lemma3_errata9_equivalence(a1, b1, p1, g1):
    # Lemma 3 states gamma(a1, b1, p1, g1, 1); its proof gives gamma(2a1, 2b1, (1+p1)/2, (1+g1)/2, 1)
    assert gamma(a1, b1, p1, g1) == pytest.approx(gamma(2 * a1, 2 * b1, (1 + p1) / 2, (1 + g1) / 2), rel=1e-10)


@given(st.floats(1e-4, 1e4), st.floats(1e-4, 1e4), st.floats(0.01, 0.99), st.floats(1.01, 5.0), st.floats(0.3, 3.0))
@settings(max_examples=300, deadline=None)
def test_gamma_strictly_below_polyakov(a, b, p, g, chi):
    # away from p*chi = 1 and g*chi = 1, where both bounds diverge and 1 - p*chi cancels
    if not (p * chi < 1 - 1e-9 and g * chi > 1 + 1e-9):
        return
    assert gamma(a, b, p, g, chi) < polyakov_bound(a, b, p, g, chi)


def test_gamma_extreme_arguments_finite_no_overflow():
    a = np.logspace(-6, 6, 25)
    A, B = np.meshgrid(a, a)
    with np.errstate(all="raise"):
        G = gamma(A, B, 0.55, 3.5, 1.0)
    assert np.all(np.isfinite(G)) and np.all(G > 0)


def test_gamma_vectorised_broadcast():
    out = gamma(np.array([1.0, 2.0]), 1.0, 0.5, 1.5)
    assert out.shape == (2,)
    assert out[1] == pytest.approx(gamma(2.0, 1.0, 0.5, 1.5))


def test_polyakov_chi1_closed_form():
    assert polyakov_bound(2.0, 3.0, 0.5, 1.5) == pytest.approx(1 / (2 * 0.5) + 1 / (3 * 0.5))


@pytest.mark.parametrize(
    "kw,msg",
    [
        (dict(alpha=0.0), "alpha"),
        (dict(beta=-1.0), "beta"),
        (dict(p=1.2), "p\\*chi"),
        (dict(g=0.9), "g\\*chi"),
        (dict(alpha=np.nan), "finite"),
        (dict(chi=0.0), "chi"),
    ],
)
def test_gamma_rejects_lemma1_violations(kw, msg):
    args = dict(alpha=1.0, beta=1.0, p=0.5, g=1.5, chi=1.0)
    args.update(kw)
    with pytest.raises(ValueError, match=msg):
        gamma(**args)


# ------------------------------------------------------ (49), (50), Table 2


def test_eq49_paper_value_at_found_sigma():
    # circular: sigma = 0.6486 was solved from this very number (Table 2 gives none); it pins the value of
    # TABLE2_SIGMA, and the sigma-independent test of T_c-bar - T_c below is the real check of (49)-(50)
    assert round(table2().controller_bound().T_c, 4) == 9.3019


def test_eq50_paper_value_at_found_sigma():
    # circular in the same way (one sigma fits both (49) and (50) only because their difference is right)
    assert round(table2().classical_controller_bound().T_c, 4) == 19.2464


def test_found_sigma_interval():
    # sigma in [0.6485, 0.6486] reproduces both printed values; 0.6480 and 0.6490 do not
    for s in (0.6485, TABLE2_SIGMA):
        p = table2(sigma=s)
        assert round(p.controller_bound().T_c, 4) == 9.3019
        assert round(p.classical_controller_bound().T_c, 4) == 19.2464
    for s in (0.6480, 0.6490):
        assert round(table2(sigma=s).controller_bound().T_c, 4) != 9.3019


@pytest.mark.parametrize("sigma", [0.0, 0.3, TABLE2_SIGMA, 4.4721, 50.0])
def test_eq49_eq50_difference_is_9_9445_for_any_sigma(sigma):
    # the paper's own check, free of the unknown sigma: 19.2464 - 9.3019 = 9.9445 s with the corrected (50)
    p = table2(sigma=sigma)
    diff = p.classical_controller_bound().T_c - p.controller_bound().T_c
    assert round(diff, 4) == 9.9445


def test_eq50_errata5_printed_observer_term_is_twice_the_corrected():
    p = table2()
    fixed = p.classical_controller_bound()
    printed = p.classical_controller_bound(printed_observer_term=True)
    assert printed.T_ob1 == pytest.approx(2 * fixed.T_ob1)
    assert fixed.T_ob1 == pytest.approx(2 / 10 + 1 / (50 * (11 / 9 - 1)))
    # the printed form does not reproduce the paper's own 19.2464
    assert round(printed.T_c, 4) != 19.2464


def test_theorem2_eq15_parts():
    ob = table2().observer_bound()
    assert ob.M == pytest.approx(20.657) and ob.m == pytest.approx(19.343)
    assert ob.h == pytest.approx(0.1 + (2 * math.e / (19.343 * 10)) ** (1 / 3))  # errata 7: e = Euler
    assert ob.gamma_ob == pytest.approx(gamma(20, 100, 0.75, (1 + 11 / 9) / 2))  # errata 2
    assert ob.T_ob == pytest.approx(ob.gamma_ob + ob.T_ob2 + ob.T_ob0)
    assert ob.T_ob0 == pytest.approx(TABLE2_SIGMA / 19.343)


def test_theorem3_eq37_parts():
    cb = table2().controller_bound()
    assert cb.T_c == pytest.approx(cb.T_ob + cb.gamma_c1 + cb.gamma_c2)
    assert cb.gamma_c1 == pytest.approx(gamma(2, 0.4, (1 + 7 / 13) / 2, (1 + 15 / 9) / 2))
    assert cb.gamma_c2 == pytest.approx(gamma(10, 0.4, (1 + 7 / 13) / 2, (1 + 15 / 9) / 2))


def test_fig7_ratio_above_one_and_unbounded_at_both_ends():
    flat = table2().to_flat()
    flat.pop("eps")
    w = np.logspace(-3, 3, 241)
    flat.update(alpha1=w, alpha2=w, beta1=1 / w, beta2=1 / w)
    ratio = classical_controller_bound(**flat).T_c / controller_bound(**flat).T_c
    assert ratio.shape == w.shape
    assert np.all(ratio > 1)
    i_min = int(np.argmin(ratio))
    assert 0 < i_min < len(w) - 1
    assert np.all(np.diff(ratio[:i_min]) < 0) and np.all(np.diff(ratio[i_min + 1 :]) > 0)
    # grows without bound toward both ends: keeps growing past the plotted range
    far = dict(
        flat,
        alpha1=np.array([1e-6, 1e6]),
        alpha2=np.array([1e-6, 1e6]),
        beta1=np.array([1e6, 1e-6]),
        beta2=np.array([1e6, 1e-6]),
    )
    r_far = classical_controller_bound(**far).T_c / controller_bound(**far).T_c
    assert r_far[0] > 10 * ratio[0] and r_far[1] > 10 * ratio[-1]
