"""The damped track on the damped ground, assembled directly and solved in the frequency
domain: the untruncated reference of the modal track-ground chain.

Independent of the modal toolkit (``railvib.modal``, ``railvib.damped``,
``railvib.pencil``): no mode is computed. From the inputs the workflow uses:

* the ground: the SBP stiffness of every held layer block (:func:`railvib.statics.block_stiffness`)
  and its lumped SBP norm mass (``rho`` times :meth:`railvib.fdgrid.Grid.control_volume`, the
  ``M`` of the layer eigen-analysis, :func:`railvib.fdgrid.system_matrices`), the blocks merged at
  every coincident DOF (:func:`railvib.statics.merged_stiffness`: what coupling the layers at every
  interface point does, ``ground_constraint_points: all``); damping ``alpha M + beta K`` (rule
  damp_ground's modal Rayleigh damping ``c_r = alpha + beta omega_r^2`` on the modes of this
  ``(K, M)``, :func:`railvib.rayleigh.damp`) plus the absorbing dampers of
  :func:`railvib.ground.boundary_dampers`, called on the stacked layer DOFs exactly as
  :func:`railvib.ground.absorbing_ground` calls it (each stacked DOF's damper then acts on the
  merged DOF it is part of);
* the track: ``K``, ``M`` of :func:`railvib.track.assemble.assemble_track` on its independent
  DOFs ``q`` (kept DOFs ``u = T_k q``), damping ``alpha M + beta K`` (rule damp_track's modal
  Rayleigh damping on the modes of this ``(K, M)``) plus the rail-pad dampers
  (``T^T S^T diag(c) S T`` with the rail-pad spring rows ``S``; :func:`railvib.track.damping.damp_track`
  adds the same dampers to the modes);
* the ties: every ground surface DOF under the track equals the track's bottom displacement
  interpolated there (:func:`railvib.system.track_ground_constraints` with
  ``constraint_spacing_m=None``; a lattice spacing selects a subset of the same rows, the
  modal chain's Sec. 3.10 treatment, for comparison).

Per frequency (Hz), ``Z = K - omega^2 M + i omega C`` of each side (complex symmetric) is
factorised once (SuperLU), the ground's dynamic flexibility is formed at the tie DOFs and
the receivers, the track's at its rail DOFs and tie combinations, and the two are joined by
the dual (Lagrange-multiplier) assembly of :func:`railvib.statics.couple_flexibilities`,
complex: the tie forces ``lambda = (G_cc + F_cc)^-1 F_cr f`` (on the ground; minus on the
track), the rail receptance ``H_rr = F_rr - F_rc (G_cc + F_cc)^-1 F_cr`` and the receivers'
displacement ``G_xc lambda``.

Units: m, N, s; receptance m/N, mobility (m/s)/N. Coordinates as in :mod:`railvib.ground`
(x lateral from the symmetry plane, y along the track, z downwards).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from railvib import fdgrid, soil, statics
from railvib.ground import SoilLayer, boundary_dampers
from railvib.material import Material
from railvib.modalset import ModalSet
from railvib.system import track_ground_constraints
from railvib.track.assemble import assemble_track
from railvib.track.spec import TrackSpec

TOL_M = statics.COORD_TOL_M


def _set(coords, component, groups) -> ModalSet:
    """A mode-less ModalSet: the DOF fields that the constraint and damper builders read."""
    return ModalSet(freq_hz=np.zeros(0), shapes=np.zeros((coords.shape[0], 0)), coords=np.asarray(coords, float),
                    component=np.asarray(component), groups=groups)


@dataclass
class Side:
    """One side of the coupled system in second-order form ``M x'' + C x' + K x = f``.

    Attributes
    ----------
    K, M, C : csr (n, n), N/m, kg, N s/m (symmetric)
    dofs : ModalSet
        The DOFs the constraints read (no modes), with their groups.
    out : csr (n_dofs, n)
        Maps the solution ``x`` to the DOFs of ``dofs`` (identity for the ground; ``T_k``
        for the track).
    info : dict
    """

    K: sp.csr_matrix
    M: sp.csr_matrix
    C: sp.csr_matrix
    dofs: ModalSet
    out: sp.csr_matrix
    info: dict = field(default_factory=dict)

    def dynamic_stiffness(self, freq_hz: float) -> sp.csc_matrix:
        """``K - omega^2 M + i omega C`` (N/m), complex symmetric, csc."""
        w = 2.0 * np.pi * float(freq_hz)
        return (self.K.astype(complex) - w * w * self.M + 1j * w * self.C).tocsc()


def ground_side(blocks: list[dict], materials: list[dict], *, size_x_m: float, size_y_m: float, spacing_m,
                nz_cells: int, alpha_1_s: float, beta_s: float, receivers_xy_m, track_half_width_m: float,
                scheme: str = "sbp4") -> Side:
    """The directly assembled damped ground (held SBP layer blocks joined at every point).

    Parameters
    ----------
    blocks : list of dict
        :func:`railvib.statics.ground_blocks` of :meth:`railvib.plan.Plan.ground_statics_blocks`
        (``size_m``, ``spacing_m``, ``offset_m`` m, ``material``, ``held``), top to bottom; the
        ``i``-th block is the layer named ``materials[i]["name"]``.
    materials : list of dict
        :meth:`railvib.plan.Plan.ground_materials` (name, thickness, E, nu, rho per layer).
    size_x_m, size_y_m, spacing_m, nz_cells, scheme
        As rule boundary_damp_ground passes them to :func:`railvib.ground.absorbing_ground`.
    alpha_1_s, beta_s : float
        The ground's Rayleigh coefficients (1/s, s), as rule damp_ground.
    receivers_xy_m : (n_recv, 2) m
        Receiver points; each gets the nearest surface DOF of each component
        (:func:`railvib.ground.surface_points`' rule).
    track_half_width_m : float, m
        Surface DOFs with x <= this form the group ``track_interface``.

    Returns
    -------
    Side
        Groups ``face_z0`` (surface), ``track_interface``, ``receivers`` ((x, y, z) DOFs per
        receiver, flattened).
    """
    if len(blocks) != len(materials):
        raise ValueError(f"{len(blocks)} blocks but {len(materials)} layers: one block per layer is supported")
    parts, masses, stacked_groups, offset = [], [], {}, 0
    for blk, mat in zip(blocks, materials):
        k, xyz, comp = statics.block_stiffness(size_m=blk["size_m"], spacing_m=blk["spacing_m"],
                                               material=blk["material"], offset_m=blk["offset_m"], held=blk["held"])
        grid = fdgrid.Grid.from_size(tuple(blk["size_m"]), tuple(blk["spacing_m"]), scheme="sbp4")
        g_xyz, _ = grid.coords()
        free = ~soil.held_dofs(grid, blk["held"]) if soil.held_faces(blk["held"]) else np.ones(grid.ndof, bool)
        if not np.allclose(g_xyz[free] + np.asarray(blk["offset_m"], float), xyz, atol=1e-9):
            raise AssertionError("the mass DOFs do not match block_stiffness' DOFs")
        m = blk["material"].density_kg_m3 * grid.control_volume()[free]
        parts.append((k, xyz, comp))
        masses.append((sp.diags(m).tocsr(), xyz, comp))
        x0, _, z0 = np.asarray(blk["offset_m"], float)
        lx, _, lz = grid.size
        name = mat["name"]
        stacked_groups[f"{name}:face_x1"] = offset + np.flatnonzero(np.abs(xyz[:, 0] - (x0 + lx)) < TOL_M)
        stacked_groups[f"{name}:face_z1"] = offset + np.flatnonzero(np.abs(xyz[:, 2] - (z0 + lz)) < TOL_M)
        offset += k.shape[0]
    K, coords, comp = statics.merged_stiffness(parts)
    M, coords_m, _ = statics.merged_stiffness(masses)
    if not np.array_equal(coords, coords_m):
        raise AssertionError("mass and stiffness merged in different orders")
    # stacked -> merged DOF map (merged_stiffness' own rule)
    st_xyz = np.vstack([c for _, c, _ in parts])
    st_comp = np.concatenate([cp for _, _, cp in parts])
    keys = np.column_stack([np.round(st_xyz / TOL_M).astype(np.int64), st_comp])
    _, glob = np.unique(keys, axis=0, return_inverse=True)
    glob = np.asarray(glob).ravel()
    stacked = _set(st_xyz, st_comp, stacked_groups)
    layers = [(m["name"], SoilLayer(float(m["thickness_m"]), Material.from_mapping(m))) for m in materials]
    hx, hy = np.broadcast_to(np.asarray(spacing_m, dtype=float), (2,))
    cells_x, cells_y = max(1, round(size_x_m / hx)), max(1, round(size_y_m / hy))
    d_sel, d_c = boundary_dampers(stacked, layers, size_x_m=size_x_m, size_y_m=size_y_m,
                                  spacing_xy_m=(size_x_m / cells_x, size_y_m / cells_y), nz_cells=nz_cells,
                                  scheme=scheme)
    d_dof = glob[sp.csr_matrix(d_sel).indices]
    n = K.shape[0]
    C_damp = sp.csr_matrix((d_c, (d_dof, d_dof)), shape=(n, n))
    C = (alpha_1_s * M + beta_s * K + C_damp).tocsr()
    surface = np.flatnonzero(np.abs(coords[:, 2]) < TOL_M)
    under = surface[coords[surface, 0] <= track_half_width_m + 1e-9]
    pts = np.atleast_2d(np.asarray(receivers_xy_m, float))
    recv = np.empty((pts.shape[0], 3), np.int64)
    dist = np.empty((pts.shape[0], 3))
    for c in range(3):
        cand = surface[comp[surface] == c]
        d = np.linalg.norm(coords[cand, None, :2] - pts[None, :, :], axis=2)
        j = np.argmin(d, axis=0)
        recv[:, c], dist[:, c] = cand[j], d[j, np.arange(pts.shape[0])]
    dofs = _set(coords, comp, {"face_z0": surface, "track_interface": under, "receivers": recv.ravel()})
    info = dict(n_dofs=int(n), n_block_dofs=int(offset), n_dampers=int(d_c.size),
                damper_total_n_s_m=float(d_c.sum()), mass_kg=float(M.diagonal()[comp == 2].sum()),
                receiver_offset_max_m=float(dist.max()), alpha_1_s=float(alpha_1_s), beta_s=float(beta_s))
    return Side(K=K.tocsr(), M=M.tocsr(), C=C, dofs=dofs, out=sp.identity(n, format="csr"), info=info)


def track_side(track, *, alpha_1_s: float, beta_s: float, dampers=("rail_pad",)) -> Side:
    """The directly assembled damped FE track.

    Parameters
    ----------
    track : dict or TrackSpec
    alpha_1_s, beta_s : float
        Rayleigh coefficients (1/s, s), as rule damp_track.
    dampers : sequence of str
        Spring sets whose viscous part is added (rule damp_track: the rail pads only).

    Returns
    -------
    Side
        On the track's independent DOFs ``q``; ``dofs`` are its kept DOFs (the track modes'
        DOFs and groups: "rail", "interface", ...), ``out = T_k``.
    """
    spec = TrackSpec.from_config(track)
    K, M, td = assemble_track(spec)
    C = alpha_1_s * M + beta_s * K
    for name in dampers:
        s = td.springs[name]
        S = (s.rows @ td.T).tocsr()
        C = C + S.T @ sp.diags(s.c_n_s_m) @ S
    tk = td.T[td.kept].tocsr()
    dofs = _set(td.coords[td.kept], np.minimum(td.component[td.kept], 2), td.groups)
    info = dict(n_dofs=int(K.shape[0]), n_kept=int(td.kept.size), alpha_1_s=float(alpha_1_s), beta_s=float(beta_s),
                dampers=list(dampers))
    return Side(K=K.tocsr(), M=M.tocsr(), C=sp.csr_matrix(C), dofs=dofs, out=tk, info=info)


def fill_ordering(a: sp.spmatrix, last: np.ndarray, ordering: str = "auto") -> np.ndarray:
    """A fill-reducing symmetric ordering of ``a``'s graph that ends with the DOFs ``last``
    (in their given order): the rest ordered by METIS nested dissection (``pymetis``, when
    installed and ``ordering`` is "auto" or "metis") or by reverse Cuthill-McKee ("rcm").
    Returns the permutation ``p`` (``a[p][:, p]``)."""
    n = a.shape[0]
    last = np.asarray(last, np.int64)
    rest = np.setdiff1d(np.arange(n), last)
    g = sp.csr_matrix(abs(sp.csr_matrix(a)[rest][:, rest]))
    g = (g + g.T).tocsr()
    g.setdiag(0)
    g.eliminate_zeros()
    if ordering in ("auto", "metis"):
        try:
            import pymetis
        except ImportError:
            if ordering == "metis":
                raise
            ordering = "rcm"
        else:
            adj = pymetis.CSRAdjacency(adj_starts=g.indptr.astype(np.int64), adjacent=g.indices.astype(np.int64))
            perm, _ = pymetis.nested_dissection(adj)
            return np.concatenate([rest[np.asarray(perm, np.int64)], last])
    if ordering != "rcm":
        raise ValueError(f"ordering must be 'auto', 'metis' or 'rcm'; got {ordering!r}")
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    return np.concatenate([rest[reverse_cuthill_mckee(g, symmetric_mode=True)], last])


def flexibility_last(Z: sp.spmatrix, dofs: np.ndarray, ordering: str = "auto") -> tuple[np.ndarray, dict]:
    """``(Z^-1)[dofs, dofs]`` of a complex symmetric dynamic stiffness, from the last block
    of one sparse LU (the idea of :func:`railvib.statics.flexibility_at`, complex).

    ``Z`` in :func:`fill_ordering` with ``dofs`` last is factorised by SuperLU in that
    (natural) order without pivoting (symmetric mode), ``P Z P^T = L U``; the inverse's
    trailing block is then ``U_ss^-1 L_ss^-1`` from the factors' trailing blocks alone, with
    no solve for the other DOFs. If SuperLU pivoted or re-ordered the trailing DOFs anyway,
    the columns are solved for instead (``health["route"]``).

    Returns
    -------
    G : (m, m) complex, m/N
    health : dict
        ``n``, ``m``, ``lu_nnz`` (L + U entries), ``route``, ``seconds``.
    """
    t0 = time.perf_counter()
    dofs = np.asarray(dofs, np.int64)
    n, m = Z.shape[0], dofs.size
    p = fill_ordering(Z, dofs, ordering)
    A = sp.csc_matrix(sp.csr_matrix(Z)[p][:, p])
    lu = spla.splu(A, permc_spec="NATURAL", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
    nnz = int(lu.L.nnz + lu.U.nnz)
    tail = np.arange(n - m, n)
    if np.array_equal(lu.perm_r[tail], tail) and np.array_equal(lu.perm_c[tail], tail) \
            and np.array_equal(np.sort(lu.perm_r[:n - m]), np.arange(n - m)):
        L = lu.L.tocsc()[n - m:, n - m:].toarray()
        U = lu.U.tocsc()[n - m:, n - m:].toarray()
        inv_u = sla.solve_triangular(U, np.eye(m), lower=False)
        G = sla.solve_triangular(L, inv_u.T, lower=True, unit_diagonal=True, trans="T").T
        route = "last block"
    else:
        rhs = np.zeros((n, m), complex)
        rhs[tail, np.arange(m)] = 1.0
        G = np.empty((m, m), complex)
        for j in range(0, m, 64):
            G[:, j:j + 64] = lu.solve(rhs[:, j:j + 64])[tail]
        route = "solves"
    return G, dict(n=int(n), m=int(m), lu_nnz=nnz, route=route, seconds=round(time.perf_counter() - t0, 3))


def _block_inverse(Z, dofs, ordering):
    if ordering == "pardiso":
        return schur_pardiso(Z, dofs)
    return flexibility_last(Z, dofs, ordering)


def _mkl_rt():
    """MKL's runtime library (``RAILVIB_MKL_RT`` or ``mkl_rt`` on the library path), or None."""
    import ctypes
    import ctypes.util
    import os

    path = os.environ.get("RAILVIB_MKL_RT") or ctypes.util.find_library("mkl_rt")
    if not path:
        return None
    os.environ.setdefault("MKL_THREADING_LAYER", "GNU")
    try:
        return ctypes.CDLL(path)
    except OSError:
        return None


