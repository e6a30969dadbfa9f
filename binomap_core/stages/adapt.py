"""Stage 3, adaptation (paper Sec. III-C end and III-D, Eq. 5): a learned primitive made fit for a new
placement and a new instance of its object category.

- **Instance level** (:func:`adapt_instance`): o_new is compared with o_base (the primitive's
  ``base_cloud``) by ICP; every waypoint of both arms is moved by (dx, dy) and, when the skill says
  the object's yaw matters (box, bottle, basket, mug), rotated by the yaw about o_base's centroid.
  Bodies of revolution (cup, bowl, ball) get dx, dy only.
- **Category level** (:func:`adapt_category`): the horizontal slice of o_new at the initial
  contact height gives the characteristic dimension along the inter-arm direction
  p^L_ts - p^R_ts; δ_size is its difference from o_base's (Eq. 5). It is applied once,
  non-iteratively, through the skill's size rule (:data:`SizeRule`). Beyond the paper:
  - the contact *height* follows the new object's height ratio H_new / H_base
    (:class:`HeightRule`; by default each arm is raised or lowered by (ratio - 1) times its first
    height, so that the contact lands at the same fraction of the new height and the motion above
    it keeps its shape), never below ``min_height_m`` or the table top;
  - the contact *depth* follows the object across the measuring direction
    (:func:`follow_depth`): an arm that starts behind the object, such as a push on a basket's
    far wall, follows that wall on a longer one.
- :func:`adapt` does both, instance first, then category.

Every function works in the primitive's task frame (table top at z = 0). The new object is given
as a cloud (N,3) [m] in that frame, or as an :class:`ObjectGeometry` (dx, dy from its centroid, no
yaw: a geometry has no orientation). What was applied is stored in
``provenance.stage_settings["adapt"]``; the adapted primitive's ``base_object`` / ``base_cloud``
describe the object it is now fit for.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from enum import StrEnum
from typing import Literal, Protocol

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.errors import InputError
from binomap_core.geometry.cloud import (
    SLICE_THICKNESS_M,
    bounds,
    characteristic_dimension,
    check_cloud,
    footprint,
    horizontal_slice,
    measure_geometry,
    planar_displacement,
)
from binomap_core.models import (
    Arm,
    BimanualPrimitive,
    ObjectGeometry,
    PoseTrajectory,
    SkillCategory,
    other_arm,
)
from binomap_core.models.primitive import HyperValue
from binomap_core.stages.turning import BodyMap, map_in_turning_frame, turn_angles

ObjectInput = np.ndarray | ObjectGeometry
"""The new object o_new: a cloud (N,3) in the task frame [m] or its measured geometry."""

Level = Literal["instance", "category", "both"]
LEVELS: tuple[Level, ...] = ("instance", "category", "both")

ADAPT_KEY = "adapt"
"""Key of stage 3's record in ``provenance.stage_settings``."""


class SizeRule(StrEnum):
    """How δ_size modulates the verified primitive (the skill's parameterisation rule).

    - ``primary_scale``: Eq. 4 with s = (span + δ) / span: the primary arm's trajectory is scaled
      relative to the support arm; the support arm's motion keeps its shape and is shifted by δ/2
      away from the object's centre, so that both contacts follow the new surface.
    - ``symmetric``: both arms move apart (or together) by δ/2 each along the inter-arm
      direction at every waypoint (less ``AdaptSettings.squeeze_m``); the midpoint is unchanged.
    - ``proportional``: ``symmetric`` with the arms' gap along the direction at the first waypoint,
      g0, scaled by D_new / D_base instead of widened by δ: each arm moves by g0 δ / (2 D_base), and
      the hands keep their fraction of the object's dimension (a push spreads its hands over the
      same fraction of a narrower wall).
    - ``approach_shift``: the primary arm's contact is translated by -δ/2 along its approach
      direction (towards the object's centre): a larger object's surface is δ/2 nearer; the motion
      from the contact is scaled by (D + δ) / D, as the arc of a turn about the object's far edge;
      with ``AdaptSettings.tip_carry`` the hand is then carried on with the object as it tips
      over that edge.
    - ``pivot_frame``: for an object raised about its bottom edge on the support's side (a lying
      box): both arms are mapped in the frame of the object as it turns (:mod:`.turning`, the turn
      taken from the primary's angle about that edge). The primary keeps its offset from the near
      face along the measuring direction, and its height in that frame is scaled by H_new / H_base,
      so that it rides the same point of the new object; the support keeps its offset from the far
      top corner. The rule follows the height itself (no :class:`HeightRule` is applied after it).
    """

    PRIMARY_SCALE = "primary_scale"
    SYMMETRIC = "symmetric"
    PROPORTIONAL = "proportional"
    APPROACH_SHIFT = "approach_shift"
    PIVOT_FRAME = "pivot_frame"


class HeightRule(StrEnum):
    """How the contact height follows the new object's height ratio H_new / H_base.

    - ``shift``: every waypoint of an arm is raised (or lowered) by (ratio - 1) z_c, z_c being that
      arm's height above the table at its first waypoint (the initial contact): the contact moves
      to the same fraction of the new object's height and the motion from it keeps its shape (its
      size is the size rule's).
    - ``scale``: every waypoint's height is multiplied by the ratio: the motion's vertical extent
      follows the object's height too.
    - ``turned``: as ``scale``, by the ratio of the objects' vertical extents at the turn the object
      has at that waypoint about the measuring direction (:func:`turned_height_ratios`). An object
      that the hands turn onto its side and grip again stands on another face: there its height
      is its depth. At no turn it is ``scale``.
    """

    SHIFT = "shift"
    SCALE = "scale"
    TURNED = "turned"


