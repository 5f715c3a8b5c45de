"""Free-free modes of a homogeneous soil layer block (thesis Ch. 4, Sec. 5.4).

:func:`layer_modes` assembles the 4th-order staggered-grid W-AFDA operator of
:mod:`railvib.fdgrid`, splits it into the block's mirror-symmetry classes, finds every
mode with ``f <= f_max`` (the six rigid-body modes included) with right and left
eigenvectors, and returns them on the DOFs later stages use.

Kept DOFs (thesis Sec. 4.5: "it is enough to keep the displacement variables on the
surfaces of the domain"): for each of the six faces,

* the normal displacement nodes on the face (grid DOFs of the W-AFDA layout), and
* the two tangential displacements *at the face*, which the W-AFDA grid does not
  carry: they are extrapolated from the first four interior planes with Eq. 214,
  whose derivative term uses the free-surface relations (Eqs. 197-198), e.g.
  ``du/dz(0) = -dw/dx(0)``. These are marked in the group ``"virtual"`` and have
  ``mass_kg = 0``.

Interior DOFs are never coupled, fixed, damped or observed and are not stored. The
extrapolation ``E`` is linear, so displacements on the kept DOFs are ``E Phi eta``;
a force F applied at a kept point enters as ``(E Psi)^T F`` (consistent with the
virtual work of the interpolated displacement), so the stored left shapes are
``E Psi``.

Groups: ``face_x0``, ``face_x1``, ``face_y0``, ``face_y1``, ``face_z0`` (top, z = 0),
``face_z1`` (bottom, z = lz), each with all three components, and ``virtual``.
"""

from __future__ import annotations

import logging
import math
import time
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from railvib import eigen, fdgrid, stencils
from railvib.material import Material
from railvib.modalset import ModalSet
from railvib.progress import eta as progress_eta

log = logging.getLogger(__name__)

FACE_NAMES = ("face_x0", "face_x1", "face_y0", "face_y1", "face_z0", "face_z1")
SOLVER_OPTIONS = {"method", "dense_limit", "slice_modes", "workers"}
SCHEME_LABELS = {"w-afda": "W-AFDA (Kristek et al. 2002), 4th order staggered",
                 "sbp4": "staggered SBP (O'Reilly et al. 2017), 4th order, energy form"}
RIGID_TOL = 1e-9
"""A mode is rigid when omega^2 < RIGID_TOL * omega_max^2."""
HELD_FACES = {"face_y0": (0, 1, 2), "face_y1": (0, 1, 2), "face_x0": (0,)}
"""The ground's fixed boundary (Sec. 5.4) as face -> held components: the ends y = 0 and
y = L_y fixed, u_x = 0 on the symmetry plane x = 0. With ``held=True`` (``"sbp4"``
only) these DOFs are removed from a layer's FD problem, so every point of those faces
holds exactly (the Dirichlet conditions of the energy form) and no constraint rows
are needed for them later; the other faces stay free."""


HELD_ENDS = {"face_y0": (0, 1, 2), "face_y1": (0, 1, 2)}
"""The held faces of a block that does not touch the symmetry plane (the outer layer-1
block beside a trench, Sec. 8.3, :mod:`railvib.trench`): the fixed ends only."""


def held_faces(held) -> dict:
    """The face -> held components map of a ``held`` argument: False/None: none; True:
    :data:`HELD_FACES`; a mapping: itself (face names of :data:`FACE_NAMES`, components
    0, 1, 2)."""
    if held is None or held is False:
        return {}
    if held is True:
        return dict(HELD_FACES)
    faces = {str(k): tuple(int(c) for c in v) for k, v in dict(held).items()}
    bad = sorted(set(faces) - set(FACE_NAMES))
    if bad or any(not set(c) <= {0, 1, 2} for c in faces.values()):
        raise ValueError(f"held faces {faces} unknown; allowed: faces of {list(FACE_NAMES)}, components 0, 1, 2")
    return faces


