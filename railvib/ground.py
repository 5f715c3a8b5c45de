"""The layered ground model by modal coupling (thesis Sec. 5.4, Figures 5-8 to 5-12).

Geometry of the chain, on the modal sets of free-free layer blocks
(:func:`railvib.soil.layer_modes`):

1. :func:`place_layer` moves a layer block to its depth (z grows downwards from the
   ground surface at z = 0) and names its groups after the layer.
2. :func:`interface_constraints` pairs the bottom face of one layer with the top face
   of the next: the normal (w) DOFs and the two extrapolated tangential DOFs at the
   same points; optionally every ``stride``-th point only (Sec. 3.10: fewer
   constraints than retained modes).
3. :func:`fixing_constraints` selects the DOFs fixed by Sec. 5.4: every component
   on the faces y = 0 and y = L_y, and the normal component on the symmetry plane
   x = 0.
4. :func:`boundary_dampers` gives Lysmer-type local dampers (Sec. 3.9-3.10) on the
   bottom z = L_z and the far side x = L_x: ``c_n = rho V_P A`` normal to the face,
   ``c_t = rho V_S A`` along it, A the tributary area of the face point.
5. :func:`surface_points` picks the ground-surface DOFs nearest to given points
   (receivers, track-ground interface).
6. :func:`y_mirror_classes` gives the parity of every mode about the mid-plane
   y = L_y / 2 when the rows to impose are mirror-invariant, so that the coupling,
   fixing and damping problems split into an even and an odd one
   (:mod:`railvib.mirror`; the ground keeps this symmetry until the track is added).

The modal operations themselves (couple, fix, damp, add_dampers) live in
:mod:`railvib.modal`; this module only builds their matrices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from railvib import mirror
from railvib.lattice import LATTICE_TIE_TOL_M, thin_points
from railvib.material import Material
from railvib.modalset import ModalSet


@dataclass(frozen=True)
class SoilLayer:
    """A homogeneous soil layer of the ground.

    Parameters
    ----------
    thickness_m : float
        Layer thickness in m.
    material : railvib.material.Material
        Its material (E, nu, rho; wave speeds).
    """

    thickness_m: float
    material: Material


def place_layer(ms: ModalSet, depth_m: float, name: str, x0_m: float = 0.0) -> ModalSet:
    """The layer's modes with z shifted by ``depth_m`` (and x by ``x0_m``: a layer-1
    block beside a trench, :mod:`railvib.trench`) and groups prefixed ``name:``.

    Bare face names are kept too so that :func:`railvib.modal.couple` merges them.
    """
    coords = ms.coords.copy()
    coords[:, 2] += depth_m
    coords[:, 0] += x0_m
    groups = dict(ms.groups)
    groups.update({f"{name}:{k}": v for k, v in ms.groups.items() if ":" not in k})
    attrs = dict(ms.attrs)
    attrs["layer"] = dict(name=name, depth_m=float(depth_m))
    if x0_m:
        attrs["layer"]["x0_m"] = float(x0_m)
    return ms.replace(coords=coords, groups=groups, attrs=attrs)


def _keys(coords: np.ndarray, comp: np.ndarray, tol: float) -> np.ndarray:
    q = np.round(coords / tol).astype(np.int64)
    return np.column_stack([q, comp.astype(np.int64)])


def match_dofs(coords_a, comp_a, coords_b, comp_b, tol: float = 1e-6):
    """Indices (ia, ib) of DOFs of a and b at the same point (within tol m) and component."""
    ka = _keys(np.asarray(coords_a), np.asarray(comp_a), tol)
    kb = _keys(np.asarray(coords_b), np.asarray(comp_b), tol)
    index_b = {tuple(row): i for i, row in enumerate(kb)}
    ia, ib = [], []
    for i, row in enumerate(ka):
        j = index_b.get(tuple(row))
        if j is not None:
            ia.append(i)
            ib.append(j)
    return np.asarray(ia, dtype=np.int64), np.asarray(ib, dtype=np.int64)


def interface_constraints(upper: ModalSet, lower: ModalSet, *, spacing_m: float | None = None):
    """Selection matrices ``Ca``, ``Cb`` with ``Ca u_upper = Cb u_lower`` at the interface.

    Pairs the DOFs of ``upper``'s group ``face_z1`` (bottom) and ``lower``'s
    ``face_z0`` (top) at equal points and components (both blocks share the in-plane
    grid). With ``spacing_m`` only the reduced point set of :func:`thin_points` is
    constrained (thesis Sec. 3.10: fewer constraints than retained modes).

    Returns
    -------
    Ca : csr (n_c, upper.ndof), Cb : csr (n_c, lower.ndof)
    """
    ia_face = upper.group("face_z1")
    ib_face = lower.group("face_z0")
    ia, ib = match_dofs(upper.coords[ia_face], upper.component[ia_face],
                        lower.coords[ib_face], lower.component[ib_face])
    if ia.size == 0:
        raise ValueError("the layers share no interface points: their in-plane grids or depths differ")
    ia, ib = ia_face[ia], ib_face[ib]
    keep = thin_points(upper.coords[ia], upper.component[ia], (0, 1), spacing_m, LATTICE_TIE_TOL_M)
    ia, ib = ia[keep], ib[keep]
    n = ia.size
    rows = np.arange(n)
    ca = sp.csr_matrix((np.ones(n), (rows, ia)), shape=(n, upper.ndof))
    cb = sp.csr_matrix((np.ones(n), (rows, ib)), shape=(n, lower.ndof))
    return ca, cb


def fixing_constraints(ms: ModalSet, *, size_y_m: float, spacing_m: float | None = None,
                       tol: float = 1e-6) -> sp.csr_matrix:
    """Rows selecting the DOFs fixed in Sec. 5.4.

    Every component on the faces y = 0 and y = ``size_y_m``, and the x component on
    the symmetry plane x = 0; with ``spacing_m``, only the reduced point set of
    :func:`thin_points` on each face (Sec. 3.10).
    """
    x, y = ms.coords[:, 0], ms.coords[:, 1]
    parts = []
    # lattices per layer block (groups "<layer>:face_*"), so that the points are those
    # a single block's enrichment was built for (railvib.enrich.load_points)
    layer_names = sorted({k.split(":")[-2] for k in ms.groups if k.count(":") >= 1 and k.endswith(":face_y0")})
    blocks = [ms.group(f"{n}:face_y0").tolist() + ms.group(f"{n}:face_y1").tolist() + ms.group(f"{n}:face_x0").tolist()
              for n in layer_names] or [np.arange(ms.ndof)]
    for block in blocks:
        block = np.unique(np.asarray(block, dtype=np.int64))
        for mask, axes in (((np.abs(y[block]) < tol), (0, 2)), ((np.abs(y[block] - size_y_m) < tol), (0, 2)),
                           (((np.abs(x[block]) < tol) & (ms.component[block] == 0)), (1, 2))):
            idx = block[mask]
            parts.append(idx[thin_points(ms.coords[idx], ms.component[idx], axes, spacing_m, LATTICE_TIE_TOL_M)])
    idx = np.unique(np.concatenate(parts))
    return sp.csr_matrix((np.ones(idx.size), (np.arange(idx.size), idx)), shape=(idx.size, ms.ndof))


def tributary_area(coords: np.ndarray, axis: int, bounds: tuple, spacing: tuple) -> np.ndarray:
    """Tributary area in m^2 of points on a face normal to ``axis``.

    ``spacing`` holds the grid spacing of the two in-face directions (in axis order);
    a point on a face edge (coordinate 0 or the extent) gets half the width in that
    direction.
    """
    dirs = [a for a in range(3) if a != axis]
    area = np.ones(coords.shape[0])
    for d, h in zip(dirs, spacing):
        w = np.full(coords.shape[0], h)
        on_edge = (np.abs(coords[:, d] - bounds[d][0]) < 1e-6) | (np.abs(coords[:, d] - bounds[d][1]) < 1e-6)
        w[on_edge] *= 0.5
        area *= w
    return area


def sbp_face_area(coords: np.ndarray, component: np.ndarray, axis: int, bounds: tuple, cells: tuple) -> np.ndarray:
    """Face quadrature weights in m^2 of ``"sbp4"`` DOFs on a face normal to ``axis``.

    The product, over the two in-face directions, of the 1-D SBP norm of the grid the
    DOF's component lives on along that direction (the nodes ``H+`` along its own axis,
    the centres with end points ``H-`` along the others; :mod:`railvib.sbp`). They are
    the boundary quadrature of the energy form, so a traction ``t`` on the face enters
    as ``w t`` at its DOFs and the weights of each component sum to the face's area.

    Parameters
    ----------
    coords : (n, 3) m; component : (n,) 0, 1, 2
    axis : the face normal (0, 1, 2)
    bounds : ((x0, x1), (y0, y1), (z0, z1)) m, the block's extent in each direction
    cells : (nx, ny, nz), the block's cells in each direction
    """
    from railvib import sbp

    area = np.ones(coords.shape[0])
    for d in (a for a in range(3) if a != axis):
        lo, hi = bounds[d]
        ops = sbp.operators(int(cells[d]), (hi - lo) / int(cells[d]))
        for on_nodes in (True, False):
            sel = (component == d) if on_nodes else (component != d)
            pts, w = (ops.nodes_m, ops.h_nodes_m) if on_nodes else (ops.centres_m, ops.h_centres_m)
            x = coords[sel, d] - lo
            j = np.abs(x[:, None] - pts[None, :]).argmin(axis=1)
            if np.any(np.abs(pts[j] - x) > 1e-6 * max(hi - lo, 1.0)):
                raise ValueError(f"face DOFs off the sbp4 grid along {'xyz'[d]} ({cells[d]} cells on "
                                 f"[{lo}, {hi}] m)")
            area[sel] *= w[j]
    return area


def boundary_dampers(ms: ModalSet, layers: list[tuple[str, SoilLayer]], *, size_x_m: float,
                     size_y_m: float, spacing_xy_m, nz_cells: int, faces=("bottom", "far_side"),
                     scheme: str = "w-afda"):
    """Lysmer-type local dampers (Sec. 3.9, 3.10) on the absorbing faces.

    Parameters
    ----------
    ms : ModalSet
        The coupled ground (groups ``<layer>:face_x1`` and, for the last layer,
        ``<layer>:face_z1``).
    layers : list of (name, SoilLayer), top to bottom
    size_x_m, size_y_m : plan extent in m
    spacing_xy_m : float or (hx, hy)
        In-plane grid spacings actually used, m (one float when hx = hy). The grid rounds
        each plan direction separately (e.g. 25 / 0.65 -> 38 cells of 0.658 m but
        50.05 / 0.65 -> 77 cells of 0.65 m), so hx and hy may differ.
    nz_cells : cells through each layer's thickness
    faces : which of "bottom" (z = L_z) and "far_side" (x = L_x) to damp
    scheme : "w-afda" or "sbp4"
        The layers' FD scheme. ``"w-afda"``: each damper acts on its DOF's tributary
        area (half a cell at a face edge), and a DOF on both faces is damped once, by
        the larger. ``"sbp4"``: the SBP face quadrature (:func:`sbp_face_area`), and a
        DOF on both faces gets both faces' dampers (both tractions act on an edge).

    Returns
    -------
    C : csr (n_d, ms.ndof)
        Selection of the damped DOFs (each a damper to ground).
    c : ndarray (n_d,)
        Damper coefficients in N s/m: ``rho V_P A`` normal to the face, ``rho V_S A``
        tangential.
    """
    depth = 0.0
    tops = []
    for name, mat in layers:
        tops.append(depth)
        depth += mat.thickness_m
    idx_all, c_all = [], []
    if scheme not in ("w-afda", "sbp4"):
        raise ValueError(f"scheme must be 'w-afda' or 'sbp4'; got {scheme!r}")
    hx, hy = np.broadcast_to(np.asarray(spacing_xy_m, dtype=float), (2,))
    cells_xy = (int(round(size_x_m / hx)), int(round(size_y_m / hy)))
    for (name, mat), top in zip(layers, tops):
        hz = mat.thickness_m / nz_cells
        m = mat.material
        rho, vp, vs = m.density_kg_m3, m.p_wave_speed_m_s, m.shear_wave_speed_m_s
        layer_bounds = ((0.0, size_x_m), (0.0, size_y_m), (top, top + mat.thickness_m))
        damped = []     # (group, normal axis, in-face spacings), far side first
        if "far_side" in faces:
            damped.append((f"{name}:face_x1", 0, (hy, hz)))
        if "bottom" in faces and name == layers[-1][0]:
            damped.append((f"{name}:face_z1", 2, (hx, hy)))
        for group, normal, spacing in damped:
            idx = ms.group(group)
            if scheme == "sbp4":
                area = sbp_face_area(ms.coords[idx], ms.component[idx], normal, layer_bounds,
                                     (*cells_xy, nz_cells))
            else:
                area = tributary_area(ms.coords[idx], normal, layer_bounds, spacing)
            idx_all.append(idx)
            c_all.append(np.where(ms.component[idx] == normal, rho * vp, rho * vs) * area)
    idx = np.concatenate(idx_all)
    c = np.concatenate(c_all)
    if scheme == "sbp4":    # an edge DOF on both faces gets both faces' dampers
        idx, inverse = np.unique(idx, return_inverse=True)
        c = np.bincount(inverse, weights=c, minlength=idx.size)
    else:                   # an edge DOF on both faces (x = L_x, z = L_z) is damped once, by the larger area
        uniq, first = np.unique(idx, return_index=True)
        idx, c = idx[first], c[first]
    return sp.csr_matrix((np.ones(idx.size), (np.arange(idx.size), idx)), shape=(idx.size, ms.ndof)), c


def surface_points(ms: ModalSet, points_xy_m: np.ndarray, components=(0, 1, 2), group: str = "face_z0",
                   depth_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Nearest surface DOF to each point for each component.

    Returns
    -------
    dofs : ndarray (n_points, n_components) of int
    distance_m : ndarray (n_points, n_components)
        In-plane distance between the requested point and the DOF used.
    """
    pts = np.atleast_2d(np.asarray(points_xy_m, dtype=float))
    idx = ms.group(group)
    idx = idx[np.abs(ms.coords[idx, 2] - depth_m) < 1e-6]
    out = np.empty((pts.shape[0], len(components)), dtype=np.int64)
    dist = np.empty(out.shape)
    for j, c in enumerate(components):
        cand = idx[ms.component[idx] == c]
        d = np.linalg.norm(ms.coords[cand, None, :2] - pts[None, :, :], axis=2)
        k = np.argmin(d, axis=0)
        out[:, j] = cand[k]
        dist[:, j] = d[k, np.arange(pts.shape[0])]
    return out, dist


