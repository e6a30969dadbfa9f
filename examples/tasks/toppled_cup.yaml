# One toppled cup in the middle of the default table, for examples/tasks/poke_cup.yaml. Its mouth
# faces -y (towards the right arm, which pokes). `binomap run --seed K` draws it within +-7 cm and
# +-8 cm of the table's centre and turns it by up to 0.3 rad (17 deg) either way: the poke adapts
# to the yaw, but at 0.46-0.5 rad it pushed the cup aside in the seeds the example was designed on.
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
  yaw_min_rad: -0.3
  yaw_max_rad: 0.3
  clearance_m: 0.02
physics:
  solver_iterations: 150
cameras: []
