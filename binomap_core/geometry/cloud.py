"""Geometry of an object's point cloud, shared by perception and stages 2 and 3.

Every function takes an (N,3) cloud in metres and checks it first, so that an empty or degenerate
cloud is a :class:`PerceptionError` naming what it is, never a crash inside open3d.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from binomap_core.errors import PerceptionError
from binomap_core.models import ObjectGeometry

MIN_POINTS = 10
"""Fewest points a cloud must have to be measured [-]."""

SLICE_THICKNESS_M = 0.002
"""Default thickness of a horizontal slice [m]."""

WIDE_SLICE_THICKNESS_M = 0.004
"""Thickness a slice is taken at again when it holds fewer than 3 points [m]. A cloud thinned to
3 mm voxels (a primitive's stored o_base) keeps a vertical wall's points in layers one voxel
apart, each about 1 mm thick, so a 2 mm slice can fall between two of them; 4 mm always holds
one."""

CHORD_BIN_M = 0.004
"""Default width of the strips across the measuring direction in :func:`characteristic_dimension` [m]."""


def check_cloud(points: np.ndarray, what: str = "cloud", min_points: int = MIN_POINTS) -> np.ndarray:
    """``points`` as a float (N,3) array of at least ``min_points`` finite, non-coincident points.

    Raises:
        PerceptionError: wrong shape, too few points, non-finite values, or all points (nearly) equal.
    """
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise PerceptionError(f"{what}: expected an (N, 3) point cloud, got shape {arr.shape}")
    if len(arr) < min_points:
        raise PerceptionError(f"{what}: {len(arr)} points, at least {min_points} are needed")
    if not np.isfinite(arr).all():
        raise PerceptionError(f"{what}: the cloud has non-finite coordinates")
    if float(np.ptp(arr, axis=0).max()) < 1e-6:
        raise PerceptionError(f"{what}: degenerate cloud (all {len(arr)} points coincide)")
    return arr


def centroid(points: np.ndarray, what: str = "cloud") -> np.ndarray:
    """Mean of the points (3,) [m]."""
    return np.asarray(check_cloud(points, what).mean(axis=0))


@dataclass(frozen=True)
class Bounds:
    """Axis-aligned bounds of a cloud: ``lower`` and ``upper`` (3,) [m]; their middle and size."""

    lower: np.ndarray
    upper: np.ndarray

    @property
    def centre(self) -> np.ndarray:
        """Middle of the box (3,) [m]."""
        return np.asarray(0.5 * (self.lower + self.upper))

    @property
    def extents(self) -> np.ndarray:
        """Side lengths (3,) [m]."""
        return np.asarray(self.upper - self.lower)


def bounds(points: np.ndarray, support_height_m: float | None = None, what: str = "cloud") -> Bounds:
    """Axis-aligned bounds [m]. With ``support_height_m`` the bottom is the support plane: a camera
    never sees an object's underside, so the cloud's lowest point sits above the table."""
    arr = check_cloud(points, what)
    lower, upper = arr.min(axis=0), arr.max(axis=0)
    if support_height_m is not None:
        lower[2] = min(lower[2], support_height_m)
    return Bounds(lower, upper)


@dataclass(frozen=True)
class Footprint:
    """The smallest rectangle holding a cloud seen from above: its ``centre_xy`` [m], the ``yaw`` of
    its long side [rad] (modulo pi), its ``length`` (long side) and ``width`` [m]."""

    centre_xy: np.ndarray
    yaw: float
    length: float
    width: float

    def frame(self) -> np.ndarray:
        """The 3x3 rotation whose x axis is the long side, z vertical [-]."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def footprint(points: np.ndarray, what: str = "cloud") -> Footprint:
    """The cloud's minimum-area footprint rectangle (OpenCV ``minAreaRect`` of the points' x, y)."""
    import cv2

    arr = check_cloud(points, what)
    (cx, cy), (w, h), angle = cv2.minAreaRect(arr[:, :2].astype(np.float32))
    yaw = math.radians(angle) if w >= h else math.radians(angle + 90.0)
    return Footprint(np.array([cx, cy]), yaw, float(max(w, h)), float(min(w, h)))


def horizontal_slice(
    points: np.ndarray, height_m: float, thickness_m: float = SLICE_THICKNESS_M, what: str = "cloud"
) -> np.ndarray:
    """The points within ``thickness_m / 2`` of the plane z = ``height_m`` [m].

    A slice holding fewer than 3 points is taken once more :data:`WIDE_SLICE_THICKNESS_M` thick
    (when that is thicker), so that a thinned cloud's layers cannot hide a wall that is there.

    Raises:
        PerceptionError: the slice holds too few points (the object does not reach that height).
    """
    arr = check_cloud(points, what)
    if thickness_m <= 0.0:
        raise ValueError(f"slice thickness must be positive, got {thickness_m}")
    off = np.abs(arr[:, 2] - height_m)
    sel = arr[off <= 0.5 * thickness_m]
    if len(sel) < 3 and thickness_m < WIDE_SLICE_THICKNESS_M:
        sel = arr[off <= 0.5 * WIDE_SLICE_THICKNESS_M]
    return check_cloud(sel, f"{what}: slice at z = {height_m:.4f} m", min_points=3)


def _horizontal_unit(direction: np.ndarray) -> np.ndarray:
    d = np.asarray(direction, dtype=np.float64).copy()
    d[2] = 0.0
    n = float(np.linalg.norm(d))
    if n < 1e-9:
        raise ValueError("the measuring direction must have a horizontal component")
    return d / n


def voxel_downsample(points: np.ndarray, voxel_m: float) -> np.ndarray:
    """The cloud (N,3) [m] thinned to one point (the mean) per ``voxel_m`` [m] cube (open3d)."""
    import open3d as o3d

    arr = check_cloud(points, "cloud", min_points=1)
    if voxel_m <= 0.0:
        raise ValueError("voxel_m must be positive")
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(arr)).voxel_down_sample(voxel_m)
    out: np.ndarray = np.asarray(pc.points, dtype=np.float64)
    return out


