"""Constraint and damper rows in modal coordinates, shared by every modal reduction.

A linear constraint ``C u = 0`` on the kept DOFs of a modal set becomes ``S q = 0``
with ``S = C Phi`` in modal coordinates. This module validates such row matrices, hashes
them for provenance, and gives the orthonormal bases the reductions work in: the null
space of ``S`` (:func:`null_space`, the admissible coordinates of :mod:`railvib.reduce`
and :mod:`railvib.damped`) and its row space (:func:`row_basis`, the bordered band
solver of :mod:`railvib.bandsolve`). The rank enforced is the number of singular values
``s_i > rank_rtol * s_max`` (default :data:`RANK_RTOL`). It also checks the
symmetry-class labels of a split reduction and merges the classes' health figures.
"""

from __future__ import annotations

import hashlib

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from railvib._checks import instance_of, positive

__all__ = ["RANK_RTOL", "selection_matrix", "as_constraint", "matmul", "fingerprint", "null_space", "row_basis",
           "sv_health", "pair_inputs", "check_classes", "merge_class_health"]

#: Relative singular-value tolerance for the rank of a constraint matrix: far above the
#: round-off of redundant constraints (~1e-16 * n), far below any constraint that still
#: carries information; the ratios found are reported in ``attrs["health"]``.
RANK_RTOL = 1e-9


def as_constraint(C, name: str, ndof: int):
    """Validate a constraint/selection matrix of shape (n_c, ndof); sparse (CSR) or dense float."""
    if sp.issparse(C):
        C = sp.csr_array(C, dtype=float)
    else:
        C = np.asarray(C, dtype=float)
        if C.ndim == 1 and C.size == ndof:
            C = C.reshape(1, -1)
        if C.ndim != 2:
            raise ValueError(f"{name} must be a 2-D matrix (n_c, {ndof}); got an array of shape {C.shape}")
    if C.shape[1] != ndof:
        raise ValueError(f"{name} has {C.shape[1]} columns but the modal set has ndof = {ndof}; "
                         f"{name}.shape = {C.shape}")
    data = C.data if sp.issparse(C) else C
    if not np.all(np.isfinite(data)):
        raise ValueError(f"{name} contains non-finite entries")
    return C


def matmul(C, X) -> np.ndarray:
    """``C @ X`` as a dense array (``C`` sparse or dense)."""
    return np.asarray(C @ X)


def fingerprint(*arrays) -> str:
    """A 16-hex-digit SHA-256 of the arrays' shapes and values (sparse: canonical CSR), for provenance."""
    h = hashlib.sha256()
    for a in arrays:
        if sp.issparse(a):   # hash the canonical CSR parts: no dense copy of a large constraint matrix
            c = sp.csr_array(a, dtype=float)
            c.sum_duplicates()
            c.sort_indices()
            h.update(str(c.shape).encode())
            for part in (c.data, c.indices.astype(np.int64), c.indptr.astype(np.int64)):
                h.update(np.ascontiguousarray(part).tobytes())
            continue
        a = np.ascontiguousarray(np.asarray(a))
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def selection_matrix(ndof: int, index) -> sp.csr_array:
    """Sparse matrix selecting DOFs ``index`` out of ``ndof``: ``(C u)_k = u[index[k]]``.

    Parameters
    ----------
    ndof : int
        Number of kept DOFs of the modal set the matrix acts on.
    index : array of int, shape (n_c,)

    Returns
    -------
    scipy.sparse.csr_array, shape (n_c, ndof)
    """
    index = np.asarray(index, dtype=np.int64).reshape(-1)
    if index.size and (index.min() < 0 or index.max() >= ndof):
        raise ValueError(f"index must lie in 0..{ndof - 1}; got min {index.min()}, max {index.max()}")
    n = index.size
    return sp.csr_array((np.ones(n), (np.arange(n), index)), shape=(n, ndof))


def _svd_rank(S: np.ndarray, rtol: float, rank: int | None):
    """Economy SVD of S (gesdd, gesvd as fallback) and its numerical rank (unless given)."""
    try:
        _, s, vh = sla.svd(S, full_matrices=False, lapack_driver="gesdd", check_finite=False)
    except np.linalg.LinAlgError:  # pragma: no cover - gesdd convergence failure
        _, s, vh = sla.svd(S, full_matrices=False, lapack_driver="gesvd", check_finite=False)
    if rank is None:
        rank = int(np.count_nonzero(s > rtol * s[0])) if s[0] > 0 else 0
    return s, vh, rank