def schur_pardiso(Z: sp.spmatrix, dofs: np.ndarray, threads: int = 2) -> tuple[np.ndarray, dict]:
    """``(Z^-1)[dofs, dofs]`` of a complex symmetric ``Z`` by MKL PARDISO (complex symmetric,
    ``mtype`` 6, METIS ordering, Bunch-Kaufman pivoting): the factorisation returns the
    Schur complement ``S = Z_ss - Z_si Z_ii^-1 Z_is`` on ``dofs`` (``iparm[35] = 1``), whose
    inverse is the asked block. Needs MKL (``RAILVIB_MKL_RT``: path of libmkl_rt).
    """
    import ctypes

    lib = _mkl_rt()
    if lib is None:
        raise RuntimeError("MKL PARDISO not found: set RAILVIB_MKL_RT to libmkl_rt's path")
    t0 = time.perf_counter()
    lib.MKL_Set_Num_Threads(ctypes.c_int(int(threads)))
    A = sp.triu(sp.csr_matrix(Z, dtype=complex), format="csr")
    A.sort_indices()
    A.sum_duplicates()
    n, m = A.shape[0], int(np.asarray(dofs).size)
    data = np.ascontiguousarray(A.data, complex)
    ia = np.ascontiguousarray(A.indptr, np.int32)
    ja = np.ascontiguousarray(A.indices, np.int32)
    pt = np.zeros(64, np.int64)
    iparm = np.zeros(64, np.int32)
    iparm[[0, 1, 7, 9, 17, 34, 35]] = [1, 2, 2, 8, -1, 1, 1]  # own values, METIS, 2 refinements, 1e-8 pivots,
    #                                                       report nnz(LU), 0-based, Schur
    perm = np.zeros(n, np.int32)
    perm[np.asarray(dofs, np.int64)] = 1
    x = np.zeros(m * m, complex)
    b = np.zeros(n, complex)
    err = ctypes.c_int32(0)
    P, I32 = ctypes.c_void_p, ctypes.c_int32

    def call(phase, nrhs=0):
        lib.pardiso(pt.ctypes.data_as(P), ctypes.byref(I32(1)), ctypes.byref(I32(1)), ctypes.byref(I32(6)),
                    ctypes.byref(I32(phase)), ctypes.byref(I32(n)), data.ctypes.data_as(P), ia.ctypes.data_as(P),
                    ja.ctypes.data_as(P), perm.ctypes.data_as(P), ctypes.byref(I32(nrhs)), iparm.ctypes.data_as(P),
                    ctypes.byref(I32(0)), b.ctypes.data_as(P), x.ctypes.data_as(P), ctypes.byref(err))
        if err.value != 0:
            code = err.value
            call(-1)
            raise RuntimeError(f"PARDISO phase {phase} failed with error {code}")

    try:
        call(12, nrhs=m)                                    # analysis, factorisation, Schur complement
        S = x.reshape(m, m).copy()
        nnz = int(iparm[17])
        perturbed = int(iparm[13])
    finally:
        call(-1)                                            # release
    order = np.argsort(np.asarray(dofs, np.int64), kind="stable")   # S is in increasing DOF order
    S = S[np.ix_(np.argsort(order), np.argsort(order))]
    S = 0.5 * (S + S.T)
    G = sla.solve(S, np.eye(m, dtype=complex), assume_a="sym")
    return G, dict(n=int(n), m=m, lu_nnz=nnz, route="pardiso schur", perturbed_pivots=perturbed,
                   seconds=round(time.perf_counter() - t0, 3))