def y_mirror_classes(sets: list, C, weights=None) -> tuple[np.ndarray | None, dict]:
    """Parity of every mode of the stacked sets under the mirror y -> y_min + y_max - y.

    Parameters
    ----------
    sets : list of ModalSet or DampedModalSet
        Their DOFs concatenated are the columns of ``C``; each set's DOFs must be
        mirror-symmetric on their own (a layer block, the coupled ground).
    C : (n_rows, sum of ndof) sparse
        Constraint or damper rows.
    weights : ndarray (n_rows,), optional
        Row weights that must be symmetric too (damper coefficients).

    Returns
    -------
    classes : ndarray of int8 (sum of n_modes,) or None
        +1 / -1 per mode (right and left shapes agree), or ``None`` when the split
        would not be exact: a DOF set that is not symmetric, a mode of no definite
        parity, or rows the mirror does not map onto themselves.
    info : dict
        ``{"mirror_split": bool, "reason" or "n_even", "n_odd", "parity_residual"}``.
    """
    plane = _y_mirror_plane(sets)
    perms, signs, labels = [], [], []
    residual, offset = 0.0, 0
    for ms in sets:
        maps = mirror.dof_mirror(ms.coords, ms.component, 1, plane)
        if maps is None:
            return None, {"mirror_split": False, "reason": f"DOFs not symmetric about y = {plane:.6g} m"}
        perm, sign = maps
        par, res = mirror.mode_parity(ms.shapes, perm, sign)
        if not ms.is_symmetric:
            par_l, res_l = mirror.mode_parity(ms.left, perm, sign)
            if np.any(par_l != par):
                return None, {"mirror_split": False, "reason": "left and right shapes of different parity"}
            res = max(res, res_l)
        residual = max(residual, res)
        perms.append(perm + offset)
        signs.append(sign)
        labels.append(par)
        offset += ms.ndof
    if residual > mirror.PARITY_RTOL:
        return None, {"mirror_split": False, "reason": f"modes of no definite parity (residual {residual:.3g})"}
    if not mirror.rows_invariant(C, np.concatenate(perms), np.concatenate(signs), weights):
        return None, {"mirror_split": False, "reason": "rows not mirror-invariant"}
    classes = np.concatenate(labels)
    return classes, {"mirror_split": True, "n_even": int(np.count_nonzero(classes > 0)),
                     "n_odd": int(np.count_nonzero(classes < 0)), "parity_residual": residual}