def characteristic_dimension(
    points: np.ndarray, direction: np.ndarray, bin_width_m: float = CHORD_BIN_M, what: str = "slice"
) -> float:
    """Eq. 5: the longest extent of the cloud parallel to ``direction`` (made horizontal) [m].

    The points are cut into strips ``bin_width_m`` wide across the direction, counted from the
    cloud's own extreme (so the result does not depend on where the object stands); the answer is
    the longest span along the direction within one strip, i.e. the longest chord parallel to it.
    """
    arr = check_cloud(points, what, min_points=2)
    d = _horizontal_unit(direction)
    perp = np.array([-d[1], d[0], 0.0])
    along = arr @ d
    across = arr @ perp
    strip = np.floor((across - across.min()) / bin_width_m).astype(np.int64)
    order = np.argsort(strip, kind="stable")
    _, starts = np.unique(strip[order], return_index=True)
    hi = np.maximum.reduceat(along[order], starts)
    lo = np.minimum.reduceat(along[order], starts)
    return float((hi - lo).max())


def measure_geometry(
    cloud: np.ndarray,
    direction: np.ndarray,
    slice_height_m: float,
    slice_thickness_m: float = SLICE_THICKNESS_M,
    support_height_m: float | None = 0.0,
    category: str | None = None,
    size: Mapping[str, float] | None = None,
) -> ObjectGeometry:
    """The :class:`ObjectGeometry` of an object's cloud, all in one frame (the task frame) [m].

    Args:
        cloud: (N,3) object points [m].
        direction: the inter-arm direction the characteristic dimension is measured along [-].
        slice_height_m: height of the horizontal slice of Eq. 5 in the cloud's frame [m].
        slice_thickness_m: thickness of that slice [m].
        support_height_m: height of the support plane (the table) closing the unseen bottom of the
            bounding box, or None to use the cloud's own lowest point [m].
        category: the object category, if known.
        size: the instance's size parameters [m], if known.
    """
    box = bounds(cloud, support_height_m, what=f"{category or 'object'} cloud")
    sl = horizontal_slice(cloud, slice_height_m, slice_thickness_m, what=f"{category or 'object'} cloud")
    d = _horizontal_unit(direction)
    return ObjectGeometry(
        centroid=box.centre,
        extents=box.extents,
        characteristic_dimension_m=characteristic_dimension(sl, d),
        direction=d,
        slice_height_m=slice_height_m,
        category=category,
        size=dict(size or {}),
    )


MAX_ICP_POINTS = 6000
"""Clouds are thinned (deterministically) to at most this many points before ICP [-]."""

TIE_FITNESS = 0.005
"""ICP fits within this fitness of the best are ties [-]."""
TIE_RMSE = 0.02
"""... if their RMS distance is also within this fraction of the best [-]."""


@dataclass(frozen=True)
class PlanarDisplacement:
    """How an object moved on the table between two clouds.

    Fields:
        dx, dy: displacement of the first cloud's centroid [m].
        yaw: rotation about the vertical [rad], in (-pi, pi].
        transform: the 4x4 rigid transform from the first cloud to the second [m].
        fitness: fraction of the first cloud's points matched [-].
        rmse: RMS distance of the matched points [m].
    """

    dx: float
    dy: float
    yaw: float
    transform: np.ndarray
    fitness: float
    rmse: float


