"""The Snakemake workflow: dry runs, caching and what a change reruns (SNAKEMAKE.md).

Runs the ground chain of a tiny ground (tests/data/tiny.yaml) in a copy of the
workflow, then checks with dry runs that
* nothing reruns when nothing changed,
* a new Rayleigh beta reruns only damp_ground and later steps,
* the Young's modulus study reuses the layer eigen-analyses (scaling, Sec. 3.11),
* a library change reruns the stages that import it (a docstring or comment edit
  reruns nothing),
* a bad config is refused before any job, naming the key.
"""
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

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
    cmd = [sys.executable, "-m", "snakemake", "--configfile", "config/config.yaml", "tiny.yaml", *args]
    res = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, timeout=1200)
    if check and res.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed:\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}")
    return res


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    wd = tmp_path_factory.mktemp("wf")
    for name in ("Snakefile", "workflow", "config", "railvib"):
        src = REPO / name
        (shutil.copytree if src.is_dir() else shutil.copy)(src, wd / name)
    shutil.copy(REPO / "tests" / "data" / "tiny.yaml", wd / "tiny.yaml")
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
    assert jobs["scale_layer"] == 9 and jobs["fix_ground"] == 3 and "couple_ground" not in jobs, jobs


def test_library_change_reruns_its_stages(workdir):
    """A code change reruns the stages importing the module; a comment or docstring
    edit (railvib.naming.code_digest) reruns nothing."""
    lib = workdir / "railvib" / "modal.py"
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
    assert jobs.get("couple_ground") == 1 and jobs.get("fix_ground") == 1 and jobs.get("scale_layer") == 3, jobs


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
    assert table[0] == "case,distance_m,direction,ppv_m_s,kbfmax_m_s,vdb_db"
    rows = [dict(zip(table[0].split(","), line.split(","))) for line in table[1:]]
    assert {r["case"] for r in rows} == {"softer", "reference", "stiffer", "stiffest"}
    assert len(rows) == 4 * 5 * 3
    for stem in ("fig7-27_kbfmax_distance", "fig7-28_ppv_distance"):
        for ext in ("png", "pdf"):
            assert (workdir / "results" / "figures" / f"{stem}.{ext}").stat().st_size > 1000

    def level(case, key="kbfmax_m_s"):
        return sum(float(r[key]) for r in rows if r["case"] == case and r["direction"] == "z")

    assert level("softer") > level("stiffest")
    res = _run(workdir, "-n", "--", "study_youngs_modulus")
    assert "Nothing to be done" in res.stdout + res.stderr
