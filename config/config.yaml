# =============================================================================
# railvib configuration -- DEFAULT preset (reduced resolution, minutes on 2 cores)
# =============================================================================
# Implements the thesis "Prediction of ground borne vibrations due to railway
# traffic"; where the thesis is unclear or cites data it does not print, the
# comment beside each key says what was used and why. Validated by workflow/schemas/config.schema.yaml
# plus the cross-field checks of railvib/config.py (railvib.config.validate_config).
#
# Units: SI throughout; every key carries its unit (thickness_m, youngs_modulus_pa,
# density_kg_m3, speed_km_h (the one non-SI unit, as the thesis states speeds),
# stiffness_n_m, damping_n_s_m, rayleigh_beta_s, ...). Axes as in the thesis
# (Figure 5-7): x lateral (x = 0 is the track centre line, a symmetry plane),
# y along the track, z vertical.
# YAML pitfall: `1.0e9` (no sign in the exponent) is read as a STRING; always
# write `1.0e+9` / `4.0e-4`. validate_config rejects such strings with a hint.
#
# STRUCTURE (top-level keys)
#   --- resolution sections: the ONLY sections config/thesis.yaml changes (it is an
#       overlay holding just those keys; tests/test_config.py checks it) ----------
#   preset              name of the resolution preset: default | thesis
#   mesh_study          Sec. 4.6 mesh-size comparison of one soil block (Figs 4-5, 4-6)
#   ground_mesh         FD grid of the ground used by the chain, and the mode cut-offs
#   track_mesh          FE track element size and mode cut-off
#   solver              eigen-solver settings (placeholder, filled by the FD engineer)
#   --- shared tables: the thesis' inputs, written here only, shared by every preset
#   time                Sec. 5.6 time step and duration
#   frequency_limits_hz Sec. 5.6/5.7 the thesis' own mode cut-offs (for reference;
#                       the chain uses ground_mesh.f_max_hz / track_mesh.f_max_hz)
#   receivers           Ch. 6/7 receiver distances from the track centre
#   boundaries          Sec. 5.3/5.4 boundary conditions of ground and track models
#   soils               <soil>: {source, description, rayleigh_alpha_1_s,
#                         layers: [{name, thickness_m, youngs_modulus_pa, poisson_ratio,
#                                   density_kg_m3, rayleigh_beta_s}, ...] (top to bottom),
#                         original_profile: [{thickness_m, shear_wave_speed_m_s,
#                                             p_wave_speed_m_s}, ...] (Ch. 6 only)}
#   tracks              layouts.<track>: {source, gauge_m, rayleigh_alpha_1_s,
#                         rayleigh_beta_s, rail, rail_pad, sleeper, ballast,
#                         subballast, subgrade}; catalogues of the track variants:
#                       rail_profiles (7-9), rail_pads (7-10), substructure_moduli
#                       (7-11), embankments (7-12), under_sleeper_pads (8-1),
#                       under_ballast_mats (8-2)
#   trenches            Sec. 8.3 trench geometries
#   unevenness          Sec. 2.2 rail unevenness classes and profile synthesis
#   contact             Sec. 5.2 Hertzian wheel-rail contact
#   response_health     Sec. 5.6 limits of the response stage's health gates (sub-steps,
#                       contact loss, peak contact force)
#   indicators          Sec. 2.5 KB_F, PPV, VdB, VDV settings
#   trains              filled from railvib/data/trains.yaml (another stage)
#   reference           Sec. 7.1 the reference case, as selections of the tables above
#   validation          Ch. 6 the validation sites' measured records (user-supplied CSVs)
#   studies             <study>: {section, figures, description, [reference_case],
#                         [detail_receivers_m], [cases_from],
#                         cases: {<case_label>: <overrides of `reference`>}}
#                       A case = `reference` deep-merged with its overrides
#                       (railvib.config.case_config). Study names are a fixed set
#                       (schema enum); case labels are lowercase identifiers
#                       (Snakemake wildcards).
#
# DEFAULT vs THESIS resolution (see the comments in each resolution section; the
# thesis preset is the overlay config/thesis.yaml, `--configfile config/thesis.yaml`):
#   mesh_study   10 x 20 x 2 m, spacings 1.0-2.0 m, modes to 60 Hz
#                (thesis: 25 x 50.05 x 2 m, spacings 0.5-2.0 m, modes to 100 Hz)
#   ground_mesh  25 x 20.15 m plan, 1.0 m spacing, mode cut-offs x 0.4
#                (40/44/36/35.6 Hz); thesis: 25 x 50.05 m, 0.65 m, 100/110/90/89 Hz
#   track_mesh   0.20 m elements, modes to 44 Hz (thesis 0.10 m, 110 Hz assumed)
# Accuracy rule used in the comments: the 4th-order staggered FD scheme needs about
# 5 grid points per shear wavelength for 1 % accuracy, f_res ~ V_S / (5 h), with
# V_S = sqrt(E / (2 (1 + nu) rho)); validate_config rejects meshes with fewer than
# ground_mesh.min_points_per_wavelength (2.0) points at the mode cut-offs.
# =============================================================================

# ----- BEGIN RESOLUTION SECTIONS (preset-specific) -----
preset: default

# Sec. 4.6: modal analysis of one free soil block for several in-plane mesh sizes
# (Figures 4-5 and 4-6). E, nu, rho are the thesis' values (Sec. 4.6); V_S = 196.1 m/s.
# DEFAULT reduction: plan 10 x 20 m instead of 25 x 50.05 m (mode count ~ plan area x
# f^2, so 200/1251 x (60/100)^2 = 6 % of the thesis' modes), spacings 1.0-2.0 m
# instead of 0.5-2.0 m and f_max 60 Hz instead of 100 Hz. Points per shear
# wavelength at f_max: 1.0 m: 3.3, 1.25 m: 2.6, 1.6 m: 2.0, 2.0 m: 1.6 -- the same
# span as the thesis' 0.5 m: 3.9 ... 1.1 m: 1.8 (where it saw divergence before
# 100 Hz) ... 2.0 m: 0.98. Resolved band f_res = V_S/(5 h): 1.0 m 39 Hz, 1.25 m
# 31 Hz, 1.6 m 25 Hz, 2.0 m 20 Hz (2 points per wavelength: 98, 78, 61, 49 Hz), so
# 1.6 m and 2.0 m visibly diverge below 60 Hz, as 1.25-2.0 m do below 100 Hz in the
# thesis. Cells per direction = round(size / spacing) (10/1.6 -> 6, 20/1.6 -> 12).
mesh_study:
  size_m: [10.0, 20.0, 2.0]       # [lx, ly, lz]; thesis Sec. 4.6: 25.0 x 50.05 x 2.0 m
  youngs_modulus_pa: 2.0e+8       # Sec. 4.6: 200 MPa
  poisson_ratio: 0.3              # Sec. 4.6
  density_kg_m3: 2000.0           # Sec. 4.6
  spacings_m: [1.0, 1.25, 1.6, 2.0]   # in-plane (x and y) mesh sizes; thesis 0.5-2.0 m
  nz_cells: 8                     # Sec. 4.6: "number of nodes in z direction is eight" (8 cells, docs/wafda.md)
  f_max_hz: 60.0                  # highest natural frequency computed; thesis 100 Hz

