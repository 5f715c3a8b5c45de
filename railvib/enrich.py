"""Free-free layer modes enriched with residual-flexibility (attachment) vectors.

Why
---
The ground chain couples free-free layer blocks and then fixes faces with
:func:`railvib.modal.fix` (null space of ``C Phi``). Free-interface modes truncated at
``f_max`` represent a field that vanishes on a face only with large high-frequency
content, so fixing (and, less dramatically, coupling) converges very poorly in the
number of retained modes. Classic component-mode synthesis cures this with residual
flexibility (MacNeal 1971, Rubin 1975, Craig & Chang 1976): the static response to
unit loads at the constraint points, less what the retained modes already carry.

What
----
:func:`railvib.soil.layer_modes` with ``enrichment=Enrichment(...)`` computes the band
modes exactly as without (same symmetry classes, same solver, bit-identical
eigenpairs: one pipeline) and adds, per symmetry class (:meth:`LayerEnrichment.enrich_class`):

1. Loads ``F = E_sel^T`` (full DOFs x n_f): ``E_sel`` are the rows of the face
   operator (:func:`railvib.soil.face_operator`) of the kept DOFs nearest to a
   lattice of spacing ``constraint_spacing_m`` on each of the six faces, all three
   components (:func:`load_points`: the rule of :func:`railvib.lattice.thin_points`
   applied both per face group and per face plane, ties included, so that it
   contains the points :func:`railvib.ground.interface_constraints` and
   :func:`railvib.ground.fixing_constraints` pick on a single block). Matching
   matters: with the per-face selection alone, 21 of the 138 fixing points of the
   test block were missed and the fixed modes were 4 % off instead of 7e-5. A load at an
   extrapolated (virtual) face DOF is thereby spread over the grid DOFs its extrapolation reads, consistently with the
   virtual work of the stored left shapes ``E Psi``.
2. Residual vectors, right and left, with a shift ``s``::

       R   = (K - s M)^-1 F   - Phi (Lambda - s)^-1 Psi^T F
       R_l = (K - s M)^-T F   - Psi (Lambda - s)^-1 Phi^T F

   i.e. the contributions of the modes *outside* the band to the shifted flexibility
   (``(K - s M)^-1 = sum_r phi_r psi_r^T / (lambda_r - s)``). They satisfy
   ``Psi^T M R = 0`` and ``R_l^T M Phi = 0`` exactly (re-imposed once numerically).
3. Petrov-Galerkin Ritz on ``V = [Phi, R]``, ``W = [Psi, R_l]`` (``R`` and ``R_l``
   M-orthonormalised by an SVD among themselves, numerically dependent columns
   dropped). Because of the oblique orthogonality (and ``Psi^T K = Lambda Psi^T M``),
   ``W^T K V`` and ``W^T M V`` are block diagonal: the band block is exactly
   ``(Lambda, I)``, so the band modes are kept unchanged, and only the enrichment
   block ``(R_l^T K R, R_l^T M R)`` is solved (see :func:`_ritz_pairs`). The
   off-diagonal blocks are computed and reported
   (``health["band_enrichment_coupling_rel"]``: round-off).

Complex Ritz pairs
------------------
The full W-AFDA spectrum is real, but its projection on the residual subspace is not
normal and a sizeable part of its Ritz values come in complex pairs ``a +- i b`` with
``|b| / |lambda|`` up to ~1e-2 (small block of the tests: 54 of 694, max 0.8 %).
Dropping them loses part of the enrichment subspace, and that costs accuracy
(fixing test: 1.7 % instead of 7e-5). By default (``complex_pairs="realify"``) the
pair's real invariant subspace is kept as two modes at ``omega^2 = a``: the modal
stiffness loses its skew part ``b`` (reported as ``enrichment_max_rel_imag``); the
measured effect on the fixed and coupled modes is below 1e-4.

Shift
-----
``K`` is singular (six rigid-body modes), so the classic ``s = 0`` residual
flexibility needs inertia relief. A small negative shift avoids that: ``K - s M`` is
non-singular, and the deflated residual ``sum_{r out} phi_r psi_r^T / (lambda_r - s)``
differs from the static one only by ``O(|s| / lambda_r) <= |s| / omega_max^2``. The
default ``shift_hz = -0.1 f_max`` (``s = -0.01 omega_max^2``) keeps that below 1 % while
the rigid-mode terms ``1/(0 - s)`` removed by the deflation are only ~100x the first
elastic ones (little cancellation). Measured on the fixing test (max error of the
lowest 10 fixed modes against the directly constrained FD block): shift -0.5 Hz
6.2e-5, -0.1 f_max 6.9e-5, -30 Hz 3.5e-4, +f_max/2 (band mid) 6.7e-4. A shift inside
the band is accepted but is no better here, and its deflation cancels large terms.

Cost: one sparse LU (SuperLU) of ``K_c - s M_c`` per class, 2 r_c solves (r_c the
rank of the class-projected loads), and a dense eigenproblem of size r_c.
"""

