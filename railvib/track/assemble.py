"""Assembly of the half-track finite-element model and its kept DOFs.

DOF layout of the *full* model (before constraints)::

    3 * node + c            solid nodes (block after block), c = 0, 1, 2 (x, y, z)
    n_solid_dofs + 2*j      rail vertical displacement w at rail node j (positive down)
    n_solid_dofs + 2*j + 1  rail bending rotation at rail node j

Constraints, eliminated by ``u_full = T q``:

* ties between independently meshed blocks: every node of the face with more
  nodes in the common region (the "slave") follows the bilinear interpolation
  of the other face (node-to-surface MPC, like ANSYS bonded contact); a slave
  on a master node is simply merged with it. Sleeper bottoms are tied to the
  top layer (node on node) unless under-sleeper pads are present;
* clamped ends: every DOF on y = 0 and y = length (solids and rail), as in the
  thesis; or, with ``end_condition: sliding``, mirror planes there (u_y = 0 and
  rail rotation 0), which avoids the stress singularity where a clamped face
  meets a free surface (used to show the O(h^2) convergence of the assembly);
* symmetry: u_x = 0 on x = 0.

Springs (rows of a selection matrix S, relative displacement ``S u``):

* rail pads (Sec. 5.3): vertical, from each rail node over a sleeper to the
  sleeper-top node below it; the pad stiffness (and damping) of one rail seat is
  divided EQUALLY over those springs, as the thesis does for its Combin14
  elements;
* under-sleeper pads and under-ballast mat (Secs. 8.1, 8.2): zero-length
  springs between the coincident (USP) or interpolated (UBM) faces, normal
  stiffness = bedding modulus x tributary area of each node (same total as the
  thesis' equal split, but edge nodes get their proper share), plus tangential
  springs (ratio ``tangential_stiffness_ratio``) - see spec.ElasticInterlayer.

Kept DOFs (rows of the ModalSet shapes): the rail w DOFs, the interface (bottom
face, 3 components per node), the sleeper-side DOF of every rail pad, the normal
DOFs at both ends of USP/UBM springs, and the receivers. Their ``mass_kg`` is
the row-sum lumped (tributary) mass of the consistent mass matrix per
translational direction, before constraints.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from railvib.track import beam as beam_mod
from railvib.track.mesh import TrackMesh, build_mesh, face_weights
from railvib.track.solids import solid_matrices
from railvib.track.spec import TrackSpec

_TOL = 1e-9
ROTATION = 3  #: component code of the rail rotation DOFs in TrackDofs.component


@dataclass(frozen=True)
class SpringSet:
    """Discrete springs/dampers between DOFs of the full model.

    Attributes
    ----------
    rows : csr_matrix (n, n_full)
        Relative displacement of each spring, ``S u`` (m).
    k_n_m : ndarray (n,)
        Spring stiffness (N/m).
    c_n_s_m : ndarray (n,)
        Viscous coefficient (N s/m) to be added later as dampers (0 = none).
    direction : ndarray (n,)
        0, 1, 2 for x, y, z springs.
    """

    rows: sp.csr_matrix
    k_n_m: np.ndarray
    c_n_s_m: np.ndarray
    direction: np.ndarray

    @property
    def stiffness_matrix(self) -> sp.csr_matrix:
        """The springs' stiffness matrix ``S^T diag(k) S`` (n_full, n_full), N/m."""
        return (self.rows.T @ sp.diags(self.k_n_m) @ self.rows).tocsr()


