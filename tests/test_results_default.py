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


def test_the_track_is_tied_to_the_ground_at_every_point_through_a_positive_residual():
    """With ground_mesh.track_ground_ties = all the coupling ties every ground surface DOF
    under the track (216 on the default reference system) through both sides' residual
    flexibility: the residuals are positive semi-definite up to round-off (nothing of
    substance clipped), no coupled mode is unstable, and the modes carry a positive part
    of the rail's static support, less than the whole (measured on the reference system:
    6.47-7.22 of 14.82-15.62 nm/N; on the 30 systems of the study run 1.07-35.14 nm/N of
    the modal part, the whole varying along the model by 16.3 % at most)."""
    import json

    import h5py

    from railvib import statics
    from railvib.system import ModalIRF

    checked = 0
    for f in sorted(glob.glob(str(REPO / "results" / "system" / "*" / "coupled.h5"))):
        with h5py.File(f, "r") as h5:
            health = json.loads(h5.attrs["health"])
        if "ground_residual_clipped_fraction" not in health:
            continue
        assert health["n_ties"] > 100, health["n_ties"]
        assert health["n_unstable_dropped"] == 0
        assert max(health["ground_residual_clipped_fraction"], health["track_residual_clipped_fraction"]) < 1e-6
        irf = ModalIRF.load(Path(f).with_name("irf.h5"))
        modal = np.diag(statics.modal_static_flexibility(irf.eigenvalues, irf.rail_u, irf.rail_w))
        total = modal + np.diag(irf.rail_residual)
        y = irf.rail_y_m
        inner = (y > 2.0) & (y < y[-1] - 2.0)
        assert modal[inner].min() > 0 and np.all(modal[inner] < total[inner]), f
        checked += 1
    if not checked:
        pytest.skip("no system tied at every point in results/")
