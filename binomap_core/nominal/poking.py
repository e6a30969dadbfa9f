"""Poking (single arm, right hand): a toppled cup or mug uprighted by hooking the inner wall through
the mouth. The left arm stays parked."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.models import BimanualPrimitive, SkillCategory
from binomap_core.nominal.common import FINGERTIP_BEYOND_TCP_M, object_geometry
from binomap_core.nominal.keyframes import HandKey, KeyTimeline, tcp_rotation
from binomap_core.nominal.model import TrialPlacement

PARK = HandKey(
    np.array([0.0, 0.28, 0.30]), tcp_rotation(np.array([0.0, 0.0, -1.0]), np.array([-1.0, 0.0, 0.0]))
)
"""The idle left arm's pose, high above its own side of the table [m]."""
INSERT = 0.5
"""How deep the fingertip goes into the mouth, as a fraction of the cup's height [-]."""
TURN_RAD = math.radians(95.0)
"""How far the hooked cup is turned about its bottom edge [rad]."""
STEPS = 6
"""Keys along the turn [-]."""


def _cup(category: str, size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    s = dict(size)
    r, h, wall = s["radius"], s["height"], s["wall"]
    # Toppled: the axis lies along -y (mouth at -y, bottom at +y), the axis at height r.
    bottom_y, mouth_y = 0.5 * h, -0.5 * h
    approach = np.array([0.0, 1.0, 0.0])
    rot = tcp_rotation(approach, np.array([1.0, 0.0, 0.0]))
    tip_z = 2.0 * r - wall - 0.012
    outside = HandKey(np.array([0.0, mouth_y - 0.04, tip_z]) - FINGERTIP_BEYOND_TCP_M * approach, rot)
    inside = outside.moved([0.0, 0.04 + INSERT * h, 0.0])
    hooked = inside.moved([0.0, 0.0, 0.004])
    edge = np.array([0.0, bottom_y, 0.0])
    line = KeyTimeline(PARK, outside)
    line.to(1.0, PARK, inside)
    line.to(0.3, PARK, hooked)
    for k in range(1, STEPS + 1):
        T = np.eye(4)
        T[:3, :3] = Rotation.from_rotvec([-TURN_RAD * k / STEPS, 0.0, 0.0]).as_matrix()
        T[:3, 3] = edge - T[:3, :3] @ edge
        line.to(2.4 / STEPS, PARK, hooked.transformed(T))
    last = line.last["right"]
    line.to(0.6, PARK, last.moved(-0.6 * INSERT * h * last.rotation.as_matrix()[:, 2]))
    primitive_line = line.transformed(placement.matrix())
    return primitive_line.primitive(
        "poking", SkillCategory.SINGLE_ARM, "right", object_geometry(category, s, placement)
    )


def cup(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """Fingertip into the mouth along +y, up against the inner wall, turn the cup about its bottom
    edge until it stands, pull out."""
    return _cup("cup", size, placement)


def mug(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """As :func:`cup`; the handle (on +x) stays clear of the hand, which works in the y-z plane."""
    return _cup("mug", size, placement)
