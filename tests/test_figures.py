"""The figures of issue 21 (railvib.figlist, railvib.figures, railvib.plotting) from
arrays and tables, without Snakemake: the catalogue, the spectra and levels they plot,
the measured-record layouts and the difference in dB, and every figure kind drawn."""
import math

import numpy as np
import pytest

from railvib import config as rvconfig
from railvib import figlist, figures, plotting
from railvib.results import indicator_rows

SETTINGS = {"kb_f": {"highpass_f0_hz": 5.6, "tau_s": 0.125, "lowpass_order": 4, "lowpass_hz": 80.0},
            "vdb": {"v_ref_m_s": 2.54e-8, "averaging_s": 1.0, "third_octave_min_hz": 1.0,
                    "third_octave_max_hz": 80.0}}
FS = 2000.0
DIST = [5.0, 7.0, 9.0, 11.0, 15.0]


@pytest.fixture(scope="module")
def cfg():
    return rvconfig.load_config(figlist.__file__.replace("railvib/figlist.py", "config/config.yaml"))


def _passage(amplitude_m_s=1e-3, n_t=12000, decay_m=0.5):
    """A synthetic passage: 25 Hz bursts under each 'axle', weaker with distance (1 / r^decay)."""
    t = np.arange(n_t) / FS
    env = sum(np.exp(-((t - t0) / 0.05) ** 2) for t0 in np.arange(1.0, 5.0, 0.4))
    v = np.empty((len(DIST), 3, n_t))
    for i, d in enumerate(DIST):
        for c in range(3):
            v[i, c] = amplitude_m_s * (DIST[0] / d) ** decay_m * (0.4 + 0.3 * c) * env * np.sin(2 * np.pi * 25 * t)
    return t, v


# ------------------------------------------------------------------ catalogue
def test_validation_figures_cover_the_thesis_numbers(cfg):
    leuze = figlist.study_figures(cfg, "validation_leuze_2012")
    mev = figlist.study_figures(cfg, "validation_mevergnies_2005")
    assert sorted(int(f["thesis"].split("-")[1]) for f in leuze if f["thesis"]) == list(range(2, 12))
    assert sorted(int(f["thesis"].split("-")[1]) for f in mev if f["thesis"]) == list(range(12, 20))
    by = {f["thesis"]: f for f in leuze + mev if f["thesis"]}
    assert (by["6-2"]["kind"], by["6-2"]["distance_m"], by["6-2"]["directions"]) == ("history", 9.0, ["z"])
    assert (by["6-8"]["quantity"], by["6-8"]["directions"]) == ("vdb_db", ["x"])   # horizontal VdB
    assert (by["6-10"]["quantity"], by["6-10"]["directions"]) == ("rms_m_s", ["y"])
    assert by["6-14"]["kind"] == "kbf_history" and by["6-17"]["distance_m"] == 15.0
    assert by["6-13"]["cases"] == ["thalys_300_km_h"] and by["6-18"]["cases"] == ["thalys_285_km_h"]
    assert by["6-19"]["quantity"] == "kbfmax_m_s"
    assert len({f["stem"] for s in cfg["studies"] for f in figlist.study_figures(cfg, s)}) == \
        sum(len(figlist.study_figures(cfg, s)) for s in cfg["studies"])          # stems unique


def test_detail_receivers_get_all_three_directions(cfg):
    for study, sdef in cfg["studies"].items():
        figs = [f for f in figlist.study_figures(cfg, study) if not f["thesis"]]
        assert len(figs) == 3 * len(sdef.get("detail_receivers_m") or []), study
        for f in figs:
            assert f["directions"] == ["x", "y", "z"] and f["distance_m"] in sdef["detail_receivers_m"]
    kinds = {f["thesis"]: f["kind"] for s in ("vehicle_type", "rail_unevenness")
             for f in figlist.study_figures(cfg, s) if f["thesis"]}
    assert kinds == {"7-9": "axle_load", "7-10": "axle_load", "7-13": "profiles", "7-16": "spectrum"}


def test_case_labels_as_the_thesis_names_them(cfg):
    assert figlist.case_labels(cfg, "rail_unevenness") == {"class_1": "Class 1", "class_3": "Class 3",
                                                           "class_6": "Class 6"}
    assert figlist.case_labels(cfg, "vehicle_type")["ice"] == "ICE"
    assert figlist.case_labels(cfg, "vehicle_speed")["speed_100_km_h"] == "100 km/h"
    assert figlist.case_labels(cfg, "sleeper_spacing")["spacing_0_65_m"] == "0.65 m"
    assert figlist.case_labels(cfg, "validation_mevergnies_2005") == {"thalys_300_km_h": "Thalys 300 km/h",
                                                                      "thalys_285_km_h": "Thalys 285 km/h"}


