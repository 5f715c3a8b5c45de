"""Operations on damped modal sets in their state space: coupling and dampers.

:func:`couple_damped` rigidly couples two damped sets (thesis Sec. 3.7, last
paragraph; Sec. 5.4: track on ground); :func:`add_dampers` adds viscous dampers from
DOFs to ground or between DOFs (Sec. 3.9: the local absorbing boundary; the rail
pads). Both write the sets in their real first-order modal form and solve the new
pencil densely (:mod:`railvib.pencil`); docs/modal.md gives the formulas.

Scaling: ``add_dampers`` costs a dense real eigenproblem of size 2 n_touched,
O((2 n)^3) time and ~6 (2n)^2 * 8 bytes.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from railvib._checks import instance_of
from railvib.constraint import (RANK_RTOL, as_constraint, check_classes, fingerprint, matmul, merge_class_health,
                                null_space, pair_inputs, sv_health)
from railvib.mirror import check_parities, mirror_fill
from railvib.modalset import DampedModalSet, subset_dof_fields
from railvib.pencil import (SpilledEig, StateLayout, geev_many, pencil_matrix, pencil_vectors, real_pencil_modes,
                            real_state_basis, shared_empty)

__all__ = ["couple_damped", "add_dampers"]


def couple_damped(a: DampedModalSet, b: DampedModalSet, Ca, Cb, f_max: float, *,
                  names: tuple[str, str] = ("a", "b"), rank_rtol: float = RANK_RTOL) -> DampedModalSet:
    """Rigidly couple two damped modal sets, ``Ca u_a = Cb u_b`` (thesis Sec. 3.7, last
    paragraph; Sec. 5.4, Figure 5-13: track on ground).

    docs/modal.md: in modal state coordinates the displacement constraint holds for the
    velocities too, so both rows are imposed. Each set is written in its real
    first-order modal form (:func:`real_state_basis`: ``E s' = F s + W_r^T f``,
    ``u = U_r s``, velocity ``U_r E^-1 F s``); the stacked constraint rows are::

        S_r = [[Ca U_a, -Cb U_b], [Ca U_a G_a, -Cb U_b G_b]],   G = E^-1 F,

    the trial basis ``T_r = null(S_r)`` and the test basis ``T_l = null(S_l)`` (the
    same rows on the left shapes, which carry the constraint forces; ``T_l = T_r``
    when both sets are symmetric: the transpose projection that keeps the
    complex-symmetric structure). ``(T_l^T E T_r, T_l^T F T_r)`` is then solved as
    in :func:`add_dampers`. With every mode of both sets kept this equals the damped
    modes of the directly assembled system (tested). Eigenvalues with a positive real
    part, which the oblique (Petrov-Galerkin) projection of non-symmetric sets can
    produce, are dropped with a :class:`~railvib.modalset.SpectrumWarning` and counted in
    ``health["n_unstable_dropped"]``.

    Parameters
    ----------
    a, b : DampedModalSet
    Ca : (n_c, a.ndof), Cb : (n_c, b.ndof) sparse or dense
        Interface selection / interpolation rows (dimensionless), row for row.
    f_max : float
        Keep coupled modes with natural frequency ``|lambda| / 2 pi <= f_max`` (Hz).
    names : (str, str)
        Group prefixes as in :func:`railvib.reduce.couple`.

    Returns
    -------
    DampedModalSet
        On the DOFs of a followed by those of b.
    """
    f_max, rank_rtol, Ca, Cb = pair_inputs(a, b, Ca, Cb, f_max, rank_rtol, names, DampedModalSet)
    sym = a.is_symmetric and b.is_symmetric
    parts = []
    for d in (a, b):
        Ur, Wr, E, F = real_state_basis(d, np.arange(d.n_modes), d.jordan_shapes, d.jordan_left,
                                         d.jordan_sigma)
        parts.append((Ur, Ur if Wr is None else Wr, E, F, np.linalg.solve(E, F)))
    (Ua, Wa, Ea, Fa, Ga), (Ub, Wb, Eb, Fb, Gb) = parts
    na = Ea.shape[0]
    CUa, CUb = matmul(Ca, Ua), matmul(Cb, Ub)
    S_r = np.vstack([np.hstack([CUa, -CUb]), np.hstack([CUa @ Ga, -CUb @ Gb])])
    Tr, rank, s_r = null_space(S_r, rank_rtol)
    health = {"modes_in": [int(a.n_modes), int(b.n_modes)], "state_size_in": [int(na), int(Eb.shape[0])],
              "n_constraints": int(Ca.shape[0]), "constraint_rank": int(rank), "symmetric": bool(sym)}
    health.update(sv_health(s_r, rank))
    if sym:
        Tl = Tr
    else:
        CWa, CWb = matmul(Ca, Wa), matmul(Cb, Wb)
        S_l = np.vstack([np.hstack([CWa, -CWb]), np.hstack([CWa @ Ga, -CWb @ Gb])])
        Tl, _, s_l = null_space(S_l, rank_rtol, rank=rank)
        health.update(sv_health(s_l, rank, prefix="left_"))
    E = sla.block_diag(Ea, Eb)
    F = sla.block_diag(Fa, Fb)
    U = np.vstack([np.hstack([Ua, np.zeros((a.ndof, Eb.shape[0]))]),
                   np.hstack([np.zeros((b.ndof, na)), Ub])])
    W = U if sym else np.vstack([np.hstack([Wa, np.zeros((a.ndof, Eb.shape[0]))]),
                                 np.hstack([np.zeros((b.ndof, na)), Wb])])
    E2, F2 = Tl.T @ E @ Tr, Tl.T @ F @ Tr
    lam, U_new, W_new, h_pencil = real_pencil_modes(E2, F2, U @ Tr, None if sym else W @ Tl, sym,
                                                     w_max=2.0 * np.pi * f_max)
    health.update(h_pencil)
    # A Petrov-Galerkin projection of a passive non-symmetric system need not stay
    # passive: eigenvalues with Re > 0 are spurious (measured: 2 of 45 on a tiny
    # non-symmetric ground). They are dropped and counted; symmetric sets never have any.
    lam, U_new, W_new = drop_unstable(lam, U_new, W_new, health)
    health["state_size"] = int(E2.shape[0])
    health["constraint_residual_rel"] = (float(np.abs(matmul(Ca, U_new[:a.ndof]) - matmul(Cb, U_new[a.ndof:])).max()
                                               / max(np.abs(U_new).max(), 1e-300)) if lam.size else 0.0)
    provenance = {"operation": "couple_damped", "f_max_hz": f_max, "names": list(names),
                  "n_constraints": int(Ca.shape[0]), "rank_rtol": rank_rtol,
                  "constraint_fingerprint": fingerprint(Ca, Cb)}
    return paired_set(a, b, lam, U_new, W_new, names, provenance, health)


def drop_unstable(lam: np.ndarray, U: np.ndarray, W, health: dict):
    """Drop eigenvalues with a positive real part (spurious: a projection of a passive
    system need not stay passive) with their shapes; count them in ``health``
    (``n_unstable_dropped``, ``max_unstable_real_1_s``, ``modes_kept``,
    ``n_real_eigenvalues``). Returns ``lam, U, W``."""
    unstable = lam.real > 1e-9 * max(float(np.abs(lam).max(initial=0.0)), 1.0)
    health["n_unstable_dropped"] = int(unstable.sum())
    health["max_unstable_real_1_s"] = float(lam.real[unstable].max()) if unstable.any() else 0.0
    if unstable.any():
        lam, U = lam[~unstable], U[:, ~unstable]
        W = None if W is None else W[:, ~unstable]
    health["modes_kept"] = int(lam.size)
    health["n_real_eigenvalues"] = int(np.count_nonzero(lam.imag == 0))
    return lam, U, W


def paired_set(a: DampedModalSet, b: DampedModalSet, lam, U, W, names, provenance: dict,
               health: dict) -> DampedModalSet:
    """The DampedModalSet of two coupled sets: DOFs of ``a`` then ``b``, groups prefixed
    with ``names``, no Jordan modes; ``provenance`` gets the inputs' provenance."""
    groups = {f"{names[0]}:{k}": v for k, v in a.groups.items()}
    groups.update({f"{names[1]}:{k}": v + a.ndof for k, v in b.groups.items()})
    mass = (np.concatenate([a.mass_kg, b.mass_kg]) if a.mass_kg is not None and b.mass_kg is not None else None)
    attrs = {"provenance": {**provenance, "inputs": [a.provenance, b.provenance]}, "health": health}
    nd = a.ndof + b.ndof
    return DampedModalSet(eigenvalues=lam, shapes=U, left_shapes=W, coords=np.vstack([a.coords, b.coords]),
                          component=np.concatenate([a.component, b.component]),
                          jordan_shapes=np.zeros((nd, 0)), jordan_left_shapes=None if W is None else np.zeros((nd, 0)),
                          jordan_sigma=np.zeros(0), groups=groups, mass_kg=mass, attrs=attrs)