from __future__ import annotations

import logging
import math
import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from railvib import soil
from railvib.lattice import LATTICE_TIE_TOL_M, thin_points

log = logging.getLogger(__name__)

__all__ = ["Enrichment", "LayerEnrichment", "load_points", "load_basis", "column_basis", "EnrichmentWarning",
           "RANK_RTOL", "IMAG_RTOL"]

#: Columns whose singular value is below RANK_RTOL * the largest are numerically dependent.
RANK_RTOL = 1e-10
#: An enrichment Ritz value with |Im| <= IMAG_RTOL * |lambda| counts as real.
IMAG_RTOL = 1e-8
#: Default shift as a fraction of f_max: shift_hz = -DEFAULT_SHIFT_FRACTION * f_max.
DEFAULT_SHIFT_FRACTION = 0.1


class EnrichmentWarning(RuntimeWarning):
    """Complex or negative enrichment Ritz values were dropped, or ranks disagreed."""


def load_points(face: np.ndarray, coords: np.ndarray, comp: np.ndarray, spacing_m: float | None,
                tol_m: float = 1e-6, faces=None) -> np.ndarray:
    """Enrichment load DOFs: kept face DOFs nearest to a lattice of spacing ``spacing_m``.

    For each of the six faces, all three components, the union of two selections
    with the lattice rule of :func:`railvib.lattice.thin_points` (ties included):

    * over the face's own DOFs (group ``face_*``: the rule of
      :func:`railvib.ground.interface_constraints`), and
    * over every kept DOF lying in the face's plane, edges of the neighbouring faces
      included (the rule of :func:`railvib.ground.fixing_constraints`).

    So the constraint points the ground chain selects on a single block with the same
    spacing are load points.

    Parameters
    ----------
    face : ndarray (n_kept,) of int
        Face index of each kept DOF (into :data:`railvib.soil.FACE_NAMES`).
    coords : ndarray (n_kept, 3), m
    comp : ndarray (n_kept,)
        Component 0, 1, 2 of each kept DOF.
    spacing_m : float or None
        Lattice spacing in m; None: every DOF of the faces.
    tol_m : float
        Distance in m within which a DOF lies in a face plane.
    faces : sequence of str, optional
        The faces (:data:`railvib.soil.FACE_NAMES`) to load; default all six.

    Returns
    -------
    ndarray (n_f,) of int
        Sorted indices into the kept DOFs.
    """
    coords = np.asarray(coords, dtype=float)
    lo, hi = coords.min(axis=0), coords.max(axis=0)
    out = []
    faces = soil.FACE_NAMES if faces is None else tuple(faces)
    unknown = set(faces) - set(soil.FACE_NAMES)
    if unknown:
        raise ValueError(f"load faces {sorted(unknown)} unknown; allowed: {list(soil.FACE_NAMES)}")
    for j in range(len(soil.FACE_NAMES)):
        if soil.FACE_NAMES[j] not in faces:
            continue
        normal, side = divmod(j, 2)
        axes = tuple(a for a in range(3) if a != normal)
        plane = lo[normal] if side == 0 else hi[normal]
        for idx in (np.flatnonzero(face == j), np.flatnonzero(np.abs(coords[:, normal] - plane) < tol_m)):
            if idx.size:
                out.append(idx[thin_points(coords[idx], comp[idx], axes, spacing_m, LATTICE_TIE_TOL_M)])
    return np.unique(np.concatenate(out))