@dataclass
class Ties:
    """The tie rows of every ground surface DOF under the track, and the subsets that a
    lattice spacing selects.

    Attributes
    ----------
    Cg : csr (n_c, ground n), selection; Ct : csr (n_c, track n_kept), interpolation weights
    subsets : dict
        spacing (None or m) -> positions (into the rows of Cg) of that spacing's rows.
    """

    Cg: sp.csr_matrix
    Ct: sp.csr_matrix
    subsets: dict


def ties(ground: Side, track: Side, spacings=(None,)) -> Ties:
    """:func:`railvib.system.track_ground_constraints` at every point and at each spacing."""
    Cg, Ct = track_ground_constraints(ground.dofs, track.dofs, constraint_spacing_m=None)
    where = {int(g): r for r, g in enumerate(Cg.indices)}
    subsets = {}
    for s in spacings:
        cg, ct = track_ground_constraints(ground.dofs, track.dofs, constraint_spacing_m=s)
        pos = np.array([where[int(g)] for g in cg.indices], np.int64)
        if abs(ct - Ct[pos]).max() > 1e-12:
            raise AssertionError(f"the rows of spacing {s} are not a subset of the full rows")
        subsets[s] = pos
    return Ties(Cg=Cg, Ct=Ct, subsets=subsets)


