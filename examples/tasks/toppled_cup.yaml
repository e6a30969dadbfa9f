# One toppled cup in the middle of the default table, for examples/tasks/poke_cup.yaml.
kind: scene
schema_version: 1
name: toppled-cup
robot: dual_panda
objects:
  - name: cup
    category: cup
    size: base
    state: toppled
    position_xy_m: [0.55, 0.0]
placement_region:
  x_min_m: 0.48
  x_max_m: 0.62
  y_min_m: -0.08
  y_max_m: 0.08
  yaw_min_rad: -0.5
  yaw_max_rad: 0.5
  clearance_m: 0.02
physics:
  solver_iterations: 150
cameras: []
