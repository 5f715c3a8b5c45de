"""One-dimensional 4th-order staggered-grid difference operators (thesis Sec. 4.3-4.4).

A direction with ``n`` cells of width ``h`` carries two staggered point sets:

* *nodes* at ``i h``, ``i = 0 .. n`` (the two faces included), and
* *centres* at ``(j + 1/2) h``, ``j = 0 .. n-1``.

The interior stencil is the standard 4th-order staggered one (Eqs. 189-194, with the
typos of Eqs. 190, 192 and 194 corrected as in docs/wafda.md)::

    f'(x) = [ 9/8 (f(x + h/2) - f(x - h/2)) - 1/24 (f(x + 3h/2) - f(x - 3h/2)) ] / h

Near a free face the adjusted (one-sided) approximations of Kristek, Moczo & Archuleta
(2002), W-AFDA, are used (Eqs. 199-202). Every weight set is re-derived here from the
Taylor moment conditions in exact rational arithmetic (:func:`fd_weights`) and checked
against the printed values in the tests. A stencil mirrored for the far face changes
the sign of its value weights; the weight of the derivative term of Eq. 200 stays
``-1/22`` (docs/wafda.md).

All operators are returned as ``scipy.sparse.csr_matrix`` in units of 1/m.
"""

from __future__ import annotations

from fractions import Fraction
from functools import reduce

import numpy as np
import scipy.sparse as sp

MIN_CELLS = 5
"""Fewest cells per direction: the one-sided closures reach 4.5 cells into the block."""

# Offsets (in units of h) from the evaluation point and the printed weights.
INTERIOR = ((-1.5, -0.5, 0.5, 1.5), (Fraction(1, 24), Fraction(-9, 8), Fraction(9, 8), Fraction(-1, 24)))
EQ199 = ((-0.5, 0.5, 1.5, 2.5, 3.5),
         (Fraction(-11, 12), Fraction(17, 24), Fraction(3, 8), Fraction(-5, 24), Fraction(1, 24)))
EQ200 = ((-0.5, 0.5, 1.5, 2.5),
         (Fraction(-577, 528), Fraction(201, 176), Fraction(-9, 176), Fraction(1, 528)))
EQ200_DERIV = Fraction(-1, 22)   # weight of h f'(z0 - h) in Eq. 200
EQ201 = ((0.0, 0.5, 1.5, 2.5, 3.5),
         (Fraction(-352, 105), Fraction(35, 8), Fraction(-35, 24), Fraction(21, 40), Fraction(-5, 56)))
EQ202 = ((-1.0, -0.5, 0.5, 1.5, 2.5),
         (Fraction(16, 105), Fraction(-31, 24), Fraction(29, 24), Fraction(-3, 40), Fraction(1, 168)))


def fd_weights(offsets, deriv_offsets=()):
    """Exact weights of a one-sided or central difference formula.

    Finds ``w`` (values) and ``d`` (derivative values, times h) such that
    ``h f'(0) = sum_k w_k f(p_k h) + sum_m d_m h f'(q_m h)`` holds for all
    polynomials of the highest degree the number of unknowns allows.

    Parameters
    ----------
    offsets : sequence of float
        Offsets ``p_k`` of the function values, in units of h (multiples of 1/2).
    deriv_offsets : sequence of float
        Offsets ``q_m`` of extra first-derivative values (as in Eq. 200).

    Returns
    -------
    w, d : tuple of Fraction
    """
    pts = [Fraction(p).limit_denominator(8) for p in offsets]
    dpts = [Fraction(q).limit_denominator(8) for q in deriv_offsets]
    n = len(pts) + len(dpts)
    # Row m: the moment of x^m; a value at p contributes p^m, a derivative at q m q^(m-1).
    rows = []
    rhs = []
    for m in range(n):
        row = [p ** m for p in pts] + [(m * q ** (m - 1) if m else Fraction(0)) for q in dpts]
        rows.append(row)
        rhs.append(Fraction(int(m == 1)))
    sol = _solve_exact(rows, rhs)
    return tuple(sol[: len(pts)]), tuple(sol[len(pts):])


