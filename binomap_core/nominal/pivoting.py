"""Pivoting (one arm manipulates, one stabilises): the upside-down bowl, the thin box, the lying bottle.

The object turns about a pivot point on its +y edge, where it touches the table. The support (left)
fingertip stops that edge from sliding: it touches the object's +y side just above the pivot and
turns rigidly with the object (the hand pitches towards the object). The primary (right) fingertip
pushes the object's -y side round the pivot. The support lets go (back along its approach axis) once
the push needs less friction than the table gives; the primary carries on past the tipping angle,
then backs off.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.models import BimanualPrimitive, Pose, SkillCategory
from binomap_core.nominal.common import FINGER_HALF_DEPTH_M, FINGERTIP_BEYOND_TCP_M, object_geometry
from binomap_core.nominal.keyframes import HandKey, KeyTimeline, tcp_rotation
from binomap_core.nominal.model import TrialPlacement
from binomap_core.objects import get_category

FINGERTIP_CLOSING = np.array([1.0, 0.0, 0.0])
"""Closing axis of the fingertip hands: along x, so that the hands (about 6 cm thick across it and
20 cm wide along it) face each other thin side on [-]."""
CLEAR_M = 0.03
"""Clearance of the pre-contact poses and of the primary's back-off [m]."""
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
"""How far each fingertip is pressed into the object [m]: the fingers' contact is soft (30 kN/m)."""
@dataclass(frozen=True)
class Pivot:
    """One pivoting motion in the object's frame (task axes, origin at the placement) [m, rad].

    Fields:
        edge: the pivot point on the table (3,) [m].
        support: the support's contact point on the object's +y side (3,) [m], just above the pivot.
        primary: the primary's contact point on the object's -y side (3,) [m].
        angle_rad: total turn about the pivot (x axis, tipping +z towards +y) [rad].
        hold_rad: turn until which the support holds; it then withdraws [rad].
        support_lean_rad: how far the support's finger leans back from the object at contact [rad].
        support_reach_m: how far the support's fingertip reaches below its contact point [m].
    """

    edge: np.ndarray
    support: np.ndarray
    primary: np.ndarray
    angle_rad: float
    hold_rad: float
    support_lean_rad: float = 0.0
    support_reach_m: float = 0.0


def _about_edge(edge: np.ndarray, angle: float) -> np.ndarray:
    """The rigid 4x4 rotation by ``angle`` [rad] about the task x axis through ``edge`` (3,) [m],
    tipping +z towards +y."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec([-angle, 0.0, 0.0]).as_matrix()
    T[:3, 3] = edge - T[:3, :3] @ edge
    return T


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


def _support_pitch(pivot: Pivot, angle: float) -> float:
    """The support hand's pitch [rad] at turn ``angle`` [rad]: leaning back from the object by
    ``support_lean_rad``, and then pitching further towards it as the object turns."""
    if pivot.support_lean_rad == 0.0:
        return 0.0
    return -pivot.support_lean_rad - SUPPORT_TURN_SHARE * angle


def _primary_pitch(angle: float) -> float:
    """The primary hand's pitch [rad] at turn ``angle`` [rad]: from :data:`PRIMARY_PITCH_RAD` towards
    the object, turning with the object by :data:`PRIMARY_TURN_SHARE`."""
    return PRIMARY_PITCH_RAD - PRIMARY_TURN_SHARE * angle


def _keys(pivot: Pivot, angle: float) -> tuple[HandKey, HandKey]:
    """Both fingertips at turn ``angle`` [rad]: the support's back (-y) bottom edge and the primary's
    front (+y) bottom edge on their contact points turned about the pivot, each pressed by
    :data:`PRESS_M` into the object; the primary's press is relaxed over the :data:`RELAX_RAD` before
    the support lets go, so that the object alone does not slide on the table."""
    T = _about_edge(pivot.edge, angle)
    press = np.array([0.0, PRESS_M, 0.0])
    relax = min(1.0, max(0.0, (pivot.hold_rad - angle) / RELAX_RAD))
    p_s, p_p = _support_pitch(pivot, angle), _primary_pitch(angle)
    left = _moved(T, pivot.support - press) + FINGER_HALF_DEPTH_M * front(p_s) - [0.0, 0.0, pivot.support_reach_m]
    right = _moved(T, pivot.primary + relax * press) - FINGER_HALF_DEPTH_M * front(p_p)
    return _fingertip_key(left, p_s), _fingertip_key(right, p_p)


def pivot_timeline(pivot: Pivot) -> KeyTimeline:
    """Both fingertips' keys: pre-contact, contact, the arc about the pivot (the support turns with the
    object up to ``hold_rad``, then withdraws up and out), the primary's back-off."""
    support, primary = _keys(pivot, 0.0)
    line = KeyTimeline(support.moved([0.0, CLEAR_M, 0.0]), primary.moved([0.0, -CLEAR_M, 0.0]))
    line.to(CONTACT_S, support, primary)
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


