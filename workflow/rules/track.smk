# The finite-element track of Sec. 5.3 (the thesis' ANSYS model) and its damping.
# A track is keyed by the config data that define it (railvib.plan), so a
# ground-only study never reruns these rules.


rule track_modes:
    """Undamped FE track modes up to track_mesh.f_max_hz: rail beam, rail pads,
    sleepers and trapezoidal ballast, subballast and subgrade (and USP/UBM/embankment
    when the case has them), fixed at y = 0 and y = L_y, symmetric about x = 0."""
    output:
        "results/track/{track}/modes.h5",
    log:
        "logs/track_modes/{track}.log",
    params:
        section=section_track_modes,
        expect=expected_inputs,
        inputs=lambda wc: track_entry(wc.track)["inputs"],
        f_max_hz=lambda wc: track_entry(wc.track)["f_max_hz"],
        code=STAGE_CODE["track_modes"],
    threads: stage_threads("track_modes")
    resources:
        **stage_resources("track_modes"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/track_modes.py"


rule damp_track:
    """Rayleigh damping of the track modes and the rail-pad dampers added by modal
    coupling (Sec. 5.3)."""
    input:
        "results/track/{track}/modes.h5",
    output:
        "results/track/{track}/damped_beta{beta}.h5",
    log:
        "logs/damp_track/{track}_beta{beta}.log",
    params:
        section=section_damp_track,
        expect=expected_inputs,
        inputs=lambda wc: track_entry(wc.track)["inputs"],
        beta_s=lambda wc: float(wc.beta),
        alpha_1_s=lambda wc: track_entry(wc.track)["alpha_1_s"],
        code=STAGE_CODE["damp_track"],
    resources:
        **stage_resources("damp_track"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/damp_track.py"


rule rail_flexibility:
    """Static flexibility of the rail nodes of the full FE track (one sparse LU): with
    the kept modes' part subtracted it is the residual (static) correction for the
    truncated track modes used by the response (railvib.track.modes)."""
    input:
        "results/track/{track}/modes.h5",
    output:
        "results/track/{track}/rail_flexibility.h5",
    log:
        "logs/rail_flexibility/{track}.log",
    params:
        section=section_rail_flexibility,
        expect=expected_inputs,
        inputs=lambda wc: track_entry(wc.track)["inputs"],
        code=STAGE_CODE["rail_flexibility"],
    resources:
        **stage_resources("rail_flexibility"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/rail_flexibility.py"