def column_basis(z: np.ndarray, weights: np.ndarray | None, rtol: float) -> tuple[np.ndarray, np.ndarray]:
    """Basis of the column space of ``z``, orthonormal in the ``weights``-weighted norm.

    The SVD of ``diag(sqrt(w)) z``; columns whose singular value is below ``rtol`` times
    the largest are numerically dependent and dropped.

    Parameters
    ----------
    z : (n, k) float array
        The columns (any units; the basis is dimensionless in the weighted norm).
    weights : (n,) float array or None
        Positive weights ``w`` of the inner product (a lumped mass, kg); None: all 1.
    rtol : float
        Relative singular-value threshold of the rank (e.g. :data:`RANK_RTOL`).

    Returns
    -------
    basis : (n, r) float array
        ``B`` with ``B^T diag(w) B = I`` spanning the columns of ``z`` (r = 0 for an
        empty or zero ``z``).
    singular_values : (min(n, k),) float array
        The singular values relative to the largest (empty for k = 0, unscaled zeros
        for a zero ``z``).
    """
    sw = np.ones(z.shape[0]) if weights is None else np.sqrt(weights)
    if z.shape[1] == 0:
        return np.zeros((z.shape[0], 0)), np.zeros(0)
    u, s, _ = sla.svd(sw[:, None] * z, full_matrices=False, check_finite=False)
    if s[0] == 0:
        return np.zeros((z.shape[0], 0)), s
    r = int(np.count_nonzero(s > rtol * s[0]))
    return u[:, :r] / sw[:, None], s / s[0]


def load_basis(q, f_full) -> np.ndarray:
    """Orthonormal basis of the class loads ``q^T f_full`` of one symmetry class.

    The loads are point loads, so their class images are non-zero on few class
    coordinates (one per mirror orbit of a load point): the column space lies in the
    span of those unit vectors, and the SVD of :func:`column_basis` is taken on those
    rows only (the same singular values and, embedded, the same left vectors; zero
    rows add nothing). Measured on a thesis layer-3 class (8,892 class DOFs, 4,180
    loads, 517 independent; ``python benchmarks/enrich_load_basis.py``, 2026-12-18, one
    thread): 3.43 s, against 62.4 s for the SVD of the whole 8,892 x 4,180 block, which
    was most of the class's enrichment (78-97 s per class before, 29-35 s since).

    Parameters
    ----------
    q : (n_full, n_c) sparse or dense array
        The class's symmetry basis (:func:`railvib.fdgrid.symmetry_classes`), dimensionless.
    f_full : (n_full, n_f) sparse or dense array
        Unit point loads on the full DOFs: the transposed face-operator rows of the load
        points (:func:`load_points`), dimensionless weights.

    Returns
    -------
    (n_c, r0) float array
        Euclidean-orthonormal basis of the columns of ``q^T f_full``, rank ``r0`` at
        :data:`RANK_RTOL` (r0 = 0 when no load reaches the class).
    """
    g = q.T @ f_full
    if sp.issparse(g):
        g = sp.csr_matrix(g)
        rows = np.flatnonzero(np.diff(g.indptr))
        sub = g[rows].toarray()
    else:
        g = np.asarray(g)
        rows = np.flatnonzero(np.any(g != 0, axis=1))
        sub = g[rows]
    if rows.size == 0:
        return np.zeros((g.shape[0], 0))
    basis_rows, _ = column_basis(sub, None, RANK_RTOL)
    basis = np.zeros((g.shape[0], basis_rows.shape[1]))
    basis[rows] = basis_rows
    return basis


def _real_vectors(vecs: np.ndarray) -> np.ndarray:
    """Rotate each (complex) eigenvector of a real eigenvalue to a real vector."""
    v = np.array(vecs, dtype=complex, copy=True)
    for j in range(v.shape[1]):
        i = np.argmax(np.abs(v[:, j]))
        if v[i, j] != 0:
            v[:, j] *= abs(v[i, j]) / v[i, j]
    return v.real.copy()


