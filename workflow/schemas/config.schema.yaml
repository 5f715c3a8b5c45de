$schema: "https://json-schema.org/draft/2020-12/schema"
title: railvib configuration
description: >
  Configuration of railvib, an implementation of the thesis "Prediction of ground
  borne vibrations due to railway traffic". SI units throughout, the unit in every
  key name. Cross-field checks that JSON Schema cannot express (mesh resolution
  against the softest layer, study overrides against the tables, train names,
  trench geometry) are in railvib.config.validate_config. No defaults are set here
  (snakemake.utils.validate would insert them into the config).
type: object
additionalProperties: false
required:
  - preset
  - mesh_study
  - ground_mesh
  - track_mesh
  - solver
  - time
  - frequency_limits_hz
  - receivers
  - boundaries
  - soils
  - tracks
  - trenches
  - unevenness
  - contact
  - response_health
  - indicators
  - trains
  - reference
  - studies

$defs:
  label:
    type: string
    pattern: "^[a-z][a-z0-9_]*$"
    description: lowercase identifier (used as a Snakemake wildcard and file name part)
  positive:
    type: number
    exclusiveMinimum: 0
    description: a number > 0
  non_negative:
    type: number
    minimum: 0
    description: a number >= 0
  frequency_hz:
    type: number
    exclusiveMinimum: 0
    maximum: 10000
    description: frequency in Hz, > 0
  youngs_modulus_pa:
    type: number
    exclusiveMinimum: 0
    description: "Young's modulus in Pa, > 0 (write 1.5e+8, not 1.5e8)"
  poisson_ratio:
    type: number
    minimum: 0
    exclusiveMaximum: 0.5
    description: "Poisson's ratio, 0 <= nu < 0.5"
  density_kg_m3:
    type: number
    exclusiveMinimum: 0
    description: density in kg/m3, > 0
  rayleigh_beta_s:
    type: number
    minimum: 0
    maximum: 0.1
    description: "Rayleigh stiffness-proportional damping coefficient beta in s (C = alpha M + beta K, Eq. 74), 0 <= beta <= 0.1; the thesis' 'damping ratio (s)'"
  rayleigh_alpha_1_s:
    type: number
    minimum: 0
    description: "Rayleigh mass-proportional damping coefficient alpha in 1/s, >= 0 (the thesis uses beta damping only, Sec. 3.5.2)"
  length_m:
    type: number
    exclusiveMinimum: 0
    description: length in m, > 0
  cell_count:
    type: integer
    minimum: 5
    maximum: 1000
    description: "cells through a layer's thickness, integer >= 5 (the one-sided boundary stencils, Eqs. 199-202, need 5 points)"
  unevenness_class:
    type: integer
    minimum: 1
    maximum: 6
    description: "rail unevenness track class 1 (poorest) ... 6 (best), Sec. 2.2 / 7.3.1"
  figure:
    type: string
    pattern: "^[0-9]+-[0-9]+$"
    description: thesis figure number, e.g. "7-27"

  material:
    type: object
    required: [youngs_modulus_pa, poisson_ratio, density_kg_m3]
    properties:
      youngs_modulus_pa: {$ref: "#/$defs/youngs_modulus_pa"}
      poisson_ratio: {$ref: "#/$defs/poisson_ratio"}
      density_kg_m3: {$ref: "#/$defs/density_kg_m3"}

  soil_layer:
    type: object
    description: one horizontal soil layer (Tables 6-1, 6-5, 7-3)
    additionalProperties: false
    required: [thickness_m, youngs_modulus_pa, poisson_ratio, density_kg_m3, rayleigh_beta_s]
    properties:
      name: {$ref: "#/$defs/label"}
      thickness_m:
        type: number
        exclusiveMinimum: 0
        maximum: 1000
        description: layer thickness in m, > 0
      youngs_modulus_pa: {$ref: "#/$defs/youngs_modulus_pa"}
      poisson_ratio: {$ref: "#/$defs/poisson_ratio"}
      density_kg_m3: {$ref: "#/$defs/density_kg_m3"}
      rayleigh_beta_s: {$ref: "#/$defs/rayleigh_beta_s"}

  soil:
    type: object
    additionalProperties: false
    required: [source, rayleigh_alpha_1_s, layers]
    properties:
      source: {type: string, description: thesis table the values come from}
      description: {type: string}
      rayleigh_alpha_1_s: {$ref: "#/$defs/rayleigh_alpha_1_s"}
      layers:
        type: array
        minItems: 1
        items: {$ref: "#/$defs/soil_layer"}
        description: layers from the ground surface down
      original_profile:
        type: array
        description: measured profile the layers approximate (Tables 6-1, 6-5, left half)
        items:
          type: object
          additionalProperties: false
          required: [thickness_m, shear_wave_speed_m_s, p_wave_speed_m_s]
          properties:
            thickness_m:
              type: [number, "null"]
              exclusiveMinimum: 0
              description: sub-layer thickness in m (> 0), null for the half space
            shear_wave_speed_m_s: {$ref: "#/$defs/positive"}
            p_wave_speed_m_s: {$ref: "#/$defs/positive"}

  pad:
    type: object
    description: resilient element (rail pad, under sleeper pad, under ballast mat; Tables 6-2, 7-2, 7-10, 8-1, 8-2)
    additionalProperties: false
    required: [stiffness_n_m, damping_n_s_m, thickness_m]
    properties:
      stiffness_n_m: {type: number, exclusiveMinimum: 0, description: "stiffness in N/m, > 0"}
      damping_n_s_m: {type: number, minimum: 0, description: "viscous damping in N s/m, >= 0"}
      thickness_m: {type: number, exclusiveMinimum: 0, maximum: 0.5, description: "thickness in m, 0 < t <= 0.5"}

  trapezoid_layer:
    type: object
    description: track substructure layer of trapezoidal cross-section (Tables 6-2/6-3, 7-1/7-2)
    additionalProperties: false
    required: [height_m, top_width_m, bottom_width_m, youngs_modulus_pa, poisson_ratio, density_kg_m3]
    properties:
      height_m: {$ref: "#/$defs/length_m"}
      top_width_m: {$ref: "#/$defs/length_m"}
      bottom_width_m: {$ref: "#/$defs/length_m"}
      youngs_modulus_pa: {$ref: "#/$defs/youngs_modulus_pa"}
      poisson_ratio: {$ref: "#/$defs/poisson_ratio"}
      density_kg_m3: {$ref: "#/$defs/density_kg_m3"}

  rail_section:
    type: object
    additionalProperties: false
    required: [area_m2, second_moment_m4]
    properties:
      area_m2: {type: number, exclusiveMinimum: 0, maximum: 0.1, description: "rail cross-section area in m2 (76.70 cm2 = 7.670e-3 m2)"}
      second_moment_m4: {type: number, exclusiveMinimum: 0, maximum: 0.01, description: "second moment of area for vertical bending in m4 (3038.3 cm4 = 3.0383e-5 m4)"}

  track_layout:
    type: object
    description: complete ballasted track (Sec. 5.3)
    additionalProperties: false
    required: [source, gauge_m, rayleigh_alpha_1_s, rayleigh_beta_s, rail, rail_pad, sleeper, ballast, subballast, subgrade]
    properties:
      source: {type: string}
      description: {type: string}
      gauge_m: {type: number, minimum: 0.5, maximum: 2.0, description: "track gauge in m (1.435 m standard, Sec. 2.3)"}
      rayleigh_alpha_1_s: {$ref: "#/$defs/rayleigh_alpha_1_s"}
      rayleigh_beta_s: {$ref: "#/$defs/rayleigh_beta_s"}
      rail:
        type: object
        additionalProperties: false
        required: [profile, area_m2, second_moment_m4, youngs_modulus_pa, poisson_ratio, density_kg_m3]
        properties:
          profile: {$ref: "#/$defs/label"}
          area_m2: {type: number, exclusiveMinimum: 0, maximum: 0.1, description: "rail cross-section area in m2"}
          second_moment_m4: {type: number, exclusiveMinimum: 0, maximum: 0.01, description: "second moment of area in m4"}
          youngs_modulus_pa: {$ref: "#/$defs/youngs_modulus_pa"}
          poisson_ratio: {$ref: "#/$defs/poisson_ratio"}
          density_kg_m3: {$ref: "#/$defs/density_kg_m3"}
      rail_pad: {$ref: "#/$defs/pad"}
      sleeper:
        type: object
        additionalProperties: false
        required: [height_m, width_m, length_m, spacing_m, youngs_modulus_pa, poisson_ratio, density_kg_m3]
        properties:
          height_m: {$ref: "#/$defs/length_m"}
          width_m: {type: number, exclusiveMinimum: 0, description: "sleeper extent across the track (x) in m"}
          length_m: {type: number, exclusiveMinimum: 0, description: "sleeper extent along the track (y) in m"}
          spacing_m: {type: number, exclusiveMinimum: 0, maximum: 2.0, description: "sleeper spacing in m, 0 < s <= 2"}
          youngs_modulus_pa: {$ref: "#/$defs/youngs_modulus_pa"}
          poisson_ratio: {$ref: "#/$defs/poisson_ratio"}
          density_kg_m3: {$ref: "#/$defs/density_kg_m3"}
      ballast: {$ref: "#/$defs/trapezoid_layer"}
      subballast: {$ref: "#/$defs/trapezoid_layer"}
      subgrade: {$ref: "#/$defs/trapezoid_layer"}

  modulus_only:
    type: object
    additionalProperties: false
    required: [youngs_modulus_pa]
    properties:
      youngs_modulus_pa: {$ref: "#/$defs/youngs_modulus_pa"}

  embankment:
    type: object
    description: embankment below the subgrade (Table 7-12, Sec. 7.3.6)
    additionalProperties: false
    required: [youngs_modulus_pa, poisson_ratio, density_kg_m3, height_m, top_width_m, bottom_width_m, slope_deg]
    properties:
      youngs_modulus_pa: {$ref: "#/$defs/youngs_modulus_pa"}
      poisson_ratio: {$ref: "#/$defs/poisson_ratio"}
      density_kg_m3: {$ref: "#/$defs/density_kg_m3"}
      height_m: {$ref: "#/$defs/length_m"}
      top_width_m: {$ref: "#/$defs/length_m"}
      bottom_width_m: {$ref: "#/$defs/length_m"}
      slope_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90, description: "slope angle to the ground surface in degrees, 0 < angle < 90"}

  catalogue:
    type: object
    minProperties: 1
    propertyNames: {$ref: "#/$defs/label"}

  soil_property_scale:
    type: object
    additionalProperties: false
    description: factors applied to a property of every layer of the case's soil (e.g. Table 7-13)
    properties:
      thickness_m: {$ref: "#/$defs/positive"}
      youngs_modulus_pa: {$ref: "#/$defs/positive"}
      density_kg_m3: {$ref: "#/$defs/positive"}
      rayleigh_beta_s: {$ref: "#/$defs/non_negative"}

  soil_property_set:
    type: object
    additionalProperties: false
    description: values set on every layer of the case's soil (Sec. 7.4.2-7.4.4)
    properties:
      thickness_m: {$ref: "#/$defs/length_m"}
      youngs_modulus_pa: {$ref: "#/$defs/youngs_modulus_pa"}
      poisson_ratio: {$ref: "#/$defs/poisson_ratio"}
      density_kg_m3: {$ref: "#/$defs/density_kg_m3"}
      rayleigh_beta_s: {$ref: "#/$defs/rayleigh_beta_s"}

  nullable_label:
    type: [string, "null"]
    pattern: "^[a-z][a-z0-9_]*$"
    description: name of a table entry (a lowercase identifier), or null

  case_settings:
    type: object
    description: >
      Settings of one case (Sec. 7.1 reference, or a study case's overrides of it).
      Selections name entries of the tables (soils, tracks.*, trenches); null means
      "as in the selected track layout" / none.
    additionalProperties: false
    properties:
      train:
        $ref: "#/$defs/label"
        description: "train name: thalys | eurostar | ice | freight | tram (checked by validate_config)"
      speed_km_h:
        type: number
        exclusiveMinimum: 0
        maximum: 500
        description: train speed in km/h, 0 < v <= 500 (Sec. 7.2.2)
      unevenness_class: {$ref: "#/$defs/unevenness_class"}
      soil: {$ref: "#/$defs/label", description: "a key of soils"}
      soil_scale: {$ref: "#/$defs/soil_property_scale"}
      soil_set: {$ref: "#/$defs/soil_property_set"}
      track: {$ref: "#/$defs/label", description: "a key of tracks.layouts"}
      rail_profile: {$ref: "#/$defs/nullable_label", description: "a key of tracks.rail_profiles (Table 7-9) or null"}
      rail_pad: {$ref: "#/$defs/nullable_label", description: "a key of tracks.rail_pads (Table 7-10) or null"}
      sleeper_spacing_m:
        type: [number, "null"]
        exclusiveMinimum: 0
        maximum: 2.0
        description: sleeper spacing in m (Sec. 7.3.4), or null for the layout's
      substructure: {$ref: "#/$defs/nullable_label", description: "a key of tracks.substructure_moduli (Table 7-11) or null"}
      embankment: {$ref: "#/$defs/nullable_label", description: "a key of tracks.embankments (Table 7-12) or null (at grade)"}
      under_sleeper_pad: {$ref: "#/$defs/nullable_label", description: "a key of tracks.under_sleeper_pads (Table 8-1) or null"}
      under_ballast_mat: {$ref: "#/$defs/nullable_label", description: "a key of tracks.under_ballast_mats (Table 8-2) or null"}
      trench: {$ref: "#/$defs/nullable_label", description: "a key of trenches (Sec. 8.3) or null"}

  measured_paths:
    oneOf:
      - {type: "null"}
      - {type: string, minLength: 1}
      - {type: array, items: {type: string, minLength: 1}}
    description: a CSV file of measurements, or a list of them (layouts in railvib/figures.py)

  validation_site:
    type: object
    additionalProperties: false
    properties:
      measured:
        description: >
          the site's measured records: a path or a list of paths (every case of the site), or a
          mapping case -> path or list (time history: time_s,<direction>_<distance>m_m_s,...;
          levels: distance_m,direction,[ppv_m_s],[kbfmax_m_s],[vdb_db],[rms_m_s]); null: none
        oneOf:
          - {$ref: "#/$defs/measured_paths"}
          - type: object
            propertyNames: {$ref: "#/$defs/label"}
            additionalProperties: {$ref: "#/$defs/measured_paths"}

  study:
    type: object
    additionalProperties: false
    required: [section, figures, description, cases]
    properties:
      section:
        type: string
        pattern: "^[0-9]+(\\.[0-9]+)*$"
        description: thesis section, a quoted string such as "7.4.1"
      figures:
        type: array
        items: {$ref: "#/$defs/figure"}
      description: {type: string}
      reference_case: {$ref: "#/$defs/label", description: "the case label that reproduces the reference"}
      detail_receivers_m:
        type: array
        items: {$ref: "#/$defs/positive"}
        description: receiver distances (m) whose time histories / spectra the study's figures show
      cases_from:
        enum: [mesh_study]
        description: the cases are generated from this resolution section (mesh_size study)
      cases:
        type: object
        propertyNames: {$ref: "#/$defs/label"}
        additionalProperties: {$ref: "#/$defs/case_settings"}
        description: case label -> overrides of `reference`

properties:
  preset:
    $ref: "#/$defs/label"
    description: name of the resolution preset (default, thesis)

  mesh_study:
    type: object
    description: Sec. 4.6 mesh-size comparison of one free soil block (Figures 4-5, 4-6)
    additionalProperties: false
    required: [size_m, youngs_modulus_pa, poisson_ratio, density_kg_m3, spacings_m, nz_cells, f_max_hz]
    properties:
      size_m:
        type: array
        minItems: 3
        maxItems: 3
        items: {$ref: "#/$defs/length_m"}
        description: "[lx, ly, lz] in m (thesis 25.0 x 50.05 x 2.0)"
      youngs_modulus_pa: {$ref: "#/$defs/youngs_modulus_pa"}
      poisson_ratio: {$ref: "#/$defs/poisson_ratio"}
      density_kg_m3: {$ref: "#/$defs/density_kg_m3"}
      spacings_m:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/length_m"}
        description: in-plane (x and y) mesh sizes in m (thesis 0.5 ... 2.0)
      nz_cells: {$ref: "#/$defs/cell_count"}
      f_max_hz: {$ref: "#/$defs/frequency_hz"}

  ground_mesh:
    type: object
    description: FD grid of the ground block used by the chain (Sec. 5.4, 5.7)
    additionalProperties: false
    required: [size_x_m, size_y_m, spacing_m, nz_cells_per_layer, f_max_hz]
    properties:
      size_x_m: {type: number, exclusiveMinimum: 0, description: "lateral extent from the symmetry plane in m (thesis 25)"}
      size_y_m: {type: number, exclusiveMinimum: 0, description: "extent along the track in m (thesis 50.05)"}
      spacing_m: {type: number, exclusiveMinimum: 0, description: "in-plane node spacing in m (thesis 0.65)"}
      trench_spacing_x_m: {type: number, exclusiveMinimum: 0, description: "lateral (x) node spacing in m of every ground of a study with a trench case (Sec. 8.3): the trench's edges must be nodes of it and each layer-1 block at least 8 cells wide; absent = spacing_m"}
      nz_cells_per_layer: {$ref: "#/$defs/cell_count"}
      enrichment: {type: boolean, description: "enrich the layer modes with residual-flexibility vectors at the constraint lattice (railvib.enrich); the coupled ground then keeps every mode until fixing"}
      constraint_spacing_m: {type: [number, "null"], exclusiveMinimum: 0, description: "spacing in m of the reduced set of constraint points for coupling and fixing (Sec. 3.10) and of the track-ground coupling; null = every face point"}
      fd_scheme: {enum: [sbp4, w-afda], default: w-afda, description: "finite-difference scheme of the layers: sbp4 (symmetric staggered SBP energy form, conservative and reciprocal) or w-afda (the thesis' scheme, Sec. 4.4)"}
      ground_constraint_points: {enum: [all, lattice], default: lattice, description: "where the layers are coupled and the ground fixed: all = every face point (the layered ground then equals the single block), lattice = the constraint_spacing_m lattice (Sec. 3.10)"}
      track_ground_ties: {enum: [all, lattice], default: lattice, description: "where the track is tied to the ground: all = every ground surface DOF under the track, each side moving by the residual flexibility of its truncated modes (needs ground_constraint_points = all and fd_scheme = sbp4: the full ground statics); lattice = rigid ties at the constraint_spacing_m lattice (Sec. 3.10)"}
      min_points_per_wavelength:
        type: number
        exclusiveMinimum: 0
        description: "grid points per shear wavelength required at the mode cut-offs (validate_config; 2.0 if absent)"
      f_max_hz:
        type: object
        additionalProperties: false
        required: [layer_1, other_layers, ground_coupling, ground_fixing, track_ground_coupling]
        description: mode cut-offs (Sec. 5.7)
        properties:
          layer_1: {$ref: "#/$defs/frequency_hz"}
          other_layers: {$ref: "#/$defs/frequency_hz"}
          ground_coupling: {$ref: "#/$defs/frequency_hz"}
          ground_fixing: {$ref: "#/$defs/frequency_hz"}
          track_ground_coupling: {$ref: "#/$defs/frequency_hz"}

  track_mesh:
    type: object
    description: FE track model resolution (Sec. 5.3)
    additionalProperties: false
    required: [element_size_m, f_max_hz]
    properties:
      element_size_m: {type: number, exclusiveMinimum: 0, maximum: 1.0, description: "target element size in m (thesis 0.10)"}
      embankment_element_size_m: {type: number, exclusiveMinimum: 0, maximum: 1.0, description: "element size of the embankment block (Table 7-12) in m; default element_size_m"}
      f_max_hz: {$ref: "#/$defs/frequency_hz"}

  solver:
    type: object
    description: eigen-solver settings of the layer eigen-analysis (railvib.soil.layer_modes)
    additionalProperties: false
    properties:
      method: {enum: [auto, dense, slices], description: "dense LAPACK per symmetry class, shift-invert spectrum slicing, or by class size"}
      dense_limit: {type: integer, minimum: 10, description: "largest symmetry class solved densely (DOFs)"}
      slice_modes: {type: integer, minimum: 10, maximum: 2000, description: "eigenvalues per shift-invert slice"}
      threads: {type: integer, minimum: 1, description: "cores of an eigen-solver job (default: all given to snakemake)"}

  time:
    type: object
    description: Sec. 5.6 time integration
    additionalProperties: false
    required: [step_s, duration_s]
    properties:
      step_s: {type: number, exclusiveMinimum: 0, maximum: 0.01, description: "time step in s (thesis 5.0e-4)"}
      duration_s: {type: number, exclusiveMinimum: 0, maximum: 600, description: "duration in s (thesis 9)"}
      max_response_memory_mb: {type: number, exclusiveMinimum: 0, description: "memory the response's time histories may take, MB (default 4000); a run needing more is refused before work"}

  frequency_limits_hz:
    type: object
    description: the thesis' own frequency limits (Sec. 5.6, 5.7)
    additionalProperties: false
    required: [layer_1, other_layers, ground_coupling, ground_fixing, track_ground_coupling, track, analysis_band]
    properties:
      layer_1: {$ref: "#/$defs/frequency_hz"}
      other_layers: {$ref: "#/$defs/frequency_hz"}
      ground_coupling: {$ref: "#/$defs/frequency_hz"}
      ground_fixing: {$ref: "#/$defs/frequency_hz"}
      track_ground_coupling: {$ref: "#/$defs/frequency_hz"}
      track: {$ref: "#/$defs/frequency_hz"}
      analysis_band: {$ref: "#/$defs/frequency_hz"}

  receivers:
    type: object
    description: ground-surface receivers (Ch. 6, 7)
    additionalProperties: false
    required: [distances_m, y_fraction, components]
    properties:
      distances_m:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/positive"}
        description: distances from the track centre in m (Ch. 7 5 ... 21 m)
      y_fraction: {type: number, minimum: 0, maximum: 1, description: "position along the model as a fraction of its length"}
      components:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [x, y, z]}

  boundaries:
    type: object
    description: boundary conditions (Sec. 5.3, 5.4)
    additionalProperties: false
    required: [ground, track]
    properties:
      ground:
        type: object
        additionalProperties: false
        required: [x_min, x_max, y_min, y_max, z_top, z_bottom]
        properties:
          x_min: {enum: [symmetry, free, fixed, viscous]}
          x_max: {enum: [symmetry, free, fixed, viscous]}
          y_min: {enum: [symmetry, free, fixed, viscous]}
          y_max: {enum: [symmetry, free, fixed, viscous]}
          z_top: {enum: [free]}
          z_bottom: {enum: [free, fixed, viscous]}
      track:
        type: object
        additionalProperties: false
        properties:
          x_min: {enum: [symmetry, free, fixed]}
          y_min: {enum: [free, fixed]}
          y_max: {enum: [free, fixed]}

  soils:
    type: object
    minProperties: 1
    required: [reference]
    propertyNames: {$ref: "#/$defs/label"}
    additionalProperties: {$ref: "#/$defs/soil"}
    description: layered grounds (Tables 6-1, 6-5, 7-3)

  tracks:
    type: object
    additionalProperties: false
    required: [layouts, rail_profiles, rail_pads, substructure_moduli, embankments, under_sleeper_pads, under_ballast_mats]
    properties:
      layouts:
        $ref: "#/$defs/catalogue"
        required: [reference]
        additionalProperties: {$ref: "#/$defs/track_layout"}
        description: complete tracks (Tables 6-2/6-3, 7-1/7-2)
      rail_profiles:
        $ref: "#/$defs/catalogue"
        additionalProperties: {$ref: "#/$defs/rail_section"}
        description: Table 7-9
      rail_pads:
        $ref: "#/$defs/catalogue"
        additionalProperties: {$ref: "#/$defs/pad"}
        description: Table 7-10
      substructure_moduli:
        $ref: "#/$defs/catalogue"
        description: Table 7-11
        additionalProperties:
          type: object
          additionalProperties: false
          minProperties: 1
          properties:
            ballast: {$ref: "#/$defs/modulus_only"}
            subballast: {$ref: "#/$defs/modulus_only"}
            subgrade: {$ref: "#/$defs/modulus_only"}
      embankments:
        $ref: "#/$defs/catalogue"
        additionalProperties: {$ref: "#/$defs/embankment"}
        description: Table 7-12
      under_sleeper_pads:
        $ref: "#/$defs/catalogue"
        additionalProperties: {$ref: "#/$defs/pad"}
        description: Table 8-1 (per sleeper)
      under_ballast_mats:
        $ref: "#/$defs/catalogue"
        additionalProperties: {$ref: "#/$defs/pad"}
        description: Table 8-2 (total over the ballast/subballast interface)

  trenches:
    type: object
    propertyNames: {$ref: "#/$defs/label"}
    description: open trenches (Sec. 8.3)
    additionalProperties:
      type: object
      additionalProperties: false
      required: [centre_distance_m, depth_m, width_m]
      properties:
        centre_distance_m: {type: number, exclusiveMinimum: 0, description: "distance of the trench centre from the track centre in m"}
        depth_m: {$ref: "#/$defs/length_m"}
        width_m: {$ref: "#/$defs/length_m"}
        thesis_block_widths_m:
          type: array
          minItems: 2
          maxItems: 2
          items: {$ref: "#/$defs/positive"}
          description: lateral widths (m) of the two layer-1 blocks either side of the trench in the thesis' 25 m ground

  unevenness:
    type: object
    description: rail unevenness (Sec. 2.2; FRA class values, docs/train_and_rail.md)
    additionalProperties: false
    required: [psd_form, k, omega_c_rad_per_m, classes, wavelength_min_m, wavelength_max_m, n_components, seed]
    properties:
      psd_form: {enum: [fra_two_parameter]}
      k: {$ref: "#/$defs/positive"}
      omega_c_rad_per_m: {$ref: "#/$defs/positive"}
      classes:
        type: object
        additionalProperties: false
        required: [class_1, class_2, class_3, class_4, class_5, class_6]
        patternProperties:
          "^class_[1-6]$":
            type: object
            additionalProperties: false
            required: [a_v_m2_rad_per_m]
            properties:
              a_v_m2_rad_per_m: {type: number, exclusiveMinimum: 0, maximum: 0.01, description: "FRA roughness A_v in m2 rad/m (cm2 rad/m x 1e-4)"}
      wavelength_min_m: {$ref: "#/$defs/length_m"}
      wavelength_max_m: {$ref: "#/$defs/length_m"}
      n_components: {type: integer, minimum: 1}
      seed: {type: integer, minimum: 0}

  contact:
    type: object
    description: Hertzian wheel-rail contact (Sec. 5.2)
    additionalProperties: false
    required: [hertz_constant_n_m1_5, wheel_radius_m, gravity_m_s2]
    properties:
      hertz_constant_n_m1_5: {type: number, exclusiveMinimum: 0, description: "k_H in N/m^1.5 (about 1e+11)"}
      wheel_radius_m: {$ref: "#/$defs/length_m"}
      gravity_m_s2: {$ref: "#/$defs/positive"}

  response_health:
    type: object
    description: >
      Limits of the response stage's health gates (railvib.response.check_health): the
      sub-step resolution of the Hertz contact, and the contact-loss fraction and peak
      contact force beyond which a passage is repeated at twice the sub-steps and
      flagged as resolved contact loss, or fails.
    additionalProperties: false
    required: [substep_omega_h, max_contact_omega_h, max_contact_loss_fraction, max_peak_to_static, max_confirm_change]
    properties:
      substep_omega_h:
        type: number
        exclusiveMinimum: 0
        maximum: 1.0
        description: "omega h of the stiffest wheel's Hertz resonance (rigid rail) the sub-steps are chosen for, 0 < x <= 1 (e.g. 0.25)"
      max_contact_omega_h:
        type: number
        exclusiveMinimum: 0
        maximum: 2.0
        description: "largest omega h of the sub-step at the largest contact force, 0 < x <= 2 and above substep_omega_h (e.g. 0.5)"
      max_contact_loss_fraction:
        type: number
        exclusiveMinimum: 0
        maximum: 1.0
        description: "fraction of the wheel samples without contact above which a passage is a contact-loss case, 0 < x <= 1 (e.g. 0.001)"
      max_peak_to_static:
        type: number
        exclusiveMinimum: 1.0
        description: "largest contact force over the static wheel load above which a passage is an impact case, > 1 (e.g. 3)"
      max_confirm_change:
        type: number
        exclusiveMinimum: 0
        maximum: 1.0
        description: "largest relative change of the contact-loss fraction on the model and of the mean vertical PPV at twice the sub-steps for a flagged case, 0 < x <= 1 (e.g. 0.1)"

  indicators:
    type: object
    description: vibration indicators (Sec. 2.5)
    additionalProperties: false
    required: [kb_f, vdb, vdv]
    properties:
      kb_f:
        type: object
        additionalProperties: false
        required: [highpass_f0_hz, tau_s, lowpass_order, lowpass_hz]
        properties:
          highpass_f0_hz: {$ref: "#/$defs/frequency_hz"}
          tau_s: {$ref: "#/$defs/positive"}
          lowpass_order: {type: integer, minimum: 1, maximum: 12}
          lowpass_hz: {$ref: "#/$defs/frequency_hz"}
      vdb:
        type: object
        additionalProperties: false
        required: [v_ref_m_s, averaging_s, third_octave_min_hz, third_octave_max_hz]
        properties:
          v_ref_m_s: {$ref: "#/$defs/positive"}
          averaging_s: {$ref: "#/$defs/positive"}
          third_octave_min_hz: {$ref: "#/$defs/frequency_hz"}
          third_octave_max_hz: {$ref: "#/$defs/frequency_hz"}
      vdv:
        type: object
        additionalProperties: false
        required: [weighting]
        properties:
          weighting: {enum: [wb, wk, wd]}

  trains:
    type: object
    propertyNames: {$ref: "#/$defs/label"}
    description: train database, filled from railvib/data/trains.yaml (Tables 6-4, 7-4 ... 7-8); free-form here

  reference:
    $ref: "#/$defs/case_settings"
    description: the reference case of the parametric study (Sec. 7.1)
    required: [train, speed_km_h, unevenness_class, soil, soil_scale, soil_set, track,
               rail_profile, rail_pad, sleeper_spacing_m, substructure, embankment,
               under_sleeper_pad, under_ballast_mat, trench]

  validation:
    type: object
    additionalProperties: false
    description: Chapter 6 validation sites (validation_<site> studies) and their measured records
    properties:
      leuze_2012: {$ref: "#/$defs/validation_site"}
      mevergnies_2005: {$ref: "#/$defs/validation_site"}

  studies:
    type: object
    description: study definitions of Ch. 4 (mesh size), 6 (validation), 7 (parametric) and 8 (mitigation)
    propertyNames:
      $ref: "#/$defs/label"
      description: "a study of railvib.studies.STUDIES (railvib.config checks the name: the list is kept there only)"
    additionalProperties: {$ref: "#/$defs/study"}