def held_dofs(grid: fdgrid.Grid, held=True) -> np.ndarray:
    """Mask (ndof,) of the grid DOFs held by ``held`` (default :data:`HELD_FACES`; see
    :func:`held_faces`) (``"sbp4"`` grids only: the W-AFDA grid has no tangential DOFs
    on the faces)."""
    if grid.scheme != "sbp4":
        raise ValueError(f"held faces need the 'sbp4' scheme (every face DOF a grid DOF); got {grid.scheme!r}")
    xyz, comp = grid.coords()
    size = np.asarray(grid.size)
    tol = 1e-9 * max(size)
    mask = np.zeros(grid.ndof, bool)
    for name, comps in held_faces(held).items():
        a, side = divmod(FACE_NAMES.index(name), 2)
        on = np.abs(xyz[:, a] - side * size[a]) < tol
        mask |= on & np.isin(comp, comps)
    return mask


def _mirror_axes(faces: dict) -> tuple:
    """The axes whose mirror keeps the held faces ``faces``: both faces of the axis held
    with the same components, or neither."""
    return tuple(a for a in range(3)
                 if faces.get(FACE_NAMES[2 * a], ()) == faces.get(FACE_NAMES[2 * a + 1], ()))


def layer_classes(grid: fdgrid.Grid, held=False, symmetry: bool = True) -> list:
    """Symmetry-class bases of a layer block, free or with faces held (``held`` as in
    :func:`held_faces`).

    Free: the 8 mirror classes of :func:`railvib.fdgrid.symmetry_classes`. Held: the
    mirrors that keep the held faces (:data:`HELD_FACES`: the symmetry plane x = 0
    breaks the x mirror, so the 4 classes of the y and z mirrors; :data:`HELD_ENDS`:
    all 8), each without the columns on held DOFs (a mirror orbit is held or free as
    a whole). Returns ``[(parities, Q)]``.
    """
    faces = held_faces(held)
    if not faces:
        return fdgrid.symmetry_classes(grid) if symmetry else [((), sp.identity(grid.ndof, format="csc"))]
    mask = held_dofs(grid, faces)
    classes = (fdgrid.symmetry_classes(grid, axes=_mirror_axes(faces)) if symmetry
               else [((), sp.identity(grid.ndof, format="csc"))])
    out = []
    for parity, q in classes:
        q = sp.csc_matrix(q)
        touch = np.asarray(abs(q[np.flatnonzero(mask)]).sum(axis=0)).ravel() > 0
        free_part = np.asarray(abs(q[np.flatnonzero(~mask)]).sum(axis=0)).ravel()
        if np.any(free_part[touch] > 0):
            raise AssertionError("a mirror orbit mixes held and free DOFs")
        out.append((parity, q[:, np.flatnonzero(~touch)].tocsc()))
    return out


def _axis_ops(mats: dict, grid: fdgrid.Grid, comp: int) -> list:
    """Per-axis matrices, identity (on comp's points) where not given."""
    out = []
    for ax in range(3):
        if ax in mats:
            out.append(sp.csr_matrix(mats[ax]))
        else:
            npts = grid.field_shape(comp)[ax]
            out.append(sp.identity(npts, format="csr"))
    return out


def _sbp_face_operator(grid: fdgrid.Grid, held=False):
    """Kept face DOFs of an ``"sbp4"`` grid: every DOF on a face, each once.

    All three components have grid points on every face (the centre grids carry the
    end points), so the rows of ``E`` are unit selectors and no DOF is virtual. A DOF
    on an edge or corner belongs to several faces: ``face`` gives the first of them
    (in :data:`FACE_NAMES` order); :func:`face_groups` lists every face's DOFs. With
    ``held`` the held DOFs (:func:`held_dofs`, identically zero) are not kept.
    """
    xyz, comp = grid.coords()
    size = np.asarray(grid.size)
    on = np.column_stack([np.abs(xyz[:, a] - side * size[a]) < 1e-9 * max(size)
                          for a in range(3) for side in (0, 1)])
    keep_mask = on.any(axis=1)
    if held_faces(held):
        keep_mask &= ~held_dofs(grid, held)
    kept = np.flatnonzero(keep_mask)
    e = sp.csr_matrix((np.ones(kept.size), (np.arange(kept.size), kept)), shape=(kept.size, grid.ndof))
    face = np.argmax(on[kept], axis=1)
    return e, xyz[kept], comp[kept], np.zeros(kept.size, bool), face


