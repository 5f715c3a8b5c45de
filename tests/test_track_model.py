"""The assembled half-track model: config validation, geometry, springs, ties, modes.

Run: pytest tests/test_track_model.py -q -s
"""

import copy
import math

import numpy as np
import pytest

from railvib.modalset import ModalSet
from railvib.track import (DEFAULT_TRACK, EMBANKMENTS, UNDER_BALLAST_MATS, UNDER_SLEEPER_PADS, TrackSpec,
                           assemble_track, default_track, pad_damper_matrix, track_modes)
from railvib.track.mesh import build_mesh
from railvib.track.solids import hex_basis
from railvib.track.spec import sleeper_layout
from railvib.track.spectrum import band_modes

SHORT = dict(mesh_size_m=0.3, length_m=6.5)         # 10 sleepers, 4.8k DOFs


@pytest.fixture(scope="module")
def short_modes():
    return track_modes(default_track(**SHORT), 100.0)


TINY = dict(mesh_size_m=0.3, length_m=1.95)          # 3 sleepers, 1.3k DOFs (dense solver)


@pytest.fixture(scope="module")
def tiny_tied_freqs():
    return track_modes(default_track(**TINY), 80.0).freq_hz[:5]


# ------------------------------------------------------------------ config
def test_default_track_is_tables_7_1_and_7_2():
    spec = TrackSpec.from_config(DEFAULT_TRACK)
    assert spec.n_sleepers == 77 and math.isclose(spec.sleeper_centres_m[0], 0.325)
    assert spec.rail_area_m2 == pytest.approx(76.70e-4) and spec.rail_inertia_m4 == pytest.approx(3038.3e-8)
    assert [ly.name for ly in spec.layers] == ["ballast", "subballast", "subgrade"]
    assert TrackSpec.from_config(spec) is spec
    assert TrackSpec.from_config({"rail_profile": "UIC50"}).rail_inertia_m4 == pytest.approx(1940e-8)


@pytest.mark.parametrize("spacing, n, end", [(0.65, 77, 0.325), (0.60, 83, 0.425), (0.72, 70, 0.185)])
def test_sleeper_layouts_of_sec_7_3_4_fit_the_thesis_length(spacing, n, end):
    assert sleeper_layout(50.05, spacing, 0.24) == (n, pytest.approx(end))


@pytest.mark.parametrize("change, words", [
    ({"pad_stiffness_n_m": -90e6}, ["pad_stiffness_n_m", "-90000000.0", "(0"]),
    ({"sleeper_spacing_m": 0.65, "length_m": 0.3}, ["sleeper_spacing_m", "length_m", "end bays"]),
    ({"rail_profile": "UIC61"}, ["rail_profile", "UIC61", "UIC60"]),
    ({"pad_stifness_n_m": 1e8}, ["unknown key", "pad_stifness_n_m"]),
    ({"rail_x_m": 1.3}, ["rail_x_m", "1.3"]),
    ({"mesh_size_m": 0.0}, ["mesh_size_m", "0.0"]),
    ({"rail_beam": "rayleigh"}, ["rail_beam", "rayleigh", "timoshenko"]),
    ({"layers": [{"name": "ballast", "height_m": 0.3, "top_width_m": 2.0, "bottom_width_m": 3.0,
                  "youngs_modulus_pa": 8e7, "poisson_ratio": 0.35, "density_kg_m3": 2000}]},
     ["layers[0].top_width_m", "sleeper_width_m"]),
    ({"embankment": {**EMBANKMENTS["medium"], "top_width_m": 5.0}}, ["embankment.top_width_m", "subgrade"]),
    ({"embankment": {**EMBANKMENTS["medium"], "receiver_x_m": [2.0]}}, ["receiver_x_m", "2.0", "exposed"]),
    ({"under_sleeper_pad": {"stiffness_n_m": -1.0}}, ["under_sleeper_pad.stiffness_n_m", "-1.0"]),
    ({"layers": [{**DEFAULT_TRACK["layers"][0], "poisson_ratio": 0.5}]}, ["poisson_ratio", "0.5", "0.499"]),
])
def test_bad_input_names_key_value_and_range(change, words):
    with pytest.raises(ValueError) as exc:
        TrackSpec.from_config(default_track(**change))
    for w in words:
        assert w in str(exc.value), (w, str(exc.value))


