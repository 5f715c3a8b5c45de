# Track-ground coupling, IRFs, the train passage and its indicators (Sec. 5.4-5.6, 2.5).
# A system is keyed by its ground and track files and the coupling settings, a run by
# its system, train, speed, unevenness, time and contact (railvib.plan).


rule couple_track:
    """Sec. 5.4, Figure 5-13: the damped track coupled to the damped, absorbing ground
    in modal state coordinates: rigid ties at the constraint lattice (displacement and
    velocity rows), or, with ground_mesh.track_ground_ties = all, ties at every ground
    surface DOF under the track through both sides' residual flexibility (from
    rail_statics)."""
    input:
        unpack(couple_track_inputs),
    output:
        "results/system/{system}/coupled.h5",
    log:
        "logs/couple_track/{system}.log",
    params:
        section=section_couple_track,
        expect=expected_inputs,
        f_max_hz=lambda wc: system_entry(wc.system)["f_max_hz"],
        constraint_spacing_m=lambda wc: system_entry(wc.system)["constraint_spacing_m"],
        ties=lambda wc: system_entry(wc.system).get("track_ground_ties", "lattice"),
        code=STAGE_CODE["couple_track"],
    threads: stage_threads("couple_track")
    resources:
        **stage_resources("couple_track"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/couple_track.py"


rule rail_statics:
    """Not a thesis step: the static flexibility of the rail nodes of the full FE track
    on the full ground, tied at every ground surface DOF under the track
    (railvib.statics); the irf subtracts what the coupled modes carry and adds the rest
    to the rail as a quasi-static term."""
    input:
        unpack(rail_statics_inputs),
    output:
        "results/system/{system}/rail_statics.h5",
    log:
        "logs/rail_statics/{system}.log",
    params:
        section=section_rail_statics,
        expect=expected_inputs,
        inputs=lambda wc: track_entry(system_track(wc.system))["inputs"],
        code=STAGE_CODE["rail_statics"],
    resources:
        **stage_resources("rail_statics"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/rail_statics.py"


rule irf:
    """Sec. 5.5: impulse response functions between the rail nodes (vertical) and from
    the rail nodes to the receivers (x, y, z), in modal form; sampled IRFs plotted."""
    input:
        unpack(irf_inputs),
    output:
        irf="results/system/{system}/irf.h5",
        fig=report("results/system/{system}/irf.png", caption="../report/irf.rst", category="IRFs (Sec. 5.5)"),
    log:
        "logs/irf/{system}.log",
    params:
        section=section_irf,
        expect=expected_inputs,
        code=STAGE_CODE["irf"],
    resources:
        **stage_resources("irf"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/irf.py"


rule response:
    """Sec. 5.6: the train rolls over the uneven rail (Hertz contact, implicit per
    sub-step); rail, wheel and ground responses advanced exactly in modal coordinates.
    Gated on its health (config response_health): fails on an unresolved contact,
    flags resolved contact loss."""
    input:
        lambda wc: f"results/system/{run_entry(wc.run)['system']}/irf.h5",
    output:
        "results/response/{run}.h5",
    log:
        "logs/response/{run}.log",
    params:
        section=section_response,
        expect=expected_inputs,
        run=lambda wc: run_entry(wc.run),
        health=config["response_health"],
        cases=run_cases,
        code=STAGE_CODE["response"],
    wildcard_constraints:
        run=r"r[0-9a-f]{10}",
    resources:
        **stage_resources("response"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/response.py"


rule indicators:
    """Sec. 2.5: PPV, KB_F,max and VdB of every receiver and direction."""
    input:
        "results/response/{run}.h5",
    output:
        "results/response/{run}_indicators.csv",
    log:
        "logs/indicators/{run}.log",
    params:
        expect=expected_inputs,
        settings=config["indicators"],
        distances_m=config["receivers"]["distances_m"],
        passage=lambda wc: rvconfig.passage(config, run_entry(wc.run)),
        code=STAGE_CODE["indicators"],
    wildcard_constraints:
        run=r"r[0-9a-f]{10}",
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/indicators.py"