def _solve_exact(a, b):
    """Gauss-Jordan elimination over the rationals."""
    n = len(b)
    m = [list(row) + [rhs] for row, rhs in zip(a, b)]
    for col in range(n):
        piv = next(r for r in range(col, n) if m[r][col] != 0)
        m[col], m[piv] = m[piv], m[col]
        inv = 1 / m[col][col]
        m[col] = [x * inv for x in m[col]]
        for r in range(n):
            if r != col and m[r][col] != 0:
                fac = m[r][col]
                m[r] = [x - fac * y for x, y in zip(m[r], m[col])]
    return [m[r][n] for r in range(n)]


def leading_error(offsets, weights, deriv_offsets=(), deriv_weights=()):
    """Coefficient c of the leading error term ``c h^q f^(q+1)`` and the order q.

    Evaluates the residual of the formula on monomials until one is not reproduced.
    """
    for deg in range(2, 12):
        exact = Fraction(deg == 1)
        got = sum(Fraction(w) * Fraction(p).limit_denominator(8) ** deg for p, w in zip(offsets, weights))
        got += sum(Fraction(d) * deg * Fraction(q).limit_denominator(8) ** (deg - 1)
                   for q, d in zip(deriv_offsets, deriv_weights))
        if got != exact:
            fact = reduce(lambda a, b: a * b, range(1, deg + 1), 1)
            return (got - exact) / fact, deg - 1
    raise ValueError("formula exact to degree 11")


def _check_cells(n: int) -> None:
    if n < MIN_CELLS:
        raise ValueError(f"a direction needs at least {MIN_CELLS} cells for the W-AFDA closures; got {n}")


def _assemble(rows, shape, h):
    """rows: list of (row_index, [(col, weight), ...]) -> csr / h."""
    r, c, v = [], [], []
    for i, entries in rows:
        for j, w in entries:
            r.append(i)
            c.append(j)
            v.append(float(w))
    return sp.csr_matrix((np.array(v) / h, (r, c)), shape=shape)


def node_to_centre(n: int, h: float) -> sp.csr_matrix:
    """Derivative at the n centres from the n+1 node values, shape (n, n+1).

    Eq. 199 at the first and last centre (mirrored), the interior stencil elsewhere.
    Applied to displacements normal to a face (dw/dz in Hooke's law) and, with the
    face columns dropped (:func:`node_to_centre_zero_faces`), to shear stresses that
    vanish on the free faces (d(sigma_xz)/dz in the equation of motion of u).
    """
    _check_cells(n)
    rows = [(0, list(zip(range(5), EQ199[1])))]
    rows += [(j, list(zip(range(j - 1, j + 3), INTERIOR[1]))) for j in range(1, n - 1)]
    rows += [(n - 1, [(n - k, -w) for k, w in enumerate(EQ199[1])])]
    return _assemble(rows, (n, n + 1), h)


def node_to_centre_zero_faces(n: int, h: float) -> sp.csr_matrix:
    """As :func:`node_to_centre` for a field that is zero on both faces: shape (n, n-1),
    acting on the n-1 interior nodes only."""
    return node_to_centre(n, h)[:, 1:n].tocsr()


def centre_to_node_zero_faces(n: int, h: float) -> sp.csr_matrix:
    """Derivative at all n+1 nodes of a centre field that vanishes on the faces, shape (n+1, n).

    Eq. 201 at the face node (with sigma_nn(0) = 0), Eq. 202 at the next node, the
    interior stencil from the third node inward; mirrored at the far face. Used for
    d(sigma_nn)/dn in the equation of motion of the normal displacement.
    """
    _check_cells(n)
    w201 = EQ201[1][1:]          # the f(z0) = 0 term dropped
    w202 = EQ202[1][1:]          # the f(z0 - h) = 0 term dropped
    rows = [(0, list(zip(range(4), w201))), (1, list(zip(range(4), w202)))]
    rows += [(i, list(zip(range(i - 2, i + 2), INTERIOR[1]))) for i in range(2, n - 1)]
    rows += [(n - 1, [(n - 1 - k, -w) for k, w in enumerate(w202)]),
             (n, [(n - 1 - k, -w) for k, w in enumerate(w201)])]
    return _assemble(rows, (n + 1, n), h)


