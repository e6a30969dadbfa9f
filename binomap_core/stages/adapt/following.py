"""Stage 3's following rules: beyond the paper, the motion follows the new object's height and depth.

A following rule is a named :class:`FollowingRule`, registered through the hook
``binomap_height_rules`` (the contact height, named by ``AdaptSettings.height_rule``) or
``binomap_depth_rules`` (the contact depth across the measuring direction, named by
``AdaptSettings.depth_rule``). The built-in ones:

- height (:data:`BUILTIN_HEIGHT_RULES`), following the height ratio H_new / H_base:

  - ``shift`` (the default, :func:`shift_height`): every waypoint of an arm is raised (or lowered)
    by (ratio - 1) z_c, z_c being that arm's height above the table at its first waypoint (the
    initial contact): the contact moves to the same fraction of the new object's height and the
    motion from it keeps its shape (its size is the size rule's).
  - ``scale`` (:func:`scale_height`): every waypoint's height is multiplied by the ratio: the
    motion's vertical extent follows the object's height too.
  - ``turned``: as ``scale``, by the ratio of the objects' vertical extents at the turn the object
    has at that waypoint about the measuring direction (:func:`turned_height_ratios`). An object
    that the hands turn onto its side and grip again stands on another face: there its height is
    its depth. At no turn it is ``scale``.

  None lowers a waypoint below ``AdaptSettings.min_height_m`` (a waypoint already lower keeps its
  own height).
- depth (:data:`BUILTIN_DEPTH_RULES`), following the depth ratio E_new / E_base across the
  measuring direction, about o_base's centre:

  - ``offset`` (the default, :func:`offset_depth`): each arm moves by (ratio - 1) times its first
    offset from o_base's centre across the direction; the motion keeps its shape (a push moves a
    longer basket the same distance).
  - ``scale`` (:func:`scale_depth`): every waypoint's offset across the direction is multiplied by
    the ratio; the motion's extent across it follows the object (a turn about the inter-arm axis).

Each ratio is clamped by ``AdaptSettings.max_height_ratio_change``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from binomap_core.models import BimanualPrimitive, PoseTrajectory
from binomap_core.stages.adapt.measure import SizeMeasure, across, base_centroid
from binomap_core.stages.adapt.settings import AdaptSettings


class Follow(Protocol):
    """The signature of a following rule's function."""

    def __call__(
        self, primitive: BimanualPrimitive, size: SizeMeasure, direction: np.ndarray, settings: AdaptSettings
    ) -> BimanualPrimitive:
        """``primitive`` (already resized) made to follow the objects' measures ``size``, with the
        horizontal unit measuring ``direction`` [-], within ``settings``' bounds."""
        ...


@dataclass(frozen=True)
class FollowingRule:
    """A named height or depth rule (hooks ``binomap_height_rules``, ``binomap_depth_rules``).

    Fields:
        name: the name ``AdaptSettings.height_rule`` or ``depth_rule`` gives.
        follow: the rule itself (:class:`Follow`).
        description: one line for people (``binomap plugins``).
        override: replace a registration of the same name on purpose.
    """

    name: str
    follow: Follow
    description: str = ""
    override: bool = False


def with_positions(
    primitive: BimanualPrimitive, moved: Callable[[PoseTrajectory], np.ndarray]
) -> BimanualPrimitive:
    """``primitive`` with each arm's positions replaced by ``moved(trajectory)`` (T,3) [m]."""
    return primitive.model_copy(
        update={
            arm: primitive.arm(arm).with_positions(moved(primitive.arm(arm))) for arm in ("left", "right")
        }
    )


def _heights(
    primitive: BimanualPrimitive, moved: Callable[[np.ndarray], np.ndarray], floor_m: float
) -> BimanualPrimitive:
    """Each arm's heights z (T,) [m] replaced by ``moved(z)``, lowered no further than ``floor_m``
    [m] (a waypoint already below it keeps its own height)."""

    def followed(traj: PoseTrajectory) -> np.ndarray:
        p = traj.positions.copy()
        z = p[:, 2]
        p[:, 2] = np.maximum(moved(z), np.minimum(z, floor_m))
        return p

    return with_positions(primitive, followed)


def shift_height(primitive: BimanualPrimitive, ratio: float, floor_m: float = 0.0) -> BimanualPrimitive:
    """``shift``: each arm raised by (``ratio`` - 1) times its first height [-], no waypoint lowered
    below ``floor_m`` [m]."""
    return _heights(primitive, lambda z: z + (ratio - 1.0) * z[0], floor_m)


def scale_height(
    primitive: BimanualPrimitive, ratio: float | np.ndarray, floor_m: float = 0.0
) -> BimanualPrimitive:
    """``scale``: every waypoint's height multiplied by ``ratio`` [-] (a scalar, or (T,) for one per
    waypoint as :func:`turned_height_ratios` gives), no waypoint lowered below ``floor_m`` [m]."""
    return _heights(primitive, lambda z: ratio * z, floor_m)


GRIP_TOLERANCE_M = 0.01
"""The hands grip the object wherever their distance along the measuring direction is within this
of its smallest value (their squeeze) [m]."""


