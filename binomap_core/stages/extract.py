"""Stage 1, bimanual hand trajectory extraction (paper Sec. III-B, Algorithm 1).

Per frame and hand: the contact point (thumb-tip/index-tip midpoint) in pixels is lifted to 3D
from the scene depth with a neighbourhood median and outlier rejection (depth bounds, workspace
box) - the "map points" component; without it the tracker's own 3D is used. The orientation is
Algorithm 1 with v_z negated for the left hand. Hands are assigned by temporal continuity in the
image, never by the tracker's label, and the handedness used by Algorithm 1 is the assigned one;
frames whose orientation jumps are rejected. The clip is trimmed to the annotated ``[t_s, t_e]``,
or to the window from the first frame in which a hand is within ``contact_distance_m`` of the
object cloud o_base to the last such frame or, for two hands, the last frame in which they still
hold the object between them at their initial distance. o_base comes from a perception backend
(the caller's ``object_cloud``): stage 1 reads only the frames, the camera and the hands.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from binomap_core.demo.loader import DEMO_FILE, Demo
from binomap_core.demo.models import HandObservation
from binomap_core.errors import ConfigError, InputError, PerceptionError
from binomap_core.models import ARMS, Arm, PoseTrajectory
from binomap_core.stages.filters import orientation_inliers
from binomap_core.stages.hand_pose import contact_point, hand_rotation
from binomap_core.stages.trajectories import CoarseTrajectory

ObjectCloudFn = Callable[[Demo], np.ndarray]
"""Gives o_base (N,3) [m, world frame] of a demo, e.g. segmented by a perception backend."""


@dataclass(frozen=True)
class ExtractSettings:
    """Settings of stage 1.

    Fields:
        map_points: lift contact pixels with the scene depth (off: the tracker's 3D).
        min_confidence: detections below this confidence are ignored [-].
        depth_half_window_px: half-width of the depth neighbourhood [px].
        min_depth_fraction: fraction of the neighbourhood that must hold a depth in bounds [-].
        depth_min_m, depth_max_m: accepted depths [m].
        workspace_min, workspace_max: the accepted box of contact points in the world frame [m].
        gate_px: largest image motion of a hand between consecutive frames [px/frame].
        max_orientation_deviation_deg: orientation jump threshold against the local medoid [deg].
        orientation_half_window: half-width of the medoid window [frames].
        contact_distance_m: a hand closer than this to o_base is in contact (window detection) [m].
        grip_tolerance_m: for two hands, contact lasts while their distance stays within this of
            its value at t_s, even once the object has left o_base (window detection) [m].
    """

    map_points: bool = True
    min_confidence: float = 0.3
    depth_half_window_px: int = 3
    min_depth_fraction: float = 0.25
    depth_min_m: float = 0.1
    depth_max_m: float = 3.0
    workspace_min: tuple[float, float, float] = (-1.0, -1.0, -0.05)
    workspace_max: tuple[float, float, float] = (1.0, 1.0, 1.0)
    gate_px: float = 60.0
    max_orientation_deviation_deg: float = 35.0
    orientation_half_window: int = 4
    contact_distance_m: float = 0.03
    grip_tolerance_m: float = 0.01

    def __post_init__(self) -> None:
        if not 0.0 < self.depth_min_m < self.depth_max_m:
            raise ConfigError("need 0 < depth_min_m < depth_max_m")
        if any(lo >= hi for lo, hi in zip(self.workspace_min, self.workspace_max, strict=True)):
            raise ConfigError("workspace_min must be below workspace_max on every axis")
        if self.depth_half_window_px < 0 or not 0.0 < self.min_depth_fraction <= 1.0:
            raise ConfigError("depth_half_window_px >= 0 and 0 < min_depth_fraction <= 1 are required")
        if self.gate_px <= 0.0 or self.contact_distance_m <= 0.0:
            raise ConfigError("gate_px and contact_distance_m must be positive")


def back_project(demo: Demo, uv: np.ndarray, depth_m: np.ndarray) -> np.ndarray:
    """Pixels uv (N,2) [px] at depths (N,) [m] -> world points (N,3) [m]."""
    intr = demo.meta.camera.intrinsics
    cam = np.stack(
        [(uv[:, 0] - intr.cx) / intr.fx * depth_m, (uv[:, 1] - intr.cy) / intr.fy * depth_m, depth_m], axis=1
    )
    T = demo.meta.camera.camera_to_world
    world: np.ndarray = cam @ T[:3, :3].T + T[:3, 3]
    return world


@dataclass(frozen=True)
class _Sample:
    """One hand in one frame after assignment."""

    frame: int
    position: np.ndarray | None
    rotation: np.ndarray
    relabelled: bool


def _depth_at(units: np.ndarray, uv: np.ndarray, unit_m: float, s: ExtractSettings) -> float | None:
    h, w = units.shape
    u, v = round(uv[0]), round(uv[1])
    if not (0 <= u < w and 0 <= v < h):
        return None
    r = s.depth_half_window_px
    patch = units[max(0, v - r) : v + r + 1, max(0, u - r) : u + r + 1].astype(np.float64) * unit_m
    good = patch[(patch >= s.depth_min_m) & (patch <= s.depth_max_m)]
    if good.size < s.min_depth_fraction * (2 * r + 1) ** 2:
        return None
    return float(np.median(good))


class _Assigner:
    """Assigns detections to the left / right tracks by image continuity."""

    def __init__(self, gate_px: float) -> None:
        self.gate_px = gate_px
        self.last: dict[Arm, tuple[np.ndarray, int]] = {}

    def seed(self, frame: int, left_uv: np.ndarray, right_uv: np.ndarray) -> None:
        self.last = {"left": (left_uv, frame), "right": (right_uv, frame)}

    def accepts(self, arm: Arm, uv: np.ndarray, frame: int) -> bool:
        if arm not in self.last:
            return True
        prev, at = self.last[arm]
        return float(np.linalg.norm(uv - prev)) <= self.gate_px * max(1, abs(frame - at))

    def assign(
        self, frame: int, dets: list[tuple[np.ndarray, HandObservation]]
    ) -> dict[Arm, HandObservation]:
        def dist(arm: Arm, uv: np.ndarray) -> float:
            return float(np.linalg.norm(uv - self.last[arm][0])) if arm in self.last else 0.0

        if len(dets) >= 2:
            (a, ha), (b, hb) = dets[:2]
            keep = dist("left", a) + dist("right", b) <= dist("left", b) + dist("right", a)
            pairs: list[tuple[Arm, np.ndarray, HandObservation]] = (
                [("left", a, ha), ("right", b, hb)] if keep else [("left", b, hb), ("right", a, ha)]
            )
        elif dets:
            uv, hand = dets[0]
            arm: Arm = "left" if dist("left", uv) <= dist("right", uv) else "right"
            pairs = [(arm, uv, hand)]
        else:
            pairs = []
        out: dict[Arm, HandObservation] = {}
        for arm, uv, hand in pairs:
            if self.accepts(arm, uv, frame):
                out[arm] = hand
                self.last[arm] = (uv, frame)
        return out


def _detections(demo: Demo, frame: int, s: ExtractSettings) -> list[tuple[np.ndarray, HandObservation]]:
    hands = sorted(demo.hands.frames[frame], key=lambda h: -h.confidence)
    return [(contact_point(h.joints_2d), h) for h in hands if h.confidence >= s.min_confidence]


def _seed_frame(demo: Demo, s: ExtractSettings) -> tuple[int, np.ndarray, np.ndarray] | None:
    """The first frame with two detections, and their pixels ordered (left, right) by world y."""
    for i in range(demo.meta.n_frames):
        dets = _detections(demo, i, s)
        if len(dets) >= 2:
            uv = np.stack([dets[0][0], dets[1][0]])
            units = demo.depth_units(i)
            depths = [_depth_at(units, p, demo.meta.depth_unit_m, s) for p in uv]
            same = float(np.median([d for d in depths if d is not None] or [1.0]))
            world = back_project(demo, uv, np.array([same, same]))
            return (i, uv[0], uv[1]) if world[0, 1] >= world[1, 1] else (i, uv[1], uv[0])
    return None


def _assign_all(demo: Demo, s: ExtractSettings) -> list[dict[Arm, HandObservation]]:
    n = demo.meta.n_frames
    result: list[dict[Arm, HandObservation]] = [{} for _ in range(n)]
    seed = _seed_frame(demo, s)
    if seed is None:  # never two hands: every detection is the one active hand
        only: Arm = demo.meta.active_hands[0]
        assigner = _Assigner(s.gate_px)
        for i in range(n):
            dets = _detections(demo, i, s)[:1]
            if dets and assigner.accepts(only, dets[0][0], i):
                result[i] = {only: dets[0][1]}
                assigner.last[only] = (dets[0][0], i)
        return result
    start, left_uv, right_uv = seed
    for order in (range(start, n), range(start - 1, -1, -1)):
        assigner = _Assigner(s.gate_px)
        assigner.seed(start, left_uv, right_uv)
        for i in order:
            result[i] = assigner.assign(i, _detections(demo, i, s))
    return result


def _frame_samples(
    demo: Demo, frame: int, hands: dict[Arm, HandObservation], s: ExtractSettings
) -> dict[Arm, _Sample]:
    T = demo.meta.camera.camera_to_world
    units = demo.depth_units(frame) if (s.map_points and hands) else None
    out: dict[Arm, _Sample] = {}
    for arm, hand in hands.items():
        rot = T[:3, :3] @ hand_rotation(hand.joints_3d, arm == "left")
        if units is not None:
            uv = contact_point(hand.joints_2d)
            depth = _depth_at(units, uv, demo.meta.depth_unit_m, s)
            pos = None if depth is None else back_project(demo, uv[None], np.array([depth]))[0]
        else:
            pos = T[:3, :3] @ contact_point(hand.joints_3d) + T[:3, 3]
        out[arm] = _Sample(frame, pos, rot, hand.handedness != arm)
    return out


def _in_workspace(p: np.ndarray, s: ExtractSettings) -> bool:
    return bool(np.all(p >= np.array(s.workspace_min)) and np.all(p <= np.array(s.workspace_max)))


def _window(
    demo: Demo, samples: dict[Arm, list[_Sample]], cloud: np.ndarray | None, s: ExtractSettings
) -> tuple[int, int]:
    meta = demo.meta
    if meta.t_s is not None and meta.t_e is not None:
        return meta.t_s, meta.t_e
    if cloud is None:
        raise InputError(
            "t_s/t_e are not given and there is no object cloud to detect the contact window from",
            path=demo.folder / DEMO_FILE,
            field="t_s",
        )
    tree = cKDTree(cloud)
    contact = np.zeros(meta.n_frames, dtype=bool)
    for arm in meta.active_hands:
        pts = [x for x in samples[arm] if x.position is not None]
        if pts:
            d, _ = tree.query(np.array([x.position for x in pts]))
            contact[[x.frame for x, di in zip(pts, d, strict=True) if di <= s.contact_distance_m]] = True
    hits = np.flatnonzero(contact)
    first = meta.t_s if meta.t_s is not None else (int(hits[0]) if hits.size else None)
    last = meta.t_e if meta.t_e is not None else (int(hits[-1]) if hits.size else None)
    if meta.t_e is None and first is not None and meta.bimanual:
        last = max(last or first, _grip_end(samples, first, s.grip_tolerance_m))
    if first is None or last is None or first >= last:
        raise PerceptionError(
            f"{demo.folder}: no contact window: no hand comes within {s.contact_distance_m * 1000:.0f} mm "
            "of the object cloud over two frames; give t_s/t_e in demo.json"
        )
    return first, last


def _grip_end(samples: dict[Arm, list[_Sample]], first: int, tolerance_m: float) -> int:
    """The last frame from ``first`` on while the inter-hand distance stays near its value at
    ``first``: the object is held between the hands even after it left its initial place."""
    pos = {a: {x.frame: x.position for x in samples[a] if x.position is not None} for a in ARMS}
    both = sorted(set(pos["left"]) & set(pos["right"]))
    frames = [f for f in both if f >= first]
    if not frames:
        return first
    gaps = [float(np.linalg.norm(pos["left"][f] - pos["right"][f])) for f in frames]
    end = frames[0]
    for f, g in zip(frames, gaps, strict=True):
        if abs(g - gaps[0]) > tolerance_m:
            break
        end = f
    return end


def extract(
    demo: Demo,
    settings: ExtractSettings | None = None,
    object_cloud: ObjectCloudFn | np.ndarray | None = None,
) -> CoarseTrajectory:
    """Stage 1: the coarse trajectory of the demo's active hands over ``[t_s, t_e]``.

    Args:
        demo: a loaded demo.
        settings: stage 1 settings.
        object_cloud: o_base (N,3) [m], or a function giving it (a perception backend); without it
            the window must be annotated (``t_s``, ``t_e``) and the result has no object cloud.

    Raises:
        InputError: an active hand has fewer than 2 valid frames in the window, or the window
            cannot be determined.
        PerceptionError: no contact window is found in the data.
    """
    s = settings or ExtractSettings()
    meta = demo.meta
    if callable(object_cloud):
        cloud: np.ndarray | None = np.asarray(object_cloud(demo), dtype=np.float64)
    else:
        cloud = None if object_cloud is None else np.asarray(object_cloud, dtype=np.float64)
    assigned = _assign_all(demo, s)
    with ThreadPoolExecutor(max_workers=2) as pool:  # PNG decoding releases the GIL
        per_frame = list(pool.map(lambda i: _frame_samples(demo, i, assigned[i], s), range(meta.n_frames)))
    samples: dict[Arm, list[_Sample]] = {a: [f[a] for f in per_frame if a in f] for a in ARMS}
    rejections: dict[str, int] = {}
    relabelled = sum(x.relabelled for a in meta.active_hands for x in samples[a])
    for arm in meta.active_hands:
        kept = [x for x in samples[arm] if x.position is not None and _in_workspace(x.position, s)]
        rejections[f"{arm}.depth"] = sum(x.position is None for x in samples[arm])
        rejections[f"{arm}.workspace"] = len(samples[arm]) - rejections[f"{arm}.depth"] - len(kept)
        samples[arm] = kept
    t_s, t_e = _window(demo, samples, cloud, s)
    times = meta.frame_times()
    trajectories: dict[Arm, PoseTrajectory | None] = {"left": None, "right": None}
    valid: dict[Arm, np.ndarray] = {a: np.zeros(t_e - t_s + 1, dtype=bool) for a in ARMS}
    for arm in meta.active_hands:
        inside = [x for x in samples[arm] if t_s <= x.frame <= t_e]
        if len(inside) >= 2:
            rots = Rotation.from_matrix(np.array([x.rotation for x in inside]))
            keep = orientation_inliers(
                rots, np.deg2rad(s.max_orientation_deviation_deg), s.orientation_half_window
            )
            rejections[f"{arm}.orientation_jump"] = int((~keep).sum())
            inside = [x for x, k in zip(inside, keep, strict=True) if k]
        if len(inside) < 2:
            raise InputError(
                f"the {arm} hand has {len(inside)} valid frame(s) in frames {t_s}-{t_e}; at least 2 are needed",
                path=demo.folder / meta.hands_file,
                index=t_s,
            )
        frames = np.array([x.frame for x in inside])
        valid[arm][frames - t_s] = True
        trajectories[arm] = PoseTrajectory(
            times=times[frames],
            positions=np.array([x.position for x in inside]),
            quaternions=Rotation.from_matrix(np.array([x.rotation for x in inside])).as_quat(),
        )
    return CoarseTrajectory(
        source=f"demo:{demo.folder}",
        skill=meta.skill,
        tracked_point="contact",
        fps=meta.fps,
        frame_times=times[t_s : t_e + 1],
        left=trajectories["left"],
        right=trajectories["right"],
        left_valid=valid["left"].tolist(),
        right_valid=valid["right"].tolist(),
        t_s=float(times[t_s]),
        t_e=float(times[t_e]),
        object_cloud=cloud,
        rejections=rejections,
        relabelled=int(relabelled),
    )
