# A tiny ground for workflow tests (tests/test_workflow.py): overlay on config/config.yaml.
ground_mesh:
  size_x_m: 16.0
  size_y_m: 6.0
  spacing_m: 1.0
  nz_cells_per_layer: 5
  fd_scheme: w-afda               # 6 cells along y: too few for the sbp4 closures (8); the workflow tests test the mechanics
  ground_constraint_points: lattice
  track_ground_ties: lattice
  constraint_spacing_m: 2.0
  min_points_per_wavelength: 2.0
  f_max_hz:
    layer_1: 45.0
    other_layers: 50.0
    ground_coupling: 40.0
    ground_fixing: 30.0
    track_ground_coupling: 30.0
receivers:
  distances_m: [5.0, 7.0, 9.0, 11.0, 15.0]
  y_fraction: 0.5
  components: [x, y, z]
