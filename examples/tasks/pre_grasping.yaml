# The paper's pre-grasping application: a face-down basket cannot be grasped, so the learned
# wrapping primitive turns it face up first; then both arms grasp it, each pinching the rim of the
# wall on its own side (its rim bead), lift it 10 cm and hold it there for 2 s.
kind: task
schema_version: 1
name: pre-grasping
scene: pre_grasping_scene.yaml
steps:
  - skill: wrapping
    object: basket
    primitive: ../../out/primitives/{robot}/wrapping-basket.json
    retry: 2
    post:
      - {predicate: upright, object: basket}
  - grasp: basket
    arms: both
    force_n: 8    # the basket's thin walls give about 1 mm per N: a 30 N squeeze sinks through them
    retry: 1
  - lift: basket
    height_m: 0.10
    hold_s: 2.0
    post:
      - {predicate: lifted, object: basket}
