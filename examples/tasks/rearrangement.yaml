# The paper's rearrangement application: perceive every inverted bowl and flip each upright with
# the learned pivoting primitive, then stack them, largest at the bottom: the base bowl is grasped
# at its rim and set down into the large one, then the small one into the base one. Each flip and
# each grasp may be retried; a placing that misses is judged by `on_top` after the release.
kind: task
schema_version: 1
name: rearrangement
scene: rearrangement_scene.yaml
steps:
  - perceive: the inverted bowls
    category: bowl
    as: bowls
    all: true
  - for_each: bowls
    as: bowl
    steps:
      - skill: pivoting
        object: "{bowl}"
        primitive: ../../out/primitives/{robot}/pivoting-bowl.json
        retry: 2
        post:
          - {predicate: upright, object: "{bowl}"}
  - move: home
  - grasp: bowl_base
    retry: 1
  - lift: bowl_base
    height_m: 0.12
  - place: bowl_base
    onto: bowl_large
  - release: bowl_base
    post:
      - {predicate: on_top, object: bowl_base, other: bowl_large}
  - move: home
  - grasp: bowl_small
    retry: 1
  - lift: bowl_small
    height_m: 0.12
  - place: bowl_small
    onto: bowl_base
  - release: bowl_small
    post:
      - {predicate: on_top, object: bowl_small, other: bowl_base}
  - move: home
  - check: upright
    object: bowl_large
