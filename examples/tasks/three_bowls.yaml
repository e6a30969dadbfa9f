# Three inverted bowls on the default table, in a row between the arms, 23 cm apart: bowl_a at the
# far end, bowl_c at the near end. A base bowl is 16 cm across and pivoting's hands stay on the
# near half of a bowl, 8-12 cm to either side of its centre, so a neighbour 23 cm away is clear of
# them. The row spans 54 cm of table; `binomap workspace --skill pivoting --object bowl --grid
# 28,24,4` reaches a bowl 24 cm either side of the table centre only within 8-12 cm of the middle
# line, so each bowl has a region of its own along that line, for `binomap run --seed K`.
# For examples/tasks/flip_three_bowls.yaml.
kind: scene
schema_version: 1
name: three-bowls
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
    position_xy_m: [0.78, 0.0]
    placement_region: {x_min_m: 0.77, x_max_m: 0.80, y_min_m: -0.04, y_max_m: 0.04}
  - name: bowl_b
    category: bowl
    size: base
    state: inverted
    position_xy_m: [0.55, 0.0]
    placement_region: {x_min_m: 0.53, x_max_m: 0.57, y_min_m: -0.06, y_max_m: 0.06}
  - name: bowl_c
    category: bowl
    size: base
    state: inverted
    position_xy_m: [0.32, 0.0]
    placement_region: {x_min_m: 0.29, x_max_m: 0.33, y_min_m: -0.06, y_max_m: 0.06}
placement_region:
  x_min_m: 0.29
  x_max_m: 0.81
  y_min_m: -0.06
  y_max_m: 0.06
  yaw_min_rad: -3.141592653589793
  yaw_max_rad: 3.141592653589793
  clearance_m: 0.0
physics:
  timestep_s: 0.004166666666666667
  solver_iterations: 150
cameras: []
