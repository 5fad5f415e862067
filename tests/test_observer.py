"""Observer (13) in the output-error form (DESIGN.md errata 1) and its error dynamics (17)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ftsc import sig_c, sign_c, table2
from ftsc.observer import observer_rhs

G = table2().observer
vec = arrays(np.float64, 3, elements=st.floats(-1e3, 1e3))


@given(vec, vec, vec, vec, vec)
@settings(max_examples=200, deadline=None)
def test_eq13_output_error_form_gives_error_dynamics_eq17(z0, z1, x2, known, delta):
    dz0, dz1 = observer_rhs(z0, z1, x2, known, G)
    dx2 = known + delta  # plant (7): x2' = f0 + G0 u + Delta
    e0, e1 = z0 - x2, z1 - delta
    expected = -G.k1 * sig_c(e0, 0.5) - G.k2 * sig_c(e0, G.lam) + e1
    np.testing.assert_allclose(dz0 - dx2, expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(dz1, -G.k3 * sign_c(e0))


def test_eq13_printed_form_differs_errata1():
    # printed (13) with sig_c(z0): not the same as the output-error form when x2 != 0
    z0, z1, x2, known = np.array([1.0]), np.array([0.0]), np.array([1.0]), np.array([0.0])
    dz0, dz1 = observer_rhs(z0, z1, x2, known, G)
    printed = -G.k1 * sig_c(z0, 0.5) - G.k2 * sig_c(z0, G.lam) + known + z1
    assert dz0[0] == 0.0 and dz1[0] == 0.0  # zero output error: nothing to correct
    assert printed[0] != 0.0


def test_observer_shapes_checked():
    with pytest.raises(ValueError, match="z1 must have shape"):
        observer_rhs(np.zeros(3), np.zeros(2), np.zeros(3), np.zeros(3), G)
