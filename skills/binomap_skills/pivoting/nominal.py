"""Pivoting (one arm manipulates, one stabilises): the upside-down bowl, the thin box, the lying bottle.

The object turns about a pivot on its +y bottom edge, on the table. The support (left) fingertip,
vertical, presses the object's +y side at its top edge (box, bottle: the face below the edge leans
away from the finger as the object turns) and follows that edge round the pivot, so that the edge
cannot slide away. The primary (right) fingertip presses the object's -y side with the front edge of
its pitched finger and carries it round the pivot, partly by friction; its hand pitches back with the
turn so that the same edge stays the contact. Before the support lets go (out along +y, then up) the
primary relaxes its press, so that the object alone does not slide; the primary carries it past the
tipping angle, then backs off.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from binomap_core.geometry.keyframes import (
    HandKey,
    KeyTimeline,
    keys_moved,
    keys_turned,
    tcp_rotation,
    turn_about,
)
from binomap_core.models import ARMS, Arm, BimanualPrimitive, Pose, SkillCategory
from binomap_core.nominal.common import (
    FINGER_HALF_DEPTH_M,
    FINGERTIP_BEYOND_TCP_M,
    PRESS_S,
    SIDE,
    TOUCH_GAP_M,
    object_geometry,
)
from binomap_core.nominal.model import NominalMotion, TrialPlacement
from binomap_core.objects import get_category
from binomap_core.objects.containers import Bowl
from binomap_core.robot.description import ArmSpec

FINGERTIP_CLOSING = np.array([1.0, 0.0, 0.0])
"""Closing axis of the fingertip hands: along x, so that the hands (about 6 cm thick across it and
20 cm wide along it) face each other thin side on [-]."""
CLEAR_M = 0.03
"""Clearance of the support's pre-contact pose (out along +y) and of the primary's back-off [m]."""
PRIMARY_PRE_CONTACT_M = np.array([0.0, -0.01, 0.03])
"""Offset of the primary's pre-contact pose from its contact: from above and a little behind, so
that an arm reaching close to its own base (a bottle's cap end) starts on a reachable branch [m]."""
WITHDRAW_M = np.array([0.0, 0.10, 0.06])
"""How the support's fingertip withdraws once it lets go: out along +y over the first half of the
rest of the arc (rising would drag the object up with it), then up [m]."""
STEP_RAD = math.radians(8.0)
"""Largest turn between two keys of the arc [rad]."""
ARC_RATE_RAD_S = math.radians(15.0)
"""Mean turn rate of the arc: faster arcs make the joint timing stretch the segments and overshoot
between waypoints [rad/s]."""
CONTACT_S = 0.8
"""Duration of the move from the pre-contact pose to contact [s]."""
BACK_OFF_S = 0.6
"""Duration of the primary's back-off [s]."""

PRESS_M = 0.004
"""How far each fingertip is pressed into the object by default [m]: the effective contact edge of
a closed Panda finger lies about 1.5 mm inside its modelled box, and the fingers' contact is soft
(30 kN/m), so this presses with some 10-40 N."""
PRIMARY_PITCH_RAD = math.radians(30.0)
"""Pitch of the primary hand from vertical towards the object (+y) at contact, by default [rad]."""
PRIMARY_TURN_SHARE = 0.35
"""Share of the object's turn by which the primary hand pitches back with it (a right Panda hand
pitches continuously to about -25 deg, away from the object) [-]."""
RELAX_RAD = math.radians(16.0)
"""Turn over which the primary's press is relaxed to zero before the support lets go [rad]."""


@dataclass(frozen=True)
class Pivot:
    """One pivoting motion in the object's frame (task axes, origin at the placement) [m, rad].

    Fields:
        edge: the pivot point on the table (3,) [m].
        support: the support's contact point on the object's +y side (3,) [m], just above the pivot.
        primary: the primary's contact point on the object's -y side (3,) [m].
        angle_rad: total turn about the pivot (x axis, tipping +z towards +y) [rad].
        hold_rad: turn until which the support holds; it then withdraws [rad].
        support_reach_m: how far the support's fingertip reaches below its contact point [m].
        press_m: how far each fingertip is pressed into the object [m].
        primary_pitch_rad: the primary hand's pitch from vertical towards the object at contact [rad].
    """

    edge: np.ndarray
    support: np.ndarray
    primary: np.ndarray
    angle_rad: float
    hold_rad: float
    support_reach_m: float = 0.0
    press_m: float = PRESS_M
    primary_pitch_rad: float = PRIMARY_PITCH_RAD


def _approach(pitch: float) -> np.ndarray:
    """The approach axis pitched by ``pitch`` [rad] from vertical towards +y [-]."""
    return np.array([0.0, math.sin(pitch), -math.cos(pitch)])


def front(pitch: float) -> np.ndarray:
    """The outward normal of the finger face that looks towards +y, hand pitched by ``pitch`` [-]."""
    return np.array([0.0, math.cos(pitch), math.sin(pitch)])


def _fingertip_key(tip: np.ndarray, pitch: float) -> HandKey:
    """The TCP with the closed fingers' tip centre at ``tip`` (3,) [m], the approach axis pitched by
    ``pitch`` [rad] from vertical towards +y."""
    approach = _approach(pitch)
    return HandKey(tip - FINGERTIP_BEYOND_TCP_M * approach, tcp_rotation(approach, FINGERTIP_CLOSING))


def _moved(T: np.ndarray, point: np.ndarray) -> np.ndarray:
    return T[:3, :3] @ point + T[:3, 3]


def _primary_pitch(pivot: Pivot, angle: float) -> float:
    """The primary hand's pitch [rad] at turn ``angle`` [rad]: from ``primary_pitch_rad`` towards the
    object, turning with the object by :data:`PRIMARY_TURN_SHARE`."""
    return pivot.primary_pitch_rad - PRIMARY_TURN_SHARE * angle


def _keys(pivot: Pivot, angle: float, press_m: float | None = None) -> tuple[HandKey, HandKey]:
    """Both fingertips at turn ``angle`` [rad]: the support's vertical finger with its -y face and the
    primary's pitched finger with its front (+y) bottom edge on their contact points turned about the
    pivot, each pressed by ``press_m`` (default: the pivot's) into the object [m]; the primary's
    press is relaxed over the :data:`RELAX_RAD` before the support lets go, so that the object alone
    does not slide."""
    T = turn_about([-angle, 0.0, 0.0], pivot.edge)  # about the edge, tipping +z towards +y
    press = np.array([0.0, pivot.press_m if press_m is None else press_m, 0.0])
    relax = min(1.0, max(0.0, (pivot.hold_rad - angle) / RELAX_RAD))
    pitch = _primary_pitch(pivot, angle)
    left = _moved(T, pivot.support - press) + np.array([0.0, FINGER_HALF_DEPTH_M, -pivot.support_reach_m])
    right = _moved(T, pivot.primary + relax * press) - FINGER_HALF_DEPTH_M * front(pitch)
    return _fingertip_key(left, 0.0), _fingertip_key(right, pitch)


def pivot_timeline(pivot: Pivot) -> KeyTimeline:
    """Both fingertips' keys: pre-contact, :data:`TOUCH_GAP_M` off the object, the press into it,
    the arc about the pivot in keys at most :data:`STEP_RAD` apart (the support follows up to
    ``hold_rad``, then withdraws by :data:`WITHDRAW_M`), the primary's back-off along its approach
    axis and up."""
    near_support, near_primary = _keys(pivot, 0.0, -TOUCH_GAP_M)
    line = KeyTimeline(near_support.moved([0.0, CLEAR_M, 0.0]), near_primary.moved(PRIMARY_PRE_CONTACT_M))
    line.to(CONTACT_S, near_support, near_primary)
    support, primary = _keys(pivot, 0.0)
    line.to(PRESS_S, support, primary)
    steps = max(1, math.ceil(pivot.angle_rad / STEP_RAD))
    hold_steps = min(steps - 1, math.floor(steps * pivot.hold_rad / pivot.angle_rad + 1e-9))
    held = support
    for k in range(1, steps + 1):
        angle = pivot.angle_rad * k / steps
        support, primary = _keys(pivot, angle)
        if k <= hold_steps:
            held = support
        else:
            share = (k - hold_steps) / (steps - hold_steps)
            support = held.moved(WITHDRAW_M * [0.0, min(1.0, 2.0 * share), max(0.0, 2.0 * share - 1.0)])
        line.to(pivot.angle_rad / steps / ARC_RATE_RAD_S, support, primary)
    last = line.last["right"]
    line.to(BACK_OFF_S, None, last.moved(-last.rotation.as_matrix()[:, 2] * CLEAR_M + [0.0, 0.0, CLEAR_M]))
    return line


def _primitive(
    pivot: Pivot, category: str, size: Mapping[str, float], placement: TrialPlacement
) -> BimanualPrimitive:
    moved = pivot_timeline(pivot).transformed(placement.matrix())
    return moved.primitive(
        "pivoting", SkillCategory.PRIMARY_SUPPORT, "right", object_geometry(category, size, placement)
    )


SUPPORT_REACH_M = 0.016
"""How far the support's vertical fingertip reaches below a box's or bottle's top +y edge: the face
below the edge leans away from the finger as the object turns, the edge stays on the finger [m]."""
EDGE_HOLD_RAD = math.radians(56.0)
"""Turn until which the support holds a box's or bottle's top +y edge [rad]."""

BOWL_GRIP_M = 0.012
"""Height above the table at which both vertical fingertips press the inverted bowl's dome at +-y
[m]: low, so that the dome's normal there is only 16 deg above horizontal and the squeeze barely
pushes the bowl down, but above the rim's rounding."""
BOWL_PRESS_M = 0.005
"""How far each fingertip is pressed into the bowl's dome [m]: the compliant polypropylene wall
(``bowl_polypropylene``) gives way, so that a Panda squeezes with some 100-130 N and the xArm's
closed fingers, 5 mm thicker than the Panda's for which the keys are built, with more."""
BOWL_LIFT_M = 0.08
"""Height by which both hands lift the squeezed bowl before turning it: its rim then clears the
table by about 1 cm throughout the turn [m]."""
BOWL_TURN_X_M = -0.10
"""Where along task x, from the placement, the lifted bowl is turned: nearer the xArm's shoulders,
whose wrists are out of reach at the end of the turn over the placement [m]."""
BOWL_TURN_RAD = math.radians(75.0)
"""How far both hands turn the squeezed bowl about the grasp axis (task y, tipping its foot towards
+x): past its 66 deg tipping angle on the rim (centre of mass 35 mm above the rim, rim radius
80 mm) [rad]."""
BOWL_TURN_STEP_RAD = math.radians(15.0)
"""Largest turn between two keys of the bowl's turn [rad]."""
BOWL_TURN_S = 3.0
"""Duration of the bowl's turn [s]."""
BOWL_MOVE_S = 1.5
"""Duration of the lift and of the descent of the squeezed bowl [s]."""
BOWL_SET_DOWN_M = 0.01
"""Height of the turned bowl's lowest rim point above the table when the hands open [m]."""
BOWL_OPEN_S = 0.5
"""Duration of the fingertips' opening along +-y [s]."""
BOWL_RISE_M = 0.05
"""How far the open fingertips rise at the end, back along the lift's line [m]."""
BOWL_RISE_S = 0.8
"""Duration of that rise [s]."""


def _dome_half_width(size: Mapping[str, float], z: float) -> float:
    """Half width of the inverted bowl's dome at height ``z`` above the table [m]."""
    cat = get_category("bowl")
    assert isinstance(cat, Bowl)
    s = dict(size)
    rho = cat.sphere_radius(s)
    centre_z = s["height"] - cat.sphere_centre_height(s)
    return math.sqrt(rho * rho - (z - centre_z) ** 2)


def _bowl_grip(size: Mapping[str, float], finger_half_depth_m: float) -> dict[Arm, HandKey]:
    """Each arm's vertical fingertip on its side (+-y) of the dome at :data:`BOWL_GRIP_M`, its
    face (``finger_half_depth_m`` [m] from the TCP) pressed :data:`BOWL_PRESS_M` into it."""
    half_width = _dome_half_width(size, BOWL_GRIP_M) - BOWL_PRESS_M + finger_half_depth_m
    return {a: _fingertip_key(np.array([0.0, SIDE[a] * half_width, BOWL_GRIP_M]), 0.0) for a in ARMS}


def _lowest_rim_z(radius: float, axis_z: float, angle: float) -> float:
    """Height [m] of the lowest rim point of an inverted bowl (rim radius ``radius`` [m]) turned by
    ``angle`` [rad] about a horizontal axis through its centre line, ``axis_z`` [m] above its rim."""
    return axis_z - radius * math.sin(angle) - axis_z * math.cos(angle)


def bowl(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """The bowl's flip (:func:`bowl_for_hand`) for the Panda's closed fingers."""
    return _bowl(size, placement, FINGER_HALF_DEPTH_M)


def bowl_for_hand(size: Mapping[str, float], placement: TrialPlacement, arm: ArmSpec) -> BimanualPrimitive:
    """The bowl's flip (:func:`_bowl`) for ``arm``'s closed fingers, whose faces are
    ``arm.finger_half_extents_m[0]`` from the TCP: the xArm's are 5 mm farther out than the
    Panda's, so keys built for the Panda would press it 10 mm into the dome instead of 5 mm."""
    return _bowl(size, placement, float(arm.finger_half_extents_m[0]))


def _bowl(
    size: Mapping[str, float], placement: TrialPlacement, finger_half_depth_m: float
) -> BimanualPrimitive:
    """Squeeze, lift, turn and set down the inverted bowl so that it falls onto its dome, which rolls
    it upright (fingers whose faces are ``finger_half_depth_m`` [m] from the TCP).

    Both vertical fingertips squeeze the dome low at +-y (from :data:`TOUCH_GAP_M` off it) and lift the bowl by :data:`BOWL_LIFT_M`
    while carrying it to :data:`BOWL_TURN_X_M`; the hands turn rigidly with it by
    :data:`BOWL_TURN_RAD` about the line through both TCPs (task y). They then lower it back along
    the lift's line until its lowest rim point is :data:`BOWL_SET_DOWN_M` above the table and open
    along +-y: past its tipping angle, it lands on its rim, falls onto its dome and rolls upright.
    Every stroke is along y or along the lift's line, so that each arm's path lies in one plane.
    The rim cannot be pivoted on the table instead (see docs/nominal-motions.md)."""
    s = dict(size)
    grip = _bowl_grip(s, finger_half_depth_m)
    out = {a: np.array([0.0, SIDE[a] * CLEAR_M, 0.0]) for a in ARMS}
    start = keys_moved(grip, out)
    line = KeyTimeline(start["left"], start["right"])
    line.go(CONTACT_S, keys_moved(grip, {a: out[a] * TOUCH_GAP_M / CLEAR_M for a in ARMS}))
    line.go(PRESS_S, grip)
    lift = np.array([BOWL_TURN_X_M, 0.0, BOWL_LIFT_M])
    lifted = keys_moved(grip, lift)
    line.go(BOWL_MOVE_S, lifted)
    axis = np.array([0.0, 0.0, grip["left"].position[2]]) + lift
    steps = max(1, math.ceil(BOWL_TURN_RAD / BOWL_TURN_STEP_RAD))
    for k in range(1, steps + 1):
        line.go(BOWL_TURN_S / steps, keys_turned(lifted, axis, BOWL_TURN_RAD * k / steps))
    rim = _lowest_rim_z(s["radius"], float(axis[2] - lift[2]), BOWL_TURN_RAD) + BOWL_LIFT_M
    down = keys_moved(line.last, lift * (BOWL_SET_DOWN_M - rim) / BOWL_LIFT_M)
    line.go(BOWL_MOVE_S, down)
    line.go(BOWL_OPEN_S, keys_moved(down, out))
    line.go(BOWL_RISE_S, keys_moved(line.last, lift * BOWL_RISE_M / float(np.linalg.norm(lift))))
    return line.transformed(placement.matrix()).primitive(
        "pivoting", SkillCategory.PRIMARY_SUPPORT, "right", object_geometry("bowl", s, placement)
    )


BOTTLE_TURN_RAD = math.radians(80.0)
"""How far the bottle is turned about its base edge: past its tipping angle (about 71 deg) [rad]."""
BOTTLE_PITCH_RAD = math.radians(15.0)
"""Pitch of the primary hand at the bottle's cap end, close to the right arm's base [rad]."""


def _bounds(category: str, size: Mapping[str, float], state: str) -> tuple[np.ndarray, np.ndarray]:
    """The object's box (lower, upper corners (3,)) in its frame at a zero placement in ``state`` [m]:
    the link origin sits on a face of the body, so a lying object is not centred on it."""
    cat = get_category(category)
    s = dict(size)
    at_origin = Pose(position=np.zeros(3), quaternion=np.array([0.0, 0.0, 0.0, 1.0]))
    return cat.world_bounds(s, cat.spawn_pose_matrix(s, at_origin, state))


def box(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """The box lies on a large face with its width along y: the support fingertip stops the +y long
    edge at its top, the primary fingertip pushes the -y side face near the top round the +y bottom
    edge by 90 deg, standing the box on its long narrow face."""
    s = dict(size)
    lo, hi = _bounds("box", s, "face_down")
    x, t = 0.5 * (lo[0] + hi[0]), hi[2]
    pivot = Pivot(
        edge=np.array([x, hi[1], 0.0]),
        support=np.array([x, hi[1], t]),
        primary=np.array([x, lo[1], 0.75 * t]),
        angle_rad=math.radians(90.0),
        hold_rad=EDGE_HOLD_RAD,
        support_reach_m=SUPPORT_REACH_M,
    )
    return _primitive(pivot, "box", s, placement)


def bottle(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """The bottle lies with its base at +y: the support fingertip stops the base at its top edge, the
    primary fingertip pushes the cap's end round the base's lower edge by 90 deg, standing the
    bottle up."""
    s = dict(size)
    lo, hi = _bounds("bottle", s, "lying")
    r = s["radius"]
    pivot = Pivot(
        edge=np.array([0.0, hi[1], 0.0]),
        support=np.array([0.0, hi[1], hi[2]]),
        primary=np.array([0.0, lo[1], r]),
        angle_rad=BOTTLE_TURN_RAD,
        hold_rad=EDGE_HOLD_RAD,
        support_reach_m=SUPPORT_REACH_M,
        primary_pitch_rad=BOTTLE_PITCH_RAD,
    )
    return _primitive(pivot, "bottle", s, placement)


def nominal_motions() -> list[NominalMotion]:
    """The nominal motion of each of the skill's task pairs (for the synthetic demonstrator only)."""
    return [
        NominalMotion(
            "pivoting-bowl",
            bowl,
            "squeeze the dome low at +-y, lift, turn 75 deg about the grasp axis, set it down past tipping",
            bowl_for_hand,
        ),
        NominalMotion(
            "pivoting-box",
            box,
            "hold the top +y edge (support), push the -y side face round the +y bottom edge by 90 deg",
        ),
        NominalMotion(
            "pivoting-bottle",
            bottle,
            "hold the base's top edge (support), push the cap end round the base's lower edge by 80 deg",
        ),
    ]
