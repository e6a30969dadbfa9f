# Flip two inverted bowls upright, one after the other, then check both.
# The primitive is the one `binomap learn` writes for pivoting-bowl; {robot} is the task's robot.
kind: task
schema_version: 1
name: flip-two-bowls
scene: two_bowls.yaml
steps:
  - skill: pivoting
    object: bowl_a
    primitive: ../../out/primitives/{robot}/pivoting-bowl.json
    retry: 2
  - skill: pivoting
    object: bowl_b
    primitive: ../../out/primitives/{robot}/pivoting-bowl.json
    retry: 2
  - check: upright
    object: bowl_a
  - check: upright
    object: bowl_b