def face_groups(grid: fdgrid.Grid, coords: np.ndarray, face: np.ndarray) -> dict[str, np.ndarray]:
    """Indices of the kept DOFs of each face (``FACE_NAMES``).

    W-AFDA: the DOFs :func:`face_operator` made for that face. SBP: every kept DOF in
    the face's plane, so edge and corner DOFs are in each face they lie on.
    """
    if grid.scheme != "sbp4":
        return {name: np.flatnonzero(face == j) for j, name in enumerate(FACE_NAMES)}
    size = np.asarray(grid.size)
    out = {}
    for j, name in enumerate(FACE_NAMES):
        a, side = divmod(j, 2)
        out[name] = np.flatnonzero(np.abs(coords[:, a] - side * size[a]) < 1e-9 * max(size))
    return out


def face_operator(grid: fdgrid.Grid, held=False):
    """The linear map from all DOFs to the kept face DOFs (without the held DOFs when
    ``held``, as in :func:`held_faces`; ``"sbp4"`` only).

    Returns
    -------
    E : csr, shape (n_kept, ndof)
    coords : ndarray (n_kept, 3), m
    component : ndarray (n_kept,)
    virtual : ndarray (n_kept,) bool
    face : ndarray (n_kept,) int, index into FACE_NAMES
    """
    if grid.scheme == "sbp4":
        return _sbp_face_operator(grid, held)
    if held_faces(held):
        held_dofs(grid, held)   # raises: W-AFDA cannot hold its faces' tangential DOFs
    off = grid.offsets()
    ndof = grid.ndof
    blocks, coords, comps, virt, faces = [], [], [], [], []
    for a in range(3):
        n_a, h_a, l_a = grid.cells[a], grid.spacing[a], grid.size[a]
        for side in (0, 1):
            face_id = 2 * a + side
            sel = sp.csr_matrix(([1.0], ([0], [0 if side == 0 else n_a])), shape=(1, n_a + 1))
            for c in range(3):
                if c == a:   # normal displacement: a grid DOF on the face
                    ops = {a: sel}
                    pieces = {c: fdgrid.kron3(*_axis_ops(ops, grid, c))}
                    is_virtual = False
                else:        # tangential displacement extrapolated by Eq. 214
                    x_rows, y_diag = stencils.extrapolate_to_faces(n_a, h_a)
                    ops_c = {a: x_rows[side]}
                    d_all = stencils.centre_to_all_nodes_plain(grid.cells[c], grid.spacing[c])
                    # du_c/dx_a(face) = -du_a/dx_c(face)  (shear stress free, Eqs. 197-198)
                    ops_a = {a: -y_diag[side, side] * sel, c: d_all}
                    pieces = {c: fdgrid.kron3(*_axis_ops(ops_c, grid, c)),
                              a: _kron_other(ops_a, grid, field=a, target=c)}
                    is_virtual = True
                nrow = next(iter(pieces.values())).shape[0]
                row = sp.hstack([pieces.get(f, sp.csr_matrix((nrow, off[f + 1] - off[f]))) for f in range(3)],
                                format="csr")
                blocks.append(row)
                pts = [grid.axis_points(c, ax) for ax in range(3)]
                pts[a] = np.array([0.0 if side == 0 else l_a])
                g = np.meshgrid(*pts, indexing="ij")
                coords.append(np.column_stack([x.ravel() for x in g]))
                comps.append(np.full(nrow, c, dtype=np.int8))
                virt.append(np.full(nrow, is_virtual))
                faces.append(np.full(nrow, face_id))
    e = sp.vstack(blocks, format="csr")
    assert e.shape[1] == ndof
    return e, np.vstack(coords), np.concatenate(comps), np.concatenate(virt), np.concatenate(faces)