class DepthRule(StrEnum):
    """How the motion follows the depth ratio E_new / E_base, across the measuring direction.

    - ``offset``: each arm moves by (ratio - 1) times its first offset from o_base's centre across
      the direction; the motion keeps its shape (a push moves a longer basket the same distance).
    - ``scale``: every waypoint's offset across the direction is multiplied by the ratio; the
      motion's extent across it follows the object (a turn about the inter-arm axis).
    """

    OFFSET = "offset"
    SCALE = "scale"


@dataclass(frozen=True)
class AdaptSettings:
    """Settings of stage 3.

    Fields:
        slice_thickness_m: thickness of the Eq. 5 slice [m].
        icp_yaw_candidates: initial yaws tried by ICP [-].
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
        height_rule: the contact-height rule, a :class:`HeightRule` name.
        depth_rule: the contact-depth rule, a :class:`DepthRule` name.
        squeeze_m: ``symmetric`` puts the hands this much closer together than δ_size alone, half
            of it each (category level only). Eq. 5's chord is measured on one slice, while a
            squeeze holds the object over the fingers' height; a grip looser than verified drops
            the object, one tighter costs only force, so an unseen instance is squeezed with this
            margin [m].
        min_height_m: the contact-height rules lower no waypoint below this height above the table
            (nor below its own height, if lower). The default is the table top: a 25 mm floor,
            needed while every height was scaled, kept a shallow bowl's grip (TCP 21 mm up)
            above where the rule put it, on a narrower part of the wall, and the grip slipped [m].
    """

    slice_thickness_m: float = SLICE_THICKNESS_M
    icp_yaw_candidates: int = 8
    icp_max_distance_m: float = 0.01
    min_gap_m: float = 0.03
    max_scale_change: float = 0.5
    arc_scale: bool = True
    tip_carry: bool = False
    max_height_ratio_change: float = 0.5
    height_rule: str = HeightRule.SHIFT.value
    depth_rule: str = DepthRule.OFFSET.value
    min_height_m: float = 0.0
    squeeze_m: float = 0.0

    def __post_init__(self) -> None:
        if self.slice_thickness_m <= 0.0 or self.icp_max_distance_m <= 0.0 or self.icp_yaw_candidates < 1:
            raise ValueError(
                "slice_thickness_m and icp_max_distance_m must be positive, icp_yaw_candidates >= 1"
            )
        if self.min_gap_m < 0.0 or self.min_height_m < 0.0 or self.squeeze_m < 0.0:
            raise ValueError("min_gap_m, min_height_m and squeeze_m must be non-negative")
        if not 0.0 < self.max_scale_change < 1.0 or not 0.0 < self.max_height_ratio_change < 1.0:
            raise ValueError("max_scale_change and max_height_ratio_change must be in (0, 1)")
        if self.depth_rule not in tuple(DepthRule):
            raise ValueError(f"unknown depth_rule '{self.depth_rule}' (rules: {', '.join(DepthRule)})")
        if self.height_rule not in tuple(HeightRule):
            raise ValueError(f"unknown height_rule '{self.height_rule}' (rules: {', '.join(HeightRule)})")


# ------------------------------------------------------------------------------------ placement
@dataclass(frozen=True)
class PlanarMotion:
    """A rigid motion on the table: rotation by ``yaw`` [rad] about the vertical through
    ``centre_xy`` [m], then translation by (``dx``, ``dy``) [m]."""

    dx: float
    dy: float
    yaw: float
    centre_xy: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        if not all(math.isfinite(v) for v in (self.dx, self.dy, self.yaw, *self.centre_xy)):
            raise ValueError("a planar motion must be finite")

    def matrix(self) -> np.ndarray:
        """The 4x4 transform [m]: x -> R (x - c) + c + d."""
        c = np.array([*self.centre_xy, 0.0])
        R = Rotation.from_euler("z", self.yaw).as_matrix()
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = c - R @ c + np.array([self.dx, self.dy, 0.0])
        return T

    def inverse(self) -> PlanarMotion:
        """The motion that undoes this one (about the moved centre)."""
        cx, cy = self.centre_xy
        return PlanarMotion(-self.dx, -self.dy, -self.yaw, (cx + self.dx, cy + self.dy))


def _transform_trajectory(traj: PoseTrajectory, T: np.ndarray) -> PoseTrajectory:
    R = Rotation.from_matrix(T[:3, :3])
    return PoseTrajectory(
        times=traj.times,
        positions=traj.positions @ T[:3, :3].T + T[:3, 3],
        quaternions=(R * traj.rotations()).as_quat(),
    )