def add_dampers(dms: DampedModalSet, C, c, *, classes=None, dofs=None, progress=None,
                workers: int = 1, mirror=None) -> DampedModalSet:
    """Add viscous dampers from ``C u`` to ground (thesis Sec. 3.9, local absorbing boundary).

    The damping force is ``-C^T diag(c) C u'``: a selection row gives a damper from a
    DOF to ground; a row with +1 and -1 entries gives a damper between two DOFs
    (rail pads). In modal state coordinates the A matrix gains
    ``D = W^T C^T diag(c) C U`` (docs/modal.md: ``(I + D) eta' - Lambda eta = 0`` over all
    modes AND their conjugates, D complex symmetric of rank <= n_d). We solve the
    same problem in the equivalent REAL form (each conjugate pair rotated to real
    coordinates, see :func:`real_state_basis`) so that LAPACK ``dgeev`` returns real
    (overdamped) eigenvalues exactly real and complex ones in exact conjugate pairs:
    ``F x = lambda (E + D_r) x``, normalised ``y^T (E + D_r) x = 1`` (symmetric case:
    ``y = x``, ``x^T (E + D_r) x = 1``); new shapes ``U_r x``, left ``W_r y``.
    Eigenvalues with ``Im > 0`` are kept (their conjugates are implied), real ones
    are stored as real entries (see :class:`DampedModalSet`).

    Low rank is exploited only to pass through unchanged the modes the dampers do
    not touch (``C u* = 0`` and ``C w* = 0``, e.g. by symmetry), including Jordan
    (rigid) modes, which are first rotated so that untouched combinations separate.
    Touched Jordan modes enter as 2x2 blocks (a damped rigid mode gets eigenvalues
    0 and -c/m). Cost: a dense real eigenproblem of size m = 2 n_touched
    (:func:`railvib.pencil.pencil_modes`; ``H = F^-1 E2`` when ``F`` is well conditioned, no
    factorisation of ``E2``), O(m^3) time; ``E2``, ``H`` and ``dgeev``'s two m x m
    eigenvector arrays (4 m^2 * 8 bytes) are held during ``dgeev``. The real bases
    ``U_r``, ``W_r`` are formed only on the damper rows and, in row blocks, on the
    rows kept (``dofs``), never on all DOFs at once.

    Parameters
    ----------
    dms : DampedModalSet
    C : (n_d, dms.ndof) sparse or dense
        Damper DOF map (dimensionless).
    c : array, shape (n_d,)
        Damper coefficients, N s/m, >= 0.
    classes : array of int, shape (dms.n_modes,), optional
        A symmetry-class label per mode (e.g. the mirror parity of
        :func:`railvib.mirror.mode_parity`). The caller asserts that the dampers
        couple no two classes (the mirror maps the weighted rows ``sqrt(c) C`` onto
        themselves, :func:`railvib.mirror.rows_invariant`); each class is then solved
        alone: two problems of half the size cost a quarter of one. Not for sets with
        Jordan (rigid) modes.
    dofs : array of int, optional
        The DOFs the result keeps (sorted, unique; renumbered as in
        :meth:`railvib.modalset.ModalSet.select_dofs`, groups keep their members among
        them). Default: all. A large set's result then need not hold the rows that
        only carried the dampers (e.g. the ground's bottom and far side).
    progress : callable(str), optional
        Receives one line per step of each class (state size, seconds).
    workers : int, default 1
        With ``classes``: the classes' dense ``dgeev`` run this many at once, the
        first in this process and the others in forked processes, one BLAS thread
        each (:func:`geev_many`). All the classes' state matrices are formed first
        (shared memory); what then waits for its class (a worker's eigenvectors, a
        later class's ``E2``) waits in ``.npy`` files in a temporary directory
        (``TMPDIR``; about 3 m^2 * 8 bytes per class of state size m), so that the
        peak stays that of one class at a time. The result is the same to round-off.
    mirror : (perm, sign), optional
        With ``classes`` of mirror parity (+1 / -1,
        :func:`railvib.ground.y_mirror_classes`): the DOF mirror
        (:func:`railvib.mirror.dof_mirror`), under which a class-``p`` shape obeys
        ``u[perm[d]] = p sign[d] u[d]``. Then one DOF of each mirror pair is used:
        the damper term of ``E2`` from half the dampers (a pair's counted twice), the
        shapes formed on half the kept DOFs and mirrored to the others. Needs dampers
        from single DOFs to ground (selection rows) whose DOFs and coefficients the
        mirror maps onto themselves, and kept DOFs the mirror maps onto themselves
        (checked). The result is the same to round-off.

    Returns
    -------
    DampedModalSet
    """
    instance_of(dms, DampedModalSet, "dms")
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1; got {workers!r}")
    C = as_constraint(C, "C", dms.ndof)
    c = np.asarray(c, dtype=float).reshape(-1)
    if c.size != C.shape[0]:
        raise ValueError(f"c must have one coefficient per row of C ({C.shape[0]}); got c.size = {c.size}")
    if not np.all(np.isfinite(c)) or np.any(c < 0):
        bad = c[~np.isfinite(c) | (c < 0)]
        raise ValueError(f"c (damper coefficients, N s/m) must be finite and >= 0; got {bad[:5].tolist()}")
    rows = np.arange(dms.ndof) if dofs is None else _dofs_arg(dofs, dms.ndof)
    if classes is not None:
        labels = check_classes(classes, dms.n_modes, "classes")
        if dms.n_jordan:
            raise ValueError(f"classes: a damped set with Jordan (rigid) modes cannot be split by class; got "
                             f"n_jordan = {dms.n_jordan} (pass classes=None)")
        groups = [np.flatnonzero(labels == lab) for lab in np.unique(labels)]
        lab_of = [int(lab) for lab in np.unique(labels)]
    else:
        groups = [np.arange(dms.n_modes)]
        lab_of = [0]
    half = None
    if mirror is not None:
        if classes is None:
            raise ValueError("mirror needs classes (the mirror parity of each mode, +1 / -1)")
        check_parities(labels)
        half = _MirrorHalf(C, c, rows, mirror, dms.ndof)
        ref = _DamperRows(dms, half.C, half.c)
    else:
        ref = _DamperRows(dms, C, c)
    say = progress or (lambda line: None)
    parts = []
    if workers > 1 and len(groups) > 1:   # all state matrices, the dgeev's at once, then each class
        import tempfile

        # what waits for its class (the workers' eigenvectors, the later classes' E2) waits
        # on disk: the peak stays that of one class at a time
        with tempfile.TemporaryDirectory(prefix="railvib-dampers-") as spill:
            preps = []
            for k, cols in enumerate(groups):
                say(f"class {k + 1} of {len(groups)}: {cols.size} modes")
                preps.append(_dampers_state(dms, ref, cols, jordan=False, shared=True, say=say))
                if k and preps[k]["E2"] is not None:
                    path = f"{spill}/E2_{k}.npy"
                    np.save(path, preps[k]["E2"], allow_pickle=False)
                    preps[k]["E2"] = path
            solving = [k for k, p in enumerate(preps) if p["G"] is not None]
            Gs = [preps[k]["G"] for k in solving]
            for p in preps:
                p["G"] = None
            eigs = dict(zip(solving, geev_many(Gs, dms.is_symmetric, workers, say=say, spill_dir=spill)))
            for k in range(len(preps)):
                say(f"class {k + 1} of {len(groups)}:")
                eig = eigs.pop(k, None)
                parts.append(_dampers_modes(dms, preps[k], eig.load() if isinstance(eig, SpilledEig) else eig,
                                            rows, say=say, mirror=None if half is None else (half, lab_of[k])))
                preps[k] = eig = None
    else:
        for k, cols in enumerate(groups):
            if len(groups) > 1:
                say(f"class {k + 1} of {len(groups)}: {cols.size} modes")
            prep = _dampers_state(dms, ref, cols, jordan=classes is None, say=say)
            G, prep["G"] = prep["G"], None
            eig = None if G is None else geev_many([G], dms.is_symmetric, say=say)[0]
            del G
            parts.append(_dampers_modes(dms, prep, eig, rows, say=say,
                                        mirror=None if half is None else (half, lab_of[k])))
            del prep, eig
    health = parts[0]["health"] if classes is None else merge_class_health(
        {int(lab): p["health"] for lab, p in zip(np.unique(labels), parts)})
    health["dgeev_at_once"] = int(min(workers, len(groups)))
    if half is not None:
        health["mirror_half_dampers"] = int(half.C.shape[0])
        health["mirror_half_rows"] = int(half.row_fill[0].size)
    return _assemble_dampers(dms, parts, rows, C, c, health, n_classes=None if classes is None else len(parts))