def _y_mirror_plane(sets: list) -> float:
    """y of the mirror plane of :func:`y_mirror_classes`: mid-way between the sets' extreme y, m."""
    ys = np.concatenate([ms.coords[:, 1] for ms in sets])
    return 0.5 * (float(ys.min()) + float(ys.max()))


def _mirror_closed(rows: np.ndarray, dof_map) -> bool:
    """Whether the DOF mirror ``(perm, sign)`` maps the DOFs ``rows`` onto themselves."""
    return dof_map is not None and bool(np.all(np.isin(dof_map[0][rows], rows)))


def _split_rows(keep: np.ndarray, layers: list) -> list:
    """The concatenated DOFs ``keep`` as each layer's own DOF numbers."""
    offsets = np.concatenate([[0], np.cumsum([ms.ndof for ms in layers])]).astype(int)
    return [keep[(keep >= offsets[i]) & (keep < offsets[i + 1])] - offsets[i] for i in range(len(layers))]


def _layer_maps(layers: list, classes, keep, say) -> list | None:
    """The layers' DOF mirrors the classes were found with, for :func:`railvib.modal.join`'s
    ``mirror=`` (one row of each mirror pair per class, shapes formed on half the kept
    DOFs), or None without classes or when the kept DOFs ``keep`` are not mirror-symmetric."""
    if classes is None:
        return None
    plane = _y_mirror_plane(layers)
    maps = [mirror.dof_mirror(ms.coords, ms.component, 1, plane) for ms in layers]
    kept = [np.arange(ms.ndof) for ms in layers] if keep is None else _split_rows(keep, layers)
    if not all(_mirror_closed(r, mp) for r, mp in zip(kept, maps)):
        say("  mirror not used for rows and shapes: the kept DOFs are not mirror-symmetric")
        return None
    return maps


