"""Summary of the Chapter 7/8 study tables: per case the mean vertical PPV and KB_F,max over
the receivers, the levels at the nearest and farthest receiver, and the response health
(issue 20 item 5).

Run by hand from the repository root after the studies
(``snakemake -c2 --keep-going results/studies/<study>/indicators.csv``)::

    python benchmarks/study_summary.py [--results results] [study ...]

Prints one markdown table per study (velocities in mm/s).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from railvib.results import read_rows


def summary(table: Path) -> list[dict]:
    """Per case (in table order): mean, nearest and farthest vertical PPV and KB_F,max
    (mm/s), and the health columns."""
    rows = [r for r in read_rows(table) if r["direction"] == "z"]
    out = []
    for case in dict.fromkeys(r["case"] for r in rows):
        rc = sorted((r for r in rows if r["case"] == case), key=lambda r: r["distance_m"])
        out.append({"case": case,
                    "ppv_mean": 1e3 * np.mean([r["ppv_m_s"] for r in rc]),
                    "kb_mean": 1e3 * np.mean([r["kbfmax_m_s"] for r in rc]),
                    "ppv_near": 1e3 * rc[0]["ppv_m_s"], "ppv_far": 1e3 * rc[-1]["ppv_m_s"],
                    "near_m": rc[0]["distance_m"], "far_m": rc[-1]["distance_m"],
                    "flag": rc[0].get("contact_loss_flag", ""), "loss": rc[0].get("contact_loss_fraction", np.nan),
                    "peak": rc[0].get("peak_to_static", np.nan)})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--results", default="results")
    ap.add_argument("studies", nargs="*")
    args = ap.parse_args()
    root = Path(args.results) / "studies"
    studies = args.studies or sorted(p.name for p in root.iterdir() if (p / "indicators.csv").exists())
    for study in studies:
        table = root / study / "indicators.csv"
        if not table.exists():
            print(f"\n{study}: no table ({table})")
            continue
        rows = summary(table)
        print(f"\n{study}\n\n| case | mean PPV | mean KB_F,max | PPV {rows[0]['near_m']:g} m "
              f"| PPV {rows[0]['far_m']:g} m | contact_loss_flag | contact loss | peak / static |\n"
              "|---|---|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r['case']} | {r['ppv_mean']:.2f} | {r['kb_mean']:.2f} | {r['ppv_near']:.2f} "
                  f"| {r['ppv_far']:.2f} | {r['flag']} | {r['loss']:.2g} | {r['peak']:.2f} |")


if __name__ == "__main__":
    main()
