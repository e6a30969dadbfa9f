"""Stage 3's instance level: where o_new lies relative to o_base (:func:`estimate_placement`) and the
primitive moved with it (:class:`PlanarMotion`, :func:`move_primitive`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.errors import InputError
from binomap_core.geometry.cloud import bounds, check_cloud, footprint, planar_displacement
from binomap_core.models import BimanualPrimitive, ObjectGeometry, PoseTrajectory
from binomap_core.stages.adapt.measure import base_centroid, object_top
from binomap_core.stages.adapt.settings import AdaptSettings, ObjectInput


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


def _prescale(base: np.ndarray, new: np.ndarray, ratio: float, settings: AdaptSettings) -> np.ndarray:
    """The 3x3 scaling that makes o_base the size of o_new [-]: along the long and the short side of
    o_base's footprint rectangle by the ratios of the two footprints' sides, vertically by the height
    ``ratio``; each ratio clamped like the height ratio."""
    fb, fn = footprint(base, "o_base"), footprint(new, "o_new")
    sides = (settings.clamp_ratio(fn.length / fb.length), settings.clamp_ratio(fn.width / fb.width))
    R = fb.frame()
    return np.asarray(R @ np.diag([*sides, ratio]) @ R.T)


def least_equivalent_yaw(yaw: float, symmetry: int) -> float:
    """The turn [rad] nearest zero among ``yaw`` [rad] plus multiples of 2 pi / ``symmetry``: the
    same pose of a body that looks the same turned by 2 pi / ``symmetry`` (>= 1) [-]."""
    if symmetry < 1:
        raise ValueError(f"a yaw symmetry order must be at least 1, got {symmetry}")
    period = 2.0 * math.pi / symmetry
    return float(yaw - period * round(yaw / period))


def least_turn(motion: PlanarMotion, symmetry: int, middle_xy: tuple[float, float]) -> PlanarMotion:
    """The same placement of a body that looks the same turned by 2 pi / ``symmetry`` about its
    ``middle_xy`` [m], as the motion of least turn (:func:`least_equivalent_yaw`): the middle goes
    where ``motion`` takes it, and the turn is the least equivalent one. ``motion`` itself when its
    turn is already the least."""
    yaw = least_equivalent_yaw(motion.yaw, symmetry)
    if yaw == motion.yaw:
        return motion
    mx, my = middle_xy
    moved = motion.matrix() @ np.array([mx, my, 0.0, 1.0])
    return PlanarMotion(float(moved[0] - mx), float(moved[1] - my), yaw, (mx, my))


def estimate_placement(
    primitive: BimanualPrimitive,
    o_new: ObjectInput,
    with_yaw: bool,
    settings: AdaptSettings,
    prescale: bool = False,
    yaw_symmetry: int = 1,
) -> PlacementEstimate:
    """dx, dy [m] (and yaw [rad] if ``with_yaw``) of o_new relative to o_base.

    With a cloud and a ``base_cloud``, ICP (:func:`planar_displacement`) decides. With ``prescale``
    (the new object may be another size) o_base is first scaled about its footprint centre to o_new's
    size (:func:`_prescale`: the footprint rectangles' sides and the height ratio H_new / H_base), so
    that ICP matches surfaces of similar size (a box of other proportions scaled by its height alone
    matches no surface), and ICP gives only the yaw: dx, dy move the footprint centre (the middle of
    the bounding box in the yawed object frame) onto o_new's, since a rigid fit of two different
    sizes may align one face instead of the middle; a body of revolution then needs no ICP at all
    (``footprint``). Without two clouds the centroids decide, which cannot see a yaw.

    At either level the yaw is the smallest of the turns equivalent under o_base's ``yaw_symmetry``
    (the order of its category's turn symmetry, :func:`least_equivalent_yaw`, :func:`least_turn`):
    ICP on a partial view of a rectangular basket or a box, of the same size or another, may find it
    turned by pi, and a motion turned with it would have the arms swap sides, out of their reach.

    Raises:
        InputError: ``with_yaw`` but o_base or o_new is not a cloud.
        PerceptionError: ICP found no alignment, or a cloud is empty or degenerate.
    """
    base = primitive.base_cloud
    if isinstance(o_new, ObjectGeometry) or base is None:
        if with_yaw:
            missing = "the primitive has no base_cloud (o_base)" if base is None else "o_new is a geometry"
            raise InputError(f"the yaw of a '{primitive.skill}' object needs two clouds: {missing}")
        c0 = base_centroid(primitive)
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
        ratio = settings.clamp_ratio(object_top(new, "o_new") / object_top(base, "o_base"))
        source = middle + (source - middle) @ _prescale(base, new, ratio, settings).T
    found = planar_displacement(
        source,
        new,
        yaw_candidates=max(1, settings.icp_yaw_candidates // yaw_symmetry) if with_yaw else 1,
        max_distance_m=settings.icp_max_distance_m,
        yaw_symmetry=yaw_symmetry,
    )
    yaw = found.yaw if with_yaw else 0.0
    if not prescale:
        c0 = source.mean(axis=0)
        motion = PlanarMotion(found.dx, found.dy, yaw, (float(c0[0]), float(c0[1])))
        return PlacementEstimate(
            least_turn(motion, yaw_symmetry, (float(middle[0]), float(middle[1]))), "icp", found.fitness
        )
    # Another instance: ICP gives the yaw; the footprint centres, in the object's yawed frame, the move.
    yaw = least_equivalent_yaw(yaw, yaw_symmetry)
    R = Rotation.from_euler("z", yaw)
    c1 = R.apply(bounds(R.inv().apply(new), 0.0, "o_new").centre)
    motion = PlanarMotion(
        float(c1[0] - middle[0]),
        float(c1[1] - middle[1]),
        yaw,
        (float(middle[0]), float(middle[1])),
    )
    return PlacementEstimate(motion, "icp_footprint", found.fitness, ratio)
