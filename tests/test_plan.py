"""The stage plan (railvib.plan) and the list of studies (railvib.studies), without Snakemake.

Checks the rules the plan applies (content keys, the layer band of material scaling,
the unevenness clamp, the run-in, ground families) on small hand-made inputs, then the
plan of the default and thesis configs: which cases share which stage files, that every
base layer analysis covers the band of every layer scaled from it, and that the trench
grounds are planned (refused with the reason on the thesis preset).
"""
import copy
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

from railvib import plan as rvplan
from railvib import studies as rvstudies
from railvib.config import RUN_IN_M, deep_merge, load_config, validate_config
from railvib.plan import Plan, PlanError

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def cfg_default():
    return load_config(ROOT / "config" / "config.yaml")


@pytest.fixture(scope="module")
def plan(cfg_default):
    return Plan(cfg_default)


@pytest.fixture(scope="module")
def plan_thesis(cfg_default):
    thesis = validate_config(deep_merge(cfg_default, load_config(ROOT / "config" / "thesis.yaml", validate=False)))
    return Plan(thesis)


# ------------------------------------------------------------------ the rules
def test_stage_key_is_a_hash_of_the_content_only():
    a = rvplan.stage_key("g", {"layers": [(3.0, 1.5e8)], "mesh": [25, 20.15]})
    b = rvplan.stage_key("g", {"mesh": [25, 20.15], "layers": [[3.0, 1.5e8]]})   # key order, tuple vs list
    assert a == b and re.fullmatch(r"g[0-9a-f]{10}", a)
    assert rvplan.stage_key("t", {"x": 1}) != rvplan.stage_key("t", {"x": 1.000001})
    assert rvplan.stage_key("r", {"x": 1})[1:] == rvplan.stage_key("s", {"x": 1})[1:]   # one scheme, prefixed
    with pytest.raises(TypeError, match="not JSON serializable"):
        rvplan.stage_key("g", {"layers": {1.0, 2.0}})                                   # no stable text


def test_layer_band_covers_the_cut_after_scaling():
    # a base analysis to f_b, scaled by E x a and rho x b, reaches f_b sqrt(a / b) (Sec. 3.11)
    for a, b in [(1.0, 1.0), (0.8, 1.0), (1.5, 1.0), (1.0, 1.2), (1.0, 0.9), (1.2, 1.1)]:
        f_b = rvplan.layer_band_hz(45.0, a, b)
        assert f_b * math.sqrt(a / b) == pytest.approx(45.0, rel=1e-15)
    assert rvplan.layer_band_hz(45.0, 0.8, 1.0) > 45.0            # a softer layer needs a wider base band
    assert rvplan.layer_band_hz(45.0, 1.0, 1.2) == pytest.approx(45.0 * math.sqrt(1.2))


def test_unevenness_clamped_to_the_coupled_band():
    unev = {"wavelength_min_m": 0.15, "wavelength_max_m": 30.0, "seed": 3}
    out = rvplan.clamped_unevenness(unev, 100 / 3.6, 35.6)
    assert out["wavelength_min_m"] == pytest.approx(100 / 3.6 / 35.6) and round(out["wavelength_min_m"], 2) == 0.78
    assert unev["wavelength_min_m"] == 0.15 and out["seed"] == 3                        # a copy
    assert rvplan.clamped_unevenness({"wavelength_min_m": 2.0}, 100 / 3.6, 35.6)["wavelength_min_m"] == 2.0


def test_train_run_holds_what_the_passage_depends_on(cfg_default, plan):
    case = plan.cases[("vehicle_speed", "speed_250_km_h")]
    run = rvplan.train_run(cfg_default, "s0123456789", case)
    assert run["run_in_m"] == RUN_IN_M == 10.0
    assert run["speed_m_s"] == pytest.approx(250 / 3.6) and run["train"] == "thalys"
    band = cfg_default["ground_mesh"]["f_max_hz"]["track_ground_coupling"]
    assert run["unevenness"]["wavelength_min_m"] == pytest.approx(250 / 3.6 / band)
    assert run["time"] == cfg_default["time"] and run["contact"] == cfg_default["contact"]