def _split_classes(sets, C, weights, split: bool, say):
    if not split:
        return None, {"mirror_split": False, "reason": "disabled"}
    classes, info = y_mirror_classes(sets, C, weights)
    if classes is None:
        say(f"  mirror split not used: {info['reason']}")
    else:
        say(f"  mirror split about y = L_y/2: {info['n_even']} even and {info['n_odd']} odd modes "
            f"(parity residual {info['parity_residual']:.2g})")
    return classes, info


# --------------------------------------------------------------------- chain steps
def scaled_layer(base: ModalSet, *, E_ratio: float, rho_ratio: float, depth_m: float, name: str,
                 f_max_hz: float | None, x0_m: float = 0.0) -> ModalSet:
    """Layer ``name`` from a base eigen-analysis: exact material scaling (Sec. 3.11),
    truncation to the layer's cut-off (``None``: keep every mode, as for an enriched
    basis whose residual-flexibility Ritz pairs lie above the band), placement at its
    depth (and at ``x0_m`` m from the symmetry plane: a layer-1 block beside a trench)."""
    from railvib import modal

    scaled = modal.scale(base, E_ratio=E_ratio, rho_ratio=rho_ratio)
    if f_max_hz is not None:
        scaled = scaled.below(f_max_hz)
    return place_layer(scaled, depth_m, name, x0_m)


