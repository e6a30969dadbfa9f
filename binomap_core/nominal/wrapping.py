"""Wrapping (dual-arm cooperative): the ball carried between the finger side faces, the face-down
basket turned over between the two hands."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.models import ARMS, BimanualPrimitive, SkillCategory
from binomap_core.nominal.common import SIDE, object_geometry, side_face_key
from binomap_core.nominal.keyframes import KeyTimeline
from binomap_core.nominal.model import TrialPlacement
from binomap_core.tasks.pairs import BALL_CARRY_XY_M

BALL_CONTACT_BELOW_EQUATOR_RAD = math.radians(20.0)
"""Latitude of the contacts below the ball's equator [rad]."""
BALL_LEAN_RAD = math.radians(5.0)
"""Lean of the hands beyond the tangent, so that the palm clears the ball: the hands are pitched 70 deg
down. The feasibility test's 57 deg needs panda_joint6 at its limit with the bases 0.5 m away [rad]."""
BALL_CONTACT_ALONG_M = -0.005
"""Where the face touches, from the TCP along the approach axis: 5 mm above the fingers' real tip [m]."""
BALL_SQUEEZE_M = 0.0
"""Squeeze stroke of each hand into the ball after touching it (0-5 mm works, 15 mm fails: DESIGN.md).
The stroke lies inside the contact window, so a learned primitive keeps it as the hands' inward
motion after the verified contact distance [m]."""
BALL_LIFT_M = 0.03
"""Height the ball is carried at [m]."""
OPEN_M = 0.04
"""Lateral clearance of the pre-contact and release poses [m]."""


def ball(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """Squeeze from both sides below the equator, lift, carry along +x, set down, release.

    While in contact each hand moves in the vertical x-z plane of its contact; only the squeeze and
    release strokes (along y) leave it. Carrying along y instead keeps the whole path in one plane
    but puts the far arm out of reach (1/10 in ``binomap nominal``)."""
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


BASKET_LIFT_HEIGHT = 0.5
"""Height of the hands on the end walls of the inverted basket, as a fraction of its height [-]."""
BASKET_TURN_RAD = math.radians(180.0)
"""How far the basket is turned between the hands [rad]."""


def basket(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """Squeeze the inverted basket between the finger side faces on its +-y walls, lift it, turn it
    half a turn about the y axis through the hands' contacts, set it down and release."""
    half_w, h = 0.5 * float(size["width"]), float(size["height"])
    z = BASKET_LIFT_HEIGHT * h
    grip = {}
    for arm in ARMS:
        n = np.array([0.0, SIDE[arm], 0.0])
        grip[arm] = side_face_key(arm, np.array([0.0, SIDE[arm] * half_w, z]), n, 0.01, 0.002)
    lift = np.array([0.0, 0.0, 0.6 * h])
    opened = {a: grip[a].moved([0.0, SIDE[a] * OPEN_M, 0.0]) for a in ARMS}
    line = KeyTimeline(opened["left"], opened["right"])
    line.to(0.8, grip["left"], grip["right"])
    line.to(0.8, grip["left"].moved(lift), grip["right"].moved(lift))
    centre = np.array([0.0, 0.0, z + lift[2]])
    for k in range(1, 7):
        T = np.eye(4)
        T[:3, :3] = Rotation.from_rotvec([0.0, BASKET_TURN_RAD * k / 6, 0.0]).as_matrix()
        T[:3, 3] = centre - T[:3, :3] @ centre
        line.to(0.5, grip["left"].moved(lift).transformed(T), grip["right"].moved(lift).transformed(T))
    last = line.last
    line.to(0.8, last["left"].moved(-lift), last["right"].moved(-lift))
    down = line.last
    released = {a: down[a].moved([0.0, SIDE[a] * OPEN_M, 0.0]) for a in ARMS}
    line.to(0.5, released["left"], released["right"])
    geometry = object_geometry("basket", size, placement)
    return line.transformed(placement.matrix()).primitive(
        "wrapping", SkillCategory.COOPERATIVE, None, geometry
    )
