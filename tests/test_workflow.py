"""The Snakemake workflow: dry runs, caching and what a change reruns (docs/snakemake.md).

Runs the ground chain of a tiny ground (tests/data/tiny.yaml) in a copy of the
workflow, then checks with dry runs that
* nothing reruns when nothing changed,
* a new Rayleigh beta reruns only damp_ground and later steps,
* the Young's modulus study reuses the layer eigen-analyses (scaling, Sec. 3.11),
* a library change reruns the stages that import it (a docstring or comment edit
  reruns nothing), a leaf module (_checks) included,
* a bad config is refused before any job, naming the key,
* each case of the ground damping study (Sec. 7.4.4) gets a ground file with its own
  beta, and the planned DAG has one damp_ground/boundary_damp_ground job per beta
  (dry runs of the default config only, no stage runs).
"""
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from workflow_copy import copy_workflow, run_snakemake

REPO = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.skipif(shutil.which("snakemake") is None, reason="snakemake not installed")


def _jobs(text: str) -> dict:
    """Job counts from the 'Job stats' table of a dry run."""
    out = {}
    block = text.split("Job stats:")[-1] if "Job stats:" in text else ""
    for line in block.splitlines():
        m = re.match(r"^(\w+)\s+(\d+)$", line.strip())
        if m and m.group(1) != "total":
            out[m.group(1)] = int(m.group(2))
    return out


def _run(workdir: Path, *args, check=True):
    return run_snakemake(workdir, *args, check=check, timeout=1200)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    wd = tmp_path_factory.mktemp("wf")
    copy_workflow(wd)
    _run(wd, "-c2", "--", "ground_reference")
    return wd


def test_chain_ran_and_rerun_does_nothing(workdir):
    files = sorted(p.name for p in (workdir / "results" / "ground").glob("*/*.h5"))
    assert {"layer1.h5", "layer2.h5", "layer3.h5", "coupled.h5", "fixed.h5"} <= set(files)
    assert any(f.startswith("absorbing_beta") for f in files)
    for log in ("layer_eigen", "couple_ground", "fix_ground"):
        assert any((workdir / "logs" / log).iterdir())
    res = _run(workdir, "-n", "--", "ground_reference")
    assert "Nothing to be done" in res.stdout + res.stderr


def test_new_beta_reruns_only_damping(workdir):
    cfg = yaml.safe_load((workdir / "config" / "config.yaml").read_text())
    layers = cfg["soils"]["reference"]["layers"]
    for layer in layers:
        layer["rayleigh_beta_s"] = 5.0e-4
    (workdir / "beta.yaml").write_text(yaml.safe_dump({"soils": {"reference": cfg["soils"]["reference"]}}))
    res = _run(workdir, "--configfile", "config/config.yaml", "tiny.yaml", "beta.yaml", "-n", "--", "ground_reference")
    jobs = _jobs(res.stdout)
    assert jobs == {"damp_ground": 1, "boundary_damp_ground": 1, "ground_reference": 1}, res.stdout[-2000:]


def test_youngs_modulus_study_reuses_layer_eigen(workdir):
    res = _run(workdir, "-n", "--", "ground_youngs_modulus")
    jobs = _jobs(res.stdout)
    assert "layer_eigen" not in jobs, jobs
    # one family (every layer's E x one factor): its softest ground, fixed for ground_reference
    # (the reference ground is scaled from it), serves the two stiffer cases too
    assert "scale_layer" not in jobs and "fix_ground" not in jobs and "couple_ground" not in jobs, jobs
    assert jobs.get("scale_ground") == 2, jobs


def test_library_change_reruns_its_stages(workdir):
    """A code change reruns the stages importing the module; a comment or docstring
    edit (railvib.codehash) reruns nothing."""
    lib = workdir / "railvib" / "bandsolve.py"
    original = lib.read_text()
    assert '"""The constrained band by spectrum slicing' in original
    try:
        lib.write_text(original.replace('"""The constrained band by spectrum slicing',
                                        '"""The constrained band (edited) by spectrum slicing') + "\n# touched\n")
        untouched = _run(workdir, "-n", "--", "ground_reference")
        lib.write_text(original + "\n_TOUCHED = 1\n")
        jobs = _jobs(_run(workdir, "-n", "--", "ground_reference").stdout)
    finally:
        lib.write_text(original)
    assert "Nothing to be done" in untouched.stdout + untouched.stderr, untouched.stdout[-2000:]
    assert "layer_eigen" not in jobs
    # ground_reference: the family's softest ground fixed from its 3 layers, the reference
    # scaled from it (scale_ground), and the reference's own 3 layers coupled (Fig. 5-9)
    assert jobs.get("couple_ground") == 1 and jobs.get("fix_ground") == 1 and jobs.get("scale_layer") == 6, jobs
    assert jobs.get("scale_ground") == 1, jobs