# The ground block of the chain (Sec. 5.4, Figure 5-7). In-plane cells per direction
# = round(size / spacing), actual spacing = size / cells (thesis: 25 m at 0.65 m ->
# 38 cells of 0.658 m, 50.05 m -> 77 cells; docs/wafda.md "Grid layout"). The z extent
# is the sum of the layer thicknesses of the case's soil (soils.*), each layer
# discretized with nz_cells_per_layer cells.
# DEFAULT reduction:
#  * plan 25 x 20.15 m instead of 25 x 50.05 m: the lateral extent (receivers 5-21 m,
#    trench blocks of Sec. 8.3, damped boundary at x = 25 m) is kept; the length along
#    the track is cut to 31 sleeper bays of 0.65 m (thesis 77). The fixed end faces
#    y = 0 and y = L_y are then 10.1 m from the receivers (thesis 25 m): end
#    reflections arrive earlier. The track FE model has the same length (Sec. 5.3).
#  * spacing 1.0 m instead of 0.65 m (25 x 20 cells instead of 38 x 77).
#    f_res = V_S/(5 h): reference layer 1 (V_S 169.8 m/s) 33.7 Hz (thesis 51.6 Hz);
#    softest layer of any case (Table 6-1 layer 1, V_S 148.7 m/s) 29.5 Hz (thesis
#    45.2 Hz). At the layer-1 cut-off the softest layer has 3.7 points per shear
#    wavelength here (40 Hz) and 2.3 in the thesis (100 Hz, about 10 % dispersion
#    error, docs/wafda.md), so the default is the better resolved one inside its
#    narrower band.
#  * mode cut-offs 0.4 x the thesis' (40/44/36/35.6 Hz instead of 100/110/90/89 Hz),
#    so results cover 0-35.6 Hz instead of 0-89 Hz. The dominant measured band
#    (15-35 Hz, Sec. 6.1.2; 16-32 Hz, Sec. 6.2.2) is inside; the unevenness effects
#    above 50 Hz (Sec. 7.3.1, Fig. 7-16) and the 50-65 Hz peak at Mevergnies are not.
ground_mesh:
  size_x_m: 25.0                  # lateral extent from the symmetry plane x = 0 (Sec. 5.4: 25 m)
  size_y_m: 20.15                 # along the track; thesis 50.05 m (= 77 x 0.65 m)
  spacing_m: 1.0                  # in-plane node spacing; thesis 0.65 m (Sec. 5.7)
  # Sec. 8.3 trench grounds (railvib.trench): layer 1 is split into two blocks whose edges
  # (the trench faces: 10/11 m and 9.5/11.5 m) must be nodes of the lateral grid, so the
  # 2.0 m trench needs 0.5 m. Every case of the trench study (the trench-free one too)
  # uses it, so the insertion loss compares equal grids. Measured (tests/test_trench.py):
  # two touching blocks 8 cells wide coupled on a layer gave 12 spurious modes below
  # 105 Hz (2 % off the unsplit ground); 16 cells: 0.07 %. At 0.5 m the blocks are 19-28 cells.
  trench_spacing_x_m: 0.5         # lateral spacing of the trench study's grounds (absent: spacing_m)
  nz_cells_per_layer: 8           # cells through each layer's thickness (Sec. 4.6/5.7; >= 5 for the boundary stencils)
  enrichment: true                # residual-flexibility enrichment of the layer modes at the constraint lattice (railvib.enrich); measured: fixing error 1.10 -> 6.9e-5
  fd_scheme: sbp4                 # layer FD scheme: sbp4 = symmetric staggered SBP energy form (railvib.sbp: Newton's third law, reciprocity, real modes); w-afda = the thesis' Sec. 4.4 scheme (docs/fd_scheme.md)
  ground_constraint_points: all   # all (needs sbp4): the ends and the symmetry plane held at every point in the layers' FD problems, the layers coupled at every interface point (the layered ground then equals the single block; fix_ground adds no rows); lattice: coupled and fixed at constraint_spacing_m (Sec. 3.10)
  constraint_spacing_m: 3.0       # Sec. 3.10 reduced constraint points: the track-ground coupling when track_ground_ties = lattice, and the layer coupling and fixing when ground_constraint_points = lattice (with W-AFDA layers, measured: all points locked the coupled layers, 5 modes left)
  track_ground_ties: all          # all (needs held sbp4): the track tied at every ground surface DOF under it through both sides' residual flexibility (railvib.flexcouple); lattice: rigid ties at constraint_spacing_m (Sec. 3.10). Measured against the untruncated directly assembled system (benchmarks/track_ground_direct.py): rail receptance within 0.5 dB to 26 Hz (lattice: up to 6.3 dB off), rail-to-receiver mobility 1.9 dB rms (lattice 5.2 dB)
  min_points_per_wavelength: 2.0  # validator: h <= V_S / (ppw f_max) for every layer at its cut-off
  f_max_hz:                       # mode cut-offs of the chain (thesis values: frequency_limits_hz)
    # DEFAULT: the retained bands are wider relative to the analysis band than the
    # thesis' 100/110/90/89 Hz, because free-interface modal coupling and fixing need
    # many more modes than constraints and the small model has few modes: measured on
    # this preset, layers at 40/44 Hz left 48 coupled modes and fixing 240 points
    # then left none.
    layer_1: 60.0                 # eigen-analysis of the top layer; thesis 100 Hz
    other_layers: 66.0            # eigen-analysis of layers 2, 3, ...; thesis 110 Hz
    ground_coupling: 54.0         # coupled ground; thesis 90 Hz
    ground_fixing: 36.0           # after fixing y-ends and the symmetry plane; thesis 89 Hz
    track_ground_coupling: 35.6   # coupled track-ground; not printed, assumed = ground_fixing (thesis 89 Hz)