PRIMARY_PITCH_RAD = math.radians(30.0)
"""Pitch of the primary hand from vertical, towards the object (+y), on the box and the bottle [rad]."""
PRIMARY_TURN_SHARE = 0.35
"""Share of the object's turn by which the primary hand pitches back with it, so that its front
bottom edge stays the contact [-]."""
BOWL_SUPPORT_LEAN_RAD = math.radians(30.0)
"""How far the support's finger leans back from the bowl's dome at contact: the dome above the rim
turns towards it as the bowl tips [rad]."""
SUPPORT_TURN_SHARE = 0.2
"""Share of the object's turn by which a leaning support hand pitches further towards the object [-]."""
SUPPORT_REACH_M = 0.008
"""How far the support's vertical fingertip reaches below a box's or bottle's top +y edge: the face
below the edge leans away from the finger as the object turns, the edge stays on the finger [m]."""
SUPPORT_HEIGHT_M = 0.02
"""Height of the support's contact above the table [m]."""
BOWL_CONTACT_M = 0.016
"""Height of the primary's contact on the inverted bowl's dome above the table [m]."""
BOWL_TURN_RAD = math.radians(78.0)
"""How far the bowl is turned about its +y rim point: past its tipping angle (about 66 deg) [rad]."""
RELAX_RAD = math.radians(16.0)
"""Turn over which the primary's press is relaxed before the support lets go [rad]."""
HOLD_RAD = math.radians(48.0)
"""Turn until which the support holds the bowl's rim [rad]."""
EDGE_HOLD_RAD = math.radians(56.0)
"""Turn until which the support holds a box's or bottle's top +y edge [rad]."""


def _dome_half_width(size: Mapping[str, float], z: float) -> float:
    """Half width of the inverted bowl's dome at height ``z`` above the table [m]."""
    cat = get_category("bowl")
    s = dict(size)
    rho = cat.sphere_radius(s)
    centre_z = s["height"] - cat.sphere_centre_height(s)
    return math.sqrt(rho * rho - (z - centre_z) ** 2)


def bowl(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """The support fingertip stops the +y rim; the primary fingertip presses the -y side of the dome
    just above the rim and carries it round the +y rim point (by friction) past the tipping angle;
    the bowl falls onto its dome, which rolls it upright."""
    s = dict(size)
    pivot = Pivot(
        edge=np.array([0.0, s["radius"], 0.0]),
        support=np.array([0.0, _dome_half_width(s, SUPPORT_HEIGHT_M), SUPPORT_HEIGHT_M]),
        primary=np.array([0.0, -_dome_half_width(s, BOWL_CONTACT_M), BOWL_CONTACT_M]),
        angle_rad=BOWL_TURN_RAD,
        hold_rad=HOLD_RAD,
        support_lean_rad=BOWL_SUPPORT_LEAN_RAD,
    )
    return _primitive(pivot, "bowl", s, placement)


def _bounds(category: str, size: Mapping[str, float], state: str) -> tuple[np.ndarray, np.ndarray]:
    """The object's box (lower, upper corners (3,)) in its frame at a zero placement in ``state`` [m]:
    the link origin sits on a face of the body, so a lying object is not centred on it."""
    cat = get_category(category)
    s = dict(size)
    T = cat.spawn_pose_matrix(s, Pose(position=np.zeros(3), quaternion=np.array([0.0, 0.0, 0.0, 1.0])), state)
    return cat.world_bounds(s, T)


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
        angle_rad=math.radians(88.0),
        hold_rad=EDGE_HOLD_RAD,
        support_reach_m=SUPPORT_REACH_M,
    )
    return _primitive(pivot, "bottle", s, placement)