def move_primitive(primitive: BimanualPrimitive, motion: PlanarMotion) -> BimanualPrimitive:
    """Both arms' waypoints (positions and orientations), o_base and its geometry moved by ``motion``.

    The geometry's centroid and measuring direction move with it; its extents are kept.
    """
    T = motion.matrix()
    geo = primitive.base_object
    base_object = geo.model_copy(
        update={"centroid": T[:3, :3] @ geo.centroid + T[:3, 3], "direction": T[:3, :3] @ geo.direction}
    )
    cloud = primitive.base_cloud
    return primitive.model_copy(
        update={
            "left": _transform_trajectory(primitive.left, T),
            "right": _transform_trajectory(primitive.right, T),
            "base_object": base_object,
            "base_cloud": None if cloud is None else cloud @ T[:3, :3].T + T[:3, 3],
        }
    )


@dataclass(frozen=True)
class PlacementEstimate:
    """How o_new lies relative to o_base: the ``motion``, the ``method`` (``icp``, ``icp_footprint``,
    ``footprint`` or ``centroid``),
    ICP's ``fitness`` [-] (1.0 for ``centroid``) and the ``prescale`` [-] applied to o_base first."""

    motion: PlanarMotion
    method: str
    fitness: float
    prescale: float = 1.0


def _base_centroid(primitive: BimanualPrimitive) -> np.ndarray:
    if primitive.base_cloud is not None:
        return np.asarray(bounds(primitive.base_cloud, 0.0, "o_base").centre)
    return np.asarray(primitive.base_object.centroid)


def _clamped_ratio(ratio: float, settings: AdaptSettings) -> float:
    return min(max(ratio, 1.0 - settings.max_height_ratio_change), 1.0 + settings.max_height_ratio_change)


def _prescale(base: np.ndarray, new: np.ndarray, ratio: float, settings: AdaptSettings) -> np.ndarray:
    """The 3x3 scaling that makes o_base the size of o_new [-]: along the long and the short side of
    o_base's footprint rectangle by the ratios of the two footprints' sides, vertically by the height
    ``ratio``; each ratio clamped like the height ratio."""
    fb, fn = footprint(base, "o_base"), footprint(new, "o_new")
    sides = (_clamped_ratio(fn.length / fb.length, settings), _clamped_ratio(fn.width / fb.width, settings))
    R = fb.frame()
    return np.asarray(R @ np.diag([*sides, ratio]) @ R.T)


def least_equivalent_yaw(yaw: float, symmetry: int) -> float:
    """The turn [rad] nearest zero among ``yaw`` [rad] plus multiples of 2 pi / ``symmetry``: the
    same pose of a body that looks the same turned by 2 pi / ``symmetry`` (>= 1) [-]."""
    if symmetry < 1:
        raise ValueError(f"a yaw symmetry order must be at least 1, got {symmetry}")
    period = 2.0 * math.pi / symmetry
    return float(yaw - period * round(yaw / period))


def _yaw_symmetry(category: str | None) -> int:
    """The registered category's :attr:`~binomap_core.objects.ObjectCategory.yaw_symmetry` (1 when
    the category is unnamed)."""
    if category is None:
        return 1
    from binomap_core import plugins

    return int(plugins.get("object_category", category).yaw_symmetry)


def estimate_placement(
    primitive: BimanualPrimitive,
    o_new: ObjectInput,
    with_yaw: bool,
    settings: AdaptSettings,
    prescale: bool = False,
) -> PlacementEstimate:
    """dx, dy [m] (and yaw [rad] if ``with_yaw``) of o_new relative to o_base.

    With a cloud and a ``base_cloud``, ICP (:func:`planar_displacement`) decides. With ``prescale``
    (the new object may be another size) o_base is first scaled about its footprint centre to o_new's
    size (:func:`_prescale`: the footprint rectangles' sides and the height ratio H_new / H_base), so
    that ICP matches surfaces of similar size (a box of other proportions scaled by its height alone
    matched no surface), and ICP gives only
    the yaw: dx, dy move the footprint centre (the middle of the bounding box in the yawed object
    frame) onto o_new's, since a rigid fit of two different sizes may align one face instead of
    the middle; a body of revolution then needs no ICP at all (``footprint``). That yaw is taken
    as the smallest of the equivalent turns of o_base's category (:func:`least_equivalent_yaw`):
    the fit of a rectangular basket of other proportions may prefer it turned by pi, and the motion
    turned with it had the arms swap sides. Without two clouds the centroids decide, which cannot
    see a yaw.

    Raises:
        InputError: ``with_yaw`` but o_base or o_new is not a cloud.
        PerceptionError: ICP found no alignment, or a cloud is empty or degenerate.
    """
    base = primitive.base_cloud
    if isinstance(o_new, ObjectGeometry) or base is None:
        if with_yaw:
            missing = "the primitive has no base_cloud (o_base)" if base is None else "o_new is a geometry"
            raise InputError(f"the yaw of a '{primitive.skill}' object needs two clouds: {missing}")
        c0 = _base_centroid(primitive)
        c1 = o_new.centroid if isinstance(o_new, ObjectGeometry) else bounds(o_new, 0.0, "o_new").centre
        d = np.asarray(c1) - c0
        motion = PlanarMotion(float(d[0]), float(d[1]), 0.0, (float(c0[0]), float(c0[1])))
        return PlacementEstimate(motion, "centroid", 1.0)
    new = check_cloud(o_new, "o_new")
    middle = bounds(base, 0.0, "o_base").centre * [1.0, 1.0, 0.0]
    if prescale and not with_yaw:
        # Another instance of a body of revolution: only the footprint centres matter.
        d = bounds(new, 0.0, "o_new").centre - middle
        motion = PlanarMotion(float(d[0]), float(d[1]), 0.0, (float(middle[0]), float(middle[1])))
        return PlacementEstimate(motion, "footprint", 1.0)
    ratio = 1.0
    source = np.asarray(base)
    if prescale:
        ratio = _clamped_ratio(_top(new, "o_new") / _top(base, "o_base"), settings)
        source = middle + (source - middle) @ _prescale(base, new, ratio, settings).T
    found = planar_displacement(
        source,
        new,
        yaw_candidates=settings.icp_yaw_candidates if with_yaw else 1,
        max_distance_m=settings.icp_max_distance_m,
    )
    yaw = found.yaw if with_yaw else 0.0
    if not prescale:
        c0 = source.mean(axis=0)
        return PlacementEstimate(
            PlanarMotion(found.dx, found.dy, yaw, (float(c0[0]), float(c0[1]))), "icp", found.fitness
        )
    # Another instance: ICP gives the yaw; the footprint centres, in the object's yawed frame, the move.
    yaw = least_equivalent_yaw(yaw, _yaw_symmetry(primitive.base_object.category))
    R = Rotation.from_euler("z", yaw)
    c1 = R.apply(bounds(R.inv().apply(new), 0.0, "o_new").centre)
    motion = PlanarMotion(
        float(c1[0] - middle[0]),
        float(c1[1] - middle[1]),
        yaw,
        (float(middle[0]), float(middle[1])),
    )
    return PlacementEstimate(motion, "icp_footprint", found.fitness, ratio)