# FE track model (Sec. 5.3). DEFAULT reduction: target element size 0.20 m instead
# of 0.10 m (8x fewer solid elements, rail nodes every 0.2 m instead of 0.1 m: the
# wheel position snaps to the nearest rail node, Sec. 5.6); the mesher may refine
# locally to fit layer heights and sleepers. Modes to 44 Hz (thesis: not printed,
# 110 Hz assumed, see frequency_limits_hz.track). Softest track material (Table 7-11
# softer ballast, V_S 86 m/s) has 9.8 elements per shear wavelength at 44 Hz.
# The embankment of Table 7-12 (3 m high, 17.4 m wide at its base) has its own
# element size, the same for the three materials: at the track's 0.20 m it held
# 55k of the 68k elements (214k DOFs) and its eigen-analysis needed 22.9 GB
# (issue 20). DEFAULT reduction: 0.50 m, so the soft embankment (V_S 120 m/s) has
# 5.5 elements per shear wavelength at 44 Hz (the ground's 1.0 m grid below it 3.4
# points at 35.6 Hz). Measured on the soft case: 56k DOFs, 233 modes; at 0.40 m
# 69k DOFs, 246 modes, the lowest ten 0.4-2.9 % lower, twice the solve time; on a
# 3.9 m track with 0.20 m as reference the free-bottom modes at 0.50 m were stiffer
# (lowest +13 %, fifth +18 %; 0.40 m: +9.5 %, +12 %).
track_mesh:
  element_size_m: 0.2             # thesis 0.10 m (Sec. 5.3)
  embankment_element_size_m: 0.5  # embankment block (Table 7-12); absent = element_size_m; the thesis overlay keeps this value
  f_max_hz: 44.0                  # track FE modes kept; thesis value assumed 110 Hz

# Eigen-solver settings: filled by the FD engineer (dense_limit, slice_modes, ...).
solver:                           # railvib.soil.layer_modes (resolution-dependent)
  method: auto                    # dense LAPACK per symmetry class up to dense_limit DOFs, else slicing
  dense_limit: 3000               # DOFs
  slice_modes: 300                # eigenvalues per shift-invert slice
# ----- END RESOLUTION SECTIONS -----

# Sec. 5.6: "t_final = 9 seconds and time increment of 0.5 ms"; the thesis notes a
# larger or smaller t_final may be chosen with the train speed.
time:
  step_s: 5.0e-4                  # Sec. 5.6 / 9.1: 0.5 ms
  duration_s: 9.0                 # Sec. 5.6: 9 s

# The thesis' own frequency limits. The chain reads ground_mesh.f_max_hz and
# track_mesh.f_max_hz (equal to these in config/thesis.yaml).
frequency_limits_hz:
  layer_1: 100.0                  # Sec. 5.7: layer 1 modes up to 100 Hz
  other_layers: 110.0             # Sec. 5.7: layers 2 and 3 up to 110 Hz
  ground_coupling: 90.0           # Sec. 5.7: ground coupling up to 90 Hz
  ground_fixing: 89.0             # Sec. 5.7: ground fixing up to 89 Hz
  track_ground_coupling: 89.0     # NOT printed; assumption: the model's range is 0-89 Hz (Sec. 5.6, 6.2.2)
  track: 110.0                    # NOT printed; assumption: track FE modes to 110 Hz like the lower layers
  analysis_band: 89.0             # Sec. 5.6 "highest frequency of interest, typically 89 Hz"; Sec. 6.2.2 "0 to 89 Hz"

# Receivers on the ground surface (z = 0). Ch. 7: "distances between 5 to 21 m from
# track center"; the text names 5, 7, 11, 17 m (Ch. 7) and 7, 9, 11, 15 m (Ch. 6);
# a 2 m step is ASSUMED (Figures 7-1 ... 8-6 are missing).
receivers:
  distances_m: [5.0, 7.0, 9.0, 11.0, 13.0, 15.0, 17.0, 19.0, 21.0]
  y_fraction: 0.5                 # ASSUMED: receivers at mid-length of the model (not stated)
  components: [x, y, z]           # Sec. 5.5: the response is predicted in all three directions

# Boundary conditions (Sec. 5.3, 5.4).
boundaries:
  ground:
    x_min: symmetry               # x = 0: u_x = 0 (symmetry plane, Sec. 5.4)
    x_max: viscous                # x = L_x: local dampers (Sec. 5.4, 3.9)
    y_min: fixed                  # y = 0 fixed (Sec. 5.4)
    y_max: fixed                  # y = L_y fixed (Sec. 5.4)
    z_top: free                   # ground surface
    z_bottom: viscous             # z = L_z: local dampers (Sec. 5.4)
  track:
    x_min: symmetry               # half model (docs/conventions.md: one rail, half a wheelset)
    y_min: fixed                  # Sec. 5.3: "front and back surfaces ... are modeled as fixed"
    y_max: fixed

