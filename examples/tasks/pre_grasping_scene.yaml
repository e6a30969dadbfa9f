# One face-down basket in the middle of the default table, for pre_grasping.yaml. `binomap run
# --seed K` draws it within +-3 cm and turns it by up to 15 deg, the placements of the
# wrapping-basket pair.
kind: scene
schema_version: 1
name: pre-grasping
robot: dual_panda
objects:
  - name: basket
    category: basket
    size: base
    state: inverted
    position_xy_m: [0.55, 0.0]
placement_region:
  x_min_m: 0.52
  x_max_m: 0.58
  y_min_m: -0.03
  y_max_m: 0.03
  yaw_min_rad: -0.2618
  yaw_max_rad: 0.2618
  clearance_m: 0.0
physics:
  solver_iterations: 150
cameras: []
