"""Track-ground interface rows (railvib.system.track_ground_constraints) and ModalIRF."""

import numpy as np
import pytest

from railvib import modal
from railvib.modalset import ModalSet
from railvib.system import ModalIRF, modal_irf, track_ground_constraints


def _set(coords, comp, groups):
    n = len(comp)
    return ModalSet(freq_hz=[1.0], shapes=np.ones((n, 1)), coords=coords, component=comp, groups=groups)


def _track_and_ground():
    xs, ys = np.linspace(0.0, 3.1, 8), np.linspace(0.0, 20.0, 41)
    X, Y = np.meshgrid(xs, ys, indexing="xy")
    pts = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    t_coords = np.repeat(pts, 3, axis=0)
    t_comp = np.tile([0, 1, 2], pts.shape[0])
    track = _set(t_coords, t_comp, {"interface": np.arange(t_comp.size)})
    g = []   # staggered surface DOFs of a 1 m FD grid: x at half cells, z at nodes, ...
    for c, (ox, oy) in enumerate([(0.5, 0.0), (0.0, 0.5), (0.0, 0.0)]):
        for x in np.arange(ox, 25.0, 1.0):
            for y in np.arange(oy, 20.01, 1.0):
                g.append((x, y, 0.0, c))
    g = np.array(g)
    ground = _set(g[:, :3], g[:, 3].astype(int), {"track_interface": np.flatnonzero(g[:, 0] <= 8.7)})
    return track, ground


def test_interpolation_is_exact_for_linear_fields():
    track, ground = _track_and_ground()
    Cg, Ct = track_ground_constraints(ground, track, constraint_spacing_m=None)
    gi = Cg.indices
    assert np.all(ground.coords[gi, 0] <= 3.1 + 1e-9)           # only points under the footprint
    assert Cg.shape[0] == np.count_nonzero(ground.coords[ground.group("track_interface"), 0] <= 3.1)
    field = lambda p, c: 1e-3 * (1 + 2 * p[:, 0] - 0.3 * p[:, 1] + c)  # noqa: E731
    u_t = field(track.coords, track.component)
    assert np.allclose(Ct @ u_t, field(ground.coords[gi], ground.component[gi]), rtol=1e-12)
    assert np.allclose(np.asarray(Ct.sum(axis=1)).ravel(), 1.0)


def test_reduced_point_set_and_errors():
    track, ground = _track_and_ground()
    Cg_all, _ = track_ground_constraints(ground, track, constraint_spacing_m=None)
    Cg, Ct = track_ground_constraints(ground, track, constraint_spacing_m=3.0)
    assert 0 < Cg.shape[0] < Cg_all.shape[0] / 3
    for c in range(3):
        assert np.count_nonzero(ground.component[Cg.indices] == c) > 0
    broken = track.replace(groups={"interface": track.group("interface")[3:]})
    with pytest.raises(ValueError, match="not a full .x, y. grid"):
        track_ground_constraints(ground, broken, constraint_spacing_m=3.0)


def test_modal_irf_matches_impulse_response(tmp_path):
    """ModalIRF rows reproduce railvib.irf.impulse_response of the damped set; save/load."""
    from railvib import irf as irfmod

    rng = np.random.default_rng(0)
    n = 12
    K = np.diag(rng.uniform(1e6, 5e6, n)) + 1e5
    K = 0.5 * (K + K.T)
    w2, phi = np.linalg.eigh(K / 50.0)
    coords = np.column_stack([np.zeros(n), np.arange(n, dtype=float), np.zeros(n)])
    comp = np.array([2] * 6 + [0, 1, 2, 0, 1, 2])
    ms = ModalSet(freq_hz=np.sqrt(w2) / (2 * np.pi), shapes=phi / np.sqrt(50.0), coords=coords, component=comp,
                  groups={"track:rail": np.arange(6)[::-1], "ground:receivers": np.arange(6, 12)})
    dms = modal.damp(ms, beta_s=1e-3)
    irf = modal_irf(dms)
    assert np.all(np.diff(irf.rail_y_m) > 0)
    t = np.linspace(0, 0.05, 51)
    ref = irfmod.impulse_response(dms, [0, 1], [2], t)
    assert np.allclose(irf.rail_irf(t, [0, 1], [2]), ref, rtol=1e-12, atol=1e-14 * np.abs(ref).max())
    vref = irfmod.velocity_impulse_response(dms, [8, 11], [2], t)
    got = irf.receiver_velocity_irf(t, [2])
    assert np.allclose(got[[0, 1], [2, 2], 0], vref[:, 0], atol=1e-12 * np.abs(vref).max())
    irf.save(tmp_path / "irf.h5")
    back = ModalIRF.load(tmp_path / "irf.h5")
    assert np.array_equal(back.rail_u, irf.rail_u)


