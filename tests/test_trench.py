"""The trench ground of thesis Sec. 8.3 (railvib.trench, railvib.trenchplan).

Layer 1 is split into two SBP blocks either side of the trench, each coupled to layer 2
at every point of its bottom face; the trench faces are free. Checked here on small
blocks (8 x 4 m plan, 1 m layers of 8 cells, 0.25 m lateral cells, 0.5 m along y):

* the split ground without a trench (the blocks touching, coupled along their common
  vertical face too) equals the unsplit ground, with the tolerance of the other
  coupling tests (tests/test_ground_sbp.py: lowest 50 elastic frequencies within 1 %,
  surface receptance within 5 %);
* the trench faces carry no coupling row (traction-free), and a trench lowers the
  response behind it;
* the held ends of the outer block, the interpolation at the block edges, the grid
  checks and the workflow's plan of the trench study.

The default-config trend (levels behind the trench lower for both widths) is read
from ``results/studies/trench/indicators.csv`` when that study has run.
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

from railvib import fdgrid, ground, irf, modal, naming, trench, trenchplan
from railvib.enrich import Enrichment
from railvib.material import Material
from railvib.modalset import ModalSet
from railvib.soil import HELD_ENDS, held_dofs, layer_modes

from test_ground_sbp import _assert_equals_block
from workflow_copy import copy_workflow

REPO = Path(__file__).resolve().parents[1]
E, NU, RHO = 150e6, 0.25, 2000.0
LX, LY, T, NZ, HX, HY = 8.0, 4.0, 1.0, 8, 0.25, 0.5
F_LAYER, F_KEEP = 140.0, 105.0
FACES = ("face_z0", "face_z1")


def _block(width, held, faces=FACES):
    return layer_modes(size_m=(width, LY, T), spacing_m=(HX, HY, T / NZ), material=Material(E, NU, RHO),
                       f_max_hz=F_LAYER, enrichment=Enrichment(constraint_spacing_m=None, load_faces=faces),
                       scheme="sbp4", held=held)


def _split(edges, touching):
    """The two layer-1 blocks of railvib.trenchplan.trench_blocks on a held layer 2."""
    inner, outer = trenchplan.trench_blocks(LX, *edges)
    extra_in, extra_out = (("face_x1",), ("face_x0",)) if touching else ((), ())
    sets = [ground.place_layer(_block(inner.width_m, True, FACES + extra_in), 0.0, inner.name),
            ground.place_layer(_block(outer.width_m, HELD_ENDS, FACES + extra_out), 0.0, outer.name, outer.x0_m),
            ground.place_layer(_block(LX, True), T, "layer_2")]
    return sets, trenchplan.ground_interfaces([s.attrs["layer"]["name"] for s in sets], touching=touching)


@pytest.fixture(scope="module")
def unsplit():
    layers = [ground.place_layer(_block(LX, True), k * T, f"layer_{k + 1}") for k in range(2)]
    return ground.couple_layers(layers, f_max_hz=F_KEEP)


@pytest.fixture(scope="module")
def trenched():
    sets, pairs = _split((3.5, 4.5), touching=False)
    return sets, pairs, trench.couple_blocks(sets, pairs, f_max_hz=F_KEEP)


@pytest.mark.slow
def test_split_ground_without_trench_equals_the_unsplit_ground(unsplit):
    """Layer 1 as two touching 4 m blocks (16 cells each), coupled to layer 2 and to each
    other at every point, equals the unsplit two-layer ground: lowest 50 elastic
    frequencies within 1 % (measured max 0.069 %, rms 0.029 %; the same count below
    105 Hz) and the surface receptance within 5 %. With 8 cells per block (0.5 m) the
    split ground had 258 modes below 105 Hz instead of 246 and was 2 % off, which is why
    the trench study's grounds use ground_mesh.trench_spacing_x_m."""
    sets, pairs = _split((4.0, 4.0), touching=True)
    split = trench.couple_blocks(sets, pairs, f_max_hz=F_KEEP)
    assert split.attrs["health"]["interpolated_rows"] > 0     # the blocks' edge points on layer 2
    assert split.n_modes == unsplit.n_modes
    _assert_equals_block(split, unsplit, n_rigid=0)