def _layer_names(layers: list[ModalSet]) -> list[str]:
    return [ms.attrs.get("layer", {}).get("name", f"layer_{i + 1}") for i, ms in enumerate(layers)]


def interface_rows(layers: list[ModalSet], *, constraint_spacing_m: float | None = None) -> tuple[sp.csr_matrix, list]:
    """Coupling rows ``[.., Ca, -Cb, ..]`` of every interface on the concatenated layer DOFs.

    Returns the (n_c, sum of ndof) matrix and the number of rows per interface.
    """
    offsets = np.concatenate([[0], np.cumsum([ms.ndof for ms in layers])]).astype(int)
    n_total = int(offsets[-1])
    rows, counts = [], []
    for k in range(len(layers) - 1):
        ca, cb = interface_constraints(layers[k], layers[k + 1], spacing_m=constraint_spacing_m)
        n_c = ca.shape[0]
        left = sp.csr_matrix((n_c, int(offsets[k])))
        right = sp.csr_matrix((n_c, n_total - int(offsets[k + 2])))
        rows.append(sp.hstack([left, ca, -cb, right], format="csr"))
        counts.append(int(n_c))
    if not rows:
        return sp.csr_matrix((0, n_total)), counts
    return sp.vstack(rows, format="csr"), counts


def couple_layers(layers: list[ModalSet], *, f_max_hz: float, constraint_spacing_m: float | None = None,
                  mirror_split: bool = True, dofs: str = "all", progress=None) -> ModalSet:
    """The layers coupled at their interfaces (Sec. 3.7, Figure 5-9), modes to ``f_max_hz``.

    One reduction of the stacked layer coordinates (:func:`railvib.modal.join`),
    equal to coupling layer by layer with every intermediate mode kept. With
    ``mirror_split`` the even and odd modes about y = L_y / 2 are reduced apart
    when that is exact (:func:`y_mirror_classes`). ``dofs="chain"`` keeps only the
    surface, far side and bottom (:func:`chain_dofs`), ``"all"`` every stacked layer
    DOF; with ``"chain"`` the layers need only hold the rows :func:`coupling_dofs`
    names (at the thesis size the whole layers' shapes alone are 17.6 GB).
    """
    if dofs not in ("all", "chain"):
        raise ValueError(f"dofs must be 'all' or 'chain'; got {dofs!r}")
    from railvib import modal

    say = progress or (lambda s: None)
    C, counts = interface_rows(layers, constraint_spacing_m=constraint_spacing_m)
    say(f"coupling {len(layers)} layers: {[ms.n_modes for ms in layers]} modes, interface rows {counts}, "
        f"keeping modes <= {f_max_hz} Hz")
    classes, info = _split_classes(layers, C, None, mirror_split, say)
    keep = chain_dofs(layers) if dofs == "chain" else None
    ground = modal.join(layers, C, f_max_hz, names=_layer_names(layers), classes=classes, dofs=keep,
                        progress=say, mirror=_layer_maps(layers, classes, keep, say))
    health = dict(ground.attrs.get("health", {}))
    health["interface_rows"] = counts
    health["mirror"] = info
    say(f"  -> {ground.n_modes} modes, constraint rank {health.get('constraint_rank')}")
    return ground.replace(attrs={**ground.attrs, "health": health})


def chain_dofs(layers: list[ModalSet]) -> np.ndarray:
    """The stacked layer DOFs that the stages after fixing read.

    The ground surface (the first layer's ``face_z0``: receivers and track interface,
    :func:`surface_points`), every layer's far side ``face_x1`` and the last layer's
    bottom ``face_z1`` (the absorbing dampers, :func:`boundary_dampers`). Indices into
    the concatenated DOFs of ``layers``, sorted.
    """
    offsets = np.concatenate([[0], np.cumsum([ms.ndof for ms in layers])]).astype(int)
    parts = [layers[0].group("face_z0")]
    parts += [ms.group("face_x1") + off for ms, off in zip(layers, offsets)]
    parts.append(layers[-1].group("face_z1") + offsets[-2])
    return np.unique(np.concatenate(parts)).astype(np.int64)


