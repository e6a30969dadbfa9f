# The instructions of the planner benchmark (benchmarks/bench_planner.py), over the example scenes.
#
# Each names its scene (a key of `scenes`, relative to this file), its text, and either the step
# sequence the task must have (`expect`: a list, or a key of `sequences`) or the kind of refusal it
# must get (`refuse`: unknown_verb, not_perceived, ambiguous or infeasible). A step in a sequence is
# its type (or skill) and its objects, as bench_planner.py reads them from the loaded task: a
# `for_each` counts once per object it goes over; `perceive` and `check` steps are left out.
#
# `set: tuning` instructions were written first and the grammar planner was developed on them (one
# expectation was changed then: t10's grasp of bowl_small right after that bowl's flip has no
# `move: home` before it, as pre_grasping.yaml's grasp of the basket after its wrap has none);
# `set: held_out` ones were written at the same time, before the planner existed, and nothing in
# the planner was changed after its figures on them were seen. When the rearrangement scene came
# to list its bowls near end first (the order they are flipped in), the expected sequences over it
# (the shared `rearrangement`, t10 and h08) were reordered to match; the planner was not changed.
scenes:
  rearrangement: ../../examples/tasks/rearrangement_scene.yaml
  pre_grasping: ../../examples/tasks/pre_grasping_scene.yaml
  mug_and_pitcher: ../../examples/tasks/mug_and_pitcher.yaml
  two_bowls: ../../examples/tasks/two_bowls.yaml
  three_bowls: ../../examples/tasks/three_bowls.yaml
  toppled_cup: ../../examples/tasks/toppled_cup.yaml
  ball_mug_pitcher: scenes/ball_mug_pitcher.yaml

sequences:
  # examples/tasks/rearrangement.yaml, the bowls flipped near end first as its scene lists them,
  # without the `move: home` after the flips: the arms last flipped bowl_base, which the first
  # grasp takes (the planner goes home before a grasp only when the arms last acted on another
  # object or let one go)
  rearrangement:
    - pivoting bowl_small
    - pivoting bowl_large
    - pivoting bowl_base
    - grasp bowl_base
    - lift bowl_base
    - place bowl_base onto bowl_large
    - release bowl_base
    - move home
    - grasp bowl_small
    - lift bowl_small
    - place bowl_small onto bowl_base
    - release bowl_small
    - move home
  # examples/tasks/pre_grasping.yaml
  pre_grasping: [wrapping basket, grasp basket, lift basket]
  # examples/tasks/error_recovery.yaml
  error_recovery:
    - poking mug
    - move home
    - grasp pitcher
    - lift pitcher
    - pour pitcher into mug
    - place pitcher on table
    - release pitcher