def test_trench_faces_carry_no_coupling_row(trenched):
    """The trench faces (inner block x = 3.5 m, outer block x = 4.5 m, above their bottom
    edge) are in no constraint row: they are traction-free. Layer 2's top face under the
    trench is tied to nothing: its DOFs enter only the interpolation of the blocks'
    bottom-edge points (x = 3.5 m and 4.5 m). Every bottom-face DOF of both blocks is
    coupled, each once."""
    sets, pairs, _ = trenched
    C, counts, n_interp = trench.ground_rows(sets, pairs)
    assert pairs == [(trench.INNER, "face_z1", "layer_2", "face_z0"), (trench.OUTER, "face_z1", "layer_2", "face_z0")]
    assert trench.free_faces_rows(C, sets, [(trench.INNER, "face_x1"), (trench.OUTER, "face_x0")]) == 0
    assert counts == [sets[0].group("face_z1").size, sets[1].group("face_z1").size]
    l2 = sets[2]
    top = l2.group("face_z0")
    under = top[(l2.coords[top, 0] > 3.5 + 1e-9) & (l2.coords[top, 0] < 4.5 - 1e-9)]
    off = sets[0].ndof + sets[1].ndof
    assert under.size > 0
    C = C.tocsc()
    touching = np.unique(C[:, under + off].tocoo().row)
    assert 0 < touching.size <= n_interp
    blocks_x = np.concatenate([sets[0].coords[:, 0], sets[1].coords[:, 0]])
    for r in touching:             # each such row ties one block-edge DOF (coefficient +1) to layer 2
        row = C[r, :off].tocoo()
        assert row.nnz == 1 and row.data[0] == 1.0
        assert np.isclose(blocks_x[row.col[0]], 3.5) or np.isclose(blocks_x[row.col[0]], 4.5)


@pytest.mark.slow
def test_a_trench_lowers_the_response_behind_it(unsplit, trenched):
    """Vertical receptance from a surface point in front of the trench (x = 1 m) to the
    surface behind it (x = 6-7 m), Rayleigh damping beta = 4e-4 s, 20-80 Hz: lower with
    the 1 m deep trench than without (measured 0.874 of it); in front of it (x = 2.5 m)
    it changes less (1.027). The small ground's trench is a third of a Rayleigh wavelength
    deep at 50 Hz, so the reduction is modest."""
    _, _, tr = trenched
    freq = np.linspace(20.0, 80.0, 61)

    def rms(ms, x_to):
        dms = modal.damp(ms, beta_s=4e-4)
        src, _ = ground.surface_points(dms, np.array([[1.0, 1.75]]), components=(2,))
        to, _ = ground.surface_points(dms, np.array([[x, 1.75] for x in x_to]), components=(2,))
        h = irf.receptance(dms, [int(d) for d in to[:, 0]], [int(src[0, 0])], freq)
        return float(np.sqrt(np.mean(np.abs(h) ** 2)))

    behind = rms(tr, (6.0, 6.5, 7.0)) / rms(unsplit, (6.0, 6.5, 7.0))
    front = rms(tr, (2.5,)) / rms(unsplit, (2.5,))
    print(f"trench / no trench, rms receptance 20-80 Hz: behind {behind:.3f}, in front {front:.3f}")
    assert behind < 0.95
    assert abs(math.log(front)) < abs(math.log(behind))


def test_outer_block_holds_only_its_ends():
    """The outer block (railvib.soil.HELD_ENDS) equals the directly constrained FD block
    with its ends y = 0, y = L_y held and both x faces free: same frequencies; it keeps
    u_x on x = 0, and its layer id says so (``_heldy``)."""
    size, spacing = (4.0, LY, T), (0.5, HY, T / NZ)
    ms = layer_modes(size_m=size, spacing_m=spacing, material=Material(E, NU, RHO), f_max_hz=F_LAYER, scheme="sbp4",
                     held=HELD_ENDS)
    grid = fdgrid.Grid.from_size(size, spacing, scheme="sbp4")
    k, m = fdgrid.system_matrices(grid, Material(E, NU, RHO))
    free = np.flatnonzero(~held_dofs(grid, HELD_ENDS))
    lam = sla.eigh(k[free][:, free].toarray(), np.diag(m[free]), eigvals_only=True)
    ref = np.sqrt(lam[lam <= (2 * math.pi * F_LAYER) ** 2]) / (2 * math.pi)
    np.testing.assert_allclose(ms.freq_hz, ref, rtol=1e-8)
    assert len(ms.attrs["health"]["classes"]) == 8          # the x mirror is kept: both x faces free
    x0 = (np.abs(ms.coords[:, 0]) < 1e-9) & (ms.component == 0)
    assert x0.sum() > 0 and ground.held_faces_check(ms, size_y_m=LY)["dofs_on_fixed_faces"] == x0.sum()
    spec = naming.LayerSpec(size, spacing, E, NU, RHO, F_LAYER, 0.0, "sbp4", True, False)
    text = naming.layer_id(spec)
    assert text.endswith("_sbp4_heldy") and re.fullmatch(naming.LAYER_ID_RE, text)
    assert spec.held_faces == HELD_ENDS


