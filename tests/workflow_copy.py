"""A copy of the workflow in a temporary directory, for the tests that run Snakemake."""

import shutil
import subprocess
import sys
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


def run_snakemake(wd: Path, *args, configs=("config/config.yaml", "tiny.yaml"), check=True, timeout=900,
                  tail=3000) -> subprocess.CompletedProcess:
    """``python -m snakemake --configfile *configs *args`` in ``wd``, output captured;
    with ``check``, a failed run raises AssertionError with the command and the last
    ``tail`` characters of its stdout and stderr."""
    cmd = [sys.executable, "-m", "snakemake", "--configfile", *configs, *args]
    res = subprocess.run(cmd, cwd=wd, capture_output=True, text=True, timeout=timeout)
    if check and res.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed:\n{res.stdout[-tail:]}\n{res.stderr[-tail:]}")
    return res
