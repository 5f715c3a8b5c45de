"""All eigenpairs of a symmetric definite pencil (K, M) below a bound.

``K x = lam M x`` with K, M sparse symmetric, M positive definite, K positive
definite (the track is clamped at both ends: no rigid-body modes).

* small problems (``n <= dense_limit``): LAPACK ``eigh`` with ``subset_by_value``;
* larger ones: spectrum slicing by shift-invert Lanczos (ARPACK ``eigsh``).
  The number of eigenvalues below a shift ``s`` is counted exactly by
  Sylvester's law of inertia from an LDL^T factorisation of ``K - s M``:
  PARDISO's symmetric-indefinite (Bunch-Kaufman) factorisation reports it
  (trusted when no pivot was perturbed); SuperLU in symmetric mode without row
  pivoting has D on the diagonal of U (trusted when it really did not pivot).
  The band
  [shift, lam_max) is cut at such counted shifts into slices of about
  ``slice_modes`` eigenvalues; each slice is solved by ``eigsh`` around its
  midpoint, which returns the k eigenvalues nearest to it, hence all of the
  slice when k >= its count, and the count is checked against the inertia.

Health figures: the number of modes, whether the count was certified, the
largest M-orthonormality error ``max |Q^T M Q - I|`` (within slices and
between neighbouring slices), and the largest relative residual
``|K q - lam M q| / |K q|``.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import reverse_cuthill_mckee

from railvib import progress

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class BandResult:
    """Eigenvalues (rad^2/s^2, ascending), projected vectors and health figures."""

    eigenvalues: np.ndarray
    vectors: np.ndarray
    health: dict = field(default_factory=dict)


#: PARDISO settings (1-based iparm): METIS ordering, Bunch-Kaufman pivoting with
#: 1e-8 perturbation, no scaling/matching, and NO iterative refinement (it
#: tripled the solve time for residuals already ~1e-12 on track matrices).
_PARDISO_IPARM = {1: 1, 2: 2, 8: 0, 10: 8, 11: 0, 13: 0, 18: -1, 21: 1, 24: 0, 25: 0}

#: "auto" uses PARDISO (nested-dissection ordering) above this size: on the
#: 0.1 m track it factors in 2 s with 19 M nonzeros where SuperLU needs 30-90 s
#: and 60-90 M; below it SuperLU with a banded ordering is quicker (PARDISO's
#: per-call overhead dominates).
AUTO_PARDISO_MIN_N = 20_000

#: Fill-reducing orderings of the SuperLU backend (see :class:`Factor`).
ORDERINGS = ("rcm", "mmd")


class Factor:
    """Factorisation of a sparse symmetric matrix: ``solve`` and the inertia.

    Parameters
    ----------
    a : sparse (n, n), symmetric
    backend : "pardiso", "superlu" or "auto"
    inertia : bool
        For "superlu": factor as LDL^T WITHOUT pivoting (symmetric mode) so that
        the signs of D give the inertia; otherwise a partial-pivoting LU (more
        accurate solves). PARDISO (symmetric indefinite, Bunch-Kaufman) always
        reports the inertia.
    ordering : "rcm" or "mmd"
        For "superlu": the fill-reducing ordering. "rcm" (reverse Cuthill-McKee, a
        banded ordering) suits a long, thin track; "mmd" (SuperLU's multiple
        minimum degree on A + A^T) a wide body such as the embankment of Table
        7-12, whose cross-section a band cannot avoid: on the soft embankment
        track at 0.4 m (68,852 DOFs) L + U held 2.16e8 entries with "rcm" and
        1.11e8 with "mmd", and a solve took 2.5 s against 0.57 s. Both factor
        symmetrically (``perm_r == perm_c`` when no pivot was taken), so either
        certifies the inertia.
    spd : bool
        ``a`` is positive definite: no pivoting is needed, so the solve-only
        factorisation (``inertia=False``) factors like the inertia one.

    Attributes
    ----------
    n_negative : int or None
        Number of negative eigenvalues of ``a`` (Sylvester's law of inertia), or
        None when the factorisation cannot certify it (pivoting happened, or
        PARDISO perturbed a pivot).
    """

    def __init__(self, a: sp.spmatrix, backend: str = "auto", inertia: bool = True, *, pardiso=None,
                 ordering: str = "rcm", spd: bool = False):
        a = sp.csr_matrix(a)
        self.n = a.shape[0]
        self.backend = resolve_backend(backend, self.n)
        self.n_negative = None
        self.ordering = ordering if self.backend == "superlu" else "metis"
        if self.backend == "pardiso":
            self._a = sp.triu(a, format="csr")
            self._a.sort_indices()
            self._s = pardiso_solver() if pardiso is None else pardiso
            self._s.set_iparm(18, -1)
            self._s.factorize(self._a)
            self.fill = int(self._s.get_iparm(18))
            if int(self._s.get_iparm(14)) == 0:
                self.n_negative = int(self._s.get_iparm(23))
        else:
            if ordering not in ORDERINGS:
                raise ValueError(f"ordering = {ordering!r} is not one of {list(ORDERINGS)}")
            if ordering == "rcm":
                # a long, thin structure: a banded (reverse Cuthill-McKee) ordering is
                # near optimal here, far better than SuperLU's COLAMD (70 s vs 2 s)
                self._p = reverse_cuthill_mckee(a, symmetric_mode=True)
                ap, permc = a[self._p][:, self._p].tocsc(), "NATURAL"
            else:
                self._p = None
                ap, permc = a.tocsc(), "MMD_AT_PLUS_A"
            if inertia or spd:
                self._lu = spla.splu(ap, permc_spec=permc, diag_pivot_thresh=0.0,
                                     options=dict(SymmetricMode=True))
                d = self._lu.U.diagonal()
                if np.array_equal(self._lu.perm_r, self._lu.perm_c) and np.all(d != 0):
                    self.n_negative = int(np.count_nonzero(d < 0))
            elif ordering == "rcm":
                self._lu = spla.splu(ap, permc_spec=permc)
            else:
                # threshold pivoting that prefers the diagonal keeps the symmetric
                # ordering's fill (partial pivoting would undo it)
                self._lu = spla.splu(ap, permc_spec=permc, diag_pivot_thresh=0.1,
                                     options=dict(SymmetricMode=True))
            self.fill = int(self._lu.L.nnz + self._lu.U.nnz)

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``a^-1 b`` for a vector or block ``b``."""
        b = np.asarray(b, dtype=float)
        if self.backend == "pardiso":
            return self._s.solve(self._a, b)
        if self._p is None:
            return self._lu.solve(b)
        x = np.empty_like(b)
        x[self._p] = self._lu.solve(b[self._p])
        return x

    def free(self) -> None:
        """Release the factorisation."""
        if self.backend == "pardiso":
            self._s.free_memory(everything=True)
        self._lu = None


def pardiso_solver():
    """A PyPardisoSolver for real symmetric indefinite matrices (mtype -2).

    Creating one searches the Python prefix for MKL (about a second), so a
    solve sequence creates one and reuses it for every factorisation.
    """
    import pypardiso

    s = pypardiso.PyPardisoSolver(mtype=-2, size_limit_storage=np.inf)
    for i, v in _PARDISO_IPARM.items():
        s.set_iparm(i, v)
    return s


def resolve_backend(backend: str, n: int | None = None) -> str:
    """"pardiso" (Intel MKL via pypardiso), "superlu", or "auto".

    "auto" means PARDISO when pypardiso is installed and ``n`` (if given) is at
    least :data:`AUTO_PARDISO_MIN_N`, otherwise SuperLU.
    """
    if backend == "auto":
        if n is not None and n < AUTO_PARDISO_MIN_N:
            return "superlu"
        try:
            import pypardiso  # noqa: F401
        except ImportError:
            return "superlu"
        return "pardiso"
    if backend not in ("pardiso", "superlu"):
        raise ValueError(f"solver backend {backend!r} is not one of ['auto', 'pardiso', 'superlu']")
    return backend


def inertia_count(k: sp.spmatrix, m: sp.spmatrix, shift: float, *, backend: str = "auto",
                  retries: int = 3, pardiso=None, ordering: str = "rcm") -> int | None:
    """Number of eigenvalues of (K, M) strictly below ``shift``, or None if uncertain."""
    s = float(shift)
    for attempt in range(retries + 1):
        try:
            f = Factor(k - s * m, backend, pardiso=pardiso, ordering=ordering)
        except Exception:  # exactly singular (SuperLU RuntimeError, PyPardisoError): nudge the shift
            f = None
        if f is not None and f.n_negative is not None:
            n = f.n_negative
            f.free()
            return n
        s = float(shift) * (1 + 1e-7 * (attempt + 1)) + 1e-9 * (attempt + 1)
    return None


def _residual(k, m, lam, q) -> float:
    kq = k @ q
    r = kq - (m @ q) * lam[None, :]
    den = np.maximum(np.linalg.norm(kq, axis=0), 1e-300)
    return float((np.linalg.norm(r, axis=0) / den).max()) if q.shape[1] else 0.0


def _orth_error(m, q, p=None) -> float:
    if q.shape[1] == 0:
        return 0.0
    if p is None:
        return float(np.abs(q.T @ (m @ q) - np.eye(q.shape[1])).max())
    if p.shape[1] == 0:
        return 0.0
    return float(np.abs(p.T @ (m @ q)).max())


def rcm_envelope(a: sp.spmatrix) -> int:
    """Entries of the lower envelope (profile) of ``a`` in reverse Cuthill-McKee order.

    A banded factorisation in that order fills the envelope, so ``2 * envelope + n``
    estimates SuperLU's L + U with ``ordering="rcm"`` without factoring (measured
    0.1-0.4 % below it on tracks of 4.8k-47k DOFs, 3.28e7 on the default reference
    track); it costs one pass over the pattern.
    """
    a = sp.csr_matrix(a)
    p = reverse_cuthill_mckee(a, symmetric_mode=True)
    ap = a[p][:, p].tocsr()
    ap.sort_indices()
    rows = np.arange(ap.shape[0])
    first = np.minimum(ap.indices[ap.indptr[:-1]], rows)
    return int((rows - first).sum())


def choose_ordering(k: sp.spmatrix, m: sp.spmatrix, lam_max: float) -> tuple[str, int | None]:
    """SuperLU ordering for the track's factorisations, and the count below ``lam_max``.

    Factors ``K - lam_max M`` (needed anyway for the mode count) with "mmd" and
    keeps it when its L + U is smaller than the estimate ``2 * envelope + n`` of the
    banded "rcm" factor (:func:`rcm_envelope`), so that a costly banded factor is
    never computed only to be rejected (on the soft embankment track at 0.4 m one
    took 7.5 min and 5 GB). The slices share the pattern, so the choice holds for
    all of them; the inertia does not depend on the ordering.

    Returns
    -------
    ordering : "rcm" or "mmd"
    n_below : int or None
        Eigenvalues below ``lam_max`` (None if it could not be certified).
    """
    t = time.perf_counter()
    a = (k - lam_max * m).tocsr()
    rcm_fill = 2 * rcm_envelope(a) + a.shape[0]
    try:
        f = Factor(a, "superlu", ordering="mmd")
        mmd_fill, count = f.fill, f.n_negative
        f.free()
    except RuntimeError:                        # exactly singular at lam_max
        mmd_fill, count = math.inf, None
    best = "mmd" if mmd_fill < rcm_fill else "rcm"
    log.info("band modes: L + U %.3g entries with ordering mmd, about %.3g with rcm: %s (%.1f s)",
             mmd_fill, rcm_fill, best, time.perf_counter() - t)
    if count is None:
        count = inertia_count(k, m, lam_max, backend="superlu", ordering=best)
    return best, count


def band_modes(k: sp.spmatrix, m: sp.spmatrix, lam_max: float, *, lam_shift: float,
               project=None, dense_limit: int = 500, slice_modes: int = 150,
               max_retries: int = 3, backend: str = "auto", ordering: str = "auto") -> BandResult:
    """All eigenpairs with ``lam_shift < lam < lam_max``.

    Parameters
    ----------
    k, m : sparse (n, n)
        Stiffness (N/m) and mass (kg), symmetric; M positive definite.
    lam_max : float
        Upper bound (rad^2/s^2), e.g. ``(2 pi f_max)^2``.
    lam_shift : float
        Lower bound, slightly negative; K - lam_shift M must be positive definite.
    project : callable, optional
        Applied to each block of M-orthonormal eigenvectors (n, j) -> (p, j), so
        that full vectors of all modes never need to be held at once.
    dense_limit : int
        Use dense ``eigh`` up to this size.
    slice_modes : int
        Target number of eigenvalues per slice.
    backend : str
        Sparse factorisation: "pardiso", "superlu" or "auto" (PARDISO when
        pypardiso is installed and n >= AUTO_PARDISO_MIN_N, else SuperLU).
    ordering : str
        SuperLU's fill-reducing ordering (:class:`Factor`): "rcm", "mmd", or
        "auto" (:func:`choose_ordering`: "mmd" when its factor of ``K - lam_max M``
        is smaller than the banded bound of "rcm").

    Returns
    -------
    BandResult

    Progress (problem size, the inertia counts, each slice with its modes, solves
    and time) is logged at INFO level to the ``railvib.track.spectrum`` logger.
    """
    project = project or (lambda q: q)
    n = k.shape[0]
    t0 = time.perf_counter()
    health = {"n": int(n), "lam_max": float(lam_max), "lam_shift": float(lam_shift)}
    if n <= dense_limit:
        kd, md = k.toarray(), m.toarray()
        lam, q = sla.eigh(kd, md, subset_by_value=(lam_shift, lam_max))
        health.update(method="dense", certified=True, n_modes=int(lam.size), n_slices=1,
                      orth_error=_orth_error(m, q), residual=_residual(k, m, lam, q),
                      seconds=time.perf_counter() - t0)
        return BandResult(lam, project(q), health)

    backend = resolve_backend(backend, n)
    pds = pardiso_solver() if backend == "pardiso" else None
    if backend == "pardiso":
        ordering = "metis"                     # PARDISO's own (nested dissection)
        n_total = inertia_count(k, m, lam_max, backend=backend, pardiso=pds)
    elif ordering == "auto":
        ordering, n_total = choose_ordering(k, m, lam_max)
    else:
        n_total = inertia_count(k, m, lam_max, backend=backend, ordering=ordering)
    log.info("band modes: %d DOFs, %d nonzeros, backend %s%s; %s modes below %.2f Hz (%.1f s)",
             n, k.nnz, backend, f", ordering {ordering}" if backend == "superlu" else "",
             "uncounted" if n_total is None else n_total, math.sqrt(lam_max) / (2 * math.pi),
             time.perf_counter() - t0)
    n0 = inertia_count(k, m, lam_shift, backend=backend, pardiso=pds, ordering=ordering)
    if n0 not in (0, None):
        raise ValueError(f"K - ({lam_shift:g}) M is not positive definite ({n0} negative pivots): "
                         "the structure has a mechanism or the shift is too high")
    certified = n_total is not None
    if not certified:
        log.warning("inertia count at lam_max unavailable; slicing is not certified")
    # slice boundaries: a 3-D spectrum grows like lam^(3/2): equal counts at lam_max (i/ns)^(2/3)
    bounds = [lam_shift]
    counts = [0]
    if certified:
        ns = max(1, math.ceil(n_total / slice_modes))
        trial = [lam_max * (i / ns) ** (2.0 / 3.0) for i in range(1, ns)] + [lam_max]
        stack = list(reversed(trial))
        while stack:
            b = stack.pop()
            c = n_total if b == lam_max else inertia_count(k, m, b, backend=backend, pardiso=pds,
                                                           ordering=ordering)
            if c is None:  # uncountable shift: nudge it
                b *= 1 + 1e-6
                stack.append(b)
                continue
            if c - counts[-1] > 1.6 * slice_modes and b - bounds[-1] > 1e-9 * lam_max:
                stack.append(b)
                stack.append(0.5 * (bounds[-1] + b))
                continue
            bounds.append(b)
            counts.append(c)
    else:
        bounds.append(lam_max)
        counts.append(None)

    t_bounds = time.perf_counter() - t0
    if certified:
        log.info("band modes: %d slices of at most %d modes (bounds %.1f s)", len(bounds) - 1,
                 max(np.diff(counts)) if len(counts) > 1 else 0, t_bounds)
    lams, vecs = [], []
    orth, resid, prev_q = 0.0, 0.0, None
    n_fact = 0
    stats = {"n_solves": 0, "solve_seconds": 0.0, "factor_seconds": 0.0}

    def counted(solve):
        def f(b):
            t = time.perf_counter()
            x = solve(b)
            before = stats["n_solves"]
            stats["n_solves"] += 1 if np.ndim(b) == 1 else np.shape(b)[1]
            stats["solve_seconds"] += time.perf_counter() - t
            if stats["n_solves"] // 100 > before // 100:   # a progress line every 100 solves
                log.info("band modes: slice %d/%d: %d solves, %.1f s", len(lams) + 1, len(bounds) - 1,
                         stats["n_solves"], time.perf_counter() - t0)
            return x
        return f

    for a, b, ca, cb in zip(bounds[:-1], bounds[1:], counts[:-1], counts[1:]):
        want = (cb - ca) if certified else slice_modes
        if certified and want == 0:
            continue
        sigma = 0.5 * (a + b)
        nk = min(n - 2, want + max(5, int(0.1 * want)))
        tf = time.perf_counter()
        fac = Factor(k - sigma * m, backend, inertia=False, pardiso=pds, ordering=ordering)
        stats["factor_seconds"] += time.perf_counter() - tf
        stats["factor_nnz"] = max(stats.get("factor_nnz", 0), fac.fill)
        n_fact += 1
        op = spla.LinearOperator((n, n), matvec=counted(fac.solve), matmat=counted(fac.solve), dtype=float)
        for attempt in range(max_retries + 1):
            lam, q = spla.eigsh(k, k=nk, M=m, sigma=sigma, which="LM", OPinv=op)
            sel = (lam >= a) & (lam < b)
            if not certified:
                if sel.all() and nk < n - 2:  # the slice did not reach its ends: widen
                    nk = min(n - 2, int(1.5 * nk) + 10)
                    continue
                break
            if sel.sum() == want:
                break
            log.warning("slice [%g, %g): found %d of %d eigenvalues; retrying with k=%d",
                        a, b, sel.sum(), want, int(1.5 * nk) + 10)
            nk = min(n - 2, int(1.5 * nk) + 10)
        else:
            raise RuntimeError(f"spectrum slice [{a:g}, {b:g}) rad^2/s^2: found {int(sel.sum())} of {want} "
                               "eigenvalues after retries")
        fac.free()
        order = np.argsort(lam[sel])
        lam, q = lam[sel][order], q[:, sel][:, order]
        orth = max(orth, _orth_error(m, q))
        if prev_q is not None:
            orth = max(orth, _orth_error(m, q, prev_q))
        resid = max(resid, _residual(k, m, lam, q))
        log.info("band modes: slice %d/%d, %.2f-%.2f Hz: %d modes, %d solves so far, %s", len(lams) + 1,
                 len(bounds) - 1, math.sqrt(max(a, 0.0)) / (2 * math.pi), math.sqrt(b) / (2 * math.pi), lam.size,
                 stats["n_solves"], progress.eta(t0, progress.band_fraction(b, bounds[0], lam_max)))
        lams.append(lam)
        vecs.append(project(q))
        prev_q = q
    lam = np.concatenate(lams) if lams else np.zeros(0)
    vec = np.hstack(vecs) if vecs else project(np.zeros((n, 0)))
    health.update(method="slices", backend=backend, ordering=ordering, certified=bool(certified),
                  n_modes=int(lam.size),
                  n_expected=None if not certified else int(n_total), n_slices=len(lams),
                  n_factorisations=int(n_fact) + len(bounds), orth_error=orth, residual=resid,
                  n_solves=stats["n_solves"], factor_nnz=stats.get("factor_nnz"),
                  solve_seconds=stats["solve_seconds"],
                  slice_factor_seconds=stats["factor_seconds"], bounds_seconds=t_bounds,
                  seconds=time.perf_counter() - t0)
    return BandResult(lam, vec, health)
