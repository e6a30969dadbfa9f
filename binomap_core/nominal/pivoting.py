"""Pivoting (one arm manipulates, one stabilises): the upside-down bowl, the thin box, the lying bottle.

The primary (right) arm works on the -y side and tips the object over its +y edge; the support
(left) arm holds the object against the primary from the +y side, so that it rotates about that
edge instead of sliding, and lets go once the object is past its tipping angle.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.models import Arm, BimanualPrimitive, SkillCategory
from binomap_core.nominal.common import FINGERTIP_BEYOND_TCP_M, object_geometry
from binomap_core.nominal.keyframes import HandKey, KeyTimeline, tcp_rotation
from binomap_core.nominal.model import TrialPlacement

BOWL_TIP_RAD = math.radians(75.0)
"""How far the bowl is tipped about its +y rim point before release (it falls over past 66 deg) [rad]."""
BOX_TIP_RAD = math.radians(90.0)
"""How far a box or a bottle is turned about its edge: onto the narrow face or its base [rad]."""
TIP_HEIGHT_M = 0.006
"""Height of the fingertips above the table at contact [m]."""
STOP_GAP_M = 0.009
"""Gap between the support fingertip's centre and the object's edge (half the finger, 1 mm play) [m]."""
BOWL_SQUEEZE_M = 0.002
"""Press of each hand into the bowl [m]."""
FINGERTIP_PITCH_RAD = math.radians(30.0)
"""Pitch of the primary hand from vertical, towards the object [rad]."""
SUPPORT_X_M = 0.0
"""Offset along x of the support contact [m]."""
PRIMARY_X_M = 0.0
"""Offset along x of the primary contact [m]."""
FINGERTIP_CLOSING = np.array([1.0, 0.0, 0.0])
"""Closing axis of the fingertip hands: along x, so that the hands (about 6 cm thick across it and
20 cm wide along it) face each other thin side on [-]."""
CLEAR_M = 0.03
"""Clearance of the pre-contact and release poses [m]."""
STEPS = 6
"""Keys along a tipping arc [-]."""
SUPPORT_HOLD_STEPS = 4
"""Keys of the arc during which the support holds; it then backs away (up and out) so that the
primary's hand can pass over it [-]."""


def _about_edge(edge: np.ndarray, angle: float) -> np.ndarray:
    """The rigid 4x4 rotation by ``angle`` [rad] about the task x axis through ``edge`` (3,) [m],
    tipping +z towards +y."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec([-angle, 0.0, 0.0]).as_matrix()
    T[:3, 3] = edge - T[:3, :3] @ edge
    return T


def _fingertip_key(tip: np.ndarray, arm: Arm, pitch: float) -> HandKey:
    """The TCP of ``arm`` with the closed fingers' tip at ``tip`` (3,) [m], the approach axis pitched by
    ``pitch`` [rad] from vertical towards +y."""
    approach = np.array([0.0, math.sin(pitch), -math.cos(pitch)])
    return HandKey(tip - FINGERTIP_BEYOND_TCP_M * approach, tcp_rotation(approach, FINGERTIP_CLOSING))


def _tip_over(
    support: np.ndarray,
    primary: np.ndarray,
    edge: np.ndarray,
    angle: float,
    durations: tuple[float, float, float],
) -> KeyTimeline:
    """Two fingertips: the support's stops the object's +y ``edge`` (3,) [m] from sliding, the
    primary's presses the -y side. Both tips turn about the edge by ``angle`` [rad] (the hands keep
    their orientation; the support's tip stays above the table; after :data:`SUPPORT_HOLD_STEPS` keys
    the support backs away), then both back off and rise."""
    keys = {
        "left": lambda tip: _fingertip_key(tip, "left", 0.0),
        "right": lambda tip: _fingertip_key(tip, "right", FINGERTIP_PITCH_RAD),
    }
    away = {"left": np.array([0.0, CLEAR_M, 0.0]), "right": np.array([0.0, -CLEAR_M, 0.0])}
    line = KeyTimeline(keys["left"](support + away["left"]), keys["right"](primary + away["right"]))
    line.to(durations[0], keys["left"](support), keys["right"](primary))
    for k in range(1, STEPS + 1):
        T = _about_edge(edge, angle * k / STEPS)
        s_tip = T[:3, :3] @ support + T[:3, 3]
        s_tip[2] = max(s_tip[2], support[2])
        if k > SUPPORT_HOLD_STEPS:
            s_tip = s_tip + (k - SUPPORT_HOLD_STEPS) * (away["left"] + [0.0, 0.0, CLEAR_M])
        line.to(durations[1] / STEPS, keys["left"](s_tip), keys["right"](T[:3, :3] @ primary + T[:3, 3]))
    last = line.last
    rise = np.array([0.0, 0.0, CLEAR_M])
    line.to(
        durations[2],
        last["left"].moved(away["left"] + rise),
        last["right"].moved(-last["right"].rotation.as_matrix()[:, 2] * CLEAR_M + rise),
    )
    return line


def _pivot_primitive(
    line: KeyTimeline, category: str, size: Mapping[str, float], placement: TrialPlacement
) -> BimanualPrimitive:
    T = placement.matrix()
    moved = line.transformed(T)
    return moved.primitive(
        "pivoting", SkillCategory.PRIMARY_SUPPORT, "right", object_geometry(category, size, placement)
    )


def bowl(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """The support fingertip stops the +y rim, the primary fingertip presses the -y side of the dome
    just above the rim; the primary turns about the +y rim point until the bowl falls over onto its
    dome, which rolls it upright."""
    s = dict(size)
    r = s["radius"]
    rim = {x: math.sqrt(r * r - x * x) for x in (SUPPORT_X_M, PRIMARY_X_M)}
    support = np.array([SUPPORT_X_M, rim[SUPPORT_X_M] + STOP_GAP_M, TIP_HEIGHT_M])
    primary = np.array([PRIMARY_X_M, -rim[PRIMARY_X_M] + BOWL_SQUEEZE_M, TIP_HEIGHT_M])
    line = _tip_over(support, primary, np.array([0.0, r, 0.0]), BOWL_TIP_RAD, (0.8, 2.4, 0.6))
    return _pivot_primitive(line, "bowl", s, placement)


def box(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """The box lies on a large face with its width along y: the support fingertip stops the +y long
    edge, the primary fingertip presses the -y side face near the table and turns about the +y edge
    by 90 deg, standing the box on its long narrow face."""
    s = dict(size)
    half_w, t = 0.5 * s["width"], s["thickness"]
    support = np.array([0.0, half_w + STOP_GAP_M, TIP_HEIGHT_M])
    primary = np.array([0.0, -half_w + BOWL_SQUEEZE_M, min(TIP_HEIGHT_M, 0.5 * t)])
    line = _tip_over(support, primary, np.array([0.0, half_w, 0.0]), BOX_TIP_RAD, (0.8, 2.4, 0.6))
    return _pivot_primitive(line, "box", s, placement)


def bottle(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """The bottle lies with its base at +y: the support fingertip stops the base, the primary fingertip
    presses the cap's end and turns about the base's lower edge by 90 deg, standing the bottle up."""
    s = dict(size)
    r, h = s["radius"], s["height"]
    support = np.array([0.0, 0.5 * h + STOP_GAP_M, TIP_HEIGHT_M])
    primary = np.array([0.0, -0.5 * h + BOWL_SQUEEZE_M, r])
    line = _tip_over(support, primary, np.array([0.0, 0.5 * h, 0.0]), BOX_TIP_RAD, (0.8, 2.4, 0.6))
    return _pivot_primitive(line, "bottle", s, placement)
