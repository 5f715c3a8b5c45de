"""The 4th-order staggered stencils of thesis Eqs. 189-202 (railvib.stencils)."""
from fractions import Fraction

import numpy as np
import pytest

from railvib import stencils as st

PRINTED = {
    "interior": (st.INTERIOR, (), ()),
    "eq199": (st.EQ199, (), ()),
    "eq200": (st.EQ200, (-1.0,), (st.EQ200_DERIV,)),
    "eq201": (st.EQ201, (), ()),
    "eq202": (st.EQ202, (), ()),
}
# leading error coefficients c in c h^4 f^(5), re-derived (docs/wafda.md)
LEADING = {"interior": Fraction(-3, 640), "eq199": Fraction(71, 1920), "eq200": Fraction(-127, 42240),
           "eq201": Fraction(-7, 128), "eq202": Fraction(-1, 1920)}


@pytest.mark.parametrize("name", PRINTED)
def test_printed_weights_are_the_taylor_weights(name):
    (offsets, weights), doffs, dweights = PRINTED[name]
    w, d = st.fd_weights(offsets, doffs)
    assert w == tuple(weights)
    assert d == tuple(dweights)
    coef, order = st.leading_error(offsets, weights, doffs, dweights)
    assert order == 4
    assert coef == LEADING[name]


def _poly(deg, x, L):
    c = np.linspace(0.3, 1.1, deg + 1)
    p = np.polynomial.Polynomial(c)
    return p(x / L), p.deriv()(x / L) / L


N, H = 9, 0.37
L = N * H
NODES = np.arange(N + 1) * H
CENTRES = (np.arange(N) + 0.5) * H


@pytest.mark.parametrize("deg", range(5))
def test_node_to_centre_exact_to_degree_4(deg):
    f, df = _poly(deg, NODES, L)
    _, dfc = _poly(deg, CENTRES, L)
    np.testing.assert_allclose(st.node_to_centre(N, H) @ f, dfc, atol=1e-11)


@pytest.mark.parametrize("deg", range(3))
def test_zero_face_operators_exact(deg):
    # a field vanishing on both faces: x (L - x) q(x), total degree <= 4
    def field(x):
        q, dq = _poly(deg, x, L)
        return x * (L - x) * q, (L - 2 * x) * q + x * (L - x) * dq

    fc, _ = field(CENTRES)
    _, dfn = field(NODES)
    np.testing.assert_allclose(st.centre_to_node_zero_faces(N, H) @ fc, dfn, atol=1e-11)
    fn, _ = field(NODES)
    _, dfc = field(CENTRES)
    np.testing.assert_allclose(st.node_to_centre_zero_faces(N, H) @ fn[1:N], dfc, atol=1e-11)


@pytest.mark.parametrize("deg", range(5))
def test_centre_to_node_operators_exact(deg):
    fc, _ = _poly(deg, CENTRES, L)
    f_face, df_face = _poly(deg, np.array([0.0, L]), L)
    _, dfn = _poly(deg, NODES, L)
    d, e = st.centre_to_interior_node(N, H, with_face_derivative=True)
    np.testing.assert_allclose(d @ fc + e @ df_face, dfn[1:N], atol=1e-11)
    plain = st.centre_to_interior_node(N, H, with_face_derivative=False)
    np.testing.assert_allclose(plain @ fc, dfn[1:N], atol=1e-11)
    np.testing.assert_allclose(st.centre_to_all_nodes_plain(N, H) @ fc, dfn, atol=1e-10)
    x, y = st.extrapolate_to_faces(N, H)
    np.testing.assert_allclose(x @ fc + y @ df_face, f_face, atol=1e-12)


def test_mirrored_eq200_keeps_the_derivative_sign():
    """docs/wafda.md: at the far face the value weights flip sign, the -1/22 does not."""
    d, e = st.centre_to_interior_node(N, H)
    assert e.toarray()[-1, 1] == pytest.approx(-1 / 22)
    assert e.toarray()[0, 0] == pytest.approx(-1 / 22)
    np.testing.assert_allclose(d.toarray()[-1, -4:][::-1], [-float(w) / H for w in st.EQ200[1]])


def _observed_order(errors, hs):
    return np.polyfit(np.log(hs), np.log(errors), 1)[0]


def test_fourth_order_convergence_including_boundary_rows():
    k = 2.3
    cells = np.array([10, 20, 40, 80])
    errs = {name: [] for name in ("nc", "cn0", "ci", "plain", "extrap")}
    hs = []
    for n in cells:
        h = 1.0 / n
        hs.append(h)
        xn, xc = np.arange(n + 1) * h, (np.arange(n) + 0.5) * h
        errs["nc"].append(np.abs(st.node_to_centre(n, h) @ np.cos(k * xn) + k * np.sin(k * xc)).max())
        g = lambda x: np.sin(np.pi * x) * np.cos(k * x)  # noqa: E731  zero on both faces
        dg = lambda x: np.pi * np.cos(np.pi * x) * np.cos(k * x) - k * np.sin(np.pi * x) * np.sin(k * x)  # noqa
        errs["cn0"].append(np.abs(st.centre_to_node_zero_faces(n, h) @ g(xc) - dg(xn)).max())
        d, e = st.centre_to_interior_node(n, h)
        face_d = -k * np.sin(k * np.array([0.0, 1.0]))
        errs["ci"].append(np.abs(d @ np.cos(k * xc) + e @ face_d + k * np.sin(k * xn[1:n])).max())
        errs["plain"].append(np.abs(st.centre_to_all_nodes_plain(n, h) @ np.cos(k * xc) + k * np.sin(k * xn)).max())
        x, y = st.extrapolate_to_faces(n, h)
        errs["extrap"].append(np.abs(x @ np.cos(k * xc) + y @ face_d - np.cos(k * np.array([0.0, 1.0]))).max())
    for name, e in errs.items():
        order = _observed_order(np.array(e), np.array(hs))
        # derivatives converge at 4th order; the Eq. 214 extrapolation (a value, not a
        # derivative) at 5th
        assert order > (4.7 if name == "extrap" else 3.8), (name, order, e)


def test_too_few_cells_rejected():
    with pytest.raises(ValueError, match="at least 5 cells"):
        st.node_to_centre(4, 0.1)
