"""The directly assembled damped track-ground system (tests/track_ground_direct.py) against
the two independent routes it must agree with: the statics of railvib.statics at zero
frequency, and the modal chain (layer modes, Rayleigh damping, absorbing dampers, track
modes, rail-pad dampers, track-ground coupling) with every mode kept and every interface
point tied, on a small ground and track."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import track_ground_direct as tgd
from railvib import modal, statics
from railvib.axle_loads import rail_receptance
from railvib.ground import fixed_from_held, place_layer
from railvib.material import Material
from railvib.soil import layer_modes
from railvib.system import couple_track_ground, modal_irf, track_ground_constraints
from railvib.track import default_track, track_modes
from railvib.track.damping import damp_track

BETA_S, ALPHA_1_S = 4e-4, 0.5
LAYERS = [dict(name="layer_1", thickness_m=0.8, youngs_modulus_pa=1.5e8, poisson_ratio=0.3, density_kg_m3=2000.0),
          dict(name="layer_2", thickness_m=0.8, youngs_modulus_pa=3.0e8, poisson_ratio=0.3, density_kg_m3=2000.0)]
SIZE_X_M, SIZE_Y_M, H_XY_M, NZ = 2.0, 1.8, (0.25, 0.225), 8
HALF_WIDTH_M = 1.2                     # the toy track's subgrade bottom: 2.4 m wide
RECEIVERS_XY_M = [[1.6, 0.9], [1.9, 0.5]]


def _toy_track():
    """A two-sleeper track 1.8 m long (the ground's length) on a 2.4 m wide subgrade."""
    return default_track(length_m=1.8, mesh_size_m=0.3, sleeper_spacing_m=0.9, sleeper_length_m=0.3,
                         sleeper_width_m=1.2, rail_x_m=0.3, sleeper_height_m=0.3,
                         layers=[dict(name="ballast", height_m=0.3, top_width_m=1.8, bottom_width_m=1.8,
                                      youngs_modulus_pa=80e6, poisson_ratio=0.35, density_kg_m3=2000.0),
                                 dict(name="subgrade", height_m=0.3, top_width_m=1.8, bottom_width_m=2.4,
                                      youngs_modulus_pa=120e6, poisson_ratio=0.35, density_kg_m3=2000.0)])


def _blocks(layers):
    out, depth = [], 0.0
    for m in layers:
        t = m["thickness_m"]
        out.append(dict(size_m=(SIZE_X_M, SIZE_Y_M, t), spacing_m=(*H_XY_M, t / NZ), offset_m=(0.0, 0.0, depth),
                        material=Material.from_mapping(m), held=True))
        depth += t
    return out


def _ground(layers, beta_s=BETA_S, alpha_1_s=ALPHA_1_S):
    return tgd.ground_side(_blocks(layers), layers, size_x_m=SIZE_X_M, size_y_m=SIZE_Y_M, spacing_m=H_XY_M,
                           nz_cells=NZ, alpha_1_s=alpha_1_s, beta_s=beta_s, receivers_xy_m=RECEIVERS_XY_M,
                           track_half_width_m=HALF_WIDTH_M)


def test_zero_frequency_is_the_statics_of_railvib_statics():
    """At f = 0 the direct rail receptance (two layers merged, the toy track tied at
    every surface DOF under it) is railvib.statics.full_rail_flexibility's, which
    reduces the ground by a banded Cholesky and the track by its own factor."""
    ground, track = _ground(LAYERS), tgd.track_side(_toy_track(), alpha_1_s=ALPHA_1_S, beta_s=BETA_S)
    res = tgd.frequency_response(ground, track, [0.0])
    H = res["None"]["H_rail"][0]
    assert np.abs(H.imag).max() == 0.0
    gs = statics.ground_static_flexibility(_blocks(LAYERS), track_half_width_m=HALF_WIDTH_M)
    F, health = statics.full_rail_flexibility(gs, track.dofs, _toy_track())
    rail, _ = tgd.rail_order(track)
    order = np.argsort(track.dofs.coords[track.dofs.group("rail"), 1], kind="stable")
    F = F[np.ix_(order, order)]
    assert health["n_ties"] == res["n_ties_all"] and res["n_ties_all"] > 50
    print(f"{res['n_ground']} ground, {res['n_track']} track DOFs, {res['n_ties_all']} ties; "
          f"max |H(0) - F_static| / max |F| = {np.abs(H.real - F).max() / np.abs(F).max():.1e}")
    np.testing.assert_allclose(H.real, F, rtol=0, atol=1e-10 * np.abs(F).max())
    with pytest.raises(ValueError, match="one block per layer"):
        tgd.ground_side(_blocks(LAYERS), LAYERS[:1], size_x_m=SIZE_X_M, size_y_m=SIZE_Y_M, spacing_m=H_XY_M,
                        nz_cells=NZ, alpha_1_s=0.0, beta_s=0.0, receivers_xy_m=RECEIVERS_XY_M,
                        track_half_width_m=HALF_WIDTH_M)


# ------------------------------------------------------------------ the modal chain, every mode kept
def _lattice_ground(alpha_1_s, beta_s):
    """A small 3-D truss lattice as the 'ground' (tests/assembled.py), held as the chain
    holds the SBP layers (every DOF on y = 0 and y = L_y, u_x on x = 0), with Lysmer-like
    dampers on its far side and bottom: a Side for the direct solver and, from all its
    modes, the chain's damped set (railvib.modal.damp, railvib.modal.add_dampers)."""
    from assembled import lattice, modal_set

    h, nx, ny, nz = 0.6, 3, 3, 2                           # 1.8 x 1.8 x 1.2 m: the toy track's length
    K, M, xyz, comp, _ = lattice(nx, ny, nz, h=h, k=2.0e8, rho=2000.0, seed=3)
    held = (np.abs(xyz[:, 1]) < 1e-9) | (np.abs(xyz[:, 1] - ny * h) < 1e-9) | ((np.abs(xyz[:, 0]) < 1e-9) & (comp == 0))
    free = np.flatnonzero(~held)
    K, M, xyz, comp = K[np.ix_(free, free)], M[np.ix_(free, free)], xyz[free], comp[free]
    far = np.flatnonzero((np.abs(xyz[:, 0] - nx * h) < 1e-9) | (np.abs(xyz[:, 2] - nz * h) < 1e-9))
    c = np.where(comp[far] == 2, 3.0e5, 1.5e5)
    n = free.size
    d_sel = sp.csr_matrix((np.ones(far.size), (np.arange(far.size), far)), shape=(far.size, n))
    surface = np.flatnonzero(np.abs(xyz[:, 2]) < 1e-9)
    under = surface[xyz[surface, 0] <= HALF_WIDTH_M + 1e-9]
    recv = np.concatenate([surface[(np.abs(xyz[surface, 0] - 1.8) < 1e-9) & (np.abs(xyz[surface, 1] - 0.6) < 1e-9)
                                   & (comp[surface] == k)] for k in range(3)])
    groups = {"face_z0": surface, "track_interface": under, "receivers": recv}
    C = alpha_1_s * M + beta_s * K + (d_sel.T @ sp.diags(c) @ d_sel).toarray()
    side = tgd.Side(K=sp.csr_matrix(K), M=sp.csr_matrix(M), C=sp.csr_matrix(C), dofs=tgd._set(xyz, comp, groups),
                    out=sp.identity(n, format="csr"))
    ms = modal_set(K, M, coords=xyz, component=comp, groups=groups)
    assert ms.n_modes == n
    dms = modal.add_dampers(modal.damp(ms, beta_s=beta_s, alpha_1_s=alpha_1_s), d_sel, c)
    return side, dms


def test_modal_chain_with_every_mode_equals_the_direct_solution():
    """The chain's track-ground coupling (railvib.system.couple_track_ground, every ground
    surface DOF under the track tied, every mode of both sides kept) and its modal sums
    (railvib.axle_loads.rail_receptance; the receivers' modal sum) equal the direct
    frequency-domain solution: Rayleigh damping (alpha and beta) and dampers on both
    sides, the ties interpolated on the track's bottom grid.

    Why a lattice ground: the smallest held SBP layer (8 cells per axis, the SBP
    closures' minimum) has about 2,060 DOFs, so every mode kept makes the chain's dense
    state-space problems (add_dampers, couple_damped) of order 4,000-4,600: minutes with
    one BLAS thread. The SBP ground's own mass and damping are checked against its modes
    in the next test."""
    ground, g_dms = _lattice_ground(ALPHA_1_S, BETA_S)
    tr = _toy_track()
    track = tgd.track_side(tr, alpha_1_s=ALPHA_1_S, beta_s=BETA_S)
    t_dms = damp_track(track_modes(tr, 1e6), tr, beta_s=BETA_S, alpha_1_s=ALPHA_1_S)
    assert t_dms.n_modes >= track.K.shape[0]
    coupled = couple_track_ground(g_dms, t_dms, f_max_hz=1e9, constraint_spacing_m=None)
    irf = modal_irf(coupled)
    freqs = np.array([3.0, 40.0, 120.0, 300.0])
    res = tgd.frequency_response(ground, track, freqs, spacings=(None, 1.2))
    assert np.allclose(res["rail_y_m"], irf.rail_y_m)
    n_c = track_ground_constraints(g_dms, t_dms, constraint_spacing_m=None)[0].shape[0]
    assert res["n_ties_all"] == n_c and res["None"]["n_ties"] == n_c > res["1.2"]["n_ties"]
    worst = 0.0
    for j in range(3, irf.rail_y_m.size - 3, 3):
        H_modal = rail_receptance(irf, irf.rail_y_m[j], freqs)
        H = res["None"]["H_rail"][:, j, j]
        worst = max(worst, float(np.abs(H_modal - H).max() / np.abs(H).max()))
    iw = 2j * np.pi * freqs[:, None]
    p = irf.receiver_u[0][:, None, :] * irf.rail_w[None, :, :]          # (3, n_rail, n_modes)
    lam = irf.eigenvalues
    U_modal = (p[None] / (iw - lam)[:, None, None, :]
               + np.conj(p[None]) / (iw - np.conj(lam))[:, None, None, :]).sum(-1)
    U = res["None"]["H_recv"][:, 0]                                        # (n_f, 3, n_rail)
    worst_recv = float(np.abs(U_modal - U).max() / np.abs(U).max())
    print(f"{coupled.n_modes} coupled modes; max relative difference: rail {worst:.1e}, receiver {worst_recv:.1e}")
    assert worst < 1e-7 and worst_recv < 1e-7
    # the fewer ties of a lattice make a softer interface, a different answer
    assert np.abs(res["1.2"]["H_rail"] - res["None"]["H_rail"]).max() > 1e-3 * np.abs(res["None"]["H_rail"]).max()


def test_sbp_ground_mass_and_rayleigh_damping_are_the_layer_modes():
    """The direct SBP ground's surface receptance with Rayleigh damping (no dampers)
    equals the modal sum over every mode of the held layer (railvib.soil.layer_modes,
    railvib.modal.damp): the mass is the layer eigen-analysis' M, the damping its
    alpha M + beta K."""
    layer = LAYERS[0]
    ground = _ground([layer])
    ground.C = (ALPHA_1_S * ground.M + BETA_S * ground.K).tocsr()      # Rayleigh only: the modes' damping
    lm = layer_modes(size_m=_blocks([layer])[0]["size_m"], spacing_m=_blocks([layer])[0]["spacing_m"],
                     material=Material.from_mapping(layer), f_max_hz=2000.0, scheme="sbp4", held=True)
    # every mode (the highest is 1,532 Hz); a far higher cut-off would not do: layer_modes
    # calls a mode rigid when omega^2 < RIGID_TOL * (2 pi f_max)^2 and zeroes its frequency
    # (at f_max = 1e7 Hz: the 341 modes below 317 Hz)
    assert lm.n_modes == ground.K.shape[0] and lm.attrs["health"]["rigid_modes"] == 0
    fixed = fixed_from_held(place_layer(lm, 0.0, "layer_1"), size_y_m=SIZE_Y_M, f_max_hz=1e7)
    dms = modal.damp(fixed, beta_s=BETA_S, alpha_1_s=ALPHA_1_S)
    surf = ground.dofs.group("face_z0")
    pick = surf[np.argsort(np.linalg.norm(ground.dofs.coords[surf, :2] - [0.5, 0.9], axis=1))[:6]]
    key = {tuple(np.round(np.r_[c, k] / 1e-6).astype(np.int64)) for c, k in
           zip(ground.dofs.coords[pick], ground.dofs.component[pick])}
    rows = np.array([i for i, (c, k) in enumerate(zip(dms.coords, dms.component))
                     if tuple(np.round(np.r_[c, k] / 1e-6).astype(np.int64)) in key])
    assert rows.size == pick.size
    order = [int(np.flatnonzero(np.all(np.abs(ground.dofs.coords[pick] - dms.coords[r]) < 1e-9, axis=1)
                                & (ground.dofs.component[pick] == dms.component[r]))[0]) for r in rows]
    pick = pick[order]
    for f in (5.0, 60.0, 150.0):
        Z = ground.dynamic_stiffness(f)
        E = sp.csr_matrix((np.ones(pick.size), (pick, np.arange(pick.size))), shape=(Z.shape[0], pick.size))
        H = spla.splu(Z).solve(E.toarray().astype(complex))[pick]
        iw = 2j * np.pi * f
        u, w = dms.shapes[rows], dms.left[rows]
        lam = dms.eigenvalues
        H_modal = (u / (iw - lam)) @ w.T + (np.conj(u) / (iw - np.conj(lam))) @ np.conj(w).T
        err = np.abs(H_modal - H).max() / np.abs(H).max()
        print(f"f = {f} Hz: {dms.n_modes} damped modes, max relative difference {err:.1e}")
        assert err < 1e-8


@pytest.mark.skipif(tgd._mkl_rt() is None, reason="MKL PARDISO not found (RAILVIB_MKL_RT)")
def test_pardiso_schur_complement_equals_the_superlu_last_block():
    """The benchmark's solver (MKL PARDISO's Schur complement) = SuperLU's last block."""
    ground = _ground(LAYERS)
    dofs = ground.dofs.group("track_interface")[::3]
    for f in (0.0, 60.0, 300.0):
        Z = ground.dynamic_stiffness(f)
        A, _ = tgd.flexibility_last(Z, dofs)
        B, health = tgd.schur_pardiso(Z, dofs, threads=1)
        assert health["route"] == "pardiso schur"
        np.testing.assert_allclose(B, A, rtol=0, atol=1e-10 * np.abs(A).max())