def _kron_other(ops: dict, grid: fdgrid.Grid, field: int, target: int) -> sp.csr_matrix:
    """Kronecker operator acting on component ``field`` producing points of ``target``.

    Axes not in ``ops`` are shared centre axes (identity).
    """
    mats = []
    for ax in range(3):
        if ax in ops:
            mats.append(sp.csr_matrix(ops[ax]))
        else:
            mats.append(sp.identity(grid.field_shape(field)[ax], format="csr"))
    return fdgrid.kron3(*mats)


def layer_modes(*, size_m, spacing_m, material: Material, f_max_hz: float, solver: dict | None = None,
                symmetry: bool = True, progress=None, scheme: str = "w-afda", held=False,
                enrichment=None) -> ModalSet:
    """Modes of a homogeneous block by 4th-order staggered finite differences: free-free,
    or with the ground's fixed ends and symmetry plane held (``held``); optionally
    enriched with residual-flexibility vectors (``enrichment``). For ``"sbp4"`` the set
    is symmetric (``left_shapes`` None: the left shapes are the right ones).

    The one layer eigen pipeline: grid, matrices, face operator, symmetry classes; per
    class the band modes (:func:`class_band`) and, with ``enrichment``, its Ritz pairs;
    the classes' modes merged in ascending order on the kept DOFs.

    Parameters
    ----------
    size_m : (lx, ly, lz)
        Block dimensions in m; the block occupies [0, lx] x [0, ly] x [0, lz],
        z = 0 being its top face, z downwards.
    spacing_m : (hx, hy, hz)
        Requested cell sizes in m. Where a spacing does not divide its size, the
        nearest number of cells is used; the spacing actually used is recorded in
        ``attrs["health"]["spacing_used_m"]``.
    material : railvib.material.Material
        Young's modulus, Poisson's ratio and density (its damping is not used here).
    f_max_hz : float
        Highest natural frequency of the band kept, in Hz.
    solver : dict, optional
        ``method`` ("auto", "dense", "slices"), ``dense_limit`` (largest class solved
        densely, default 3000), ``slice_modes`` (eigenvalues per slice, default 400),
        ``workers`` (symmetry classes solved in parallel processes, each with one BLAS
        thread; default 1).
    symmetry : bool
        Split the problem into the 8 mirror-symmetry classes of the block (exact for a
        homogeneous block; 8 small problems instead of one large one).
    progress : callable(str), optional
        Receives progress lines (per class and per slice); defaults to logging.
    scheme : str
        ``"w-afda"`` (the thesis' scheme) or ``"sbp4"`` (symmetric energy form,
        :mod:`railvib.fdgrid`); for ``"sbp4"`` the left shapes equal the right ones and
        every face DOF is a grid DOF.
    held : bool or mapping
        Hold the faces of :data:`HELD_FACES` (True) or of a face -> components map
        (:func:`held_faces`) at every point (``"sbp4"`` only): those DOFs leave the
        problem (and the kept DOFs), the block has no rigid modes.
    enrichment : railvib.enrich.Enrichment, optional
        Residual-flexibility enrichment at the constraint points (see
        :mod:`railvib.enrich`); None for the band modes only.

    Returns
    -------
    ModalSet
        Modes ascending, right shapes and left shapes on the kept face DOFs (see module
        docstring), ``mass_kg`` of the kept DOFs. Without enrichment the modes with
        ``freq_hz <= f_max_hz``; with it these (identical) plus the enrichment Ritz
        pairs (typically above ``f_max_hz``), listed in ``attrs["enrichment"]["mode_index"]``.

    Raises
    ------
    ValueError
        For a bad band, solver option, scheme or enrichment.
    """
    if not isinstance(material, Material):
        raise TypeError(f"material must be a railvib.material.Material; got {type(material).__name__}")
    f_max = float(f_max_hz)
    if not (math.isfinite(f_max) and f_max > 0):
        raise ValueError(f"f_max_hz must be positive and finite; got {f_max_hz!r}")
    solver = dict(solver or {})
    unknown = set(solver) - SOLVER_OPTIONS
    if unknown:
        raise ValueError(f"unknown solver option(s) {sorted(unknown)}; allowed: {sorted(SOLVER_OPTIONS)}")
    if int(solver.get("workers", 1)) < 1:
        raise ValueError(f"solver workers must be a positive integer; got {solver['workers']}")
    fdgrid.check_scheme(scheme)
    say = progress or log.info
    t_start = time.perf_counter()
    grid = fdgrid.Grid.from_size(size_m, spacing_m, scheme=scheme)
    k, m = fdgrid.system_matrices(grid, material)
    e_op, kept_xyz, kept_comp, virtual, face = face_operator(grid, held)
    lam_max = (2 * math.pi * f_max) ** 2
    enricher = None if enrichment is None else enrichment.prepare(
        face=face, kept_xyz=kept_xyz, kept_comp=kept_comp, e_op=e_op, held=held, f_max_hz=f_max)
    classes = layer_classes(grid, held, symmetry)
    say(("enriched " if enricher else "") + f"layer {grid.size} m, cells {grid.cells}, {grid.ndof} DOFs"
        + (f" ({int(held_dofs(grid, held).sum())} held)" if held_faces(held) else "")
        + f", {len(classes)} symmetry classes, modes to {f_max} Hz"
        + (f", {enricher.describe()}" if enricher else ""))
    workers = int(solver.get("workers", 1))
    live = say if workers <= 1 else None        # worker processes return their lines with the class
    need_left = grid.scheme != "sbp4"           # sbp4: the left shapes are the right ones
    jobs = [ClassJob(i, len(classes), parity, q, k, m, e_op, lam_max, solver, enricher, need_left, live)
            for i, (parity, q) in enumerate(classes)]
    results = []
    for res in run_classes(jobs, workers):
        for line in res["lines"]:
            say(line)
        results.append(res)
        say(f"class {res['i'] + 1}/{len(classes)} parity {res['parity']}: {res['n']} DOFs, "
            f"{res['lam'][0].size} modes ({res['band_health']['method']}), {res['band_seconds']:.1f} s; "
            f"{len(results)} of {len(classes)} classes done, {progress_eta(t_start, len(results) / len(classes))}")
    lams, phis, psis, is_enr, class_info, enr_info = [], [], [], [], [], []
    max_imag, biorth = 0.0, 0.0
    t_band = t_enr = 0.0
    for res in sorted(results, key=lambda r: r["i"]):
        band_h = res["band_health"]
        t_band += res["band_seconds"]
        t_enr += res["enrichment_seconds"]
        max_imag = max(max_imag, band_h["max_rel_imag"])
        biorth = max(biorth, band_h["biorth_error"])
        class_info.append(dict(parity=list(res["parity"]), n=res["n"], modes=int(res["lam"][0].size),
                               method=band_h["method"], seconds=round(res["band_seconds"], 3)))
        if res["enrichment_health"] is not None:
            enr_info.append(dict(parity=list(res["parity"]), **res["enrichment_health"]))
        lams += res["lam"]
        phis += res["phi"]
        psis += res["psi"]
        is_enr += [np.full(lam.size, j > 0) for j, lam in enumerate(res["lam"])]
        res["phi"] = res["psi"] = None
    del results                # the class blocks are now held by phis and psis only
    lam = np.concatenate(lams)
    enr_mask = np.concatenate(is_enr)
    order = np.argsort(lam, kind="stable")
    lam, enr_mask = lam[order], enr_mask[order]
    shapes = place_columns(phis, order)
    # sbp4: the left shapes are the right ones; stored as None (ModalSet's symmetric
    # set), so that the stages after this use their symmetric paths
    left = place_columns(psis, order) if need_left else None
    rigid = (np.abs(lam) < RIGID_TOL * lam_max) & ~enr_mask
    freq_hz = np.sqrt(np.clip(lam, 0.0, None)) / (2 * math.pi)
    freq_hz[rigid] = 0.0
    seconds = time.perf_counter() - t_start
    health = dict(
        ndof=grid.ndof, cells=list(grid.cells), spacing_used_m=list(grid.spacing), size_m=list(grid.size),
        modes_kept=int(lam.size), rigid_modes=int(rigid.sum()), kept_dofs=int(e_op.shape[0]),
        asymmetry=fdgrid.asymmetry(k, m), max_rel_imag=max_imag, biorth_error=biorth,
        min_points_per_s_wavelength=material.shear_wave_speed_m_s / (f_max * max(grid.spacing)),
        total_mass_kg=float(m[: grid.offsets()[1]].sum()), classes=class_info,
        held_faces={f: list(c) for f, c in held_faces(held).items()},
        held_dofs=int(held_dofs(grid, held).sum()) if held_faces(held) else 0,
        seconds=round(seconds, 3))
    provenance = dict(stage="layer_eigen", scheme=SCHEME_LABELS[grid.scheme], fd_scheme=grid.scheme,
                      size_m=[float(s) for s in size_m], spacing_m=[float(h) for h in spacing_m],
                      youngs_modulus_pa=material.youngs_modulus_pa, poisson_ratio=material.poisson_ratio,
                      density_kg_m3=material.density_kg_m3, f_max_hz=f_max, solver=solver,
                      symmetry=bool(symmetry), held=bool(held_faces(held)))
    attrs = dict(provenance=provenance, health=health)
    if enricher is None:
        say(f"done: {lam.size} modes ({int(rigid.sum())} rigid), asymmetry {health['asymmetry']:.3f}, "
            f"max |Im| {max_imag:.2e}, bi-orthogonality error {biorth:.2e}, {health['seconds']:.1f} s")
    else:
        health.update(enricher.health(enr_info, freq_hz[enr_mask], band_biorth_error=biorth),
                      n_band=int((~enr_mask).sum()),
                      band_seconds=round(t_band, 3), enrichment_seconds=round(t_enr, 3))
        provenance["enrichment"] = enricher.provenance()
        attrs["enrichment"] = dict(mode_index=np.flatnonzero(enr_mask).tolist())
        say(f"done: {int((~enr_mask).sum())} band + {int(enr_mask.sum())} enrichment modes (lowest enrichment "
            f"{health['enrichment_min_freq_hz'] or 0:.1f} Hz), band {t_band:.1f} s and enrichment {t_enr:.1f} s "
            f"summed over the classes, {seconds:.1f} s wall")
    mass_kept = kept_mass(e_op, m, virtual)
    groups = face_groups(grid, kept_xyz, face)
    groups["virtual"] = np.flatnonzero(virtual)
    return ModalSet(freq_hz=freq_hz, shapes=shapes, left_shapes=left, coords=kept_xyz, component=kept_comp,
                    groups=groups, mass_kg=mass_kept, attrs=attrs)


