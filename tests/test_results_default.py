"""Physical sense of the main job's results on the default config (issue: "the results
must be physically sensible and say so in a test").

Reads ``results/studies/youngs_modulus/indicators.csv`` and the reference response
written by ``snakemake -c2 study_youngs_modulus``; `.ci/run` runs that job before the
tests. Skipped when the results are absent (a fresh clone before the main job).
"""

import glob
from pathlib import Path

import numpy as np
import pytest

from railvib import indicators, vehicle
from railvib.response import Response
from railvib.results import read_rows

REPO = Path(__file__).resolve().parents[1]
MEVERGNIES_KM_H = (300.0, 285.0)   # config studies.validation_mevergnies_2005 (Sec. 6.2.2)
TABLE = REPO / "results" / "studies" / "youngs_modulus" / "indicators.csv"
pytestmark = pytest.mark.skipif(not TABLE.exists(), reason="run `snakemake -c2 study_youngs_modulus` first")


def _rows():
    return read_rows(TABLE)


def _level(rows, case, key, near):
    sel = [r[key] for r in rows if r["case"] == case and r["direction"] == "z"
           and ((r["distance_m"] <= 9) if near else (r["distance_m"] >= 15))]
    return float(np.mean(sel))


def test_levels_decay_with_distance_on_average():
    rows = _rows()
    for case in ("softer", "reference", "stiffer", "stiffest"):
        for key in ("ppv_m_s", "kbfmax_m_s"):
            assert _level(rows, case, key, near=True) > _level(rows, case, key, near=False), (case, key)


def test_softer_ground_gives_higher_levels():
    """Sec. 7.4.1: the stiffer the ground the lower the levels (compared over all distances)."""
    rows = _rows()
    mean = {c: np.mean([r["kbfmax_m_s"] for r in rows if r["case"] == c and r["direction"] == "z"])
            for c in ("softer", "reference", "stiffer", "stiffest")}
    assert mean["softer"] > mean["stiffer"] > mean["stiffest"]
    assert mean["reference"] > mean["stiffer"]


def _is_reference_passage(r) -> bool:
    """The main job's passages: Thalys at 100 km/h (results/ may hold other studies' runs)."""
    section = r.attrs.get("provenance", {}).get("workflow", {}).get("config_section", {})
    section = section.get("run", section)       # the response's section: {run: ..., health: ...}
    return section.get("train") == "thalys" and abs(section.get("speed_m_s", 0.0) - 100.0 / 3.6) < 1e-9


def test_dominant_frequency_is_the_bogie_axle_passing_frequency():
    """Secs. 6.1.2 and 6.2.2 find Thalys' ground response dominated by the quasi-static
    axle-passing excitation (15-35 Hz at about 300 km/h); at the reference speed the
    same mechanism puts the vertical velocity peak at a multiple of speed / bogie axle
    spacing: the articulated train's axle pairs (a = 3 m apart) weight its spectrum by
    |cos(pi f a / v)|, whose maxima lie at n v / a. Measured on the SBP default: the
    peak at 5 m near the second one (16.3-17.9 Hz against 18.5 Hz for the four grounds;
    W-AFDA lattice: the first, 9.26 Hz)."""
    thalys = vehicle.train("thalys")
    spacing = float(np.min(np.diff(thalys.axle_positions_m)[np.diff(thalys.axle_positions_m) > 0.5]))
    f_axle = (100.0 / 3.6) / spacing
    for v_km_h in (299.0, *MEVERGNIES_KM_H):   # the validation speeds: inside the reported 16-32 Hz
        assert 16.0 <= (v_km_h / 3.6) / spacing <= 32.0
    hits = 0
    files = sorted(glob.glob(str(REPO / "results" / "response" / "r*.h5")))
    assert files
    files = [f for f in files if _is_reference_passage(Response.load(f))]   # not other studies' runs
    assert files
    for f in files:
        r = Response.load(f)
        fr, V = indicators.velocity_spectrum(r.receiver_velocity_m_s[0, 2], r.sampling_rate_hz)
        band = (fr > 2.0) & (fr < 80.0)
        peak = fr[band][np.argmax(V[band])]
        hits += min(abs(peak / (n * f_axle) - 1) for n in (1, 2, 3)) < 0.15
    assert hits == len(files), (f_axle, hits, len(files))


def test_the_wheels_see_a_uniform_static_support():
    """The static rail flexibility the wheels see (modal sum plus the static correction of
    railvib.statics) is uniform along the model away from its clamped ends: the sleepers'
    ripple only (measured 14.82-15.62 nm/N on the reference system, 5.4 %). Before the
    correction (modal sum plus the track modes' residual) it ranged 8.9-19.6 nm/N."""
    from railvib import statics
    from railvib.system import ModalIRF

    files = sorted(glob.glob(str(REPO / "results" / "system" / "*" / "irf.h5")))
    checked = 0
    for f in files:
        irf = ModalIRF.load(f)
        if not str(irf.attrs.get("health", {}).get("static_correction", "")).startswith("full"):
            continue
        total = np.diag(statics.modal_static_flexibility(irf.eigenvalues, irf.rail_u, irf.rail_w) + irf.rail_residual)
        y = irf.rail_y_m
        inner = total[(y > 2.0) & (y < y[-1] - 2.0)]
        assert inner.max() / inner.min() < 1.10, (f, inner.min(), inner.max())
        ev = np.linalg.eigvalsh(irf.rail_residual)
        assert ev.min() > -1e-6 * ev.max(), (f, ev.min())
        checked += 1
    if not checked:
        pytest.skip("no IRF with the full static correction in results/")
