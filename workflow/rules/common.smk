# Configuration validation, wildcard constraints and thin input functions over the stage
# plan (railvib.plan: which stage files every study case needs, and their names). Imports
# only light modules (railvib.config, railvib.naming, railvib.plan, railvib.studies:
# standard library, yaml, jsonschema), so that `snakemake -n` stays instant.
import sys
from pathlib import Path

REPO = Path(workflow.basedir)
sys.path.insert(0, str(REPO))

from railvib import codehash  # noqa: E402
from railvib import config as rvconfig  # noqa: E402
from railvib import naming  # noqa: E402
from railvib import plan as rvplan  # noqa: E402
from railvib import studies as rvstudies  # noqa: E402

# JSON Schema (workflow/schemas/config.schema.yaml) plus the cross-field checks it
# cannot express; the error names the key path, the value and what is allowed.
# Snakemake reads the --configfile files itself (two equal keys: the last wins); read them
# again with the project's loader, which names the file and line of a duplicate key.
rvconfig.check_config_files(workflow.configfiles)
rvconfig.validate_config(config, REPO.joinpath("workflow", "schemas", "config.schema.yaml"))


wildcard_constraints:
    layer=naming.LAYER_ID_RE,
    ground=r"g[0-9a-f]{10}",
    track=r"t[0-9a-f]{10}",
    system=r"s[0-9a-f]{10}",
    beta=r"[0-9]+(\.[0-9]+)?",
    i=r"[1-9][0-9]*",


# Each stage's `code` param: the hash of every railvib module its script can execute
# (railvib.codehash: an AST walk of the script's imports, no numpy), so that editing
# one of them reruns the stage and everything downstream (docs/snakemake.md), while a
# comment or docstring edit reruns nothing. Keyed by the script's stem.
STAGE_CODE = codehash.script_code_hashes(REPO.joinpath("workflow", "scripts").glob("*.py"), REPO)


def solver_options():
    """Eigen-solver options from config.solver (they do not enter file names)."""
    opts = dict(config.get("solver") or {})
    return {k: opts[k] for k in ("method", "dense_limit", "slice_modes") if k in opts}


def solver_threads():
    return int((config.get("solver") or {}).get("threads", workflow.cores))


# ------------------------------------------------------------------ the stage plan (railvib.plan)
# Every stage file of every study case, keyed by content (one scheme: railvib.plan.stage_key);
# the input functions below only look up in it.
PLAN = rvplan.Plan(config)


def mesh_study_layers():
    """Layer ids of the mesh study, one per in-plane spacing (config.mesh_study)."""
    return rvplan.mesh_study_layers(config)


def layer_spec(layer):
    """The naming.LayerSpec of a layer id the config asks for (rule layer_eigen gets its
    numbers from here; the id is never parsed back)."""
    return PLAN.layer_spec(layer)


def layer_file(layer):
    return f"results/layers/{layer}.h5"


def study_targets(study):
    """Files a study target produces: its figures (PNG and PDF) and its table."""
    return PLAN.study_files(study)


def study_target_input(study):
    """Input function of a study's target rule: its files, or the plan's refusal."""

    def files(wc):
        why = PLAN.study_refusal(study)
        if why is not None:
            raise ValueError(f"target {rvstudies.study(study).target} is refused: {why}")
        return PLAN.study_files(study)

    return files


def study_target_doc(study):
    """What a study's target rule makes, for --list-target-rules."""
    sdef = config["studies"][study]
    figs = rvstudies.figure_stems(study)
    made = f"Figs. {', '.join(f[3:].split('_')[0] for f in figs)} and the table" if figs else "the table"
    return f"Target: Sec. {sdef.get('section', '?')}, {sdef.get('description', study)}: {made}."


def ready_studies():
    """The config's studies whose every case the chain can build, in config order."""
    return [s for s in config["studies"] if PLAN.study_refusal(s) is None]


def study_grounds(study):
    return PLAN.study_grounds(study)


