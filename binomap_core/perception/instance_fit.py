"""Estimating an object's size parameters and placement from RGB-D views of it (render and compare).

The category and its initial state are known; its size and where it stands are not. A candidate
instance is the category's pieces at some size, spawned in the state at (x, y, yaw) on the table
(the spawn convention of :meth:`~binomap_core.objects.ObjectCategory.spawn_pose_matrix`, table top
at z = 0), drawn into each view's camera as a depth image: points on its surface, those facing the
camera, splatted into a z-buffer (companion bodies, such as a heavy basket's load, only hide what
is behind them). A candidate is scored against what the camera saw:

- the truncated squared distances from the seen object points to the drawn ones, and from the
  drawn ones to the seen ones (both relative to the truncation's), so that a candidate reaching a
  little past the object's outline costs as much as one falling short of it;
- each pixel where the candidate stands in front of what the camera saw through free space (the
  table around the object) is a miss, counted relative to the object's pixels;
- pixels the view cannot judge are left out: occluded by the hands, without a reading, showing
  something else above the table (it may be a part of the object the segmentation split off), the
  band just above the table that the segmentation drops, and surfaces seen at a grazing angle,
  where a sub-pixel difference in outline is a centimetre in depth; misses are not counted in a
  guard band along the outline.

The search, Nelder-Mead on every second pixel first and then on all: the base instance's surface
is posed from four yaws (the seen footprint's long side against the instance's), then scaled along
its body axes (one scale across a body of revolution) with its pose, a weak prior pulling each scale
to 1 so that an axis the views cannot see keeps the base instance's proportion. The size parameters
are the least-squares fit of the instance's body extents to the scaled ones (a weak prior holding
parameters that barely change them, such as a wall, at the base values), and the pose is refined
with that instance's own pieces. Poses whose scores tie (a toppled cup's mouth and bottom look
alike from the side) are resolved towards ``prefer_yaw_rad``, the orientation the task is set out
in.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from binomap_core.demo.models import ObjectPlacement
from binomap_core.errors import ConfigError, InputError, PerceptionError
from binomap_core.geometry.cloud import footprint
from binomap_core.objects import STATE_ROTATIONS, ObjectCategory
from binomap_core.objects.pieces import aabb
from binomap_core.perception.surface import pieces_surface
from binomap_core.sensing import CameraSpec, back_project
from binomap_core.stages.adapt.placement import least_equivalent_yaw

FAR_M = 1e3
"""Depth of an empty z-buffer pixel [m]."""
MAX_SEEN_POINTS = 3000
"""The seen object points are thinned (evenly) to about this many [-]."""
COARSE_STRIDE = 2
"""The first searches score every second pixel of the view (and a surface sampled half as
densely) [-]."""
RESTARTS = 4
"""Nelder-Mead restarts of one search [-]."""
GUARD_PX = 2
"""Pixels this close to the object's outline are not judged as free space: an outline drawn from
the category's exact shape and one rasterised by a renderer differ by a pixel or so [px]."""


@dataclass(frozen=True)
class FitSettings:
    """Settings of :func:`fit_instance`.

    Fields:
        truncation_m: distances between seen and drawn points are truncated here [m].
        free_tolerance_m: a candidate pixel this far or more in front of the observed free-space
            depth is a miss [m].
        visible_tolerance_m: a surface point within this of its pixel's nearest is visible [m].
        min_height_m: the band above the table left out on both sides [m].
        min_incidence_cos: surfaces seen at a grazing angle, whose cosine between the viewing ray
            and the normal is below this, are not matched on either side (they only occlude):
            there a sub-pixel difference in outline is a centimetre in depth [-].
        spacing_px: surface points are spaced this many pixel footprints at the object's depth
            apart (gaps inside a drawn surface are filled) [px].
        scale_prior: weight of each body-axis scale's squared log in the first step [-].
        size_prior: weight of each size parameter's squared log-ratio to the base instance in the
            extents fit [-].
        tie_tolerance: yaw hypotheses whose scores lie within this fraction of the best tie [-].
        pose_evaluations: score evaluations of each pose search [-].
        size_evaluations: score evaluations of the search over pose and scales [-].
    """

    truncation_m: float = 0.01
    free_tolerance_m: float = 0.01
    visible_tolerance_m: float = 0.003
    min_height_m: float = 0.01
    min_incidence_cos: float = 0.3
    spacing_px: float = 1.0
    scale_prior: float = 0.5
    size_prior: float = 0.01
    tie_tolerance: float = 0.1
    pose_evaluations: int = 150
    size_evaluations: int = 400

    def __post_init__(self) -> None:
        if min(self.truncation_m, self.free_tolerance_m, self.visible_tolerance_m, self.spacing_px) <= 0.0:
            raise ConfigError("the fit's tolerances and spacing must be positive")
        if min(self.scale_prior, self.size_prior, self.tie_tolerance, self.min_height_m) < 0.0 or not (
            0.0 <= self.min_incidence_cos < 1.0
        ):
            raise ConfigError(
                "the fit's priors, tie tolerance and table band must be non-negative, "
                "min_incidence_cos in [0, 1)"
            )
        if min(self.pose_evaluations, self.size_evaluations) < 20:
            raise ConfigError("each search of the fit needs at least 20 evaluations")


