# Poke a toppled cup upright: find it, poke it while it lies on the table, and insist that it ends
# upright and still, retrying the poke up to twice before giving up. Then a rod knocks it over
# again (a `disturb`, by contact only): the rod sweeps along -y, so the cup falls the way it lay at
# first, mouth to the right arm. The arms go home before the knock, out of the cameras' view (on
# dual_xarm6's shoulders the poking arm's retreat ends in front of both cameras). The check that it
# stands falls back to poking it upright once more, from wherever it landed.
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
  - move: home            # out of the cameras' view: the fallback below perceives the cup again
  - id: knock
    disturb: "{cup}"
    heading_deg: -90      # along -y: the cup falls with its mouth to -y, as it lay at first
    height_m: 0.09        # just below the rim of a 9.5 cm cup: it tips rather than slides
    speed_m_s: 0.8
    travel_m: 0.05
  - id: upright_again
    check: upright
    object: "{cup}"
    fallback:
      - id: re_poke
        skill: poking
        object: "{cup}"
        primitive: ../../out/primitives/{robot}/poking-cup.json
        post:
          - {predicate: upright, object: "{cup}"}
          - {predicate: at_rest, object: "{cup}"}
        retry: 2
