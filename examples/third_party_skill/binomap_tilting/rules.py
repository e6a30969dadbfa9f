"""The ``stroke_scale`` size rule of the tilting skill, registered through ``binomap_size_rules``."""

from __future__ import annotations

import numpy as np

from binomap_core.models import BimanualPrimitive
from binomap_core.skill import AdaptSettings, Resized, SizeMeasure, SizeRule


def scale_stroke(
    primitive: BimanualPrimitive,
    delta_m: float,
    direction: np.ndarray,
    settings: AdaptSettings,
    size: SizeMeasure | None,
) -> Resized:
    """A box δ thicker (``delta_m`` [m]) is met δ/2 earlier, so the arm is shifted back by δ/2 along
    its approach ``direction`` [-], and must be pushed farther before it tips, so the horizontal
    stroke is scaled by (D + δ) / D. The stroke's height profile is kept: the top edge's height is
    the contact-height rule's, so neither ``settings`` nor the objects' other measures ``size`` are
    needed here."""
    arm = primitive.primary_arm or "right"
    ratio = 1.0 + delta_m / primitive.base_object.characteristic_dimension_m
    traj = primitive.arm(arm)
    stroke = traj.positions - traj.positions[0]
    start = traj.positions[0] - 0.5 * delta_m * direction
    moved = traj.with_positions(start + stroke * np.array([ratio, ratio, 1.0]))
    return Resized(
        primitive=primitive.model_copy(update={arm: moved}),
        rule="stroke_scale",
        scale=ratio,
        applied_delta_m=delta_m,
    )


STROKE_SCALE = SizeRule("stroke_scale", scale_stroke, "back by δ/2 along the approach, the stroke scaled")
"""The rule, as :mod:`binomap_tilting.plugin` registers it."""