@dataclass(frozen=True)
class ObjectView:
    """One view of the object: the camera, its depth image (H,W) [m] (0: no reading), the object's
    pixels and the pixels that cannot be judged (H,W) bool."""

    camera: CameraSpec
    depth_m: np.ndarray
    object_mask: np.ndarray
    unknown: np.ndarray

    @classmethod
    def from_frame(
        cls,
        camera: CameraSpec,
        depth_m: np.ndarray,
        object_mask: np.ndarray,
        occluded: np.ndarray,
        min_height_m: float = FitSettings.min_height_m,
    ) -> ObjectView:
        """The view of a segmented frame: pixels other than the object's that are occluded, have no
        reading or show something higher than ``min_height_m`` above the table (z = 0) cannot be
        judged, nor can the object's own pixels in that band above the table (a segmentation drops
        them with the table); the rest show free space."""
        depth = np.asarray(depth_m, dtype=np.float64)
        seen = back_project(depth, camera)
        above = np.zeros(depth.shape, dtype=bool)
        above[seen.pixels[:, 0], seen.pixels[:, 1]] = seen.points[:, 2] > min_height_m
        mask = np.asarray(object_mask, dtype=bool)
        unknown = (~mask & (np.asarray(occluded, dtype=bool) | (depth <= 0.0) | above)) | (mask & ~above)
        return cls(camera, depth, mask & above, unknown)

    def object_points(self) -> np.ndarray:
        """(N,3) the object's pixels back-projected, task frame [m]."""
        return back_project(self.depth_m, self.camera, self.object_mask).points


@dataclass(frozen=True)
class InstanceEstimate:
    """The fitted instance: its ``size`` parameters [m], its ``placement`` (x, y [m], yaw [rad] of
    the body origin in the task frame), the final ``score`` [-] and the RMS depth difference on the
    object's pixels it covers, ``depth_rms_m`` [m]."""

    category: str
    state: str
    size: dict[str, float]
    placement: ObjectPlacement
    score: float
    depth_rms_m: float


def yaw_free(category: ObjectCategory, state: str) -> bool:
    """Whether the instance's yaw changes what is seen: the category has a yaw, or the state lays
    its up axis down."""
    up = STATE_ROTATIONS[state].apply([0.0, 0.0, 1.0])
    return category.yaw_defined or abs(float(up[2])) < 0.999


class _Body:
    """An instance's body-frame surface points, their normals and which belong to companion bodies."""

    def __init__(self, category: ObjectCategory, size: Mapping[str, float], spacing_m: float) -> None:
        own, own_n = pieces_surface(category.pieces(dict(size)), spacing_m)
        more, more_n = pieces_surface(
            [q for c in category.companion_pieces(dict(size)) for q in c], spacing_m
        )
        self.points = np.vstack([own, more])
        self.normals = np.vstack([own_n, more_n])
        self.companion = np.r_[np.zeros(len(own), dtype=bool), np.ones(len(more), dtype=bool)]