# Layered grounds. Layers are listed top to bottom; the bottom of the last layer is
# the model's bottom (locally damped, Sec. 5.4), truncating the half space.
# "Damping ratio (s)" in the tables is the Rayleigh stiffness coefficient beta
# (C = alpha M + beta K, Eq. 74; the thesis applies beta damping, Sec. 3.5.2), so
# rayleigh_alpha_1_s = 0 is the documented assumption for every soil.
soils:
  reference:
    source: "Table 7-3"
    description: "Three-layer ground of the parametric study (Sec. 7.1)"
    rayleigh_alpha_1_s: 0.0       # ASSUMED: pure beta damping (Sec. 3.5.2)
    layers:
      - name: layer_1
        thickness_m: 3.0              # Table 7-3
        youngs_modulus_pa: 1.5e+8     # Table 7-3: 150 MPa
        poisson_ratio: 0.3            # Table 7-3
        density_kg_m3: 2000.0         # Table 7-3
        rayleigh_beta_s: 4.0e-4       # Table 7-3: 0.0004 s
      - name: layer_2
        thickness_m: 3.0              # Table 7-3
        youngs_modulus_pa: 3.0e+8     # Table 7-3: 300 MPa
        poisson_ratio: 0.3
        density_kg_m3: 2000.0
        rayleigh_beta_s: 4.0e-4
      - name: layer_3
        thickness_m: 4.0              # Table 7-3
        youngs_modulus_pa: 1.0e+9     # Table 7-3: 1000 MPa
        poisson_ratio: 0.3
        density_kg_m3: 2000.0
        rayleigh_beta_s: 4.0e-4

  leuze_2012:
    source: "Table 6-1"
    description: "Leuze-en-Hainaut 2012, three-layer approximation (Sec. 6.1.1, [51])"
    rayleigh_alpha_1_s: 0.0       # ASSUMED: pure beta damping (Sec. 3.5.2)
    layers:
      - name: layer_1
        thickness_m: 3.8              # Table 6-1 (= 1.3 + 1.3 + 1.2 m of the original profile)
        youngs_modulus_pa: 1.15e+8    # Table 6-1: 115 MPa
        poisson_ratio: 0.3
        density_kg_m3: 2000.0
        rayleigh_beta_s: 4.0e-4
      - name: layer_2
        # AMBIGUOUS: the extracted Table 6-1 shows "5.0" on the 1.8 m row and "5.2"
        # on the 3.4 m row. 5.2 m is taken: it equals 1.8 + 3.4 m of the original
        # profile (as 3.8 m does for layer 1) and gives a 15.0 m deep model like
        # Mevergnies (Table 6-5). The other reading is 5.0 m.
        thickness_m: 5.2
        youngs_modulus_pa: 4.5e+8     # Table 6-1: 450 MPa
        poisson_ratio: 0.3
        density_kg_m3: 2000.0
        rayleigh_beta_s: 4.0e-4
      - name: layer_3
        thickness_m: 6.0              # Table 6-1 (approximates the half space)
        youngs_modulus_pa: 1.2e+9     # Table 6-1: 1200 MPa
        poisson_ratio: 0.3
        density_kg_m3: 2000.0
        rayleigh_beta_s: 4.0e-4
    original_profile:                 # Table 6-1, left half (informative; thickness null = half space)
      - {thickness_m: 1.3, shear_wave_speed_m_s: 142.0, p_wave_speed_m_s: 280.0}
      - {thickness_m: 1.3, shear_wave_speed_m_s: 162.0, p_wave_speed_m_s: 280.0}
      - {thickness_m: 1.2, shear_wave_speed_m_s: 157.0, p_wave_speed_m_s: 280.0}
      - {thickness_m: 1.8, shear_wave_speed_m_s: 280.0, p_wave_speed_m_s: 520.0}
      - {thickness_m: 3.4, shear_wave_speed_m_s: 330.0, p_wave_speed_m_s: 520.0}
      - {thickness_m: null, shear_wave_speed_m_s: 598.0, p_wave_speed_m_s: 940.0}

  mevergnies_2005:
    source: "Table 6-5"
    description: "Mevergnies 2005, two layers on a half space, three-layer model (Sec. 6.2.1, [26])"
    rayleigh_alpha_1_s: 0.0       # ASSUMED: pure beta damping (Sec. 3.5.2)
    layers:
      - name: layer_1
        thickness_m: 2.7              # Table 6-5
        youngs_modulus_pa: 1.29e+8    # Table 6-5: 129 MPa
        poisson_ratio: 0.3
        density_kg_m3: 1600.0         # Table 6-5: 1600 kg/m3
        rayleigh_beta_s: 4.0e-4
      - name: layer_2
        thickness_m: 3.9              # Table 6-5
        youngs_modulus_pa: 2.27e+8    # Table 6-5: 227 MPa
        poisson_ratio: 0.3
        density_kg_m3: 2000.0
        rayleigh_beta_s: 4.0e-4
      - name: layer_3
        thickness_m: 8.4              # Table 6-5 (approximates the half space)
        youngs_modulus_pa: 6.59e+8    # Table 6-5: 659 MPa
        poisson_ratio: 0.3
        density_kg_m3: 2000.0
        rayleigh_beta_s: 4.0e-4
    original_profile:                 # Table 6-5, left half (informative; thickness null = half space)
      - {thickness_m: 2.7, shear_wave_speed_m_s: 177.0, p_wave_speed_m_s: 330.0}
      - {thickness_m: 3.9, shear_wave_speed_m_s: 209.0, p_wave_speed_m_s: 391.0}
      - {thickness_m: null, shear_wave_speed_m_s: 356.0, p_wave_speed_m_s: 666.0}