def _planar(T: np.ndarray) -> np.ndarray:
    yaw = math.atan2(T[1, 0], T[0, 0])
    out = np.eye(4)
    out[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    out[:2, 3] = T[:2, 3]
    return out


def planar_displacement(
    source: np.ndarray,
    target: np.ndarray,
    yaw_candidates: int = 8,
    max_distance_m: float = 0.01,
    voxel_m: float = 0.003,
    yaw_symmetry: int = 1,
) -> PlanarDisplacement:
    """dx, dy [m] and yaw [rad] that move ``source`` onto ``target`` (both (N,3), same object), by ICP.

    ICP (open3d; point-to-point, then point-to-plane to finish) starts from the centroid offset at
    ``yaw_candidates`` evenly spaced yaws over 2 pi / ``yaw_symmetry`` [-] and keeps the best fit
    (most matched points, then lowest RMS; exact ties go to the smallest rotation). Each result is
    projected onto a planar motion. A box or basket's yaw is defined only modulo pi
    (``yaw_symmetry`` 2): a start turned by pi from another one starts the same body's fit again,
    so its starts span half a turn, and the yaw found may be the one turned by pi. A body of
    revolution's yaw is not defined at all. It runs on one thread (:func:`_one_thread`), so that
    the same clouds give the same motion to the last bit.

    Raises:
        ValueError: ``yaw_candidates`` or ``yaw_symmetry`` below 1.
        PerceptionError: no start's fit matches a fifth of the points, or a cloud is empty.
    """
    if yaw_symmetry < 1:
        raise ValueError("yaw_symmetry must be at least 1")
    with _one_thread():
        return _register(
            source, target, yaw_candidates, max_distance_m, voxel_m, 2.0 * math.pi / yaw_symmetry
        )


def load_open3d() -> None:
    """Import open3d now: about 0.7 s, once per process, that the first fit would otherwise pay (a
    worker calls this before its first trial's clock starts)."""
    import open3d  # noqa: F401


@contextmanager
def _one_thread() -> Iterator[None]:
    """open3d limited to one thread for the block: its ICP sums the point pairs' terms in parallel, in
    an order that changes from run to run (the same clouds gave yaws that differed by ~1e-17 rad,
    and a chaotic rollout after them ended ~1 mm apart)."""
    import open3d as o3d

    previous = o3d.utility.get_max_threads()
    o3d.utility.set_max_threads(1)
    try:
        yield
    finally:
        o3d.utility.set_max_threads(previous)


def _register(
    source: np.ndarray,
    target: np.ndarray,
    yaw_candidates: int,
    max_distance_m: float,
    voxel_m: float,
    yaw_span_rad: float,
) -> PlanarDisplacement:
    import open3d as o3d

    src = check_cloud(source, "source cloud")
    tgt = check_cloud(target, "target cloud")
    if yaw_candidates < 1:
        raise ValueError("yaw_candidates must be at least 1")
    c_src = src.mean(axis=0)
    pcs = []
    # Register about the source centroid, so that a spurious tilt moves no point far.
    for arr in (src - c_src, tgt - c_src):
        pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(arr)).voxel_down_sample(voxel_m)
        if len(pc.points) > MAX_ICP_POINTS:
            pc = pc.uniform_down_sample(math.ceil(len(pc.points) / MAX_ICP_POINTS))
        pc.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=4 * voxel_m + 0.004, max_nn=30))
        pcs.append(pc)
    c_tgt = tgt.mean(axis=0) - c_src
    point = o3d.pipelines.registration.TransformationEstimationPointToPoint()
    plane = o3d.pipelines.registration.TransformationEstimationPointToPlane()
    crit = o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=60)
    results = []
    for k in range(yaw_candidates):
        yaw0 = yaw_span_rad * k / yaw_candidates
        init = np.eye(4)
        init[:2, :2] = [[math.cos(yaw0), -math.sin(yaw0)], [math.sin(yaw0), math.cos(yaw0)]]
        init[:3, 3] = c_tgt
        T = init
        for dist, est in (
            (4 * max_distance_m, point),
            (max_distance_m, point),
            (0.4 * max_distance_m, plane),
        ):
            reg = o3d.pipelines.registration.registration_icp(pcs[0], pcs[1], dist, T, est, crit)
            T = _planar(np.asarray(reg.transformation))
        final = o3d.pipelines.registration.evaluate_registration(pcs[0], pcs[1], 0.4 * max_distance_m, T)
        results.append((float(final.fitness), float(final.inlier_rmse), T))
    best_fit = max(r[0] for r in results)
    if best_fit < 0.2:
        raise PerceptionError(f"ICP found no alignment of the two clouds (best fitness {best_fit:.2f})")
    best_rmse = min(r[1] for r in results if r[0] >= best_fit - TIE_FITNESS)
    # Ties (a sphere fits at any yaw) go to the smallest rotation.
    fitness, rmse, T = min(
        (r for r in results if r[0] >= best_fit - TIE_FITNESS and r[1] <= (1.0 + TIE_RMSE) * best_rmse),
        key=lambda r: abs(math.atan2(r[2][1, 0], r[2][0, 0])),
    )
    to_world = np.eye(4)
    to_world[:3, 3] = c_src
    T_world = to_world @ T @ np.linalg.inv(to_world)
    return PlanarDisplacement(
        float(T[0, 3]), float(T[1, 3]), math.atan2(T[1, 0], T[0, 0]), T_world, fitness, rmse
    )