def test_leaf_module_change_reruns_the_stages_reaching_it(workdir):
    """Issue 24 item 3: the code hash is the script's import closure (railvib.codehash);
    railvib/_checks.py, which the hand-written lists missed, reruns the ground stages
    whose scripts reach it (all but layer_eigen), code and params triggers only."""
    lib = workdir / "railvib" / "_checks.py"
    original = lib.read_text()
    try:
        lib.write_text(original + "\n_TOUCHED = 1\n")
        res = _run(workdir, "-n", "--rerun-triggers", "code", "params", "--", "ground_reference")
    finally:
        lib.write_text(original)
    jobs = _jobs(res.stdout)
    assert "layer_eigen" not in jobs, jobs
    assert jobs.get("scale_layer") == 6 and jobs.get("couple_ground") == 1 and jobs.get("fix_ground") == 1, jobs
    assert jobs.get("scale_ground") == 1, jobs         # the plan of test_library_change_reruns_its_stages
    assert jobs.get("damp_ground") == 1 and jobs.get("boundary_damp_ground") == 1, jobs
    assert "params have changed" in res.stdout, res.stdout[-2000:]


def test_bad_config_refused_naming_the_key(workdir):
    (workdir / "bad.yaml").write_text(yaml.safe_dump({"mesh_study": {"poisson_ratio": 0.5}}))
    res = _run(workdir, "--configfile", "config/config.yaml", "bad.yaml", "-n", "--", "study_mesh_size", check=False)
    assert res.returncode != 0
    assert "mesh_study.poisson_ratio" in res.stdout + res.stderr


def test_study_youngs_modulus_end_to_end(workdir):
    """The users' first command on the tiny ground: four cases, one track, the table and
    the figures; softer ground gives higher levels (Sec. 7.4.1); a rerun does nothing."""
    dry = _jobs(_run(workdir, "-n", "--", "study_youngs_modulus").stdout)
    assert "layer_eigen" not in dry and dry["track_modes"] == 1 and dry["response"] == 4, dry
    _run(workdir, "-c2", "--", "study_youngs_modulus")
    table = (workdir / "results" / "studies" / "youngs_modulus" / "indicators.csv").read_text().splitlines()
    assert table[0] == ("case,distance_m,direction,ppv_m_s,kbfmax_m_s,vdb_db,"
                        "contact_loss_flag,contact_loss_fraction,peak_to_static")
    rows = [dict(zip(table[0].split(","), line.split(","))) for line in table[1:]]
    assert {r["case"] for r in rows} == {"softer", "reference", "stiffer", "stiffest"}
    assert {r["contact_loss_flag"] for r in rows} == {"0"}          # healthy passages (issue 20 item 3)
    assert len(rows) == 4 * 5 * 3
    for stem in ("fig7-27_kbfmax_distance", "fig7-28_ppv_distance"):
        for ext in ("png", "pdf"):
            assert (workdir / "results" / "figures" / f"{stem}.{ext}").stat().st_size > 1000

    def level(case, key="kbfmax_m_s"):
        return sum(float(r[key]) for r in rows if r["case"] == case and r["direction"] == "z")

    assert level("softer") > level("stiffest")
    res = _run(workdir, "-n", "--", "study_youngs_modulus")
    assert "Nothing to be done" in res.stdout + res.stderr


def _figure_targets(wd, *studies):
    sys.path.insert(0, str(REPO))
    from railvib import config as rvconfig, figlist

    cfg = rvconfig.deep_merge(rvconfig.load_config(wd / "config" / "config.yaml"),
                              yaml.safe_load((wd / "tiny.yaml").read_text()))
    return [f for s in studies for fig in figlist.study_figures(cfg, s) for f in figlist.figure_files(fig)]


def test_figures_and_report(workdir):
    """Issue 21 items 2 and 6 on the tiny ground: the unevenness study's figures (Figs.
    7-13, 7-16 and the three-direction figures at its detail receiver) as PNG, PDF and
    CSV; then `snakemake --report` holds every figure of the targets run (these and the
    Young's modulus study's distance figures), each with its caption, the preset and
    band, and the stages' run times."""
    figs = _figure_targets(workdir, "rail_unevenness")
    assert any("fig7-13" in f for f in figs) and any("fig7-16" in f for f in figs), figs
    _run(workdir, "-c2", "--", *figs)
    for f in figs:
        assert (workdir / f).stat().st_size > (1000 if not f.endswith(".csv") else 100), f
    csv = (workdir / "results" / "figures" / "fig7-16_spectrum_11m.csv").read_text().splitlines()
    assert csv[0] == "series,direction,kind,freq_hz,value" and {r.split(",")[0] for r in csv[1:]} == \
        {"Class 1", "Class 3", "Class 6"}
    targets = figs + ["study_youngs_modulus"]
    _run(workdir, "-c2", "--", *targets)
    _run(workdir, "-c1", "--report", "report.html", "--", *targets)   # -c: solver_threads reads the cores
    html = (workdir / "report.html").read_text()
    pngs = [Path(f).name for f in figs if f.endswith(".png")] + ["fig7-27_kbfmax_distance.png",
                                                               "fig7-28_ppv_distance.png"]
    missing = [p for p in pngs if p not in html]
    assert not missing, f"figures not in the report: {missing}"
    assert "reproduces thesis Figure 7-16" in html and "reproduces thesis Figure 7-13" in html
    assert "studies.rail_unevenness" in html and "preset" in html and "30 Hz" in html   # tiny band
    spec = json.loads(re.search(r"var runtimes_spec = (\{.*?\});\s*$", html, re.M).group(1))
    runtimes = {v["rule"]: v["runtime"] for v in spec["data"]["values"]}     # the stages' run times, s
    assert {"layer_eigen", "fix_ground", "track_modes", "response", "plot_figure"} <= set(runtimes), runtimes
    assert all(t >= 0 for t in runtimes.values()) and runtimes["layer_eigen"] > 0, runtimes


