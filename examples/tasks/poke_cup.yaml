# Poke a toppled cup upright: find it, poke it while it lies on the table, and insist that it ends
# upright and still, retrying the poke up to twice before giving up.
kind: task
schema_version: 1
name: poke-cup
scene: toppled_cup.yaml
steps:
  - perceive: the toppled cup
    backend: sim
    category: cup
    as: cup
  - id: poke
    skill: poking
    object: "{cup}"
    primitive: ../../out/primitives/{robot}/poking-cup.json
    pre:
      - {predicate: on_table, object: "{cup}"}
    post:
      - {predicate: upright, object: "{cup}"}
      - {predicate: at_rest, object: "{cup}"}
    retry: 2
  - check: upright
    object: "{cup}"
