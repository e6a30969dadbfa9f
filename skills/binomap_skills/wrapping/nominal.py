"""Wrapping (dual-arm cooperative): the ball carried between the finger side faces, the face-down
basket turned over between the two hands."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from binomap_core.geometry.keyframes import HandKey, KeyTimeline, keys_moved, keys_turned
from binomap_core.models import ARMS, Arm, BimanualPrimitive, SkillCategory
from binomap_core.nominal.common import PRESS_S, SIDE, TOUCH_GAP_M, object_geometry, side_face_key
from binomap_core.nominal.model import NominalMotion, TrialPlacement
from binomap_core.objects import get_category
from binomap_core.objects.materials import get_material
from binomap_core.objects.pieces import mass_properties
from binomap_core.robot.description import ArmSpec
from binomap_skills.wrapping.pairs import BALL_CARRY_XY_M

BALL_CONTACT_BELOW_EQUATOR_RAD = math.radians(20.0)
"""Latitude of the contacts below the ball's equator [rad]."""
BALL_LEAN_RAD = math.radians(5.0)
"""Lean of the hands beyond the tangent, so that the palm clears the ball: the hands are pitched 70 deg
down. The feasibility test's 57 deg needs panda_joint6 at its limit with the bases 0.5 m away [rad]."""
BALL_CONTACT_ALONG_M = -0.005
"""Where the face touches, from the TCP along the approach axis: 5 mm above the fingers' real tip [m]."""
BALL_SQUEEZE_M = 0.0
"""Squeeze stroke of each hand into the ball after touching it, inside the contact window [m]. None:
the ball sits in the cradle of the two leaned faces 20 deg below its equator, which holds it with the
few millimetres of gap that a learned primitive keeps (Eq. 4's d_k > 0); a squeeze of a few
millimetres pushes hard on the rigid ball and squirts it along x when the hands are off its centre."""
BALL_LIFT_M = 0.03
"""Height the ball is carried at [m]."""
OPEN_M = 0.04
"""Lateral clearance of the pre-contact and release poses [m]."""


