"""The assembled ground on the SBP layers (fd_scheme sbp4), checked as a whole.

A stage that is exact in isolation proves little if the model it builds is not
physical, so this file checks the ground the chain builds:

* identical layers coupled at every interface point equal the single block they make
  (lowest elastic frequencies, surface receptance), and a coarser interface lattice
  converges to it as it is refined;
* the free coupled ground conserves momentum: a unit impulse on a surface or
  interface DOF gives the ground unit momentum (from its rigid modes);
* fixing at every face point holds the symmetry plane and the fixed ends at every
  point, not only at lattice points;
* the fixed, damped ground with absorbing dampers is reciprocal.

Small blocks (4 x 4 m plan, 1 m layers of 8 cells) keep it to seconds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import scipy.linalg as sla

from railvib import fdgrid, ground, irf, modal
from railvib.enrich import Enrichment
from railvib.material import Material
from railvib.naming import ENRICHED_FACES_ALL_POINTS, ENRICHED_FACES_HELD
from railvib.soil import held_dofs, layer_modes

E, NU, RHO = 150e6, 0.25, 2000.0
LX, LY, T, NZ, H = 4.0, 4.0, 1.0, 8, 0.5
F_LAYER, F_KEEP = 140.0, 105.0


def _layers(spacing, n_layers=2, faces=("face_z0", "face_z1")):
    lay = layer_modes(size_m=(LX, LY, T), spacing_m=(H, H, T / NZ), material=Material(E, NU, RHO), f_max_hz=F_LAYER,
                      enrichment=Enrichment(constraint_spacing_m=spacing, load_faces=faces), scheme="sbp4")
    return [ground.place_layer(lay, k * T, f"layer_{k + 1}") for k in range(n_layers)]


@pytest.fixture(scope="module")
def block():
    """The single 4 x 4 x 2 m block (16 cells deep) that two 1 m layers make."""
    return layer_modes(size_m=(LX, LY, 2 * T), spacing_m=(H, H, T / NZ), material=Material(E, NU, RHO), f_max_hz=F_KEEP,
                       scheme="sbp4")


@pytest.fixture(scope="module")
def coupled_all():
    return ground.couple_layers(_layers(None), f_max_hz=F_KEEP, constraint_spacing_m=None)


def _receptance(ms, i, j, freq_hz, zeta=0.02):
    """Receptance (m/N) between kept DOFs i and j from the modes, modal damping zeta."""
    w = 2 * math.pi * np.asarray(freq_hz)
    wr = 2 * math.pi * ms.freq_hz
    elastic = ms.freq_hz > 1e-6
    num = ms.shapes[i, elastic] * ms.left[j, elastic]
    den = wr[elastic] ** 2 - w[:, None] ** 2 + 2j * zeta * wr[elastic] * w[:, None]
    return (num / den).sum(axis=1)


def test_identical_layers_coupled_at_every_point_equal_the_single_block(block, coupled_all):
    """Measured: the lowest elastic frequencies agree to 0.2 % (6 x 5 x 3 m, three
    layers: max 0.21 %, rms 0.08 %); with the W-AFDA layers coupled at a 3 m lattice the
    three-layer ground was 11 % slower and 1.5 times more compliant (issue 19)."""
    _assert_equals_block(coupled_all, block, n_rigid=6)


def _assert_equals_block(coupled, block, n_rigid):
    """Lowest 50 elastic frequencies within 1 % and the surface receptance at a point
    off the symmetry planes within 5 % up to 60 Hz."""
    fb, fc = block.freq_hz[n_rigid:], coupled.freq_hz[n_rigid:]
    n = min(50, fb.size)
    assert n >= 30 and fc.size >= n
    rel = np.abs(fc[:n] - fb[:n]) / fb[:n]
    assert rel.max() < 0.01, rel.max()
    pt = np.array([[1.25, 1.75]])
    ib, _ = ground.surface_points(block, pt, components=(2,))
    ic, _ = ground.surface_points(coupled, pt, components=(2,))
    freq = np.linspace(5.0, 60.0, 56)
    hb = _receptance(block, ib[0, 0], ib[0, 0], freq)
    hc = _receptance(coupled, ic[0, 0], ic[0, 0], freq)
    assert np.abs(hc - hb).max() / np.abs(hb).max() < 0.05


def test_a_coarser_interface_lattice_converges_to_the_single_block(block, coupled_all):
    """Interface constrained at a 2 m lattice (every 4th point), 1 m (every other point)
    and every point (0.5 m): the rms error of the lowest 30 elastic frequencies falls
    with the lattice spacing, to the all-point value."""
    fb = block.freq_hz[6:36]
    errs = {}
    for spacing in (2.0, 1.0):
        layers = _layers(spacing)
        cg = ground.couple_layers(layers, f_max_hz=F_KEEP, constraint_spacing_m=spacing)
        errs[spacing] = float(np.sqrt(np.mean(((cg.freq_hz[6:36] - fb) / fb) ** 2)))
    errs[H] = float(np.sqrt(np.mean(((coupled_all.freq_hz[6:36] - fb) / fb) ** 2)))
    order = np.polyfit(np.log([2.0, 1.0, H]), np.log([errs[2.0], errs[1.0], errs[H]]), 1)[0]
    print("interface lattice: rms errors", errs, "observed order", order)
    assert errs[2.0] > errs[1.0] > errs[H], errs
    assert errs[H] < 1e-3 and order > 2.0, (errs, order)


def _rigid_momentum(ms, total_mass_kg, centre_m):
    """Momentum (3, n_dof) that a unit impulse at each kept DOF gives the body, from its
    rigid modes: each rigid shape is fitted as u = a + w x r on the kept DOFs, its
    linear momentum per unit modal velocity is m (a + w x r_cm)."""
    rigid = np.flatnonzero(ms.freq_hz < 1e-6)
    assert rigid.size == 6
    r = ms.coords - centre_m
    rows = []
    for c in range(3):
        e = np.zeros((ms.ndof, 3))
        e[:, c] = 1
        rot = np.cross(np.eye(3)[None, :, :], r[:, None, :])[:, :, c]      # d u_c / d w_k = (e_k x r)_c
        rows.append(np.hstack([e, rot]))
    basis = np.vstack([rows[c][ms.component == c] for c in range(3)])
    order = np.concatenate([np.flatnonzero(ms.component == c) for c in range(3)])
    coef, res, *_ = np.linalg.lstsq(basis, ms.shapes[order][:, rigid], rcond=None)
    fit = basis @ coef
    assert np.abs(fit - ms.shapes[order][:, rigid]).max() < 1e-8 * np.abs(fit).max()
    translation = total_mass_kg * coef[:3]                  # (3, 6): momentum of each rigid mode
    return translation @ ms.left[:, rigid].T


def test_the_coupled_ground_conserves_momentum(coupled_all):
    """A unit impulse on any surface, interface, face, edge or corner DOF gives the
    free coupled ground unit momentum in its direction and none across (W-AFDA blocks:
    0.40 to 0.96 on surface nodes, issue 19)."""
    mass = RHO * LX * LY * 2 * T
    p = _rigid_momentum(coupled_all, mass, np.array([LX / 2, LY / 2, T]))
    for c in range(3):
        own = coupled_all.component == c
        np.testing.assert_allclose(p[c, own], 1.0, atol=1e-8)
        np.testing.assert_allclose(p[c, ~own], 0.0, atol=1e-8)


@pytest.fixture(scope="module")
def fixed_all():
    layers = _layers(None, faces=ENRICHED_FACES_ALL_POINTS)
    return ground.fixed_ground(layers, size_y_m=LY, f_max_hz=80.0, constraint_spacing_m=None)


def test_fixing_at_every_face_point_holds_every_point(fixed_all):
    """u_x = 0 on the whole symmetry plane x = 0 and u = 0 on the whole ends y = 0,
    y = L_y, for every mode (the 3 m lattice left u_x at x = 0 at 1.16 times its value
    at x = 1 m, issue 19)."""
    ms = fixed_all
    x, y = ms.coords[:, 0], ms.coords[:, 1]
    scale = np.abs(ms.shapes).max()
    plane = (np.abs(x) < 1e-9) & (ms.component == 0)
    ends = (np.abs(y) < 1e-9) | (np.abs(y - LY) < 1e-9)
    assert plane.sum() > 50 and ends.sum() > 100
    assert np.abs(ms.shapes[plane]).max() < 1e-8 * scale
    assert np.abs(ms.shapes[ends]).max() < 1e-8 * scale
    assert ms.freq_hz.min() > 1.0                   # no rigid or near-rigid mode is left


def test_the_absorbing_ground_is_reciprocal(fixed_all):
    """Receptance between two surface points and between a surface point and a point
    of the far side, through Rayleigh damping and Lysmer dampers: H_ab = H_ba."""
    dms = modal.damp(fixed_all, beta_s=4e-4)
    mats = [dict(name=f"layer_{k + 1}", thickness_m=T, youngs_modulus_pa=E, poisson_ratio=NU, density_kg_m3=RHO)
            for k in range(2)]
    C, c = ground.boundary_dampers(fixed_all, [(m["name"], ground.SoilLayer(T, Material(E, NU, RHO))) for m in mats],
                                   size_x_m=LX, size_y_m=LY, spacing_xy_m=H, nz_cells=NZ)
    ab = modal.add_dampers(dms, C, c)
    a, _ = ground.surface_points(ab, np.array([[0.75, 1.25]]), components=(2,))
    b, _ = ground.surface_points(ab, np.array([[2.75, 2.25]]), components=(0,))
    far = np.flatnonzero((np.abs(ab.coords[:, 0] - LX) < 1e-9) & (ab.component == 1)
                         & (np.abs(ab.coords[:, 1] - 1.0) < 1e-9) & (np.abs(ab.coords[:, 2] - 0.8125) < 1e-9))[0]
    for i, j in ((a[0, 0], b[0, 0]), (a[0, 0], far)):
        h = irf.receptance(ab, [i, j], [i, j], [7.0, 17.0, 31.0])
        assert np.abs(h[0, 1]).min() > 1e-12                 # m/N: a real transfer, not round-off
        np.testing.assert_allclose(h[0, 1], h[1, 0], rtol=1e-9)


def test_surface_response_of_a_ground_alone(fixed_all, tmp_path):
    """railvib.surface: the velocity IRF is the time derivative of the displacement
    IRF's convolution, the Ricker response is the IRF convolved with the force, the
    receptance agrees with railvib.irf; bad input is refused by name."""
    from railvib import surface

    dms = modal.damp(fixed_all, beta_s=4e-4)
    t = np.arange(0.0, 0.2, 5e-4)
    resp = surface.surface_response(dms, source_xy_m=(0.5, 2.0), distances_m=[1.0, 2.0], t_s=t, ricker_hz=20.0,
                                    freq_hz=[10.0, 30.0])
    assert resp.velocity_irf.shape == (2, 3, t.size) and resp.receptance.shape == (2, 3, 2)
    np.testing.assert_allclose(resp.distance_m, [1.0, 2.0], atol=0.26)
    disp = irf.impulse_response(dms, [int(np.argmin(np.linalg.norm(dms.coords - resp.receivers_xyz_m[0], axis=1)
                                                    + 10 * (dms.component != 2)))],
                                [int(np.argmin(np.linalg.norm(dms.coords - resp.source_xyz_m, axis=1)
                                               + 10 * (dms.component != 2)))], t)[0, 0]
    np.testing.assert_allclose(np.gradient(disp, t)[5:-5], resp.velocity_irf[0, 2, 5:-5],
                               atol=0.02 * np.abs(resp.velocity_irf[0, 2]).max())
    conv = np.convolve(resp.velocity_irf[1, 2], resp.ricker_force_n)[: t.size] * 5e-4
    np.testing.assert_allclose(conv, resp.ricker_velocity[1, 2], rtol=1e-12, atol=1e-30)
    assert surface.homogeneous([dict(youngs_modulus_pa=E, poisson_ratio=NU, density_kg_m3=RHO)] * 2)
    assert surface.homogeneous([dict(youngs_modulus_pa=E, poisson_ratio=NU, density_kg_m3=RHO),
                                dict(youngs_modulus_pa=2 * E, poisson_ratio=NU, density_kg_m3=RHO)]) is None
    with pytest.raises(ValueError, match="ricker_hz must be positive and finite; got -1"):
        surface.surface_response(dms, source_xy_m=(0.5, 2.0), distances_m=[1.0], t_s=t, ricker_hz=-1, freq_hz=[1.0])
    with pytest.raises(ValueError, match="distances_m must be positive"):
        surface.surface_response(dms, source_xy_m=(0.5, 2.0), distances_m=[0.0], t_s=t, ricker_hz=9, freq_hz=[1.0])
    surface.save(tmp_path / "s.h5", resp, None, [], {"stage": "test"})
    import h5py
    with h5py.File(tmp_path / "s.h5") as h5:
        assert h5.attrs["complete"] and h5["ricker_velocity"].shape == (2, 3, t.size)


# ----------------------------------------------------------------- held faces
def _held_layers(n_layers=2):
    lay = layer_modes(size_m=(LX, LY, T), spacing_m=(H, H, T / NZ), material=Material(E, NU, RHO), f_max_hz=F_LAYER,
                      enrichment=Enrichment(constraint_spacing_m=None, load_faces=ENRICHED_FACES_HELD), scheme="sbp4",
                      held=True)
    return [ground.place_layer(lay, k * T, f"layer_{k + 1}") for k in range(n_layers)]


@pytest.fixture(scope="module")
def held_block():
    """The single held 4 x 4 x 2 m block (ends and symmetry plane held, 16 cells deep)."""
    return layer_modes(size_m=(LX, LY, 2 * T), spacing_m=(H, H, T / NZ), material=Material(E, NU, RHO), f_max_hz=F_KEEP,
                       scheme="sbp4", held=True)


@pytest.fixture(scope="module")
def held_coupled():
    return ground.couple_layers(_held_layers(), f_max_hz=F_KEEP, constraint_spacing_m=None)


def test_held_layer_equals_the_directly_constrained_fd_block():
    """Holding the faces in the class solves equals deleting the held DOFs' rows and
    columns of the assembled SBP matrices and solving that pencil densely (no symmetry
    classes): same frequencies; the held DOFs are not kept and the block has no rigid
    mode."""
    size, spacing = (LX, LY, T), (H, H, T / NZ)
    ms = layer_modes(size_m=size, spacing_m=spacing, material=Material(E, NU, RHO), f_max_hz=F_LAYER, scheme="sbp4",
                     held=True)
    grid = fdgrid.Grid.from_size(size, spacing, scheme="sbp4")
    k, m = fdgrid.system_matrices(grid, Material(E, NU, RHO))
    free = np.flatnonzero(~held_dofs(grid))
    lam = sla.eigh(k[free][:, free].toarray(), np.diag(m[free]), eigvals_only=True)
    ref = np.sqrt(lam[lam <= (2 * math.pi * F_LAYER) ** 2]) / (2 * math.pi)
    assert ref.size == ms.n_modes and ref[0] > 1.0
    np.testing.assert_allclose(ms.freq_hz, ref, rtol=1e-8)
    check = ground.held_faces_check(ms, size_y_m=LY)
    assert check["dofs_on_fixed_faces"] == 0
    assert ms.attrs["health"]["held_dofs"] == grid.ndof - free.size


def test_held_layers_coupled_at_every_point_equal_the_held_block(held_block, held_coupled):
    """Two held 1 m layers coupled at every interface point equal the held 2 m block:
    lowest 50 frequencies within 1 % (measured max 0.15 %, rms 0.04 %), surface
    receptance within 5 %."""
    _assert_equals_block(held_coupled, held_block, n_rigid=0)


def test_fixing_held_layers_adds_no_rows_and_equals_the_reduction(held_coupled):
    """fixed_from_held (the coupled held ground cut at the fixing band) equals reducing
    the held layers again with fixed_ground at that band (0 fixing rows); a coupled set
    of free layers is refused."""
    f_fix = 80.0
    fast = ground.fixed_from_held(held_coupled, size_y_m=LY, f_max_hz=f_fix)
    direct = ground.fixed_ground(_held_layers(), size_y_m=LY, f_max_hz=f_fix, constraint_spacing_m=None)
    assert direct.attrs["health"]["fixing_rows"] == 0 and fast.attrs["health"]["fixing_rows"] == 0
    np.testing.assert_allclose(fast.freq_hz, direct.freq_hz, rtol=1e-9)
    with pytest.raises(ValueError, match="keeps .* DOFs on the fixed faces"):
        ground.fixed_from_held(ground.couple_layers(_layers(None), f_max_hz=F_KEEP), size_y_m=LY, f_max_hz=f_fix)


def test_the_held_ground_is_reciprocal_and_symmetric(held_coupled):
    """Receptance between two surface points of the held, damped ground: H_ab = H_ba
    (a symmetric set: right = left shapes)."""
    assert held_coupled.is_symmetric          # SBP layers: left shapes = right shapes, stored once
    dms = modal.damp(ground.fixed_from_held(held_coupled, size_y_m=LY, f_max_hz=80.0), beta_s=4e-4)
    a, _ = ground.surface_points(dms, np.array([[0.75, 1.25]]), components=(2,))
    b, _ = ground.surface_points(dms, np.array([[2.75, 2.25]]), components=(0,))
    for i, j in ((a[0, 0], b[0, 0]),):
        h = irf.receptance(dms, [i, j], [i, j], [7.0, 17.0, 31.0])
        assert np.abs(h[0, 1]).min() > 1e-12
        np.testing.assert_allclose(h[0, 1], h[1, 0], rtol=1e-9)


def test_the_absorbing_held_ground_is_reciprocal_between_receiver_and_track_interface(held_coupled):
    """The ground the workflow builds (held SBP layers coupled at every point, fixed,
    Rayleigh-damped, Lysmer dampers, even/odd mirror classes solved apart), kept on its
    surface: the receptance between a receiver DOF and a track-interface DOF, and
    between two receivers in different directions, is reciprocal, H_ab = H_ba."""
    fixed = ground.fixed_from_held(held_coupled, size_y_m=LY, f_max_hz=80.0)
    mats = [dict(name=f"layer_{k + 1}", thickness_m=T, youngs_modulus_pa=E, poisson_ratio=NU, density_kg_m3=RHO)
            for k in range(2)]
    ab = ground.absorbing_ground(modal.damp(fixed, beta_s=4e-4), mats, size_x_m=LX, size_y_m=LY, spacing_m=H,
                                 nz_cells=NZ, receivers_xy_m=np.array([[2.5, 2.0], [3.5, 2.0]]),
                                 track_half_width_m=1.0, scheme="sbp4")
    recv = ab.group("receivers")
    track = ab.group("track_interface")
    assert recv.size == 6 and track.size > 10
    assert np.all(ab.coords[track, 0] <= 1.0 + 1e-9) and np.all(np.abs(ab.coords[track, 2]) < 1e-9)
    t_z = track[(ab.component[track] == 2) & (np.abs(ab.coords[track, 1] - 1.5) < 0.26)][0]
    r_z = recv[ab.component[recv] == 2][0]
    r_x = recv[ab.component[recv] == 0][1]
    for i, j in ((t_z, r_z), (t_z, r_x), (r_z, r_x)):
        h = irf.receptance(ab, [i, j], [i, j], [5.0, 12.0, 31.0])
        assert np.abs(h[0, 1]).min() > 1e-3 * np.abs(h[0, 0]).max()   # a real transfer, not round-off
        np.testing.assert_allclose(h[0, 1], h[1, 0], rtol=1e-8)


def test_symmetric_enrichment_equals_the_general_petrov_galerkin_path(monkeypatch):
    """The SBP fast path of the enrichment (one solve per class, eigh) gives the same
    enriched layer as the general path (left and right solves, dgeev)."""
    from railvib import enrich

    kw = dict(size_m=(LX, LY, T), spacing_m=(H, H, T / NZ), material=Material(E, NU, RHO), f_max_hz=F_LAYER,
              scheme="sbp4", enrichment=Enrichment(constraint_spacing_m=1.0, load_faces=("face_z0", "face_z1")))
    fast = enrich.soil.layer_modes(**kw)
    monkeypatch.setattr(enrich.soil, "symmetric_matrix", lambda k, rtol=1e-12: False)
    slow = enrich.soil.layer_modes(**kw)
    assert fast.n_modes == slow.n_modes
    np.testing.assert_allclose(fast.freq_hz, slow.freq_hz, rtol=1e-7)


def test_a_uniformly_scaled_ground_equals_fixing_its_scaled_layers(held_coupled):
    """Sec. 3.11 on the whole ground (rule scale_ground): E x 1.3 and rho x 1.1 in every
    layer; the fixed ground scaled from the reference one equals coupling and fixing
    the scaled layers (frequencies to 1e-9, shapes to 1e-7 of their largest entry up to
    sign), and a base whose band does not reach the cut-off is refused."""
    f_fix = 70.0
    base = ground.fixed_from_held(held_coupled, size_y_m=LY, f_max_hz=f_fix)
    a, b = 1.3, 1.1
    fast = ground.scaled_ground(base, E_ratio=a, rho_ratio=b, f_max_hz=f_fix, base_f_max_hz=f_fix)
    lay = layer_modes(size_m=(LX, LY, T), spacing_m=(H, H, T / NZ), material=Material(E, NU, RHO), f_max_hz=F_LAYER,
                      enrichment=Enrichment(constraint_spacing_m=None, load_faces=ENRICHED_FACES_HELD), scheme="sbp4",
                      held=True)
    layers = [ground.scaled_layer(lay, E_ratio=a, rho_ratio=b, depth_m=k * T, name=f"layer_{k + 1}", f_max_hz=None)
              for k in range(2)]
    direct = ground.fixed_from_held(ground.couple_layers(layers, f_max_hz=F_KEEP), size_y_m=LY, f_max_hz=f_fix)
    assert fast.n_modes == direct.n_modes > 30
    np.testing.assert_allclose(fast.freq_hz, direct.freq_hz, rtol=1e-9)
    # mode by mode up to sign, away from (near-)degenerate pairs
    gap = np.diff(direct.freq_hz)
    single = np.flatnonzero((np.r_[np.inf, gap] > 1e-6 * f_fix) & (np.r_[gap, np.inf] > 1e-6 * f_fix))
    dot = np.sign(np.einsum("ij,ij->j", fast.shapes[:, single], direct.shapes[:, single]))
    np.testing.assert_allclose(fast.shapes[:, single] * dot, direct.shapes[:, single],
                               atol=1e-7 * np.abs(direct.shapes).max())
    with pytest.raises(ValueError, match="scale from a softer ground"):
        ground.scaled_ground(base, E_ratio=0.8, rho_ratio=1.0, f_max_hz=f_fix, base_f_max_hz=f_fix)


def test_sbp_damper_weights_are_the_face_quadrature():
    """The sbp4 dampers' face weights (railvib.ground.sbp_face_area) of every component
    sum to the face's area (the tributary rule gives (n + 1) h per centre-grid
    direction, a cell too much), and integrate a linear field exactly."""
    ms = layer_modes(size_m=(LX, LY, T), spacing_m=(H, H, T / NZ), material=Material(E, NU, RHO), f_max_hz=60.0,
                     scheme="sbp4")
    bounds = ((0.0, LX), (0.0, LY), (0.0, T))
    cells = (round(LX / H), round(LY / H), NZ)
    for axis, face, area in ((0, "face_x1", LY * T), (2, "face_z1", LX * LY)):
        idx = ms.group(face)
        w = ground.sbp_face_area(ms.coords[idx], ms.component[idx], axis, bounds, cells)
        d = [a for a in range(3) if a != axis][0]
        for c in range(3):
            own = ms.component[idx] == c
            np.testing.assert_allclose(w[own].sum(), area, rtol=1e-12)
            lin = ms.coords[idx][own, d]
            extent = bounds[d][1]
            np.testing.assert_allclose((w[own] * lin).sum(), area * extent / 2, rtol=1e-12)