def _dofs_arg(dofs, ndof: int) -> np.ndarray:
    idx = np.asarray(dofs)
    if idx.ndim != 1 or not np.issubdtype(idx.dtype, np.integer) or (
            idx.size and (idx.min() < 0 or idx.max() >= ndof or np.any(np.diff(idx) <= 0))):
        shown = idx.reshape(-1)[:6].tolist() if idx.size else []
        raise ValueError(f"dofs must be sorted, unique DOF numbers in [0, {ndof}); got {shown}"
                         f"{' ...' if idx.size > 6 else ''} (shape {idx.shape}, dtype {idx.dtype})")
    return idx.astype(np.int64)


def _abs_max(X: np.ndarray, chunk: int = 2048) -> float:
    """``max |X|`` in row blocks (no temporary of the size of X)."""
    out = 0.0
    for r in range(0, X.shape[0], chunk):
        if X[r:r + chunk].size:
            out = max(out, float(np.abs(X[r:r + chunk]).max()))
    return out


class _DamperRows:
    """The dampers restricted to the DOFs they touch: ``sqrt(c) C`` on those columns, and
    the "untouched" tolerances (zero to round-off relative to the largest possible
    participation; separate scales: entry shapes in m sqrt(s/kg), Jordan shapes in
    m/sqrt(kg))."""

    def __init__(self, dms: DampedModalSet, C, c: np.ndarray):
        Cs = sp.csr_array(C) if not sp.issparse(C) else C
        self.dof = np.unique(Cs.indices[Cs.data != 0]).astype(np.int64)
        self.C_sub = sp.csr_array(Cs[:, self.dof]) if self.dof.size else sp.csr_array((C.shape[0], 0))
        self.sq = np.sqrt(c)[:, None]
        self.C = C
        sqc = np.sqrt(c.max()) if c.size else 0.0
        cnorm = float(abs(Cs).sum(axis=1).max()) if C.shape[0] else 0.0
        tiny = np.finfo(float).tiny
        self.tol_touch = max(1e-12 * sqc * cnorm * _abs_max(dms.shapes), tiny)
        self.tol_jordan = max(1e-12 * sqc * cnorm * (np.abs(dms.jordan_shapes).max() if dms.n_jordan else 0.0),
                              tiny)

    def apply(self, X: np.ndarray, cols) -> np.ndarray:
        """``sqrt(c) C X[:, cols]`` (n_d, len(cols)), reading only the damped rows of X."""
        return self.sq * matmul(self.C_sub, X[np.ix_(self.dof, cols)])


