"""Mirror symmetry of a modal model about a plane normal to one axis.

Why
---
The ground of the chain is symmetric about its mid-plane y = L_y / 2 until the track
is added (thesis Sec. 5.4: both y faces fixed, dampers on whole faces, layers of
uniform material). Every layer mode is then even or odd under the mirror (the layer
eigen-analysis solves the mirror classes separately), and a constraint or damper set
that the mirror maps onto itself couples no even mode to an odd one. The coupled,
fixed and damped problems then split into two independent problems of about half
the size (:func:`railvib.modal.join` and :func:`railvib.modal.add_dampers`, argument
``classes``). This module finds the DOF map of the mirror, the parity of each mode
and whether a row set is invariant.

The mirror ``P`` maps the displacement field ``u`` to ``(P u)_i = s_i u_{p(i)}``, where
``p(i)`` is the DOF at the mirrored point with the same component and ``s_i = -1`` for
the component normal to the plane, ``+1`` otherwise.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

#: Parity residual (relative) above which a mode counts as neither even nor odd.
PARITY_RTOL = 1e-6


def dof_mirror(coords: np.ndarray, component: np.ndarray, axis: int, plane_m: float,
               tol_m: float = 1e-6) -> tuple[np.ndarray, np.ndarray] | None:
    """DOF map of the mirror about the plane ``x_axis = plane_m``.

    Parameters
    ----------
    coords : ndarray (ndof, 3), m
    component : ndarray (ndof,) of 0, 1, 2
    axis : int
        Normal of the mirror plane (0 x, 1 y, 2 z).
    plane_m : float
        Position of the plane along ``axis``, m.
    tol_m : float
        Distance in m within which two points coincide.

    Returns
    -------
    (perm, sign) or None
        ``perm`` (ndof,) int: the DOF at the mirrored point, same component (where a
        point carries several DOFs of a component, as the shared interface points of
        stacked blocks do, the j-th in DOF order maps to the j-th);
        ``sign`` (ndof,): -1 for the component along ``axis``, +1 otherwise.
        ``None`` when some DOF has no mirror partner (the DOF set is not symmetric).
    """
    if axis not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2; got {axis!r}")
    coords = np.asarray(coords, dtype=float)
    comp = np.asarray(component).astype(np.int64)
    mirrored = coords.copy()
    mirrored[:, axis] = 2.0 * plane_m - mirrored[:, axis]

    def key(c):
        return [tuple(r) for r in np.column_stack([np.round(c / tol_m).astype(np.int64), comp])]

    # a point may carry several DOFs of one component (stacked blocks share their
    # interface points): the j-th occurrence maps to the j-th occurrence of the mirror
    index: dict = {}
    rank = np.empty(comp.size, dtype=np.int64)
    for i, k in enumerate(key(coords)):
        rank[i] = len(index.setdefault(k, []))
        index[k].append(i)
    perm = np.full(comp.size, -1, dtype=np.int64)
    for i, k in enumerate(key(mirrored)):
        hits = index.get(k, ())
        if len(hits) > rank[i]:
            perm[i] = hits[rank[i]]
    if perm.size and (perm.min() < 0 or np.any(perm[perm] != np.arange(perm.size))):
        return None
    return perm, np.where(comp == axis, -1.0, 1.0)


def mode_parity(shapes: np.ndarray, perm: np.ndarray, sign: np.ndarray, chunk: int = 1024
                ) -> tuple[np.ndarray, float]:
    """Parity (+1 even, -1 odd) of each column of ``shapes`` under the mirror.

    Parameters
    ----------
    shapes : ndarray (ndof, n), real or complex
    perm, sign : from :func:`dof_mirror`
    chunk : int
        Columns handled at a time (bounds the temporary memory).

    Returns
    -------
    parity : ndarray (n,) of int8
    residual : float
        ``max_j ||P phi_j - parity_j phi_j|| / ||phi_j||``: round-off for a symmetric
        model whose modes were computed per mirror class.
    """
    n = shapes.shape[1]
    parity = np.zeros(n, dtype=np.int8)
    residual = 0.0
    for lo in range(0, n, chunk):          # columns in chunks: a thesis layer's shapes are GBs
        block = shapes[:, lo:lo + chunk]
        mirrored = sign[:, None] * block[perm]
        proj = np.einsum("ij,ij->j", np.conj(block), mirrored).real
        par = np.where(proj >= 0.0, 1, -1).astype(np.int8)
        norm = np.maximum(np.linalg.norm(block, axis=0), np.finfo(float).tiny)
        residual = max(residual, float((np.linalg.norm(mirrored - par * block, axis=0) / norm).max()))
        parity[lo:lo + chunk] = par
    return parity, residual


class RowMirror(NamedTuple):
    """How the mirror maps the rows of a constraint matrix (:func:`row_mirror`).

    Row ``i`` mirrored equals ``sign[i]`` times row ``partner[i]``; ``first[i]`` is the
    first row equal to row ``i`` up to sign (``i`` itself unless it repeats an earlier
    row), and ``partner[i]`` is always such a first row.
    """

    partner: np.ndarray
    sign: np.ndarray
    first: np.ndarray


def row_mirror(C, perm: np.ndarray, sign: np.ndarray, weights: np.ndarray | None = None,
               rtol: float = 1e-12) -> RowMirror | None:
    """The row of ``C`` that the mirror maps each row onto, or None if some row has none.

    Row ``i`` mirrored has the entries ``c_i[d] sign[d]`` at the columns ``perm[d]``.
    With row ``weights`` (e.g. damper coefficients) the weighted rows are compared.

    Parameters
    ----------
    C : (n_rows, ndof) sparse or dense
    perm, sign : from :func:`dof_mirror`
    weights : ndarray (n_rows,), optional
    rtol : float
        Relative tolerance on the entries (rows are compared after rounding).

    Returns
    -------
    RowMirror or None
    """
    C = sp.csr_matrix(C)
    n_rows = C.shape[0]
    if weights is not None:
        C = sp.csr_matrix(sp.diags(np.asarray(weights, dtype=float)) @ C)
    C.eliminate_zeros()
    C.sort_indices()
    q = rtol * ((float(abs(C).max()) if C.nnz else 0.0) or 1.0)

    def canonical(cols, vals):
        """The row as a hashable key up to sign, and the sign taken out."""
        order = np.argsort(cols, kind="stable")
        cols, vals = cols[order], vals[order]
        s = -1.0 if vals.size and vals[0] < 0 else 1.0
        return tuple(cols.tolist()) + tuple(np.round(s * vals / q).astype(np.int64).tolist()), s

    index: dict = {}
    first = np.empty(n_rows, dtype=np.intp)
    row_s = np.empty(n_rows)
    mirrored = []
    for i in range(n_rows):
        cols = C.indices[C.indptr[i]:C.indptr[i + 1]]
        vals = C.data[C.indptr[i]:C.indptr[i + 1]]
        key, row_s[i] = canonical(cols, vals)
        first[i] = index.setdefault(key, i)
        mirrored.append(canonical(perm[cols], vals * sign[cols]))
    partner = np.empty(n_rows, dtype=np.intp)
    out_sign = np.empty(n_rows)
    for i, (key, s) in enumerate(mirrored):
        j = index.get(key)
        if j is None:
            return None
        partner[i], out_sign[i] = j, s * row_s[j]
    return RowMirror(partner, out_sign, first)


def rows_invariant(C, perm: np.ndarray, sign: np.ndarray, weights: np.ndarray | None = None,
                   rtol: float = 1e-12) -> bool:
    """Whether the mirror maps the set of rows of ``C`` onto itself (each row up to sign).

    Then ``C u = 0`` holds for ``u`` if and only if it holds for ``P u``, so the even
    and odd parts of a constrained field are constrained separately; with row
    ``weights`` (e.g. damper coefficients) the weighted rows are compared, so that
    ``C^T diag(w) C`` commutes with ``P``. Arguments as in :func:`row_mirror`.
    """
    return row_mirror(C, perm, sign, weights, rtol) is not None


def class_rows(rows: RowMirror, parity: int) -> np.ndarray:
    """The rows of a mirror-invariant ``C`` (:func:`row_mirror`) that constrain the
    modes of one parity as all its rows do.

    On a field of parity ``p`` (``P u = p u``) row ``i`` mirrored gives
    ``c_partner u = p sign c_i u``: a row and its mirror image impose the same
    condition, and a row that is its own mirror image with ``p sign = -1`` vanishes
    identically. One row of each mirror pair is kept (the one that comes first),
    rows that repeat an earlier one are dropped, and so are the vanishing rows. At the
    thesis fixing this halves the rows whose singular value decomposition each class
    needs (3,140 to 1,570 rows of 23,273 columns, random: 82.7 s against 24.9 s for one
    decomposition, ``constraint.row_basis``, on a 2-core AMD EPYC 2.0 GHz machine).

    Returns
    -------
    ndarray of int, ascending
    """
    if parity not in (1, -1):
        raise ValueError(f"parity must be +1 or -1; got {parity!r}")
    idx = np.arange(rows.partner.size)
    own = rows.first == idx
    pair_first = own & (rows.partner > idx)
    self_kept = own & (rows.partner == idx) & (parity * rows.sign > 0)
    return np.flatnonzero(pair_first | self_kept)


def check_parities(labels: np.ndarray) -> np.ndarray:
    """``labels`` if all are mirror parities +1 / -1 (what ``mirror=`` needs), else ValueError."""
    if not set(np.unique(labels).tolist()) <= {-1, 1}:
        raise ValueError(f"mirror: classes must be mirror parities +1 / -1; got labels "
                         f"{np.unique(labels)[:6].tolist()}")
    return labels


def mirror_fill(rows: np.ndarray, mirror, ndof: int, name: str = "mirror"):
    """``(formed, other, source, sign)`` for the sorted kept DOFs ``rows`` of a set of
    ``ndof`` DOFs under the DOF mirror ``(perm, sign)``: positions in ``rows`` of the
    DOFs ``d <= perm[d]`` (formed) and of the others, their mirror images' positions,
    and ``sign[d]`` of the others (times the class parity it gives their factor)."""
    perm, sign = (np.asarray(a) for a in mirror)
    if perm.shape != (ndof,) or sign.shape != (ndof,) or not np.array_equal(np.sort(perm), np.arange(ndof)):
        raise ValueError(f"{name} must be (perm, sign), a permutation of the {ndof} DOFs and their signs")
    pr = perm[rows]
    src = np.searchsorted(rows, pr)
    if np.any(src >= rows.size) or np.any(rows[np.minimum(src, max(rows.size - 1, 0))] != pr):
        raise ValueError(f"{name}: the kept DOFs are not mapped onto themselves")
    rep = rows <= pr
    other = np.flatnonzero(~rep)
    return np.flatnonzero(rep), other, src[other], sign[rows[other]].astype(float)

