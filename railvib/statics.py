"""Static flexibility of the untruncated models, and the quasi-static correction of the
truncated track-ground modal model at the rail.

Why: the coupled track-ground modes stop at ``track_ground_coupling`` (35.6 Hz on the
default preset). A truncated modal series of a point flexibility ripples along the rail
with the wavelength of the highest modes kept (measured on the default reference system,
``python benchmarks/rail_static_flexibility.py``: the modal part of the rail's static
point flexibility varies by a factor of ten with a period of about 3.5 m). A wheel rolling
at speed v over that ripple sees a parametric excitation at v / 3.5 m that the smooth
rail of the real track does not have. The cure is the classic static (residual
flexibility) correction of component-mode synthesis (MacNeal 1971; Craig & Kurdila,
*Fundamentals of Structural Dynamics*, Sec. 17.6): the flexibility the kept modes miss,

    R = F_full - 2 Re sum_r U_r W_r^T / (-lambda_r),

added to the rail as an instantaneous (quasi-static) term, where ``F_full`` is the static
flexibility of the untruncated model at the rail nodes. It replaces the residual of the
truncated *track* modes alone (:func:`railvib.track.modes.rail_residual_flexibility`),
which missed the ground's share.

The untruncated model, statically (the dampers are viscous and carry no static load):

* the ground: every block's 4th-order SBP stiffness (:func:`railvib.fdgrid.system_matrices`)
  with the fixed ends and the symmetry plane held (:data:`railvib.soil.HELD_FACES`), the
  blocks joined at every coincident face DOF, as the ground chain joins them when
  ``ground_constraint_points: all`` (its coupled layers then equal the single layered
  block, so merging coincident DOFs *is* that coupling);
* the FE track (:func:`railvib.track.assemble.assemble_track`);
* the two tied at **every** ground surface DOF under the track (the continuous support the
  thinned lattice of Sec. 3.10 approximates for the modal coupling: the lattice exists to
  keep the constraint count below the mode count, which the static problem does not
  have; the statics of the track on a few point supports of the FD grid would measure the
  grid's point-load singularity, not the track).

The ground's part is reduced to its flexibility ``G`` at the surface DOFs under the track
by one banded Cholesky factorisation, those DOFs ordered last so that ``G`` comes from the
factor's last block (:func:`flexibility_at`); the track's by one sparse factorisation;
the two are joined by the Lagrange-multiplier (dual) assembly of their flexibilities
(:func:`couple_flexibilities`).

Units: m, N, m/N throughout. Coordinates as in :mod:`railvib.ground` (x lateral from the
symmetry plane, y along the track, z downwards from the ground surface).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order

from railvib import fdgrid, soil
from railvib.material import Material

__all__ = ["block_stiffness", "merged_stiffness", "last_band_ordering", "flexibility_at",
           "ground_static_flexibility", "couple_flexibilities", "modal_static_flexibility",
           "static_correction", "full_rail_flexibility", "ground_blocks", "save_ground_statics",
           "load_ground_statics", "save_rail_statics", "load_rail_statics", "with_static_correction",
           "COORD_TOL_M"]

#: Two DOFs of different blocks within this distance (m), with the same component, are one DOF.
COORD_TOL_M = 1e-6


def block_stiffness(*, size_m, spacing_m, material: Material, offset_m=(0.0, 0.0, 0.0), held=True):
    """The SBP stiffness of one ground block on its free (not held) DOFs.

    Parameters
    ----------
    size_m, spacing_m : (3,) floats, m
        Block size and requested cell sizes (as :func:`railvib.soil.layer_modes`).
    material : railvib.material.Material
    offset_m : (3,) floats, m
        Position of the block's corner (x0, y0, depth of its top face).
    held : bool or mapping
        Held faces (:func:`railvib.soil.held_faces`).

    Returns
    -------
    K : csr (n, n), N/m
    coords : (n, 3) float, m
    component : (n,) int
    """
    grid = fdgrid.Grid.from_size(tuple(size_m), tuple(spacing_m), scheme="sbp4")
    k, _ = fdgrid.system_matrices(grid, material)
    xyz, comp = grid.coords()
    free = np.flatnonzero(~soil.held_dofs(grid, held)) if soil.held_faces(held) else np.arange(grid.ndof)
    k = sp.csr_matrix(k)[free][:, free]
    return k.tocsr(), xyz[free] + np.asarray(offset_m, float)[None, :], np.asarray(comp)[free]


def merged_stiffness(blocks: list) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
    """Blocks joined at every coincident DOF (same position within :data:`COORD_TOL_M`,
    same component): the stiffness of the whole, N/m.

    Parameters
    ----------
    blocks : list of (K, coords, component) from :func:`block_stiffness`

    Returns
    -------
    K : csr (n, n), N/m
    coords : (n, 3) float, m
    component : (n,) int
    """
    keys = np.vstack([np.column_stack([np.round(c / COORD_TOL_M).astype(np.int64), cp])
                      for _, c, cp in blocks])
    uniq, inv = np.unique(keys, axis=0, return_inverse=True)
    inv = np.asarray(inv).ravel()
    rows, cols, vals, off = [], [], [], 0
    for k, _, _ in blocks:
        glob = inv[off:off + k.shape[0]]
        kc = k.tocoo()
        rows.append(glob[kc.row])
        cols.append(glob[kc.col])
        vals.append(kc.data)
        off += k.shape[0]
    n = uniq.shape[0]
    K = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    return K, uniq[:, :3] * COORD_TOL_M, uniq[:, 3].astype(np.int8)


def last_band_ordering(a: sp.spmatrix, last: np.ndarray) -> np.ndarray:
    """A banded ordering of ``a``'s graph that ends with the DOFs ``last``.

    Breadth-first levels grown from the whole set ``last`` (through a virtual root joined
    to each of them), reversed: a reverse Cuthill-McKee-like ordering whose last entries
    are ``last`` (in their given order). Returns the permutation ``p`` (``a[p][:, p]``).
    """
    a = sp.csr_matrix(a)
    n = a.shape[0]
    last = np.asarray(last, dtype=np.int64)
    if last.size == 0 or np.unique(last).size != last.size or last.min() < 0 or last.max() >= n:
        raise ValueError(f"last must be distinct DOF indices in [0, {n}); got {last.size} entries")
    root = sp.csr_matrix((np.ones(last.size), (np.full(last.size, n), last)), shape=(n + 1, n + 1))
    graph = sp.bmat([[a, None], [None, sp.csr_matrix((1, 1))]], format="csr") + root + root.T
    order = breadth_first_order(graph, n, directed=False, return_predecessors=False)
    if order.size != n + 1:
        raise ValueError(f"the stiffness graph is not connected to the DOFs asked for "
                         f"({order.size - 1} of {n} reached)")
    rest = order[1:][~np.isin(order[1:], last)]
    return np.concatenate([rest[::-1], last])


def flexibility_at(K: sp.spmatrix, dofs: np.ndarray, progress=None) -> tuple[np.ndarray, dict]:
    """``(K^-1)[dofs, dofs]`` of a symmetric positive definite stiffness, m/N.

    One banded Cholesky factorisation ``K = U^T U`` (LAPACK ``pbtrf``, BLAS-3) in
    :func:`last_band_ordering` with ``dofs`` last: then ``(K^-1)[dofs, dofs] =
    U_ss^-1 U_ss^-T`` from the factor's last block alone, with no solve for the other
    DOFs.

    Returns
    -------
    G : (n_dofs, n_dofs) float, symmetric, m/N
    health : dict
        ``n_dofs``, ``bandwidth``, ``band_gb`` (storage), ``seconds``.
    """
    say = progress or (lambda s: None)
    t0 = time.perf_counter()
    dofs = np.asarray(dofs, dtype=np.int64)
    p = last_band_ordering(K, dofs)
    A = sp.csr_matrix(K)[p][:, p].tocoo()
    up = A.row <= A.col
    b = int((A.col[up] - A.row[up]).max(initial=0))
    n = A.shape[0]
    say(f"static flexibility: {n} DOFs, {dofs.size} asked for, bandwidth {b}, band {8e-9 * (b + 1) * n:.2f} GB")
    ab = np.zeros((b + 1, n))
    ab[b + A.row[up] - A.col[up], A.col[up]] = A.data[up]
    del A
    try:
        u = sla.cholesky_banded(ab, overwrite_ab=True, lower=False, check_finite=False)
    except np.linalg.LinAlgError as err:
        raise ValueError(f"the stiffness is not positive definite ({err}): a block is not held") from None
    m = dofs.size
    u_ss = np.zeros((m, m))
    cols = np.arange(n - m, n)
    for d in range(min(b, m - 1) + 1):          # band row b - d holds U[j - d, j]
        j = cols[d:]
        u_ss[j - d - (n - m), j - (n - m)] = u[b - d, j]
    inv_u = sla.solve_triangular(u_ss, np.eye(m), lower=False)
    G = inv_u @ inv_u.T
    seconds = time.perf_counter() - t0
    say(f"  factor and last block: {seconds:.1f} s")
    return 0.5 * (G + G.T), dict(n_dofs=int(n), n_asked=int(m), bandwidth=b, band_gb=8e-9 * (b + 1) * n,
                                 seconds=round(seconds, 3))


def ground_static_flexibility(blocks: list[dict], *, track_half_width_m: float, progress=None) -> dict:
    """The full ground's static flexibility at its surface DOFs under the track, m/N.

    Parameters
    ----------
    blocks : list of dict
        Per block: ``size_m``, ``spacing_m``, ``offset_m`` (m), ``material``
        (:class:`railvib.material.Material`), ``held`` (as :func:`block_stiffness`).
    track_half_width_m : float, m
        The DOFs of the surface z = 0 with x <= this (the ground's ``track_interface``
        group, :func:`railvib.ground.absorbing_ground`).

    Returns
    -------
    dict
        ``flexibility_m_n`` (n, n), ``coords`` (n, 3) m, ``component`` (n,), ``health``.
    """
    say = progress or (lambda s: None)
    parts = [block_stiffness(size_m=b["size_m"], spacing_m=b["spacing_m"], material=b["material"],
                             offset_m=b.get("offset_m", (0.0, 0.0, 0.0)), held=b.get("held", True))
             for b in blocks]
    K, xyz, comp = merged_stiffness(parts)
    say(f"ground: {len(blocks)} blocks, {sum(k.shape[0] for k, _, _ in parts)} block DOFs, {K.shape[0]} joined")
    under = np.flatnonzero((np.abs(xyz[:, 2]) < COORD_TOL_M) & (xyz[:, 0] <= track_half_width_m + 1e-9))
    if under.size == 0:
        raise ValueError(f"no ground surface DOF lies under the track (x <= {track_half_width_m} m)")
    G, health = flexibility_at(K, under, progress=say)
    health.update(n_blocks=len(blocks), n_block_dofs=int(sum(k.shape[0] for k, _, _ in parts)))
    return dict(flexibility_m_n=G, coords=xyz[under], component=comp[under], health=health)


def couple_flexibilities(F_rr, F_rc, F_cc, G_cc) -> np.ndarray:
    """Rail flexibility of a track tied to a ground at constraint points, m/N.

    The track's static flexibility at the rail (``r``) and at its constraint
    combinations ``c`` (``C_t u_t``), the ground's at the same points (``C_g u_g``); the
    tie ``C_g u_g = C_t u_t`` transmits forces ``lambda`` (on the ground, minus on the
    track): ``(G_cc + F_cc) lambda = F_cr f``, so

        F = F_rr - F_rc (G_cc + F_cc)^-1 F_cr

    (the dual, Lagrange-multiplier assembly of the two flexibilities at zero frequency).

    Parameters
    ----------
    F_rr : (n_r, n_r), F_rc : (n_r, n_c), F_cc : (n_c, n_c), G_cc : (n_c, n_c); m/N
    """
    F_rr, F_rc = np.asarray(F_rr, float), np.asarray(F_rc, float)
    S = np.asarray(G_cc, float) + np.asarray(F_cc, float)
    F = F_rr - F_rc @ sla.solve(0.5 * (S + S.T), F_rc.T, assume_a="pos")
    return 0.5 * (F + F.T)


def modal_static_flexibility(eigenvalues, u, w) -> np.ndarray:
    """``2 Re sum_r u_r w_r^T / (-lambda_r)``: the static flexibility the damped modes
    carry (the zero-frequency limit of :func:`railvib.axle_loads.rail_receptance`'s
    modal sum), m/N; ``u``, ``w`` (n, n_modes) right and left shapes, m sqrt(s/kg)."""
    lam = np.asarray(eigenvalues, complex)
    return 2.0 * np.real((np.asarray(u) / (-lam)[None, :]) @ np.asarray(w).T)


def static_correction(F_full, F_modal, rail_y_m) -> tuple[np.ndarray, dict]:
    """``R = F_full - F_modal``, made positive semi-definite, and the figures that show
    what it corrects.

    A cut modal series of a stiffer-than-full (Ritz) model leaves a positive
    semi-definite residual. The coupled modes tie the track to the ground at a thinned
    lattice only (Sec. 3.10), so where the track is soft against the ground (a soft
    ballast, mat or embankment) the modes can carry more flexibility at some rail nodes
    than the continuously tied full model has: ``R`` then has negative eigenvalues. As an
    instantaneous term a negative flexibility would make the wheel's contact problem
    ill-posed (a contact Newton iteration diverged on such a case), so the negative part
    is removed: ``R`` is replaced by its nearest positive semi-definite matrix (negative
    eigenvalues set to zero), and the health says by how much.

    Returns
    -------
    R : (n, n) float, symmetric positive semi-definite, m/N
    health : dict
        Point flexibilities (diagonal) 2 m inside the rail ends, nm/N: ``full_min/max``,
        ``modal_min/max`` and ``total_min/max`` (modal plus ``R``: what the wheels see);
        ``residual_min_eigenvalue_m_n`` and ``residual_max_eigenvalue_m_n`` of
        ``F_full - F_modal`` before the clipping; ``residual_clipped_fraction``: the
        largest diagonal entry of the removed part over the largest of ``R``.
    """
    F_full, F_modal = np.asarray(F_full, float), np.asarray(F_modal, float)
    R, ev_min, ev_max, clipped = nearest_psd(F_full - F_modal)
    y = np.asarray(rail_y_m, float)
    inner = (y > y.min() + 2.0) & (y < y.max() - 2.0)
    if not inner.any():
        inner = np.ones(y.size, bool)
    d_full, d_modal, d_total = np.diag(F_full)[inner], np.diag(F_modal)[inner], np.diag(F_modal + R)[inner]
    health = dict(full_min_nm_n=1e9 * float(d_full.min()), full_max_nm_n=1e9 * float(d_full.max()),
                  modal_min_nm_n=1e9 * float(d_modal.min()), modal_max_nm_n=1e9 * float(d_modal.max()),
                  total_min_nm_n=1e9 * float(d_total.min()), total_max_nm_n=1e9 * float(d_total.max()),
                  residual_min_eigenvalue_m_n=ev_min, residual_max_eigenvalue_m_n=ev_max,
                  residual_clipped_fraction=clipped)
    return R, health


def nearest_psd(A) -> tuple[np.ndarray, float, float, float]:
    """The nearest positive semi-definite matrix of symmetric ``A`` (negative eigenvalues
    set to zero), ``A``'s smallest and largest eigenvalue, and the largest diagonal entry
    removed over the largest kept (0 when nothing is removed)."""
    A = np.asarray(A, float)
    A = 0.5 * (A + A.T)
    ev, vec = np.linalg.eigh(A)
    if ev.size == 0:
        return A, 0.0, 0.0, 0.0
    if ev[0] >= 0.0:
        return A, float(ev[0]), float(ev[-1]), 0.0
    kept = (vec * np.maximum(ev, 0.0)) @ vec.T
    kept = 0.5 * (kept + kept.T)
    removed = float(np.diag(kept - A).max())
    return kept, float(ev[0]), float(ev[-1]), removed / (float(np.abs(np.diag(kept)).max()) or 1.0)


def tie_flexibilities(ground_statics: dict, track, track_config, progress=None) -> dict:
    """The static flexibility blocks of the track and the full ground at their ties.

    The ties are every ground surface DOF under the track (``C_g u_g = C_t u_t``,
    :func:`railvib.system.track_ground_constraints` with no thinning).

    Parameters
    ----------
    ground_statics : dict
        :func:`ground_static_flexibility`'s result.
    track : ModalSet
        The track's DOF fields (its modes are not used): groups "rail" and "interface".
    track_config : dict or TrackSpec
        The track that ``track`` was computed for (re-assembled here).

    Returns
    -------
    dict with, in m/N: ``F_rr`` (n_rail, n_rail; the track's "rail" group order),
    ``F_rc`` (n_rail, n_ties), ``F_cc`` (n_ties, n_ties; ``C_t K_t^-1 C_t^T``), ``G_cc``
    (n_ties, n_ties; the full ground's), and ``tie_coords`` (n_ties, 3), m, and
    ``tie_component`` (n_ties,): the tied ground DOFs, in the ties' order.
    """
    from railvib.modalset import ModalSet
    from railvib.system import track_ground_constraints
    from railvib.track.modes import track_static_flexibility

    say = progress or (lambda s: None)
    coords = np.asarray(ground_statics["coords"], float)
    comp = np.asarray(ground_statics["component"])
    surface = ModalSet(freq_hz=np.zeros(0), shapes=np.zeros((coords.shape[0], 0)), coords=coords,
                       component=comp, groups={"track_interface": np.arange(coords.shape[0])})
    Cg, Ct = track_ground_constraints(surface, track, constraint_spacing_m=None)
    sel = Cg.indices
    G_cc = np.asarray(ground_statics["flexibility_m_n"], float)[np.ix_(sel, sel)]
    say(f"track on the full ground: {sel.size} ties (every ground surface DOF under the track)")
    F_rr, F_rc, F_cc = track_static_flexibility(track_config, Ct)
    return dict(F_rr=F_rr, F_rc=F_rc, F_cc=F_cc, G_cc=G_cc, tie_coords=coords[sel], tie_component=comp[sel])


def full_rail_flexibility(ground_statics: dict, track, track_config, progress=None, *,
                          return_blocks: bool = False):
    """Static flexibility of the track's vertical rail DOFs on the full ground, m/N.

    Parameters as :func:`tie_flexibilities`.

    Returns
    -------
    F : (n_rail, n_rail) float, m/N, in the track's "rail" group order
    health : dict
    blocks : dict, only with ``return_blocks``
        :func:`tie_flexibilities`' blocks (the residual-flexibility coupling's input).
    """
    t0 = time.perf_counter()
    blocks = tie_flexibilities(ground_statics, track, track_config, progress)
    F = couple_flexibilities(blocks["F_rr"], blocks["F_rc"], blocks["F_cc"], blocks["G_cc"])
    health = dict(n_ties=int(blocks["G_cc"].shape[0]), seconds=round(time.perf_counter() - t0, 3))
    return (F, health, blocks) if return_blocks else (F, health)


def ground_blocks(params: list[dict]) -> list[dict]:
    """The blocks of :func:`ground_static_flexibility` from their plain description
    (:meth:`railvib.plan.Plan.ground_statics_blocks`): ``size_m``, ``spacing_m``,
    ``offset_m`` (m), ``youngs_modulus_pa``, ``poisson_ratio``, ``density_kg_m3`` and
    ``held_x0`` (the symmetry plane x = 0 held too: every block but the outer layer-1
    block beside a trench)."""
    out = []
    for b in params:
        material = Material(youngs_modulus_pa=float(b["youngs_modulus_pa"]), poisson_ratio=float(b["poisson_ratio"]),
                            density_kg_m3=float(b["density_kg_m3"]))
        out.append(dict(size_m=tuple(b["size_m"]), spacing_m=tuple(b["spacing_m"]), offset_m=tuple(b["offset_m"]),
                        material=material, held=True if b.get("held_x0", True) else dict(soil.HELD_ENDS)))
    return out


GROUND_KIND = "GroundStatics"
RAIL_KIND = "RailStatics"


def save_ground_statics(path, result: dict, provenance: dict) -> None:
    """Write :func:`ground_static_flexibility`'s result as a stage file (atomic)."""
    from railvib import h5io

    with h5io.atomic_h5(path) as h5:
        h5io.write_header(h5, GROUND_KIND, provenance=provenance, health=result["health"],
                          units={"flexibility_m_n": "m/N", "coords": "m"})
        for name in ("flexibility_m_n", "coords", "component"):
            h5.create_dataset(name, data=result[name])


def load_ground_statics(path) -> dict:
    """Read a :func:`save_ground_statics` file (checked as every stage file)."""
    from railvib import h5io

    return h5io.load_arrays(path, GROUND_KIND, ("flexibility_m_n", "coords", "component"))


TIE_BLOCKS = ("F_rr", "F_rc", "F_cc", "G_cc", "tie_coords", "tie_component")


def save_rail_statics(path, flexibility_m_n: np.ndarray, rail_y_m: np.ndarray, health: dict,
                      provenance: dict, blocks: dict) -> None:
    """Write the full rail flexibility (track "rail" group order) and the tie blocks of
    :func:`tie_flexibilities` as a stage file (atomic)."""
    from railvib import h5io

    units = {"flexibility_m_n": "m/N", "rail_y_m": "m", "tie_coords": "m"}
    units.update({k: "m/N" for k in TIE_BLOCKS[:4]})
    with h5io.atomic_h5(path) as h5:
        h5io.write_header(h5, RAIL_KIND, provenance=provenance, health=health, units=units)
        h5.create_dataset("flexibility_m_n", data=flexibility_m_n)
        h5.create_dataset("rail_y_m", data=rail_y_m)
        for k in TIE_BLOCKS:
            h5.create_dataset(k, data=blocks[k])


def load_rail_statics(path) -> dict:
    """Read a :func:`save_rail_statics` file (checked as every stage file)."""
    from railvib import h5io

    return h5io.load_arrays(path, RAIL_KIND, ("flexibility_m_n", "rail_y_m") + TIE_BLOCKS)


def with_static_correction(irf, flexibility_m_n, rail_y_m):
    """``irf`` (:class:`railvib.system.ModalIRF`, without a residual) with the rail's full
    static correction: ``rail_residual = F_full - F_modal`` (:func:`static_correction`).

    Parameters
    ----------
    irf : ModalIRF
    flexibility_m_n : (n_rail, n_rail), m/N
        :func:`full_rail_flexibility`, in the order of ``rail_y_m``.
    rail_y_m : (n_rail,), m
        The rail nodes' positions along the track; sorted as the IRF's rail nodes.
    """
    y = np.asarray(rail_y_m, float)
    order = np.argsort(y, kind="stable")
    if y.size != irf.rail_y_m.size or not np.allclose(y[order], irf.rail_y_m, atol=1e-6):
        raise ValueError(f"the rail statics' {y.size} rail nodes do not match the IRF's {irf.rail_y_m.size}")
    F = np.asarray(flexibility_m_n, float)[np.ix_(order, order)]
    modal = modal_static_flexibility(irf.eigenvalues, irf.rail_u, irf.rail_w)
    R, health = static_correction(F, modal, irf.rail_y_m)
    h = dict(irf.attrs.get("health", {}))
    h.update(rail_residual=True, static_correction="full: track on the full ground (railvib.statics)",
             **{f"rail_static_{k}": v for k, v in health.items()})
    return irf.replace(rail_residual=R, attrs={**irf.attrs, "health": h})