def _dampers_state(dms: DampedModalSet, ref: _DamperRows, cols: np.ndarray, jordan: bool, shared: bool = False,
                   say=lambda line: None) -> dict:
    """The dampers on the entries ``cols`` of ``dms`` (and its Jordan modes if ``jordan``):
    the touched/untouched split, the Jordan split, the state layout, ``E2`` and
    ``G = E2^-1 F`` (in shared memory if ``shared``, for :func:`geev_many`); the
    eigen-solve and the shapes follow in :func:`_dampers_modes`."""
    sym = dms.is_symmetric
    sq, C = ref.sq, ref.C
    Bu = ref.apply(dms.shapes, cols)
    Bw = Bu if sym else ref.apply(dms.left_shapes, cols)
    touched = (np.abs(Bu).max(axis=0, initial=0.0) > ref.tol_touch) | (np.abs(Bw).max(axis=0, initial=0.0)
                                                                         > ref.tol_touch)
    entries_t, entries_p = cols[touched], cols[~touched]
    Bu, Bw = Bu[:, touched], (None if sym else Bw[:, touched])

    jU_t, jW_t, js_t = [], [], []
    jU_p, jW_p, js_p = [], [], []
    for sg in (np.unique(dms.jordan_sigma) if jordan else []):
        idx = np.flatnonzero(dms.jordan_sigma == sg)
        PhiJ, PsiJ = dms.jordan_shapes[:, idx], dms.jordan_left[:, idx]
        B = sq * matmul(C, PhiJ)
        if not sym:
            B = np.vstack([B, sq * matmul(C, PsiJ)])
        if B.size:   # economy SVD (U would be n_dampers^2), V completed to a square basis
            _, s, vh = sla.svd(B, full_matrices=False)
            if vh.shape[0] < idx.size:
                vh = sla.qr(vh.T, mode="full")[0].T if vh.shape[0] else np.eye(idx.size)
        else:
            s, vh = np.zeros(0), np.eye(idx.size)
        nt = int(np.count_nonzero(s > ref.tol_jordan))
        V = vh.T  # orthogonal: right rotated by V, left by V^-T = V
        for store_U, store_W, store_s, vcols in ((jU_t, jW_t, js_t, V[:, :nt]), (jU_p, jW_p, js_p, V[:, nt:])):
            if vcols.shape[1]:
                store_U.append(PhiJ @ vcols)
                store_W.append(PsiJ @ vcols)
                store_s.append(np.full(vcols.shape[1], sg))

    def _cat(lst, n=dms.ndof):
        return np.hstack(lst) if lst else np.zeros((n, 0))

    JU_t, JW_t = _cat(jU_t), _cat(jW_t)
    Js_t = np.concatenate(js_t) if js_t else np.zeros(0)
    lay = StateLayout(dms, entries_t, Js_t)
    m = lay.m
    health = {"n_dampers": int(sq.size), "modes_in": int(cols.size), "jordan_in": int(dms.n_jordan if jordan else 0),
              "entries_passed_through": int(entries_p.size), "state_size": int(m)}
    prep = {"lay": lay, "entries_t": entries_t, "JU_t": JU_t, "JW_t": JW_t, "E2": None, "G": None,
            "Finv": None, "health": health}
    if m:
        t0 = time.perf_counter()
        Bur = lay.real(Bu, sq * matmul(C, JU_t) if Js_t.size else None, "u")
        Bwr = Bur if sym else lay.real(Bw, sq * matmul(C, JW_t) if Js_t.size else None, "w")
        del Bu, Bw
        E2 = Bwr.T @ Bur
        del Bur, Bwr
        Ec = lay.E.tocoo()
        E2[Ec.row, Ec.col] += Ec.data
        prep["E2"] = E2
        prep["G"], prep["Finv"] = pencil_matrix(E2, lay.F, out=shared_empty((m, m)) if shared else None)
        say(f"  state matrix of size {m} ({entries_t.size} touched entries, {entries_p.size} passed through) "
            f"and {'E2^-1 F' if prep['Finv'] is None else 'F^-1 E2'}: {time.perf_counter() - t0:.1f} s")
    else:
        health["orthogonality_error"] = 0.0
    JU_p, JW_p = _cat(jU_p), _cat(jW_p)
    Js_p = np.concatenate(js_p) if js_p else np.zeros(0)
    health.update(n_jordan=int(Js_p.size), n_jordan_touched=int(Js_t.size))
    prep.update(passed=entries_p, JU=JU_p, JW=JW_p, Js=Js_p)
    return prep


