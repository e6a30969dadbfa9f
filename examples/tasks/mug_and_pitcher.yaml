# A toppled mug and, beside it, an upright pitcher holding its water (40 spheres), on the default
# table, for the error-recovery application. The mug lies as the poking-mug pair starts it: its
# bottom at its placement, its mouth 9.5 cm along -y (towards the right arm, which pokes) and its
# handle on +x; poked upright, it stands on its bottom, about where that lay (its centre 5 cm
# along +y). The pitcher stands 13 cm along -y, on the right arm's side, and 15 cm along +x,
# where the right arm can grasp it around its body (6.2 cm across, under the Panda's 8 cm jaw
# opening) and pour over the standing mug. It is off the line x = 0: the right arm reaches the
# mug from its base at y = -0.6 m over that line, and poking the mug pressed a pitcher standing
# on it, 19 cm along -y, into the table (341 N); 12 cm along +x its hand still brushed one, 15 cm
# along +x it touched none. The placement region is the mug's: its centre, where the mug lies,
# is the task frame's origin, where the poking-mug pair places its mug. `binomap run --seed K`
# draws the mug within +-2 cm and +-15 deg (the pair's yaws) and the pitcher, in a region of its
# own, within 1-2 cm of its spot, their footprint circles kept 1.5 cm apart.
kind: scene
schema_version: 1
name: mug-and-pitcher
robot: dual_panda
objects:
  - name: mug
    category: mug
    size: base
    state: toppled
    position_xy_m: [0.55, 0.0]
  - name: pitcher
    category: pitcher
    size: base
    state: upright
    position_xy_m: [0.70, -0.13]
    placement_region: {x_min_m: 0.69, x_max_m: 0.72, y_min_m: -0.14, y_max_m: -0.12}
placement_region:
  x_min_m: 0.53
  x_max_m: 0.57
  y_min_m: -0.02
  y_max_m: 0.02
  yaw_min_rad: -0.26
  yaw_max_rad: 0.26
  clearance_m: 0.015
physics:
  solver_iterations: 150
cameras: []