@dataclass(frozen=True)
class TrackDofs:
    """Bookkeeping of the assembled track (see the module docstring).

    Attributes
    ----------
    T : csr_matrix (n_full, n_reduced)
        ``u_full = T q``; K and M returned by :func:`assemble_track` are
        ``T^T K_full T`` and ``T^T M_full T``.
    coords : ndarray (n_full, 3)
        Position of every full DOF (m).
    component : ndarray (n_full,)
        0, 1, 2 translations x, y, z; 3 rail rotation.
    kept : ndarray (n_kept,)
        Full DOF indices of the kept DOFs, in ModalSet order.
    groups : dict
        name -> indices into ``kept``.
    mass_kg : ndarray (n_kept,)
        Lumped mass of the kept DOFs.
    springs : dict
        "rail_pad", "under_sleeper_pad", "under_ballast_mat" -> SpringSet.
    mesh : TrackMesh
    independent : ndarray (n_reduced,)
        Full DOF index of each reduced DOF (``T[independent[i], i] = 1``).
    ties : tuple (slave (n,), masters (n, 4), weights (n, 4))
        The tie constraints ``u[slave] = sum weights * u[masters]`` (full DOFs).
    summary : dict
        Counts (nodes, elements, DOFs) and masses per block for attrs.
    """

    T: sp.csr_matrix
    coords: np.ndarray
    component: np.ndarray
    kept: np.ndarray
    groups: dict
    mass_kg: np.ndarray
    springs: dict
    mesh: TrackMesh
    independent: np.ndarray
    ties: tuple
    summary: dict = field(default_factory=dict)

    @property
    def n_full(self) -> int:
        """Number of DOFs before the ties are eliminated."""
        return self.T.shape[0]

    @property
    def n_reduced(self) -> int:
        """Number of independent DOFs (after the ties)."""
        return self.T.shape[1]

    def kept_index(self, full_dofs) -> np.ndarray:
        """Positions in ``kept`` of full DOF indices (KeyError if not kept)."""
        lookup = {int(d): i for i, d in enumerate(self.kept)}
        try:
            return np.array([lookup[int(d)] for d in np.ravel(full_dofs)], dtype=np.int64)
        except KeyError as exc:
            raise KeyError(f"full DOF {exc.args[0]} is not a kept DOF") from None


# ------------------------------------------------------------------ pieces
def _rows(n_full: int, plus: np.ndarray, minus_nodes: np.ndarray, minus_w: np.ndarray) -> sp.csr_matrix:
    """Selection rows ``e_plus - sum_k w_k e_minus_k`` (one row per entry of ``plus``)."""
    n = plus.size
    r = np.concatenate([np.arange(n), np.repeat(np.arange(n), minus_nodes.shape[1])])
    c = np.concatenate([plus, minus_nodes.ravel()])
    v = np.concatenate([np.ones(n), -minus_w.ravel()])
    keep = v != 0
    return sp.csr_matrix((v[keep], (r[keep], c[keep])), shape=(n, n_full))


def _tie(master, slave_nodes, slave_xy):
    """Triplets (slave node, master nodes (n,4), weights (n,4)) for points inside the master face."""
    inside, mnodes, w = face_weights(master, slave_xy[0], slave_xy[1])
    return slave_nodes[inside], mnodes, w


def _face_points(mesh: TrackMesh, face):
    nodes = face.node.ravel()
    p = np.hstack([b.p for b in mesh.blocks])
    return nodes, (p[0, nodes], p[1, nodes])


def _interlayer_springs(n_full, upper_face, lower_face, mesh, layer, full_area_m2):
    """Normal + tangential zero-length springs across an interface (USP, UBM).

    The springs sit at the nodes of the face with more nodes in the common
    region (as for ties, so that the stiff limit reproduces the tied model) and
    act on the bilinear interpolation of the other face; each gets the bedding
    modulus ``stiffness / full_area`` times its tributary area. Rows are
    ``u_upper - u_lower``.
    """
    point_is_upper = _count_inside(upper_face, lower_face) >= _count_inside(lower_face, upper_face)
    point, other = (upper_face, lower_face) if point_is_upper else (lower_face, upper_face)
    nodes, xy = _face_points(mesh, point)
    area = point.tributary_areas().ravel()
    inside, mnodes, w = face_weights(other, *xy)
    nodes, area = nodes[inside], area[inside]
    kn = layer.stiffness_n_m / full_area_m2 * area
    cn = layer.damping_n_s_m / full_area_m2 * area
    sign = 1.0 if point_is_upper else -1.0
    rows, ks, cs, dirs = [], [], [], []
    for c in (2, 0, 1):
        rows.append(sign * _rows(n_full, 3 * nodes + c, 3 * mnodes + c, w))
        ratio = 1.0 if c == 2 else layer.tangential_stiffness_ratio
        ks.append(ratio * kn)
        cs.append(cn if c == 2 else np.zeros_like(cn))
        dirs.append(np.full(nodes.size, c))
    return SpringSet(sp.vstack(rows).tocsr(), np.concatenate(ks), np.concatenate(cs), np.concatenate(dirs))


