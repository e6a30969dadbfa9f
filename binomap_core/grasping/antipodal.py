"""The default grasp generator: antipodal grasps sampled on the object's cloud, no learned model.

For each sampled surface point the generator tries closing axes along and around the point's
normal, with the approach axis perpendicular to the closing axis and as close to straight down as
it can be. It places the TCP so that the pads' centre is at the sample's height, raised where the
palm would otherwise come within half the width margin of the object's or the obstacles' points
under the palm's footprint, or the hand within ``table_clearance_m`` of the table. The cloud points between the jaws
(the closing region: ``finger_width_m`` along x, ``finger_depth_m`` along z) give the span: the
run of points along the closing axis that holds the sample's nearest point, bounded by gaps an
opened finger fits in. A candidate is kept when the span plus the width margin fits the opening,
each pad meets enough points, both contact normals lie within the friction cone, no object or
obstacle point is inside an opened finger or the palm, and the hand stays above the table.

Normals are estimated in a small radius so that a thin wall's two faces keep their own, and are not
oriented: a pad closes on the outermost points of the span along its direction, so the face it meets
faces it whatever the normal's sign, and only the normal's line is checked against the closing axis.
This is what thin shells need (a bowl's rim, a cup's or a basket's wall, pinched from above with one
finger inside and one outside), where orienting normals away from the centroid would turn the inner
faces' normals the wrong way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import open3d as o3d

from binomap_core.grasping.generator import GraspGenerator
from binomap_core.grasping.model import Approach, GraspCandidate, GraspRequest

CONTACT_BAND_M = 0.002
"""Points within this of a pad's contact face along the closing axis touch the pad [m]."""
COLLISION_VOXEL_M = 0.003
"""Voxel size of the clouds the hand's boxes are checked against [m]: finer than a finger."""
CONTACT_SATURATION = 5
"""A pad touching this many times ``min_contact_points`` scores 1 on the contact term [-]."""
CHUNK_POINTS = 400_000
"""Frames times collision points evaluated at once (memory of one chunk: 24 bytes each) [-]."""
WEIGHTS = {"friction": 0.35, "verticality": 0.25, "contact": 0.2, "centre": 0.2}
"""Weights of the score's terms, summing to 1 [-]: the friction-cone margin, the approach's
closeness to straight down, the points the weaker pad meets, and the contacts' midpoint's closeness
to the cloud's centroid in xy."""


@dataclass(frozen=True, eq=False)
class _Prepared:
    """The request's clouds made ready: unoriented normals, the collision cloud (the object's voxel
    centroids, then the obstacles'), and each object voxel's points (``members[starts[k]:starts[k+1]]``
    are voxel k's indices into ``points``)."""

    points: np.ndarray
    normals: np.ndarray
    members: np.ndarray
    starts: np.ndarray
    collision: np.ndarray
    on_object: np.ndarray
    centroid: np.ndarray
    radius_xy: float


def _normals(points: np.ndarray, radius_m: float) -> np.ndarray:
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.array(points, dtype=np.float64)))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius_m, max_nn=16))
    return np.asarray(pcd.normals)


