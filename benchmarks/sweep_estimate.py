"""Wall time of a whole sweep on N cluster nodes, from the jobs' declared run times.

    python benchmarks/sweep_estimate.py --configfile config/thesis.yaml [--target all]

Runs ``snakemake -n`` from nothing on the targets (default: every Chapter 7/8 study
table, the trench aside, refused by design; ``all``: every study of the thesis the chain
can build, with the validations and the mesh study), reads each planned job's rule and
``runtime`` (minutes, railvib.resources),
and takes the job's estimated wall time as runtime / RUNTIME_MARGIN (the request
without its margin; jobs at the 10-min floor are counted at their floor / margin, an
upper bound). Prints per rule the jobs, their summed and largest estimate, then for N
nodes (one job per node at a time):

- the work: the sum of all estimates (node-minutes);
- the chain: the largest estimate of each rule along the longest dependency chain
  (layer_eigen -> scale_layer -> fix_ground -> scale_ground -> damp_ground ->
  boundary_damp_ground -> couple_track -> irf -> response -> indicators), an upper
  bound of the critical path;
- the wall time between max(chain, work / N) (no schedule is faster) and
  chain + work / N (Graham's bound for any greedy schedule, which Snakemake's is).

Standard library only; it starts Snakemake as a subprocess in the repository root.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from railvib.resources import RUNTIME_MARGIN  # noqa: E402

STUDIES = ["reference", "vehicle_type", "vehicle_speed", "rail_unevenness", "rail_profile", "rail_pad_stiffness",
           "sleeper_spacing", "track_stiffness", "embankment", "youngs_modulus", "poisson_ratio", "density",
           "damping_ratio", "under_sleeper_pad", "under_ballast_mat"]
CHAIN = ["layer_eigen", "scale_layer", "fix_ground", "scale_ground", "damp_ground", "boundary_damp_ground",
         "couple_track", "irf", "response", "indicators"]


def planned_jobs(configfiles: list[str], targets: list[str]) -> list[tuple[str, float]]:
    """(rule, runtime in minutes) of every job ``snakemake -n`` plans from nothing."""
    cmd = [sys.executable, "-m", "snakemake", "-n", "--forceall", "--nolock"]
    for c in configfiles:
        cmd += ["--configfile", c]
    out = subprocess.run(cmd + ["--"] + targets, cwd=REPO, capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"snakemake -n failed:\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}")
    jobs, rule = [], None
    for line in (out.stdout + out.stderr).splitlines():
        m = re.match(r"^(?:local)?rule (\w+):", line)
        if m:
            rule = m.group(1)
            jobs.append([rule, None])
        m = re.search(r"\bruntime=(\d+)", line)
        if m and jobs and jobs[-1][1] is None:
            jobs[-1][1] = float(m.group(1))
    return [(r, t or 0.0) for r, t in jobs]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--configfile", action="append", default=[], help="config overlay(s), e.g. config/thesis.yaml")
    ap.add_argument("--nodes", default="1,2,4,8,16,32", help="node counts to print")
    ap.add_argument("--target", action="append", help="target(s) instead of the Chapter 7/8 study tables")
    args = ap.parse_args(argv)
    jobs = planned_jobs(args.configfile, args.target or [f"results/studies/{s}/indicators.csv" for s in STUDIES])
    per = defaultdict(list)
    for rule, t in jobs:
        per[rule].append(t / RUNTIME_MARGIN)
    print(f"{len(jobs)} jobs planned ({' '.join(args.configfile) or 'default config'})")
    print(f"{'rule':24s} {'jobs':>5s} {'sum min':>9s} {'max min':>9s}")
    for rule in sorted(per, key=lambda r: -sum(per[r])):
        print(f"{rule:24s} {len(per[rule]):5d} {sum(per[rule]):9.1f} {max(per[rule]):9.1f}")
    work = sum(sum(v) for v in per.values())
    chain = sum(max(per[r]) for r in CHAIN if r in per)
    print(f"work {work:.0f} node-min ({work / 60:.1f} h), chain {chain:.0f} min ({chain / 60:.1f} h)")
    for n in (int(x) for x in args.nodes.split(",")):
        lo, hi = max(chain, work / n), chain + work / n
        print(f"N = {n:3d} nodes: wall {lo / 60:.1f}-{hi / 60:.1f} h")
    return 0


if __name__ == "__main__":
    sys.exit(main())