def test_bad_f_max():
    with pytest.raises(ValueError, match="f_max"):
        track_modes(default_track(**SHORT), -5.0)


# ------------------------------------------------------------------ geometry
def test_mesh_geometry_levels_widths_and_element_sizes():
    spec = TrackSpec.from_config(default_track(mesh_size_m=0.1, length_m=1.95))
    mesh = build_mesh(spec)
    assert mesh.z_levels["subgrade"] == (pytest.approx(-0.4), 0.0)
    assert mesh.z_levels["ballast"] == (pytest.approx(-1.0), pytest.approx(-0.7))
    assert mesh.z_levels["sleepers"] == (pytest.approx(-1.2), pytest.approx(-1.0))
    assert mesh.rail_z == pytest.approx(-1.21)
    # sleeper edges are y-grid nodes
    for c in spec.sleeper_centres_m:
        for e in (c - 0.12, c + 0.12):
            assert np.min(np.abs(mesh.y - e)) < 1e-12
    for b in mesh.blocks:
        # element extents in x (lateral edges), y and z (vertical edges) within the mesh size
        # (vertical edges of the skewed columns are longer by up to the side slope factor)
        p, t = b.p, b.t
        for axis, pairs in ((0, ((0, 2), (1, 4), (3, 6))), (1, ((0, 1), (2, 4))), (2, ((0, 3), (4, 7)))):
            for a, c in pairs:
                assert np.abs(p[axis, t[a]] - p[axis, t[c]]).max() <= 0.1 * 1.0001, (b.name, axis)
        # positive Jacobians and the exact volume of the (half) trapezoidal prism
        basis = hex_basis(p, t)
        vol = float(basis.dx.sum())
        if b.name == "sleepers":
            exact = spec.n_sleepers * 1.2 * 0.24 * 0.2
        else:
            ly = next(x for x in spec.layers if x.name == b.name)
            exact = 0.25 * (ly.top_width_m + ly.bottom_width_m) * ly.height_m * spec.length_m
        assert vol == pytest.approx(exact, rel=1e-12)
        # lateral faces on the trapezoid sides: outer node lines at x = hw(z)
        if b.name != "sleepers":
            ly = next(x for x in spec.layers if x.name == b.name)
            outer = b.grids[0][-1] - b.offset
            zt, zb = mesh.z_levels[b.name]
            hw = 0.5 * ly.top_width_m + 0.5 * (ly.bottom_width_m - ly.top_width_m) * (p[2, outer] - zt) / (zb - zt)
            assert np.allclose(p[0, outer], hw)


def test_block_masses_are_exact():
    K, M, dofs = assemble_track(default_track(**SHORT))
    m = dofs.summary["mass_kg"]
    L = 6.5
    assert m["rail"] == pytest.approx(7900 * 76.70e-4 * L, rel=1e-12)
    assert m["sleepers"] == pytest.approx(10 * 1.2 * 0.24 * 0.2 * 2600, rel=1e-12)
    assert m["ballast"] == pytest.approx(0.25 * (3.0 + 3.96) * 0.3 * L * 2000, rel=1e-12)
    assert m["subgrade"] == pytest.approx(0.25 * (4.92 + 6.2) * 0.4 * L * 2000, rel=1e-12)
    assert abs(K - K.T).max() < 1e-9 * abs(K).max() and abs(M - M.T).max() < 1e-12 * abs(M).max()


def test_ties_reproduce_linear_fields():
    """Tie weights sum to 1 and interpolate the slave coordinates exactly (patch test)."""
    _, _, dofs = assemble_track(default_track(**SHORT))
    slave, masters, w = dofs.ties
    assert slave.size > 0
    assert np.allclose(w.sum(axis=1), 1.0)
    for c in range(3):
        xm = (w * dofs.coords[masters, c]).sum(axis=1)
        assert np.allclose(xm, dofs.coords[slave, c], atol=1e-12)
    assert np.all(dofs.component[masters] == dofs.component[slave][:, None])