def _dampers_modes(dms: DampedModalSet, prep: dict, eig: list | None, rows: np.ndarray,
                   say=lambda line: None, mirror=None) -> dict:
    """:func:`_dampers_state`'s class finished from its ``dgeev`` ``eig`` (None when no
    state is touched): new eigenvalues and shapes on ``rows``. ``prep``'s matrices are
    released."""
    sym = dms.is_symmetric
    lay, health = prep["lay"], prep["health"]
    E2, prep["E2"] = prep["E2"], None
    if isinstance(E2, str):          # spilled by add_dampers(workers > 1)
        E2 = np.load(E2, allow_pickle=False)
    if eig is not None:
        lam_k, Xk, Yk, fac, h_pencil = pencil_vectors(E2, lay.F, sym, eig, prep["Finv"], say=say)
        del E2
        health.update(h_pencil)
        t0 = time.perf_counter()
        fill = None if mirror is None else mirror[0].fill(rows, mirror[1])
        U_new = _shapes_on_rows(dms.shapes, prep["JU_t"], rows, prep["entries_t"], lay, Xk, "u", fill=fill)
        U_new *= fac
        del Xk
        W_new = None
        if not sym:
            W_new = _shapes_on_rows(dms.left_shapes, prep["JW_t"], rows, prep["entries_t"], lay, Yk, "w", fill=fill)
            W_new *= fac
        del Yk
        say(f"  shapes on {rows.size} DOFs{'' if fill is None else f' ({fill[0].size} formed, the rest mirrored)'}: "
            f"{time.perf_counter() - t0:.1f} s")
    else:
        lam_k = np.zeros(0, complex)
        U_new = np.zeros((rows.size, 0), complex)
        W_new = None if sym else np.zeros((rows.size, 0), complex)
    health["modes_kept"] = int(lam_k.size + prep["passed"].size)
    return {"lam": lam_k, "U": U_new, "W": W_new, "passed": prep["passed"], "JU": prep["JU"], "JW": prep["JW"],
            "Js": prep["Js"], "health": health}


