"""Reuse is the point (Sec. 5.7, issue 21 item 5): what each study reruns once the
reference case is complete.

Runs ``snakemake -c2 study_reference`` on the tiny test config (tests/data/tiny.yaml,
3 s passages), then dry-runs the target of every study (``snakemake -n study_<name>``)
and checks that it plans exactly the rules of :data:`REUSE` besides the rules that draw
its figures (the README's reuse table is this table, with the job counts these dry runs
print):

* train type, speed, unevenness: the response only (and its indicators, the study
  table and figures);
* ground damping: from ``damp_ground`` (the fixed ground is shared);
* Young's modulus and density: from the scaling of the fixed ground (``scale_ground``;
  one family, fixed once from its softest member);
* Poisson's ratio: from the layer eigen-analysis (a new nu is a new base analysis);
* track variants: the track and the coupling (the ground is shared);
* validation sites: everything (their own soils and track);
* mesh study: its own layer analyses;
* trench: the ground chain, layer 1 as two blocks, every case on the trench study's
  lateral grid (an expected failure on the tiny config, whose W-AFDA lattice layers
  cannot make the trench blocks: its target is refused).
"""
import re
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import yaml
from test_study_cases import CONFIGS, _snakemake   # tiny ground, 3 s passages
from test_workflow import _jobs
from workflow_copy import copy_workflow

REPO = Path(__file__).resolve().parents[1]
pytestmark = [pytest.mark.skipif(shutil.which("snakemake") is None, reason="snakemake not installed"),
              pytest.mark.slow]

_TAIL = {"response", "indicators", "study_indicators"}                   # every Ch. 6-8 study's last steps
_COUPLING = {"couple_track", "irf"} | _TAIL
_DAMPED = {"damp_ground", "boundary_damp_ground"} | _COUPLING
_TRACK = {"track_modes", "damp_track", "rail_flexibility"} | _COUPLING
_GROUND = {"layer_eigen", "scale_layer", "fix_ground"} | _DAMPED

#: study -> (what the README says it reruns, the rules its dry run plans; its plot rule aside)
REUSE = {
    "reference": ("nothing", set()),
    "vehicle_type": ("the response only", _TAIL),
    "vehicle_speed": ("the response only", _TAIL),
    "rail_unevenness": ("the response only", _TAIL),
    "damping_ratio": ("from damp_ground", _DAMPED),
    "youngs_modulus": ("from the scaling (scale_ground)", {"scale_ground"} | _DAMPED),
    "density": ("from the scaling (scale_ground)", {"scale_ground"} | _DAMPED),
    "poisson_ratio": ("from the layer eigen-analysis", _GROUND),
    "rail_profile": ("the track and the coupling", _TRACK),
    "rail_pad_stiffness": ("the track and the coupling", _TRACK),
    "sleeper_spacing": ("the track and the coupling", _TRACK),
    "track_stiffness": ("the track and the coupling", _TRACK),
    "embankment": ("the track and the coupling", _TRACK),
    "under_sleeper_pad": ("the track and the coupling", _TRACK),
    "under_ballast_mat": ("the track and the coupling", _TRACK),
    "validation_leuze_2012": ("everything (own soil and track)", _GROUND | _TRACK),
    "validation_mevergnies_2005": ("everything (own soil and track)", _GROUND | _TRACK),
    "mesh_size": ("its own layer analyses", {"layer_eigen"}),
    "trench": ("the ground chain, layer 1 as two blocks (every case on the trench grid)", _GROUND),
}


#: the rules in chain order, as the README's table lists them
CHAIN = ("layer_eigen", "scale_layer", "couple_ground", "fix_ground", "scale_ground", "damp_ground",
         "boundary_damp_ground", "track_modes", "damp_track", "rail_flexibility", "couple_track", "irf", "response",
         "indicators", "study_indicators")
#: the rules that draw a study's figures and tables from its results (not in the table)
FIGURE_RULES = ("plot_mesh_study", "plot_figure", "validation_difference")


@pytest.fixture(scope="module")
def plans(tmp_path_factory):
    """{study: (returncode, {rule: jobs}, output)} of each study target's dry run after
    the reference case ran."""
    sys.path.insert(0, str(REPO))
    from railvib import studies as rvstudies

    wd = tmp_path_factory.mktemp("reuse")
    copy_workflow(wd)
    (wd / "short.yaml").write_text(yaml.safe_dump({"time": {"step_s": 5.0e-4, "duration_s": 3.0}}))
    _snakemake(wd, "-c2", "--", "study_reference")

    def dry(study):
        res = subprocess.run([sys.executable, "-m", "snakemake", "--configfile", *CONFIGS, "-n", "--",
                              rvstudies.study(study).target], cwd=wd, capture_output=True, text=True, timeout=1800)
        return study, (res.returncode, _jobs(res.stdout), res.stdout + res.stderr)

    with ThreadPoolExecutor(max_workers=2) as pool:
        return dict(pool.map(dry, rvstudies.STUDY_NAMES))


def test_every_study_is_in_the_table():
    sys.path.insert(0, str(REPO))
    from railvib import studies as rvstudies

    assert set(REUSE) == set(rvstudies.STUDY_NAMES)


@pytest.mark.parametrize("study", sorted(REUSE))
def test_a_study_plans_only_what_it_changes(plans, study):
    sys.path.insert(0, str(REPO))
    from railvib import studies as rvstudies

    code, jobs, text = plans[study]
    if study == "trench" and code != 0 and "target study_trench is refused" in text:
        pytest.xfail("the tiny config cannot build the trench ground (Sec. 8.3): study_trench is refused")
    assert code == 0, text[-3000:]
    s = rvstudies.study(study)
    if study == "reference":
        assert "Nothing to be done" in text, text[-2000:]
        return
    figures = {r for r in jobs if r in FIGURE_RULES or r == f"plot_{study}"}
    assert set(jobs) - figures - {s.target} == REUSE[study][1], (study, jobs)


def test_the_readme_table_is_this_table(plans):
    """The README's reuse table names, for each study, what REUSE says and the job counts
    measured here (in chain order; the figure rules and the target aside).
    The README gives the default config's jobs, whose held layers are fixed from their
    coupled ground: with its couple_ground jobs left out they are the tiny ground's."""
    sys.path.insert(0, str(REPO))
    from railvib import studies as rvstudies

    text = (REPO / "README.md").read_text()
    rows = {}
    for line in text.splitlines():
        m = re.match(r"^\| `(\w+)` \| ([^|]+) \| ([^|]+) \|$", line)
        if m:
            rows[m.group(1)] = (m.group(2).strip(), m.group(3).strip())
    for study, (says, _) in REUSE.items():
        target = rvstudies.study(study).target
        assert target in rows, target
        assert rows[target][0] == says, (target, rows[target])
        code, jobs, _ = plans[study]
        if code == 0 and jobs:
            # the held SBP default: couple_ground, and the static correction (ground_statics,
            # rail_statics) in place of the lattice ground's rail_flexibility
            measured = ", ".join(f"{r} {jobs[r]}" for r in CHAIN if r in jobs and r != "rail_flexibility")
            readme = ", ".join(j for j in rows[target][1].split(", ")
                               if j.split(" ")[0] not in ("couple_ground", "ground_statics", "rail_statics"))
            assert readme == measured, (target, rows[target][1], measured)
