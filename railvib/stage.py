"""Plumbing shared by the workflow's scripts: logging to the rule's log and provenance.

Takes plain values (paths, dicts); it never imports snakemake.
"""

from __future__ import annotations

import logging
import sys
import time

from railvib import __version__
from railvib.h5io import config_hash


def setup_logging(log_path: str | None) -> logging.Logger:
    """Send railvib's log records (progress of eigen-solver slices, time steps) to the
    rule's log file, one line each, flushed as written."""
    logger = logging.getLogger("railvib")
    logger.setLevel(logging.INFO)
    for h in list(logger.handlers):
        logger.removeHandler(h)
    handler = logging.FileHandler(log_path, mode="w") if log_path else logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(asctime)s %(name)s: %(message)s"))
    logger.addHandler(handler)
    return logger


def provenance(stage: str, section: dict, code: str | None = None, **extra) -> dict:
    """Provenance record for a stage file: the config section, its hash, versions."""
    out = dict(stage=stage, config_section=section, config_hash=config_hash(section),
               railvib_version=__version__, code_hash=code, written_utc=time.strftime("%Y-%m-%dT%H:%M:%SZ",
                                                                                       time.gmtime()))
    out.update(extra)
    return out


def with_provenance(obj, stage: str, section: dict, code: str | None = None, **extra):
    """A copy of a modal set whose provenance gains a ``workflow`` record.

    The library's own provenance keys (operation, inputs, config hashes of the
    computation) are kept; the workflow's record (the rule's config section and its
    hash, the package version, the code hash) sits beside them under ``workflow``.
    """
    prov = dict(obj.attrs.get("provenance", {}))
    prov["workflow"] = provenance(stage, section, code, **extra)
    return obj.replace(attrs={**obj.attrs, "provenance": prov})
