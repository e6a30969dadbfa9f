# A ball, an upright mug and an upright pitcher of water on the default table, for the planner
# benchmark's instructions that cannot be done (benchmarks/planner/instructions.yaml): a ball is no
# container and holds nothing to pour, and it is wider than the mug. Nothing is planned in it.
kind: scene
schema_version: 1
name: ball-mug-pitcher
robot: dual_panda
objects:
  - name: ball
    category: ball
    size: base
    state: upright
    position_xy_m: [0.50, 0.15]
  - name: mug
    category: mug
    size: base
    state: upright
    position_xy_m: [0.55, -0.02]
  - name: pitcher
    category: pitcher
    size: base
    state: upright
    position_xy_m: [0.70, -0.13]
placement_region:
  x_min_m: 0.45
  x_max_m: 0.75
  y_min_m: -0.15
  y_max_m: 0.17
  yaw_min_rad: 0.0
  yaw_max_rad: 0.0
  clearance_m: 0.015
physics:
  solver_iterations: 150
cameras: []