# ----------------------------------------------------------------------------------------- size
@dataclass(frozen=True)
class Resized:
    """The outcome of a size rule: the ``primitive``, the rule's name (a :class:`SizeRule` or a
    skill's own), the inter-arm scale s at t_s it amounts to [-], the δ_size actually applied [m],
    whether a bound clamped it, and whether the rule made the heights follow the height ratio
    itself (then stage 3 applies no :class:`HeightRule` after it)."""

    primitive: BimanualPrimitive
    rule: str
    scale: float
    applied_delta_m: float
    clamped: bool
    follows_height: bool = False


def horizontal_unit(vector: np.ndarray) -> np.ndarray:
    """``vector`` (3,) with its z dropped, normalised [-].

    Raises:
        InputError: the vector is (nearly) vertical.
    """
    v = np.array(vector, dtype=np.float64)
    v[2] = 0.0
    n = float(np.linalg.norm(v))
    if n < 1e-9:
        raise InputError(
            "the measuring direction has no horizontal component (the arms start one above the other)"
        )
    return v / n


def inter_arm_direction(primitive: BimanualPrimitive) -> np.ndarray:
    """Eq. 5's direction p^L_ts - p^R_ts at the first waypoint, made horizontal (3,) [-]."""
    return horizontal_unit(primitive.left.positions[0] - primitive.right.positions[0])


def approach_direction(primitive: BimanualPrimitive, arm: Arm) -> np.ndarray:
    """Horizontal unit from ``arm``'s first waypoint towards o_base's centroid (3,) [-]."""
    return horizontal_unit(_base_centroid(primitive) - primitive.arm(arm).positions[0])


def _gaps(primitive: BimanualPrimitive, u: np.ndarray) -> np.ndarray:
    return np.asarray((primitive.left.positions - primitive.right.positions) @ u)


def scale_primary(
    primitive: BimanualPrimitive, delta_m: float, direction: np.ndarray, settings: AdaptSettings
) -> Resized:
    """:data:`SizeRule.PRIMARY_SCALE` for δ_size ``delta_m`` [m] along ``direction`` (L - R) [-].

    Raises:
        InputError: the primitive has no primary arm, or its arms start at one point.
    """
    if primitive.primary_arm is None:
        raise InputError("the primary_scale rule needs primitive.primary_arm")
    primary: Arm = primitive.primary_arm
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
        primitive.model_copy(update=update), SizeRule.PRIMARY_SCALE, scale, applied, scale != wanted
    )


def shift_symmetric(
    primitive: BimanualPrimitive, delta_m: float, direction: np.ndarray, settings: AdaptSettings
) -> Resized:
    """:data:`SizeRule.SYMMETRIC` for δ_size ``delta_m`` [m] along ``direction`` (L - R) [-], less
    ``settings.squeeze_m``; ``clamped`` when the smallest gap bound ``settings.min_gap_m`` held."""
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
    return Resized(moved, SizeRule.SYMMETRIC, scale, applied, applied != wanted)


def spread_proportionally(
    primitive: BimanualPrimitive,
    delta_m: float,
    direction: np.ndarray,
    settings: AdaptSettings,
    size: SizeMeasure | None = None,
) -> Resized:
    """:data:`SizeRule.PROPORTIONAL` for δ_size ``delta_m`` [m] along ``direction`` (L - R) [-];
    D_base is ``size``'s (o_base's geometry's without it)."""
    gap = abs(float(_gaps(primitive, direction)[0]))
    dimension = primitive.base_object.characteristic_dimension_m if size is None else size.base_dimension_m
    return replace(
        shift_symmetric(primitive, gap * delta_m / dimension, direction, settings), rule=SizeRule.PROPORTIONAL
    )