def _voxels(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Voxels of :data:`COLLISION_VOXEL_M`: their centroids (K,3) [m], the point indices sorted by
    voxel and the (K+1,) start of each voxel's run in them."""
    cells = np.floor(points / COLLISION_VOXEL_M).astype(np.int64)
    cells -= cells.min(axis=0)
    span = cells.max(axis=0) + 1
    keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    sums = np.stack([np.bincount(inverse, points[:, k], len(counts)) for k in range(3)], axis=1)
    starts = np.concatenate([[0], np.cumsum(counts)])
    return sums / counts[:, None], np.argsort(inverse, kind="stable"), starts


def _prepare(request: GraspRequest) -> _Prepared:
    points = np.asarray(request.cloud)
    centroid = points.mean(axis=0)
    own, members, starts = _voxels(points)
    others = _voxels(np.asarray(request.obstacles))[0] if len(request.obstacles) else np.empty((0, 3))
    return _Prepared(
        points=points,
        normals=_normals(points, request.settings.normal_radius_m),
        members=members,
        starts=starts,
        collision=np.concatenate([own, others]),
        on_object=np.arange(len(own) + len(others)) < len(own),
        centroid=centroid,
        radius_xy=max(float(np.linalg.norm(points[:, :2] - centroid[:2], axis=1).max()), 1e-6),
    )


def grasp_frames(
    points: np.ndarray,
    normals: np.ndarray,
    axes: int,
    friction: float,
    max_tilt_deg: float,
    approach: Approach = "down",
) -> tuple[np.ndarray, np.ndarray]:
    """The grasp frames tried at sampled points: (F,3) origins [m] and (F,3,3) rotations whose
    columns are the TCP's x, y (closing) and z (approach) axes [-].

    Per point the closing axes are its normal and ``axes - 1`` directions tilted from it by half the
    friction cone's angle, the first tilted towards the horizontal, the others spread around the
    normal. With ``approach="down"`` the approach axis is straight down (-z) projected perpendicular
    to the closing axis, and frames whose approach is more than ``max_tilt_deg`` from straight down
    are left out. With ``"side"`` the approach is horizontal, perpendicular to the closing axis,
    both ways (a hand that holds a container from the side pours it by turning its wrist about the
    approach axis)."""
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    n = normals / np.maximum(length, 1e-12)
    up = np.array([0.0, 0.0, 1.0])
    towards = up[None, :] - n[:, 2:3] * n
    flat = np.linalg.norm(towards, axis=1) < 1e-6
    if np.any(flat):
        towards[flat] = np.cross(n[flat], [1.0, 0.0, 0.0])
    u1 = -np.sign(n[:, 2:3] + 1e-12) * towards / np.linalg.norm(towards, axis=1, keepdims=True)
    v1 = np.cross(n, u1)
    alpha = 0.5 * math.atan(friction)
    phis = 2.0 * np.pi * np.arange(max(axes - 1, 0)) / max(axes - 1, 1)
    y = [n] + [
        math.cos(alpha) * n + math.sin(alpha) * (math.cos(phi) * u1 + math.sin(phi) * v1) for phi in phis
    ]
    ys = np.stack(y, axis=1).reshape(-1, 3)
    origins = np.repeat(points, len(y), axis=0)
    if approach == "side":
        return _side_frames(origins, ys, np.repeat(length[:, 0] > 0.5, len(y)))
    keep = np.abs(ys[:, 2]) <= math.sin(math.radians(max_tilt_deg)) + 1e-12
    keep &= np.abs(ys[:, 2]) < 1.0 - 1e-9
    keep &= np.repeat(length[:, 0] > 0.5, len(y))  # a point without neighbours has no normal
    ys, origins = ys[keep], origins[keep]
    zs = -up[None, :] + ys[:, 2:3] * ys
    zs /= np.linalg.norm(zs, axis=1, keepdims=True)
    xs = np.cross(ys, zs)
    return origins, np.stack([xs, ys, zs], axis=2)


def _side_frames(origins: np.ndarray, ys: np.ndarray, known: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Frames with a horizontal approach perpendicular to each closing axis ``ys`` (F,3), both ways,
    for the points whose normal is ``known``; closing axes within 1 deg of vertical have none."""
    horizontal = np.cross([0.0, 0.0, 1.0], ys)
    size = np.linalg.norm(horizontal, axis=1)
    keep = known & (size > math.sin(math.radians(1.0)))
    zs = horizontal[keep] / size[keep, None]
    ys, origins = np.concatenate([ys[keep], ys[keep]]), np.concatenate([origins[keep], origins[keep]])
    zs = np.concatenate([zs, -zs])
    xs = np.cross(ys, zs)
    return origins, np.stack([xs, ys, zs], axis=2)


class AntipodalGenerator(GraspGenerator):
    """Antipodal grasps on the segmented cloud, checked for the friction cone, the opening width and
    collisions with the table and the other objects (see the module's description)."""

    name = "antipodal"

    def generate(self, request: GraspRequest) -> list[GraspCandidate]:
        """Ranked candidates, best first; the same request gives the same list."""
        prep = _prepare(request)
        s = request.settings
        rng = np.random.default_rng(s.seed)
        count = min(s.samples, len(prep.points))
        picked = np.sort(rng.choice(len(prep.points), size=count, replace=False))
        origins, frames = grasp_frames(
            prep.points[picked],
            prep.normals[picked],
            s.axes_per_sample,
            s.friction,
            s.max_tilt_deg,
            s.approach,
        )
        chunk = max(1, CHUNK_POINTS // max(len(prep.collision), 1))
        kept: list[GraspCandidate] = []
        for start in range(0, len(origins), chunk):
            kept += _evaluate(prep, request, origins[start : start + chunk], frames[start : start + chunk])
        return sorted(kept, key=lambda c: -c.score)


def _segment(ys: np.ndarray, gap: float) -> tuple[float, float]:
    """The run of sorted values ``ys`` [m] that holds the value nearest 0, bounded by gaps wider
    than ``gap`` [m]: its lowest and highest value [m]."""
    k0 = int(np.argmin(np.abs(ys)))
    gaps = np.flatnonzero(np.diff(ys) > gap)
    before, after = gaps[gaps < k0], gaps[gaps >= k0]
    return float(ys[before[-1] + 1 if len(before) else 0]), float(ys[after[0] if len(after) else len(ys) - 1])


@dataclass(frozen=True)
class _Pad:
    """What one pad meets, in the frame's coordinates (origin at the sample): the contact face's y
    [m], the contact point [m], the points touching [-] and their mean normal's angle to the closing
    axis [rad]."""

    y: float
    contact: np.ndarray
    count: int
    angle: float


def _members(prep: _Prepared, voxels: np.ndarray) -> np.ndarray:
    """The indices into ``prep.points`` of the points of object ``voxels``."""
    lengths = prep.starts[voxels + 1] - prep.starts[voxels]
    first = np.repeat(prep.starts[voxels] - np.cumsum(lengths) + lengths, lengths)
    return prep.members[first + np.arange(int(lengths.sum()))]


def _pad(
    prep: _Prepared, idx: np.ndarray, origin: np.ndarray, rot: np.ndarray, box: np.ndarray, sign: float
) -> _Pad | None:
    """The pad closing along ``sign`` * y on the full-resolution cloud points ``idx`` that lie in
    ``box`` ((2,3) corners in the frame's coordinates) [m]; ``None`` if none does."""
    q = (prep.points[idx] - origin) @ rot
    inside = np.all((q >= box[0]) & (q <= box[1]), axis=1)
    if not np.any(inside):
        return None
    q, idx = q[inside], idx[inside]
    face = float(sign * (sign * q[:, 1]).max())
    touch = sign * (q[:, 1] - face) >= -CONTACT_BAND_M
    normals = prep.normals[idx[touch]]
    axis = rot[:, 1]
    mean = (normals * np.where(normals @ axis < 0.0, -1.0, 1.0)[:, None]).mean(axis=0)
    norm = float(np.linalg.norm(mean))
    angle = math.pi / 2 if norm < 1e-9 else math.acos(min(1.0, abs(float(mean @ axis)) / norm))
    contact = np.array([q[touch, 0].mean(), face, q[touch, 2].mean()])
    return _Pad(face, contact, int(touch.sum()), angle)


def _local(points: np.ndarray, origins: np.ndarray, rots: np.ndarray) -> np.ndarray:
    """(3,C,M) coordinates of ``points`` (M,3) in each of C frames, axis first [m]."""
    offset = np.einsum("cj,cjk->ck", origins, rots)
    return (np.matmul(rots.transpose(0, 2, 1), points.T) - offset[:, :, None]).transpose(1, 0, 2)


def _lowest(boxes: np.ndarray, down: np.ndarray) -> np.ndarray:
    """The lowest reach [m] of (B,2,3) boxes in the TCP frame along task z, for TCP frames whose
    task-z direction is the rows of ``down`` (C,3) (row 2 of each rotation): (C,) the minimum over
    the boxes' corners of ``down @ corner``."""
    lo, hi = boxes[:, 0], boxes[:, 1]
    per_box = np.minimum(down[:, None, :] * lo[None], down[:, None, :] * hi[None]).sum(axis=2)
    return per_box.min(axis=1)


def _clear(ys: np.ndarray, own: np.ndarray, mid: float, opening: float, thickness: float, pad: float) -> bool:
    """Whether jaws ``opening`` [m] apart around ``mid`` [m] along the closing axis hold no point:
    ``ys`` [m] are the closing-axis coordinates of the voxels level with the fingers, ``own``
    marks the object's, ``pad`` [m] widens each finger. Object points may lie between the jaws,
    an obstacle's may not."""
    rel = np.abs(ys - mid)
    in_finger = (rel >= 0.5 * opening - pad) & (rel <= 0.5 * opening + thickness + pad)
    return not (np.any(in_finger) or np.any((rel < 0.5 * opening) & ~own))


def _evaluate(
    prep: _Prepared, request: GraspRequest, origins: np.ndarray, rots: np.ndarray
) -> list[GraspCandidate]:
    """The grasps of a chunk of frames (origins at the sampled points) that pass every check.

    The span is found on the collision cloud (its voxels) and refined at each pad on the
    full-resolution cloud, within two voxels of the coarse face."""
    g, s = request.gripper, request.settings
    d, hx, v = g.finger_depth_m, 0.5 * g.finger_width_m, COLLISION_VOXEL_M
    palm = g.palm_box()
    local = _local(prep.collision, origins, rots)
    # A voxel's points lie within one voxel of its centroid along each axis: every region below is
    # widened by that much. Clear of every point under the palm wherever the span's middle puts it
    # (within half the widest opening of the sample), the palm needs no check of its own.
    lx, ly, lz = local
    under = (np.abs(lx) <= palm[1, 0] + v) & (np.abs(ly) <= palm[1, 1] + 0.5 * g.max_opening_m + v)
    top = np.minimum(np.where(under, lz, np.inf).min(axis=1, initial=np.inf), 0.0) - v
    depth = np.minimum(0.5 * d, top + d - 0.5 * s.width_margin_m)
    lowest = _lowest(np.stack([*g.finger_boxes(g.max_opening_m), palm]), rots[:, 2, :])
    down = -rots[:, 2, 2]
    tilted = down > 1e-9
    depth[tilted] = np.minimum(
        depth[tilted], (origins[tilted, 2] + lowest[tilted] - s.table_clearance_m) / down[tilted]
    )
    qz = lz - depth[:, None]
    # The closing region and the fingers beside it, as far as the widest opening can shift them.
    slab = (
        (np.abs(lx) <= hx + v)
        & (qz >= -d - v)
        & (qz <= v)
        & (np.abs(ly) <= 1.5 * g.max_opening_m + g.finger_thickness_m + v)
    )
    loose = slab & prep.on_object[None, :]
    gap = g.finger_thickness_m + 0.5 * s.width_margin_m
    cone = math.atan(s.friction)
    out = []
    for i in np.flatnonzero(loose.any(axis=1)):
        ys, own = ly[i, slab[i]], prep.on_object[slab[i]]
        near = own & (np.abs(ys) <= g.max_opening_m)
        if not np.any(near):
            continue
        lo, hi = _segment(np.sort(ys[near]), gap)
        opening = min(hi - lo + 2.0 * v + s.width_margin_m, g.max_opening_m)
        if hi - lo + s.width_margin_m > g.max_opening_m + 2.0 * v:
            continue
        if not _clear(ys, own, 0.5 * (lo + hi), opening, g.finger_thickness_m, v):
            continue
        z_lo, z_hi = depth[i] - d, depth[i]
        pads = []
        for face, sign in ((hi, 1.0), (lo, -1.0)):
            box = np.array([[-hx, face - 2.0 * v, z_lo], [hx, face + 2.0 * v, z_hi]])
            voxels = np.flatnonzero(loose[i] & (np.abs(ly[i] - face) <= 3.0 * v))
            pads.append(_pad(prep, _members(prep, voxels), origins[i], rots[i], box, sign))
        if any(p is None or p.count < s.min_contact_points or p.angle > cone for p in pads):
            continue
        plus, minus = (p for p in pads if p is not None)
        opening = plus.y - minus.y + s.width_margin_m
        mid = 0.5 * (plus.y + minus.y)
        if (
            opening > g.max_opening_m
            or abs(mid) > 0.5 * g.max_opening_m  # beyond the palm's clearance computed above
            or not _clear(ys, own, mid, opening, g.finger_thickness_m, v)
        ):
            continue
        tcp_z = origins[i, 2] + rots[i, 2] @ np.array([0.0, mid, depth[i]])
        reach = _lowest(np.stack([*g.finger_boxes(opening), palm]), rots[i, 2][None])[0]
        if tcp_z + reach < s.table_clearance_m - 1e-9:
            continue
        out.append(_candidate(prep, request, origins[i], rots[i], depth[i], plus, minus))
    return out


def _candidate(
    prep: _Prepared,
    request: GraspRequest,
    origin: np.ndarray,
    rot: np.ndarray,
    depth: float,
    plus: _Pad,
    minus: _Pad,
) -> GraspCandidate:
    """The scored candidate of a frame that passed every check: the TCP centred between the two
    pads' faces, ``depth`` [m] along the approach axis from the sample."""
    s = request.settings
    tcp = origin + rot @ np.array([0.0, 0.5 * (plus.y + minus.y), depth])
    contacts = origin + np.stack([plus.contact, minus.contact]) @ rot.T
    tilt = math.degrees(math.acos(min(1.0, -float(rot[2, 2]))))
    if s.approach == "side":
        tilt = abs(90.0 - tilt) * s.max_tilt_deg / 90.0  # a side grasp's ideal is horizontal
    offset = float(np.linalg.norm(contacts.mean(axis=0)[:2] - prep.centroid[:2]))
    raw = {
        "friction": 1.0 - max(plus.angle, minus.angle) / math.atan(s.friction),
        "verticality": 1.0 - tilt / s.max_tilt_deg,
        "contact": min(plus.count, minus.count) / (CONTACT_SATURATION * s.min_contact_points),
        "centre": 1.0 - offset / prep.radius_xy,
    }
    terms = {k: float(np.clip(v, 0.0, 1.0)) for k, v in raw.items()}
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rot, tcp
    return GraspCandidate(
        pose, plus.y - minus.y, contacts, sum(WEIGHTS[k] * v for k, v in terms.items()), terms
    )
