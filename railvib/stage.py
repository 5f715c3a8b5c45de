"""Plumbing shared by the workflow's scripts: logging to the rule's log and provenance.

Takes plain values (paths, dicts); it never imports snakemake.
"""

from __future__ import annotations

import logging
import sys
import threading
import time

from railvib import __version__
from railvib.h5io import config_hash


def setup_logging(log_path: str | None) -> logging.Logger:
    """Send a stage's whole story to the rule's log file, one line a record, flushed as
    written: railvib's log records (progress of eigen-solver slices, time steps), every
    warning (``TruncationWarning``, ``SpectrumWarning``, numpy's and scipy's
    ``RuntimeWarning``s; :func:`logging.captureWarnings`) and the traceback of an
    uncaught exception in the script or in any of its threads (still printed to stderr
    too, so Snakemake's console shows it). Without a path the records go to stderr.

    Calling it again replaces the handlers it installed before (one log per process).
    """
    handler = logging.FileHandler(log_path, mode="w") if log_path else logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(asctime)s %(name)s: %(message)s"))
    logger = logging.getLogger("railvib")
    logger.setLevel(logging.INFO)
    for h in list(logger.handlers):
        logger.removeHandler(h)
    logger.addHandler(handler)
    # warnings.warn -> logging record of "py.warnings" (file:line: Category: message)
    logging.captureWarnings(True)
    wlog = logging.getLogger("py.warnings")
    for h in [h for h in wlog.handlers if getattr(h, "_railvib_stage", False)]:
        wlog.removeHandler(h)
        h.close()
    handler._railvib_stage = True
    wlog.addHandler(handler)
    wlog.propagate = False
    sys.excepthook = _log_uncaught
    threading.excepthook = _log_uncaught_in_thread
    return logger


def _log_uncaught(exc_type, exc, tb):
    """sys.excepthook of a stage: the traceback into the log, then the default hook."""
    if not issubclass(exc_type, KeyboardInterrupt):
        logging.getLogger("railvib").critical("uncaught %s: the stage failed", exc_type.__name__,
                                              exc_info=(exc_type, exc, tb))
    sys.__excepthook__(exc_type, exc, tb)


def _log_uncaught_in_thread(args):
    """threading.excepthook of a stage: the thread's traceback into the log, then the default."""
    if args.exc_type is not SystemExit:
        name = args.thread.name if args.thread is not None else "?"
        logging.getLogger("railvib").critical("uncaught %s in thread %s", args.exc_type.__name__, name,
                                              exc_info=(args.exc_type, args.exc_value, args.exc_traceback))
    threading.__excepthook__(args)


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
