"""Benchmark: the reference ground chain at thesis resolution, stage by stage.

Runs the workflow's own rules (``config/thesis.yaml``, the reference ground of
Table 7-3) one stage at a time, in the chain's order: the two layer eigen-analyses
(3 m and 4 m bases, enriched), the three scalings, fixing, damping, the absorbing
boundary, and the coupled free ground. For each stage it records the wall time and
the peak memory of the Snakemake process tree, sampled every second: the summed
resident sets (``peak_rss_gb``, which counts pages that forked workers share once per
process) and the summed proportional sets (``peak_pss_gb``, each shared page counted
once); next to the thesis' Table 5-1 (layer 3 eigen 1.9 h, ground coupling 2.8 h, fixing 1.1 h).
``--until`` stops after a stage; stages already done are skipped by Snakemake (and
recorded as such). Target (issue 3): the whole reference ground in at most 1.5 h and
20 GB on 2 cores.

Run by hand, on an idle machine (not part of the tests)::

    python benchmarks/ground_thesis.py [--from layers|scale|...] [--until layers|scale|fix|damp|absorbing|couple]

Appends one JSON line per stage to benchmarks/results.jsonl.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import threading
import time
from pathlib import Path

from _record import append_record

REPO = Path(__file__).resolve().parents[1]
STAGES = ("layers", "scale", "fix", "damp", "absorbing", "couple")
RULES = {"layers": "layer_eigen", "scale": "scale_layer", "fix": "fix_ground", "damp": "damp_ground",
         "absorbing": "boundary_damp_ground", "couple": "couple_ground"}
#: Cores per stage where fewer than --cores: a thesis scaling holds a base layer
#: (about 8 GB of shapes) and its scaled copy, so two at once would not fit in 24 GB.
STAGE_CORES = {"scale": 1}


def _tree_pids(pid: int) -> list[int]:
    pids, todo = [], [pid]
    while todo:
        p = todo.pop()
        pids.append(p)
        try:
            for task in os.listdir(f"/proc/{p}/task"):
                with open(f"/proc/{p}/task/{task}/children") as fh:
                    todo += [int(c) for c in fh.read().split()]
        except (FileNotFoundError, ProcessLookupError):
            continue
    return pids


def _status_kb(path: str, key: str) -> int:
    try:
        with open(path) as fh:
            return next((int(line.split()[1]) for line in fh if line.startswith(key)), 0)
    except (FileNotFoundError, ProcessLookupError):
        return 0


def _tree_memory_bytes(pid: int) -> tuple[int, int]:
    """(summed RSS, summed PSS) of ``pid``'s process tree in bytes. The RSS sum counts
    the pages that forked workers share with their parent once per process (an upper
    bound); PSS divides each shared page among its sharers, so its sum is the tree's
    share of physical memory."""
    pids = _tree_pids(pid)
    rss = sum(_status_kb(f"/proc/{p}/status", "VmRSS:") for p in pids)
    pss = sum(_status_kb(f"/proc/{p}/smaps_rollup", "Pss:") for p in pids)
    return rss * 1024, pss * 1024


def _run_sampled(cmd: list[str]) -> tuple[int, float, float, float]:
    """Run ``cmd``; return (exit code, wall s, peak summed RSS and peak summed PSS of its
    process tree in GB), sampled every second."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=REPO)
    peak = [0, 0]

    def sample():
        while proc.poll() is None:
            rss, pss = _tree_memory_bytes(proc.pid)
            peak[0], peak[1] = max(peak[0], rss), max(peak[1], pss)
            time.sleep(1.0)

    th = threading.Thread(target=sample, daemon=True)
    th.start()
    code = proc.wait()
    th.join()
    return code, time.perf_counter() - t0, peak[0] / 1e9, peak[1] / 1e9


def _targets(rule: str) -> list[str]:
    """Outputs of ``rule``'s jobs in the DAG of ground_reference (a dry run, --summary)."""
    out = subprocess.run(["snakemake", "ground_reference", "--summary", "--cores", "2",
                          "--configfile", "config/thesis.yaml"],
                         cwd=REPO, capture_output=True, text=True, check=True).stdout
    rows = [line.split("\t") for line in out.splitlines()[1:] if line.strip()]
    return sorted(r[0] for r in rows if len(r) > 2 and r[2] == rule)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--from", dest="first", choices=STAGES, default=STAGES[0], help="first stage to run")
    ap.add_argument("--until", choices=STAGES, default=STAGES[-1], help="last stage to run")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--rerun-triggers", default=None,
                    help="passed to Snakemake, e.g. 'mtime': keep stage files made before a library change "
                         "that does not affect them (the code hashes would rerun them)")
    args = ap.parse_args()
    for stage in STAGES[STAGES.index(args.first):STAGES.index(args.until) + 1]:
        targets = _targets(RULES[stage])
        cores = min(args.cores, STAGE_CORES.get(stage, args.cores))
        cmd = ["snakemake", f"-c{cores}", *targets, "--configfile", "config/thesis.yaml"]
        if args.rerun_triggers:
            cmd += ["--rerun-triggers", args.rerun_triggers]
        print(f"== {stage}: {' '.join(cmd)}", flush=True)
        code, wall, peak_rss, peak_pss = _run_sampled(cmd)
        append_record(dict(benchmark="ground_thesis", stage=stage, rule=RULES[stage], targets=targets,
                           exit_code=code, wall_s=round(wall, 1), peak_rss_gb=round(peak_rss, 2),
                           peak_pss_gb=round(peak_pss, 2),
                           machine="2 cores, 24 GiB", date=time.strftime("%Y-%m-%d")), indent=None)
        if code:
            raise SystemExit(f"stage {stage} failed (exit {code}); see logs/{RULES[stage]}/")


if __name__ == "__main__":
    main()