def test_ground_families_scale_from_the_softest():
    layers = [(3.0, 1.5e8, 0.3, 2000.0), (7.0, 3.0e8, 0.3, 2000.0)]
    grounds = {
        "gref": {"layers": layers},
        "gsoft": {"layers": [(t, 0.8 * E, nu, rho) for t, E, nu, rho in layers]},
        "gheavy": {"layers": [(t, E, nu, 1.2 * rho) for t, E, nu, rho in layers]},
        "gnu": {"layers": [(t, E, 0.35, rho) for t, E, _, rho in layers]},               # its own family
        "gother": {"layers": [layers[0], (7.0, 6.0e8, 0.3, 2000.0)]},                    # another E profile
    }
    rvplan.add_ground_families(grounds)
    assert {k: g["base"] for k, g in grounds.items()} == {
        "gref": "gsoft", "gsoft": "gsoft", "gheavy": "gsoft", "gnu": "gnu", "gother": "gother"}
    assert grounds["gref"]["E_ratio"] == pytest.approx(1.25) and grounds["gref"]["rho_ratio"] == 1.0
    assert grounds["gheavy"]["rho_ratio"] == pytest.approx(1.2)
    assert rvplan.family_signature(grounds["gsoft"]["layers"]) == rvplan.family_signature(layers)
    assert rvplan.family_signature(grounds["gother"]["layers"]) != rvplan.family_signature(layers)


# ------------------------------------------------------------------ the plan of the default config
def test_every_key_is_the_stage_key_of_its_content(plan):
    for key, run in plan.runs.items():
        assert key == rvplan.stage_key("r", run)
    for key, system in plan.systems.items():
        assert key == rvplan.stage_key("s", system)
    for key, track in plan.tracks.items():
        assert key == rvplan.stage_key("t", track["inputs"])
    assert len(plan.run_of_case) == len(plan.cases) == sum(len(d.get("cases") or {}) for d in
                                                           plan.cfg["studies"].values())


def test_what_the_cases_share(plan):
    # train type, speed, unevenness: one system, one run per case
    for study in ("vehicle_type", "vehicle_speed", "rail_unevenness"):
        cases = plan.study_cases_of(study)
        assert len({plan.runs[plan.run_of_case[(study, c)]]["system"] for c in cases}) == 1, study
        assert len({plan.run_of_case[(study, c)] for c in cases}) == len(cases), study
    # damping: one ground key, each case its own beta in the ground file name
    damping = plan.study_cases_of("damping_ratio")
    assert len({plan.ground_of("damping_ratio", c) for c in damping}) == 1
    assert len({plan.ground_file("damping_ratio", c) for c in damping}) == 4
    # E and rho: one family, scaled from its softest member (Young's modulus x 0.8)
    softer = plan.ground_of("youngs_modulus", "softer")
    for study in ("youngs_modulus", "density"):
        for c in plan.study_cases_of(study):
            assert plan.grounds[plan.ground_of(study, c)]["base"] == softer, (study, c)
    assert softer in plan.fixed_grounds() and plan.ground_of("reference", "reference") in plan.scaled_grounds()
    assert plan.scale_ground_input(plan.ground_of("density", "rho_2400")) == f"results/ground/{softer}/fixed.h5"
    # Poisson's ratio: each case its own layer analyses
    ids = {c: {plan.base_layer_id(plan.ground_of("poisson_ratio", c), i) for i in range(3)}
           for c in plan.study_cases_of("poisson_ratio")}
    assert all(not (ids[a] & ids[b]) for a in ids for b in ids if a < b)
    # track variants: the track differs, the ground does not
    for study in ("rail_profile", "rail_pad_stiffness", "sleeper_spacing", "track_stiffness", "embankment",
                  "under_sleeper_pad", "under_ballast_mat"):
        cases = plan.study_cases_of(study)
        assert len({plan.track_of(study, c) for c in cases}) == len(cases), study
        assert {plan.ground_of(study, c) for c in cases} == {plan.ground_of("reference", "reference")}, study
    # every study's reference case is the reference's run, but the trench study's: its
    # trench-free case is on the trench grid (test_the_trench_grounds_are_planned_...)
    ref = plan.run_of_case[("reference", "reference")]
    for study, sdef in plan.cfg["studies"].items():
        if sdef.get("reference_case") and study != "trench":
            assert plan.run_of_case[(study, sdef["reference_case"])] == ref, study