def test_edge_points_are_interpolated_exactly_for_cubics():
    """A block edge point that the layer's staggered grid does not carry is tied to the
    layer's field interpolated there: exact for a cubic in x; a face off the layer is
    refused."""
    xs_lower = np.array([0.0, 0.25, 0.75, 1.25, 1.75, 2.0])          # a centre grid with end points
    xs_upper = np.array([0.0, 0.25, 0.75, 1.0])                      # a block ending at x = 1 m

    def face(xs, name):
        coords = np.column_stack([xs, np.zeros_like(xs), np.full_like(xs, 1.0)])
        return ModalSet(freq_hz=[1.0], shapes=np.ones((xs.size, 1)), coords=coords,
                        component=np.ones(xs.size, np.int8), groups={name: np.arange(xs.size)})

    upper, lower = face(xs_upper, "face_z1"), face(xs_lower, "face_z0")
    ca, cb, n_interp = trench.face_rows(upper, lower, "face_z1", "face_z0")
    assert n_interp == 1 and ca.shape[0] == 4
    cubic = lambda x: 1 + 2 * x - 3 * x ** 2 + 0.5 * x ** 3       # noqa: E731
    np.testing.assert_allclose(cb @ cubic(xs_lower), ca @ cubic(xs_upper), rtol=1e-13)
    with pytest.raises(ValueError, match="lies off face_z0"):
        trench.face_rows(face(np.array([0.25, 2.5]), "face_z1"), lower, "face_z1", "face_z0")


def test_block_grid_checks():
    """The 2.0 m trench (edges 9.5 and 11.5 m) does not fit the default 1 m grid (0.5 m
    does); a block narrower than 8 cells is refused."""
    blocks = trenchplan.trench_blocks(25.0, *trenchplan.trench_edges(10.5, 2.0))
    assert [(b.x0_m, b.width_m, b.held_x0) for b in blocks] == [(0.0, 9.5, True), (11.5, 13.5, False)]
    with pytest.raises(ValueError, match=r"x = 9\.5 m is not a node of the 1\.0 m lateral grid.*0\.5 m fits"):
        trenchplan.check_block_grid(blocks, 1.0)
    assert trenchplan.check_block_grid(blocks, 0.5) == [19, 27]
    assert trenchplan.check_block_grid(trenchplan.trench_blocks(25.0, 10.0, 11.0), 1.0) == [10, 14]
    with pytest.raises(ValueError, match="layer_1_outer: 3.0 m wide is 3 cells"):
        trenchplan.check_block_grid(trenchplan.trench_blocks(25.0, 21.0, 22.0), 1.0)
    with pytest.raises(ValueError, match="allowed 0 < inner <= outer"):
        trenchplan.trench_blocks(25.0, 11.0, 10.0)


# ------------------------------------------------------------------ the workflow's plan (dry runs)
def _dry(tmp_path, *args):
    copy_workflow(tmp_path, tiny=False)
    return subprocess.run([sys.executable, "-m", "snakemake", "-n", *args], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)


@pytest.mark.skipif(shutil.which("snakemake") is None, reason="snakemake not installed")
def test_the_trench_study_plans_the_split_grounds(tmp_path):
    """results/studies/trench/indicators.csv is planned (it was refused before): three
    grounds on the 0.5 m lateral grid, the layer-1 blocks of both trenches as layer
    eigen-analyses of their own (the outer ones ``_heldy``); the thesis preset (W-AFDA
    lattice layers) is refused with the reason."""
    res = _dry(tmp_path, "--", "results/studies/trench/indicators.csv")
    text = res.stdout + res.stderr
    assert res.returncode == 0, text[-3000:]
    for stem in ("L10x20.15x3_h0.5x1x0.375", "L14x20.15x3_h0.5x1x0.375", "L9.5x20.15x3_h0.5x1x0.375",
                 "L13.5x20.15x3_h0.5x1x0.375", "L25x20.15x3_h0.5x1x0.375"):
        assert f"results/layers/{stem}" in text, stem
    assert text.count("_heldy.h5") >= 2
    assert "rule couple_ground" in text and text.count("rule couple_ground:") == 3
    res = _dry(tmp_path, "--configfile", "config/thesis.yaml", "--", "results/studies/trench/indicators.csv")
    assert res.returncode != 0
    assert "needs ground_mesh.fd_scheme = sbp4" in res.stdout + res.stderr


# ------------------------------------------------------------------ the default config's results
TABLE = REPO / "results" / "studies" / "trench" / "indicators.csv"


@pytest.mark.skipif(not TABLE.exists(), reason="run `snakemake -c2 results/studies/trench/indicators.csv` first")
@pytest.mark.parametrize("case,outer_edge_m", [("width_1_0_m", 11.0), ("width_2_0_m", 11.5)])
def test_default_trench_lowers_the_levels_behind_it(case, outer_edge_m):
    """Sec. 8.3: "a clear mitigation is predicted when a trench is present". Behind the
    trench (receivers beyond its outer face) the mean vertical KB_F,max and PPV are lower
    than without it, for both widths."""
    from railvib.results import read_rows

    rows = read_rows(TABLE)

    def mean(c, key):
        return float(np.mean([r[key] for r in rows if r["case"] == c and r["direction"] == "z"
                              and r["distance_m"] > outer_edge_m]))

    for key in ("kbfmax_m_s", "ppv_m_s"):
        assert mean(case, key) < mean("none", key), (case, key)