instructions:
  # ---------------------------------------------------------------- tuning set
  - {id: t01, set: tuning, scene: rearrangement, text: "flip all the bowls and stack them", expect: rearrangement}
  - {id: t02, set: tuning, scene: rearrangement, text: "flip the bowls over, then stack them with the largest at the bottom", expect: rearrangement}
  - {id: t03, set: tuning, scene: rearrangement, text: "turn every bowl upright and then stack them", expect: rearrangement}
  - {id: t04, set: tuning, scene: rearrangement, text: "stack the bowls", expect: rearrangement}
  - {id: t05, set: tuning, scene: rearrangement, text: "first flip each bowl, then nest them into each other", expect: rearrangement}
  - {id: t06, set: tuning, scene: rearrangement, text: "flip the large bowl", expect: [pivoting bowl_large]}
  - {id: t07, set: tuning, scene: rearrangement, text: "flip the smallest bowl", expect: [pivoting bowl_small]}
  - {id: t08, set: tuning, scene: rearrangement, text: "turn over the small bowl and the large bowl", expect: [pivoting bowl_small, pivoting bowl_large]}
  - id: t09
    set: tuning
    scene: rearrangement
    text: "put the small bowl into the base bowl"
    expect: [pivoting bowl_small, pivoting bowl_base, move home, grasp bowl_small, lift bowl_small, place bowl_small onto bowl_base, release bowl_small]
  - id: t10
    set: tuning
    scene: rearrangement
    text: "flip all the bowls, then stack the small bowl on the base bowl"
    expect: [pivoting bowl_small, pivoting bowl_large, pivoting bowl_base, move home, grasp bowl_small, lift bowl_small, place bowl_small onto bowl_base, release bowl_small, move home]
  - {id: t11, set: tuning, scene: pre_grasping, text: "turn the basket over and pick it up with both hands", expect: pre_grasping}
  - {id: t12, set: tuning, scene: pre_grasping, text: "pick up the basket with both hands", expect: pre_grasping}
  - {id: t13, set: tuning, scene: pre_grasping, text: "wrap the basket upright, then lift it with both arms", expect: pre_grasping}
  - {id: t14, set: tuning, scene: pre_grasping, text: "turn the basket over", expect: [wrapping basket]}
  - {id: t15, set: tuning, scene: pre_grasping, text: "grasp the basket with both hands", expect: [wrapping basket, grasp basket]}
  - {id: t16, set: tuning, scene: pre_grasping, text: "pick up the basket", expect: pre_grasping}
  - {id: t17, set: tuning, scene: mug_and_pitcher, text: "stand the mug up and pour the pitcher into it", expect: error_recovery}
  - {id: t18, set: tuning, scene: mug_and_pitcher, text: "pour the pitcher into the mug", expect: error_recovery}
  - {id: t19, set: tuning, scene: mug_and_pitcher, text: "set the mug upright, then pour water from the pitcher into the mug", expect: error_recovery}
  - {id: t20, set: tuning, scene: mug_and_pitcher, text: "poke the mug upright", expect: [poking mug]}
  - {id: t21, set: tuning, scene: mug_and_pitcher, text: "fill the mug from the pitcher", expect: error_recovery}
  - {id: t22, set: tuning, scene: two_bowls, text: "flip both bowls", expect: [pivoting bowl_a, pivoting bowl_b]}
  - {id: t23, set: tuning, scene: three_bowls, text: "flip bowl_b", expect: [pivoting bowl_b]}
  - {id: t24, set: tuning, scene: three_bowls, text: "flip the far bowl then the near bowl", expect: [pivoting bowl_a, pivoting bowl_c]}
  - {id: t25, set: tuning, scene: three_bowls, text: "flip all three bowls", expect: [pivoting bowl_a, pivoting bowl_b, pivoting bowl_c]}
  - {id: t26, set: tuning, scene: toppled_cup, text: "poke the cup", expect: [poking cup]}
  - {id: t27, set: tuning, scene: toppled_cup, text: "stand the cup up", expect: [poking cup]}
  - {id: t28, set: tuning, scene: rearrangement, text: "juggle the bowls", refuse: unknown_verb}
  - {id: t29, set: tuning, scene: rearrangement, text: "flip the red bowl", refuse: not_perceived}
  - {id: t30, set: tuning, scene: ball_mug_pitcher, text: "stack the ball on the mug", refuse: infeasible}
  - {id: t31, set: tuning, scene: mug_and_pitcher, text: "pour the mug into the pitcher", refuse: infeasible}
  - {id: t32, set: tuning, scene: mug_and_pitcher, text: "push the mug", refuse: infeasible}
  - {id: t33, set: tuning, scene: rearrangement, text: "flip the bowl", refuse: ambiguous}
  - {id: t34, set: tuning, scene: rearrangement, text: "stack the cups", refuse: not_perceived}
  - {id: t35, set: tuning, scene: ball_mug_pitcher, text: "pour the pitcher into the ball", refuse: infeasible}
  - {id: t36, set: tuning, scene: mug_and_pitcher, text: "flip the pitcher", refuse: infeasible}
  - {id: t37, set: tuning, scene: mug_and_pitcher, text: "wrap the mug", refuse: infeasible}

  # ---------------------------------------------------------------- held-out set
  - {id: h01, set: held_out, scene: rearrangement, text: "please flip over every bowl and then stack them up, biggest at the bottom", expect: rearrangement}
  - {id: h02, set: held_out, scene: rearrangement, text: "right all three bowls, after that stack them", expect: rearrangement}
  - {id: h03, set: held_out, scene: rearrangement, text: "stack the bowls after flipping them", expect: rearrangement}
  - {id: h04, set: held_out, scene: rearrangement, text: "nest the bowls", expect: rearrangement}
  - {id: h05, set: held_out, scene: rearrangement, text: "turn the big bowl over", expect: [pivoting bowl_large]}
  - {id: h06, set: held_out, scene: rearrangement, text: "flip the medium bowl and the little one", expect: [pivoting bowl_base, pivoting bowl_small]}
  - {id: h07, set: held_out, scene: rearrangement, text: "could you flip the bowl in the middle", expect: [pivoting bowl_large]}
  - {id: h08, set: held_out, scene: rearrangement, text: "flip the bowls", expect: [pivoting bowl_small, pivoting bowl_large, pivoting bowl_base]}
  - {id: h09, set: held_out, scene: pre_grasping, text: "flip the basket and lift it with two hands", expect: pre_grasping}
  - {id: h10, set: held_out, scene: pre_grasping, text: "lift the basket using both arms", expect: pre_grasping}
  - {id: h11, set: held_out, scene: pre_grasping, text: "turn the basket face up, then pick it up bimanually", expect: pre_grasping}
  - {id: h12, set: held_out, scene: pre_grasping, text: "set the basket upright", expect: [wrapping basket]}
  - {id: h13, set: held_out, scene: mug_and_pitcher, text: "right the mug, then pour the pitcher into the mug", expect: error_recovery}
  - {id: h14, set: held_out, scene: mug_and_pitcher, text: "stand up the mug and then pour the jug into it", expect: error_recovery}
  - {id: h15, set: held_out, scene: mug_and_pitcher, text: "pour water into the mug from the pitcher", expect: error_recovery}
  - {id: h16, set: held_out, scene: mug_and_pitcher, text: "make the mug stand upright", expect: [poking mug]}
  - {id: h17, set: held_out, scene: toppled_cup, text: "upright the cup", expect: [poking cup]}
  - {id: h18, set: held_out, scene: toppled_cup, text: "poke the toppled cup upright", expect: [poking cup]}
  - {id: h19, set: held_out, scene: two_bowls, text: "turn both bowls over", expect: [pivoting bowl_a, pivoting bowl_b]}
  - {id: h20, set: held_out, scene: two_bowls, text: "flip bowl_a, then bowl_b", expect: [pivoting bowl_a, pivoting bowl_b]}
  - {id: h21, set: held_out, scene: three_bowls, text: "flip the nearest bowl", expect: [pivoting bowl_c]}
  - {id: h22, set: held_out, scene: three_bowls, text: "flip each of the bowls", expect: [pivoting bowl_a, pivoting bowl_b, pivoting bowl_c]}
  - {id: h23, set: held_out, scene: mug_and_pitcher, text: "stack the mug on the pitcher", refuse: infeasible}
  - {id: h24, set: held_out, scene: ball_mug_pitcher, text: "pour the ball into the mug", refuse: infeasible}
  - {id: h25, set: held_out, scene: rearrangement, text: "flip the green bowl", refuse: not_perceived}
  - {id: h26, set: held_out, scene: pre_grasping, text: "pick up the cup", refuse: not_perceived}
  - {id: h27, set: held_out, scene: pre_grasping, text: "throw the basket", refuse: unknown_verb}
  - {id: h28, set: held_out, scene: rearrangement, text: "stack the four bowls", refuse: not_perceived}
  - {id: h29, set: held_out, scene: pre_grasping, text: "push the basket", refuse: infeasible}
  - {id: h30, set: held_out, scene: rearrangement, text: "poke the bowls", refuse: infeasible}