# Ballasted tracks (Sec. 5.3 FE model). Widths are full widths across the track (the
# half model takes half of each); sleeper width_m is its length across the track (x),
# length_m its extent along the track (y), as the thesis' tables name them. Rail pad
# stiffness and damping are per rail seat (one pad under one rail on one sleeper;
# the FE model divides them over its spring elements, Sec. 5.3). Rail pad damping is
# added by modal coupling, not in the FE model (Sec. 5.3).
tracks:
  layouts:
    validation:
      source: "Tables 6-2, 6-3"
      description: "Ballasted track of the validation sites Leuze-en-Hainaut and Mevergnies (Sec. 6.1.1, 6.2.1, [33])"
      gauge_m: 1.435                  # Sec. 2.3 standard gauge; the half model has one rail at x = gauge/2
      rayleigh_alpha_1_s: 0.0         # ASSUMED: pure beta damping (Sec. 3.5.2)
      rayleigh_beta_s: 4.0e-4         # Sec. 6.1.1 / 6.2.1: 0.0004 s for the track model
      rail:
        profile: uic_60               # Table 6-2 section = UIC 60 of Table 7-9
        area_m2: 7.670e-3             # Table 6-2: 76.70 cm2
        second_moment_m4: 3.0383e-5   # Table 6-2 "Inertia": 3038.3 cm4
        youngs_modulus_pa: 2.1e+11    # Table 6-3: 210000 MPa
        poisson_ratio: 0.25           # Table 6-3
        density_kg_m3: 7900.0         # Table 6-3
      rail_pad:
        stiffness_n_m: 1.2e+8         # Table 6-2: 120e6 N/m
        damping_n_s_m: 4.0e+3         # Table 6-2: 4e3 Ns/m
        thickness_m: 0.010            # Table 6-2: 10 mm
      sleeper:
        height_m: 0.205               # Table 6-2
        width_m: 2.500                # Table 6-2 (across the track)
        length_m: 0.285               # Table 6-2 (along the track)
        spacing_m: 0.600              # Table 6-2
        youngs_modulus_pa: 3.0e+10    # Table 6-3: 30000 MPa
        poisson_ratio: 0.40           # Table 6-3
        density_kg_m3: 2054.0         # Table 6-3
      ballast:
        height_m: 0.300               # Table 6-2
        top_width_m: 3.120            # Table 6-2
        bottom_width_m: 4.120         # Table 6-2
        youngs_modulus_pa: 1.0e+8     # Table 6-3: 100 MPa
        poisson_ratio: 0.35           # Table 6-3
        density_kg_m3: 1800.0         # Table 6-3
      subballast:
        height_m: 0.200               # Table 6-2
        top_width_m: 4.120            # Table 6-2
        bottom_width_m: 4.920         # Table 6-2
        youngs_modulus_pa: 3.0e+8     # Table 6-3: 300 MPa
        poisson_ratio: 0.35           # Table 6-3
        density_kg_m3: 2200.0         # Table 6-3
      subgrade:
        height_m: 0.500               # Table 6-2
        top_width_m: 4.920            # Table 6-2
        bottom_width_m: 6.620         # Table 6-2
        youngs_modulus_pa: 1.27e+8    # Table 6-3: 127 MPa
        poisson_ratio: 0.35           # Table 6-3
        density_kg_m3: 2100.0         # Table 6-3

    reference:
      source: "Tables 7-1, 7-2"
      description: "Reference ballasted track of the parametric study (Sec. 7.1)"
      gauge_m: 1.435                  # Sec. 2.3 standard gauge
      rayleigh_alpha_1_s: 0.0         # ASSUMED: pure beta damping (Sec. 3.5.2)
      rayleigh_beta_s: 4.0e-4         # NOT restated in Ch. 7; assumed = Sec. 6.1.1 value 0.0004 s
      rail:
        profile: uic_60               # Sec. 7.3.2: "The rail profile used in reference case is UIC 60"
        area_m2: 7.670e-3             # Table 7-2: 76.70 cm2
        second_moment_m4: 3.0383e-5   # Table 7-2: 3038.3 cm4
        youngs_modulus_pa: 2.1e+11    # Table 7-1: 210000 MPa
        poisson_ratio: 0.25           # Table 7-1
        density_kg_m3: 7900.0         # Table 7-1
      rail_pad:
        stiffness_n_m: 9.0e+7         # Table 7-2: 90e6 N/m
        damping_n_s_m: 3.0e+4         # Table 7-2: 30e3 Ns/m
        thickness_m: 0.010            # Table 7-2: 10 mm
      sleeper:
        height_m: 0.200               # Table 7-2
        width_m: 2.400                # Table 7-2 (across the track)
        length_m: 0.240               # Table 7-2 (along the track)
        spacing_m: 0.650              # Table 7-2 (Sec. 7.3.4)
        youngs_modulus_pa: 3.0e+10    # Table 7-1: 30000 MPa
        poisson_ratio: 0.4            # Table 7-1
        density_kg_m3: 2600.0         # Table 7-1
      ballast:
        height_m: 0.300               # Table 7-2
        top_width_m: 3.000            # Table 7-2
        bottom_width_m: 3.960         # Table 7-2
        youngs_modulus_pa: 8.0e+7     # Table 7-1: 80 MPa
        poisson_ratio: 0.35           # Table 7-1
        density_kg_m3: 2000.0         # Table 7-1
      subballast:
        height_m: 0.300               # Table 7-2
        top_width_m: 3.960            # Table 7-2
        bottom_width_m: 4.920         # Table 7-2
        youngs_modulus_pa: 2.0e+8     # Table 7-1: 200 MPa
        poisson_ratio: 0.35           # Table 7-1
        density_kg_m3: 2000.0         # Table 7-1
      subgrade:
        height_m: 0.400               # Table 7-2
        top_width_m: 4.920            # Table 7-2
        bottom_width_m: 6.200         # Table 7-2
        youngs_modulus_pa: 1.2e+8     # Table 7-1: 120 MPa
        poisson_ratio: 0.35           # Table 7-1
        density_kg_m3: 2000.0         # Table 7-1

  # Table 7-9 (Sec. 7.3.2): rail sections. A case's `rail_profile` replaces the
  # layout rail's area and second moment (material unchanged).
  rail_profiles:
    uic_50:
      area_m2: 6.354e-3               # Table 7-9: 63.54 cm2
      second_moment_m4: 1.940e-5      # Table 7-9: 1940 cm4
    uic_54:
      area_m2: 6.886e-3               # Table 7-9: 68.86 cm2
      second_moment_m4: 2.127e-5      # Table 7-9: 2127 cm4
    uic_60:
      area_m2: 7.670e-3               # Table 7-9: 76.70 cm2
      second_moment_m4: 3.0383e-5     # Table 7-9: 3038.3 cm4

  # Table 7-10 (Sec. 7.3.3, [44]): rail pads, per rail seat.
  rail_pads:
    softer:
      stiffness_n_m: 6.0e+7           # Table 7-10: 60e6 N/m
      damping_n_s_m: 5.2e+4           # Table 7-10: 52e3 Ns/m
      thickness_m: 0.010              # Table 7-10: 10 mm
    reference:
      stiffness_n_m: 9.0e+7           # Table 7-10: 90e6 N/m
      damping_n_s_m: 3.0e+4           # Table 7-10: 30e3 Ns/m
      thickness_m: 0.010
    stiffer:
      stiffness_n_m: 1.8e+8           # Table 7-10: 180e6 N/m
      damping_n_s_m: 2.8e+4           # Table 7-10: 28e3 Ns/m
      thickness_m: 0.010

  # Table 7-11 (Sec. 7.3.5): Young's moduli of ballast, subballast, subgrade
  # (softer = half, stiffer = twice the reference; other properties as Table 7-1).
  substructure_moduli:
    softer:
      ballast: {youngs_modulus_pa: 4.0e+7}      # Table 7-11: 40 MPa
      subballast: {youngs_modulus_pa: 1.0e+8}   # Table 7-11: 100 MPa
      subgrade: {youngs_modulus_pa: 6.0e+7}     # Table 7-11: 60 MPa
    reference:
      ballast: {youngs_modulus_pa: 8.0e+7}      # Table 7-11: 80 MPa
      subballast: {youngs_modulus_pa: 2.0e+8}   # Table 7-11: 200 MPa
      subgrade: {youngs_modulus_pa: 1.2e+8}     # Table 7-11: 120 MPa
    stiffer:
      ballast: {youngs_modulus_pa: 1.6e+8}      # Table 7-11: 160 MPa
      subballast: {youngs_modulus_pa: 4.0e+8}   # Table 7-11: 400 MPa
      subgrade: {youngs_modulus_pa: 2.4e+8}     # Table 7-11: 240 MPa

  # Table 7-12 (Sec. 7.3.6): embankment below the subgrade, slope 30 deg
  # ((17.4 - 7.0)/2 = 5.2 m = 3.0 m / tan 30 deg). The medium embankment is "the
  # same as the material of top soil layer" (Table 7-3 layer 1); Poisson's ratio and
  # density are NOT printed: ASSUMED 0.3 and 2000 kg/m3 (that layer's) for all three.
  # Receivers at 5 m and 7 m then lie on the embankment surface (Sec. 7.3.6).
  embankments:
    soft:
      youngs_modulus_pa: 7.5e+7       # Table 7-12: 75 MPa
      poisson_ratio: 0.3              # ASSUMED (not printed)
      density_kg_m3: 2000.0           # ASSUMED (not printed)
      height_m: 3.000                 # Table 7-12
      top_width_m: 7.000              # Table 7-12
      bottom_width_m: 17.400          # Table 7-12
      slope_deg: 30.0                 # Sec. 7.3.6
    medium:
      youngs_modulus_pa: 1.5e+8       # Table 7-12: 150 MPa
      poisson_ratio: 0.3              # ASSUMED (= Table 7-3 layer 1)
      density_kg_m3: 2000.0           # ASSUMED (= Table 7-3 layer 1)
      height_m: 3.000
      top_width_m: 7.000
      bottom_width_m: 17.400
      slope_deg: 30.0
    stiff:
      youngs_modulus_pa: 3.0e+8       # Table 7-12: 300 MPa
      poisson_ratio: 0.3              # ASSUMED (not printed)
      density_kg_m3: 2000.0           # ASSUMED (not printed)
      height_m: 3.000
      top_width_m: 7.000
      bottom_width_m: 17.400
      slope_deg: 30.0

  # Table 8-1 (Sec. 8.1): under sleeper pads between sleeper and ballast, values per
  # sleeper ("divided by the number of elements under corresponding sleeper").
  # AMBIGUOUS whether "sleeper" is the full sleeper or the half model's half: per
  # unit area they are 0.05/0.10/0.20 N/mm3 over the full 2.4 x 0.24 m sleeper base,
  # or 0.10/0.20/0.40 N/mm3 over half of it.
  under_sleeper_pads:
    soft:
      stiffness_n_m: 2.88e+7          # Table 8-1: 28.8e6 N/m
      damping_n_s_m: 1.44e+6          # Table 8-1: 1.44e6 Ns/m
      thickness_m: 0.010              # Table 8-1: 10 mm
    medium:
      stiffness_n_m: 5.76e+7          # Table 8-1: 57.6e6 N/m
      damping_n_s_m: 2.88e+6          # Table 8-1: 2.88e6 Ns/m
      thickness_m: 0.010
    stiff:
      stiffness_n_m: 1.152e+8         # Table 8-1: 115.2e6 N/m
      damping_n_s_m: 5.76e+6          # Table 8-1: 5.76e6 Ns/m
      thickness_m: 0.010

  # Table 8-2 (Sec. 8.2): under ballast mats between ballast and subballast; totals
  # over the whole ballast/subballast interface ("divided by the total number of
  # nodes on the surface"). The thesis does not say over which area; over the half
  # model's interface (about 50 m x 1.98 m = 99 m2) they are 0.015/0.030/0.050 N/mm3
  # (typical mat bedding moduli), over the full width 0.0075/0.015/0.025 N/mm3. A
  # model of another length should keep the per-area value.
  under_ballast_mats:
    soft:
      stiffness_n_m: 1.485e+9         # Table 8-2: 1485e6 N/m
      damping_n_s_m: 7.4e+6           # Table 8-2: 7.4e6 Ns/m
      thickness_m: 0.010              # Table 8-2: 10 mm
    medium:
      stiffness_n_m: 2.970e+9         # Table 8-2: 2970e6 N/m
      damping_n_s_m: 1.49e+7          # Table 8-2: 14.9e6 Ns/m
      thickness_m: 0.010
    stiff:
      stiffness_n_m: 4.950e+9         # Table 8-2: 4950e6 N/m
      damping_n_s_m: 2.48e+7          # Table 8-2: 24.8e6 Ns/m
      thickness_m: 0.010

