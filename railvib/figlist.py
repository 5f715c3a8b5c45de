"""The catalogue of the thesis' figures beyond the distance figures: which figure each
study draws, from which cases, at which receiver and in which directions, and the
legend labels of its cases as the thesis names them.

Figures are named after their thesis number where they reproduce one
(``fig6-2_velocity_9m``), else after the study (``rail_unevenness_velocity_11m``).
Every figure is a PNG, a PDF and a CSV of the plotted data, under
``results/figures/`` (:func:`figure_files`).

Kinds (the plotting script's dispatch, ``workflow/scripts/plot_figure.py``):

``history``       ground velocity against time at one receiver
``kbf_history``   KB_F(t) (DIN 4150-2 running r.m.s. of the KB-weighted velocity)
``spectrum``      narrow-band amplitude spectrum (Hz) and one-third-octave levels
``distance``      an indicator against distance (PPV, KB_F,max, VdB, r.m.s.)
``axle_load``     KB_F,max or PPV divided by the train's average axle load (Table 7-8)
``profiles``      the synthesised rail profiles of the study's unevenness classes

This module is imported while Snakemake parses the workflow: standard library only.
"""

from __future__ import annotations

from railvib.config import deep_merge

__all__ = ["MeasuredError", "measured_files", "DIRECTION_NAMES", "QUANTITIES", "case_labels", "figure_files",
           "study_figures", "study_files", "validation_site", "VALIDATION_STUDIES"]

DIRECTION_NAMES = {"x": "horizontal (lateral)", "y": "longitudinal", "z": "vertical"}
"""Thesis names of the velocity components (Figs. 6-6 ... 6-11: vertical, longitudinal,
horizontal)."""

QUANTITIES = {"ppv_m_s": "PPV", "kbfmax_m_s": "KB_F,max", "vdb_db": "VdB", "rms_m_s": "r.m.s. velocity"}
"""Distance-figure quantities: the study table's columns, plus ``rms_m_s``, the maximum
running r.m.s. velocity of the VdB level (v_ref 10^(VdB/20))."""

VALIDATION_STUDIES = {"validation_leuze_2012": "leuze_2012", "validation_mevergnies_2005": "mevergnies_2005"}
"""Chapter 6 studies -> their site key in the config's ``validation`` section."""

_TRAIN_NAMES = {"thalys": "Thalys", "eurostar": "Eurostar", "ice": "ICE", "freight": "Freight", "tram": "Tram"}
_EXTS = ("png", "pdf", "csv")


class MeasuredError(ValueError):
    """A measured record, or its config entry, that is not in a documented layout
    (:mod:`railvib.figures`)."""


def measured_files(entry, cases) -> dict:
    """The measured files of each case of a site, from the config's
    ``validation.<site>.measured``: a path or a list of paths (every case of the site),
    or a mapping case -> path or list of paths. None: no record.

    Returns
    -------
    dict case -> list of str
    """
    cases = list(cases)
    if entry is None:
        return {c: [] for c in cases}
    if isinstance(entry, str):
        return {c: [entry] for c in cases}
    if isinstance(entry, list):
        return {c: [str(p) for p in entry] for c in cases}
    if isinstance(entry, dict):
        unknown = sorted(set(entry) - set(cases))
        if unknown:
            raise MeasuredError(f"measured records for unknown cases {unknown}; the site's cases are {cases}")
        return {c: ([entry[c]] if isinstance(entry.get(c), str) else [str(p) for p in entry.get(c) or []])
                for c in cases}
    raise MeasuredError(f"measured must be a path, a list of paths or a mapping case -> path; got {entry!r}")


def validation_site(study: str) -> str | None:
    """The ``validation`` config key of a Chapter 6 study, or None."""
    return VALIDATION_STUDIES.get(study)


def _settings(cfg, study, case):
    return dict(deep_merge(cfg["reference"], cfg["studies"][study]["cases"][case] or {}), _cfg=cfg)


def _num(x) -> str:
    return f"{float(x):g}"


