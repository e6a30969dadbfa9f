"""Stage 3's settings (:class:`AdaptSettings`) and the object input it adapts to."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from binomap_core.errors import ConfigError
from binomap_core.geometry.cloud import SLICE_THICKNESS_M
from binomap_core.models import ObjectGeometry

ObjectInput = np.ndarray | ObjectGeometry
"""The new object o_new: a cloud (N,3) in the task frame [m] or its measured geometry."""

DEFAULT_HEIGHT_RULE = "shift"
"""The contact-height rule unless a skill or a pair names another (see :mod:`.following`)."""
DEFAULT_DEPTH_RULE = "offset"
"""The contact-depth rule unless a skill or a pair names another (see :mod:`.following`)."""


@dataclass(frozen=True)
class AdaptSettings:
    """Settings of stage 3.

    Fields:
        slice_thickness_m: thickness of the Eq. 5 slice [m].
        icp_yaw_candidates: initial yaws tried by ICP over a whole turn; an object that looks the
            same turned by 2 pi / k (its category's ``yaw_symmetry`` k) tries 1 / k of them, over
            that period [-].
        icp_max_distance_m: ICP correspondence distance [m].
        min_gap_m: smallest inter-arm distance along the inter-arm direction a size rule may leave
            at any waypoint (it never closes a gap below this) [m].
        max_scale_change: |s - 1| of ``primary_scale`` and of ``approach_shift``'s arc is clamped
            to this [-].
        arc_scale: ``approach_shift`` scales the motion from the contact by (D + δ) / D (else it
            only translates it).
        tip_carry: ``approach_shift`` carries the hand on with an object that tips over its far
            bottom edge: by δ (1 - cos θ) + ΔR |sin θ| along the approach, never less than zero,
            θ being the object's turn read from the hand's angle about that edge
            (:func:`~binomap_core.stages.turning.turn_angles`) and ΔR half the change of its
            height. The edge moves δ/2 out while the contact moves δ/2 in, and the stood object's
            centre lies its (lying) radius beyond the edge, so a translated end would stop short of
            it (category level only).
        max_height_ratio_change: |H_new / H_base - 1| is clamped to this, and so are the depth
            ratio and the footprint sides' ratios of the registration [-].
        height_rule: the name of the registered contact-height rule (hook ``binomap_height_rules``).
        depth_rule: the name of the registered contact-depth rule (hook ``binomap_depth_rules``).
        squeeze_m: ``symmetric`` puts the hands this much closer together than δ_size alone, half
            of it each (category level only). Eq. 5's chord is measured on one slice, while a
            squeeze holds the object over the fingers' height; a grip looser than verified drops
            the object, one tighter costs only force, so an unseen instance is squeezed with this
            margin [m].
        min_height_m: the contact-height rules lower no waypoint below this height above the table
            (nor below its own height, if lower). The default is the table top: a higher floor
            would keep a shallow object's low grip above where the rule puts it, on another part
            of its wall [m].
    """

    slice_thickness_m: float = SLICE_THICKNESS_M
    icp_yaw_candidates: int = 8
    icp_max_distance_m: float = 0.01
    min_gap_m: float = 0.03
    max_scale_change: float = 0.5
    arc_scale: bool = True
    tip_carry: bool = False
    max_height_ratio_change: float = 0.5
    height_rule: str = DEFAULT_HEIGHT_RULE
    depth_rule: str = DEFAULT_DEPTH_RULE
    min_height_m: float = 0.0
    squeeze_m: float = 0.0

    def __post_init__(self) -> None:
        if self.slice_thickness_m <= 0.0 or self.icp_max_distance_m <= 0.0 or self.icp_yaw_candidates < 1:
            raise ConfigError(
                "slice_thickness_m and icp_max_distance_m must be positive, icp_yaw_candidates >= 1"
            )
        if self.min_gap_m < 0.0 or self.min_height_m < 0.0 or self.squeeze_m < 0.0:
            raise ConfigError("min_gap_m, min_height_m and squeeze_m must be non-negative")
        if not 0.0 < self.max_scale_change < 1.0 or not 0.0 < self.max_height_ratio_change < 1.0:
            raise ConfigError("max_scale_change and max_height_ratio_change must be in (0, 1)")

    def clamp_ratio(self, ratio: float) -> float:
        """``ratio`` [-] clamped to 1 +- :attr:`max_height_ratio_change` (the height and depth
        ratios, and the footprint sides' ratios of the registration)."""
        return min(max(ratio, 1.0 - self.max_height_ratio_change), 1.0 + self.max_height_ratio_change)