# ------------------------------------------------------------------ springs
def test_rail_pad_springs_share_one_pad_per_sleeper():
    _, _, dofs = assemble_track(default_track(**SHORT))
    s = dofs.springs["rail_pad"]
    y = dofs.coords[s.rows.indices[s.rows.indptr[:-1]], 1]
    for c in TrackSpec.from_config(default_track(**SHORT)).sleeper_centres_m:
        sel = np.abs(y - c) <= 0.12 + 1e-9
        assert s.k_n_m[sel].sum() == pytest.approx(90e6) and s.c_n_s_m[sel].sum() == pytest.approx(30e3)


@pytest.mark.parametrize("kind", ["under_sleeper_pad", "under_ballast_mat"])
def test_interlayer_totals_and_stiff_limit(kind, tiny_tied_freqs):
    """Half-model totals = half the thesis values; very stiff layers recover the tied track."""
    base = TINY
    table = UNDER_SLEEPER_PADS if kind == "under_sleeper_pad" else UNDER_BALLAST_MATS
    _, _, dofs = assemble_track(default_track(**base, **{kind: table["medium"]}))
    s = dofs.springs[kind]
    normal = s.direction == 2
    # USP: per sleeper (3 here); UBM: per unit area of the thesis' 50.05 m model
    n_units = 3 if kind == "under_sleeper_pad" else base["length_m"] / 50.05
    assert s.k_n_m[normal].sum() == pytest.approx(0.5 * n_units * table["medium"]["stiffness_n_m"], rel=1e-12)
    assert s.c_n_s_m[normal].sum() == pytest.approx(0.5 * n_units * table["medium"]["damping_n_s_m"], rel=1e-12)
    assert np.allclose(s.k_n_m[~normal], 0.3 * np.tile(s.k_n_m[normal], 2))
    f_ref = tiny_tied_freqs
    soft = track_modes(default_track(**base, **{kind: table["medium"]}), 80.0).freq_hz[:5]
    stiff = {**table["medium"], "stiffness_n_m": 1e15, "tangential_stiffness_ratio": 1.0}
    f_stiff = track_modes(default_track(**base, **{kind: stiff}), 80.0).freq_hz[:5]
    print(f"{kind}: tied {np.round(f_ref, 2)}; medium {np.round(soft, 2)}; stiff limit {np.round(f_stiff, 2)}")
    assert np.all(soft < f_ref)
    assert np.allclose(f_stiff, f_ref, rtol=1e-4)


def test_pad_damper_matrix(short_modes):
    spec = default_track(**SHORT)
    _, _, dofs = assemble_track(spec)
    c_sel, c = pad_damper_matrix(spec, dofs)
    assert c_sel.shape == (dofs.springs["rail_pad"].k_n_m.size, short_modes.ndof)
    assert np.all(np.sort(c_sel, axis=1)[:, [0, -1]] == [-1.0, 1.0]) and np.all((c_sel != 0).sum(axis=1) == 2)
    assert c.sum() == pytest.approx(10 * 30e3)
    rail = short_modes.group("rail")
    pads = short_modes.group("pad_sleeper")
    plus = np.argmax(c_sel, axis=1)
    minus = np.argmin(c_sel, axis=1)
    assert set(plus) <= set(rail) and set(minus) <= set(pads)
    rel = c_sel @ short_modes.shapes
    assert np.allclose(rel, short_modes.shapes[plus] - short_modes.shapes[minus])
    with pytest.raises(KeyError, match="under_sleeper_pad"):
        pad_damper_matrix(spec, dofs, "under_sleeper_pad")


