"""The pivoting skill's task pairs (the paper's Table A), each defined once."""

from __future__ import annotations

from binomap_core.models import SkillCategory
from binomap_core.tasks.model import NARROW, NARROW_YAWED, TaskPair
from binomap_core.tasks.predicates import FaceGoal, UprightGoal

BOWL_ANCHORS = 8
"""Stage 2's intermediate orientation anchors n for the bowl flip [-].

Its motion rests, turns both hands 75 deg in 3 s and rests again. Anchors chosen by positional error
say nothing about where that turn starts and ends, and through the paper's n = 3 SLERP cuts the
turn's corners; 8 anchors keep it."""
BOWL_SIZE_RULE = "symmetric"
"""Stage 3's size rule for the bowl flip: both hands move δ/2 each with the new surface.

Both hands squeeze the bowl and carry it through the flip, so that the inter-arm vector holds their
squeeze. Pivoting's ``pivot_frame`` is for an object turned about an edge on the table, and
``primary_scale`` would scale the inter-arm vector by s, and the squeeze with it: a smaller bowl's
grip would slip."""
BOWL_SQUEEZE_M = 0.004
"""Stage 3's extra squeeze of an unseen bowl (``squeeze_m``): its hands close 4 mm more than Eq. 5's
δ_size gives, 2 mm each [m].

The chord is measured on the slice at the contact height, while the fingers hold the bowl over
their height, down towards its wider rim: a bowl a little smaller in radius measures a δ smaller
than its rim's narrowing. A grip looser than verified loses the bowl at the start of the turn, a
tighter one costs only force."""
BOWL_LEVEL_GRIP = True
"""Stage 2 levels the bowl flip's grip (``level_grip``): both hands hold their mean height
throughout, as the designed squeeze does.

A demonstrator's hands are not level, and a bowl lifted by an uneven grip is held harder by the
higher hand until the lower one lets go."""
BOTTLE_PRESS_M = 0.005
"""Eq. 4's press for the lying bottle: every candidate's contact is set this far past the measured
surface (target gap d_k - 5 mm, from 0 to -3.8 mm over k = 1..10) [m].

The primary lifts the cap end round the base by friction, which needs a normal force from the start:
at Eq. 4's positive gaps no candidate presses."""
BOTTLE_TWO_SIDED = True
"""The bracket schedule searches the bottle's gap on both sides of d_1 (``two_sided``).

A bottle left lying says nothing of the way to go: the primary's finger may have missed the cap end
or shoved the bottle along its axis. On a demonstration whose every candidate left it lying (seed
9711, d 5 to 1.2 mm), the last candidate's primary moved out from the pivot by 8 mm stood it up,
by 5 mm lifted it only part way and by 12 mm missed it again: that one needed a wider gap, where
the bracket only narrows."""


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
            NARROW,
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
            NARROW_YAWED,
            "raise a thin box lying flat to standing on a narrow face",
        ),
        TaskPair(
            "pivoting-bottle",
            "pivoting",
            SkillCategory.PRIMARY_SUPPORT,
            "right",
            "bottle",
            "lying",
            UprightGoal(),
            NARROW_YAWED,
            "help a lying bottle up onto its base",
            hyperparameters={"press_m": BOTTLE_PRESS_M, "two_sided": BOTTLE_TWO_SIDED},
        ),
    ]