def _far_edge(primitive: BimanualPrimitive, outward: np.ndarray, length_m: float) -> np.ndarray:
    """The point (3,) [m] on the table under o_base's bottom edge on its ``outward`` side (horizontal
    unit) [-], at its cloud's furthest extent that way (``length_m`` / 2 from its centre without a
    cloud [m])."""
    centre = _base_centroid(primitive)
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
    """:data:`SizeRule.APPROACH_SHIFT` for δ_size ``delta_m`` [m]; ``direction`` is the primary arm's
    approach direction (towards the object) [-].

    The arm's first waypoint moves by -δ/2 along the approach (onto the new surface), and its motion
    from there is scaled by r = (D + δ) / D, D being o_base's characteristic dimension (|r - 1|
    clamped to ``settings.max_scale_change``; r = 1 without ``settings.arc_scale``): a poke turns
    the object about a far edge, and a contact r times as far from that edge travels an arc r times
    as large (a longer cup's mouth is lifted higher). With ``settings.tip_carry`` and both objects'
    measures ``size``, the waypoints are then carried on by :func:`tip_carry`.

    Raises:
        InputError: the primitive has no primary arm.
    """
    if primitive.primary_arm is None:
        raise InputError("the approach_shift rule needs primitive.primary_arm")
    arm: Arm = primitive.primary_arm
    traj = primitive.arm(arm)
    dimension = primitive.base_object.characteristic_dimension_m
    wanted = (dimension + delta_m) / dimension if settings.arc_scale else 1.0
    ratio = min(max(wanted, 1.0 - settings.max_scale_change), 1.0 + settings.max_scale_change)
    start = traj.positions[0]
    positions = start + ratio * (traj.positions - start) - 0.5 * delta_m * direction
    if settings.tip_carry and size is not None:
        positions = positions + np.outer(tip_carry(primitive, arm, delta_m, direction, size), direction)
    return Resized(
        primitive.model_copy(update={arm: traj.with_positions(positions)}),
        SizeRule.APPROACH_SHIFT,
        ratio,
        delta_m,
        ratio != wanted,
    )


def turn_with_pivot(
    primitive: BimanualPrimitive,
    delta_m: float,
    direction: np.ndarray,
    settings: AdaptSettings,
    size: SizeMeasure | None = None,
) -> Resized:
    """:data:`SizeRule.PIVOT_FRAME` along ``direction`` (L - R) [-], with the objects' measures
    ``size``: the near face moves by the change of the whole object's length along the direction,
    L_new - L_base (a bottle's cap end, which the slice of Eq. 5 may miss), and heights follow the
    height ratio, clamped by ``settings.max_height_ratio_change``. Without ``size``: δ_size
    ``delta_m`` [m] and heights kept.

    The pivot edge is o_base's bottom edge on the support's side; it moves out by half the length
    change with the new object's face (o_new's centre is o_base's after the instance level).
    |s - 1|, s = L_new / L_base, is clamped to ``settings.max_scale_change``.

    Raises:
        InputError: the primitive has no primary arm.
    """
    if primitive.primary_arm is None:
        raise InputError("the pivot_frame rule needs primitive.primary_arm")
    primary: Arm = primitive.primary_arm
    support = other_arm(primary)
    outward = direction if support == "left" else -direction
    base = primitive.base_cloud
    geo = primitive.base_object
    length = geo.characteristic_dimension_m if size is None else size.base_length_m
    change = delta_m if size is None else size.new_length_m - size.base_length_m
    height_ratio = 1.0 if size is None else _clamped_ratio(size.height_ratio, settings)
    top = _top(geo if base is None else base, "o_base")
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
        primitive.model_copy(update=update), SizeRule.PIVOT_FRAME, scale, applied, scale != wanted, True
    )


def apply_size_rule(
    rule: SizeRule,
    primitive: BimanualPrimitive,
    delta_m: float,
    direction: np.ndarray,
    settings: AdaptSettings,
    size: SizeMeasure | None = None,
) -> Resized:
    """Apply one of the built-in size rules (see :class:`SizeRule`); ``size``, both objects'
    measures, is used by the rules that need more than δ_size (``pivot_frame``)."""
    if rule is SizeRule.PRIMARY_SCALE:
        return scale_primary(primitive, delta_m, direction, settings)
    if rule is SizeRule.SYMMETRIC:
        return shift_symmetric(primitive, delta_m, direction, settings)
    if rule is SizeRule.PROPORTIONAL:
        return spread_proportionally(primitive, delta_m, direction, settings, size)
    if rule is SizeRule.PIVOT_FRAME:
        return turn_with_pivot(primitive, delta_m, direction, settings, size)
    return shift_approach(primitive, delta_m, direction, settings, size)


def _across(direction: np.ndarray) -> np.ndarray:
    """The horizontal unit (3,) across the horizontal ``direction`` (turned +90 deg about z) [-]."""
    return np.array([-direction[1], direction[0], 0.0])