def _label(key, value, settings) -> str:
    if key == "train":
        return _TRAIN_NAMES.get(value, str(value))
    if key == "speed_km_h":
        return f"{_num(value)} km/h"
    if key == "unevenness_class":
        return f"Class {int(value)}"
    if key == "rail_profile":
        return (value or "uic_60").replace("uic_", "UIC ")
    if key == "sleeper_spacing_m":
        if value is None:  # the layout's spacing
            value = settings["_cfg"]["tracks"]["layouts"][settings["track"]]["sleeper"]["spacing_m"]
        return f"{float(value):.2f} m"
    if key in ("soil_scale", "soil_set"):
        sym = {"youngs_modulus_pa": "E", "poisson_ratio": "\u03bd", "density_kg_m3": "\u03c1",
               "rayleigh_beta_s": "\u03b2"}
        unit = {"density_kg_m3": " kg/m\u00b3", "rayleigh_beta_s": " s"}
        op = " \u00d7 " if key == "soil_scale" else " = "
        return ", ".join(f"{sym.get(k, k)}{op}{_num(v)}{unit.get(k, '') if key == 'soil_set' else ''}"
                         for k, v in sorted(value.items()))
    names = {"rail_pad": "pad", "substructure": "track", "embankment": "embankment",
             "under_sleeper_pad": "USP", "under_ballast_mat": "UBM", "trench": "trench"}
    if value is None:
        return {"embankment": "At grade", "trench": "No trench", "under_sleeper_pad": "No USP",
                "under_ballast_mat": "No UBM"}.get(key, "Reference")
    if key == "trench":
        return str(value).replace("width_", "").replace("_m", " m").replace("_", ".") + " trench"
    return f"{str(value).replace('_', ' ').capitalize()} {names.get(key, key)}"


def case_labels(cfg, study: str) -> dict:
    """Legend label of every case of a study, as the thesis names the cases.

    The label names the settings the study varies (the keys any of its cases
    overrides), read from each case's resolved settings: "Class 1", "100 km/h",
    "Thalys", "UIC 50", "E x 0.8" (the reference case of a factor study: "Reference").
    A validation case is named by its train and speed ("Thalys 299 km/h").
    """
    cases = cfg["studies"][study].get("cases") or {}
    if study in VALIDATION_STUDIES:
        return {c: f"{_label('train', s['train'], s)} {_num(s['speed_km_h'])} km/h"
                for c in cases for s in [_settings(cfg, study, c)]}
    varied = []
    for over in cases.values():
        varied += [k for k in (over or {}) if k not in varied]
    out = {}
    for c in cases:
        s = _settings(cfg, study, c)
        parts = []
        for k in varied:
            if k in ("soil_scale", "soil_set") and not s[k]:
                parts.append("Reference")
            else:
                parts.append(_label(k, s[k], s))
        out[c] = ", ".join(parts) or c.replace("_", " ")
    return out


def _fig(study, stem, kind, title, thesis=None, distance_m=None, directions=("z",), quantity=None, cases=None,
         measured=False):
    return dict(study=study, stem=stem, kind=kind, title=title, thesis=thesis,
                distance_m=None if distance_m is None else float(distance_m), directions=list(directions),
                quantity=quantity, cases=list(cases) if cases is not None else None, measured=measured)


def _d(distance_m) -> str:
    return f"{float(distance_m):g}".replace(".", "_")


def _detail_figures(cfg, study):
    out = []
    for d in cfg["studies"][study].get("detail_receivers_m") or []:
        for kind, what in (("history", "ground velocity time histories"),
                           ("kbf_history", "KB_F(t) histories"),
                           ("spectrum", "ground velocity frequency content")):
            name = {"history": "velocity", "kbf_history": "kbf", "spectrum": "spectrum"}[kind]
            out.append(_fig(study, f"{study}_{name}_{_d(d)}m", kind,
                            f"{what.capitalize()} {_num(d)} m from the track centre, three directions",
                            distance_m=d, directions=("x", "y", "z")))
    return out


def _leuze(cfg, study):
    case = next(iter(cfg["studies"][study]["cases"]))
    figs = []
    for n, d in (("6-2", 9.0), ("6-3", 11.0)):
        figs.append(_fig(study, f"fig{n}_velocity_{_d(d)}m", "history",
                         f"Vertical velocity time history {_num(d)} m from track center", n, d, cases=[case],
                         measured=True))
    for n, d in (("6-4", 9.0), ("6-5", 11.0)):
        figs.append(_fig(study, f"fig{n}_spectrum_{_d(d)}m", "spectrum",
                         f"Vertical velocity frequency content at {_num(d)} m from track center", n, d,
                         cases=[case], measured=True))
    for k, (direction, word) in enumerate((("z", "Vertical"), ("y", "Longitudinal"), ("x", "Horizontal"))):
        figs.append(_fig(study, f"fig6-{6 + k}_vdb_distance_{direction}", "distance",
                         f"{word} velocity VdB variation with distance from track center", f"6-{6 + k}",
                         directions=(direction,), quantity="vdb_db", cases=[case], measured=True))
        figs.append(_fig(study, f"fig6-{9 + k}_rms_distance_{direction}", "distance",
                         f"{word} velocity (r.m.s.) variation with distance from track center", f"6-{9 + k}",
                         directions=(direction,), quantity="rms_m_s", cases=[case], measured=True))
    return figs