def rail_order(track: Side) -> tuple[np.ndarray, np.ndarray]:
    """The track's vertical rail DOFs (indices into its kept DOFs) sorted by y, and their y (m)."""
    rail = track.dofs.group("rail")
    y = track.dofs.coords[rail, 1]
    order = np.argsort(y, kind="stable")
    return rail[order], y[order]


def frequency_response(ground: Side, track: Side, freq_hz, *, spacings=(None,), rail_nodes=None,
                       ordering: str = "auto", progress=None) -> dict:
    """Rail receptances and receiver responses of the directly assembled system.

    Parameters
    ----------
    ground, track : Side
        :func:`ground_side`, :func:`track_side`.
    freq_hz : (n_f,) Hz (0 allowed: the statics)
    spacings : sequence of None or float
        Tie sets: None every ground surface DOF under the track (the reference), a float
        the lattice of :func:`railvib.system.track_ground_constraints` at that spacing (m).
    rail_nodes : (n_in,) int, optional
        Loaded rail nodes (indices into the y-sorted rail nodes); default all.
    ordering : str
        "pardiso": MKL PARDISO's Schur complement (:func:`schur_pardiso`); else SuperLU's
        last block (:func:`flexibility_last`) in :func:`fill_ordering`'s ordering ("auto":
        METIS nested dissection when pymetis is installed).

    Returns
    -------
    dict
        ``rail_y_m`` (n_rail,); ``freq_hz``; per spacing key ``str(spacing)``:
        ``H_rail`` (n_f, n_rail, n_in) complex m/N (vertical rail displacement per vertical
        rail force), ``H_recv`` (n_f, n_recv, 3, n_in) complex m/N (receiver x, y, z
        displacement per rail force; velocity = i omega times it); ``n_ties``; ``seconds``
        (n_f,); ``health`` of the last frequency's two factorisations (:func:`flexibility_last`).
    """
    say = progress or (lambda s: None)
    tie = ties(ground, track, spacings)
    rail, y = rail_order(track)
    rail_nodes = np.arange(rail.size) if rail_nodes is None else np.asarray(rail_nodes, np.int64)
    gdof = tie.Cg.indices                                  # ground DOF of each tie row
    recv = ground.dofs.group("receivers")
    g_last, g_pos = np.unique(np.concatenate([gdof, recv]), return_inverse=True)
    g_tie, g_recv = g_pos[:gdof.size], g_pos[gdof.size:]
    B = sp.vstack([track.out[rail], tie.Ct @ track.out], format="csc")   # rail DOFs and tie combinations from q
    t_last = np.flatnonzero(np.diff(B.indptr) > 0)         # the track DOFs q they read
    B = B[:, t_last].toarray()
    n_r = rail.size
    freq = np.atleast_1d(np.asarray(freq_hz, float))
    out = {str(s): dict(H_rail=np.zeros((freq.size, n_r, rail_nodes.size), complex),
                        H_recv=np.zeros((freq.size, recv.size // 3, 3, rail_nodes.size), complex),
                        n_ties=int(tie.subsets[s].size)) for s in spacings}
    seconds, health = [], {}
    for k, f in enumerate(freq):
        t0 = time.perf_counter()
        Gl, health["ground"] = _block_inverse(ground.dynamic_stiffness(f), g_last, ordering)
        G_cc, G_xc = Gl[np.ix_(g_tie, g_tie)], Gl[np.ix_(g_recv, g_tie)]
        Fl, health["track"] = _block_inverse(track.dynamic_stiffness(f), t_last, ordering)
        Ft = B @ Fl @ B.T                                  # complex symmetric
        F_rr, F_rc, F_cc = Ft[:n_r, :n_r], Ft[:n_r, n_r:], Ft[n_r:, n_r:]
        for s in spacings:
            p = tie.subsets[s]
            S = G_cc[np.ix_(p, p)] + F_cc[np.ix_(p, p)]
            lam = sla.solve(S, F_rc[rail_nodes][:, p].T)   # tie forces on the ground per rail force
            o = out[str(s)]
            o["H_rail"][k] = F_rr[:, rail_nodes] - F_rc[:, p] @ lam
            o["H_recv"][k] = (G_xc[:, p] @ lam).reshape(-1, 3, rail_nodes.size)
        seconds.append(time.perf_counter() - t0)
        say(f"f = {f:g} Hz: {seconds[-1]:.1f} s; ground {health['ground']}, track {health['track']}")
    return dict(freq_hz=freq, rail_y_m=y, rail_nodes=rail_nodes, seconds=np.asarray(seconds), health=health,
                n_ground=int(ground.K.shape[0]), n_track=int(track.K.shape[0]), n_ties_all=int(gdof.size), **out)