def _with_positions(
    primitive: BimanualPrimitive, moved: Callable[[PoseTrajectory], np.ndarray]
) -> BimanualPrimitive:
    """``primitive`` with each arm's positions replaced by ``moved(trajectory)`` (T,3) [m]."""
    return primitive.model_copy(
        update={
            arm: primitive.arm(arm).with_positions(moved(primitive.arm(arm))) for arm in ("left", "right")
        }
    )


def follow_height(
    primitive: BimanualPrimitive, ratio: float | np.ndarray, rule: HeightRule, floor_m: float = 0.0
) -> BimanualPrimitive:
    """The contact height made to follow the height ratio H_new / H_base ``ratio`` [-] by ``rule``
    (see :class:`HeightRule`; ``turned`` multiplies every waypoint's height by its own ratio, (T,)
    from :func:`turned_height_ratios`); no waypoint is lowered below ``floor_m`` [m] (a waypoint
    already below it keeps its own height)."""

    def followed(traj: PoseTrajectory) -> np.ndarray:
        p = traj.positions.copy()
        z = p[:, 2]
        moved = z + (ratio - 1.0) * z[0] if rule is HeightRule.SHIFT else ratio * z
        p[:, 2] = np.maximum(moved, np.minimum(z, floor_m))
        return p

    return _with_positions(primitive, followed)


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
    """:data:`HeightRule.TURNED`'s ratio (T,) [-] at each waypoint: e_new / e_base, the objects'
    vertical extents e = E |sin theta| + H |cos theta| [m] at the object's turn theta about
    ``direction`` there (:func:`object_turns`; E the depth across the direction, H the height),
    each clamped like the height ratio by ``settings.max_height_ratio_change``."""
    theta = object_turns(primitive, direction)
    c, s_ = np.abs(np.cos(theta)), np.abs(np.sin(theta))
    wanted = (size.new_depth_m * s_ + size.new_height_m * c) / (
        size.base_depth_m * s_ + size.base_height_m * c
    )
    lim = settings.max_height_ratio_change
    out: np.ndarray = np.clip(wanted, 1.0 - lim, 1.0 + lim)
    return out


def follow_depth(
    primitive: BimanualPrimitive, ratio: float, direction: np.ndarray, rule: DepthRule = DepthRule.OFFSET
) -> BimanualPrimitive:
    """The arms made to follow the depth ratio E_new / E_base ``ratio`` [-] across the measuring
    ``direction`` [-] (horizontally) by ``rule`` (see :class:`DepthRule`), about o_base's centre.

    An arm that starts beside the object (offset ~0, e.g. squeezing it along ``direction``) barely
    moves; one behind it (a push on the far wall of a longer basket) follows that wall."""
    across = _across(direction)
    centre = _base_centroid(primitive)

    def followed(traj: PoseTrajectory) -> np.ndarray:
        offsets = (traj.positions - centre) @ across
        if rule is DepthRule.OFFSET:
            offsets = np.full_like(offsets, offsets[0])
        return np.asarray(traj.positions + (ratio - 1.0) * np.outer(offsets, across))

    return _with_positions(primitive, followed)


class SkillRules(Protocol):
    """What stage 3 asks of a skill (implemented by :class:`binomap_core.skill.base.Skill`)."""

    name: str

    def yaw_matters(self, category: str | None) -> bool:
        """Whether the yaw of an object of ``category`` on the table matters to the skill."""
        ...

    def measuring_direction(self, primitive: BimanualPrimitive) -> np.ndarray:
        """The horizontal unit direction (3,) the characteristic dimension is measured along [-]."""
        ...

    def resize(
        self,
        primitive: BimanualPrimitive,
        delta_size_m: float,
        direction: np.ndarray,
        settings: AdaptSettings,
        size: SizeMeasure | None = None,
    ) -> Resized:
        """The parameterisation rule: the primitive modulated by δ_size [m] (Eq. 5), applied once;
        ``size`` holds both objects' measures (heights, lengths and depths), for a rule that needs
        more than δ_size."""
        ...

    def adapt_settings(self, overrides: Mapping[str, HyperValue] | None = None) -> AdaptSettings:
        """Stage 3's settings from the skill's hyperparameters (``overrides`` win)."""
        ...

    def check_constraints(self, primitive: BimanualPrimitive) -> list[str]:
        """Violations of the skill's motion pattern by ``primitive`` (empty when it conforms)."""
        ...


def resolve_skill(primitive: BimanualPrimitive, skill: SkillRules | str | None) -> SkillRules:
    """``skill`` itself, the registered skill of that name, or the primitive's own skill.

    Raises:
        UnknownPluginError: no such skill; the message lists the registered ones.
    """
    if skill is None or isinstance(skill, str):
        from binomap_core import plugins

        found: SkillRules = plugins.get("skill", skill or primitive.skill)
        return found
    return skill


def _record(primitive: BimanualPrimitive, values: dict[str, float | int | str | bool]) -> BimanualPrimitive:
    settings = dict(primitive.provenance.stage_settings)
    settings[ADAPT_KEY] = {**settings.get(ADAPT_KEY, {}), **values}
    return primitive.model_copy(
        update={"provenance": primitive.provenance.model_copy(update={"stage_settings": settings})}
    )