def fixing_dofs(layers: list[ModalSet], *, size_y_m: float, constraint_spacing_m: float | None = None
                ) -> list[np.ndarray]:
    """Per layer, the DOFs :func:`fixed_ground` with ``dofs="chain"`` reads.

    The DOFs of the interface and fixing rows and those of :func:`chain_dofs`; sorted
    indices into each layer's DOFs. The layers may be read without their modes
    (``ModalSet.load(path, modes=False)``), so that the shapes are then read on these
    rows only (``ModalSet.load(path, dofs=...)``): the lattice rule picks the same
    points from the reduced sets (a face's lattice spans the face's extent, whose
    corner DOFs are lattice points, and ties are kept), so the result is the same.
    """
    offsets = np.concatenate([[0], np.cumsum([ms.ndof for ms in layers])]).astype(int)
    cols = [d + offsets[k] for k, d in enumerate(coupling_dofs(layers, constraint_spacing_m=constraint_spacing_m))]
    for k, ms in enumerate(layers):
        cols.append(fixing_constraints(ms, size_y_m=size_y_m, spacing_m=constraint_spacing_m).indices + offsets[k])
    return _per_layer(np.unique(np.concatenate(cols)), offsets)


def coupling_dofs(layers: list[ModalSet], *, constraint_spacing_m: float | None = None) -> list[np.ndarray]:
    """Per layer, the DOFs :func:`couple_layers` with ``dofs="chain"`` reads.

    The DOFs of the interface rows and those of :func:`chain_dofs`; sorted indices into
    each layer's DOFs. As for :func:`fixing_dofs`, the layers may be read without their
    modes, and then with their shapes on these rows only; the result is the same.
    """
    offsets = np.concatenate([[0], np.cumsum([ms.ndof for ms in layers])]).astype(int)
    C_int, _ = interface_rows(layers, constraint_spacing_m=constraint_spacing_m)
    return _per_layer(np.unique(np.concatenate([sp.csr_matrix(C_int).indices, chain_dofs(layers)])), offsets)


def _per_layer(used: np.ndarray, offsets: np.ndarray) -> list[np.ndarray]:
    return [(used[(used >= offsets[k]) & (used < offsets[k + 1])] - offsets[k]).astype(np.int64)
            for k in range(len(offsets) - 1)]


def fixed_ground(layers: list[ModalSet], *, size_y_m: float, f_max_hz: float,
                 constraint_spacing_m: float | None = None, mirror_split: bool = True,
                 dofs: str = "all", progress=None) -> ModalSet:
    """The coupled ground with y = 0, y = L_y fixed and u_x = 0 on x = 0 (Secs. 3.8, 5.4).

    Coupling and fixing rows are imposed in one reduction of the stacked layer
    coordinates (:func:`railvib.modal.join`). This equals fixing the coupled ground of
    :func:`couple_layers` had it kept every mode; the free-interface coupled modes cut
    at any band would need many more modes than constraints to represent a fixed face
    (measured on the default preset: 5 of 750 coupled modes survived fixing).
    The fixing points are each layer's lattice (the points its enrichment was built
    for, :func:`fixing_constraints`). With ``mirror_split`` the even and odd modes
    about y = L_y / 2 are reduced apart when that is exact (:func:`y_mirror_classes`).
    ``dofs="chain"`` keeps only the DOFs the later stages read (:func:`chain_dofs`:
    surface, far side, bottom), ``"all"`` every stacked layer DOF.
    """
    if dofs not in ("all", "chain"):
        raise ValueError(f"dofs must be 'all' or 'chain'; got {dofs!r}")
    from railvib import modal

    say = progress or (lambda s: None)
    C_int, counts = interface_rows(layers, constraint_spacing_m=constraint_spacing_m)
    offsets = np.concatenate([[0], np.cumsum([ms.ndof for ms in layers])]).astype(int)
    fix_rows = []
    for k, ms in enumerate(layers):
        cf = fixing_constraints(ms, size_y_m=size_y_m, spacing_m=constraint_spacing_m)
        fix_rows.append(sp.hstack([sp.csr_matrix((cf.shape[0], int(offsets[k]))), cf,
                                   sp.csr_matrix((cf.shape[0], int(offsets[-1] - offsets[k + 1])))], format="csr"))
    C_fix = sp.vstack(fix_rows, format="csr")
    say(f"fixing the coupled ground: {[ms.n_modes for ms in layers]} layer modes, interface rows {counts}, "
        f"fixing rows {C_fix.shape[0]}, keeping modes <= {f_max_hz} Hz")
    C = sp.vstack([C_int, C_fix], format="csr")
    classes, info = _split_classes(layers, C, None, mirror_split, say)
    keep = chain_dofs(layers) if dofs == "chain" else None
    ground = modal.join(layers, C, f_max_hz, names=_layer_names(layers), classes=classes, dofs=keep,
                        progress=say, mirror=_layer_maps(layers, classes, keep, say))
    health = dict(ground.attrs.get("health", {}))
    health.update(interface_rows=counts, fixing_rows=int(C_fix.shape[0]), mirror=info)
    say(f"  -> {ground.n_modes} modes, constraint rank {health.get('constraint_rank')}, "
        f"complex pairs realified {health.get('n_complex_realified', 0)} "
        f"(max |Im|/Re {health.get('max_rel_imag_realified', 0):.2g})")
    return ground.replace(attrs={**ground.attrs, "health": health})