def centre_to_interior_node(n: int, h: float, with_face_derivative: bool = True):
    """Derivative at the n-1 interior nodes from the n centre values.

    Parameters
    ----------
    with_face_derivative : bool
        True: Eq. 200 at the first and last interior node, which uses the derivative
        at the face, supplied by the free-surface condition (Eqs. 197-198). Returns
        ``(D, E)`` with D of shape (n-1, n) and E of shape (n-1, 2) such that the
        derivative is ``D f + E [f'(0), f'(L)]`` (E is dimensionless).
        False: a plain 5-point one-sided 4th-order formula (the points of Eq. 199)
        there instead, for edges where no face derivative is available; returns D.
    """
    _check_cells(n)
    rows = [(i, list(zip(range(i - 2, i + 2), INTERIOR[1]))) for i in range(2, n - 1)]
    if with_face_derivative:
        rows = [(0, list(zip(range(4), EQ200[1])))] + [(i - 1, e) for i, e in rows]
        rows += [(n - 2, [(n - 1 - k, -w) for k, w in enumerate(EQ200[1])])]
        d = _assemble(rows, (n - 1, n), h)
        e = np.zeros((n - 1, 2))
        e[0, 0] = float(EQ200_DERIV)
        e[n - 2, 1] = float(EQ200_DERIV)
        return d, sp.csr_matrix(e)
    rows = [(0, list(zip(range(5), EQ199[1])))] + [(i - 1, e) for i, e in rows]
    rows += [(n - 2, [(n - 1 - k, -w) for k, w in enumerate(EQ199[1])])]
    return _assemble(rows, (n - 1, n), h)


def extrapolate_to_faces(n: int, h: float):
    """Values at the two faces of a centre field whose face derivative is known (Eq. 214).

    ``f(0) = 105/352 [ -h f'(0) + 35/8 f(h/2) - 35/24 f(3h/2) + 21/40 f(5h/2) - 5/56 f(7h/2) ]``
    and its mirror image at the far face. Returns ``(X, Y)``: X (2, n) acting on the
    centre values (dimensionless) and Y (2, 2) on ``[f'(0), f'(L)]`` (in m).
    """
    _check_cells(n)
    c = float(Fraction(105, 352))
    x = np.zeros((2, n))
    for k, w in enumerate(EQ201[1][1:]):
        x[0, k] = c * float(w)
        x[1, n - 1 - k] = c * float(w)
    y = np.array([[-c * h, 0.0], [0.0, c * h]])
    return sp.csr_matrix(x), y


def centre_to_all_nodes_plain(n: int, h: float) -> sp.csr_matrix:
    """Derivative at all n+1 nodes from centre values, 4th order, shape (n+1, n).

    One-sided 5-point formulas (offsets 1/2 ... 9/2) at the face nodes, the plain
    closure of :func:`centre_to_interior_node` next to them, interior elsewhere.
    Used only for tangential derivatives on a face (the free-surface relations of
    Eqs. 197-198 that feed Eq. 214), never inside the operator.
    """
    inner = centre_to_interior_node(n, h, with_face_derivative=False)
    w_face, _ = fd_weights((0.5, 1.5, 2.5, 3.5, 4.5))
    first = sp.csr_matrix((np.array([float(w) for w in w_face]) / h, (np.zeros(5, int), np.arange(5))), shape=(1, n))
    last = sp.csr_matrix((-np.array([float(w) for w in w_face]) / h, (np.zeros(5, int), n - 1 - np.arange(5))),
                         shape=(1, n))
    return sp.vstack([first, inner, last]).tocsr()


def interior_selector(n: int) -> sp.csr_matrix:
    """Rows 1 .. n-1 of the (n+1) identity: picks the interior nodes, shape (n-1, n+1)."""
    return sp.eye(n - 1, n + 1, k=1, format="csr")


def face_selector(n: int, scale: float = 1.0) -> sp.csr_matrix:
    """Places face values [g(0), g(L)] at the first and last interior node: shape (n-1, 2)."""
    e = np.zeros((n - 1, 2))
    e[0, 0] = scale
    e[n - 2, 1] = scale
    return sp.csr_matrix(e)
