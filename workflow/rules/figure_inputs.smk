# Input functions of the figure rules (figures.smk) and figures_of(study), the list of
# every file they make for a study. Light imports only (railvib.figlist: standard library).
from railvib import figlist as rvfigs  # noqa: E402

FIGURE_SPECS = {f["stem"]: f for s in config["studies"] for f in rvfigs.study_figures(config, s)}
"""Figure stem -> its catalogue entry (railvib.figlist.study_figures)."""


def _figure_stem_re():
    return "|".join(sorted(FIGURE_SPECS, key=len, reverse=True)) or "(?!)"


def validation_entry(study):
    """The config's validation.<site> section of a Chapter 6 study ({} if none)."""
    site = rvfigs.validation_site(study)
    return ((config.get("validation") or {}).get(site) or {}) if site else {}


def measured_inputs(study, case=None):
    """The measured record files the config names for a validation study (one case, or all)."""
    site = rvfigs.validation_site(study)
    if not site:
        return []
    cases = list(config["studies"][study]["cases"])
    files = rvfigs.measured_files(validation_entry(study).get("measured"), cases)
    return sorted({p for c in ([case] if case else cases) for p in files[c]})


def response_file(study, case):
    """The response stage file of a study case (results/response/<run>.h5); refuses a case
    the chain cannot build (trench)."""
    return run_indicator_file(study, case).replace("_indicators.csv", ".h5")


def figure_cases(fig):
    return fig["cases"] or study_cases_of(fig["study"])


def figure_inputs(wc):
    fig = FIGURE_SPECS[wc.figure]
    out = {}
    if fig["kind"] in ("history", "kbf_history", "spectrum"):
        out["responses"] = [response_file(fig["study"], c) for c in figure_cases(fig)]
    elif fig["kind"] in ("distance", "axle_load"):
        out["table"] = f"results/studies/{fig['study']}/indicators.csv"
    if fig["measured"]:
        out["measured"] = measured_inputs(fig["study"], figure_cases(fig)[0])
    return out


def figure_profiles(wc):
    """Fig. 7-13: each case's unevenness as its run synthesises it (seed, band, components)
    over the rail its first wheel rolls over during the passage (speed x duration)."""
    fig = FIGURE_SPECS[wc.figure]
    if fig["kind"] != "profiles":
        return None
    runs = {c: run_entry(PLAN.run_of_case[(fig["study"], c)]) for c in figure_cases(fig)}
    return dict(
        runs={c: r["unevenness"] for c, r in runs.items()},
        y_max_m=max(r["speed_m_s"] * r["time"]["duration_s"] for r in runs.values()),
    )


def resolved_band_hz():
    """The upper limit (Hz) of the coupled track-ground model's modes: the band the
    results cover (ground_mesh.f_max_hz.track_ground_coupling)."""
    return float(config["ground_mesh"]["f_max_hz"]["track_ground_coupling"])


def figure_caption(fig):
    """The report caption of a figure (reStructuredText): what it shows, the thesis
    figure it reproduces, the config sections that made it, the preset and its band."""
    study, cases = fig["study"], figure_cases(fig)
    labels = rvfigs.case_labels(config, study)
    sdef = config["studies"][study]
    what = {
        "history": "Ground velocity (low-pass filtered as the indicators) against time",
        "kbf_history": "KB_F(t), the DIN 4150-2 running r.m.s. (tau 0.125 s) of the KB-weighted velocity",
        "spectrum": "Narrow-band Fourier amplitude (left, Hz axis) and one-third-octave levels (right, dB re "
        f"{config['indicators']['vdb']['v_ref_m_s']:g} m/s) of the ground velocity",
        "distance": f"{rvfigs.QUANTITIES.get(fig['quantity'], '')} against distance from the track centre",
        "axle_load": f"{rvfigs.QUANTITIES.get(fig['quantity'], '')} divided by each train's average axle load "
        "(Table 7-8, per 100 kN) against distance",
        "profiles": "The rail unevenness profiles of the study's classes as the response synthesises them "
        "(same seed, wavelength band and components), over the rail the first wheel rolls over",
    }[fig["kind"]]
    where = f" at {fig['distance_m']:g} m from the track centre" if fig["distance_m"] is not None else ""
    dirs = ", ".join(rvfigs.DIRECTION_NAMES[d] for d in fig["directions"])
    thesis = (
        f"It reproduces thesis Figure {fig['thesis']} ({fig['title']})."
        if fig["thesis"]
        else "The thesis draws no such figure; it shows the study's detail receivers (detail_receivers_m)."
    )
    measured = measured_inputs(study, cases[0]) if fig["measured"] else []
    over = (
        f" The measured record ({', '.join(measured)}, config ``validation.{rvfigs.validation_site(study)}"
        ".measured``) is drawn black dashed and the difference in dB is in the CSV."
        if measured
        else (
            " No measured record is configured (``validation."
            f"{rvfigs.validation_site(study)}.measured``): the prediction only."
            if fig["measured"]
            else ""
        )
    )
    return (
        f"{what}{where}; {dirs}; cases {', '.join(labels[c] for c in cases)}. {thesis}{over}\n\n"
        f"Made from config ``studies.{study}`` (Sec. {sdef['section']}: {sdef['description']}) "
        f"with preset ``{config['preset']}``: the model resolves 0-{resolved_band_hz():g} Hz "
        "(``ground_mesh.f_max_hz.track_ground_coupling``). Data: ``results/figures/"
        f"{fig['stem']}.csv``."
    )


def figure_category(wc):
    sec = config["studies"][FIGURE_SPECS[wc.figure]["study"]]["section"]
    return "Validation (Ch. 6)" if sec.startswith("6") else "Parametric studies (Ch. 7, 8)"


def figures_of(study):
    """Every file the figure rules of figures.smk make for a study (railvib.figlist): each
    figure's PNG, PDF and CSV, and a validation study's difference table. The plan's
    study files (its target, `figures`, `all`) include them; the distance figures of
    studies.smk (plot_<study>) are not among them."""
    return rvfigs.study_files(config, study)