# ------------------------------------------------------------------------------------ the stage
def keep_idle_arm(adapted: BimanualPrimitive, original: BimanualPrimitive) -> BimanualPrimitive:
    """``adapted`` with a single-arm primitive's idle arm as in ``original``: that arm is parked
    away from the object, so neither the object's placement nor its size moves it. Turned with a
    toppled cup yawed by 12-15 deg, the parked hand left the arm's reach (cup category: unreachable,
    left arm, x3 of 60)."""
    if original.category is not SkillCategory.SINGLE_ARM or original.primary_arm is None:
        return adapted
    idle = other_arm(original.primary_arm)
    return adapted.model_copy(update={idle: original.arm(idle)})


def adapt_instance(
    primitive: BimanualPrimitive,
    o_new: ObjectInput,
    skill: SkillRules | str | None = None,
    settings: AdaptSettings | None = None,
    prescale: bool = False,
) -> BimanualPrimitive:
    """Instance level: the primitive moved by o_new's (dx, dy[, yaw]) relative to o_base (a
    single-arm primitive's idle arm stays parked: :func:`keep_idle_arm`).

    Args:
        primitive: the learned (or already adapted) primitive; its ``base_cloud`` is o_base.
        o_new: the object at its new placement, cloud (N,3) or geometry, task frame [m].
        skill: the skill's rules, a skill name, or None for the primitive's own skill.
        settings: ICP settings (default: the skill's).
        prescale: o_new may be another instance: match o_base scaled by the height ratio.

    Raises:
        InputError: the yaw matters and a cloud is missing.
        PerceptionError: an empty or degenerate cloud, or no ICP alignment.
        UnknownPluginError: an unknown skill name.
    """
    rules = resolve_skill(primitive, skill)
    s = settings or rules.adapt_settings(primitive.hyperparameters)
    with_yaw = rules.yaw_matters(primitive.base_object.category)
    est = estimate_placement(primitive, o_new, with_yaw, s, prescale)
    moved = keep_idle_arm(move_primitive(primitive, est.motion), primitive)
    return _record(
        moved,
        {
            "skill": rules.name,
            "placement": "translate_yaw" if with_yaw else "translate",
            "placement_method": est.method,
            "icp_fitness": est.fitness,
            "icp_prescale": est.prescale,
            "dx_m": est.motion.dx,
            "dy_m": est.motion.dy,
            "yaw_rad": est.motion.yaw,
            "centre_x_m": est.motion.centre_xy[0],
            "centre_y_m": est.motion.centre_xy[1],
        },
    )


@dataclass(frozen=True)
class SizeMeasure:
    """Eq. 5 on both objects: characteristic dimensions D [m], slice heights [m], heights H [m], the
    lengths L [m], the whole clouds' extents along the measuring direction (D when a geometry is
    given), and the depths E [m], their extents across it (horizontal; equal when a geometry is
    given)."""

    base_dimension_m: float
    new_dimension_m: float
    base_slice_m: float
    new_slice_m: float
    base_height_m: float
    new_height_m: float
    base_depth_m: float = 1.0
    new_depth_m: float = 1.0
    base_length_m: float = 1.0
    new_length_m: float = 1.0

    @property
    def depth_ratio(self) -> float:
        """E_new / E_base [-]."""
        return self.new_depth_m / self.base_depth_m

    @property
    def delta_size_m(self) -> float:
        """δ_size = D_new - D_base [m]."""
        return self.new_dimension_m - self.base_dimension_m

    @property
    def height_ratio(self) -> float:
        """H_new / H_base [-]."""
        return self.new_height_m / self.base_height_m


def _top(obj: ObjectInput, what: str) -> float:
    if isinstance(obj, ObjectGeometry):
        return float(obj.centroid[2] + 0.5 * obj.extents[2])
    return float(bounds(obj, 0.0, what).upper[2])


def measure_size(
    primitive: BimanualPrimitive, o_new: ObjectInput, direction: np.ndarray, settings: AdaptSettings
) -> SizeMeasure:
    """Eq. 5: the characteristic dimension of o_base (on its slice) and of o_new (on the slice at the
    same fraction of its height), along ``direction`` [-].

    Raises:
        PerceptionError: a cloud is empty, or a slice holds too few points.
        InputError: the base object's height is not positive.
    """
    geo = primitive.base_object
    base = primitive.base_cloud
    h_base = _top(geo if base is None else base, "o_base")
    if h_base <= 0.0:
        raise InputError(f"the base object's height is {h_base:.4f} m: it must lie above the table")
    h_new = _top(o_new, "o_new")
    base_slice = geo.slice_height_m
    new_slice = base_slice * h_new / h_base
    d_base = geo.characteristic_dimension_m if base is None else _chord(base, base_slice, direction, settings)
    if isinstance(o_new, ObjectGeometry):
        d_new = o_new.characteristic_dimension_m
    else:
        d_new = _chord(o_new, new_slice, direction, settings, "o_new")
    if base is None or isinstance(o_new, ObjectGeometry):
        return SizeMeasure(
            d_base, d_new, base_slice, new_slice, h_base, h_new, base_length_m=d_base, new_length_m=d_new
        )
    across = _across(direction)
    depths = (_extent(base, across, "o_base"), _extent(o_new, across, "o_new"))
    lengths = (_extent(base, direction, "o_base"), _extent(o_new, direction, "o_new"))
    return SizeMeasure(d_base, d_new, base_slice, new_slice, h_base, h_new, *depths, *lengths)


