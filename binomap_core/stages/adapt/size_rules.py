"""Stage 3's size rules: how δ_size of Eq. 5 modulates the verified primitive, applied once.

A size rule is a named :class:`SizeRule` registered through the hook ``binomap_size_rules``; a skill
names the one its pairs get (``Skill.size_rule``) and a pair may name another (its ``size_rule``
hyperparameter). Each returns a :class:`Resized`. The built-in ones (:data:`BUILTIN_SIZE_RULES`):

- ``primary_scale`` (:func:`scale_primary`): Eq. 4 with s = (span + δ) / span: the primary arm's
  trajectory is scaled relative to the support arm; the support arm's motion keeps its shape and is
  shifted by δ/2 away from the object's centre, so that both contacts follow the new surface.
- ``symmetric`` (:func:`shift_symmetric`): both arms move apart (or together) by δ/2 each along the
  inter-arm direction at every waypoint (less ``AdaptSettings.squeeze_m``); the midpoint is
  unchanged.
- ``proportional`` (:func:`spread_proportionally`): ``symmetric`` with the arms' gap along the
  direction at the first waypoint, g0, scaled by D_new / D_base instead of widened by δ: each arm
  moves by g0 δ / (2 D_base), and the hands keep their fraction of the object's dimension (a push
  spreads its hands over the same fraction of a narrower wall).
- ``approach_shift`` (:func:`shift_approach`): the primary arm's contact is translated by -δ/2 along
  its approach direction (towards the object's centre): a larger object's surface is δ/2 nearer;
  the motion from the contact is scaled by (D + δ) / D, as the arc of a turn about the object's far
  edge; with ``AdaptSettings.tip_carry`` the hand is then carried on with the object as it tips
  over that edge (:func:`tip_carry`).
- ``pivot_frame`` (:func:`turn_with_pivot`): for an object raised about its bottom edge on the
  support's side (a lying box): both arms are mapped in the frame of the object as it turns
  (:mod:`binomap_core.stages.turning`, the turn taken from the primary's angle about that edge). The
  primary keeps its offset from the near face along the measuring direction, and its height in that
  frame is scaled by H_new / H_base, so that it rides the same point of the new object; the support
  keeps its offset from the far top corner. The rule follows the height itself (no height rule is
  applied after it).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from binomap_core.errors import InputError
from binomap_core.models import Arm, BimanualPrimitive, PoseTrajectory, other_arm
from binomap_core.stages.adapt.measure import SizeMeasure, base_centroid, object_top
from binomap_core.stages.adapt.settings import AdaptSettings
from binomap_core.stages.turning import BodyMap, map_in_turning_frame, turn_angles


@dataclass(frozen=True, kw_only=True)
class Resized:
    """The outcome of a size rule, built by keyword.

    Fields:
        primitive: the resized primitive.
        rule: the name of the rule that made it.
        scale: the inter-arm scale s at t_s it amounts to [-].
        applied_delta_m: the δ_size actually applied [m].
        clamped: whether a bound (a scale or a gap limit) clamped it.
        follows_height: whether the rule made the heights follow the height ratio itself (then
            stage 3 applies no height rule after it).
    """

    primitive: BimanualPrimitive
    rule: str
    scale: float
    applied_delta_m: float
    clamped: bool = False
    follows_height: bool = False


class Resize(Protocol):
    """The signature of a size rule's function."""

    def __call__(
        self,
        primitive: BimanualPrimitive,
        delta_m: float,
        direction: np.ndarray,
        settings: AdaptSettings,
        size: SizeMeasure | None,
    ) -> Resized:
        """``primitive`` modulated by δ_size ``delta_m`` [m] measured along the horizontal unit
        ``direction`` [-] (the skill's measuring direction), within ``settings``' bounds; ``size``
        holds both objects' measures for a rule that needs more than δ_size (None when unknown)."""
        ...


@dataclass(frozen=True)
class SizeRule:
    """A named size rule (hook ``binomap_size_rules``).

    Fields:
        name: the name a skill's ``size_rule`` or a pair's ``size_rule`` hyperparameter gives.
        resize: the rule itself (:class:`Resize`).
        description: one line for people (``binomap plugins``).
        override: replace a registration of the same name on purpose.
    """

    name: str
    resize: Resize
    description: str = ""
    override: bool = False


def _gaps(primitive: BimanualPrimitive, u: np.ndarray) -> np.ndarray:
    return np.asarray((primitive.left.positions - primitive.right.positions) @ u)


def _primary(primitive: BimanualPrimitive, rule: str) -> Arm:
    if primitive.primary_arm is None:
        raise InputError(f"the {rule} rule needs primitive.primary_arm")
    return primitive.primary_arm