def _shapes_on_rows(S: np.ndarray, SJ: np.ndarray, rows: np.ndarray, entries: np.ndarray, lay: StateLayout,
                    X: np.ndarray, side: str, chunk: int = 2048, fill=None) -> np.ndarray:
    """``U_r X`` on the DOFs ``rows`` (``U_r`` the real basis of ``lay`` from the entry
    shapes ``S`` and Jordan shapes ``SJ``), formed in row blocks. With ``fill =
    (formed, other, source, factor)`` (positions in ``rows``, :meth:`_MirrorHalf.fill`)
    only the rows ``formed`` are formed; ``out[other] = factor * out[source]``."""
    out = np.empty((rows.size, X.shape[1]), complex)
    Xr, Xi = np.ascontiguousarray(X.real), np.ascontiguousarray(X.imag)   # once, not per row block
    at = np.arange(rows.size) if fill is None else fill[0]
    for r in range(0, at.size, chunk):
        pos = at[r:r + chunk]
        rc = rows[pos]
        B = lay.real(S[np.ix_(rc, entries)], SJ[rc] if SJ.shape[1] else None, side)
        out.real[pos] = B @ Xr
        out.imag[pos] = B @ Xi
    if fill is not None:
        _, other, source, factor = fill
        for r in range(0, other.size, chunk):
            out[other[r:r + chunk]] = factor[r:r + chunk, None] * out[source[r:r + chunk]]
    return out


