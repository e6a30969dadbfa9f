"""Pushing (dual-arm cooperative): the heavy basket pushed along +x by both hands on its -x wall."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from binomap_core.geometry.keyframes import HandKey, KeyTimeline, tcp_rotation
from binomap_core.models import ARMS, BimanualPrimitive, SkillCategory
from binomap_core.nominal.common import FINGERTIP_BEYOND_TCP_M, SIDE, object_geometry
from binomap_core.nominal.model import NominalMotion, TrialPlacement
from binomap_core.objects.containers import RIM_WIDTH_M
from binomap_skills.pushing.pairs import PUSH_DISTANCE_M

HAND_Y_M = 0.085
"""Lateral position of each hand on the wall [m]."""
FINGER_OUTER_M = 0.022
"""TCP to the outer face of the closed fingers along the closing axis [m] (Panda: 18-26 mm, tapered)."""
TIP_BELOW_TOP_M = 0.035
"""Fingertips this far below the basket's top: the fingers press the rim, the palm (46 mm above the
tip, 11 mm proud of the fingers) stays above it [m]."""
GAP_M = 0.02
"""Gap between the fingers and the rim before the push [m]."""
PRESS_M = 0.003
"""How far the push goes beyond the set distance, to take up the contact [m]."""


def heavy_basket(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """Both hands vertical, jaws closing along x, the outer faces of the front fingers against the -x
    rim (the hands are 20 cm wide along x and 6 cm thick along y, so they fit side by side on the wall,
    the palms above the basket); push along +x by the set distance and back off, so that each hand
    moves on one line."""
    s = dict(size)
    rim_x = -0.5 * s["length"] - RIM_WIDTH_M
    tip_z = s["height"] - TIP_BELOW_TOP_M
    down = np.array([0.0, 0.0, -1.0])
    rot = tcp_rotation(down, np.array([1.0, 0.0, 0.0]))
    start = {
        a: HandKey(
            np.array([rim_x - FINGER_OUTER_M - GAP_M, SIDE[a] * HAND_Y_M, tip_z])
            - FINGERTIP_BEYOND_TCP_M * down,
            rot,
        )
        for a in ARMS
    }
    push = np.array([GAP_M + PUSH_DISTANCE_M + PRESS_M, 0.0, 0.0])
    line = KeyTimeline(start["left"], start["right"])
    line.to(0.5, start["left"].moved([GAP_M, 0.0, 0.0]), start["right"].moved([GAP_M, 0.0, 0.0]))
    line.to(2.5, start["left"].moved(push), start["right"].moved(push))
    back = push - np.array([GAP_M, 0.0, 0.0])
    line.to(0.5, start["left"].moved(back), start["right"].moved(back))
    return line.transformed(placement.matrix()).primitive(
        "pushing", SkillCategory.COOPERATIVE, None, object_geometry("heavy_basket", s, placement)
    )


def nominal_motions() -> list[NominalMotion]:
    """The nominal motion of each of the skill's task pairs (for the synthetic demonstrator only)."""
    return [
        NominalMotion("pushing-heavy_basket", heavy_basket, "both hands on the -x wall, push +x"),
    ]
