# Flip three inverted bowls upright, far to near, then check all three. Each flip is retried up to
# twice; after a retry the remaining flips are planned again from where the bowls now are.
kind: task
schema_version: 1
name: flip-three-bowls
scene: three_bowls.yaml
steps:
  - skill: pivoting
    object: bowl_a
    primitive: ../../out/primitives/{robot}/pivoting-bowl.json
    retry: 2
  - skill: pivoting
    object: bowl_b
    primitive: ../../out/primitives/{robot}/pivoting-bowl.json
    retry: 2
  - skill: pivoting
    object: bowl_c
    primitive: ../../out/primitives/{robot}/pivoting-bowl.json
    retry: 2
  - check: upright
    object: bowl_a
  - check: upright
    object: bowl_b
  - check: upright
    object: bowl_c