# ------------------------------------------------------------------ ground chain (Sec. 5.4)
def fd_scheme():
    return PLAN.fd_scheme


def ground_constraint_spacing():
    return PLAN.constraint_spacing_m


def ground_held():
    return PLAN.held


def _ground_regex(keys):
    return "|".join(keys) or "(?!)"


FIXED_GROUNDS_RE = _ground_regex(PLAN.fixed_grounds())
"""Grounds fixed from their layers (fix_ground)."""
SCALED_GROUNDS_RE = _ground_regex(PLAN.scaled_grounds())
"""Grounds scaled from their family's fixed ground (scale_ground)."""


def ground_of(study, case):
    return PLAN.ground_of(study, case)


def ground_entry(key):
    return PLAN.ground_entry(key)


def base_layer_id(key, i):
    return PLAN.base_layer_id(key, i)


def base_layer_spec(key, i):
    return PLAN.base_layer_spec(key, i)


def scale_params(wc):
    return PLAN.scale_layer_params(wc.ground, int(wc.i) - 1)


def ground_layers(wc):
    return PLAN.ground_layer_files(wc.ground)


def scale_ground_params(wc):
    return PLAN.scale_ground_params(wc.ground)


def scale_ground_input(wc):
    return PLAN.scale_ground_input(wc.ground)


def fix_ground_input(wc):
    return PLAN.fix_ground_input(wc.ground)


def ground_materials(wc):
    return PLAN.ground_materials(wc.ground)


def ground_interfaces(wc):
    """A trench ground's coupled face pairs (Sec. 8.3); None for plain layers."""
    return PLAN.ground_interfaces(wc.ground)


def ground_statics_blocks(wc):
    return PLAN.ground_statics_blocks(wc.ground)


def irf_inputs(wc):
    """The coupled modes and the rail's static correction: the full rail flexibility
    (rail_statics) where the ground is held SBP, else the track modes' residual."""
    s = system_entry(wc.system)
    out = dict(coupled=f"results/system/{wc.system}/coupled.h5")
    if s["ground_statics"] is None:
        out["rail"] = s["rail_flexibility"]
    else:
        out["statics"] = f"results/system/{wc.system}/rail_statics.h5"
    return out


def system_track(key):
    return PLAN.system_track(key)


def couple_track_inputs(wc):
    """The damped ground and track, and, for ties at every point, the tie statics."""
    s = system_entry(wc.system)
    out = dict(ground=s["ground"], track=s["track"])
    if s.get("track_ground_ties", "lattice") == "all":
        out["statics"] = f"results/system/{wc.system}/rail_statics.h5"
    return out


def rail_statics_inputs(wc):
    s = system_entry(wc.system)
    if s["ground_statics"] is None:
        raise ValueError(f"system {wc.system}: its ground is not held SBP joined at every point; no rail statics")
    return dict(ground=s["ground_statics"], track=f"results/track/{system_track(wc.system)}/modes.h5")


def ground_spacing(wc):
    """A ground's in-plane spacing (m): one float, or [hx, hy] on a trench study's grid."""
    return PLAN.ground_spacing(wc.ground)


def ground_file(study, case):
    return PLAN.ground_file(study, case)


def receiver_points():
    return rvplan.receiver_points(config)


def track_footprint_half_width():
    return rvplan.track_footprint_half_width(config)


# ------------------------------------------------------------------ track, system, run (Sec. 5.3-5.6)
def track_entry(key):
    return PLAN.track_entry(key)


def track_file(study, case):
    return PLAN.track_file(study, case)


def system_entry(key):
    return PLAN.system_entry(key)


def run_entry(key):
    return PLAN.run_entry(key)


def run_cases(wc):
    return PLAN.cases_of_run(wc.run)


def run_indicator_file(study, case):
    return PLAN.run_indicator_file(study, case)


def study_cases_of(study):
    return PLAN.study_cases_of(study)