# Sec. 8.3: open trench at 10.5 m from the track centre (the trench centre: with the
# tabulated blocks, 10.0 + 1.0 + 14.0 = 9.5 + 2.0 + 13.5 = 25 m), 3.0 m deep = the
# whole first soil layer, which is split into two blocks coupled to the lower layers.
# thesis_block_widths_m: lateral widths of the inner and outer layer-1 blocks in the
# thesis' 25 m wide ground.
trenches:
  width_1_0_m:
    centre_distance_m: 10.5           # Sec. 8.3
    depth_m: 3.0                      # Sec. 8.3
    width_m: 1.0                      # Sec. 8.3
    thesis_block_widths_m: [10.0, 14.0]   # Sec. 8.3
  width_2_0_m:
    centre_distance_m: 10.5           # Sec. 8.3
    depth_m: 3.0                      # Sec. 8.3
    width_m: 2.0                      # Sec. 8.3
    thesis_block_widths_m: [9.5, 13.5]    # Sec. 8.3

# Sec. 2.2, Eq. (1): rail unevenness PSD of Garg & Dukkipati [3], six track classes,
# values NOT printed. railvib uses the US FRA vertical-profile classes
# (docs/train_and_rail.md) in the two-parameter form
# S(Omega) = k A_v Omega_c^2 / (Omega^2 (Omega^2 + Omega_c^2))
# (Eq. 1 with phi_1 -> 0, phi_2 = Omega_c, A = k A_v); A_v in cm2 rad/m x 1e-4.
unevenness:
  psd_form: fra_two_parameter
  k: 0.25                             # FRA (docs/train_and_rail.md)
  omega_c_rad_per_m: 0.8245           # FRA (docs/train_and_rail.md)
  classes:                            # class 1 poorest ... class 6 best (Sec. 7.3.1)
    class_1: {a_v_m2_rad_per_m: 1.2107e-4}    # 1.2107 cm2 rad/m
    class_2: {a_v_m2_rad_per_m: 1.0181e-4}    # 1.0181
    class_3: {a_v_m2_rad_per_m: 6.816e-5}     # 0.6816
    class_4: {a_v_m2_rad_per_m: 5.376e-5}     # 0.5376
    class_5: {a_v_m2_rad_per_m: 2.095e-5}     # 0.2095
    class_6: {a_v_m2_rad_per_m: 3.39e-6}      # 0.0339
  # Synthesis: sum of cosines with seeded random phases (docs/train_and_rail.md). The FRA band is
  # 1.524-304.8 m, but at 50 km/h and 89 Hz the model needs wavelengths down to
  # 13.9 m/s / 89 Hz = 0.156 m (0.31 m at 100 km/h), so the PSD is ASSUMED to extend
  # down to 0.15 m. One seed for all classes: as Omega_c is common to the FRA classes,
  # profiles of different classes then differ only by amplitude, isolating the class
  # effect (Sec. 7.3.1).
  wavelength_min_m: 0.15             # lower bound; each run uses max(this, speed / ground_mesh.f_max_hz.track_ground_coupling): shorter waves excite above the model's band (railvib.plan.clamped_unevenness)
  wavelength_max_m: 304.8
  n_components: 4000
  seed: 2016

# Sec. 5.2, Eqs. (218)-(220): Hertzian contact F = k_H delta^1.5.
contact:
  # k_H is NOT printed. ASSUMED: Hertz/Jenkins formula for a conical wheel on a rail,
  # delta = G F^(2/3), G = 3.86e-8 R^-0.115 m/N^(2/3), k_H = G^-1.5 = 1.153e11 N/m^1.5
  # for R = 0.46 m (Hertz theory: about 0.9-1.2e11 N/m^1.5, docs/train_and_rail.md).
  hertz_constant_n_m1_5: 1.153e+11
  wheel_radius_m: 0.46                # ASSUMED (docs/train_and_rail.md)
  gravity_m_s2: 9.81                  # Eq. (219) W = (m_w + m_b + m_c) g