def _pose(points: np.ndarray, state: str, yaw: float, x: float, y: float) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and translation that spawn body ``points`` in ``state`` at (x, y, yaw), resting on
    z = 0 (the spawn convention)."""
    R = np.asarray(Rotation.from_euler("z", yaw).as_matrix() @ STATE_ROTATIONS[state].as_matrix())
    return R, np.array([x, y, -float((points @ R[2]).min())])


def _difference(points: np.ndarray, valid: np.ndarray, axis: int) -> np.ndarray:
    """Per pixel, the difference of its neighbours' points along image ``axis`` (central where both
    are ``valid``, else one-sided with the pixel itself; 0 where neither is)."""
    ahead = np.roll(points, -1, axis=axis)
    behind = np.roll(points, 1, axis=axis)
    ok_ahead = np.roll(valid, -1, axis=axis)
    ok_behind = np.roll(valid, 1, axis=axis)
    edge = [slice(None)] * 2
    for i in (0, -1):  # np.roll wraps around: the image border has no neighbour there
        edge[axis] = slice(i, i + 1) if i == 0 else slice(-1, None)
        (ok_behind if i == 0 else ok_ahead)[tuple(edge)] = False
    a = np.where(ok_ahead[..., None], ahead, points)
    b = np.where(ok_behind[..., None], behind, points)
    return np.where((ok_ahead | ok_behind)[..., None], a - b, 0.0)


def _incidence(view: ObjectView) -> np.ndarray:
    """(H,W) the cosine between each object pixel's viewing ray and the seen surface's normal [-]:
    the normal from the differences of the back-projected neighbours on the object, its depth
    box-filtered over 5x5 object pixels first (0 off the object)."""
    import cv2

    mask = (view.object_mask & (view.depth_m > 0.0)).astype(np.float32)
    depth = view.depth_m.astype(np.float32)
    total = cv2.boxFilter(depth * mask, -1, (5, 5), normalize=False)
    count = cv2.boxFilter(mask, -1, (5, 5), normalize=False)
    smooth = np.where(mask > 0.0, total / np.maximum(count, 1.0), 0.0)
    K = view.camera.intrinsics
    rows, cols = np.mgrid[0 : depth.shape[0], 0 : depth.shape[1]]
    rays = np.stack([(cols - K.cx) / K.fx, (K.cy - 1.0 - rows) / K.fy, -np.ones(depth.shape)], axis=-1)
    points = rays * smooth[..., None]
    valid = mask > 0.0
    normal = np.cross(_difference(points, valid, 1), _difference(points, valid, 0))
    length = np.linalg.norm(normal, axis=-1)
    cos = np.abs(np.sum(normal * rays, axis=-1)) / (length * np.linalg.norm(rays, axis=-1) + 1e-12)
    return np.where(valid & (length > 0.0), cos, 0.0)


class _Scorer:
    """Draws candidate surfaces into the view, every ``stride``-th pixel of it, and scores them."""

    def __init__(self, view: ObjectView, s: FitSettings, stride: int) -> None:
        import cv2

        self.s, self.k = s, stride
        T = np.linalg.inv(view.camera.extrinsics.camera_to_world())
        self.Rc, self.tc = T[:3, :3], T[:3, 3]
        self.K = view.camera.intrinsics
        pick = (slice(None, None, stride), slice(None, None, stride))
        self.depth = view.depth_m[pick]
        self.obj = view.object_mask[pick]
        band = cv2.dilate(view.object_mask.astype(np.uint8), np.ones((2 * GUARD_PX + 1,) * 2, np.uint8))
        self.free = (~band.astype(bool) & ~view.unknown & (view.depth_m > 0.0))[pick]
        self.n_obj = int(self.obj.sum())
        grazing = view.object_mask & (_incidence(view) < s.min_incidence_cos)
        self.obj = self.obj & ~grazing[pick]
        self.judged = (~view.unknown & ~grazing)[pick]
        if self.n_obj < 10:
            raise PerceptionError("the object covers fewer than 10 pixels of the view: nothing to fit")
        seen = self.lift(np.where(self.obj, self.depth, 0.0))
        self.seen = seen[:: max(1, len(seen) // MAX_SEEN_POINTS)]
        self.seen_tree = cKDTree(self.seen)
        self.spacing_m = s.spacing_px * stride * float(np.median(self.depth[self.obj])) / self.K.fy

    def lift(self, depth: np.ndarray) -> np.ndarray:
        """(N,3) the pixels of ``depth`` (this scorer's grid, 0: none) back-projected, task frame [m]."""
        rows, cols = np.nonzero(depth > 0.0)
        z = depth[rows, cols]
        K = self.K
        cam = np.column_stack(
            [(cols * self.k - K.cx) / K.fx * z, (K.cy - 1.0 - rows * self.k) / K.fy * z, -z]
        )
        out: np.ndarray = (cam - self.tc) @ self.Rc
        return out

    def _buffer(self, flat: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Nearest depth per pixel [m] (FAR_M: empty); an empty pixel with at least 5 of its 8
        neighbours drawn (a gap between surface points, not the outline) takes their nearest."""
        import cv2

        h, w = self.depth.shape
        buf = np.full(h * w, FAR_M)
        np.minimum.at(buf, flat, z)
        img = buf.reshape(h, w).astype(np.float32)
        empty = img >= FAR_M
        drawn = cv2.boxFilter((~empty).astype(np.float32), -1, (3, 3), normalize=False)
        gaps = empty & (drawn >= 5.0)
        return np.where(gaps, cv2.erode(img, np.ones((3, 3), np.uint8)), img).astype(np.float64)

    def draw(self, body: _Body, scale: np.ndarray, R: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The candidate's depth [m] on the pixels where it shows the object (FAR_M elsewhere): its
        surface points ``body.points * scale`` rotated by ``R`` and moved by ``t`` into the task
        frame, those facing away from the camera left out."""
        s, K = self.s, self.K
        M, c = self.Rc @ R, self.Rc @ t + self.tc
        cam = (body.points * scale) @ M.T + c
        normals = (body.normals / scale) @ M.T
        dot = -np.einsum("ij,ij->i", normals, cam)
        front = np.flatnonzero(dot > 0.0)
        cam, normals, dot = cam[front], normals[front], dot[front]
        cos = dot / np.sqrt(np.einsum("ij,ij->i", normals, normals) * np.einsum("ij,ij->i", cam, cam))
        z = -cam[:, 2]
        cols = np.rint((K.cx + K.fx * cam[:, 0] / z) / self.k).astype(np.int64)
        rows = np.rint((K.cy - 1.0 - K.fy * cam[:, 1] / z) / self.k).astype(np.int64)
        h, w = self.depth.shape
        inside = np.flatnonzero((z > 1e-3) & (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w))
        kept = front[inside]
        flat, z, cos = (rows * w + cols)[inside], z[inside], cos[inside]
        height = (body.points[kept] * scale) @ R[2] + t[2]
        shown = ~body.companion[kept] & (height >= s.min_height_m) & (cos >= s.min_incidence_cos)
        z_all = self._buffer(flat, z)
        z_obj = self._buffer(flat[shown], z[shown])
        drawn = (z_obj < FAR_M) & (z_obj <= z_all + s.visible_tolerance_m)
        return np.where(drawn, z_obj, FAR_M)

    def score(self, depth: np.ndarray) -> tuple[float, float]:
        """(score, RMS depth difference on the object pixels covered [m]) of a candidate's drawn
        ``depth`` (:meth:`draw`): the truncated squared distances from the seen object points to
        the drawn ones and from the drawn ones on pixels that can be judged (the object's and the
        free space's) to the seen ones, relative to the truncation's, and the misses relative to
        the object's pixel count."""
        s = self.s
        drawn = depth < FAR_M
        misses = float((drawn & self.free & (self.depth > depth + s.free_tolerance_m)).sum()) / self.n_obj
        on_obj = drawn & self.obj
        if not on_obj.any():
            return 2.0 + misses, math.inf
        shown = self.lift(np.where(drawn & self.judged, depth, 0.0))
        to_model = cKDTree(shown).query(self.seen, distance_upper_bound=s.truncation_m)[0]
        to_seen = self.seen_tree.query(shown, distance_upper_bound=s.truncation_m)[0]
        data = float(np.mean(np.minimum(to_model, s.truncation_m) ** 2))
        data += float(np.mean(np.minimum(to_seen, s.truncation_m) ** 2))
        rms = float(np.sqrt(np.mean((depth[on_obj] - self.depth[on_obj]) ** 2)))
        return data / s.truncation_m**2 + misses, rms


class _Views:
    """The scorers of every view of the object, at one stride; a candidate's score is their mean."""

    def __init__(self, views: Sequence[ObjectView], s: FitSettings, stride: int) -> None:
        if not views:
            raise PerceptionError("no view of the object to fit")
        self.scorers = [_Scorer(v, s, stride) for v in views]
        self.first = self.scorers[0]

    def score(self, body: _Body, scale: np.ndarray, R: np.ndarray, t: np.ndarray) -> tuple[float, float]:
        """(mean score, mean RMS depth difference [m]) of a candidate over the views."""
        results = [sc.score(sc.draw(body, scale, R, t)) for sc in self.scorers]
        return float(np.mean([r[0] for r in results])), float(np.mean([r[1] for r in results]))


def _search(
    fn: Callable[[np.ndarray], float], start: np.ndarray, steps: np.ndarray, evaluations: int
) -> tuple[np.ndarray, float]:
    """Nelder-Mead from ``start`` with initial steps ``steps``, restarted from its result with fresh
    steps (the pixel-quantised score lets a simplex collapse early) while that improves it, at most
    ``evaluations`` evaluations in all."""
    x, best, left = np.asarray(start, dtype=np.float64), math.inf, evaluations
    for _ in range(RESTARTS):
        if left <= len(x) + 1:
            break
        simplex = np.vstack([x, x + np.diag(steps)])
        res = minimize(
            fn,
            x,
            method="Nelder-Mead",
            options={"initial_simplex": simplex, "maxfev": left, "xatol": 1e-4, "fatol": 1e-6},
        )
        left -= int(res.nfev)
        improved = float(res.fun) < best - 1e-6
        if float(res.fun) < best:
            x, best = np.asarray(res.x), float(res.fun)
        if not improved:
            break
    return x, best


def _size_from_extents(category: ObjectCategory, target: np.ndarray, s: FitSettings) -> dict[str, float]:
    """The size parameters whose body-frame extents best match ``target`` (3,) [m] (least squares in
    log ratios), each held towards the base instance by ``size_prior``."""
    base = category.base
    names = list(category.parameters)

    def size_of(v: np.ndarray) -> dict[str, float]:
        return {k: base[k] * math.exp(float(c)) for k, c in zip(names, v, strict=True)}

    def cost(v: np.ndarray) -> float:
        try:
            size = category.validate_size(size_of(v))
        except ConfigError:
            return 1e6
        lo, hi = aabb(category.pieces(size))
        return float(np.sum(np.log((hi - lo) / target) ** 2) + s.size_prior * np.sum(v**2))

    best, _ = _search(cost, np.zeros(len(names)), np.full(len(names), 0.05), 30 * len(names))
    return category.validate_size(size_of(best))


def _centre(scorer: _Scorer, body: _Body, state: str, yaw: float) -> tuple[float, float]:
    """(x, y) [m] at which ``body`` at ``yaw`` shows its points centred on the seen ones."""
    xy = np.zeros(2)
    for _ in range(2):
        depth = scorer.draw(body, np.ones(3), *_pose(body.points, state, yaw, float(xy[0]), float(xy[1])))
        shown = scorer.lift(np.where(depth < FAR_M, depth, 0.0))
        if len(shown) == 0:
            break
        xy = xy + scorer.seen[:, :2].mean(axis=0) - shown[:, :2].mean(axis=0)
    return float(xy[0]), float(xy[1])


@dataclass(frozen=True)
class _Candidates:
    """The search space of one fit: (x, y[, yaw], log scales...) -> pose and body-axis scales."""

    state: str
    free_yaw: bool
    round_body: bool

    def unpack(self, v: np.ndarray) -> tuple[float, float, float, np.ndarray]:
        """(x [m], y [m], yaw [rad], (3,) scales [-])."""
        yaw = float(v[2]) if self.free_yaw else 0.0
        logs = v[3:] if self.free_yaw else v[2:]
        if len(logs) == 0:
            return float(v[0]), float(v[1]), yaw, np.ones(3)
        scale = np.exp(np.r_[logs[0], logs[0], logs[1]] if self.round_body else logs)
        return float(v[0]), float(v[1]), yaw, scale

    def pose(self, x: float, y: float, yaw: float) -> np.ndarray:
        """The pose part of a candidate vector."""
        return np.r_[x, y, [yaw] if self.free_yaw else []]

    def pose_steps(self) -> np.ndarray:
        """Initial search steps of the pose [m, rad]."""
        return np.r_[0.01, 0.01, [0.15] if self.free_yaw else []]

    def n_scales(self) -> int:
        """Free body-axis scales: one across a body of revolution and its height, else three."""
        return 2 if self.round_body else 3


def fit_instance(
    category: ObjectCategory,
    state: str,
    views: Sequence[ObjectView],
    settings: FitSettings | None = None,
    prefer_yaw_rad: float = 0.0,
) -> InstanceEstimate:
    """The instance of ``category`` in ``state`` that best explains ``views`` of it standing still
    (module docstring); the first view places the starting poses.

    Raises:
        InputError: ``state`` is not an object state.
        PerceptionError: no view, or a view holds too little of the object.
    """
    s = settings or FitSettings()
    if state not in STATE_ROTATIONS:
        raise InputError(f"unknown state '{state}'", field="state")
    coarse, fine = _Views(views, s, COARSE_STRIDE), _Views(views, s, 1)
    space = _Candidates(state, yaw_free(category, state), not category.yaw_defined)
    coarse_base = _Body(category, category.base, coarse.first.spacing_m)

    def scaled(scorer: _Views, body: _Body) -> Callable[[np.ndarray], float]:
        def fn(v: np.ndarray) -> float:
            x, y, yaw, scale = space.unpack(v)
            score = scorer.score(body, scale, *_pose(body.points * scale, state, yaw, x, y))[0]
            return score + s.scale_prior * float(np.sum(np.log(scale) ** 2))

        return fn

    yaws = [0.0]
    if space.free_yaw:  # the long side of the seen footprint against the instance's, four ways
        lying = coarse_base.points @ STATE_ROTATIONS[state].as_matrix().T
        turn = footprint(coarse.first.seen).yaw - footprint(lying).yaw
        yaws = [turn + k * 0.5 * math.pi for k in range(4)]
    posed = []
    for yaw in yaws:
        x, y = _centre(coarse.first, coarse_base, state, yaw)
        start = space.pose(x, y, yaw)
        posed.append(_search(scaled(coarse, coarse_base), start, space.pose_steps(), s.pose_evaluations))
    best = min(score for _, score in posed)
    tied = [v for v, score in posed if score <= best * (1.0 + s.tie_tolerance)]
    pose = min(tied, key=lambda v: abs(least_equivalent_yaw(space.unpack(v)[2] - prefer_yaw_rad, 1)))
    steps = np.r_[space.pose_steps() * 0.5, np.full(space.n_scales(), 0.05)]
    start = np.r_[pose, np.zeros(space.n_scales())]
    v, _ = _search(scaled(coarse, coarse_base), start, steps, s.size_evaluations)
    fine_base = _Body(category, category.base, fine.first.spacing_m)
    v, _ = _search(scaled(fine, fine_base), v, steps * 0.3, s.size_evaluations // 2)
    x, y, yaw, scale = space.unpack(v)
    lo, hi = aabb(category.pieces(category.base))
    size = _size_from_extents(category, (hi - lo) * scale, s)
    fitted = _Body(category, size, fine.first.spacing_m)

    def placed(u: np.ndarray) -> tuple[float, float]:
        px, py, pyaw, _ = space.unpack(u)
        return fine.score(fitted, np.ones(3), *_pose(fitted.points, state, pyaw, px, py))

    u, score = _search(
        lambda u: placed(u)[0], space.pose(x, y, yaw), space.pose_steps() * 0.3, s.pose_evaluations
    )
    px, py, pyaw, _ = space.unpack(u)
    pyaw = prefer_yaw_rad + least_equivalent_yaw(pyaw - prefer_yaw_rad, 1)
    rms = placed(space.pose(px, py, pyaw))[1]
    return InstanceEstimate(category.name, state, size, ObjectPlacement(x=px, y=py, yaw=pyaw), score, rms)