def held_faces_check(ms: ModalSet, *, size_y_m: float, tol: float = 1e-6) -> dict:
    """How well the fixed ends and the symmetry plane hold on ``ms``.

    Counts the kept DOFs on y = 0 and y = ``size_y_m`` (any component) and the u_x DOFs
    on x = 0, and the largest mode-shape entry among them relative to the largest
    entry of all (0 when the faces are held in the layers' FD problem: those DOFs are
    then not kept at all). Returns ``dict(dofs_on_fixed_faces=..., max_rel_shape=...)``.
    """
    x, y = ms.coords[:, 0], ms.coords[:, 1]
    on = (np.abs(y) < tol) | (np.abs(y - size_y_m) < tol) | ((np.abs(x) < tol) & (ms.component == 0))
    idx = np.flatnonzero(on)
    big = float(np.abs(ms.shapes).max(initial=0.0)) or 1.0
    rel = float(np.abs(ms.shapes[idx]).max(initial=0.0)) / big if idx.size else 0.0
    return dict(dofs_on_fixed_faces=int(idx.size), max_rel_shape=rel)


def fixed_from_held(coupled: ModalSet, *, size_y_m: float, f_max_hz: float, progress=None) -> ModalSet:
    """The fixed ground of layers whose ends and symmetry plane are held (Secs. 3.8, 5.4).

    With the layers' FD problems holding y = 0, y = L_y and u_x = 0 on x = 0 at every
    point (:data:`railvib.soil.HELD_FACES`), the coupled ground already satisfies the
    fixing conditions, so fixing adds no constraint row: the fixed ground is the
    coupled one's modes to ``f_max_hz`` (exact eigenpairs of the same reduced system,
    so equal to reducing the layers again with a lower cut-off). Refuses a coupled set
    that keeps a DOF on those faces (its layers were not held).
    """
    say = progress or (lambda s: None)
    check = held_faces_check(coupled, size_y_m=size_y_m)
    if check["dofs_on_fixed_faces"]:
        raise ValueError(f"the coupled ground keeps {check['dofs_on_fixed_faces']} DOFs on the fixed faces "
                         "(y = 0, y = L_y, u_x on x = 0): its layers were not held; fix it with fixed_ground")
    if coupled.freq_hz.max(initial=0.0) < f_max_hz:
        say(f"  note: the coupled ground's highest mode {coupled.freq_hz.max(initial=0.0):.2f} Hz is below the "
            f"fixing cut-off {f_max_hz} Hz")
    fixed = coupled.below(f_max_hz)
    health = dict(coupled.attrs.get("health", {}))
    health.update(fixing_rows=0, fixing="held in the layers' FD problem at every point (railvib.soil.HELD_FACES)",
                  modes_in=int(coupled.n_modes), modes_kept=int(fixed.n_modes), **check)
    say(f"fixed ground from the held coupled ground: {fixed.n_modes} of {coupled.n_modes} modes <= {f_max_hz} Hz, "
        f"0 fixing rows (faces held), {check['dofs_on_fixed_faces']} DOFs on the fixed faces")
    return fixed.replace(attrs={**fixed.attrs, "health": health})


def scaled_ground(base: ModalSet, *, E_ratio: float, rho_ratio: float, f_max_hz: float,
                  base_f_max_hz: float | None = None, progress=None) -> ModalSet:
    """A fixed ground from another by exact material scaling (Sec. 3.11, Eqs. 165-171).

    Young's modulus times ``E_ratio`` and density times ``rho_ratio`` in every layer give
    ``K -> a K`` and ``M -> b M`` for the whole coupled, fixed ground (its constraint rows
    do not depend on the material), so its modes are ``base``'s with frequencies times
    ``sqrt(a / b)`` and shapes divided by ``sqrt(b)`` (:func:`railvib.modal.scale`), cut
    at ``f_max_hz``. ``base`` must hold every mode up to ``f_max_hz / sqrt(a / b)``: its
    cut-off ``base_f_max_hz`` (default: its highest mode, a lower bound) times
    ``sqrt(a / b)`` must reach ``f_max_hz`` (else ValueError).
    """
    from railvib import modal

    say = progress or (lambda s: None)
    factor = math.sqrt(E_ratio / rho_ratio)
    base_cut = float(base.freq_hz.max(initial=0.0)) if base_f_max_hz is None else float(base_f_max_hz)
    if base_cut * factor < f_max_hz * (1 - 1e-9):
        raise ValueError(f"the base ground's band ({base_cut:.6g} Hz) scaled by sqrt(E_ratio / rho_ratio) = "
                         f"{factor:.6g} reaches {base_cut * factor:.6g} Hz, below the cut-off {f_max_hz} Hz: "
                         "scale from a softer ground")
    out = modal.scale(base, E_ratio=E_ratio, rho_ratio=rho_ratio).below(f_max_hz)
    health = dict(base.attrs.get("health", {}))
    health.update(scaled_from_modes=int(base.n_modes), modes_kept=int(out.n_modes), E_ratio=float(E_ratio),
                  rho_ratio=float(rho_ratio), frequency_factor=factor)
    say(f"ground scaled: E x {E_ratio:.6g}, rho x {rho_ratio:.6g} (frequencies x {factor:.6g}): "
        f"{out.n_modes} of {base.n_modes} modes <= {f_max_hz} Hz")
    return out.replace(attrs={**out.attrs, "health": health})