class _MirrorHalf:
    """The dampers and kept rows of :func:`add_dampers` on one DOF of each mirror pair.

    ``C``, ``c``: the dampers merged per DOF (a DOF's coefficients summed: the same
    damping matrix ``C^T diag(c) C``), those on a DOF ``d <= perm[d]`` kept, a pair's
    coefficient doubled (its partner's term equals its own: ``u[perm d] = p sign[d]
    u[d]``, squared). ``row_fill``: the kept rows formed (``d <= perm[d]``) and the
    others' sources, :func:`mirror_fill`.
    """

    def __init__(self, C, c: np.ndarray, rows: np.ndarray, mirror, ndof: int):
        perm, sign = (np.asarray(a) for a in mirror)
        if perm.shape != (ndof,) or sign.shape != (ndof,) or not np.array_equal(np.sort(perm), np.arange(ndof)):
            raise ValueError(f"mirror must be (perm, sign), a permutation of the {ndof} DOFs and their signs")
        self.perm, self.sign = perm.astype(np.int64), sign.astype(float)
        Cs = sp.csr_matrix(C)
        Cs.eliminate_zeros()
        if np.any(np.diff(Cs.indptr) != 1) or np.any(Cs.data != 1.0):
            raise ValueError("mirror: the dampers must be selection rows (one DOF to ground per row, entry 1)")
        dof_all = Cs.indices.astype(np.int64)
        dof = np.unique(dof_all)
        c_dof = np.zeros(ndof)
        np.add.at(c_dof, dof_all, c)
        pd = self.perm[dof]
        scale = max(float(c_dof.max(initial=0.0)), np.finfo(float).tiny)
        if not np.array_equal(np.isin(pd, dof), np.ones(dof.size, bool)) or np.abs(
                c_dof[pd] - c_dof[dof]).max(initial=0.0) > 1e-12 * scale:
            raise ValueError("mirror: the dampers' DOFs and coefficients are not mapped onto themselves")
        rep = dof <= pd
        d_rep = dof[rep]
        weight = np.where(d_rep == self.perm[d_rep], 1.0, 2.0)
        self.C = sp.csr_matrix((np.ones(d_rep.size), (np.arange(d_rep.size), d_rep)), shape=(d_rep.size, ndof))
        self.c = c_dof[d_rep] * weight
        self.row_fill = mirror_fill(rows, (self.perm, self.sign), ndof, "mirror")

    def fill(self, rows: np.ndarray, parity: int):
        """``(formed, other, source, factor)`` for :func:`_shapes_on_rows` for a class of
        mirror parity ``parity``."""
        formed, other, source, sign = self.row_fill
        return formed, other, source, parity * sign