# Health gates of the response stage (railvib.response.check_health; Sec. 5.2, 5.6).
# The vehicle and the Hertz contact are advanced in sub-steps of the 0.5 ms step (the
# modal track-ground convolution stays on the step). A passage fails with a message
# naming the case if the sub-steps do not resolve the contact at its largest force; a
# passage beyond the contact-loss or peak-force limit is run again at twice the
# sub-steps and, if both agree, flagged as resolved contact loss (physics: the
# unevenness, the speed or the vehicle), else it fails.
response_health:
  substep_omega_h: 0.25               # sub-steps per step so that omega h <= this for the stiffest wheel on its Hertz spring, rigid rail (Thalys 3, tram trailer wheels 8)
  max_contact_omega_h: 0.5            # fail above: omega h of the sub-step at the largest contact force reached
  max_contact_loss_fraction: 0.001    # contact lost in more than this fraction of the wheel samples: a contact-loss case (confirmed, flagged)
  max_peak_to_static: 3.0             # largest contact force / static wheel load above this: an impact case (confirmed, flagged)
  max_confirm_change: 0.1             # a flagged case must repeat at twice the sub-steps within this relative change of its contact-loss fraction on the model and mean vertical PPV

# Sec. 2.5: vibration indicators.
indicators:
  kb_f:
    highpass_f0_hz: 5.6               # Eq. (10)
    tau_s: 0.125                      # Eq. (9), "fast" running rms
    lowpass_order: 4                  # Sec. 5.6: 4th-order low-pass Butterworth (cut-off not printed)
    lowpass_hz: 80.0                  # ASSUMED: DIN 4150-2 upper band limit 80 Hz
  vdb:
    v_ref_m_s: 2.54e-8                # NOT stated (Eq. 13); ASSUMED US FTA 1e-6 in/s
    averaging_s: 1.0                  # NOT stated; ASSUMED FTA 1 s running rms
    third_octave_min_hz: 1.0          # Sec. 2.5: one-third octave bands 1 to 80 Hz
    third_octave_max_hz: 80.0
  vdv:
    weighting: wb                     # Eq. (7)-(8): BS 6472 / ISO 2631 Wb-weighted acceleration

# Train parameters (Tables 6-4, 7-4 ... 7-7, 7-8) and layouts.
trains: {}  # filled from railvib/data/trains.yaml

# Sec. 7.1: the reference case. Every case of every study is this block deep-merged
# with the case's overrides. Selections name entries of the tables above; null means
# "as in the selected track layout" (no embankment, pad or mat, no trench).
reference:
  train: thalys                       # Sec. 7.1: Thalys (Table 6-4, Figure 6-1)
  speed_km_h: 100.0                   # Sec. 7.1
  unevenness_class: 3                 # Sec. 7.1: average track unevenness, class 3
  soil: reference                     # soils.reference (Table 7-3)
  soil_scale: {}                      # factors on a property of every layer, e.g. {youngs_modulus_pa: 0.8}
  soil_set: {}                        # values set on every layer, e.g. {poisson_ratio: 0.25}
  track: reference                    # tracks.layouts.reference (Tables 7-1, 7-2)
  rail_profile: null                  # tracks.rail_profiles.<name> (Table 7-9); null = layout's (UIC 60)
  rail_pad: null                      # tracks.rail_pads.<name> (Table 7-10); null = layout's
  sleeper_spacing_m: null             # Sec. 7.3.4; null = layout's (0.65 m)
  substructure: null                  # tracks.substructure_moduli.<name> (Table 7-11); null = layout's
  embankment: null                    # tracks.embankments.<name> (Table 7-12); null = at grade
  under_sleeper_pad: null             # tracks.under_sleeper_pads.<name> (Table 8-1); null = none
  under_ballast_mat: null             # tracks.under_ballast_mats.<name> (Table 8-2); null = none
  trench: null                        # trenches.<name> (Sec. 8.3); null = none

# Chapter 6: the measured records of the validation sites (studies validation_<site>).
# They are not public; a user who has them names them here and every validation figure
# overlays them, with the difference in dB at each measured distance
# (results/validation/<study>_difference.csv and the figures' CSVs). `measured`: a CSV
# path, a list of paths (every case of the site) or a mapping case -> path(s). Two
# layouts (railvib/figures.py), told apart by the header:
#   time history: time_s,z_9m_m_s,z_11m_m_s,...   (s; velocity in m/s per
#                 <direction>_<distance>m column, x horizontal, y longitudinal, z vertical)
#   levels:       distance_m,direction,ppv_m_s,kbfmax_m_s,vdb_db,rms_m_s (any subset;
#                 an empty cell: not measured)
# null: the figures draw the prediction only.
validation:
  leuze_2012:                         # Sec. 6.1: Connolly and Kouroussis' at-grade record [52]
    measured: null
  mevergnies_2005:                    # Sec. 6.2: Kouroussis' records as presented in [26]
    measured: null                    # e.g. {thalys_300_km_h: m300.csv, thalys_285_km_h: levels285.csv}

