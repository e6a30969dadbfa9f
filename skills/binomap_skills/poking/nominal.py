"""Poking (single arm, right hand): a toppled cup or mug uprighted by hooking the rim through the
mouth. The left arm stays parked.

The toppled cup lies with its axis along -y from its bottom (at the placement) to the mouth (at
y = -h, towards the right arm). The right finger, pitched down, passes under the top of the rim
into the mouth, so that the rim rests on the finger's upper face. The finger then lifts: the cup
turns about its bottom edge on the table while the finger turns about the rim, from its entry
pitch to vertical, and slides slowly out of the mouth, so that its friction on the rim pulls the
cup back towards the arm rather than shoving it away. The hand ends pointing down into the
standing cup, backs off the rim and pulls out upwards. The whole path lies in the object's y-z
plane.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from binomap_core.geometry.keyframes import HandKey, KeyTimeline, tcp_rotation, turn_about
from binomap_core.models import BimanualPrimitive, SkillCategory
from binomap_core.nominal.common import FINGER_HALF_DEPTH_M, FINGERTIP_BEYOND_TCP_M, object_geometry
from binomap_core.nominal.model import NominalMotion, TrialPlacement

PARK = HandKey(
    np.array([0.0, 0.28, 0.30]), tcp_rotation(np.array([0.0, 0.0, -1.0]), np.array([-1.0, 0.0, 0.0]))
)
"""The idle left arm's pose, high above its own side of the table [m]."""
ENTRY_PITCH_RAD = math.radians(64.0)
"""The finger's pitch below the horizontal when it enters the mouth [rad]. Pointing away from its
base this low, the Panda hand needs ``panda_joint6`` beyond its limit below about 56 deg on the
arm's plain branch (lower pitches exist only on contorted branches that most placements cannot
reach from home), and a few degrees above that limit placements nearer the base are still out of
reach."""
FINGER_HALF_WIDTH_M = 0.024
"""Half width of the closed Panda fingers along the jaws' closing axis where the rim rests on them
[m]. The fingers taper from 26 mm at their base to 14 mm at the tip (collision mesh). Their upper
face, wider than the rim's top, rests on the rim at two points this far either side of the top;
higher up the tapered fingers would wedge in the rim and shove the cup away."""
HOOK_FROM_TIP_M = 0.03
"""Where the rim first rests on the finger's upper face, measured from the fingertip [m]. The palm
(46 mm behind the tip) then stays above the rim."""
SLIDE_M = 0.012
"""How far the rim slides along the finger towards its tip during the turn [m]."""
LIP_GAP_M = 0.003
"""Clearance between the finger's upper face and the rim while the finger enters [m]."""
LIP_PRESS_M = 0.003
"""How far the finger is lifted past touching the rim before the turn [m]."""
ENTRY_M = 0.07
"""Travel of the finger along its axis into the mouth; the start is clear of the rim [m]."""
TURN_RAD = math.radians(90.0)
"""How far the hooked cup is turned about its bottom edge [rad]."""
STEPS = 9
"""Keys along the turn [-]."""
TURN_S = 3.0
"""Duration of the turn [s]."""
RELEASE_M = 0.005
"""How far the finger backs off the rim before it is pulled out [m]."""
WITHDRAW_M = 0.05
"""Pull-out of the finger along its axis after the turn [m]."""


def _hook_key(lip: np.ndarray, pitch_rad: float, from_tip_m: float) -> HandKey:
    """The TCP key of a finger pitched ``pitch_rad`` [rad] down from +y whose upper face touches
    ``lip`` (3,) [m] ``from_tip_m`` [m] from the fingertip (jaws closing along x)."""
    approach = np.array([0.0, math.cos(pitch_rad), -math.sin(pitch_rad)])
    rot = tcp_rotation(approach, np.array([1.0, 0.0, 0.0]))
    upper = rot.as_matrix()[:, 0]
    return HandKey(lip + (from_tip_m - FINGERTIP_BEYOND_TCP_M) * approach - FINGER_HALF_DEPTH_M * upper, rot)


def _turned_key(lip: np.ndarray, fraction: float) -> HandKey:
    """The finger's key ``fraction`` (in [0, 1]) of the way through the turn: the cup turned by that
    share of :data:`TURN_RAD` about its bottom edge (the object origin), the finger pitched that
    share of the way from :data:`ENTRY_PITCH_RAD` to vertical about the rim point ``lip`` (3,) [m],
    the rim slid that share of :data:`SLIDE_M` towards the fingertip, pressed :data:`LIP_PRESS_M`."""
    hooked = _hook_key(lip, ENTRY_PITCH_RAD, HOOK_FROM_TIP_M - SLIDE_M * fraction)
    hooked = hooked.moved(LIP_PRESS_M * hooked.rotation.as_matrix()[:, 0])
    turn = TURN_RAD * fraction
    pitch_change = (0.5 * math.pi - ENTRY_PITCH_RAD) * fraction
    return hooked.transformed(
        turn_about([-turn, 0.0, 0.0], np.zeros(3)) @ turn_about([turn - pitch_change, 0.0, 0.0], lip)
    )


def _cup(category: str, size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    s = dict(size)
    r, h, wall = s["radius"], s["height"], s["wall"]
    # Toppled: the body origin (the bottom's centre) is at the placement and the bottom edge on the
    # table there; the axis lies along -y at height r, the mouth at y = -h. The finger's upper face
    # meets the inner rim where the rim's chord is as wide as the finger.
    lip = np.array([0.0, -h, r + math.sqrt((r - wall) ** 2 - FINGER_HALF_WIDTH_M**2)])
    touch = _hook_key(lip, ENTRY_PITCH_RAD, HOOK_FROM_TIP_M)
    axes = touch.rotation.as_matrix()
    inside = touch.moved(-LIP_GAP_M * axes[:, 0])
    line = KeyTimeline(PARK, inside.moved(-ENTRY_M * axes[:, 2]))
    line.to(1.0, PARK, inside)
    line.to(0.3, PARK, _turned_key(lip, 0.0))
    for k in range(1, STEPS + 1):
        line.to(TURN_S / STEPS, PARK, _turned_key(lip, k / STEPS))
    last = line.last["right"]
    axes = last.rotation.as_matrix()
    off = last.moved(-(LIP_PRESS_M + RELEASE_M) * axes[:, 0])
    line.to(0.3, PARK, off)
    line.to(0.6, PARK, off.moved(-WITHDRAW_M * axes[:, 2]))
    primitive_line = line.transformed(placement.matrix())
    return primitive_line.primitive(
        "poking", SkillCategory.SINGLE_ARM, "right", object_geometry(category, s, placement)
    )


def cup(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """Pitched finger under the rim into the mouth, lift the rim, turn the cup about its bottom edge
    until it stands (the finger turning to vertical), back off the rim and pull out."""
    return _cup("cup", size, placement)


def mug(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """As :func:`cup`; the handle (on +x) stays clear of the hand, which works in the y-z plane."""
    return _cup("mug", size, placement)


def nominal_motions() -> list[NominalMotion]:
    """The nominal motion of each of the skill's task pairs (for the synthetic demonstrator only)."""
    return [
        NominalMotion(
            "poking-cup",
            cup,
            "fingertip into the mouth, hook the inner wall, turn about the bottom edge",
        ),
        NominalMotion("poking-mug", mug, "as the cup; the handle stays clear of the hand"),
    ]