# ------------------------------------------------------------------ modal set
def test_modalset_groups_and_health(short_modes):
    ms = short_modes
    h = ms.attrs["health"]
    print(f"short track: {h['n_dofs']} DOFs, {ms.n_modes} modes to 100 Hz, f1 = {ms.freq_hz[0]:.3f} Hz, "
          f"M-orth error {h['m_orthonormality_error']:.1e}, residual {h['eig_residual']:.1e}, "
          f"{h['total_seconds']:.1f} s")
    assert h["eig_certified"] and h["modes_kept"] == ms.n_modes == h["eig_n_expected"]
    assert h["m_orthonormality_error"] < 1e-10 and h["eig_residual"] < 1e-6
    assert np.all(np.diff(ms.freq_hz) >= 0) and ms.freq_hz[0] > 0 and ms.freq_hz[-1] <= 100.0
    rail = ms.group("rail")
    assert np.all(ms.component[rail] == 2)
    assert np.all(np.diff(ms.coords[rail, 1]) > 0)
    assert np.allclose(ms.coords[rail, 0], 0.75) and np.allclose(ms.coords[rail, 2], -1.21)
    assert ms.coords[rail, 1][0] == 0.0 and ms.coords[rail, 1][-1] == pytest.approx(6.5)
    assert np.all(ms.shapes[rail[[0, -1]]] == 0.0)              # clamped ends
    itf = ms.group("interface")
    assert np.allclose(ms.coords[itf, 2], 0.0)                  # bottom surface, z = 0 = ground surface
    assert np.array_equal(ms.component[itf], np.tile([0, 1, 2], itf.size // 3))
    assert ms.coords[itf, 0].max() == pytest.approx(3.1) and ms.coords[itf, 0].min() == 0.0
    grid = h["interface_grid"]
    assert grid["nx"] * grid["ny"] * 3 == itf.size
    assert np.allclose(ms.coords[ms.group("pad_sleeper"), 2], -1.2)
    assert np.all(ms.mass_kg > 0)
    # rail lumped masses add up to the rail mass (end nodes carry half an element)
    assert ms.mass_kg[rail].sum() == pytest.approx(7900 * 76.70e-4 * 6.5, rel=1e-12)


def test_modalset_save_load(short_modes, tmp_path):
    path = tmp_path / "track.h5"
    short_modes.save(path)
    back = ModalSet.load(path)
    assert np.array_equal(back.freq_hz, short_modes.freq_hz) and np.array_equal(back.shapes, short_modes.shapes)
    assert back.attrs["provenance"]["config_hash"] == short_modes.attrs["provenance"]["config_hash"]
    assert set(back.groups) == set(short_modes.groups)


def test_slicing_matches_dense_eigensolution():
    """Spectrum slicing (certified by inertia counts) = dense eigh of the same matrices."""
    K, M, dofs = assemble_track(default_track(mesh_size_m=0.3, length_m=1.95))
    lam_max = (2 * np.pi * 150.0) ** 2
    dense = band_modes(K, M, lam_max, lam_shift=-10.0, dense_limit=10**6)
    sliced = band_modes(K, M, lam_max, lam_shift=-10.0, dense_limit=0, slice_modes=8)
    print(f"dense {dense.health['n_modes']} modes; sliced {sliced.health['n_modes']} in "
          f"{sliced.health['n_slices']} slices, certified {sliced.health['certified']}, "
          f"orth {sliced.health['orth_error']:.1e}")
    assert sliced.health["certified"] and sliced.health["n_slices"] >= 3
    assert np.allclose(sliced.eigenvalues, dense.eigenvalues, rtol=1e-9)
    overlap = np.abs(dense.vectors.T @ (M @ sliced.vectors))
    assert np.allclose(np.diag(overlap)[np.r_[np.diff(dense.eigenvalues) > 1e-6 * lam_max, True]], 1.0, atol=1e-6)


def test_backends_agree():
    pytest.importorskip("pypardiso")
    K, M, _ = assemble_track(default_track(mesh_size_m=0.3, length_m=1.95))
    a = band_modes(K, M, (2 * np.pi * 100) ** 2, lam_shift=-10.0, dense_limit=0, backend="superlu")
    b = band_modes(K, M, (2 * np.pi * 100) ** 2, lam_shift=-10.0, dense_limit=0, backend="pardiso")
    assert a.health["certified"] and b.health["certified"]
    assert np.allclose(a.eigenvalues, b.eigenvalues, rtol=1e-9)


# ------------------------------------------------------------------ embankment
def test_embankment_receivers_on_the_slope():
    emb = copy.deepcopy(EMBANKMENTS["medium"])
    emb["mesh_size_m"] = 0.5
    spec = TrackSpec.from_config(default_track(mesh_size_m=0.3, length_m=1.95, embankment=emb))
    assert spec.embankment.slope_deg == pytest.approx(30.0, abs=0.02)
    ms = track_modes(spec, 60.0)
    rec = ms.group("receivers")
    assert rec.size == 6 and np.array_equal(ms.component[rec], [0, 1, 2, 0, 1, 2])
    x, z = ms.coords[rec, 0], ms.coords[rec, 2]
    # node lines are placed through the receivers: exactly at x = 5 and 7 m, y = L/2,
    # on the slope z = -3 + (x - 3.5) * 3 / 5.2 (29.98 deg)
    assert np.allclose(x[::3], [5.0, 7.0]) and np.allclose(ms.coords[rec, 1], 0.975)
    assert np.allclose(z, -3.0 + (x - 3.5) * 3.0 / 5.2, atol=1e-9)
    itf = ms.group("interface")
    assert np.allclose(ms.coords[itf, 2], 0.0) and ms.coords[itf, 0].max() == pytest.approx(8.7)
    assert ms.attrs["health"]["z_levels_m"]["subgrade"] == [pytest.approx(-3.4), pytest.approx(-3.0)]
    assert ms.n_modes > 0 and ms.attrs["health"]["m_orthonormality_error"] < 1e-10


# ------------------------------------------------------------------ convergence
def _toy(h):
    """A short track whose geometry every mesh size below divides exactly."""
    return default_track(
        length_m=1.8, mesh_size_m=h, sleeper_spacing_m=0.9, sleeper_length_m=0.3, sleeper_width_m=1.2,
        rail_x_m=0.3, sleeper_height_m=0.3,
        layers=[dict(name="ballast", height_m=0.3, top_width_m=1.8, bottom_width_m=1.8, youngs_modulus_pa=80e6,
                     poisson_ratio=0.35, density_kg_m3=2000.0),
                dict(name="subgrade", height_m=0.3, top_width_m=1.8, bottom_width_m=2.4,
                     youngs_modulus_pa=120e6, poisson_ratio=0.35, density_kg_m3=2000.0)])


def test_track_mesh_convergence():
    """First modes of a short track on 3 nested meshes: monotone, observed order fitted.

    Trilinear hexes converge at O(h^2) on smooth problems (test_track_solids).
    The track is not smooth: the sleepers resting on the ballast make re-entrant
    edges with a 375:1 stiffness jump, and the clamped ends meet free faces;
    their stress singularities cut the observed order to about 1.1-1.6 (a
    "sliding"-ended variant gives the same; a continuous soft sleeper slab
    raises it to 1.6-2.2). Reported with the extrapolated error of h = 0.1 m.
    """
    from test_track_solids import _fit_order

    hs = np.array([0.15, 0.1, 0.075])
    f = np.array([track_modes(_toy(h), 90.0, dense_limit=0).freq_hz[:4] for h in hs])
    for j in range(4):
        order, f0 = _fit_order(hs, f[:, j])
        err01 = f[1, j] / f0 - 1
        print(f"toy track mode {j + 1}: f = {np.round(f[:, j], 3)} Hz at h = {hs} m; observed order {order:.2f}; "
              f"extrapolated f0 = {f0:.2f} Hz; error at h = 0.1: {err01:+.3f}")
        assert np.all(np.diff(f[:, j]) < 0)
        assert 0.7 < order < 2.3
        assert 0 < err01 < 0.08


# ------------------------------------------------------------------ config adapter
def test_track_from_case_config():
    """config/config.yaml cases map onto valid track dicts (Tables 6-2/6-3, 7-x, 8-x)."""
    from pathlib import Path

    from railvib.track.fromconfig import track_from_case

    path = Path(__file__).resolve().parents[1] / "config" / "config.yaml"
    if not path.exists():
        pytest.skip("config/config.yaml not present")
    from railvib.config import case_config, load_config

    cfg = load_config(path)
    ref = TrackSpec.from_config(track_from_case(case_config(cfg, "reference", "reference")))
    assert ref.length_m == pytest.approx(cfg["ground_mesh"]["size_y_m"])
    assert ref.pad_stiffness_n_m == 90e6 and [ly.name for ly in ref.layers] == ["ballast", "subballast", "subgrade"]
    soft = TrackSpec.from_config(track_from_case(case_config(cfg, "track_stiffness", "softer")))
    assert [ly.material.youngs_modulus_pa for ly in soft.layers] == [40e6, 100e6, 60e6]
    emb = TrackSpec.from_config(track_from_case(case_config(cfg, "embankment", "medium")))
    assert emb.embankment.receiver_x_m == (5.0, 7.0) and emb.embankment.slope_deg == pytest.approx(30, abs=0.05)
    val = TrackSpec.from_config(track_from_case(case_config(cfg, "validation_leuze_2012", "thalys_299_km_h")))
    assert val.sleeper_spacing_m == 0.6 and val.layers[-1].bottom_width_m == 6.62


# ------------------------------------------------------------------ damped track
def test_damp_track_equals_direct_state_space():
    """Rayleigh + rail-pad dampers by modal coupling (all modes kept) = direct state-space roots."""
    import scipy.sparse as sp

    from railvib.track.damping import damp_track

    tr = default_track(mesh_size_m=0.4, length_m=0.65)
    ms = track_modes(tr, 1e6)                       # all modes of the small model
    K, M, dofs = assemble_track(tr)
    assert ms.n_modes == K.shape[0]
    d = damp_track(ms, tr, beta_s=4e-4)
    s = dofs.springs["rail_pad"]
    C = 4e-4 * K + dofs.T.T @ s.rows.T @ sp.diags(s.c_n_s_m) @ s.rows @ dofs.T
    n = K.shape[0]
    Md = M.toarray()
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(Md, K.toarray()), -np.linalg.solve(Md, C.toarray())]])
    lam = np.linalg.eigvals(A)
    osc = np.sort_complex(lam[lam.imag > 1e-9 * np.abs(lam).max()])
    got = np.sort_complex(d.eigenvalues[d.eigenvalues.imag > 0])
    assert got.size == osc.size
    err = max(np.min(np.abs(osc - x)) / abs(x) for x in got)
    print(f"{n} DOFs: {got.size} damped oscillatory roots, max relative mismatch {err:.1e}")
    assert err < 1e-9
    with pytest.raises(ValueError, match="another track"):
        damp_track(ms, default_track(mesh_size_m=0.4, length_m=0.65, pad_stiffness_n_m=1e8), beta_s=4e-4)