def null_space(S: np.ndarray, rtol: float, rank: int | None = None):
    """Orthonormal basis T (n, n - rank) of the numerical null space of S (n_c, n).

    ``rank`` is the number of singular values > ``rtol * s_max`` unless given.
    Returns ``T, rank, s`` (s the singular values, descending).
    """
    n = S.shape[1]
    if S.shape[0] == 0 or n == 0:
        return np.eye(n), 0, np.zeros(0)
    s, vh, rank = _svd_rank(S, rtol, rank)
    if rank == 0:
        return np.eye(n), 0, s
    if vh.shape[0] == n:
        return np.ascontiguousarray(vh[rank:].T), rank, s
    q, _ = sla.qr(vh[:rank].T, mode="full", check_finite=False)
    return np.ascontiguousarray(q[:, rank:]), rank, s


def sv_health(s: np.ndarray, rank: int, prefix: str = "") -> dict:
    """The smallest enforced and largest dropped singular values, relative to the largest."""
    if s.size == 0 or s[0] == 0:
        return {f"{prefix}sv_ratio_min_enforced": None, f"{prefix}sv_ratio_max_dropped": None}
    return {f"{prefix}sv_ratio_min_enforced": float(s[rank - 1] / s[0]) if rank else None,
            f"{prefix}sv_ratio_max_dropped": float(s[rank] / s[0]) if rank < s.size else 0.0}


def row_basis(S: np.ndarray, rtol: float, rank: int | None = None):
    """Orthonormal rows (rank, n) spanning the row space of S, the rank and the singular values."""
    n = S.shape[1]
    if S.shape[0] == 0 or n == 0:
        return np.zeros((0, n)), 0, np.zeros(0)
    s, vh, rank = _svd_rank(S, rtol, rank)
    return np.ascontiguousarray(vh[:rank]), rank, s


def pair_inputs(a, b, Ca, Cb, f_max, rank_rtol, names, cls):
    """Validate the inputs of a two-set coupling; returns f_max, rank_rtol, Ca, Cb."""
    instance_of(a, cls, "a")
    instance_of(b, cls, "b")
    f_max = positive(f_max, "f_max", "Hz")
    rank_rtol = positive(rank_rtol, "rank_rtol", "(relative)")
    Ca = as_constraint(Ca, "Ca", a.ndof)
    Cb = as_constraint(Cb, "Cb", b.ndof)
    if Ca.shape[0] != Cb.shape[0]:
        raise ValueError(f"Ca and Cb must have the same number of rows (constraints); "
                         f"got Ca.shape = {Ca.shape}, Cb.shape = {Cb.shape}")
    if (len(names) != 2 or not all(isinstance(x, str) and x and "/" not in x for x in names)
            or names[0] == names[1]):
        raise ValueError(f"names must be two distinct non-empty strings without '/'; got {names!r}")
    return f_max, rank_rtol, Ca, Cb



#: Health figures that add up over independent symmetry classes (the rest: the maximum
#: over the classes for numbers, per class only for anything else).
CLASS_SUM_KEYS = ("modes_in", "constraint_rank", "left_constraint_rank", "modes_kept",
                   "n_rigid", "n_complex_dropped", "n_complex_realified", "band_solver_slices",
                   "band_solver_overlap_checked", "band_solver_overlap_mismatch", "band_solver_seconds",
                   "band_solver_rounds",
                   "entries_passed_through", "state_size", "n_real_eigenvalues", "n_jordan",
                   "n_jordan_touched")


def check_classes(classes, n: int, name: str) -> np.ndarray:
    """``classes`` as one integer symmetry-class label per input mode (n); ValueError naming ``name``."""
    labels = np.asarray(classes).reshape(-1)
    if labels.size != n or not np.issubdtype(labels.dtype, np.integer):
        raise ValueError(f"{name} must hold one integer symmetry-class label per input mode ({n}); got "
                         f"{labels.size} labels of dtype {labels.dtype}")
    return labels


def merge_class_health(per_class: dict) -> dict:
    """One health dict from the health of independent classes: counts summed,
    errors and other numbers maximised, a summary per class under ``symmetry_classes``."""
    keys = set.intersection(*(set(h) for h in per_class.values())) if per_class else set()
    out = {}
    for key in sorted(keys):
        vals = [h[key] for h in per_class.values()]
        if key in CLASS_SUM_KEYS and all(isinstance(v, (int, float)) for v in vals):
            out[key] = sum(vals)
        elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            out[key] = max(vals)
        elif all(v == vals[0] for v in vals):
            out[key] = vals[0]
    out["symmetry_classes"] = {str(k): {"modes_in": int(h.get("modes_in", 0)),
                                        "modes_kept": int(h.get("modes_kept", 0)),
                                        "constraint_rows": h.get("n_constraints"),
                                        "constraint_rank": h.get("constraint_rank")}
                               for k, h in per_class.items()}
    return out
