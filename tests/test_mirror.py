"""The y-mirror split of the ground chain (railvib.mirror; railvib.ground.y_mirror_classes).

The split is exact only if the rows imposed couple no even mode to an odd one, so each
check compares the split reduction with the unsplit one of the same problem (a
small non-symmetric W-AFDA ground: right and left shapes), and the detection with
hand-made DOF sets and rows where the answer is known.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from railvib import ground, irf, mirror, modal
from railvib.material import Material
from railvib.soil import layer_modes

E, NU, RHO = 200e6, 0.3, 2000.0
SIZE_XY = (2.4, 3.2)             # plan, m
SPACING = (0.4, 0.4, 0.2)        # m
LATTICE_M = 0.8                  # constraint lattice, m: about half the face DOFs


def _points():
    """DOFs on a 3 x 4 point grid (y = 0, 1, 2, 3 m), components 0..2, plus a second
    DOF set at the same points (the shared interface of two stacked blocks)."""
    x, y = np.meshgrid([0.0, 0.5, 1.0], [0.0, 1.0, 2.0, 3.0], indexing="ij")
    pts = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    coords = np.repeat(pts, 3, axis=0)
    comp = np.tile([0, 1, 2], pts.shape[0])
    return np.vstack([coords, coords]), np.concatenate([comp, comp])


def test_dof_mirror_maps_points_components_and_repeated_points():
    coords, comp = _points()
    perm, sign = mirror.dof_mirror(coords, comp, 1, 1.5)
    assert np.array_equal(perm[perm], np.arange(comp.size))               # an involution
    assert np.allclose(coords[perm, 1], 3.0 - coords[:, 1])
    assert np.array_equal(comp[perm], comp)
    half = comp.size // 2
    assert np.all((perm < half) == (np.arange(comp.size) < half))        # j-th occurrence -> j-th
    assert np.array_equal(sign, np.where(comp == 1, -1.0, 1.0))
    assert mirror.dof_mirror(coords, comp, 1, 1.4) is None                # plane off the middle
    assert mirror.dof_mirror(coords[:-1], comp[:-1], 1, 1.5) is None      # a DOF without partner
    with pytest.raises(ValueError, match="axis must be 0, 1 or 2; got 3"):
        mirror.dof_mirror(coords, comp, 3, 1.5)


def test_rows_invariant_accepts_mirror_closed_row_sets_only():
    coords, comp = _points()
    perm, sign = mirror.dof_mirror(coords, comp, 1, 1.5)
    n = comp.size
    i = int(np.flatnonzero((coords[:, 1] == 0.0) & (comp == 1))[0])
    j = int(perm[i])
    sel = modal.selection_matrix(n, [i, j])
    assert mirror.rows_invariant(sel, perm, sign)
    assert not mirror.rows_invariant(modal.selection_matrix(n, [i]), perm, sign)
    assert mirror.rows_invariant(sel, perm, sign, weights=[2.0, 2.0])
    assert not mirror.rows_invariant(sel, perm, sign, weights=[2.0, 3.0])
    # a coupling row u_a - u_b and its mirror (u_y flips sign: the row up to sign)
    a, b = i, i + n // 2
    pair = sp.csr_matrix(([1.0, -1.0, 1.0, -1.0], ([0, 0, 1, 1], [a, b, perm[a], perm[b]])), shape=(2, n))
    assert mirror.rows_invariant(pair, perm, sign)
    assert not mirror.rows_invariant(pair[:1], perm, sign)


def test_row_mirror_pairs_rows_and_class_rows_constrain_each_parity_as_all_rows():
    coords, comp = _points()
    perm, sign = mirror.dof_mirror(coords, comp, 1, 1.5)
    n = comp.size
    half = n // 2
    y0 = np.flatnonzero((coords[:, 1] == 0.0) & (np.arange(n) < half))
    ux, uy = int(y0[comp[y0] == 0][0]), int(y0[comp[y0] == 1][0])
    mid = int(np.flatnonzero((coords[:, 1] == 1.0) & (comp == 0) & (np.arange(n) < half))[0])
    # rows: u_x at y = 0 and its mirror (y = 3), a coupling row u_y(a) - u_y(b) and its
    # mirror, the self-mirrored sum u_x(y=1) + u_x(y=2) (even) and difference (odd),
    # and a repeat of the first row with its sign flipped
    rows = [{ux: 1.0}, {int(perm[ux]): 1.0}, {uy: 1.0, uy + half: -1.0},
            {int(perm[uy]): 1.0, int(perm[uy]) + half: -1.0},
            {mid: 1.0, int(perm[mid]): 1.0}, {mid: 1.0, int(perm[mid]): -1.0}, {ux: -1.0}]
    C = sp.lil_matrix((len(rows), n))
    for i, r in enumerate(rows):
        for j, v in r.items():
            C[i, j] = v
    C = C.tocsr()
    rm = mirror.row_mirror(C, perm, sign)
    assert rm.partner.tolist() == [1, 0, 3, 2, 4, 5, 1] and rm.first.tolist() == [0, 1, 2, 3, 4, 5, 0]
    assert rm.sign.tolist() == [1.0, 1.0, -1.0, -1.0, 1.0, -1.0, -1.0]    # u_y flips; the repeat is -row 0
    assert mirror.class_rows(rm, 1).tolist() == [0, 2, 4]
    assert mirror.class_rows(rm, -1).tolist() == [0, 2, 5]
    # on fields of either parity the kept rows impose what all rows do
    rng = np.random.default_rng(3)
    v = rng.standard_normal((n, 40))
    dense = C.toarray()
    for p in (1, -1):
        fields = v + p * sign[:, None] * v[perm]           # P u = p u
        kept = dense[mirror.class_rows(rm, p)]
        assert np.linalg.matrix_rank(dense @ fields) == np.linalg.matrix_rank(kept @ fields) == kept.shape[0]
        null = sla.null_space(kept @ fields)
        assert np.abs(dense @ fields @ null).max() < 1e-12
    assert mirror.row_mirror(C[:1], perm, sign) is None                  # its mirror image is missing
    with pytest.raises(ValueError, match="parity must be"):
        mirror.class_rows(rm, 0)


def test_mode_parity_of_even_odd_and_mixed_fields():
    coords, comp = _points()
    perm, sign = mirror.dof_mirror(coords, comp, 1, 1.5)
    rng = np.random.default_rng(1)
    v = rng.standard_normal(comp.size)
    even = v + sign * v[perm]
    odd = v - sign * v[perm]
    par, res = mirror.mode_parity(np.column_stack([even, odd]), perm, sign)
    assert par.tolist() == [1, -1] and res < 1e-15
    par1, res1 = mirror.mode_parity(np.column_stack([even, odd, odd]), perm, sign, chunk=2)
    assert par1.tolist() == [1, -1, -1] and res1 < 1e-15
    _, res_mixed = mirror.mode_parity(np.column_stack([even + 0.1 * odd]), perm, sign)
    assert res_mixed > 0.05


@pytest.fixture(scope="module")
def layers():
    out = []
    for k, (t, e_ratio) in enumerate(((1.0, 1.0), (1.2, 3.0))):
        ms = layer_modes(size_m=(*SIZE_XY, t), spacing_m=SPACING, material=Material(E * e_ratio, NU, RHO),
                         f_max_hz=400.0)
        out.append(ground.place_layer(ms, 0.0 if k == 0 else 1.0, f"L{k + 1}"))
    return out


def test_layer_modes_have_definite_y_parity(layers):
    ms = layers[0]
    assert not ms.is_symmetric                       # W-AFDA: right and left shapes differ
    classes, info = ground.y_mirror_classes(layers, sp.csr_matrix((0, sum(m.ndof for m in layers))))
    assert info["mirror_split"] and info["parity_residual"] < 1e-12, info
    assert info["n_even"] + info["n_odd"] == sum(m.n_modes for m in layers)
    assert 0.4 < info["n_even"] / classes.size < 0.6


def _projector(ms, X):
    return ms.shapes @ (ms.left.T @ X)


def test_mirror_split_fixing_and_dampers_equal_the_unsplit_reductions(layers):
    kw = dict(size_y_m=SIZE_XY[1], f_max_hz=150.0, constraint_spacing_m=LATTICE_M)
    split = ground.fixed_ground(layers, mirror_split=True, **kw)
    whole = ground.fixed_ground(layers, mirror_split=False, **kw)
    info = split.attrs["health"]["mirror"]
    assert info["mirror_split"], info
    assert whole.attrs["health"]["mirror"] == {"mirror_split": False, "reason": "disabled"}
    assert split.n_modes == whole.n_modes > 20
    assert np.abs(split.freq_hz - whole.freq_hz).max() < 1e-9 * whole.freq_hz.max()
    X = np.random.default_rng(0).standard_normal((split.ndof, 4))
    p_split, p_whole = _projector(split, X), _projector(whole, X)
    assert np.linalg.norm(p_split - p_whole) < 1e-8 * np.linalg.norm(p_whole)
    h = split.attrs["health"]
    assert h["mirror_rows_formed"] < 0.6 * split.ndof        # the shapes formed on half the rows, mirrored
    assert "mirror_rows_formed" not in whole.attrs["health"]
    assert h["constraint_rank"] == whole.attrs["health"]["constraint_rank"]
    # each class constrained by one row of each mirror pair of rows (about half the rows)
    rows_used = [c["constraint_rows"] for c in h["symmetry_classes"].values()]
    assert h["n_constraints"] == whole.attrs["health"]["n_constraints"]
    assert all(r < 0.6 * h["n_constraints"] for r in rows_used), (rows_used, h["n_constraints"])
    assert sum(c["modes_kept"] for c in h["symmetry_classes"].values()) == split.n_modes
    # dampers on the bottom and far side: the damped state problem splits as well
    dms = modal.damp(split, beta_s=4e-4)
    mats = [(f"L{k + 1}", ground.SoilLayer(t, Material(E * r, NU, RHO)))
            for k, (t, r) in enumerate(((1.0, 1.0), (1.2, 3.0)))]
    C, c = ground.boundary_dampers(dms, mats, size_x_m=SIZE_XY[0], size_y_m=SIZE_XY[1], spacing_xy_m=0.4,
                                   nz_cells=round(1.0 / SPACING[2]))
    classes, info = ground.y_mirror_classes([dms], C, c)
    assert info["mirror_split"], info
    a = modal.add_dampers(dms, C, c, classes=classes)
    b = modal.add_dampers(dms, C, c)
    assert a.n_modes == b.n_modes
    assert np.abs(a.eigenvalues - b.eigenvalues).max() < 1e-9 * np.abs(b.eigenvalues).max()
    t = np.linspace(0.0, 0.2, 101)
    dofs = [0, split.ndof // 3, split.ndof - 1]
    ha, hb = irf.impulse_response(a, dofs, dofs, t), irf.impulse_response(b, dofs, dofs, t)
    assert np.abs(ha - hb).max() < 1e-8 * np.abs(hb).max()
    # the result on the surface only (rows formed in blocks) equals the full result's rows
    top = dms.group("face_z0")
    top = top[np.abs(dms.coords[top, 2]) < 1e-9]
    s = modal.add_dampers(dms, C, c, classes=classes, dofs=top)
    assert s.ndof == top.size and np.array_equal(s.eigenvalues, a.eigenvalues)
    assert np.abs(s.shapes - a.shapes[top]).max() <= 1e-13 * np.abs(a.shapes).max()
    assert np.abs(s.left_shapes - a.left_shapes[top]).max() <= 1e-13 * np.abs(a.left_shapes).max()
    assert np.array_equal(s.coords, a.coords[top]) and s.group("face_z0").size == top.size
    # the two classes' dgeev at once (one in a forked worker): the same result
    w = modal.add_dampers(dms, C, c, classes=classes, dofs=top, workers=2)
    assert np.abs(w.eigenvalues - s.eigenvalues).max() <= 1e-12 * np.abs(s.eigenvalues).max()
    assert np.abs(w.shapes - s.shapes).max() <= 1e-9 * np.abs(s.shapes).max()
    assert np.abs(w.left_shapes - s.left_shapes).max() <= 1e-9 * np.abs(s.left_shapes).max()
    assert w.attrs["health"]["symmetry_classes"] == s.attrs["health"]["symmetry_classes"]
    assert (w.attrs["health"]["dgeev_at_once"], s.attrs["health"]["dgeev_at_once"]) == (2, 1)
    # on one DOF of each mirror pair (half the dampers, half the kept rows, the rest mirrored)
    ys = dms.coords[:, 1]
    dof_map = mirror.dof_mirror(dms.coords, dms.component, 1, 0.5 * (ys.min() + ys.max()))
    h = modal.add_dampers(dms, C, c, classes=classes, dofs=top, mirror=dof_map)
    assert h.attrs["health"]["mirror_half_rows"] < 0.6 * top.size
    assert h.attrs["health"]["mirror_half_dampers"] < 0.6 * np.unique(sp.csr_matrix(C).indices).size
    assert np.abs(h.eigenvalues - s.eigenvalues).max() <= 1e-12 * np.abs(s.eigenvalues).max()
    sgn = np.sign(np.real(np.sum(np.conj(s.shapes) * h.shapes, axis=0)))     # each mode up to its sign
    assert np.abs(h.shapes - s.shapes * sgn).max() <= 1e-9 * np.abs(s.shapes).max()
    assert np.abs(h.left_shapes - s.left_shapes * sgn).max() <= 1e-9 * np.abs(s.left_shapes).max()
    # bad mirror input is refused before the solve
    with pytest.raises(ValueError, match="mirror needs classes"):
        modal.add_dampers(dms, C, c, dofs=top, mirror=dof_map)
    with pytest.raises(ValueError, match="not mapped onto themselves"):
        modal.add_dampers(dms, C, c * np.linspace(1.0, 2.0, c.size), classes=classes, dofs=top, mirror=dof_map)
    with pytest.raises(ValueError, match="mirror: the kept DOFs are not mapped onto themselves"):
        modal.add_dampers(dms, C, c, classes=classes, dofs=top[:-1], mirror=dof_map)
    with pytest.raises(ValueError, match="selection rows"):
        modal.add_dampers(dms, 2.0 * C, c, classes=classes, dofs=top, mirror=dof_map)


@pytest.mark.filterwarnings("ignore::railvib.modal.SpectrumWarning")   # realified pairs of the free coupling
def test_mirror_split_coupling_equals_the_unsplit_one(layers):
    split = ground.couple_layers(layers, f_max_hz=150.0, constraint_spacing_m=LATTICE_M)
    whole = ground.couple_layers(layers, f_max_hz=150.0, constraint_spacing_m=LATTICE_M, mirror_split=False)
    h = split.attrs["health"]
    assert h["mirror"]["mirror_split"] and split.n_modes == whole.n_modes > 20
    assert h["constraint_rank"] == whole.attrs["health"]["constraint_rank"]
    assert all(c["constraint_rows"] < 0.6 * h["n_constraints"] for c in h["symmetry_classes"].values())
    assert np.abs(split.freq_hz - whole.freq_hz).max() < 1e-9 * whole.freq_hz.max()
    X = np.random.default_rng(1).standard_normal((split.ndof, 4))
    p_split, p_whole = _projector(split, X), _projector(whole, X)
    assert np.linalg.norm(p_split - p_whole) < 1e-8 * np.linalg.norm(p_whole)


def test_join_mirror_input_is_checked(layers):
    C, _ = ground.interface_rows(layers, constraint_spacing_m=LATTICE_M)
    classes, _ = ground.y_mirror_classes(layers, C)
    maps = [mirror.dof_mirror(ms.coords, ms.component, 1, SIZE_XY[1] / 2) for ms in layers]
    with pytest.raises(ValueError, match="mirror needs classes and one"):
        modal.join(layers, C, 150.0, mirror=maps)
    with pytest.raises(ValueError, match=r"mirror\[0\]: the kept DOFs are not mapped onto themselves"):
        modal.join(layers, C, 150.0, classes=classes, mirror=maps, dofs=np.arange(5))
    with pytest.raises(ValueError, match="mirror: the rows of C are not mapped onto themselves"):
        modal.join(layers, C[1:], 150.0, classes=classes, mirror=maps)


def test_mirror_split_is_refused_for_rows_that_break_the_symmetry(layers):
    C, _ = ground.interface_rows(layers, constraint_spacing_m=LATTICE_M)
    classes, info = ground.y_mirror_classes(layers, C)
    assert classes is not None
    # drop the row of one off-centre point: its mirror image is then unconstrained
    y = np.concatenate([ms.coords[:, 1] for ms in layers])
    cols = C.tocsr()
    r = next(i for i in range(cols.shape[0]) if abs(y[cols.indices[cols.indptr[i]]] - SIZE_XY[1] / 2) > 0.5)
    keep = np.setdiff1d(np.arange(C.shape[0]), [r])
    classes, info = ground.y_mirror_classes(layers, C[keep])
    assert classes is None and info == {"mirror_split": False, "reason": "rows not mirror-invariant"}


def test_class_labels_are_checked():
    ms = modal.ModalSet(freq_hz=[0.0, 1.0], shapes=np.eye(2), coords=np.zeros((2, 3)), component=[0, 1])
    with pytest.raises(ValueError, match=r"classes must hold one integer symmetry-class label per input mode \(2\)"):
        modal.join([ms], np.zeros((0, 2)), 0.9, classes=[1, -1, 1])
    dms = modal.damp(ms, beta_s=1e-3)           # the rigid mode is a Jordan block
    assert dms.n_jordan == 1
    with pytest.raises(ValueError, match="Jordan .* cannot be split by class; got n_jordan = 1"):
        modal.add_dampers(dms, modal.selection_matrix(2, [0]), [1.0], classes=np.ones(dms.n_modes, int))
