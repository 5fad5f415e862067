"""Sign functions (2)-(6)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ftsc import sig_c, sig_n, sign_c, sign_n

finite = st.floats(allow_nan=False, allow_infinity=False)
vectors = arrays(np.float64, st.integers(1, 6), elements=finite)


def test_sign_c_eq2_exact_zero():
    assert sign_c([-2.0, 0.0, 3.0, -0.0]).tolist() == [-1.0, 0.0, 1.0, 0.0]


def test_sig_c_eq4_values():
    np.testing.assert_allclose(sig_c([-4.0, 0.0, 9.0], 0.5), [-2.0, 0.0, 3.0])
    np.testing.assert_allclose(sig_c([-2.0, 3.0], 0.0), [-1.0, 1.0])


def test_sign_n_eq5_zero_vector_maps_to_zero():
    assert sign_n([0.0, 0.0, 0.0]).tolist() == [0.0, 0.0, 0.0]


def test_sig_n_eq6_values():
    np.testing.assert_allclose(sig_n([3.0, 4.0], 2.0), [15.0, 20.0])  # 25 * [0.6, 0.8]


def test_batch_on_last_axis():
    x = np.array([[3.0, 4.0], [0.0, 0.0], [-1.0, 0.0]])
    np.testing.assert_allclose(sign_n(x), [[0.6, 0.8], [0, 0], [-1, 0]])
    np.testing.assert_allclose(sig_n(x, 0.5)[0], np.sqrt(5) * np.array([0.6, 0.8]))
    assert sig_c(x, 0.5).shape == x.shape


@given(vectors)
@settings(max_examples=200, deadline=None)
def test_sign_n_eq5_finite_and_unit_norm_for_every_finite_input(x):
    y = sign_n(x)
    assert np.all(np.isfinite(y))
    if np.any(x != 0):
        assert np.any(y != 0)
        # unit norm (scaled norm: no under/overflow even for 1e-300 or 1e300 entries)
        assert abs(np.sqrt(np.sum((y / np.max(np.abs(y))) ** 2)) * np.max(np.abs(y)) - 1) < 1e-12
        # sign preserved wherever the component does not underflow
        assert np.all((np.sign(y) == np.sign(x)) | (y == 0))
    else:
        assert np.all(y == 0)


@given(vectors, st.floats(0.0, 3.0))
@settings(max_examples=200, deadline=None)
def test_sig_c_eq4_matches_definition(x, a):
    xs = np.clip(x, -1e50, 1e50)
    y = sig_c(xs, a)
    expected = np.sign(xs) * np.abs(xs) ** a
    np.testing.assert_allclose(y, expected, rtol=1e-12)
    assert np.all(np.isfinite(sign_c(x)))


@given(arrays(np.float64, st.integers(1, 6), elements=st.floats(-1e50, 1e50)), st.floats(0.0, 3.0))
@settings(max_examples=200, deadline=None)
def test_sig_n_eq6_norm_is_norm_to_the_a(x, a):
    y = sig_n(x, a)
    s = np.max(np.abs(x))
    r = 0.0 if s == 0 else s * np.linalg.norm(x / s)
    if r == 0:
        assert np.all(y == 0)
    else:
        if r**a == 0.0 or not np.isfinite(r**a):  # the true value under/overflows
            return
        ny = np.max(np.abs(y)) * np.linalg.norm(y / np.max(np.abs(y)))
        np.testing.assert_allclose(ny, r**a, rtol=1e-10)
        # direction preserved: sig_n^a(x) is parallel to x (Lemma 2's basis)
        np.testing.assert_allclose(y / ny, (x / s) / np.linalg.norm(x / s), atol=1e-12)


@pytest.mark.parametrize("fun", [sign_c, sign_n])
def test_non_finite_input_rejected(fun):
    with pytest.raises(ValueError, match="finite"):
        fun([1.0, np.nan])


def test_bad_exponent_rejected():
    with pytest.raises(ValueError, match="exponent"):
        sig_n([1.0, 2.0], -1.0)
    with pytest.raises(TypeError, match="exponent"):
        sig_c([1.0], "x")
    with pytest.raises(ValueError, match="scalar"):
        sign_n(1.0)