# Studies of Chapters 4, 6, 7 and 8. `cases` maps a case label (a Snakemake
# wildcard) to its overrides of `reference`; `reference_case` names the case that
# equals the reference (validate_config checks it); `detail_receivers_m` are the
# distances of the time histories and spectra the figures show.
studies:
  reference:
    section: "7.1"
    figures: ["7-1", "7-2"]
    description: "Reference case: PPV and KB_F,max versus distance"
    reference_case: reference
    cases:
      reference: {}

  validation_leuze_2012:
    section: "6.1"
    figures: ["6-2", "6-3", "6-4", "6-5", "6-6", "6-7", "6-8", "6-9", "6-10", "6-11"]
    description: "Thalys at Leuze-en-Hainaut 2012, at grade (Sec. 6.1)"
    detail_receivers_m: [9.0, 11.0]   # Figs 6-2 ... 6-5; the four VdB positions of Figs 6-6 ... 6-11 are not given
    cases:
      thalys_299_km_h:
        soil: leuze_2012              # Table 6-1
        track: validation             # Tables 6-2, 6-3
        speed_km_h: 299.0             # Sec. 6.1.1
        unevenness_class: 6           # NOT stated for Leuze; ASSUMED class 6 as at Mevergnies (same line, Sec. 6.2.1)

  validation_mevergnies_2005:
    section: "6.2"
    figures: ["6-12", "6-13", "6-14", "6-15", "6-16", "6-17", "6-18", "6-19"]
    description: "Thalys at Mevergnies 2005 (Sec. 6.2)"
    detail_receivers_m: [7.0, 15.0]   # Figs 6-12 ... 6-17
    cases:
      thalys_300_km_h:                # Figs 6-12 ... 6-17
        soil: mevergnies_2005         # Table 6-5
        track: validation             # Sec. 6.2.1: "the same as in Table 6-2 and Table 6-3"
        speed_km_h: 300.0             # Sec. 6.2.2
        unevenness_class: 6           # Sec. 6.2.1: "A very good track unevenness profile, class 6"
      thalys_285_km_h:                # Figs 6-18, 6-19
        soil: mevergnies_2005
        track: validation
        speed_km_h: 285.0             # Sec. 6.2.2
        unevenness_class: 6

  mesh_size:
    section: "4.6"
    figures: ["4-5", "4-6"]
    description: "Natural frequencies of one soil block for several mesh sizes"
    cases_from: mesh_study            # one case per mesh_study.spacings_m entry (resolution-dependent)
    cases: {}

  vehicle_type:
    section: "7.2.1"
    figures: ["7-7", "7-8", "7-9", "7-10"]
    description: "Train type (Tables 6-4, 7-4 ... 7-8)"
    reference_case: thalys
    cases:
      thalys: {}
      eurostar: {train: eurostar}     # Table 7-4
      ice: {train: ice}               # Table 7-6
      freight: {train: freight}       # Table 7-5
      tram: {train: tram}             # Table 7-7 (T2000)

  vehicle_speed:
    section: "7.2.2"
    figures: ["7-11", "7-12"]
    # "range ... 50-250 km/h", "five different train speeds"; 100 and 200 km/h are
    # named; 150 and 250 km/h (even 50 km/h steps) are ASSUMED.
    description: "Train speed, 50-250 km/h"
    reference_case: speed_100_km_h
    cases:
      speed_050_km_h: {speed_km_h: 50.0}
      speed_100_km_h: {}
      speed_150_km_h: {speed_km_h: 150.0}
      speed_200_km_h: {speed_km_h: 200.0}
      speed_250_km_h: {speed_km_h: 250.0}

  rail_unevenness:
    section: "7.3.1"
    figures: ["7-13", "7-14", "7-15", "7-16"]
    description: "Rail unevenness class: poorest (1), average (3), best (6)"
    detail_receivers_m: [11.0]        # Fig. 7-16: frequency content at 11 m
    reference_case: class_3
    cases:
      class_1: {unevenness_class: 1}
      class_3: {}
      class_6: {unevenness_class: 6}

  rail_profile:
    section: "7.3.2"
    figures: ["7-17", "7-18"]
    description: "Rail profile UIC 50, UIC 54, UIC 60 (Table 7-9)"
    reference_case: uic_60
    cases:
      uic_50: {rail_profile: uic_50}
      uic_54: {rail_profile: uic_54}
      uic_60: {}

  rail_pad_stiffness:
    section: "7.3.3"
    figures: ["7-19", "7-20"]
    description: "Rail pad stiffness (Table 7-10)"
    reference_case: reference
    cases:
      softer: {rail_pad: softer}
      reference: {}
      stiffer: {rail_pad: stiffer}

  sleeper_spacing:
    section: "7.3.4"
    figures: ["7-21", "7-22"]
    description: "Sleeper spacing 0.60, 0.65, 0.72 m"
    reference_case: spacing_0_65_m
    cases:
      spacing_0_60_m: {sleeper_spacing_m: 0.60}   # Sec. 7.3.4
      spacing_0_65_m: {}
      spacing_0_72_m: {sleeper_spacing_m: 0.72}   # Sec. 7.3.4

  track_stiffness:
    section: "7.3.5"
    figures: ["7-23", "7-24"]
    description: "Ballast, subballast and subgrade stiffness (Table 7-11)"
    reference_case: reference
    cases:
      softer: {substructure: softer}
      reference: {}
      stiffer: {substructure: stiffer}

  embankment:
    section: "7.3.6"
    figures: ["7-25", "7-26"]
    description: "Embankment material (Table 7-12), compared with the at-grade track"
    reference_case: at_grade
    cases:
      at_grade: {}
      soft: {embankment: soft}
      medium: {embankment: medium}
      stiff: {embankment: stiff}

  youngs_modulus:
    section: "7.4.1"
    figures: ["7-27", "7-28"]
    description: "Young's modulus of all ground layers x 0.8, 1.0, 1.2, 1.5 (Table 7-13)"
    reference_case: reference
    cases:
      softer: {soil_scale: {youngs_modulus_pa: 0.8}}     # Table 7-13: 120/240/800 MPa
      reference: {}                                      # Table 7-13: 150/300/1000 MPa
      stiffer: {soil_scale: {youngs_modulus_pa: 1.2}}    # Table 7-13: 180/360/1200 MPa
      stiffest: {soil_scale: {youngs_modulus_pa: 1.5}}   # Table 7-13: 225/450/1500 MPa

  poisson_ratio:
    section: "7.4.2"
    figures: ["7-29", "7-30"]
    description: "Poisson's ratio of all ground layers 0.25, 0.30, 0.35, 0.40"
    reference_case: reference
    cases:
      nu_0_25: {soil_set: {poisson_ratio: 0.25}}
      reference: {}
      nu_0_35: {soil_set: {poisson_ratio: 0.35}}
      nu_0_40: {soil_set: {poisson_ratio: 0.40}}

  density:
    section: "7.4.3"
    figures: ["7-31", "7-32"]
    description: "Density of all ground layers 1800, 2000, 2200, 2400 kg/m3"
    reference_case: reference
    cases:
      rho_1800: {soil_set: {density_kg_m3: 1800.0}}
      reference: {}
      rho_2200: {soil_set: {density_kg_m3: 2200.0}}
      rho_2400: {soil_set: {density_kg_m3: 2400.0}}

  damping_ratio:
    section: "7.4.4"
    figures: ["7-33", "7-34"]
    description: "Rayleigh beta of all ground layers 0.0002, 0.0003, 0.0004, 0.0005 s"
    reference_case: reference
    cases:
      beta_0_0002_s: {soil_set: {rayleigh_beta_s: 2.0e-4}}
      beta_0_0003_s: {soil_set: {rayleigh_beta_s: 3.0e-4}}
      reference: {}
      beta_0_0005_s: {soil_set: {rayleigh_beta_s: 5.0e-4}}

  under_sleeper_pad:
    section: "8.1"
    figures: ["8-1", "8-2"]
    description: "Under sleeper pads (Table 8-1), compared with the reference track"
    reference_case: none
    cases:
      none: {}
      soft: {under_sleeper_pad: soft}
      medium: {under_sleeper_pad: medium}
      stiff: {under_sleeper_pad: stiff}

  under_ballast_mat:
    section: "8.2"
    figures: ["8-3", "8-4"]
    description: "Under ballast mats (Table 8-2), compared with the reference track"
    reference_case: none
    cases:
      none: {}
      soft: {under_ballast_mat: soft}
      medium: {under_ballast_mat: medium}
      stiff: {under_ballast_mat: stiff}

  trench:
    section: "8.3"
    figures: ["8-5", "8-6"]
    description: "Open trench 1.0 m and 2.0 m wide, 3.0 m deep, at 10.5 m"
    reference_case: none
    cases:
      none: {}
      width_1_0_m: {trench: width_1_0_m}
      width_2_0_m: {trench: width_2_0_m}