def test_measured_entry_forms():
    cases = ["a", "b"]
    assert figlist.measured_files(None, cases) == {"a": [], "b": []}
    assert figlist.measured_files("m.csv", cases) == {"a": ["m.csv"], "b": ["m.csv"]}
    assert figlist.measured_files({"b": ["l.csv", "t.csv"]}, cases) == {"a": [], "b": ["l.csv", "t.csv"]}
    with pytest.raises(figlist.MeasuredError, match=r"unknown cases \['c'\]"):
        figlist.measured_files({"c": "x.csv"}, cases)


# ------------------------------------------------------------------ signal processing
def test_amplitude_spectrum_parseval_and_sine_peak():
    t = np.arange(8000) / FS
    v = 2e-3 * np.sin(2 * np.pi * 20.0 * t) + 1e-4 * np.random.default_rng(1).standard_normal(t.size)
    f, a = figures.amplitude_spectrum(v, FS)
    w = np.full(f.size, 2.0)
    w[0] = 1.0
    w[-1] = 1.0                                 # even n: the Nyquist bin once
    assert np.sum(w * a ** 2) * (f[1] - f[0]) == pytest.approx(np.sum(v ** 2) / FS, rel=1e-10)
    k = np.argmax(a)
    assert f[k] == pytest.approx(20.0) and a[k] == pytest.approx(2e-3 * t.size / FS / 2, rel=0.01)


def test_kbf_history_peaks_at_the_table_value():
    t, v = _passage()
    kbf = figures.kbf_history(v[2, 2], FS, SETTINGS)
    row = indicator_rows(v, FS, DIST, SETTINGS)[2 * 3 + 2]
    assert kbf.max() == pytest.approx(row["kbfmax_m_s"], rel=1e-12)
    lv = figures.record_levels(v[2, 2], FS, SETTINGS)
    assert lv["rms_m_s"] == pytest.approx(2.54e-8 * 10 ** (row["vdb_db"] / 20), rel=1e-12)


# ------------------------------------------------------------------ measured records
def _write_time_record(path, t, v, scale):
    cols = {f"{d}_{dist:g}m_m_s": scale * v[i, "xyz".index(d)] for i, dist in enumerate(DIST)
            if dist in (9.0, 11.0) for d in "xz"}
    with open(path, "w") as fh:
        fh.write(",".join(["time_s", *cols]) + "\n")
        for k in range(t.size):
            fh.write(",".join([f"{t[k]:.6f}", *(f"{c[k]:.9e}" for c in cols.values())]) + "\n")


def test_synthetic_record_half_the_prediction_is_6_dB_below(tmp_path):
    """A measured time record equal to the prediction x 0.5 is 6.02 dB below it in every
    velocity indicator and VdB; a levels file overrides a computed level."""
    t, v = _passage()
    _write_time_record(tmp_path / "m.csv", t, v, 0.5)
    (tmp_path / "lev.csv").write_text("distance_m,direction,ppv_m_s,vdb_db\n15,z,2.0e-4,\n")
    rec = figures.read_measured([tmp_path / "m.csv", tmp_path / "lev.csv"], SETTINGS)
    assert sorted(rec.velocity_m_s) == [(9.0, "x"), (9.0, "z"), (11.0, "x"), (11.0, "z")]
    rows = [dict(r, case="c") for r in indicator_rows(v, FS, DIST, SETTINGS)]
    diff = figures.difference_rows(figures.predicted_levels(rows, "c", 2.54e-8), rec)
    at = {(r["distance_m"], r["direction"], r["quantity"]): r["difference_db"] for r in diff}
    for q in ("ppv_m_s", "kbfmax_m_s", "vdb_db", "rms_m_s"):
        assert at[(9.0, "z", q)] == pytest.approx(20 * math.log10(2), abs=1e-3), q
        assert at[(11.0, "x", q)] == pytest.approx(20 * math.log10(2), abs=1e-3), q
    ppv15 = next(r["ppv_m_s"] for r in rows if r["distance_m"] == 15.0 and r["direction"] == "z")
    assert at[(15.0, "z", "ppv_m_s")] == pytest.approx(20 * math.log10(ppv15 / 2e-4), abs=1e-9)
    assert (15.0, "z", "vdb_db") not in at                                      # empty cell: not measured


@pytest.mark.parametrize("text, match", [
    ("time_s,v9\n0,1\n0.1,2\n", r"column 'v9' is not <direction>_<distance>m_m_s"),
    ("time_s,z_9m_m_s\n0,1\n0.1,2\n0.3,1\n", "equal steps"),
    ("distance_m,direction,ppv\n9,z,1\n", r"unknown level columns \['ppv'\]"),
    ("distance_m,direction,ppv_m_s\n9,up,1\n", "line 2: direction 'up'"),
    ("distance_m,direction,ppv_m_s\n9,z,nan\n", "line 2: ppv_m_s = 'nan' is not a finite number"),
    ("t,z\n", "is not a measured record's"),
])
def test_bad_measured_files_are_refused_naming_what(tmp_path, text, match):
    (tmp_path / "m.csv").write_text(text)
    with pytest.raises(figlist.MeasuredError, match=match):
        figures.read_measured([tmp_path / "m.csv"], SETTINGS)


