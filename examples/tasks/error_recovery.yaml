# The paper's error-recovery application: a mug lies toppled beside a pitcher of water (40
# spheres). The learned poking primitive sets the mug upright; then the right arm grasps the
# pitcher round its body from the side, pours into the mug and puts the pitcher back. The pour is judged by `contains`: at least
# 70 % of the water inside the mug, the mug upright.
kind: task
schema_version: 1
name: error-recovery
scene: mug_and_pitcher.yaml
steps:
  - skill: poking
    object: mug
    primitive: ../../out/primitives/{robot}/poking-mug.json
    retry: 2
    post:
      - {predicate: upright, object: mug}
  - move: home
  - grasp: pitcher
    approach: side
    facing: mug
    retry: 1
  - lift: pitcher
    height_m: 0.05
  - pour: pitcher
    into: mug
    post:
      - {predicate: contains, object: mug, other: pitcher}
  - place: pitcher
    at_xy_m: [0.70, -0.13]
  - release: pitcher
