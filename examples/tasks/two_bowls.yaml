# Two inverted bowls on the default table, one behind the other between the arms, 20 cm apart
# (a base bowl is 16 cm across; pivoting's hands reach 10 cm back from a bowl's centre, 8-12 cm to
# its sides), for examples/tasks/flip_two_bowls.yaml. With `binomap run --seed K` each bowl is
# drawn from its own region, the pair kept 2 cm apart.
kind: scene
schema_version: 1
name: two-bowls
robot: dual_panda
table:
  size_m: [0.8, 1.2, 0.04]
  top_height_m: 0.75
  centre_xy_m: [0.55, 0.0]
objects:
  - name: bowl_a
    category: bowl
    size: base
    state: inverted
    position_xy_m: [0.65, 0.0]
    placement_region: {x_min_m: 0.63, x_max_m: 0.71, y_min_m: -0.08, y_max_m: 0.08}
  - name: bowl_b
    category: bowl
    size: base
    state: inverted
    position_xy_m: [0.45, 0.0]
    placement_region: {x_min_m: 0.39, x_max_m: 0.47, y_min_m: -0.08, y_max_m: 0.08}
placement_region:
  x_min_m: 0.39
  x_max_m: 0.71
  y_min_m: -0.08
  y_max_m: 0.08
  yaw_min_rad: -0.5
  yaw_max_rad: 0.5
  clearance_m: 0.02
physics:
  timestep_s: 0.004166666666666667
  solver_iterations: 150
cameras: []
