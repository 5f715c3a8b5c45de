# The ground chain of Sec. 5.4 (Figures 5-8 to 5-12): layer modes scaled to each
# layer's material, layers coupled, boundaries fixed, Rayleigh damping, absorbing
# dampers. A ground is keyed by its layers and mesh (railvib.plan); beta
# enters only from damp_ground on, so a damping study reruns only the last two steps.


rule scale_layer:
    """Sec. 3.11: layer i of a ground from the base eigen-analysis of its geometry and
    Poisson's ratio, by exact material scaling (frequencies x sqrt(E_ratio/rho_ratio))."""
    input:
        lambda wc: layer_file(base_layer_id(wc.ground, int(wc.i) - 1)),
    output:
        "results/ground/{ground}/layer{i}.h5",
    log:
        "logs/scale_layer/{ground}_layer{i}.log",
    params:
        section=section_scale_layer,
        expect=expected_inputs,
        scaling=scale_params,
        code=STAGE_CODE["scale_layer"],
    resources:
        **stage_resources("scale_layer"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/scale_layer.py"


rule couple_ground:
    """Sec. 3.7, Figure 5-9: the layers coupled at their interfaces (a trench ground,
    Sec. 8.3: the two layer-1 blocks on layer 2, the trench faces free), free ground modes
    to ground_mesh.f_max_hz.ground_coupling (a result of its own: fix_ground imposes the
    coupling and fixing rows together on the layers, which equals fixing this set had
    it kept every mode). Kept on the surface, far side and bottom (ground.chain_dofs),
    like the fixed ground: the thesis layers' whole shapes would not fit in 24 GB."""
    input:
        ground_layers,
    output:
        "results/ground/{ground}/coupled.h5",
    log:
        "logs/couple_ground/{ground}.log",
    params:
        section=section_couple_ground,
        expect=expected_inputs,
        f_max_hz=config["ground_mesh"]["f_max_hz"]["ground_coupling"],
        constraint_spacing_m=ground_constraint_spacing(),
        interfaces=ground_interfaces,
        code=STAGE_CODE["couple_ground"],
    threads: stage_threads("couple_ground")
    resources:
        **stage_resources("couple_ground"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/couple_ground.py"


rule fix_ground:
    """Sec. 3.8, Figure 5-10: y = 0 and y = L_y fixed, u_x = 0 on the symmetry plane x = 0.
    Lattice layers: imposed with the interface coupling in one reduction of the layer
    modes (railvib.ground.fixed_ground). Held layers (ground_constraint_points: all):
    held at every point in the layers' FD problems, so the coupled ground's modes to
    the fixing cut-off (railvib.ground.fixed_from_held)."""
    input:
        fix_ground_input,
    output:
        "results/ground/{ground}/fixed.h5",
    log:
        "logs/fix_ground/{ground}.log",
    params:
        section=section_fix_ground,
        expect=expected_inputs,
        f_max_hz=config["ground_mesh"]["f_max_hz"]["ground_fixing"],
        size_y_m=config["ground_mesh"]["size_y_m"],
        constraint_spacing_m=ground_constraint_spacing(),
        held=ground_held(),
        code=STAGE_CODE["fix_ground"],
    wildcard_constraints:
        ground=FIXED_GROUNDS_RE,
    threads: stage_threads("fix_ground")
    resources:
        **stage_resources("fix_ground"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/fix_ground.py"


rule scale_ground:
    """Sec. 3.11 on the whole ground: a ground whose layers differ from its family's
    softest ground by one factor on every E and one on every rho is that fixed ground
    scaled (K -> a K, M -> b M: frequencies x sqrt(a/b), shapes / sqrt(b)), cut at the
    fixing band (railvib.ground.scaled_ground); its layers are not coupled or fixed."""
    input:
        scale_ground_input,
    output:
        "results/ground/{ground}/fixed.h5",
    log:
        "logs/scale_ground/{ground}.log",
    params:
        section=section_scale_ground,
        expect=expected_inputs,
        scaling=scale_ground_params,
        code=STAGE_CODE["scale_ground"],
    wildcard_constraints:
        ground=SCALED_GROUNDS_RE,
    resources:
        **stage_resources("scale_ground"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/scale_ground.py"


rule damp_ground:
    """Sec. 3.5, Figure 5-11: Rayleigh damping C = alpha M + beta K."""
    input:
        "results/ground/{ground}/fixed.h5",
    output:
        "results/ground/{ground}/damped_beta{beta}.h5",
    log:
        "logs/damp_ground/{ground}_beta{beta}.log",
    params:
        section=section_damp_ground,
        expect=expected_inputs,
        beta_s=lambda wc: float(wc.beta),
        alpha_1_s=lambda wc: ground_entry(wc.ground)["alpha_1_s"],
        code=STAGE_CODE["damp_ground"],
    resources:
        **stage_resources("damp_ground"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/damp_ground.py"


rule boundary_damp_ground:
    """Sec. 3.9, Figure 5-12: local (Lysmer) dampers on z = L_z and x = L_x; the
    receivers and the track-ground interface points are recorded as groups."""
    input:
        "results/ground/{ground}/damped_beta{beta}.h5",
    output:
        "results/ground/{ground}/absorbing_beta{beta}.h5",
    log:
        "logs/boundary_damp_ground/{ground}_beta{beta}.log",
    params:
        section=section_boundary_damp_ground,
        expect=expected_inputs,
        layers=ground_materials,
        size_x_m=config["ground_mesh"]["size_x_m"],
        size_y_m=config["ground_mesh"]["size_y_m"],
        spacing_m=ground_spacing,
        nz_cells=config["ground_mesh"]["nz_cells_per_layer"],
        receivers_xy_m=receiver_points(),
        track_half_width_m=track_footprint_half_width(),
        scheme=fd_scheme(),
        code=STAGE_CODE["boundary_damp_ground"],
    threads: stage_threads("boundary_damp_ground")
    resources:
        **stage_resources("boundary_damp_ground"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/boundary_damp_ground.py"


rule ground_statics:
    """Not a thesis step: the full (untruncated) ground's static flexibility at its
    surface DOFs under the track, every held SBP block joined at every point, by one
    banded Cholesky factorisation (railvib.statics). With the track's, it gives the
    static correction of the truncated track-ground modes at the rail."""
    output:
        "results/ground/{ground}/statics.h5",
    log:
        "logs/ground_statics/{ground}.log",
    params:
        section=section_ground_statics,
        expect=expected_inputs,
        blocks=ground_statics_blocks,
        track_half_width_m=track_footprint_half_width(),
        code=STAGE_CODE["ground_statics"],
    threads: stage_threads("ground_statics")
    resources:
        **stage_resources("ground_statics"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/ground_statics.py"
