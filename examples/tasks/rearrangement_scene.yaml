# Three inverted bowls of different sizes in a row between the arms, for rearrangement.yaml: the
# small one (12 cm across) at the near end (-x), the large one (19 cm) at the middle of the table and
# the base one (16 cm) at the far end, about 20 cm apart centre to centre. `binomap run --seed K`
# draws each within its own region along the middle line. The regions are where the learned flip
# stands a bowl of that size upright, measured along the table by `benchmarks/bench_flip_reach.py`:
# nearer the table's near edge than 17 cm from its centre (task-frame x < -0.17 m) the small bowl's
# flip throws it or leaves it on its side (record in
# benchmarks/results/flip-reach/). The three fit in the 44 cm between that line and the far end's
# reach, with at least 1.5 cm between neighbours. The scene's placement region stays centred on
# the table (x = 0.55 m): its centre is the task frame's origin, midway between the arms' bases.
# The objects are listed near end first, the order in which the task perceives and flips them: a
# flip sets a bowl down a few centimetres nearer the near edge (-x), so each bowl is flipped after
# the one nearer that edge has moved out of its way.
kind: scene
schema_version: 1
name: rearrangement
robot: dual_panda
objects:
  - name: bowl_small
    category: bowl
    size: small
    state: inverted
    position_xy_m: [0.39, 0.0]
    placement_region: {x_min_m: 0.38, x_max_m: 0.40, y_min_m: -0.05, y_max_m: 0.05}
  - name: bowl_large
    category: bowl
    size: large
    state: inverted
    position_xy_m: [0.585, 0.0]
    placement_region: {x_min_m: 0.57, x_max_m: 0.60, y_min_m: -0.05, y_max_m: 0.05}
  - name: bowl_base
    category: bowl
    size: base
    state: inverted
    position_xy_m: [0.805, 0.0]
    placement_region: {x_min_m: 0.79, x_max_m: 0.82, y_min_m: -0.04, y_max_m: 0.04}
placement_region:
  x_min_m: 0.27
  x_max_m: 0.83
  y_min_m: -0.06
  y_max_m: 0.06
  yaw_min_rad: -3.141592653589793
  yaw_max_rad: 3.141592653589793
  clearance_m: 0.0
physics:
  timestep_s: 0.004166666666666667
  solver_iterations: 150
cameras: []