def _assemble_dampers(dms: DampedModalSet, parts: list, rows: np.ndarray, C, c, health: dict,
                      n_classes: int | None) -> DampedModalSet:
    """The parts' new and passed-through entries, ordered by ``|lambda|``, placed in one
    allocation per basis (each part's arrays freed once placed)."""
    sym = dms.is_symmetric
    lam = np.concatenate([np.concatenate([p["lam"], dms.eigenvalues[p["passed"]]]) for p in parts])
    order = np.argsort(np.abs(lam), kind="stable")
    pos = np.empty(lam.size, np.int64)
    pos[order] = np.arange(lam.size)
    U_out = np.empty((rows.size, lam.size), complex)
    W_out = None if sym else np.empty((rows.size, lam.size), complex)
    at = 0
    for p in parts:
        k, kp = p["lam"].size, p["passed"].size
        U_out[:, pos[at:at + k]] = p["U"]
        if not sym:
            W_out[:, pos[at:at + k]] = p["W"]
        p["U"] = p["W"] = None
        if kp:
            U_out[:, pos[at + k:at + k + kp]] = dms.shapes[np.ix_(rows, p["passed"])]
            if not sym:
                W_out[:, pos[at + k:at + k + kp]] = dms.left_shapes[np.ix_(rows, p["passed"])]
        at += k + kp
    JU_p = np.hstack([p["JU"] for p in parts])[rows]
    JW_p = np.hstack([p["JW"] for p in parts])[rows]
    Js_p = np.concatenate([p["Js"] for p in parts])
    health = dict(health, modes_kept=int(lam.size), n_real_eigenvalues=int(np.count_nonzero(lam.imag == 0)))
    if rows.size != dms.ndof:
        health["dofs_kept"] = int(rows.size)
    provenance = {"operation": "add_dampers", "n_dampers": int(c.size),
                  "c_sum_N_s_m": float(c.sum()), "c_min_N_s_m": float(c.min()) if c.size else None,
                  "c_max_N_s_m": float(c.max()) if c.size else None,
                  "dampers_fingerprint": fingerprint(C, c), "input": dms.provenance}
    if n_classes is not None:
        provenance["classes"] = n_classes
    attrs = dms.derived_attrs(provenance, health)
    fields = dict(coords=dms.coords, component=dms.component, mass_kg=dms.mass_kg, groups=dms.groups)
    if rows.size != dms.ndof:
        fields = subset_dof_fields(fields, rows, dms.ndof)
    return dms.replace(eigenvalues=lam[order], shapes=U_out, left_shapes=W_out,
                       jordan_shapes=JU_p, jordan_left_shapes=None if sym else JW_p, jordan_sigma=Js_p,
                       attrs=attrs, **fields)