def place_columns(blocks: list, order: np.ndarray) -> np.ndarray:
    """``np.hstack(blocks)[:, order]`` in one allocation; the list's blocks are released
    (set to None) as they are placed, so the peak is about one copy, not three."""
    n = sum(b.shape[1] for b in blocks)
    rows = blocks[0].shape[0] if blocks else 0
    pos = np.empty(n, np.int64)
    pos[order] = np.arange(n)
    out = np.empty((rows, n), dtype=np.result_type(*blocks) if blocks else float)
    at = 0
    for j, b in enumerate(blocks):
        out[:, pos[at:at + b.shape[1]]] = b
        at += b.shape[1]
        blocks[j] = None
    return out


def class_band(q, k, m, lam_max, solver: dict | None = None, progress=None):
    """Band modes of one symmetry class in the class coordinates.

    Parameters
    ----------
    q : sparse (ndof, n_c)
        Orthonormal class basis (:func:`railvib.fdgrid.symmetry_classes`).
    k : csr (ndof, ndof), N/m; m : ndarray (ndof,), kg
        Full-grid stiffness and lumped mass (:func:`railvib.fdgrid.system_matrices`).
    lam_max : float
        Upper end of the band, omega_max^2 in rad^2/s^2.
    solver : dict, optional
        As in :func:`layer_modes`.
    progress : callable(str), optional

    Returns
    -------
    kc : csr (n_c, n_c), N/m
        ``Q^T K Q``.
    mc : ndarray (n_c,), kg
        Diagonal of ``Q^T M Q`` (diagonal: M is constant on each mirror orbit).
    band : railvib.eigen.BandModes
        Eigenpairs of ``mc^-1 kc`` (``left.T @ right = I``).
    psi_c : ndarray (n_c, k)
        Left vectors of the pencil (kc, mc): ``band.left / mc``, so that
        ``psi_c^T mc right = I`` and ``psi_c^T kc right = diag(eigenvalues)``; the
        full-grid left vectors are ``q @ psi_c``, the right ones ``q @ band.right``.
    """
    solver = solver or {}
    kc = (q.T @ k @ q).tocsr()
    mc = np.asarray((q.T @ sp.diags(m) @ q).diagonal()).ravel()
    if symmetric_matrix(kc):
        # symmetric pencil: solve D kc D v = lam v, D = mc^-1/2; right = D v, and the
        # left vectors of (kc, mc) (psi^T mc right = I) equal the right ones
        d = 1.0 / np.sqrt(mc)
        a_s = (sp.diags(d) @ kc @ sp.diags(d)).tocsr()
        a_s = ((a_s + a_s.T) * 0.5).tocsr()
        band = eigen.band_modes_symmetric(a_s, lam_max, method=solver.get("method", "auto"),
                                          dense_limit=int(solver.get("dense_limit", 3000)),
                                          slice_modes=int(solver.get("slice_modes", 400)), progress=progress)
        right = band.right * d[:, None]
        band = eigen.BandModes(band.eigenvalues, right, right * mc[:, None], band.health, band.imag)
        return kc, mc, band, right
    a = (sp.diags(1.0 / mc) @ kc).tocsr()
    band = eigen.band_modes(a, lam_max, method=solver.get("method", "auto"),
                            dense_limit=int(solver.get("dense_limit", 3000)),
                            slice_modes=int(solver.get("slice_modes", 400)),
                            progress=progress)
    return kc, mc, band, band.left / mc[:, None]