def scale_primary(
    primitive: BimanualPrimitive,
    delta_m: float,
    direction: np.ndarray,
    settings: AdaptSettings,
    size: SizeMeasure | None = None,
) -> Resized:
    """``primary_scale`` for δ_size ``delta_m`` [m] along ``direction`` (L - R) [-] (δ_size alone
    sets it: ``size`` is not used).

    Raises:
        InputError: the primitive has no primary arm, or its arms start at one point.
    """
    primary = _primary(primitive, "primary_scale")
    support = other_arm(primary)
    p_p, p_s = primitive.arm(primary).positions, primitive.arm(support).positions
    span = float(np.linalg.norm(p_p[0] - p_s[0]))
    if span < 1e-9:
        raise InputError("the two arms start at the same point: the inter-arm distance is undefined")
    outward = direction if support == "left" else -direction  # from the centre towards the support arm
    lo, hi = 1.0 - settings.max_scale_change, 1.0 + settings.max_scale_change
    gaps = np.abs(_gaps(primitive, direction))
    if delta_m < 0.0 and float(gaps.min()) > settings.min_gap_m:
        lo = max(lo, settings.min_gap_m / float(gaps.min()))
    wanted = (span + delta_m) / span
    scale = min(max(wanted, lo), hi)
    applied = (scale - 1.0) * span
    shift = 0.5 * applied * outward
    new_s = p_s + shift
    new_p = new_s + scale * (p_p - p_s)  # Eq. 4 about the (shifted) support arm
    update: dict[str, PoseTrajectory] = {
        support: primitive.arm(support).with_positions(new_s),
        primary: primitive.arm(primary).with_positions(new_p),
    }
    return Resized(
        primitive=primitive.model_copy(update=update),
        rule="primary_scale",
        scale=scale,
        applied_delta_m=applied,
        clamped=scale != wanted,
    )


def shift_symmetric(
    primitive: BimanualPrimitive,
    delta_m: float,
    direction: np.ndarray,
    settings: AdaptSettings,
    size: SizeMeasure | None = None,
) -> Resized:
    """``symmetric`` for δ_size ``delta_m`` [m] along ``direction`` (L - R) [-], less
    ``settings.squeeze_m``; ``clamped`` when the smallest gap bound ``settings.min_gap_m`` held
    (δ_size alone sets it: ``size`` is not used)."""
    gaps = _gaps(primitive, direction)
    lower = min(0.0, settings.min_gap_m - float(gaps.min()))
    wanted = delta_m - settings.squeeze_m
    applied = max(wanted, lower)
    offset = 0.5 * applied * direction
    span = float(np.linalg.norm(primitive.left.positions[0] - primitive.right.positions[0]))
    moved = primitive.model_copy(
        update={
            "left": primitive.left.with_positions(primitive.left.positions + offset),
            "right": primitive.right.with_positions(primitive.right.positions - offset),
        }
    )
    scale = float(np.linalg.norm(moved.left.positions[0] - moved.right.positions[0])) / max(span, 1e-12)
    return Resized(
        primitive=moved, rule="symmetric", scale=scale, applied_delta_m=applied, clamped=applied != wanted
    )


def spread_proportionally(
    primitive: BimanualPrimitive,
    delta_m: float,
    direction: np.ndarray,
    settings: AdaptSettings,
    size: SizeMeasure | None = None,
) -> Resized:
    """``proportional`` for δ_size ``delta_m`` [m] along ``direction`` (L - R) [-]; D_base is
    ``size``'s (o_base's geometry's without it)."""
    gap = abs(float(_gaps(primitive, direction)[0]))
    dimension = primitive.base_object.characteristic_dimension_m if size is None else size.base_dimension_m
    return replace(
        shift_symmetric(primitive, gap * delta_m / dimension, direction, settings), rule="proportional"
    )


def _far_edge(primitive: BimanualPrimitive, outward: np.ndarray, length_m: float) -> np.ndarray:
    """The point (3,) [m] on the table under o_base's bottom edge on its ``outward`` side (horizontal
    unit) [-], at its cloud's furthest extent that way (``length_m`` / 2 from its centre without a
    cloud [m])."""
    centre = base_centroid(primitive)
    base = primitive.base_cloud
    reach = 0.5 * length_m if base is None else float(np.max((base - centre) @ outward))
    return np.array([centre[0], centre[1], 0.0]) + reach * outward


def tip_carry(
    primitive: BimanualPrimitive, arm: Arm, delta_m: float, direction: np.ndarray, size: SizeMeasure
) -> np.ndarray:
    """:attr:`AdaptSettings.tip_carry`'s displacement (T,) [m] along the approach ``direction`` [-]
    for ``arm``'s waypoints, for δ_size ``delta_m`` [m] and the objects' measures ``size``."""
    edge = _far_edge(primitive, direction, primitive.base_object.characteristic_dimension_m)
    theta = turn_angles(primitive.arm(arm).positions, edge, direction)
    radius_change = 0.5 * (size.new_height_m - size.base_height_m)
    carry: np.ndarray = np.maximum(
        delta_m * (1.0 - np.cos(theta)) + radius_change * np.abs(np.sin(theta)), 0.0
    )
    return carry