@pytest.mark.parametrize("which", ["default", "thesis"])
def test_every_base_layer_covers_the_layers_scaled_from_it(plan, plan_thesis, which):
    p = plan if which == "default" else plan_thesis
    f = p.cfg["ground_mesh"]["f_max_hz"]
    checked = 0
    for key, entry in p.grounds.items():
        if p.trench_problem(key):
            continue                # the thesis preset cannot build the trench grounds
        for i, blk in enumerate(entry["sets"]):      # the layers, or a trench ground's blocks
            base = p.base_layer_spec(key, i)
            s = p.scale_layer_params(key, i)
            reach = base.f_max_hz * math.sqrt(s["E_ratio"] / s["rho_ratio"])
            assert reach >= (f["layer_1"] if blk["i"] == 0 else f["other_layers"]) - 1e-9, (key, i)
            assert s["depth_m"] == pytest.approx(sum(t for t, *_ in entry["layers"][:blk["i"]]))
            assert base.size_m[0] == blk["width"] and s.get("x0_m", 0.0) == blk["x0"]
            checked += 1
    assert checked >= 3 * (len(p.grounds) - sum(bool(p.trench_problem(k)) for k in p.grounds))


def test_the_trench_grounds_are_planned_and_refused_where_they_cannot_be_built(plan, plan_thesis):
    """Sec. 8.3 on the default config: each trench case has a ground of its own whose
    layer 1 is two blocks (10 + 14 m and 9.5 + 13.5 m, the outer ones not held on x = 0),
    every case of the trench study on the 0.5 m lateral grid (the trench-free one too,
    so its ground is not the reference study's); the thesis preset (W-AFDA lattice
    layers) refuses them with the reason."""
    g = {c: plan.ground_of("trench", c) for c in ("none", "width_1_0_m", "width_2_0_m")}
    assert len(set(g.values())) == 3 and g["none"] != plan.ground_of("reference", "reference")
    for case, widths in (("width_1_0_m", [10.0, 14.0]), ("width_2_0_m", [9.5, 13.5])):
        sets = plan.grounds[g[case]]["sets"]
        assert [b["width"] for b in sets[:2]] == widths and [b["held_x0"] for b in sets[:2]] == [True, False]
        assert [b["name"] for b in sets[2:]] == ["layer_2", "layer_3"]
        assert plan.base_layer_id(g[case], 1).endswith("_heldy")
        assert plan.ground_interfaces(g[case])[0] == ["layer_1_inner", "face_z1", "layer_2", "face_z0"]
        assert plan.ground_materials(g[case])[0]["name"] == "layer_1_outer"     # its far side is damped
        assert plan.run_indicator_file("trench", case).endswith("_indicators.csv")
    assert all(plan.grounds[k]["spacing_x"] == 0.5 for k in g.values())
    assert plan.ground_spacing(g["none"]) == [0.5, 1.0] and plan.ground_interfaces(g["none"]) is None
    assert plan.study_refusal("trench") is None and plan.study_refusal("youngs_modulus") is None
    with pytest.raises(PlanError, match=r"studies\.trench\.cases\.width_1_0_m \(Sec\. 8\.3\) needs "
                                        r"ground_mesh\.fd_scheme = sbp4"):
        plan_thesis.run_indicator_file("trench", "width_1_0_m")
    assert "sbp4" in plan_thesis.study_refusal("trench")


def test_each_layer_id_has_its_spec_and_no_other(plan, plan_thesis):
    """Rule layer_eigen takes a layer's numbers from the plan (the id is never parsed
    back): every id the plan asks for has the spec it was made from."""
    import railvib.naming as naming

    for p in (plan, plan_thesis):
        specs = p.layer_specs()
        asked = {p.base_layer_id(k, i) for k, e in p.grounds.items() if p.trench_problem(k) is None
                 for i in range(len(e["sets"]))}
        asked |= set(rvplan.mesh_study_layers(p.cfg).values())
        assert set(specs) == asked
        for layer_id, spec in specs.items():
            assert naming.layer_id(spec) == layer_id and p.layer_spec(layer_id) == spec
    with pytest.raises(ValueError, match=r"layer 'L1x1x1_h1x1x1_E1_nu0.3_rho1_f1' is not a layer analysis"):
        plan.layer_spec("L1x1x1_h1x1x1_E1_nu0.3_rho1_f1")


