"""The nominal motion of ``tilting-box``: the right hand, horizontal, pushes the top edge along +x
through the tipping point and backs off; the left hand stays parked."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from binomap_core.models import BimanualPrimitive, ObjectGeometry, SkillCategory
from binomap_core.nominal import HandKey, KeyTimeline, TrialPlacement, tcp_rotation

PUSH_HEIGHT_FRACTION = 0.85
"""Height of the push on the box, as a fraction of its height [-]."""
STROKE_THICKNESSES = 2.0
"""How far the top edge is pushed, in box thicknesses [-] (past the tipping point at about one)."""
CLEARANCE_M = 0.04
"""Distance of the pre-contact pose from the face [m]."""
PARK = np.array([0.0, 0.35, 0.30])
"""Where the idle left hand waits, relative to the box [m]."""


def build(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
    """Approach the -x face at the push height, push along +x, back off up and away."""
    t, w, h = (float(size[k]) for k in ("thickness", "width", "height"))
    z = PUSH_HEIGHT_FRACTION * h
    horizontal = tcp_rotation(np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    touch = HandKey(np.array([-0.5 * t, 0.0, z]), horizontal)
    line = KeyTimeline(
        HandKey(PARK, tcp_rotation(np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0]))),
        touch.moved(np.array([-CLEARANCE_M, 0.0, 0.0])),
    )
    line.to(0.8, right=touch)
    line.to(1.5, right=touch.moved(np.array([STROKE_THICKNESSES * t, 0.0, 0.0])))
    line.to(0.7, right=touch.moved(np.array([-CLEARANCE_M, 0.0, 0.05])))
    T = placement.matrix()
    geometry = ObjectGeometry(
        centroid=T[:3, :3] @ np.array([0.0, 0.0, 0.5 * h]) + T[:3, 3],
        extents=np.array([t, w, h]),
        characteristic_dimension_m=t,
        direction=T[:3, :3] @ np.array([1.0, 0.0, 0.0]),
        slice_height_m=z,
        category="box",
        size=dict(size),
    )
    return line.transformed(T).primitive("tilting", SkillCategory.SINGLE_ARM, "right", geometry)