def test_rail_static_flexibility_is_the_limit_of_the_modal_sum():
    """The rail's static flexibility (one LU) is what the modal sum sum phi phi^T / omega^2
    tends to as the retained band grows; the residual for the kept modes is positive
    semi-definite and shrinks as modes are added (1.3k-DOF track, dense solver)."""
    from railvib.track.modes import rail_residual_flexibility, rail_static_flexibility

    track = default_track(**TINY)
    F = rail_static_flexibility(track)
    live = np.abs(np.diag(F)) > 0
    assert np.allclose(F, F.T) and np.linalg.eigvalsh(F[np.ix_(live, live)]).min() > 0
    sizes = []
    for f_max in (200.0, 1000.0, 5000.0):
        R = rail_residual_flexibility(track_modes(track, f_max), F)
        ev = np.linalg.eigvalsh(R[np.ix_(live, live)])
        assert ev.min() > -1e-9 * np.abs(F).max()
        sizes.append(np.trace(R))
    # measured trace(R) / trace(F): 0.82 (72 modes), 0.13 (1047), 0.0027 (1213, all below 5 kHz)
    assert sizes[0] > sizes[1] > sizes[2] and sizes[2] < 0.01 * np.trace(F)


# ------------------------------------------------------------------ embankment cost (issue 20 item 5)
def _tiny_embankment(h_emb=0.5):
    emb = copy.deepcopy(EMBANKMENTS["soft"])
    emb["mesh_size_m"] = h_emb
    return default_track(mesh_size_m=0.3, length_m=1.95, embankment=emb)


