"""railvib.resources: the sizes are right, the requests bound the recorded peaks from
above without being loose, and the workflow's heavy rules declare them."""

import importlib.util
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from railvib import fdgrid, naming
from railvib import resources as rvres
from workflow_copy import copy_workflow

REPO = Path(__file__).resolve().parents[1]

THESIS_L1 = "L25x50.05x3_h0.65x0.65x0.375_E150000000_nu0.3_rho2000_f111.81_c1.95"
THESIS_L3 = "L25x50.05x4_h0.65x0.65x0.5_E1000000000_nu0.3_rho2000_f122.99_c1.95"
THESIS_MESH = dict(size_x_m=25.0, size_y_m=50.05, spacing_m=0.65, nz_cells_per_layer=8, fd_scheme="w-afda",
                   f_fix_hz=89.0, f_couple_hz=90.0,
                   materials=[(3.0, 1.5e8, 0.3, 2000.0), (3.0, 3.0e8, 0.3, 2000.0), (4.0, 1.0e9, 0.3, 2000.0)])


_SPECS = {THESIS_L1: naming.LayerSpec((25, 50.05, 3), (0.65, 0.65, 0.375), 1.5e8, 0.3, 2000, 111.81, 1.95),
          THESIS_L3: naming.LayerSpec((25, 50.05, 4), (0.65, 0.65, 0.5), 1.0e9, 0.3, 2000, 122.99, 1.95),
          "L25x20.15x3_h1x1x0.375_E150000000_nu0.3_rho2000_f67.09_c0_sbp4_held":
              naming.LayerSpec((25, 20.15, 3), (1, 1, 0.375), 1.5e8, 0.3, 2000, 67.09, 0, "sbp4", True),
          "L25x20.15x4_h1x1x0.5_E1000000000_nu0.3_rho2000_f73.8_c0_sbp4_held":
              naming.LayerSpec((25, 20.15, 4), (1, 1, 0.5), 1.0e9, 0.3, 2000, 73.8, 0, "sbp4", True)}


def _spec(layer_id):
    spec = _SPECS[layer_id]
    assert naming.layer_id(spec) == layer_id
    return spec.as_dict()


def _thesis_ground():
    specs = [_spec(THESIS_L1), _spec(THESIS_L1), _spec(THESIS_L3)]    # layer 2 is layer 1's base scaled
    return specs, rvres.ground_sizes(specs, THESIS_MESH, held=False)


def test_module_imports_only_the_standard_library():
    code = "import sys, railvib.resources; bad = {'numpy', 'scipy', 'h5py'} & set(sys.modules); print(sorted(bad))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("cells", [(38, 77, 8), (25, 20, 8), (6, 5, 5)])
@pytest.mark.parametrize("scheme", ["w-afda", "sbp4"])
def test_fd_dofs_equal_the_grid(cells, scheme):
    grid = fdgrid.Grid(cells, (1.0, 1.0, 1.0), scheme)
    assert rvres.fd_dofs(cells, scheme) == grid.ndof


def test_sizes_of_the_thesis_runs():
    """The recorded counts (benchmarks/README.md): layer 1 74,070 DOFs, 16,578 band and
    3,868 enrichment modes on 23,568 kept DOFs; layer 3 1,716 + 4,180; the fixed ground
    11,346 modes on 23,585 DOFs; the tracks 47,492 and 561,176 DOFs."""
    l1, l3 = rvres.layer_sizes(_spec(THESIS_L1)), rvres.layer_sizes(_spec(THESIS_L3))
    assert l1["dofs"] == 74070
    assert 23568 <= l1["kept"] <= 1.1 * 23568
    assert l1["band"] == pytest.approx(16578, rel=0.03) and l3["band"] == pytest.approx(1716, rel=0.03)
    assert l1["enrichment"] == pytest.approx(3868, rel=0.1) and l3["enrichment"] == pytest.approx(4180, rel=0.1)
    _, g = _thesis_ground()
    assert g["fixed"] == pytest.approx(11346, rel=0.03)
    assert g["chain"] == pytest.approx(23585, rel=0.05)
    assert rvres.track_dofs(20.15, 0.2) == pytest.approx(47492, rel=1e-9)
    assert rvres.track_dofs(50.05, 0.1) == pytest.approx(561176, rel=0.02)
    assert rvres.track_dofs(20.15, 0.2, 18.3, 0.5) == pytest.approx(56318, rel=0.05)


