"""Shared tail of the benchmark scripts: print a run's record and append it to results.jsonl."""

from __future__ import annotations

import json
import resource
from pathlib import Path

RESULTS = Path(__file__).with_name("results.jsonl")


def self_peak_rss_gb() -> float:
    """Peak resident set of this process (``ru_maxrss``), in GB."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 ** 2


def append_record(record: dict, indent: int | None = 1) -> None:
    """Print ``record`` as JSON and append it as one line to ``benchmarks/results.jsonl``."""
    print(json.dumps(record, indent=indent))
    with open(RESULTS, "a") as fh:
        fh.write(json.dumps(record) + "\n")