def test_orderings_give_the_same_modes_and_the_cheaper_one_is_chosen():
    """The minimum-degree path (chosen for the wide embankment) = the banded path."""
    from railvib.track.spectrum import Factor, choose_ordering, rcm_envelope

    K, M, _ = assemble_track(_tiny_embankment())
    lam_max = (2 * np.pi * 60.0) ** 2
    rcm = band_modes(K, M, lam_max, lam_shift=-10.0, dense_limit=0, backend="superlu", ordering="rcm")
    mmd = band_modes(K, M, lam_max, lam_shift=-10.0, dense_limit=0, backend="superlu", ordering="mmd")
    assert rcm.health["certified"] and mmd.health["certified"] and mmd.health["n_modes"] > 5
    assert np.allclose(mmd.eigenvalues, rcm.eigenvalues, rtol=1e-9)
    assert choose_ordering(K, M, lam_max) == ("mmd", mmd.health["n_modes"])
    # a long, thin track keeps the banded ordering, whose fill the envelope predicts
    K2, M2, _ = assemble_track(default_track(mesh_size_m=0.4, length_m=13.0))
    a = K2 - lam_max * M2
    assert choose_ordering(K2, M2, lam_max)[0] == "rcm"
    assert Factor(a, "superlu", ordering="rcm").fill == pytest.approx(2 * rcm_envelope(a) + a.shape[0], rel=0.01)


