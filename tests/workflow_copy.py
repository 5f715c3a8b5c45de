"""A copy of the workflow in a temporary directory, for the tests that run Snakemake."""

import shutil
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
WORKFLOW_FILES = ("Snakefile", "workflow", "config", "railvib")


def copy_workflow(wd: Path, *, tiny: bool = True) -> Path:
    """Copy the Snakefile, workflow/, config/ and railvib/ into ``wd`` (those not there
    yet) and, with ``tiny``, the tiny test overlay as ``wd/tiny.yaml``; returns ``wd``."""
    for name in WORKFLOW_FILES:
        src, dst = REPO / name, wd / name
        if not dst.exists():
            (shutil.copytree if src.is_dir() else shutil.copy)(src, dst)
    if tiny:
        shutil.copy(REPO / "tests" / "data" / "tiny.yaml", wd / "tiny.yaml")
    return wd