def shift_approach(
    primitive: BimanualPrimitive,
    delta_m: float,
    direction: np.ndarray,
    settings: AdaptSettings,
    size: SizeMeasure | None = None,
) -> Resized:
    """``approach_shift`` for δ_size ``delta_m`` [m]; ``direction`` is the primary arm's approach
    direction (towards the object) [-].

    The arm's first waypoint moves by -δ/2 along the approach (onto the new surface), and its motion
    from there is scaled by r = (D + δ) / D, D being o_base's characteristic dimension (|r - 1|
    clamped to ``settings.max_scale_change``; r = 1 without ``settings.arc_scale``): a poke turns
    the object about a far edge, and a contact r times as far from that edge travels an arc r times
    as large (a longer cup's mouth is lifted higher). With ``settings.tip_carry`` and both objects'
    measures ``size``, the waypoints are then carried on by :func:`tip_carry`.

    Raises:
        InputError: the primitive has no primary arm.
    """
    arm = _primary(primitive, "approach_shift")
    traj = primitive.arm(arm)
    dimension = primitive.base_object.characteristic_dimension_m
    wanted = (dimension + delta_m) / dimension if settings.arc_scale else 1.0
    ratio = min(max(wanted, 1.0 - settings.max_scale_change), 1.0 + settings.max_scale_change)
    start = traj.positions[0]
    positions = start + ratio * (traj.positions - start) - 0.5 * delta_m * direction
    if settings.tip_carry and size is not None:
        positions = positions + np.outer(tip_carry(primitive, arm, delta_m, direction, size), direction)
    return Resized(
        primitive=primitive.model_copy(update={arm: traj.with_positions(positions)}),
        rule="approach_shift",
        scale=ratio,
        applied_delta_m=delta_m,
        clamped=ratio != wanted,
    )


def turn_with_pivot(
    primitive: BimanualPrimitive,
    delta_m: float,
    direction: np.ndarray,
    settings: AdaptSettings,
    size: SizeMeasure | None = None,
) -> Resized:
    """``pivot_frame`` along ``direction`` (L - R) [-], with the objects' measures ``size``: the near
    face moves by the change of the whole object's length along the direction, L_new - L_base (a
    bottle's cap end, which the slice of Eq. 5 may miss), and heights follow the height ratio,
    clamped by ``settings.max_height_ratio_change``. Without ``size``: δ_size ``delta_m`` [m] and
    heights kept.

    The pivot edge is o_base's bottom edge on the support's side; it moves out by half the length
    change with the new object's face (o_new's centre is o_base's after the instance level).
    |s - 1|, s = L_new / L_base, is clamped to ``settings.max_scale_change``.

    Raises:
        InputError: the primitive has no primary arm.
    """
    primary = _primary(primitive, "pivot_frame")
    support = other_arm(primary)
    outward = direction if support == "left" else -direction
    base = primitive.base_cloud
    geo = primitive.base_object
    length = geo.characteristic_dimension_m if size is None else size.base_length_m
    change = delta_m if size is None else size.new_length_m - size.base_length_m
    height_ratio = 1.0 if size is None else settings.clamp_ratio(size.height_ratio)
    top = object_top(geo if base is None else base, "o_base")
    wanted = (length + change) / length
    scale = min(max(wanted, 1.0 - settings.max_scale_change), 1.0 + settings.max_scale_change)
    applied = (scale - 1.0) * length
    pivot = _far_edge(primitive, outward, length)
    new_pivot = pivot + 0.5 * applied * outward
    angles = turn_angles(primitive.arm(primary).positions, pivot, outward)
    maps = {
        primary: BodyMap(shift_a_m=-applied, scale_b=height_ratio),
        support: BodyMap(shift_b_m=(height_ratio - 1.0) * top),
    }
    update: dict[str, PoseTrajectory] = {
        arm: primitive.arm(arm).with_positions(
            map_in_turning_frame(primitive.arm(arm).positions, pivot, new_pivot, outward, angles, body)
        )
        for arm, body in maps.items()
    }
    return Resized(
        primitive=primitive.model_copy(update=update),
        rule="pivot_frame",
        scale=scale,
        applied_delta_m=applied,
        clamped=scale != wanted,
        follows_height=True,
    )


BUILTIN_SIZE_RULES: tuple[SizeRule, ...] = (
    SizeRule("primary_scale", scale_primary, "Eq. 4: the primary's motion scaled about the support's"),
    SizeRule("symmetric", shift_symmetric, "each arm moves δ/2 along the inter-arm direction"),
    SizeRule("proportional", spread_proportionally, "the arms' gap scaled by D_new / D_base"),
    SizeRule("approach_shift", shift_approach, "the contact moves δ/2 along the approach, its arc scaled"),
    SizeRule(
        "pivot_frame", turn_with_pivot, "both hands mapped in the frame of the object turning about its edge"
    ),
)
"""The size rules binomap registers (see the module's docstring)."""