def grid_band(grid: fdgrid.Grid, k, m, lam_max: float, solver: dict | None = None, held=False):
    """Right and left band vectors of a block on ALL its grid DOFs, class by class.

    For checks on small blocks (interior DOFs included): ``phi`` (ndof, k) and ``psi``
    (ndof, k) with ``psi^T M phi = I``, eigenvalues ``<= lam_max`` (rad^2/s^2) in class
    order (not sorted). ``solver`` as in :func:`layer_modes` (default dense); ``held``
    as there (the held DOFs' rows are zero).
    """
    phis, psis = [], []
    for _, q in layer_classes(grid, held):
        _, _, band, psi_c = class_band(q, k, m, lam_max, solver or dict(method="dense"))
        phis.append(q @ band.right)
        psis.append(q @ psi_c)
    return np.hstack(phis), np.hstack(psis)


def symmetric_matrix(k: sp.spmatrix, rtol: float = 1e-12) -> bool:
    """True when ``k`` equals its transpose to ``rtol`` of its largest entry."""
    diff = abs(k - k.T)
    return bool(diff.nnz == 0 or diff.max() <= rtol * abs(k).max())


class ClassJob(NamedTuple):
    """One symmetry class of :func:`layer_modes` (a job of :func:`run_classes`)."""

    i: int
    n_classes: int
    parity: tuple
    q: sp.csc_matrix                # class basis (ndof, n_c)
    k: sp.csr_matrix                # full-grid stiffness (ndof, ndof), N/m
    m: np.ndarray                   # lumped mass (ndof,), kg
    e_op: sp.csr_matrix             # face operator (n_kept, ndof)
    lam_max: float                  # band top omega_max^2, rad^2/s^2
    solver: dict
    enricher: object                # railvib.enrich.LayerEnrichment or None
    need_left: bool                 # form the left shapes (False: symmetric set)
    live: object                    # callable(str) for progress lines as they come, or None


