# The default scene: a dual-arm robot at a table, one inverted bowl, and the front-left /
# front-right camera pair (cameras: [] means the defaults aimed at the placement region's centre).
kind: scene
schema_version: 1
name: default
robot: dual_panda
table:
  size_m: [0.8, 1.2, 0.04]
  top_height_m: 0.75
  centre_xy_m: [0.55, 0.0]
objects:
  - name: bowl
    category: bowl
    size: base
    state: inverted
    position_xy_m: [0.55, 0.0]
    yaw_rad: 0.0
placement_region:
  x_min_m: 0.48
  x_max_m: 0.62
  y_min_m: -0.08
  y_max_m: 0.08
  yaw_min_rad: -0.5
  yaw_max_rad: 0.5
  clearance_m: 0.02
physics:
  timestep_s: 0.004166666666666667
  solver_iterations: 50
  gravity_m_s2: -9.81
cameras: []
