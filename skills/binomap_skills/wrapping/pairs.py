"""The wrapping skill's task pairs (the paper's Table A), each defined once."""

from __future__ import annotations

from binomap_core.models import SkillCategory
from binomap_core.models.primitive import HyperValue
from binomap_core.tasks.model import NARROW, NARROW_YAWED, TaskPair
from binomap_core.tasks.predicates import TargetGoal, UprightGoal

BALL_CARRY_XY_M = (0.0, 0.10)
"""Where the ball is carried, relative to its placement: 10 cm along task +y, towards the left arm,
on the line between the hands, so that each hand's path (squeeze, lift, carry) lies in one vertical
plane [m]."""
BASKET_ANCHORS = 22
"""Stage 2's intermediate orientation anchors n for the face-down basket [-].

Its contact window holds two grips, each turning the hands from -20 to 60 deg, and two swings back
between them: four turns, which SLERP through the paper's n = 3 anchors flattens. 22 anchors follow
all four; the ball, the other wrapping pair, keeps n = 3."""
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
there, so that the second grip follows the basket's length, and ``scale`` depths move the lift and
the second grip with its depth. Eq. 5's chord is measured on one slice while the fingers squeeze
the walls over their height; a grip looser than verified drops an unseen basket, so it is squeezed
with a margin."""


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
            NARROW,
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
            NARROW_YAWED,
            "reorient a face-down basket to face-up",
            hyperparameters={"n_anchors": BASKET_ANCHORS, **BASKET_SECTION_RULES},
        ),
    ]
