"""Trends of the Chapter 6 validation sites on the default config (issue 21 item 7).

Reads ``results/studies/validation_leuze_2012/indicators.csv`` and
``results/studies/validation_mevergnies_2005/indicators.csv`` written by
``snakemake -c2 validation_leuze validation_mevergnies``; each site's tests are skipped
when its table is absent (the validation targets are not part of the main job). The
tiny test config is too small for these sites (its ground is 16 x 6 m).
"""

from pathlib import Path

import numpy as np
import pytest

from railvib import studies as rvstudies
from railvib.results import read_rows

REPO = Path(__file__).resolve().parents[1]
STUDIES = REPO / "results" / "studies"
SITES = {"validation_leuze_2012": ["thalys_299_km_h"],
         "validation_mevergnies_2005": ["thalys_300_km_h", "thalys_285_km_h"]}


def _rows(study):
    path = STUDIES / study / "indicators.csv"
    if not path.exists():
        pytest.skip(f"run `snakemake -c2 {rvstudies.study(study).target}` first")
    return read_rows(path)


def _levels(rows, case, key, direction="z"):
    pts = sorted((r["distance_m"], r[key]) for r in rows if r["case"] == case and r["direction"] == direction)
    return np.array([d for d, _ in pts]), np.array([v for _, v in pts])


@pytest.mark.parametrize("study", sorted(SITES))
def test_levels_fall_with_distance(study):
    """Secs. 6.1.2, 6.2.2: the levels fall with distance from the track (Figs. 6-6, 6-9,
    6-18, 6-19): the nearest receiver above the farthest, the near field (<= 9 m) above
    the far field (>= 15 m) on average, vertical PPV, KB_F,max and VdB of every passage."""
    rows = _rows(study)
    for case in SITES[study]:
        for key in ("ppv_m_s", "kbfmax_m_s", "vdb_db"):
            d, v = _levels(rows, case, key)
            assert v[0] > v[-1], (case, key, v)
            assert v[d <= 9].mean() > v[d >= 15].mean(), (case, key, v)


@pytest.mark.xfail(strict=False, reason="default preset, Mevergnies at 300 km/h: vertical PPV 22.2 mm/s at 5 m and "
                   "10.4 mm/s at 21 m (VdB 111 / 104), several times what is measured near high-speed lines; "
                   "the 20.15 m model's fixed ends 10 m from the receivers are suspected (contact force 0.3-0.5 x "
                   "static as each wheel nears y = 20 m)")
@pytest.mark.parametrize("study", sorted(SITES))
def test_levels_are_those_of_a_high_speed_line(study):
    """A high-speed passage 5-21 m from an at-grade track: vertical PPV of the order of
    0.1-5 mm/s, what is measured near high-speed lines."""
    rows = _rows(study)
    for case in SITES[study]:
        _, ppv = _levels(rows, case, "ppv_m_s")
        assert 1e-4 < ppv.max() < 5e-3 and ppv.min() > 2e-5, (case, ppv)


def test_the_slower_passage_is_below_the_faster():
    """Sec. 6.2.2: at Mevergnies the 285 km/h passage (Figs. 6-18, 6-19) gives lower levels
    than the 300 km/h one, summed over the receivers (vertical PPV and KB_F,max)."""
    rows = _rows("validation_mevergnies_2005")
    for key in ("ppv_m_s", "kbfmax_m_s"):
        slow = _levels(rows, "thalys_285_km_h", key)[1].sum()
        fast = _levels(rows, "thalys_300_km_h", key)[1].sum()
        assert slow < fast, (key, slow, fast)