def test_embankment_receivers_replace_the_ground_points_below_them():
    """Issue 21 item 4: receivers on the embankment (the track's group "track:receivers",
    its surface nodes nearest to the receivers at x <= half its bottom width) are read
    there, not on the ground surface below: each replaces the ground receiver nearest in
    plan; the others stay on the ground; the health says which and at what height."""
    n = 15
    coords = np.zeros((n, 3))
    coords[:9, 0] = np.repeat([5.0, 7.0, 9.0], 3)                 # ground receivers at z = 0
    coords[9:15, 0] = np.repeat([5.1, 6.9], 3)                   # embankment slope nodes above them
    coords[9:15, 2] = np.repeat([-2.1, -1.0], 3)
    coords[:, 1] = 10.0
    comp = np.tile([0, 1, 2], 5)
    ms = ModalSet(freq_hz=[3.0, 5.0], shapes=np.arange(2 * n, dtype=float).reshape(n, 2) + 1, coords=coords,
                  component=comp, groups={"track:rail": np.array([2]), "ground:receivers": np.arange(9),
                                          "track:receivers": np.arange(9, 15)})
    dms = modal.damp(ms, beta_s=1e-3)
    irf = modal_irf(dms)
    np.testing.assert_array_equal(irf.receiver_u[0], dms.shapes[9:12])
    np.testing.assert_array_equal(irf.receiver_u[1], dms.shapes[12:15])
    np.testing.assert_array_equal(irf.receiver_u[2], dms.shapes[6:9])
    np.testing.assert_allclose(irf.receiver_xy_m[:, 0], [5.1, 6.9, 9.0])
    assert irf.attrs["health"]["receivers_on_embankment"] == [dict(index=0, x_m=5.1, z_m=-2.1),
                                                             dict(index=1, x_m=6.9, z_m=-1.0)]
    plain = modal_irf(dms, embankment_group="none")        # the at-grade track has no such group
    np.testing.assert_array_equal(plain.receiver_u[0], dms.shapes[0:3])


def test_no_ground_point_under_the_track_is_refused():
    track, ground = _track_and_ground()
    far = ground.replace(groups={"track_interface": np.flatnonzero(ground.coords[:, 0] > 10.0)})
    with pytest.raises(ValueError, match="no ground DOF of group 'track_interface' lies under the track"):
        track_ground_constraints(far, track, constraint_spacing_m=None)


def test_residual_ties_match_the_statics_to_the_tied_dofs_by_position():
    """railvib.system.residual_tie_flexibilities takes the tie statics in any order (they
    are matched by the tied DOFs' positions and components) and refuses statics of
    another ground."""
    from railvib.system import residual_tie_flexibilities

    track, ground = _track_and_ground()
    track = track.replace(groups={**track.groups, "rail": track.group("interface")[2::3][:5]})
    g, t = modal.damp(ground, beta_s=1e-3), modal.damp(track, beta_s=1e-3)
    Cg, Ct = track_ground_constraints(g, t, constraint_spacing_m=None)
    n = Cg.shape[0]
    rng = np.random.default_rng(3)
    A = rng.standard_normal((n, n))
    stat = dict(G_cc=A @ A.T * 1e-9 + np.eye(n) * 1e-8, F_cc=np.eye(n) * 2e-8,
                F_rc=rng.standard_normal((5, n)) * 1e-9, tie_coords=g.coords[Cg.indices],
                tie_component=g.component[Cg.indices])
    H, cross, health = residual_tie_flexibilities(g, t, Cg, Ct, stat)
    p = rng.permutation(n)
    shuffled = dict(G_cc=stat["G_cc"][np.ix_(p, p)], F_cc=stat["F_cc"][np.ix_(p, p)], F_rc=stat["F_rc"][:, p],
                    tie_coords=stat["tie_coords"][p], tie_component=stat["tie_component"][p])
    H2, cross2, _ = residual_tie_flexibilities(g, t, Cg, Ct, shuffled)
    np.testing.assert_allclose(H2, H, rtol=1e-12, atol=0)
    np.testing.assert_allclose(cross2, cross, rtol=1e-12, atol=0)
    assert health["n_ties"] == n
    other = dict(stat, tie_coords=stat["tie_coords"] + np.array([0.25, 0.0, 0.0]))
    with pytest.raises(ValueError, match="do not hold the ground DOF"):
        residual_tie_flexibilities(g, t, Cg, Ct, other)
