# railvib: railway ground-vibration prediction workflow.
# Every rule is one step of the thesis' calculation chain (Sec. 5.4-5.6); every stage
# writes one HDF5 file under results/. See README.md for the targets.

import sys as _sys
from pathlib import Path as _Path

_sys.path.insert(0, workflow.basedir)
from railvib.config import check_config_files  # noqa: E402  (standard library and yaml only)

if _Path("config/config.yaml").exists():  # before Snakemake reads it: a YAML error gets its line
    check_config_files(["config/config.yaml"])


configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/resources.smk"
include: "workflow/rules/verify.smk"
include: "workflow/rules/layers.smk"
include: "workflow/rules/ground.smk"
include: "workflow/rules/track.smk"
include: "workflow/rules/response.smk"
include: "workflow/rules/studies.smk"
include: "workflow/rules/surface.smk"
include: "workflow/rules/figures.smk"


rule all:
    """Target: every study the chain can build (railvib.studies.STUDIES; a refused study,
    such as the trench while its ground is not built, is left out)."""
    input:
        [f for s in ready_studies() for f in study_targets(s)],
    default_target: True