def _case_at(cfg, study, speed_km_h):
    for c in cfg["studies"][study]["cases"]:
        if float(_settings(cfg, study, c)["speed_km_h"]) == speed_km_h:
            return c
    return None


def _mevergnies(cfg, study):
    cases = list(cfg["studies"][study]["cases"])
    fast = _case_at(cfg, study, 300.0) or cases[0]
    slow = _case_at(cfg, study, 285.0) or cases[-1]
    figs = []
    for n, kind, what, name, d in (("6-12", "history", "Vertical velocity time history", "velocity", 7.0),
                                   ("6-13", "history", "Vertical velocity time history", "velocity", 15.0),
                                   ("6-14", "kbf_history", "Weighted severity (KB_F) of vertical ground vibration",
                                    "kbf", 7.0),
                                   ("6-15", "kbf_history", "Weighted severity (KB_F) of vertical ground vibration",
                                    "kbf", 15.0),
                                   ("6-16", "spectrum", "Vertical velocity frequency content", "spectrum", 7.0),
                                   ("6-17", "spectrum", "Vertical velocity frequency content", "spectrum", 15.0)):
        figs.append(_fig(study, f"fig{n}_{name}_{_d(d)}m", kind, f"{what} {_num(d)} m from track center", n, d,
                         cases=[fast], measured=True))
    figs.append(_fig(study, "fig6-18_ppv_distance", "distance",
                     "Peak particle velocity (PPV) variation with distance from track center", "6-18",
                     quantity="ppv_m_s", cases=[slow], measured=True))
    figs.append(_fig(study, "fig6-19_kbfmax_distance", "distance",
                     "Maximum weighted severity (KB_F,max) variation with distance from track center", "6-19",
                     quantity="kbfmax_m_s", cases=[slow], measured=True))
    return figs


def study_figures(cfg, study: str) -> list[dict]:
    """The figures a study draws beyond its distance figures (``plot_<study>``).

    Returns
    -------
    list of dict
        One per figure: ``study``, ``stem`` (file stem), ``kind`` (module docstring),
        ``title`` (what it shows, as the thesis' caption where it has one),
        ``thesis`` (figure number or None), ``distance_m`` (receiver, or None),
        ``directions`` (of ``x``, ``y``, ``z``), ``quantity`` (distance kinds),
        ``cases`` (None: every case of the study), ``measured`` (a measured record of
        the site is overlaid when the config names one).
    """
    sdef = cfg["studies"].get(study)
    if sdef is None or not sdef.get("cases"):
        return []
    figs = []
    if study == "validation_leuze_2012":
        figs += _leuze(cfg, study)
    elif study == "validation_mevergnies_2005":
        figs += _mevergnies(cfg, study)
    elif study == "vehicle_type":
        figs.append(_fig(study, "fig7-9_kbfmax_per_axle_load_distance", "axle_load",
                         "KB_F,max variation with distance for different train types considering axle loads",
                         "7-9", quantity="kbfmax_m_s"))
        figs.append(_fig(study, "fig7-10_ppv_per_axle_load_distance", "axle_load",
                         "PPV variation with distance for different train types considering axle loads",
                         "7-10", quantity="ppv_m_s"))
    elif study == "rail_unevenness":
        figs.append(_fig(study, "fig7-13_unevenness_profiles", "profiles",
                         "Rail profiles for different unevenness classes", "7-13"))
        for d in sdef.get("detail_receivers_m") or [11.0]:
            figs.append(_fig(study, f"fig7-16_spectrum_{_d(d)}m", "spectrum",
                             f"Frequency content of vibration response at {_num(d)} m from track, for different "
                             "rail unevenness classes", "7-16", d))
            break  # Fig. 7-16 is at the first detail receiver (11 m)
    return figs + _detail_figures(cfg, study)


def figure_files(fig: dict) -> list[str]:
    """The PNG, PDF and CSV of one figure of :func:`study_figures`."""
    return [f"results/figures/{fig['stem']}.{ext}" for ext in _EXTS]


def study_files(cfg, study: str) -> list[str]:
    """Every file the figure rules make for a study: the PNG, PDF and CSV of each of its
    :func:`study_figures`, and a validation study's difference table
    (``results/validation/<study>_difference.csv``)."""
    out = [p for f in study_figures(cfg, study) for p in figure_files(f)]
    if validation_site(study):
        out.append(f"results/validation/{study}_difference.csv")
    return out