def absorbing_ground(dms, materials: list[dict], *, size_x_m: float, size_y_m: float, spacing_m,
                     nz_cells: int, receivers_xy_m, track_half_width_m: float, mirror_split: bool = True,
                     dofs: str = "surface", workers: int = 1, progress=None, scheme: str = "w-afda"):
    """Add the Lysmer boundary dampers (Sec. 3.9) and record the receiver and
    track-interface groups on the damped ground. With ``mirror_split`` the even and
    odd modes about y = L_y / 2 are solved apart when that is exact
    (:func:`y_mirror_classes`; the dampers cover whole faces), ``workers`` of them at
    once, on one DOF of each mirror pair (:func:`railvib.modal.add_dampers`).
    ``dofs="surface"`` keeps the ground surface z = 0 only (the receivers and the
    track interface: all that the later stages read), ``"all"`` every DOF of ``dms``.
    ``scheme`` is the layers' FD scheme (the dampers' face weights,
    :func:`boundary_dampers`); ``spacing_m`` the in-plane spacing (m), or (hx, hy)
    when they differ (a trench ground's finer lateral grid). ``materials`` names the
    sets whose far side x = L_x is damped (a trench ground: the outer layer-1 block,
    not the inner one, whose face x = x_in is the trench's)."""
    from railvib import modal

    if dofs not in ("surface", "all"):
        raise ValueError(f"dofs must be 'surface' or 'all'; got {dofs!r}")

    layers = [(m["name"], SoilLayer(m["thickness_m"], Material.from_mapping(m))) for m in materials]
    hx, hy = np.broadcast_to(np.asarray(spacing_m, dtype=float), (2,))
    cells_x = max(1, round(size_x_m / hx))
    cells_y = max(1, round(size_y_m / hy))
    c_sel, c = boundary_dampers(dms, layers, size_x_m=size_x_m, size_y_m=size_y_m,
                                spacing_xy_m=(size_x_m / cells_x, size_y_m / cells_y), nz_cells=nz_cells,
                                scheme=scheme)
    say = progress or (lambda s: None)
    classes, info = _split_classes([dms], c_sel, c, mirror_split and dms.n_jordan == 0, say)
    keep = None
    if dofs == "surface":
        keep = dms.group("face_z0")
        keep = np.sort(keep[np.abs(dms.coords[keep, 2]) < 1e-6])
    say(f"absorbing boundary: {c.size} dampers on {dms.n_modes} damped modes"
        + ("" if keep is None else f", result kept on the {keep.size} surface DOFs of {dms.ndof}"))
    dof_map = None
    if classes is not None:   # the DOF mirror the classes were found with: half the rows are used
        dof_map = mirror.dof_mirror(dms.coords, dms.component, 1, _y_mirror_plane([dms]))
        if not _mirror_closed(np.arange(dms.ndof) if keep is None else keep, dof_map):
            say("  shapes formed on all kept rows: the kept DOFs are not mirror-symmetric")
            dof_map = None
    out = modal.add_dampers(dms, c_sel, c, classes=classes, dofs=keep, progress=say, workers=workers,
                            mirror=dof_map)
    recv, dist = surface_points(out, np.asarray(receivers_xy_m), group="face_z0")
    top = out.group("face_z0")
    top = top[np.abs(out.coords[top, 2]) < 1e-6]
    under_track = top[out.coords[top, 0] <= track_half_width_m + 1e-9]
    groups = dict(out.groups)
    groups["receivers"] = recv.reshape(-1)          # (n_receivers x 3): x, y, z per receiver
    groups["track_interface"] = under_track
    health = dict(out.attrs.get("health", {}))
    health.update(n_dampers=int(c.size), damper_total_n_s_m=float(c.sum()),
                  receiver_offset_max_m=float(dist.max()), mirror=info)
    return out.replace(groups=groups, attrs={**out.attrs, "health": health})