# ------------------------------------------------------------------ every kind drawn
def test_every_figure_kind_draws_with_its_data(cfg, tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("kinds")
    t, v = _passage()
    t2, v2 = _passage(amplitude_m_s=2e-3)
    rows = [dict(r, case="thalys_300_km_h") for r in indicator_rows(v, FS, DIST, SETTINGS)]
    rows += [dict(r, case="thalys_285_km_h") for r in indicator_rows(0.8 * v, FS, DIST, SETTINGS)]
    _write_time_record(tmp_path / "m.csv", t, v, 0.5)
    rec = figures.read_measured([tmp_path / "m.csv"], SETTINGS)
    figs = {f["kind"]: f for f in figlist.study_figures(cfg, "validation_leuze_2012")}
    figs["kbf_history"] = next(f for f in figlist.study_figures(cfg, "validation_mevergnies_2005")
                               if f["kind"] == "kbf_history")
    figs["axle_load"] = figlist.study_figures(cfg, "vehicle_type")[0]
    figs["profiles"] = figlist.study_figures(cfg, "rail_unevenness")[0]
    figs["distance"] = dict(figs["distance"], directions=["x"])
    resp = {"a": (t, v), "b": (t2, v2)}
    for kind, fig in figs.items():
        kw = dict(settings=SETTINGS, distances_m=DIST, band_limit_hz=35.6)
        if kind in ("history", "kbf_history", "spectrum"):
            kw.update(labels={"a": "Thalys 299 km/h", "b": "double"}, responses=resp, measured=rec)
            fig = dict(fig, distance_m=9.0, directions=["x", "z"])
        elif kind == "distance":
            kw.update(labels={"thalys_300_km_h": "Thalys 300 km/h"}, rows=rows, measured=rec)
        elif kind == "axle_load":
            kw.update(labels={"thalys_300_km_h": "Thalys", "thalys_285_km_h": "Other"}, rows=rows,
                      axle_loads_n={"thalys_300_km_h": 165.7e3, "thalys_285_km_h": 331.4e3})
        else:
            y = np.linspace(0, 20, 101)
            kw.update(labels={"c1": "Class 1"}, profiles=(y, {"c1": 1e-3 * np.sin(y)}))
        figure, header, table, diff = figures.make_figure(fig, **kw)
        png, pdf, csv = (tmp_path / f"{kind}.{e}" for e in ("png", "pdf", "csv"))
        plotting.save_figure(figure, png, pdf)
        plotting.write_table(csv, header, table)
        assert png.stat().st_size > 5000 and pdf.stat().st_size > 1000, kind
        lines = csv.read_text().splitlines()
        assert lines[0] == ",".join(header) and len(lines) == len(table) + 1 > 5, kind
        if kind in ("history", "kbf_history", "spectrum", "distance"):
            assert diff and all(r["difference_db"] == pytest.approx(6.0206, abs=1e-3) for r in diff), kind
        if kind == "axle_load":                       # per 100 kN: the heavier train's levels halve
            vals = {(r[0], r[2]): r[3] for r in table}
            ratio = vals[("Other", 9.0)] / vals[("Thalys", 9.0)]
            assert ratio == pytest.approx(0.8 / 2, rel=1e-6)


def test_one_style_for_every_figure():
    import matplotlib.pyplot as plt

    for key, value in plotting.STYLE.items():
        if key != "axes.prop_cycle":
            assert plt.rcParams[key] == (list(value) if isinstance(value, tuple) else value), key
    fig = plotting.levels_figure({"a": (np.array([5.0, 7.0]), np.array([1.0, 0.5]))}, ylabel="PPV (mm/s)",
                                 title="Figure text with $ signs", thesis="6-18")
    assert fig.axes[0].get_title().startswith("Figure 6-18: ") and fig.axes[0].xaxis.get_label_text().endswith("(m)")


def test_measured_config_entry_is_checked(cfg):
    import copy

    schema = figlist.__file__.replace("railvib/figlist.py", "workflow/schemas/config.schema.yaml")
    ok = copy.deepcopy(cfg)
    ok["validation"]["mevergnies_2005"]["measured"] = {"thalys_300_km_h": "a.csv", "thalys_285_km_h": ["b.csv"]}
    rvconfig.validate_config(ok, schema)
    bad = copy.deepcopy(cfg)
    bad["validation"]["leuze_2012"]["measured"] = 3
    with pytest.raises(rvconfig.ConfigError, match=r"validation\.leuze_2012\.measured = 3"):
        rvconfig.validate_config(bad, schema)
    bad = copy.deepcopy(cfg)
    bad["validation"]["ath"] = {}
    with pytest.raises(rvconfig.ConfigError, match=r"validation: unknown key\(s\) 'ath'"):
        rvconfig.validate_config(bad, schema)