def _ritz_pairs(kr, mr, complex_pairs: str, label: str):
    """Real Ritz pairs of the small pencil (kr, mr).

    Real LAPACK ``dgeev`` of ``mr^-1 kr`` (real eigenvalues come out exactly real,
    complex ones in exact conjugate pairs), real basis ``X`` (real eigenvectors; Re and
    Im parts for a pair ``a +- i b``), left vectors ``Y^T = X^-1 mr^-1`` so that
    ``Y^T mr X = I`` exactly, even inside degenerate clusters (as in
    :func:`railvib.modal.fix`). ``Y^T kr X`` is diagonal except for ``[[a, b], [-b, a]]``
    blocks of the complex pairs.

    ``complex_pairs="realify"`` (default) keeps the whole subspace: each complex pair's
    skew part ``b`` is discarded and the pair becomes two modes at ``omega^2 = a``.
    ``"drop"`` keeps only the real pairs (and loses part of the enrichment subspace).
    Non-positive values are dropped in both cases (with a warning).

    Returns ``lam (k,), X (r, k), Y (r, k), health``.
    """
    r = kr.shape[0]
    lu = sla.lu_factor(mr, check_finite=False)
    g = sla.lu_solve(lu, kr, check_finite=False)
    lam, v = sla.eig(g, check_finite=False)
    fin = np.isfinite(lam)
    rel_im = np.where(fin, np.abs(lam.imag) / np.maximum(np.abs(lam), 1e-300), np.inf)
    real = rel_im <= IMAG_RTOL
    xr = np.empty((r, r))
    lam_re = lam.real.copy()
    j = 0
    while j < r:                       # dgeev: a conjugate pair is consecutive, +Im first
        if lam.imag[j] == 0.0:
            xr[:, j] = v[:, j].real
            j += 1
        else:   # Re and Im parts span the pair's real invariant subspace
            xr[:, j], xr[:, j + 1] = v[:, j].real, v[:, j].imag
            lam_re[j + 1] = lam_re[j]
            real[j + 1] = real[j]     # a pair with |Im| <= IMAG_RTOL |lam| counts as real
            j += 2
    if complex_pairs == "drop":
        keep = real & (lam_re > 0)
        # left vectors of the kept real eigenvalues: their rows of X^-1 mr^-1
        x = xr[:, keep]
        y = sla.lu_solve(lu, np.linalg.inv(xr)[keep].T, trans=1, check_finite=False)
    else:
        keep = lam_re > 0
        z = np.linalg.inv(xr)
        y_all = sla.lu_solve(lu, z.T, trans=1, check_finite=False)     # Y^T mr X = I
        x, y = xr[:, keep], y_all[:, keep]
    n_cplx = int(np.count_nonzero(~real & fin))
    n_neg = int(np.count_nonzero(lam_re <= 0))
    lam_k = lam_re[keep]
    order = np.argsort(lam_k, kind="stable")
    lam_k, x, y = lam_k[order], x[:, order], y[:, order]
    if n_neg or (n_cplx and complex_pairs == "drop"):
        warnings.warn(f"{label}: dropped {n_neg} non-positive"
                      + (f" and {n_cplx} complex" if complex_pairs == "drop" else "")
                      + f" enrichment Ritz values (max |Im|/|lam| {rel_im[fin].max(initial=0):.2e})",
                      EnrichmentWarning, stacklevel=4)
    return lam_k, x, y, dict(n_complex=n_cplx, n_nonpositive_dropped=n_neg,
                             complex_pairs=complex_pairs,
                             max_rel_imag=float(rel_im[fin].max(initial=0.0)),
                             cond_ritz_vectors=float(np.linalg.cond(xr)) if r else 1.0)


def _ritz_pairs_symmetric(kr, mr, label: str):
    """Ritz pairs of a symmetric pencil (kr, mr), mr positive definite: ``eigh``.

    Returns ``lam (k,), X (r, k), health`` with ``X^T mr X = I``; non-positive values
    are dropped with a warning (none for a positive definite kr).
    """
    lam, x = sla.eigh(kr, mr, check_finite=False)
    keep = lam > 0
    n_neg = int(np.count_nonzero(~keep))
    if n_neg:
        warnings.warn(f"{label}: dropped {n_neg} non-positive enrichment Ritz values", EnrichmentWarning,
                      stacklevel=4)
    return lam[keep], x[:, keep], dict(n_complex=0, n_nonpositive_dropped=n_neg, complex_pairs="none (symmetric)",
                                       max_rel_imag=0.0, cond_ritz_vectors=1.0)


