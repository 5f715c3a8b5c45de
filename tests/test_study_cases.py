"""Every Chapter 7/8 study runs (issue 20): one case of each study (the trench aside),
the one furthest from the reference, through the response on a tiny model
(tests/data/tiny.yaml, 3 s passages), and its health figures within the config's
``response_health`` limits.

The case's response file must exist (the rule's gate did not fail), be sub-stepped to
``omega h <= max_contact_omega_h`` at its largest contact force, and either keep contact
within the limits or be a confirmed contact-loss case (``contact_loss_flag``, the repeat
at twice the sub-steps within ``max_confirm_change``).

Cost: 8 tracks, 3 grounds and 14 passages on the tiny model; 19 min on a shared 2-core
machine at load 10 (job times summed: track_modes 376 s, response 255 s, fix_ground
111 s), a few minutes when idle. Marked slow.
"""
import json
import re
import shutil
import sys
from pathlib import Path

import pytest
import yaml
from workflow_copy import copy_workflow, run_snakemake

REPO = Path(__file__).resolve().parents[1]
pytestmark = [pytest.mark.skipif(shutil.which("snakemake") is None, reason="snakemake not installed"),
              pytest.mark.slow]

CASES = {
    "vehicle_type": "tram",                  # Table 7-7: the 160 kg trailer wheelset
    "vehicle_speed": "speed_250_km_h",
    "rail_unevenness": "class_1",
    "rail_profile": "uic_50",
    "rail_pad_stiffness": "softer",
    "sleeper_spacing": "spacing_0_72_m",
    "track_stiffness": "softer",
    "embankment": "soft",
    "youngs_modulus": "softer",
    "poisson_ratio": "nu_0_40",
    "density": "rho_2400",
    "damping_ratio": "beta_0_0002_s",
    "under_sleeper_pad": "soft",
    "under_ballast_mat": "soft",
}
CONFIGS = ("config/config.yaml", "tiny.yaml", "short.yaml")


def _snakemake(workdir: Path, *args, timeout=1800, check=True):
    res = run_snakemake(workdir, *args, configs=CONFIGS, check=check, timeout=timeout, tail=4000)
    return res.stdout + res.stderr


@pytest.fixture(scope="module")
def study_runs(tmp_path_factory):
    wd = tmp_path_factory.mktemp("studies")
    copy_workflow(wd)
    (wd / "short.yaml").write_text(yaml.safe_dump({"time": {"step_s": 5.0e-4, "duration_s": 3.0}}))
    all_studies = set(yaml.safe_load((REPO / "config" / "config.yaml").read_text())["studies"])
    chapter_7_8 = {s for s in all_studies if not s.startswith("validation_") and s not in ("mesh_size", "reference")}
    assert chapter_7_8 - {"trench"} == set(CASES), "a Chapter 7/8 study without a case here"
    (wd / "probe.smk").write_text(
        'include: "workflow/rules/common.smk"\n'
        "import json\n"
        f"_cases = {json.dumps(CASES)}\n"
        'print("RUNS=" + json.dumps({s: run_indicator_file(s, c).replace("_indicators.csv", ".h5") '
        "for s, c in _cases.items()}))\n"
    )
    text = _snakemake(wd, "-s", "probe.smk", "-n", "--quiet", "all", timeout=300, check=False)  # prints, no rules
    runs = json.loads(re.search(r"^RUNS=(.*)$", text, re.M).group(1))
    _snakemake(wd, "-c2", "--", *sorted(set(runs.values())))
    limits = yaml.safe_load((REPO / "config" / "config.yaml").read_text())["response_health"]
    return wd, runs, limits


def _health(path: Path) -> dict:
    sys.path.insert(0, str(REPO))
    from railvib.results import response_health

    return response_health(path)


@pytest.mark.parametrize("study", sorted(CASES))
def test_one_case_of_each_study_is_healthy(study_runs, study):
    wd, runs, lim = study_runs
    h = _health(wd / runs[study])
    assert h["substeps"] >= 1 and h["contact_omega_h_peak"] <= lim["max_contact_omega_h"], h
    assert h["newton_iterations_max"] < 60
    assert h["min_contact_force_n"] >= 0.0 and h["max_contact_force_n"] > 0.0
    if h["contact_loss_flag"]:
        assert h["health_flags"], h
        assert max(h["confirm_change_contact_loss"], h["confirm_change_ppv"]) <= lim["max_confirm_change"], h
    else:
        assert h["contact_loss_fraction"] <= lim["max_contact_loss_fraction"], h
        assert h["peak_to_static"] <= lim["max_peak_to_static"], h
    assert h["receiver_ppv_z_mean_m_s"] > 0.0
