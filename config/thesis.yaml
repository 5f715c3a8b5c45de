# =============================================================================
# railvib configuration -- THESIS preset (the thesis' own resolution; hours to days)
# =============================================================================
# An OVERLAY of config/config.yaml: it holds only the resolution keys whose values
# differ from the default preset. Snakemake reads config/config.yaml (the Snakefile's
# configfile) and deep-merges this file over it, mapping by mapping:
#
#   snakemake -c2 study_mesh_size --configfile config/thesis.yaml
#
# Every other key -- the thesis' tables (soils, tracks, trains, studies, ...), the
# time step, the receivers, and the resolution keys both presets share (size_x_m,
# nz_cells_per_layer, enrichment, fd_scheme, solver, ...) -- exists once, in
# config/config.yaml, with its source in the comment beside it
# (tests/test_config.py checks that this file holds only resolution sections and
# repeats no value of the default).
#
# DEFAULT vs THESIS resolution (config/config.yaml reduces this one):
#   mesh_study   thesis 25 x 50.05 x 2 m, spacings 0.5-2.0 m, modes to 100 Hz
#                (default: 10 x 20 x 2 m, spacings 1.0-2.0 m, modes to 60 Hz)
#   ground_mesh  thesis 25 x 50.05 m, 0.65 m, cut-offs 100/110/90/89 Hz
#                (default: 25 x 20.15 m plan, 1.0 m, cut-offs x 0.4)
#   track_mesh   thesis 0.10 m elements, modes to 110 Hz (assumed)
#                (default: 0.20 m, 44 Hz); the embankment block keeps the default's
#                track_mesh.embankment_element_size_m
# =============================================================================

preset: thesis

# Sec. 4.6: modal analysis of one free soil block for several in-plane mesh sizes
# (Figures 4-5 and 4-6), at the thesis' own size (E, nu, rho, nz_cells as in
# config/config.yaml; V_S = 196.1 m/s). The thesis varies the mesh "between 0.5 m
# and 2.0 m" and names 0.5, 0.8 (its optimum), 1.1 (divergence before 100 Hz above
# it) and 2.0 m; the figures are missing, so the intermediate values 0.65 (the
# chain's mesh), 1.0, 1.25 and 1.5 m are ASSUMED. Points per shear wavelength at
# 100 Hz: 0.5 m 3.9, 0.65 m 3.0, 0.8 m 2.5, 1.1 m 1.8, 2.0 m 0.98 (f_res = V_S/(5 h):
# 78, 60, 49, 36, 20 Hz). Cells per direction = round(size / spacing).
mesh_study:
  size_m: [25.0, 50.05, 2.0]      # [lx, ly, lz], Sec. 4.6
  spacings_m: [0.5, 0.65, 0.8, 1.0, 1.1, 1.25, 1.5, 2.0]   # in-plane (x and y) mesh sizes, Sec. 4.6
  f_max_hz: 100.0                 # Sec. 4.6: comparison up to 100 Hz

# The ground block of the chain (Sec. 5.4, Figure 5-7) at the thesis' resolution.
# In-plane cells per direction = round(size / spacing), actual spacing = size / cells:
# 25 m at 0.65 m -> 38 cells of 0.658 m, 50.05 m -> 77 cells (docs/wafda.md "Grid
# layout": 74,070 DOFs for layer 1). The z extent is the sum of the layer thicknesses
# of the case's soil, each layer discretized with nz_cells_per_layer cells.
# f_res = V_S/(5 h): reference layer 1 (V_S 169.8 m/s) 51.6 Hz; softest layer of any
# case (Table 6-1 layer 1, V_S 148.7 m/s) 45.2 Hz; at the 100 Hz cut-off that layer
# has 2.3 points per shear wavelength (about 10 % dispersion error, docs/wafda.md).
ground_mesh:
  size_y_m: 50.05                 # Sec. 5.3/5.4: 50.05 m = 77 sleepers x 0.65 m
  spacing_m: 0.65                 # Sec. 5.7: finite difference mesh size 0.65 m
  constraint_spacing_m: 1.95       # Sec. 3.10 reduced constraint points for coupling and fixing; 3 cells of 0.65 m; the thesis does not print its reduced point set (Sec. 3.10)
  # The thesis' scheme and reduced constraint points, not the default's sbp4 / all: at
  # this size every-point coupling does not fit in 24 GB (estimate, not run: an
  # interface of 3 x 40 x 79 = 9.5k DOFs; 19k enrichment vectors per layer; the
  # bordered coupling's constraint rows alone 19k x 87k stacked modes = 13 GB dense);
  # docs/fd_scheme.md, README "Limits".
  fd_scheme: w-afda
  ground_constraint_points: lattice
  track_ground_ties: lattice       # the residual ties need the held SBP ground's statics (not at this size)
  f_max_hz:                       # mode cut-offs of the chain (= frequency_limits_hz)
    layer_1: 100.0                # Sec. 5.7
    other_layers: 110.0           # Sec. 5.7
    ground_coupling: 90.0         # Sec. 5.7
    ground_fixing: 89.0           # Sec. 5.7
    track_ground_coupling: 89.0   # not printed; assumed = ground_fixing (Sec. 6.2.2: model range 0-89 Hz)

# FE track model (Sec. 5.3): "Element mesh size taken 0.10 m for all solid and beam
# elements". Track mode cut-off not printed; ASSUMED 110 Hz.
track_mesh:
  element_size_m: 0.1             # Sec. 5.3
  f_max_hz: 110.0                 # ASSUMED (frequency_limits_hz.track)