def _enrich_class(q, kc, mc, band, psi_c, f_full, shift, say, label, complex_pairs):
    """Residual vectors and enrichment Ritz pairs of one class (class coordinates).

    Returns a dict with eigenvalues ``lam`` (k,), right ``x`` (n_c, k), left ``y``
    (n_c, k) (``y^T diag(mc) x = I``) and health figures.
    """
    t0 = time.perf_counter()
    basis = load_basis(q, f_full)                        # independent class loads (n_c, r0)
    h = dict(loads_projected=int(basis.shape[1]))
    if basis.shape[1] == 0:
        return dict(lam=np.zeros(0), x=np.zeros((q.shape[1], 0)), y=np.zeros((q.shape[1], 0)),
                    health=dict(h, n_enrichment=0, seconds=time.perf_counter() - t0))
    lam_b, xb = band.eigenvalues, band.right
    symmetric = soil.symmetric_matrix(kc) and psi_c is xb   # SBP: left vectors = right ones
    a = sp.csc_matrix(kc - shift * sp.diags(mc))
    lu = spla.splu(a, permc_spec="MMD_AT_PLUS_A" if symmetric else "COLAMD")
    inv = 1.0 / (lam_b - shift)
    zr = lu.solve(basis)
    zr -= xb @ (inv[:, None] * (psi_c.T @ basis))
    zr -= xb @ (psi_c.T @ (mc[:, None] * zr))   # re-impose Psi^T M R = 0 (one pass)
    vr, sr = column_basis(zr, mc, RANK_RTOL)
    del zr
    if symmetric:
        # (K - sM)^-T = (K - sM)^-1 and Psi = Phi: the left residuals are the right ones,
        # and the Ritz pencil is symmetric with real pairs (one solve, eigh instead of eig)
        r = vr.shape[1]
        h.update(rank_right=r, rank_left=r, rank_used=r)
        kr = vr.T @ (kc @ vr)
        mr = vr.T @ (mc[:, None] * vr)
        lam_k, xr, h_ritz = _ritz_pairs_symmetric(0.5 * (kr + kr.T), 0.5 * (mr + mr.T), label)
        h.update(h_ritz)
        x = vr @ xr
        y = x
    else:
        zl = lu.solve(basis, trans="T")
        zl -= psi_c @ (inv[:, None] * (xb.T @ basis))
        zl -= psi_c @ (xb.T @ (mc[:, None] * zl))   # re-impose R_l^T M Phi = 0
        vl, sl = column_basis(zl, mc, RANK_RTOL)
        r = min(vr.shape[1], vl.shape[1])
        if vr.shape[1] != vl.shape[1]:
            warnings.warn(f"{label}: right residual rank {vr.shape[1]} != left rank {vl.shape[1]}; "
                          f"using {r}", EnrichmentWarning, stacklevel=3)
        vr, vl = vr[:, :r], vl[:, :r]
        h.update(rank_right=int(sr.size and np.count_nonzero(sr > RANK_RTOL)),
                 rank_left=int(sl.size and np.count_nonzero(sl > RANK_RTOL)), rank_used=int(r))
        kr = vl.T @ (kc @ vr)
        mr = vl.T @ (mc[:, None] * vr)
        lam_k, xr, yl, h_ritz = _ritz_pairs(kr, mr, complex_pairs, label)
        h.update(h_ritz)
        x, y = vr @ xr, vl @ yl                               # class coordinates
    k_n = lam_k.size
    biorth = float(np.abs(y.T @ (mc[:, None] * x) - np.eye(k_n)).max()) if k_n else 0.0
    stiff = (float(np.abs(y.T @ (kc @ x) - np.diag(lam_k)).max() / lam_k.max()) if k_n else 0.0)
    # band <-> enrichment blocks of W^T K V and W^T M V (mass-normalised, relative)
    scale = float(max(lam_k.max(initial=0.0), lam_b.max(initial=0.0), 1.0))
    cpl_k = max(float(np.abs(psi_c.T @ (kc @ x)).max(initial=0.0)),
                float(np.abs(y.T @ (kc @ xb)).max(initial=0.0))) / scale if k_n and lam_b.size else 0.0
    cpl_m = max(float(np.abs(psi_c.T @ (mc[:, None] * x)).max(initial=0.0)),
                float(np.abs(y.T @ (mc[:, None] * xb)).max(initial=0.0))) if k_n and lam_b.size else 0.0
    h.update(n_enrichment=int(k_n),
             biorth_error=biorth,
             stiffness_offdiag_rel=stiff, coupling_k_rel=cpl_k, coupling_m=cpl_m,
             min_freq_hz=float(np.sqrt(lam_k.min()) / (2 * math.pi)) if k_n else None,
             max_freq_hz=float(np.sqrt(lam_k.max()) / (2 * math.pi)) if k_n else None,
             lu_fill=int(lu.L.nnz + lu.U.nnz), seconds=time.perf_counter() - t0)
    say(f"{label}: {basis.shape[1]} class loads, rank {r}, {k_n} enrichment Ritz pairs "
        f"({h['min_freq_hz'] or 0:.1f}-{h['max_freq_hz'] or 0:.1f} Hz), {h['seconds']:.1f} s")
    return dict(lam=lam_k, x=x, y=y, health=h)