# ------------------------------------------------------------------ plans of the default config (dry runs only)
@pytest.fixture(scope="module")
def plan_dir(tmp_path_factory):
    """A copy of the workflow on the default config in which nothing has run."""
    wd = tmp_path_factory.mktemp("plan")
    copy_workflow(wd, tiny=False)
    return wd


def _damping_betas():
    sys.path.insert(0, str(REPO))
    from railvib import config as rvconfig, naming

    cfg = rvconfig.load_config(REPO / "config" / "config.yaml")
    out = {}
    for case in cfg["studies"]["damping_ratio"]["cases"]:
        layers = rvconfig.case_config(cfg, "damping_ratio", case)["case"]["soil"]["layers"]
        out[case] = naming.fmt(layers[0]["rayleigh_beta_s"])
    return out


def test_damping_cases_get_their_own_ground_file(plan_dir):
    """Issue 20 item 1: soil_set {rayleigh_beta_s} reached no stage (the ground registry
    kept the first case's beta for all cases sharing the layers)."""
    probe = plan_dir / "probe.smk"
    probe.write_text(
        'configfile: "config/config.yaml"\n'
        'include: "workflow/rules/common.smk"\n'
        "import json\n"
        'print("GROUND_FILES=" + json.dumps({c: ground_file("damping_ratio", c) '
        'for c in study_cases_of("damping_ratio")}))\n'
        'print("RUNS=" + json.dumps({c: run_indicator_file("damping_ratio", c) '
        'for c in study_cases_of("damping_ratio")}))\n'
    )
    res = subprocess.run([sys.executable, "-m", "snakemake", "-s", "probe.smk", "-n", "--quiet", "all"],
                         cwd=plan_dir, capture_output=True, text=True, timeout=300)
    text = res.stdout + res.stderr
    files = yaml.safe_load(re.search(r"^GROUND_FILES=(.*)$", text, re.M).group(1))
    runs = yaml.safe_load(re.search(r"^RUNS=(.*)$", text, re.M).group(1))
    betas = _damping_betas()
    assert sorted(betas.values()) == ["0.0002", "0.0003", "0.0004", "0.0005"], betas
    for case, beta in betas.items():
        assert files[case].endswith(f"/absorbing_beta{beta}.h5"), (case, files[case])
    # one undamped chain shared by the four cases, four runs
    assert len({Path(f).parent for f in files.values()}) == 1, files
    assert len(set(runs.values())) == 4, runs


def test_thesis_overlay_is_deep_merged_over_the_default(plan_dir):
    """Issue 24 item 7: config/thesis.yaml holds only the resolution keys it changes;
    Snakemake merges it over the Snakefile's config/config.yaml key by key, so the
    workflow sees the default's tables with the thesis' resolution."""
    sys.path.insert(0, str(REPO))
    from railvib import config as rvconfig

    probe = plan_dir / "probe_config.smk"
    probe.write_text('configfile: "config/config.yaml"\n'
                     "import json\n"
                     'print("CONFIG=" + json.dumps(config, sort_keys=True))\n')
    res = subprocess.run([sys.executable, "-m", "snakemake", "-s", probe.name, "--configfile", "config/thesis.yaml",
                          "-n", "--quiet"], cwd=plan_dir, capture_output=True, text=True, timeout=300)
    seen = yaml.safe_load(re.search(r"^CONFIG=(.*)$", res.stdout + res.stderr, re.M).group(1))
    base = rvconfig.load_config(REPO / "config" / "config.yaml")
    overlay = rvconfig.load_config(REPO / "config" / "thesis.yaml", validate=False)
    assert seen == rvconfig.deep_merge(base, overlay)
    assert seen["ground_mesh"]["spacing_m"] == 0.65
    assert seen["ground_mesh"]["size_x_m"] == base["ground_mesh"]["size_x_m"]
    assert seen["soils"] == base["soils"] and "soils" not in overlay


def test_damping_study_plans_one_damping_job_per_beta(plan_dir):
    res = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-F", "--quiet", "rules", "--",
                          "results/studies/damping_ratio/indicators.csv"],
                         cwd=plan_dir, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    jobs = _jobs(res.stdout)
    assert jobs.get("fix_ground") == 1 and jobs.get("track_modes") == 1, jobs
    for rule in ("damp_ground", "boundary_damp_ground", "couple_track", "response", "indicators"):
        assert jobs.get(rule) == 4, (rule, jobs)