def object_turns(primitive: BimanualPrimitive, direction: np.ndarray) -> np.ndarray:
    """The turn (T,) [rad] of an object that both hands of ``primitive`` turn about ``direction``
    (horizontal unit, L - R) [-]: it follows the hands' mean turn about that axis while they grip
    it (:data:`GRIP_TOLERANCE_M`), and when they let go it settles on the nearest face, a multiple
    of a quarter turn."""
    left, right = primitive.left, primitive.right
    gaps = np.abs((left.positions - right.positions) @ direction)
    gripping = gaps <= gaps.min() + GRIP_TOLERANCE_M
    turns = [
        np.unwrap(((arm.rotations() * arm.rotations()[0].inv()).as_rotvec()) @ direction)
        for arm in (left, right)
    ]
    hands = 0.5 * (turns[0] + turns[1])
    out = np.zeros(len(hands))
    quarter = 0.5 * math.pi
    for i in range(1, len(hands)):
        if gripping[i] and gripping[i - 1]:
            out[i] = out[i - 1] + hands[i] - hands[i - 1]
        elif gripping[i - 1]:
            out[i] = quarter * round(out[i - 1] / quarter)
        else:
            out[i] = out[i - 1]
    return out


def turned_height_ratios(
    primitive: BimanualPrimitive, size: SizeMeasure, direction: np.ndarray, settings: AdaptSettings
) -> np.ndarray:
    """``turned``'s ratio (T,) [-] at each waypoint: e_new / e_base, the objects' vertical extents
    e = E |sin theta| + H |cos theta| [m] at the object's turn theta about ``direction`` there
    (:func:`object_turns`; E the depth across the direction, H the height), each clamped like the
    height ratio by ``settings.max_height_ratio_change``."""
    theta = object_turns(primitive, direction)
    c, s_ = np.abs(np.cos(theta)), np.abs(np.sin(theta))
    wanted = (size.new_depth_m * s_ + size.new_height_m * c) / (
        size.base_depth_m * s_ + size.base_height_m * c
    )
    lim = settings.max_height_ratio_change
    out: np.ndarray = np.clip(wanted, 1.0 - lim, 1.0 + lim)
    return out


def _depths(
    primitive: BimanualPrimitive, ratio: float, direction: np.ndarray, first_only: bool
) -> BimanualPrimitive:
    """Each waypoint moved by (``ratio`` - 1) times its offset from o_base's centre across the
    horizontal ``direction`` [-] (the arm's first offset if ``first_only``)."""
    side = across(direction)
    centre = base_centroid(primitive)

    def followed(traj: PoseTrajectory) -> np.ndarray:
        offsets = (traj.positions - centre) @ side
        if first_only:
            offsets = np.full_like(offsets, offsets[0])
        return np.asarray(traj.positions + (ratio - 1.0) * np.outer(offsets, side))

    return with_positions(primitive, followed)


def offset_depth(primitive: BimanualPrimitive, ratio: float, direction: np.ndarray) -> BimanualPrimitive:
    """``offset``: each arm moved by (``ratio`` - 1) times its first offset from o_base's centre
    across the horizontal measuring ``direction`` [-]. An arm that starts beside the object (offset
    ~0, e.g. squeezing it along ``direction``) barely moves; one behind it (a push on the far wall
    of a longer basket) follows that wall."""
    return _depths(primitive, ratio, direction, first_only=True)


def scale_depth(primitive: BimanualPrimitive, ratio: float, direction: np.ndarray) -> BimanualPrimitive:
    """``scale``: every waypoint's offset from o_base's centre across the horizontal measuring
    ``direction`` [-] multiplied by ``ratio`` [-]."""
    return _depths(primitive, ratio, direction, first_only=False)


def _height_shift(
    primitive: BimanualPrimitive, size: SizeMeasure, direction: np.ndarray, settings: AdaptSettings
) -> BimanualPrimitive:
    return shift_height(primitive, settings.clamp_ratio(size.height_ratio), settings.min_height_m)


def _height_scale(
    primitive: BimanualPrimitive, size: SizeMeasure, direction: np.ndarray, settings: AdaptSettings
) -> BimanualPrimitive:
    return scale_height(primitive, settings.clamp_ratio(size.height_ratio), settings.min_height_m)


def _height_turned(
    primitive: BimanualPrimitive, size: SizeMeasure, direction: np.ndarray, settings: AdaptSettings
) -> BimanualPrimitive:
    ratios = turned_height_ratios(primitive, size, direction, settings)
    return scale_height(primitive, ratios, settings.min_height_m)


def _depth_offset(
    primitive: BimanualPrimitive, size: SizeMeasure, direction: np.ndarray, settings: AdaptSettings
) -> BimanualPrimitive:
    return offset_depth(primitive, settings.clamp_ratio(size.depth_ratio), direction)


def _depth_scale(
    primitive: BimanualPrimitive, size: SizeMeasure, direction: np.ndarray, settings: AdaptSettings
) -> BimanualPrimitive:
    return scale_depth(primitive, settings.clamp_ratio(size.depth_ratio), direction)


BUILTIN_HEIGHT_RULES: tuple[FollowingRule, ...] = (
    FollowingRule("shift", _height_shift, "each arm raised by (H_new / H_base - 1) times its first height"),
    FollowingRule("scale", _height_scale, "every height multiplied by H_new / H_base"),
    FollowingRule("turned", _height_turned, "heights scaled by the vertical extents at the object's turn"),
)
"""The height rules binomap registers (see the module's docstring)."""

BUILTIN_DEPTH_RULES: tuple[FollowingRule, ...] = (
    FollowingRule("offset", _depth_offset, "each arm moved by (E_new / E_base - 1) times its first offset"),
    FollowingRule("scale", _depth_scale, "every offset across the direction multiplied by E_new / E_base"),
)
"""The depth rules binomap registers (see the module's docstring)."""