@dataclass(frozen=True)
class Enrichment:
    """Residual-flexibility enrichment of a layer's band modes: the option
    ``enrichment=`` of :func:`railvib.soil.layer_modes`.

    Parameters
    ----------
    constraint_spacing_m : float or None
        Lattice spacing in m of the enrichment load points on each face (use the
        ``constraint_spacing_m`` of the coupling / fixing that follows); None loads
        every DOF of the faces (coupling and fixing at every face point).
    load_faces : sequence of str, optional
        The faces to load (default all six): the ones later coupled or fixed. A held
        layer (``held`` of :func:`railvib.soil.layer_modes`) may load only faces that are
        not held at every component (the interfaces).
    shift_hz : float, optional
        Signed shift: ``s = sign(shift_hz) (2 pi shift_hz)^2`` in rad^2/s^2. Default
        ``-0.1 f_max_hz`` (see the module docstring). Must not coincide with a band
        eigenvalue.
    complex_pairs : str
        ``"realify"`` (default) or ``"drop"`` (:func:`_ritz_pairs`).

    The enriched set holds the band modes (identical to the plain ones) and the
    enrichment Ritz pairs (all real, positive ones; typically above ``f_max_hz``: do not
    truncate them with ``below(f_max_hz)`` before coupling or fixing). Right and left
    shapes satisfy ``left^T M right = I`` over the full grid. ``attrs["health"]`` adds
    ``n_band``, ``n_enrichment``, ``n_load_points``, ``shift_rad2_s2``,
    ``enrichment_max_rel_imag``, ``enrichment_biorth_error``,
    ``band_enrichment_coupling_rel``, ``enrichment_classes`` and timings;
    ``attrs["enrichment"]["mode_index"]`` lists the enrichment modes.
    """

    constraint_spacing_m: float | None
    load_faces: tuple | None = None
    shift_hz: float | None = None
    complex_pairs: str = "realify"

    def __post_init__(self):
        cs = self.constraint_spacing_m
        if cs is not None:
            try:
                cs = float(cs)
            except (TypeError, ValueError):
                cs = math.nan
            if not (math.isfinite(cs) and cs > 0):
                raise ValueError(f"constraint_spacing_m must be a positive length in m or None (every face "
                                 f"point); got {self.constraint_spacing_m!r}")
            object.__setattr__(self, "constraint_spacing_m", cs)
        if self.complex_pairs not in ("realify", "drop"):
            raise ValueError(f"complex_pairs must be 'realify' or 'drop'; got {self.complex_pairs!r}")
        if self.shift_hz is not None and not math.isfinite(float(self.shift_hz)):
            raise ValueError(f"shift_hz must be finite (Hz); got {self.shift_hz}")
        if self.load_faces is not None:
            object.__setattr__(self, "load_faces", tuple(self.load_faces))

    def prepare(self, *, face, kept_xyz, kept_comp, e_op, held: bool, f_max_hz: float) -> "LayerEnrichment":
        """The loads and the shift of one layer (its kept DOFs: :func:`railvib.soil.face_operator`)."""
        if soil.held_faces(held) and self.load_faces is not None:
            on_held = sorted(set(self.load_faces) & {f for f, c in soil.held_faces(held).items() if len(c) == 3})
            if on_held:
                raise ValueError(f"load faces {on_held} are held at every point; load the free faces only")
        shift_hz = -DEFAULT_SHIFT_FRACTION * float(f_max_hz) if self.shift_hz is None else float(self.shift_hz)
        sel = load_points(face, kept_xyz, kept_comp, self.constraint_spacing_m, faces=self.load_faces)
        return LayerEnrichment(self, e_op[sel].T.tocsc(), shift_hz, math.copysign((2 * math.pi * shift_hz) ** 2,
                                                                                   shift_hz))


