"""Benchmark: FE track modal analysis at the thesis' mesh (issue 4, Sec. 5.3, Table 5-1).

The reference track of Tables 7-1 and 7-2 (UIC 60, pads 90 MN/m, 0.65 m sleepers,
ballast / subballast / subgrade), 50.05 m long, 0.10 m elements, every mode below
100 Hz. Thesis: ANSYS modal 0.2 h plus 0.5 h writing results. Target: 30 min, 12 GB.

Run by hand (not part of the tests)::

    python benchmarks/track_thesis.py [--length 50.05] [--mesh 0.10] [--f-max 100]

Prints the wall time, the peak memory (this process, sampled every second, and its
``ru_maxrss``), the DOFs and modes, and appends a JSON line to benchmarks/results.jsonl.
"""

from __future__ import annotations

import argparse
import os
import threading
import time

from _record import append_record, self_peak_rss_gb
from railvib.track import track_modes
from railvib.track.spec import default_track


def _rss_bytes() -> int:
    with open(f"/proc/{os.getpid()}/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--length", type=float, default=50.05, help="track length, m")
    ap.add_argument("--mesh", type=float, default=0.10, help="element size, m")
    ap.add_argument("--f-max", type=float, default=100.0, help="highest frequency kept, Hz")
    ap.add_argument("--backend", default="auto", help="sparse factorisation: auto, pardiso, superlu")
    args = ap.parse_args()
    peak = [0]
    done = threading.Event()

    def watch():
        while not done.is_set():
            peak[0] = max(peak[0], _rss_bytes())
            time.sleep(1.0)

    threading.Thread(target=watch, daemon=True).start()
    t0 = time.perf_counter()
    modes = track_modes(default_track(length_m=args.length, mesh_size_m=args.mesh), args.f_max, backend=args.backend)
    wall = time.perf_counter() - t0
    done.set()
    h = modes.attrs["health"]
    rec = {"benchmark": "track_thesis", "date": time.strftime("%Y-%m-%d"), "length_m": args.length,
           "mesh_m": args.mesh, "f_max_hz": args.f_max, "backend": args.backend, "wall_s": round(wall, 1),
           "peak_rss_gb_sampled": round(peak[0] / 1e9, 2),
           "ru_maxrss_gb": round(self_peak_rss_gb(), 2),
           "modes": int(modes.n_modes), "kept_dofs": int(modes.ndof),
           "health": {k: v for k, v in h.items() if isinstance(v, (int, float, str)) or v is None}}
    append_record(rec)


if __name__ == "__main__":
    main()
