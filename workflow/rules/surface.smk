# A ground-only check: the surface response of any configured ground to a vertical
# point load, against the homogeneous half-space (Lamb's problem) when the soil is
# homogeneous. Not a thesis step; it lets a user check a soil model on its own.


rule surface_irf:
    """Surface velocity IRFs, Ricker response and receptance of the absorbing ground
    from a vertical point load at (0.5 m, L_y / 2) to receivers along x
    (railvib.surface); with Pekeris' / the wavenumber-integral half-space response
    overlaid for a homogeneous soil."""
    input:
        "results/ground/{ground}/absorbing_beta{beta}.h5",
    output:
        h5="results/ground/{ground}/surface_irf_beta{beta}.h5",
        fig=report(
            "results/figures/ground_{ground}_beta{beta}_surface_irf.png",
            caption="../report/surface_irf.rst",
            category="Ground",
        ),
    log:
        "logs/surface_irf/{ground}_beta{beta}.log",
    params:
        expect=expected_inputs,
        materials=ground_materials,
        source_xy_m=lambda wc: [0.5, config["receivers"]["y_fraction"] * config["ground_mesh"]["size_y_m"]],
        distances_m=[3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 11.0, 15.0, 21.0],
        step_s=config["time"]["step_s"],
        duration_s=0.5,
        ricker_hz=12.0,
        code=STAGE_CODE["surface_irf"],
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/surface_irf.py"


rule ground_surface_irf:
    """Target: the reference ground's surface response to a vertical point load."""
    input:
        ground_file("reference", "reference").replace("absorbing_beta", "surface_irf_beta"),
