# Three inverted bowls of different sizes in a row between the arms, for rearrangement.yaml: the
# large one (19 cm across) in the middle of the table, where both arms reach it best, the base one
# (16 cm) at the far end and the small one (12 cm) at the near end, 23 cm apart centre to centre
# as in three_bowls.yaml. `binomap run --seed K` draws each within its own region along the middle
# line, where `binomap workspace --skill pivoting --object bowl` reaches.
# The objects are listed near end first, the order in which the task perceives and flips them: a
# flip sets a bowl down up to about 12 cm nearer the robot (-x), so each bowl is flipped after the
# one nearer the robot has moved out of its way.
kind: scene
schema_version: 1
name: rearrangement
robot: dual_panda
objects:
  - name: bowl_small
    category: bowl
    size: small
    state: inverted
    position_xy_m: [0.32, 0.0]
    placement_region: {x_min_m: 0.30, x_max_m: 0.34, y_min_m: -0.05, y_max_m: 0.05}
  - name: bowl_large
    category: bowl
    size: large
    state: inverted
    position_xy_m: [0.55, 0.0]
    placement_region: {x_min_m: 0.53, x_max_m: 0.57, y_min_m: -0.05, y_max_m: 0.05}
  - name: bowl_base
    category: bowl
    size: base
    state: inverted
    position_xy_m: [0.78, 0.0]
    placement_region: {x_min_m: 0.77, x_max_m: 0.80, y_min_m: -0.04, y_max_m: 0.04}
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