# The recorded thesis-size peaks (GB, benchmarks/README.md and results.jsonl, the run of
# 2026-12-21; the track of 2026-12-12) and wall times (min).
THESIS_RECORDED = {
    "layer_eigen": (11.90, 27.3), "scale_layer": (14.06, 49.4 / 60 / 3), "fix_ground": (18.87, 25.6),
    "couple_ground": (18.51, 21.6), "damp_ground": (13.20, 46.4 / 60), "boundary_damp_ground": (16.55, 24.3),
    "track_modes": (9.91, 23.7),
}


def _thesis_request(rule):
    specs, g = _thesis_ground()
    if rule == "layer_eigen":
        return rvres.layer_eigen(specs[0])
    if rule == "scale_layer":
        return rvres.scale_layer(specs[0])
    if rule in ("fix_ground", "couple_ground"):
        return rvres.couple_or_fix_ground(specs, THESIS_MESH, False, rule)
    if rule == "damp_ground":
        return rvres.damp_ground(11346, 23585)
    if rule == "boundary_damp_ground":
        return rvres.boundary_damp_ground(g["fixed"], g["chain"])
    if rule == "track_modes":
        return rvres.track_modes(rvres.track_dofs(50.05, 0.1))
    raise KeyError(rule)


@pytest.mark.parametrize("rule", sorted(THESIS_RECORDED))
def test_thesis_requests_bound_the_recorded_runs(rule):
    """The request covers the recorded peak and is at most twice it; the run time asked
    covers the recorded one with room for a slower machine."""
    peak_gb, minutes = THESIS_RECORDED[rule]
    req = _thesis_request(rule)
    assert peak_gb <= req.mem_mb / 1000 <= 2.0 * peak_gb, (rule, req)
    assert 0.85 * peak_gb <= req.estimate_gb <= 1.6 * peak_gb, (rule, req)
    assert req.runtime >= 2 * minutes, (rule, req)
    assert req.estimate_min >= 0.85 * minutes, (rule, req)


def test_the_softer_thesis_ground_needs_more_than_the_reference():
    """E x 0.8 on every layer: (1 / 0.8)^1.5 = 1.40 x the modes below 89 Hz, so its dense
    absorbing-boundary problem needs about 1.95 x the memory."""
    specs, g = _thesis_ground()
    soft = dict(THESIS_MESH, materials=[(t, 0.8 * e, nu, rho) for t, e, nu, rho in THESIS_MESH["materials"]])
    gs = rvres.ground_sizes(specs, soft, held=False)
    assert gs["fixed"] / g["fixed"] == pytest.approx(0.8 ** -1.5, rel=1e-9)
    soft_gb = rvres.boundary_damp_ground(gs["fixed"], 0).estimate_gb
    ratio = soft_gb / rvres.boundary_damp_ground(g["fixed"], 0).estimate_gb
    assert ratio == pytest.approx(1.95, rel=0.03)


def test_request_margins_floors_and_refusals():
    r = rvres.request(8.0, 20.0, threads=2)
    assert r.mem_mb == math.ceil(8.0 * rvres.MEM_MARGIN * 10) * 100
    assert r.runtime == math.ceil(20 * rvres.RUNTIME_MARGIN)
    assert r.resources() == dict(mem_mb=r.mem_mb, runtime=r.runtime) and r.threads == 2
    tiny = rvres.request(0.01, 0.01)
    assert (tiny.mem_mb, tiny.runtime) == (rvres.MIN_MEM_MB, rvres.MIN_RUNTIME_MIN)
    with pytest.raises(ValueError, match="finite and >= 0"):
        rvres.request(float("nan"), 1.0)
    with pytest.raises(ValueError, match="finite and >= 0"):
        rvres.request(1.0, -1.0)


HEAVY = ("layer_eigen", "scale_layer", "couple_ground", "fix_ground", "scale_ground", "damp_ground",
         "boundary_damp_ground", "ground_statics", "track_modes", "damp_track", "rail_flexibility", "rail_statics",
         "couple_track", "irf", "response")


def test_every_heavy_rule_declares_its_resources():
    text = "\n".join(p.read_text() for p in (REPO / "workflow" / "rules").glob("*.smk"))
    for rule in HEAVY:
        body = re.search(rf"^rule {rule}:\n(.*?)(?=^rule |\Z)", text, re.M | re.S).group(1)
        assert f'**stage_resources("{rule}")' in body, rule
        if rule in rvres.MULTI_THREADED:
            assert f'threads: stage_threads("{rule}")' in body, rule
    assert "stage_mem_mb" not in text