def test_unknown_names_are_refused_with_the_known_ones(plan):
    with pytest.raises(PlanError, match=r"unknown study 'nope' \(no cases in the config\); the studies with "
                                        r"cases: \[.*'reference'"):
        plan.study_cases_of("nope")
    with pytest.raises(PlanError, match=r"unknown ground 'g0000000000'; the config defines \['g"):
        plan.ground_entry("g0000000000")
    with pytest.raises(PlanError, match=r"unknown train run 'r0'"):
        plan.run_entry("r0")
    with pytest.raises(ValueError, match=r"unknown study 'nope'; known: reference, validation_leuze_2012"):
        rvstudies.study("nope")


def test_a_case_with_two_betas_is_refused(cfg_default):
    cfg = copy.deepcopy(cfg_default)
    cfg["soils"]["reference"]["layers"][0]["rayleigh_beta_s"] = 1.0e-4
    with pytest.raises(PlanError, match=r"layers with different rayleigh_beta_s \[0\.0001, 0\.0004\] need "
                                        r"non-proportional damping"):
        Plan(cfg)


def test_study_files(plan):
    assert plan.study_files("youngs_modulus") == [
        "results/figures/fig7-27_kbfmax_distance.png", "results/figures/fig7-27_kbfmax_distance.pdf",
        "results/figures/fig7-28_ppv_distance.png", "results/figures/fig7-28_ppv_distance.pdf",
        "results/studies/youngs_modulus/indicators.csv"]
    assert plan.study_files("reference")[0] == "results/figures/fig7-2_kbfmax_distance.png"   # 7-2 is KB_F,max
    assert plan.study_files("mesh_size")[-1] == "results/studies/mesh_size/table.csv"
    leuze = plan.study_files("validation_leuze_2012")    # the figures of railvib.figlist (issue 21 item 2)
    assert "results/figures/fig6-2_velocity_9m.png" in leuze and "results/figures/fig6-11_rms_distance_x.csv" in leuze
    assert "results/validation/validation_leuze_2012_difference.csv" in leuze
    assert plan.figure_files("validation_leuze_2012") == [f for f in leuze if f.startswith("results/figures/")]
    assert len(plan.figure_files("validation_leuze_2012")) == 3 * 16
    assert list(rvplan.mesh_study_layers(plan.cfg)) == ["1", "1.25", "1.6", "2"]


# ------------------------------------------------------------------ the studies: one list
ISSUE_21_TARGETS = [
    "study_reference", "study_vehicle_type", "study_vehicle_speed", "study_rail_unevenness", "study_rail_profile",
    "study_rail_pad_stiffness", "study_sleeper_spacing", "study_track_stiffness", "study_embankment",
    "study_youngs_modulus", "study_poisson_ratio", "study_density", "study_damping_ratio",
    "study_under_sleeper_pad", "study_under_ballast_mat", "study_trench", "validation_leuze",
    "validation_mevergnies", "study_mesh_size"]


def test_one_target_per_study(cfg_default):
    assert sorted(s.target for s in rvstudies.STUDIES) == sorted(ISSUE_21_TARGETS)
    assert tuple(cfg_default["studies"]) == rvstudies.STUDY_NAMES
    for s in rvstudies.STUDIES:
        if s.distance_figures:
            assert set(s.distance_figures) <= set(cfg_default["studies"][s.name]["figures"]), s.name


def test_readme_lists_every_target():
    text = (ROOT / "README.md").read_text()
    section = text[text.index("\n## Targets"):]
    section = section[:section.index("\n## ", 1)]
    for target in ISSUE_21_TARGETS + ["figures", "all"]:
        assert re.search(rf"snakemake (-c2|-n) {target}\b", section), target


def test_the_plan_imports_without_numpy():
    code = ("import sys, json; import railvib.plan, railvib.studies; "
            "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('numpy', 'scipy', 'h5py', 'matplotlib', 'snakemake'))))")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True,
                         env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert json.loads(res.stdout) == []