@dataclass(frozen=True)
class LayerEnrichment:
    """An :class:`Enrichment` prepared for one layer: ``loads`` (ndof, n_f) on the full
    grid, ``shift_hz`` and ``shift_rad2_s2``. Made by :meth:`Enrichment.prepare`."""

    options: Enrichment
    loads: sp.csc_matrix
    shift_hz: float
    shift_rad2_s2: float

    def describe(self) -> str:
        """One line for the progress log: the load points and the shift."""
        cs = self.options.constraint_spacing_m
        return (f"{self.loads.shape[1]} load points at {cs if cs is not None else 'every face point'} m, "
                f"shift {self.shift_rad2_s2:.4g} rad^2/s^2")

    def enrich_class(self, q, kc, mc, band, psi_c, lam_max: float, emit, *, index: int, n_classes: int) -> dict:
        """Enrichment Ritz pairs of one symmetry class (:func:`_enrich_class`), class coordinates."""
        near = np.abs(band.eigenvalues - self.shift_rad2_s2)
        if near.size and near.min() < 1e-6 * lam_max:
            raise ValueError(f"shift_hz = {self.shift_hz} Hz coincides with a band eigenvalue "
                             f"(class {index + 1}); choose another shift")
        return _enrich_class(q, kc, mc, band, psi_c, self.loads, self.shift_rad2_s2, emit,
                             f"class {index + 1}/{n_classes}", self.options.complex_pairs)

    def health(self, enr_info: list, enrichment_freq_hz: np.ndarray, *, band_biorth_error: float) -> dict:
        """The layer's enrichment health figures from the classes' (``enr_info``)."""
        def worst(key):
            vals = [c[key] for c in enr_info if c.get(key) is not None]
            return float(max(vals)) if vals else 0.0

        n_enr = int(enrichment_freq_hz.size)
        return dict(
            n_enrichment=n_enr, n_load_points=int(self.loads.shape[1]),
            biorth_error=max(band_biorth_error, worst("biorth_error")),
            band_biorth_error=band_biorth_error, enrichment_biorth_error=worst("biorth_error"),
            enrichment_max_rel_imag=worst("max_rel_imag"),
            enrichment_n_complex=int(sum(c.get("n_complex", 0) for c in enr_info)),
            band_enrichment_coupling_rel=max(worst("coupling_k_rel"), worst("coupling_m")),
            enrichment_min_freq_hz=float(enrichment_freq_hz.min()) if n_enr else None,
            shift_hz=self.shift_hz, shift_rad2_s2=self.shift_rad2_s2, enrichment_classes=enr_info)

    def provenance(self) -> dict:
        """The enrichment's provenance record (method, constraint spacing, shift, loads)."""
        return dict(method="residual flexibility (attachment) vectors, Petrov-Galerkin Ritz",
                    constraint_spacing_m=self.options.constraint_spacing_m, shift_hz=self.shift_hz,
                    loads="face-operator rows at the lattice points of each face")