def ball(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """Squeeze from both sides below the equator, lift, carry along +x, set down, release.

    While in contact each hand moves in the vertical x-z plane of its contact; only the squeeze and
    release strokes (along y) leave it. Carrying along y instead would keep the whole path in one
    plane but puts the far arm out of reach."""
    r = float(size["radius"])
    c = np.array([placement.x, placement.y, r])
    lat = BALL_CONTACT_BELOW_EQUATOR_RAD
    touch, grip, open_ = {}, {}, {}
    for arm in ARMS:
        n = np.array([0.0, SIDE[arm] * math.cos(lat), -math.sin(lat)])
        touch[arm] = side_face_key(arm, c + r * n, n, BALL_CONTACT_ALONG_M, 0.0, BALL_LEAN_RAD)
        grip[arm] = touch[arm].moved([0.0, -SIDE[arm] * BALL_SQUEEZE_M, 0.0])
        open_[arm] = touch[arm].moved([0.0, SIDE[arm] * OPEN_M, 0.0])
    up = np.array([0.0, 0.0, BALL_LIFT_M])
    carry = np.array([*BALL_CARRY_XY_M, 0.0])
    line = KeyTimeline(open_["left"], open_["right"])
    line.to(0.8, touch["left"], touch["right"])
    line.to(0.4, grip["left"], grip["right"])
    line.to(0.8, grip["left"].moved(up), grip["right"].moved(up))
    line.to(1.5, grip["left"].moved(up + carry), grip["right"].moved(up + carry))
    line.to(0.8, grip["left"].moved(carry), grip["right"].moved(carry))
    line.to(0.6, open_["left"].moved(carry), open_["right"].moved(carry))
    geometry = object_geometry("ball", size, placement)
    return line.primitive("wrapping", SkillCategory.COOPERATIVE, None, geometry)


BASKET_SQUEEZE_M = 0.004
"""How far each finger side face is pressed into its wall [m]. The basket's walls yield
(``basket_plastic``), so the xArm's closed fingers, 7 mm wider than the Panda's for which the keys
are built, grip harder but within the force bound."""
BASKET_CONTACT_ALONG_M = -0.005
"""Where the side face touches, from the TCP along the approach axis: 5 mm above the Panda's
fingertip [m]."""
BASKET_TURN_CLEARANCE_M = 0.02
"""Clearance of the turning basket's farthest corner above the table [m]."""
BASKET_GRIP_PITCH_RAD = math.radians(-20.0)
"""Pitch of each hand about the grasp axis (task y) when it grips, from pointing down; negative
turns the fingers towards +x [rad]."""
BASKET_TURN_RAD = math.radians(80.0)
"""How far each grip turns the basket about the grasp axis [rad]: a quarter turn less what the
basket then falls by itself onto its next face. The hands pitch from -20 to 60 deg, which both
the Panda and the xArm6 follow on one wrist branch: the xArm's wrist passes a singularity near
-35 deg and its joint 5 meets its limit near 60 deg (a half turn, or -45..45 deg, is unreachable)."""
BASKET_TURN_X_M = -0.05
"""Where the lifted basket's centre of mass is turned, along task x from the placement: nearer the
xArm's shoulders, which keeps its wrist within reach at the end of the second turn, at every trial
placement on both robots [m]."""
QUARTER_TURN_RAD = math.pi / 2.0
"""Turn between two resting faces: inverted, standing on the +x end, upright [rad]."""
BASKET_SET_DOWN_M = 0.002
"""Height of the basket's lowest corner above the table when the hands open [m]."""
BASKET_SWING_S = 3.0
"""Time for the open hands to swing back from one grip's end pitch to the next grip [s]."""
BASKET_TURN_S = 4.0
"""Duration of each turn [s]. The Panda follows the 80 deg turn about its TCP x axis with 1.2-1.3 rad
of joints 1, 3, 5 and 7; a quicker turn drives its wrist joints to their speed limit, and the
chained joint timing then stretches the turn and overshoots between waypoints, off the path, so
that the basket slips in the grip."""


def _basket_mass_centre(size: Mapping[str, float]) -> np.ndarray:
    """The basket's centre of mass (3,) in its upright link frame [m]."""
    cat = get_category("basket")
    com: np.ndarray = mass_properties(cat.pieces(dict(size)), get_material(cat.material).density_kg_m3).com
    return com


def _turn_xz(angle_rad: float) -> np.ndarray:
    """The 2x2 rotation about task y by ``angle_rad`` [rad], acting on (x, z) coordinates [-]."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, s], [-s, c]])


def _inverted_outline(size: Mapping[str, float], com: np.ndarray) -> np.ndarray:
    """(4,2) x-z corners [m] of the inverted basket's bounding box, relative to its centre of mass."""
    lower, upper = get_category("basket").world_bounds(dict(size), np.eye(4))
    xs = (float(lower[0]), float(upper[0]))
    zs = (float(com[2]), float(com[2]) - float(size["height"]))
    return np.array([[x, z] for x in xs for z in zs])


def _grip_raise(top_m: float, palm_above_tcp_m: float | None) -> float:
    """How far above the centre of mass the side faces grip the walls [m], so that a palm starting
    ``palm_above_tcp_m`` [m] above the TCP (``None``: no palm to keep clear) stays above the walls'
    top edge, ``top_m`` [m] above the centre of mass."""
    if palm_above_tcp_m is None:
        return 0.0
    return max(0.0, top_m - (palm_above_tcp_m + BASKET_CONTACT_ALONG_M))


def _grip_keys(size: Mapping[str, float], centre: np.ndarray, raise_m: float) -> dict[Arm, HandKey]:
    """Side-face keys on the +-y walls ``raise_m`` [m] above the centre of mass at (x, z) ``centre``
    [m], the hands pitched :data:`BASKET_GRIP_PITCH_RAD` about the grasp axis."""
    half_w = 0.5 * float(size["width"])
    contact = {a: np.array([0.0, SIDE[a] * half_w, raise_m]) for a in ARMS}
    down = {
        a: side_face_key(
            a,
            contact[a],
            np.array([0.0, SIDE[a], 0.0]),
            BASKET_CONTACT_ALONG_M,
            BASKET_SQUEEZE_M,
        )
        for a in ARMS
    }
    pitched = keys_turned(down, np.array([0.0, 0.0, raise_m]), BASKET_GRIP_PITCH_RAD)
    return keys_moved(pitched, np.array([centre[0], 0.0, centre[1]]))


def basket(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """Turn the inverted basket upright with two grips (see :func:`basket_for_hand`), for a hand
    without a palm to keep clear of the walls."""
    return _basket(size, placement, None)


def basket_for_hand(size: Mapping[str, float], placement: TrialPlacement, arm: ArmSpec) -> BimanualPrimitive:
    """Turn the inverted basket upright with two grips about the grasp axis (task y), by a hand
    whose palm starts ``arm.palm_above_tcp_m`` above the TCP.

    The finger side faces squeeze the +-y walls level with the centre of mass, so gravity exerts no
    torque about the grasp axis, or higher where the palm must clear the walls. Each grip lifts the basket clear of the table, turns it
    :data:`BASKET_TURN_RAD` about that axis, lowers it onto its lowest corner and opens; the
    basket then falls the rest of the quarter turn onto its next face (first its +x end, then its
    floor). Between the grips the open hands swing back and grip the walls again. Each hand only pitches about the grasp axis, within a range both robots reach,
    and moves in its vertical x-z plane; the hands stay mirror images across that plane. Where the
    walls reach above the palm, the grip is raised (:func:`_grip_raise`) so that only the fingers
    touch them."""
    return _basket(size, placement, arm.palm_above_tcp_m)


def _basket(
    size: Mapping[str, float], placement: TrialPlacement, palm_above_tcp_m: float | None
) -> BimanualPrimitive:
    """:func:`basket_for_hand` for a palm starting ``palm_above_tcp_m`` [m] above the TCP."""
    outline = _inverted_outline(size, _basket_mass_centre(size))
    turn_z = float(np.max(np.linalg.norm(outline, axis=1))) + BASKET_TURN_CLEARANCE_M
    out = {a: np.array([0.0, SIDE[a] * OPEN_M, 0.0]) for a in ARMS}
    centre = np.array([0.0, -float(np.min(outline[:, 1]))])  # (x, z) of the centre of mass [m]
    line: KeyTimeline | None = None
    for stage in range(2):
        facing = stage * QUARTER_TURN_RAD
        resting = outline @ _turn_xz(facing).T
        grip = _grip_keys(size, centre, _grip_raise(float(np.max(resting[:, 1])), palm_above_tcp_m))
        if line is None:  # the first squeeze is demonstrated from TOUCH_GAP_M off the walls
            start = keys_moved(grip, out)
            line = KeyTimeline(start["left"], start["right"])
            line.go(0.8, keys_moved(grip, {a: np.array([0.0, SIDE[a] * TOUCH_GAP_M, 0.0]) for a in ARMS}))
            line.go(PRESS_S, grip)
        else:
            line.go(BASKET_SWING_S, keys_moved(grip, out))
            line.go(0.8, grip)
        up = keys_moved(grip, np.array([BASKET_TURN_X_M - centre[0], 0.0, turn_z - centre[1]]))
        line.go(1.0, up)
        line.go(BASKET_TURN_S, keys_turned(up, np.array([BASKET_TURN_X_M, 0.0, turn_z]), BASKET_TURN_RAD))
        corners = outline @ _turn_xz(facing + BASKET_TURN_RAD).T
        pivot = corners[int(np.argmin(corners[:, 1]))]
        set_down = keys_moved(line.last, np.array([0.0, 0.0, BASKET_SET_DOWN_M - pivot[1] - turn_z]))
        line.go(1.0, set_down)
        line.go(0.5, keys_moved(set_down, out))
        # it falls about that corner: the centre of mass turns about it, onto the next face
        fall = _turn_xz(QUARTER_TURN_RAD - BASKET_TURN_RAD)
        centre = np.array([BASKET_TURN_X_M + pivot[0], 0.0]) - fall @ pivot
        centre[1] = -float(np.min((outline @ _turn_xz(facing + QUARTER_TURN_RAD).T)[:, 1]))
    assert line is not None
    geometry = object_geometry("basket", size, placement)
    return line.transformed(placement.matrix()).primitive(
        "wrapping", SkillCategory.COOPERATIVE, None, geometry
    )


def nominal_motions() -> list[NominalMotion]:
    """The nominal motion of each of the skill's task pairs (for the synthetic demonstrator only)."""
    return [
        NominalMotion(
            "wrapping-basket",
            basket,
            "squeeze the side walls, turn 80 deg, let it fall onto its end; again",
            basket_for_hand,
        ),
        NominalMotion(
            "wrapping-ball",
            ball,
            "squeeze below the equator with the finger side faces, lift, carry, set down",
        ),
    ]
