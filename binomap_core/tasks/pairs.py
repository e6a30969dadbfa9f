"""The paper's eight object-task pairs (its Table A), each defined once."""

from __future__ import annotations

import math

from binomap_core.models import SkillCategory
from binomap_core.models.primitive import HyperValue
from binomap_core.tasks.model import PlacementRange, TaskPair
from binomap_core.tasks.predicates import FaceGoal, PushGoal, TargetGoal, UprightGoal

PUSH_DISTANCE_M = 0.10
"""How far the heavy basket is pushed, along its own length axis (task +x at zero yaw) [m]."""
PUSH_SIZE_RULE = "proportional"
"""Stage 3's size rule for the push: the hands' gap scales with the basket's width, so that they
keep their fraction of the near wall.

The hands push the near wall at 15 cm apart on the 22 cm basket; ``symmetric``, the pushing
skill's default, closes them by the whole width change, and on the narrower baskets the wrists
came within the inter-arm gap (small 6/8, deep 7/8; wide, long and square 8/8 each: 8 trials per
instance at seed 0). ``proportional``: small 8/8, deep 7/8, the others 8/8."""
BALL_CARRY_XY_M = (0.0, 0.10)
"""Where the ball is carried, relative to its placement: 10 cm along task +y, towards the left arm,
on the line between the hands, so that each hand's path (squeeze, lift, carry) lies in one vertical
plane [m]."""
YAWED = PlacementRange(half_yaw_rad=math.radians(15.0))
"""Placements of objects whose yaw matters: +-3 cm and +-15 deg."""
BASKET_ANCHORS = 22
"""Stage 2's intermediate orientation anchors n for the face-down basket [-].

Its 17 s contact window holds two grips, each turning the hands from -20 to 60 deg, and two swings
back between them: four turns, which SLERP through 3 anchors flattens (refined orientation error
24.3-24.6 deg on seeds 0-1). Over seeds 0-2: n = 14 gives 4.0-5.3 deg, n = 18 3.7-4.5 deg, n = 22
2.9-3.9 deg, n = 26 3.0-3.8 deg. The ball, the other wrapping pair, keeps n = 3."""
BASKET_SECTION_RULES: dict[str, HyperValue] = {
    "height_rule": "turned",
    "depth_rule": "scale",
    "squeeze_m": 0.012,
}
"""Stage 3's rules for the face-down basket: its motion in the vertical plane across the hands
follows the basket's section as it turns, and an unseen basket is squeezed 12 mm tighter than
Eq. 5's δ_size gives (6 mm each hand).

The hands turn the basket about the axis between them, twice: the first grip holds it face down,
the second stands on its end, where its height is its length. ``turned`` scales each waypoint's
height by the ratio of the two baskets' vertical extents at the turn the hands have given it
there; ``scale`` (its height ratio throughout) sent the deep basket's second grip 11 cm above the
designed one, ``turned`` to within 1 cm on every instance. Alone it screened 4/20 against about
7/20; the squeeze is what holds the unseen baskets (12 mm, 3 per instance: small 0/3, deep 3/3,
long 2/3; 8 and 16 mm each lost another instance). Category row (10 per instance, seed 0):
``scale`` without squeeze 12/50, this 28/50; held-out sizes no screening used (0.27 x 0.20 x
0.10, 0.32 x 0.24 x 0.14 and 0.26 x 0.19 x 0.13 m, 10 each at seed 7): 26/30 against 2/30."""
MUG_ARC_SCALE = False
"""Whether stage 3 scales the mug's poke arc with its length ((D + δ) / D): not.

The toppled cup's poke gains from it; the mug's, over its category (10 trials per instance, seed
0), does not: with it 38/60 (the tall and slim mugs 0/10, not upright; the jumbo 9/10), without it
50/60 (the jumbo 0/10, over-compression), both measured before poking's ``tip_carry``, which took
the translated poke to 60/60 (the scaled arc with the carry was not measured). Why the mug differs
from the cup was not found."""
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
    """The eight built-in task pairs."""
    single, primary, coop = SkillCategory.SINGLE_ARM, SkillCategory.PRIMARY_SUPPORT, SkillCategory.COOPERATIVE
    return [
        TaskPair(
            "poking-cup",
            "poking",
            single,
            "right",
            "cup",
            "toppled",
            UprightGoal(),
            YAWED,
            "upright a toppled plastic cup by hooking its rim through the mouth with a fingertip",
        ),
        TaskPair(
            "poking-mug",
            "poking",
            single,
            "right",
            "mug",
            "toppled",
            UprightGoal(),
            YAWED,
            "upright a toppled ceramic mug with a handle",
            hyperparameters={"arc_scale": MUG_ARC_SCALE},
        ),
        TaskPair(
            "pivoting-bowl",
            "pivoting",
            primary,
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
            primary,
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
            primary,
            "right",
            "bottle",
            "lying",
            UprightGoal(),
            YAWED,
            "help a lying bottle up onto its base",
            hyperparameters={"press_m": BOTTLE_PRESS_M, "size_rule": RAISE_SIZE_RULE},
        ),
        TaskPair(
            "pushing-heavy_basket",
            "pushing",
            coop,
            None,
            "heavy_basket",
            "upright",
            PushGoal((PUSH_DISTANCE_M, 0.0)),
            YAWED,
            "push a heavy basket with a loose load a set distance without tipping the load",
            solver_iterations=50,
            hyperparameters={"size_rule": PUSH_SIZE_RULE},
        ),
        TaskPair(
            "wrapping-ball",
            "wrapping",
            coop,
            None,
            "ball",
            "upright",
            TargetGoal(BALL_CARRY_XY_M),
            PlacementRange(),
            "move a smooth ball by supporting it from both sides and below",
        ),
        TaskPair(
            "wrapping-basket",
            "wrapping",
            coop,
            None,
            "basket",
            "inverted",
            UprightGoal(),
            YAWED,
            "reorient a face-down basket to face-up",
            hyperparameters={"n_anchors": BASKET_ANCHORS, **BASKET_SECTION_RULES},
        ),
    ]