def solve_class(job: ClassJob) -> dict:
    """Band modes (and, with an enricher, its Ritz pairs) of one symmetry class, on the
    kept DOFs. Progress lines go to ``job.live``, else they are returned in ``lines``.

    Returns a dict: ``i``, ``parity``, ``n`` (class size), ``lam`` (list of eigenvalue
    arrays: the band, then the enrichment if any, rad^2/s^2), ``phi`` and ``psi`` (the
    matching right and left shapes on the kept DOFs; ``psi`` empty without
    ``need_left``), ``band_health``, ``enrichment_health`` (None without enricher),
    ``band_seconds``, ``enrichment_seconds``, ``lines``.
    """
    lines = []
    emit = job.live or lines.append
    tc = time.perf_counter()
    kc, mc, band, psi_c = class_band(job.q, job.k, job.m, job.lam_max, job.solver,
                                     progress=lambda line: emit(f"class {job.i + 1}: {line}"))
    t_band = time.perf_counter() - tc
    q, e_op = job.q, job.e_op
    lam, phi, psi = [band.eigenvalues], [e_op @ (q @ band.right)], []
    if job.need_left:
        psi.append(phi[0] if psi_c is band.right else e_op @ (q @ psi_c))
    enr_health, t_enr = None, 0.0
    if job.enricher is not None:
        te = time.perf_counter()
        enr = job.enricher.enrich_class(q, kc, mc, band, psi_c, job.lam_max, emit,
                                        index=job.i, n_classes=job.n_classes)
        lam.append(enr["lam"])
        phi.append(e_op @ (q @ enr["x"]))
        if job.need_left:
            psi.append(phi[1] if enr["y"] is enr["x"] else e_op @ (q @ enr["y"]))
        enr_health, t_enr = enr["health"], time.perf_counter() - te
    return dict(i=job.i, parity=job.parity, n=int(q.shape[1]), lam=lam, phi=phi, psi=psi,
                band_health=band.health, enrichment_health=enr_health, band_seconds=t_band,
                enrichment_seconds=t_enr, lines=lines)


def run_classes(jobs, workers: int, solve=None):
    """Solve the classes in order, or in ``workers`` processes with one BLAS thread each.

    ``solve(job)`` (default :func:`solve_class`) must be a module-level function; the
    results are yielded as they complete (in order when ``workers <= 1``).
    """
    solve = solve or solve_class
    if workers <= 1 or len(jobs) <= 1:
        for job in jobs:
            yield solve(job)
        return
    import concurrent.futures as cf
    import multiprocessing as mp

    # fork: the workers start with the parent's modules loaded; each limits its BLAS
    # to one thread (two workers with two threads each on two cores thrash).
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("fork")) as pool:
        futures = [pool.submit(_one_thread, solve, job) for job in jobs]
        for fut in cf.as_completed(futures):
            yield fut.result()


def _one_thread(solve, job):
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        return solve(job)


def kept_mass(e_op: sp.csr_matrix, m: np.ndarray, virtual: np.ndarray) -> np.ndarray:
    """Nodal mass of the kept grid DOFs (their rows of E are unit selectors)."""
    sel = e_op.copy()
    sel.data[:] = 1.0
    out = np.asarray(sel @ m).ravel()
    out[virtual] = 0.0
    return out
