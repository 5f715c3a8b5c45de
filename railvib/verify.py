"""What a stage checks in the files it reads: that each was written by the rule, the config
section and the code the consuming rule expects.

Every stage file records, in its provenance, the rule that wrote it (``stage``), the
hash of that rule's config section (``config_hash``) and the hash of the library code
it ran (``code_hash``); :func:`railvib.h5io.open_stage` checks its kind and its
checksums. The workflow computes, while it parses, what each input of a rule must
record (:func:`expectation`, from the producing rule's own ``section`` and ``code``
params) and passes it to the job; the job calls :func:`check_inputs` before it reads
anything, and a file that records anything else stops the job with a message naming
the file, what it records, what was expected and how to rebuild it.

The module is imported while Snakemake parses the workflow: standard library only at
import time (h5io is imported by the functions that open files).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any, Mapping

__all__ = ["StageMismatch", "section_hash", "expectation", "recorded", "check_stage_file", "check_inputs",
           "start_stage", "rebuild_hint"]


def _default(obj: Any) -> Any:
    if hasattr(obj, "tolist"):        # numpy arrays and scalars
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def section_hash(section: Any) -> str:
    """SHA-256 (hex, first 16 characters) of a config section's canonical JSON (sorted keys).

    The hash a stage file records as ``config_hash`` (railvib.h5io.config_hash)."""
    return hashlib.sha256(json.dumps(section, sort_keys=True, default=_default).encode()).hexdigest()[:16]


def expectation(stage: str, kind: str | tuple, section: Any, code: str | None) -> dict:
    """What a file written by rule ``stage`` from ``section`` with code hash ``code`` records."""
    kinds = [kind] if isinstance(kind, str) else list(kind)
    return dict(stage=stage, kind=kinds, config_hash=section_hash(section), code_hash=code)


def rebuild_hint(path, stage: str) -> str:
    """The commands that rebuild the stage file ``path`` of rule ``stage``."""
    return (f"rebuild it: `snakemake --forcerun {stage} <target>` (all {stage} jobs of the target), "
            f"or `snakemake --force {path}` (this file only; the later stages rerun after it)")


class StageMismatch(ValueError):
    """A stage file that is not the one the consuming rule expects."""


def recorded(path) -> dict:
    """The workflow record of a stage file (stage, kind, config_hash, code_hash, config_section),
    after the file's format, completion and checksums are verified (railvib.h5io.open_stage)."""
    from railvib import h5io

    with h5io.open_stage(path, None) as h5:
        prov = h5io.read_json_attr(h5, "provenance")
        kind = h5.attrs.get("kind")
    rec = prov.get("workflow", prov) if isinstance(prov, dict) else {}
    return dict(stage=rec.get("stage"), kind=str(kind), config_hash=rec.get("config_hash"),
                code_hash=rec.get("code_hash"), config_section=rec.get("config_section"))


def _short(value: Any, limit: int = 300) -> str:
    text = json.dumps(value, sort_keys=True, default=str)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def check_stage_file(path, expected: Mapping, consumer: str | None = None) -> dict:
    """Raise :class:`StageMismatch` unless the stage file ``path`` records what ``expected``
    (:func:`expectation`) says; return its record.

    Compares, in this order, the stage (the rule that wrote it), the kind, the config
    section's hash and the code hash. A damaged or foreign file raises
    railvib.h5io.StageFileError (from open_stage) with the rebuild hint added.
    """
    from railvib.h5io import StageFileError

    stage = expected["stage"]
    by = f" (read by rule {consumer})" if consumer else ""
    try:
        rec = recorded(path)
    except StageFileError as exc:
        raise StageFileError(f"{exc}{by}; {rebuild_hint(path, stage)}") from None
    problems = []
    if rec["stage"] != stage:
        problems.append(f"it was written by stage {rec['stage']!r}, expected {stage!r}")
    kinds = expected.get("kind") or []
    if kinds and rec["kind"] not in kinds:
        problems.append(f"it holds kind {rec['kind']!r}, expected {' or '.join(map(repr, kinds))}")
    if rec["config_hash"] != expected["config_hash"]:
        problems.append(f"it records config hash {rec['config_hash']} (section {_short(rec['config_section'])}), "
                        f"expected {expected['config_hash']} from the current config")
    if expected.get("code_hash") is not None and rec["code_hash"] != expected["code_hash"]:
        problems.append(f"it records code hash {rec['code_hash']}, expected {expected['code_hash']} "
                        "(the current railvib code of that stage)")
    if problems:
        raise StageMismatch(f"{path} is not the file the workflow expects{by}: " + "; ".join(problems)
                            + f"; {rebuild_hint(path, stage)}")
    return rec


def check_inputs(expected: Mapping[str, Mapping], inputs=None, consumer: str | None = None) -> None:
    """:func:`check_stage_file` for every input in ``expected`` (path -> expectation).

    ``inputs`` (the job's input files), if given, must all be in ``expected`` except
    those listed as not stage files (expectation ``None``), so that a rule cannot read
    an unchecked file.
    """
    for path in inputs or []:
        if str(path) not in expected:
            raise StageMismatch(f"{path}: the rule{f' {consumer}' if consumer else ''} has no expectation for "
                                "this input (workflow bug: add it to its params.expect)")
    for path, exp in expected.items():
        if exp is not None:
            check_stage_file(path, exp, consumer)


def start_stage(inputs, outputs, expected: Mapping[str, Mapping], consumer: str | None = None) -> None:
    """What every stage does before its work: remove the temporaries an interrupted run of
    its outputs left, and check its inputs (:func:`check_inputs`)."""
    from railvib.h5io import remove_stale_temporaries

    for out in outputs:
        remove_stale_temporaries(out)
    check_inputs(expected, inputs, consumer)


def main(argv=None) -> int:
    """``python -m railvib.verify [DIR ...]`` (default ``results``): verify every stage file
    (``*.h5``) under the directories, as a job would when it reads them (format,
    completion, checksums), without running anything. Finds a damaged file whose
    downstream results are up to date, which Snakemake does not reread. Exit status 1
    if any file fails."""
    import sys

    from railvib.h5io import StageFileError, open_stage

    dirs = list(sys.argv[1:] if argv is None else argv) or ["results"]
    bad = n = 0
    for d in dirs:
        for path in sorted(Path(d).rglob("*.h5")):
            if path.name.startswith("."):
                print(f"TEMPORARY {path} (left by an interrupted writer; removed when its stage runs)")
                continue
            n += 1
            try:
                open_stage(path, None).close()
            except StageFileError as exc:
                bad += 1
                print(f"DAMAGED {exc}")
    print(f"{n - bad} of {n} stage files verified" + (f"; {bad} damaged: rebuild them (snakemake --force <file>)"
                                                          if bad else ""))
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