def test_band_modes_logs_progress(caplog):
    K, M, _ = assemble_track(_tiny_embankment())
    with caplog.at_level("INFO", logger="railvib.track.spectrum"):
        band_modes(K, M, (2 * np.pi * 60.0) ** 2, lam_shift=-10.0, dense_limit=0, backend="superlu")
    text = caplog.text
    assert "modes below 60.00 Hz" in text and "ordering mmd" in text and "slice 1/1" in text, text


def test_rail_flexibility_equals_a_direct_solve():
    """rail_static_flexibility (LDL^T, chosen ordering, blocks of right-hand sides) =
    scipy's spsolve of the same stiffness."""
    import scipy.sparse.linalg as spla

    from railvib.track.modes import rail_static_flexibility

    track = _tiny_embankment()
    F = rail_static_flexibility(track)
    K, _, dofs = assemble_track(track)
    B = dofs.T[dofs.kept].tocsr()[np.asarray(dofs.groups["rail"])]
    ref = B @ spla.spsolve(K.tocsc(), B.T.toarray())
    assert F.shape == ref.shape and np.abs(ref).max() > 0
    assert np.allclose(F, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())


def test_default_embankment_mesh_is_the_configured_size():
    """The default preset meshes the embankment at track_mesh.embankment_element_size_m
    (at the track's 0.20 m it was 55k of 68k elements and needed 22.9 GB); the track
    model of every embankment case stays below a size that fits in 8 GB."""
    from pathlib import Path

    from railvib.config import ConfigError, case_config, load_config, validate_config
    from railvib.track.fromconfig import track_from_case

    cfg = load_config(Path(__file__).resolve().parents[1] / "config" / "config.yaml")
    h_emb = cfg["track_mesh"]["embankment_element_size_m"]
    assert h_emb > cfg["track_mesh"]["element_size_m"]
    for case in ("soft", "medium", "stiff"):
        spec = TrackSpec.from_config(track_from_case(case_config(cfg, "embankment", case)))
        assert spec.embankment.mesh_size_m == h_emb
        mesh = build_mesh(spec)
        assert mesh.n_elements < 25_000, (case, mesh.n_elements)
    no_key = copy.deepcopy(cfg)
    del no_key["track_mesh"]["embankment_element_size_m"]
    spec = TrackSpec.from_config(track_from_case(case_config(no_key, "embankment", "soft")))
    assert spec.embankment.mesh_size_m == cfg["track_mesh"]["element_size_m"]
    bad = copy.deepcopy(cfg)
    bad["track_mesh"]["embankment_element_size_m"] = 0.1
    with pytest.raises(ConfigError, match="track_mesh.embankment_element_size_m = 0.1"):
        validate_config(bad)
