"""Peak memory and wall time of every Snakemake job of a run, sampled from outside.

Run around a workflow run, or beside one (``--watch-pid``), in the workflow's directory::

    python benchmarks/job_peaks.py --out benchmarks/out/job_peaks.jsonl -- snakemake -c2 study_youngs_modulus

Every ``interval`` seconds it finds the processes running a Snakemake ``script:`` in this
directory (their command line names ``.snakemake/scripts/tmp<...>.<script>.py``), adds the
resident memory of each with all its descendants (class workers, forked ``dgeev``
workers), and keeps each job's peak. Shared pages are counted in every process, so the
peak is an upper bound of what the job needed (a forked worker's pages twice). A job is
named by the log file it holds open (``logs/<rule>/<key>.log``, railvib.stage's
handler). As each job ends it appends one JSON line: rule (the script's stem), log,
peak_rss_mb, wall_s (first to last sample), samples. Standard library plus psutil.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time

import psutil

SCRIPT_RE = re.compile(r"\.snakemake/scripts/(tmp[^/\s]*?)\.([A-Za-z0-9_]+)\.py")


def _tree_rss(proc: psutil.Process) -> int:
    total = 0
    for p in [proc] + proc.children(recursive=True):
        try:
            total += p.memory_info().rss
        except psutil.Error:
            pass
    return total


def _log_of(proc: psutil.Process) -> str | None:
    try:
        for f in proc.open_files():
            if "/logs/" in f.path or f.path.startswith("logs/"):
                return f.path[f.path.find("logs/"):]
    except psutil.Error:
        pass
    return None


def sample(jobs: dict, now: float, root: str) -> None:
    """One sample of every job of the workflow in directory ``root``."""
    found = {}
    for proc in psutil.process_iter(["pid", "ppid", "cmdline", "cwd"]):
        cmd = " ".join(proc.info["cmdline"] or [])
        m = SCRIPT_RE.search(cmd)
        if m and "python" in cmd.split(" ", 1)[0] and proc.info["cwd"] == root:
            found[proc.info["pid"]] = (proc, m)
    for pid, (proc, m) in found.items():
        if proc.info["ppid"] in found:
            continue                    # a job's worker process: counted in its parent's tree
        key = (pid, m.group(1))
        job = jobs.setdefault(key, dict(rule=m.group(2), log=None, peak_rss_mb=0.0, first=now, last=now, samples=0))
        try:
            rss = _tree_rss(proc)
        except psutil.Error:
            continue
        job["peak_rss_mb"] = max(job["peak_rss_mb"], rss / 2**20)
        job["last"], job["samples"] = now, job["samples"] + 1
        if job["log"] is None:
            job["log"] = _log_of(proc)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="JSON lines, one per job (appended)")
    ap.add_argument("--interval", type=float, default=0.5, help="seconds between samples")
    ap.add_argument("--watch-pid", type=int, help="watch the jobs of this running Snakemake process until it ends "
                    "(instead of running a command)")
    ap.add_argument("command", nargs=argparse.REMAINDER, help="-- the command to run and watch")
    args = ap.parse_args(argv)
    cmd = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not cmd and args.watch_pid is None:
        ap.error("give the command to watch after --, or --watch-pid")
    root = os.getcwd()
    jobs: dict = {}
    t0 = time.time()
    if cmd:
        child = subprocess.Popen(cmd)
        running, code = (lambda: child.poll() is None), (lambda: child.returncode)
    else:
        watched = psutil.Process(args.watch_pid)
        running, code = (lambda: watched.is_running() and watched.status() != psutil.STATUS_ZOMBIE), (lambda: 0)
    n_jobs = 0
    with open(args.out, "a") as fh:
        while True:
            alive = running()
            now = time.time() - t0
            sample(jobs, now, root)
            for key in [k for k, j in jobs.items() if j["last"] < now or not alive]:   # ended: one line each
                job = jobs.pop(key)
                n_jobs += 1
                fh.write(json.dumps(dict(rule=job["rule"], log=job["log"], peak_rss_mb=round(job["peak_rss_mb"], 1),
                                         wall_s=round(job["last"] - job["first"], 1),
                                         start_s=round(job["first"], 1), samples=job["samples"])) + "\n")
                fh.flush()
            if not alive:
                break
            time.sleep(args.interval)
    print(f"{n_jobs} jobs, exit {code()}, {time.time() - t0:.1f} s; per job: {args.out}", file=sys.stderr)
    return code()


if __name__ == "__main__":
    sys.exit(main())