def _count_inside(face, other) -> int:
    """Number of nodes of ``face`` within the (x, y) extent of ``other``."""
    nx = np.count_nonzero((face.x >= other.x[0] - _TOL) & (face.x <= other.x[-1] + _TOL))
    ny = np.count_nonzero((face.y >= other.y[0] - _TOL) & (face.y <= other.y[-1] + _TOL))
    return int(nx * ny)


def pad_layout(spec: TrackSpec, y: np.ndarray) -> tuple[np.ndarray, ...]:
    """Rail-pad springs: which rail nodes, which sleeper, stiffness and damping.

    Every rail node within a sleeper's footprint ``|y - y_c| <= length/2`` gets a
    vertical spring; the pad stiffness and damping of the rail seat are divided
    equally over the springs of that sleeper (thesis Sec. 5.3).

    Returns
    -------
    j_rail : ndarray (n,)  rail node index (into ``y``)
    sleeper : ndarray (n,)  sleeper index
    k_n_m, c_n_s_m : ndarray (n,)  spring stiffness (N/m) and damping (N s/m)
    """
    half = 0.5 * spec.sleeper_length_m
    js, ss, ns = [], [], []
    for i, c in enumerate(spec.sleeper_centres_m):
        j = np.flatnonzero((y >= c - half - _TOL) & (y <= c + half + _TOL))
        js.append(j), ss.append(np.full(j.size, i)), ns.append(np.full(j.size, j.size))
    j, s, n = map(np.concatenate, (js, ss, ns))
    return j, s, spec.pad_stiffness_n_m / n, spec.pad_damping_n_s_m / n


def rail_on_rigid_base(spec, y: np.ndarray | None = None) -> tuple[sp.csr_matrix, sp.csr_matrix, np.ndarray]:
    """The rail/pad part of the track alone, the pads standing on a rigid base.

    Same beam elements and pad distribution (:func:`pad_layout`) as
    :func:`assemble_track`, with the sleeper tops held fixed.

    Parameters
    ----------
    spec : TrackSpec or dict
    y : ndarray, optional
        Rail nodes (m); default the track's y grid (mesh.y_grid).

    Returns
    -------
    K, M : csr_matrix
        On the free rail DOFs: ``(w_1, theta_1, ..., w_{n-2}, theta_{n-2})``,
        shape (2n - 4, 2n - 4), for clamped ends; for sliding ends only the end
        rotations are removed, ``(w_0, w_1, theta_1, ..., w_{n-1})``.
    y : ndarray (n,)
        All rail nodes, including the clamped ends.
    """
    from railvib.track.mesh import y_grid

    spec = TrackSpec.from_config(spec)
    y = y_grid(spec) if y is None else np.asarray(y, float)
    rm = spec.rail_material
    g, rho_i = beam_mod.beam_section_terms(spec.rail_bending_stiffness_n_m2, rm.density_kg_m3,
                                           spec.rail_inertia_m4, rm.lame[1], spec.rail_area_m2,
                                           spec.rail_shear_coefficient, spec.rail_beam)
    k, m = beam_mod.beam_matrices(y, spec.rail_bending_stiffness_n_m2, spec.rail_mass_kg_m,
                                  g_m2=g, rho_i_kg_m=rho_i)
    j, _, kp, _ = pad_layout(spec, y)
    kd = np.zeros(2 * y.size)
    np.add.at(kd, 2 * j, kp)
    k = k + sp.diags(kd)
    if spec.end_condition == "clamped":
        free = np.arange(2, 2 * y.size - 2)
    else:
        free = np.setdiff1d(np.arange(2 * y.size), [1, 2 * y.size - 1])
    return k[free][:, free].tocsr(), m[free][:, free].tocsr(), y


