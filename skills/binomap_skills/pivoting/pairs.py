"""The pivoting skill's task pairs (the paper's Table A), each defined once."""

from __future__ import annotations

from binomap_core.models import SkillCategory
from binomap_core.tasks.model import YAWED, PlacementRange, TaskPair
from binomap_core.tasks.predicates import FaceGoal, UprightGoal

BOWL_ANCHORS = 8
"""Stage 2's intermediate orientation anchors n for the bowl flip [-].

Its motion rests, turns both hands 75 deg in 3 s and rests again; anchors chosen by positional
error say nothing about where that turn starts and ends, and with n = 3 SLERP cuts its corners
(refined orientation error 3.5-7.3 deg over seeds 0-2; n = 8: 3.5-3.6 deg). With n = 8 the learned
bowl used to fail, while the joint timing ran its faster turns several times slower than
demonstrated; since the timing keeps the demonstrated pace it verifies at seed 0 and runs 4/5 on
dual_panda and 3/5 on dual_xarm6 (n = 3: 4/5 and 0/5)."""
BOWL_SIZE_RULE = "symmetric"
"""Stage 3's size rule for the bowl flip: both hands move δ/2 each with the new surface.

Both hands squeeze the bowl and carry it through the flip, so that the inter-arm vector holds
their squeeze; ``primary_scale``, pivoting's default, scales that vector by s and so the squeeze
too (a smaller bowl's grip slipped at s = 0.79: 0/4 on the small bowl, 4-per-instance screening at
seed 0; ``symmetric``: 2/4)."""
BOWL_SQUEEZE_M = 0.004
"""Stage 3's extra squeeze of an unseen bowl (``squeeze_m``): its hands close 4 mm more than Eq. 5's
δ_size gives, 2 mm each [m].

The chord is measured on the slice at the contact height, while the fingers hold the bowl over
their height, down towards the wider rim: a bowl 2 mm smaller in radius measured δ = -2 mm where
its rim is 4 mm narrower, and its grip slipped at the start of the turn (2/8 flipped, seed 3; 4/8
with the squeeze). Over the seven unseen bowls, 4 trials each at seeds 0 (3 mm), 1 and 5: 63/84
with it, 58/84 without. A grip looser than verified loses the bowl, a tighter one costs only force;
6 mm was worse (13/28 at seed 1)."""
BOWL_LEVEL_GRIP = True
"""Stage 2 levels the bowl flip's grip (``level_grip``): both hands hold their mean height
throughout, as the designed squeeze does.

The demonstrated hands are not level: the learned left hand rode up to 6.2 mm above the right. In
failing trials the lifted bowl was held unevenly (61 N against 40 N) until the lower, right hand
let go; a succeeding one held 46-52 N on both. Learned with the level grip (the verifier then
accepts k = 3, not 4), 30 instance trials each at seeds 0 and 1: 59/60 against 49/60; category 50/70
against 49/70; on dual_xarm6 29/30 against 28/30."""
RAISE_SIZE_RULE = "pivot_frame"
"""Stage 3's size rule for the objects raised about a bottom edge, the lying box and bottle: both
hands are mapped in the frame of the object as it turns about its edge at the support.

The learned box primary rides one point of the box, 5 mm inside its near face at 75 % of its
thickness, through the whole 87 deg turn, and the support pins the far top corner; the bottle's
primary rides its cap end. ``primary_scale`` scales the arc about the support and a height rule
raises or scales it as a whole, so that the primary ends above or inside the new object. Over each
category, 10 trials per instance at seed 0:

- box: ``primary_scale`` with ``shift`` heights 4/70, ``pivot_frame`` 19/70. A thicker or wider box
  works (cereal 9/10, shoe 10/10); the thin ones (book, flat, slim: 3 and 2.5 cm against 4 cm) are
  raised to about 45 deg and fall back, and on the narrow ones (tea, small) the wrists meet
  (inter-arm gap).
- bottle: ``primary_scale`` with ``scale`` heights 14/70; ``pivot_frame`` with the near face moved
  by Eq. 5's δ (the slice at the contact height misses the neck) 17/70; with it moved by the whole
  bottle's length change 51/70 (every failure a planning one: the mini bottle's wrists meet, and a
  few placements are out of reach)."""
BOTTLE_PRESS_M = 0.005
"""Eq. 4's press for the lying bottle: every candidate's contact is set this far past the measured
surface (target gap d_k - 5 mm, from 0 to -3.8 mm over k = 1..10) [m].

The primary lifts the cap end round the base by friction, which needs a normal force; with Eq. 4's
gaps of 5 to 1.2 mm no candidate lifted it (not upright at every k, seed 0). Candidates at fixed
gaps on that demonstration: +1.2 mm not upright, -1 mm unreachable at one of the verifier's
placements, -2, -3 and -4 mm verified at all three."""


def task_pairs() -> list[TaskPair]:
    """The pivoting skill's task pairs."""
    return [
        TaskPair(
            "pivoting-bowl",
            "pivoting",
            SkillCategory.PRIMARY_SUPPORT,
            "right",
            "bowl",
            "inverted",
            UprightGoal(),
            PlacementRange(),
            "flip an upside-down bowl upright",
            hyperparameters={
                "n_anchors": BOWL_ANCHORS,
                "size_rule": BOWL_SIZE_RULE,
                "squeeze_m": BOWL_SQUEEZE_M,
                "level_grip": BOWL_LEVEL_GRIP,
            },
        ),
        TaskPair(
            "pivoting-box",
            "pivoting",
            SkillCategory.PRIMARY_SUPPORT,
            "right",
            "box",
            "face_down",
            FaceGoal(),
            YAWED,
            "raise a thin box lying flat to standing on a narrow face",
            hyperparameters={"size_rule": RAISE_SIZE_RULE},
        ),
        TaskPair(
            "pivoting-bottle",
            "pivoting",
            SkillCategory.PRIMARY_SUPPORT,
            "right",
            "bottle",
            "lying",
            UprightGoal(),
            YAWED,
            "help a lying bottle up onto its base",
            hyperparameters={"press_m": BOTTLE_PRESS_M, "size_rule": RAISE_SIZE_RULE},
        ),
    ]