def _extent(cloud: np.ndarray, direction: np.ndarray, what: str) -> float:
    """The extent of the whole cloud along ``direction`` [m] (the depth: a slice of o_base's stored,
    thinned cloud can hold too few points to span the object, e.g. 48 on a lying cup)."""
    along = check_cloud(cloud, what) @ direction
    return float(along.max() - along.min())


def _chord(
    cloud: np.ndarray, height_m: float, direction: np.ndarray, settings: AdaptSettings, what: str = "o_base"
) -> float:
    """The longest chord along ``direction`` of the cloud's slice at ``height_m`` (Eq. 5) [m]."""
    return characteristic_dimension(
        horizontal_slice(cloud, height_m, settings.slice_thickness_m, what), direction
    )


def _verified(primitive: BimanualPrimitive) -> tuple[float, float]:
    """The verified d_k̂ [m] and s_k̂ [-] of stage 2 (NaN-free: 0 and 1 when there was no adjustment)."""
    ok = [st for st in primitive.provenance.contact_adjustment if st.success]
    return (ok[-1].distance_m, ok[-1].scale) if ok else (0.0, 1.0)


def adapt_category(
    primitive: BimanualPrimitive,
    o_new: ObjectInput,
    skill: SkillRules | str | None = None,
    settings: AdaptSettings | None = None,
) -> BimanualPrimitive:
    """Category level: δ_size of Eq. 5 applied once through the skill's size rule, and the contact
    height made to follow the new object (heights scaled by H_new / H_base, clamped by
    ``settings.max_height_ratio_change``); a single-arm primitive's idle arm stays parked
    (:func:`keep_idle_arm`).

    The result's ``base_object`` is o_new's geometry (measured on its slice) and its ``base_cloud``
    o_new (when a cloud), so that it can itself be adapted again.

    Raises:
        PerceptionError: a cloud is empty, or a slice holds too few points.
        InputError: the skill's rule needs what the primitive lacks (a primary arm).
        UnknownPluginError: an unknown skill name.
    """
    rules = resolve_skill(primitive, skill)
    s = settings or rules.adapt_settings(primitive.hyperparameters)
    direction = rules.measuring_direction(primitive)
    size = measure_size(primitive, o_new, direction, s)
    ratio = _clamped_ratio(size.height_ratio, s)
    depth = _clamped_ratio(size.depth_ratio, s)
    resized = rules.resize(primitive, size.delta_size_m, direction, s, size=size)
    out = resized.primitive
    if not resized.follows_height:
        rule = HeightRule(s.height_rule)
        heights = turned_height_ratios(out, size, direction, s) if rule is HeightRule.TURNED else ratio
        out = follow_height(out, heights, rule, s.min_height_m)
    out = keep_idle_arm(follow_depth(out, depth, direction, DepthRule(s.depth_rule)), primitive)
    geo = primitive.base_object
    if isinstance(o_new, ObjectGeometry):
        new_geo, new_cloud = o_new, None
    else:
        new_geo = measure_geometry(o_new, direction, size.new_slice_m, s.slice_thickness_m, 0.0, geo.category)
        new_cloud = check_cloud(o_new, "o_new")
    out = out.model_copy(update={"base_object": new_geo, "base_cloud": new_cloud})
    d_hat, s_hat = _verified(primitive)
    return _record(
        out,
        {
            "skill": rules.name,
            "size_rule": str(resized.rule),
            "delta_size_m": size.delta_size_m,
            "applied_delta_m": resized.applied_delta_m,
            "size_clamped": resized.clamped,
            "scale": resized.scale,
            "verified_distance_m": d_hat,
            "verified_scale": s_hat,
            "total_scale": s_hat * resized.scale,
            "base_dimension_m": size.base_dimension_m,
            "new_dimension_m": size.new_dimension_m,
            "base_slice_m": size.base_slice_m,
            "new_slice_m": size.new_slice_m,
            "height_ratio": ratio,
            "height_rule": str(resized.rule) if resized.follows_height else s.height_rule,
            "depth_ratio": depth,
            "depth_rule": s.depth_rule,
        },
    )


def adapt(
    primitive: BimanualPrimitive,
    o_new: ObjectInput,
    skill: SkillRules | str | None = None,
    settings: AdaptSettings | None = None,
    level: Level = "both",
) -> BimanualPrimitive:
    """Stage 3: :func:`adapt_instance`, then :func:`adapt_category` (``level="both"``), or one of them.

    Raises:
        InputError: an unknown level, or what the two levels raise.
    """
    if level not in LEVELS:
        raise InputError(f"unknown adaptation level '{level}' (levels: {', '.join(LEVELS)})")
    rules = resolve_skill(primitive, skill)
    s = settings or rules.adapt_settings(primitive.hyperparameters)
    stale = {k: v for k, v in primitive.provenance.stage_settings.items() if k != ADAPT_KEY}
    out = primitive.model_copy(
        update={"provenance": primitive.provenance.model_copy(update={"stage_settings": stale})}
    )
    if level in ("instance", "both"):
        out = adapt_instance(out, o_new, rules, s, prescale=level == "both")
    if level in ("category", "both"):
        out = adapt_category(out, o_new, rules, s)
    return _record(out, {"level": level})