def _element_matrices(spec: TrackSpec, mesh: TrackMesh) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Block-diagonal K, M of the solid blocks (skfem) and the rail beam (full DOFs)."""
    ks, ms = [], []
    for b in mesh.blocks:
        k, m = solid_matrices(b.p, b.t, b.material)
        ks.append(k)
        ms.append(m)
    rm = spec.rail_material
    g, rho_i = beam_mod.beam_section_terms(spec.rail_bending_stiffness_n_m2, rm.density_kg_m3,
                                           spec.rail_inertia_m4, rm.lame[1], spec.rail_area_m2,
                                           spec.rail_shear_coefficient, spec.rail_beam)
    kb, mb = beam_mod.beam_matrices(mesh.y, spec.rail_bending_stiffness_n_m2, spec.rail_mass_kg_m,
                                    g_m2=g, rho_i_kg_m=rho_i)
    ks.append(kb)
    ms.append(mb)
    return sp.block_diag(ks, format="csr"), sp.block_diag(ms, format="csr")


def _rail_pad_springs(spec: TrackSpec, mesh: TrackMesh, p: np.ndarray, n_full: int, rail0: int):
    """Rail-pad SpringSet and, per spring, its rail DOF and sleeper-top DOF (full indices)."""
    sleepers = mesh.block("sleepers")
    j_rail, k_sl, k_pad, c_pad = pad_layout(spec, mesh.y)
    pad_minus = np.empty(j_rail.size, dtype=np.int64)
    for ks_, grid in enumerate(sleepers.grids):
        top = grid[:, :, 0]
        xs = p[0, top[:, 0]]
        i = int(np.argmin(np.abs(xs - spec.rail_x_m)))
        if abs(xs[i] - spec.rail_x_m) > 1e-7:
            raise RuntimeError("the rail position is not a node line of the sleeper mesh")
        sel = np.flatnonzero(k_sl == ks_)
        jj = np.searchsorted(p[1, top[i, :]], mesh.y[j_rail[sel]] - 1e-9)
        pad_minus[sel] = 3 * top[i, jj] + 2
    pad_plus = rail0 + 2 * j_rail
    s = SpringSet(_rows(n_full, pad_plus, pad_minus[:, None], np.ones((pad_minus.size, 1))),
                  k_pad, c_pad, np.full(pad_plus.size, 2))
    return s, pad_plus, pad_minus


def _interfaces(spec: TrackSpec, mesh: TrackMesh, n_full: int) -> tuple[list, dict]:
    """Ties (slave nodes, master nodes, weights) and interlayer springs between blocks."""
    ties, springs = [], {}
    sleepers = mesh.block("sleepers")
    ballast_top = mesh.blocks[1].face("top")
    if spec.under_sleeper_pad is not None:
        sets = [_interlayer_springs(n_full, sleepers.face("bottom", k), ballast_top, mesh, spec.under_sleeper_pad,
                                    spec.sleeper_width_m * spec.sleeper_length_m)
                for k in range(len(sleepers.grids))]
        springs["under_sleeper_pad"] = SpringSet(sp.vstack([s.rows for s in sets]).tocsr(),
                                                 *(np.concatenate([getattr(s, a) for s in sets])
                                                   for a in ("k_n_m", "c_n_s_m", "direction")))
    else:
        for k in range(len(sleepers.grids)):
            nodes, xy = _face_points(mesh, sleepers.face("bottom", k))
            ties.append(_tie(ballast_top, nodes, xy))
    layers = mesh.blocks[1:]
    for a, b in zip(layers[:-1], layers[1:]):
        fa, fb = a.face("bottom"), b.face("top")
        if a.name == spec.layers[0].name and spec.under_ballast_mat is not None:
            full_area = spec.layers[0].bottom_width_m * spec.under_ballast_mat.reference_length_m
            springs["under_ballast_mat"] = _interlayer_springs(n_full, fa, fb, mesh, spec.under_ballast_mat,
                                                               full_area)
            continue
        slave_face, master_face = (fb, fa) if _count_inside(fb, fa) > _count_inside(fa, fb) else (fa, fb)
        nodes, xy = _face_points(mesh, slave_face)
        ties.append(_tie(master_face, nodes, xy))
    return ties, springs


def _fixed_dofs(spec: TrackSpec, p: np.ndarray, n_full: int, rail0: int, ny: int) -> np.ndarray:
    """Boolean mask of the supported DOFs: track ends and the symmetry plane x = 0."""
    fixed = np.zeros(n_full, bool)
    end_nodes = np.flatnonzero((np.abs(p[1]) < _TOL) | (np.abs(p[1] - spec.length_m) < _TOL))
    last = rail0 + 2 * (ny - 1)
    if spec.end_condition == "clamped":
        for c in range(3):
            fixed[3 * end_nodes + c] = True
        fixed[[rail0, rail0 + 1, last, last + 1]] = True
    else:
        fixed[3 * end_nodes + 1] = True
        fixed[[rail0 + 1, last + 1]] = True
    fixed[3 * np.flatnonzero(np.abs(p[0]) < _TOL)] = True
    return fixed


def _constraint_matrix(n_full: int, ties: list, fixed: np.ndarray):
    """``T`` (u_full = T q), the independent DOFs and the tie triplets per DOF."""
    slave = np.zeros(n_full, bool)
    tri_s, tri_m, tri_w = [np.zeros(0, np.int64)], [np.zeros((0, 4), np.int64)], [np.zeros((0, 4))]
    for s, mn, w in ties:
        for c in range(3):
            slave[3 * s + c] = True
            tri_s.append(3 * s + c)
            tri_m.append(3 * mn + c)
            tri_w.append(w)
    ts, tm, tw = np.concatenate(tri_s), np.vstack(tri_m), np.vstack(tri_w)
    if np.any(slave[tm[tw != 0]]):
        raise RuntimeError("tie chain: a master DOF is itself a slave")
    indep = ~slave & ~fixed
    col = np.full(n_full, -1)
    col[indep] = np.arange(indep.sum())
    r = np.repeat(ts, 4)
    m, w = tm.ravel(), tw.ravel()
    ok = (w != 0) & ~fixed[m]
    T = sp.csr_matrix((np.concatenate([np.ones(indep.sum()), w[ok]]),
                       (np.concatenate([np.flatnonzero(indep), r[ok]]), np.concatenate([col[indep], col[m[ok]]]))),
                      shape=(n_full, int(indep.sum())))
    return T, np.flatnonzero(indep), (ts, tm, tw), int(slave.sum())


def _kept(groups_full: dict) -> tuple[np.ndarray, dict]:
    """Kept DOFs (first occurrence order over the groups) and the groups as indices into them."""
    order = np.concatenate([np.asarray(v, np.int64) for v in groups_full.values()])
    _, first = np.unique(order, return_index=True)
    kept = order[np.sort(first)]
    pos = np.full(int(kept.max()) + 1 if kept.size else 0, -1)
    pos[kept] = np.arange(kept.size)
    return kept, {name: pos[np.asarray(v, np.int64)] for name, v in groups_full.items()}


def assemble_track(spec) -> tuple[sp.csr_matrix, sp.csr_matrix, TrackDofs]:
    """Assemble the constrained stiffness and mass of the half track.

    Parameters
    ----------
    spec : TrackSpec or dict
        The track (a config dict is validated with ``TrackSpec.from_config``).

    Returns
    -------
    K, M : csr_matrix (n_reduced, n_reduced)
        Stiffness (N/m) and consistent mass (kg) on the independent, free DOFs;
        symmetric; K positive definite for clamped ends.
    dofs : TrackDofs
    """
    spec = TrackSpec.from_config(spec)
    mesh = build_mesh(spec)
    n_nodes, y = mesh.n_solid_nodes, mesh.y
    ny = y.size
    rail0 = 3 * n_nodes
    n_full = rail0 + 2 * ny
    K, M = _element_matrices(spec, mesh)
    p = np.hstack([b.p for b in mesh.blocks])
    coords = np.zeros((n_full, 3))
    coords[:rail0] = np.repeat(p.T, 3, axis=0)
    coords[rail0:] = np.repeat(np.column_stack([np.full(ny, spec.rail_x_m), y, np.full(ny, mesh.rail_z)]), 2, axis=0)
    component = np.concatenate([np.tile([0, 1, 2], n_nodes), np.tile([2, ROTATION], ny)]).astype(np.int8)

    pads, pad_plus, pad_minus = _rail_pad_springs(spec, mesh, p, n_full, rail0)
    ties, springs = _interfaces(spec, mesh, n_full)
    springs = {"rail_pad": pads, **springs}
    fixed = _fixed_dofs(spec, p, n_full, rail0, ny)
    T, independent, tie_triplets, n_tied = _constraint_matrix(n_full, ties, fixed)

    K = K + sum(s.stiffness_matrix for s in springs.values())
    Kr = (T.T @ K @ T).tocsr()
    Mr = (T.T @ M @ T).tocsr()
    Kr = (0.5 * (Kr + Kr.T)).tocsr()
    Mr = (0.5 * (Mr + Mr.T)).tocsr()

    # ---- kept DOFs and groups
    bottom = mesh.bottom_block.face("bottom")
    inodes = bottom.node.T.ravel()                     # ordered by y, then x
    groups_full = {"rail": rail0 + 2 * np.arange(ny),
                   "interface": (3 * inodes[:, None] + np.arange(3)[None, :]).ravel(),
                   "pad_sleeper": pad_minus,
                   "pad_rail": pad_plus}               # rail DOF of each pad spring (repeats "rail" entries)
    for name in ("under_sleeper_pad", "under_ballast_mat"):
        if name in springs:
            r = springs[name].rows[springs[name].direction == 2].tocoo()
            groups_full[f"{name}_top"] = np.unique(r.col[r.data > 0])
            groups_full[f"{name}_bottom"] = np.unique(r.col[r.data < 0])
    if spec.embankment is not None and spec.embankment.receiver_x_m:
        groups_full["receivers"] = _receiver_dofs(spec, mesh, p)
    kept, groups = _kept(groups_full)
    # lumped (row-sum) mass per translational direction; rotations have none
    ind = np.zeros((n_full, 3))
    for c in range(3):
        ind[component == c, c] = 1.0
    mass = (M[kept] @ ind)[np.arange(kept.size), np.minimum(component[kept], 2)]
    mz = M @ ind[:, 2]                                  # rigid unit translation in z
    offsets = np.cumsum([0] + [b.n_nodes for b in mesh.blocks])
    block_mass = {b.name: float(mz[3 * offsets[i]:3 * offsets[i + 1]].sum()) for i, b in enumerate(mesh.blocks)}
    block_mass["rail"] = float(mz[rail0:].sum())
    summary = {"n_solid_nodes": int(n_nodes), "n_elements": int(mesh.n_elements), "n_rail_nodes": int(ny),
               "n_dofs_full": int(n_full), "n_dofs": int(T.shape[1]), "n_kept": int(kept.size),
               "n_tied_dofs": n_tied, "n_fixed_dofs": int(fixed.sum()),
               "n_sleepers": len(mesh.block("sleepers").grids), "mass_kg": block_mass,
               "blocks": {b.name: {"nodes": int(b.n_nodes), "elements": int(b.t.shape[1])} for b in mesh.blocks},
               "interface_grid": {"ny": int(bottom.y.size), "nx": int(bottom.x.size), "order": "y, x, component"},
               "z_levels_m": {k: list(v) for k, v in mesh.z_levels.items()}, "rail_z_m": float(mesh.rail_z)}
    dofs = TrackDofs(T=T, coords=coords, component=component, kept=kept, groups=groups, mass_kg=mass,
                     springs=springs, mesh=mesh, independent=independent, ties=tie_triplets, summary=summary)
    return Kr, Mr, dofs


def _receiver_dofs(spec: TrackSpec, mesh: TrackMesh, p: np.ndarray) -> np.ndarray:
    """3 DOFs of the slope-surface node nearest to each (receiver_x, receiver_y)."""
    emb = mesh.block("embankment")
    g = emb.grids[0]
    out = []
    top = g[:, :, 0]
    outer = g[-1, :, :]                                    # (ny, nz+1): slope surface
    surf = np.concatenate([top[p[0, top[:, 0]] <= 0.5 * spec.embankment.top_width_m + _TOL].ravel(),
                           outer.ravel()])
    surf = np.unique(surf)
    # exclude the part of the top covered by the subgrade
    hw_sub = 0.5 * spec.layers[-1].bottom_width_m
    covered = (np.abs(p[2, surf] - p[2, top[0, 0]]) < _TOL) & (p[0, surf] < hw_sub - _TOL)
    surf = surf[~covered]
    for ry in spec.embankment.receiver_y_m:
        for rx in spec.embankment.receiver_x_m:
            d = (p[0, surf] - rx) ** 2 + (p[1, surf] - ry) ** 2
            n = surf[int(np.argmin(d))]
            out.extend(3 * n + np.arange(3))
    return np.array(out, dtype=np.int64)


def pad_damper_matrix(spec, dofs: TrackDofs, which: str = "rail_pad") -> tuple[np.ndarray, np.ndarray]:
    """Damper selection on the kept DOFs and the damping coefficients.

    Parameters
    ----------
    spec : TrackSpec or dict
        Unused except for validation (the coefficients live in ``dofs``).
    dofs : TrackDofs
    which : str
        "rail_pad" (Table 7-2 / 7-10 pad damping, divided equally over the
        springs of each rail seat like the stiffness), "under_sleeper_pad"
        (Table 8-1) or "under_ballast_mat" (Table 8-2); the latter two are normal
        (vertical) dampers only, spread by tributary area.

    Returns
    -------
    c_sel : ndarray (n_d, n_kept)
        Relative displacement across each damper: ``c_sel @ shapes`` gives the
        modal relative displacements (+1 upper end, -1 or interpolation weights
        at the lower end).
    c_n_s_m : ndarray (n_d,)
        Viscous coefficient of each damper (N s/m).
    """
    TrackSpec.from_config(spec)
    if which not in dofs.springs:
        raise KeyError(f"no spring set {which!r} in this track; it has {sorted(dofs.springs)}")
    s = dofs.springs[which]
    sel = s.c_n_s_m > 0
    rows = s.rows[sel].tocoo()
    lookup = np.full(dofs.n_full, -1)
    lookup[dofs.kept] = np.arange(dofs.kept.size)
    cols = lookup[rows.col]
    if np.any(cols < 0):
        raise RuntimeError(f"{which}: a damper end is not a kept DOF")
    c_sel = np.zeros((int(sel.sum()), dofs.kept.size))
    np.add.at(c_sel, (rows.row, cols), rows.data)
    return c_sel, s.c_n_s_m[sel].copy()
