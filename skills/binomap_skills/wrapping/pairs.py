"""The wrapping skill's task pairs (the paper's Table A), each defined once."""

from __future__ import annotations

from binomap_core.models import SkillCategory
from binomap_core.models.primitive import HyperValue
from binomap_core.tasks.model import YAWED, PlacementRange, TaskPair
from binomap_core.tasks.predicates import TargetGoal, UprightGoal

BALL_CARRY_XY_M = (0.0, 0.10)
"""Where the ball is carried, relative to its placement: 10 cm along task +y, towards the left arm,
on the line between the hands, so that each hand's path (squeeze, lift, carry) lies in one vertical
plane [m]."""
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


def task_pairs() -> list[TaskPair]:
    """The wrapping skill's task pairs."""
    return [
        TaskPair(
            "wrapping-ball",
            "wrapping",
            SkillCategory.COOPERATIVE,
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
            SkillCategory.COOPERATIVE,
            None,
            "basket",
            "inverted",
            UprightGoal(),
            YAWED,
            "reorient a face-down basket to face-up",
            hyperparameters={"n_anchors": BASKET_ANCHORS, **BASKET_SECTION_RULES},
        ),
    ]
