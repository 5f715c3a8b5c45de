# Configuration validation and input functions. Imports only light modules
# (railvib.config, railvib.naming: standard library, yaml, jsonschema), so that
# `snakemake -n` stays instant.
import hashlib
import sys
from pathlib import Path

REPO = Path(workflow.basedir)
sys.path.insert(0, str(REPO))

from railvib import config as rvconfig  # noqa: E402
from railvib import naming  # noqa: E402

# JSON Schema (workflow/schemas/config.schema.yaml) plus the cross-field checks it
# cannot express; the error names the key path, the value and what is allowed.
rvconfig.validate_config(config, REPO / "workflow/schemas/config.schema.yaml")


wildcard_constraints:
    layer=naming.LAYER_ID_RE,


def code_hash(*modules):
    """Content hash of railvib modules a stage depends on.

    Snakemake's code trigger sees only the rule's script, not the library it imports
    (SNAKEMAKE.md); this hash, passed as a param, reruns a stage whose library code
    changed.
    """
    digest = hashlib.sha256()
    for mod in modules:
        path = REPO / "railvib" / f"{mod}.py"
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


LAYER_CODE = code_hash("stencils", "fdgrid", "eigen", "soil", "modalset", "h5io")


def solver_options():
    """Eigen-solver options from config.solver (they do not enter file names)."""
    opts = dict(config.get("solver") or {})
    return {k: opts[k] for k in ("method", "dense_limit", "slice_modes") if k in opts}


def solver_threads():
    return int((config.get("solver") or {}).get("threads", workflow.cores))


# ------------------------------------------------------------------ mesh study (Sec. 4.6)
def mesh_study_layers():
    """Layer ids of the mesh study, one per in-plane spacing (config.mesh_study)."""
    ms = config["mesh_study"]
    lx, ly, lz = ms["size_m"]
    hz = lz / ms["nz_cells"]
    out = {}
    for h in ms["spacings_m"]:
        spec = naming.LayerSpec((lx, ly, lz), (h, h, hz), ms["youngs_modulus_pa"], ms["poisson_ratio"],
                                ms["density_kg_m3"], ms["f_max_hz"])
        out[naming.fmt(h)] = naming.layer_id(spec)
    return out


def layer_file(layer):
    return f"results/layers/{layer}.h5"


FIGURES = {
    "mesh_size": ["fig4-5_mesh_size_frequencies", "fig4-6_mesh_size_convergence"],
}


def study_targets(study):
    """Files a study target produces: its figures (PNG and PDF) and its table."""
    figs = [f"results/figures/{name}.{ext}" for name in FIGURES[study] for ext in ("png", "pdf")]
    return figs + [f"results/studies/{study}/table.csv"]