def _dry_run(wd: Path, *args) -> str:
    cmd = [sys.executable, "-m", "snakemake", "-n", "--forceall", "--configfile", "config/config.yaml", "tiny.yaml",
           *args, "--", "study_reference"]
    res = subprocess.run(cmd, cwd=wd, capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return res.stdout + res.stderr


def _job_resources(text: str) -> list:
    """(rule, resources line) of every job a dry run plans."""
    jobs = []
    for block in re.split(r"\n(?=(?:local)?rule \w+:)", text):
        m = re.match(r"(?:local)?rule (\w+):", block)
        if m:
            res = re.search(r"^\s+resources: (.*)$", block, re.M)
            jobs.append((m.group(1), res.group(1) if res else ""))
    return jobs


@pytest.mark.skipif(shutil.which("snakemake") is None, reason="snakemake not installed")
def test_dry_runs_plan_every_heavy_job_with_its_request(tmp_path):
    """The plain dry run and the SLURM profile's (the plugin installed, no cluster) show
    mem_mb and runtime for every heavy job of the tiny reference case."""
    copy_workflow(tmp_path)
    runs = [_dry_run(tmp_path)]
    if importlib.util.find_spec("snakemake_executor_plugin_slurm") is not None:
        runs.append(_dry_run(tmp_path, "--profile", "workflow/profiles/slurm"))
    for text in runs:
        jobs = [(rule, res) for rule, res in _job_resources(text) if rule in HEAVY]
        assert {rule for rule, _ in jobs} >= {"layer_eigen", "fix_ground", "damp_ground",
                                             "boundary_damp_ground", "track_modes", "couple_track", "irf", "response"}
        for rule, res in jobs:
            assert re.search(r"\bmem_mb=\d+", res) and re.search(r"\bruntime=\d+", res), (rule, res)


DEFAULT_L3 = "L25x20.15x3_h1x1x0.375_E150000000_nu0.3_rho2000_f67.09_c0_sbp4_held"
DEFAULT_L4 = "L25x20.15x4_h1x1x0.5_E1000000000_nu0.3_rho2000_f73.8_c0_sbp4_held"


def _default_ground():
    """The held reference family's softest ground (E x 0.8) on the default preset."""
    mesh = dict(size_x_m=25.0, size_y_m=20.15, spacing_m=1.0, nz_cells_per_layer=8, fd_scheme="sbp4",
                f_fix_hz=36.0, f_couple_hz=54.0,
                materials=[(3.0, 1.2e8, 0.3, 2000.0), (3.0, 2.4e8, 0.3, 2000.0), (4.0, 8.0e8, 0.3, 2000.0)])
    return [_spec(DEFAULT_L3), _spec(DEFAULT_L3), _spec(DEFAULT_L4)], mesh, True
SOFT_EMBANKMENT_DOFS = rvres.track_dofs(20.15, 0.2, 3.0 * (7.0 + 17.4) / 4, 0.5)
# Peaks (GB) measured on the default preset: the tracks in benchmarks/README.md (the
# embankment track, 2026-12-22: time -v 2.32 GB, sampled 2.13), the rest with
# `python benchmarks/job_peaks.py -- snakemake -c2 study_youngs_modulus` (2026-12-22).
DEFAULT_MEASURED = [
    ("track_modes, reference track", lambda: rvres.track_modes(47492), 1.10),
    ("track_modes, soft embankment", lambda: rvres.track_modes(SOFT_EMBANKMENT_DOFS, embankment=True), 2.32),
    ("rail_flexibility, reference track", lambda: rvres.rail_flexibility(47492), 1.80),
    ("rail_flexibility, soft embankment", lambda: rvres.rail_flexibility(SOFT_EMBANKMENT_DOFS, embankment=True), 1.86),
    ("layer_eigen, 3 m held SBP layer", lambda: rvres.layer_eigen(_spec(DEFAULT_L3)), 0.81),
    ("couple_ground, held reference family", lambda: rvres.couple_or_fix_ground(*_default_ground(), "couple_ground"),
     1.45),
]


@pytest.mark.parametrize("name, make, peak_gb", DEFAULT_MEASURED, ids=[m[0] for m in DEFAULT_MEASURED])
def test_default_requests_bound_the_measured_peaks(name, make, peak_gb):
    req = make()
    assert peak_gb <= req.mem_mb / 1000 <= 2.0 * peak_gb, (name, req)
