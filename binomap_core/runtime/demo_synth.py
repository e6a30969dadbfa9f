"""The synthetic human demonstrator: a task pair's nominal motion performed by two human hands.

There is no hand video here, so demonstrations are generated the way a person and a hand tracker
would produce them. The human motion is the pair's registered nominal motion (hook
``binomap_nominal_motions``, so a third-party pair is demonstrated the same way), humanised:

- the **human-to-robot gap**: each working hand's contact point sits a seeded 6-15 mm farther from
  or deeper into the object along the inter-arm line than the gripper's, plus a few millimetres
  tangentially, and the hand frame is turned by a few degrees; the offset moves rigidly with the
  hand, so the inter-hand distance does not match the object;
- a person's timing (a seeded monotone time warp) and orientation wobble of a degree or two;
- two anthropomorphic 21-joint hands of seeded size and pinch (Algorithm 1's inverse);
- approach and retreat segments outside the contact window ``[t_s, t_e]``.

The scene (a table and the object in its initial state) is rendered once in PyBullet; the object
is static before contact and the pipeline reads it from that frame only, so every frame shares
that render, with the hands drawn over it (discs at the joints at their depth). Each frame then
gets its own depth noise and dropouts (:class:`~binomap_core.sensing.noise.DepthNoise`). The
tracker's output models WiLoR: 2D joints with pixel jitter, non-metric 3D joints with noise,
confidences, occasional left/right mislabels, missed detections and outlier frames whose contact
pixel reads a far wall. What a recording would not hold (the object's size and placement, the
renderer's object masks and the noise-free human contact trajectories) is written beside the demo
as its ground truth (``ground_truth.json`` and ``ground_truth/mask_XXXX.png``), for measurement
only: learning reads neither.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pybullet as p
from scipy.interpolate import PchipInterpolator
from scipy.spatial.transform import Rotation, Slerp

from binomap_core import plugins
from binomap_core.demo.ground_truth import MASKS_DIR, DemoGroundTruth, HandGap, write_masks
from binomap_core.demo.models import (
    Camera,
    DemoMeta,
    HandKeypoints,
    HandObservation,
    Intrinsics,
    ObjectPlacement,
)
from binomap_core.demo.writer import write_demo
from binomap_core.errors import ConfigError, InputError, OutputExistsError
from binomap_core.geometry.keyframes import minimum_jerk
from binomap_core.io import save_model
from binomap_core.models import ARMS, Arm, BimanualPrimitive, Pose, PoseTrajectory, SkillCategory, other_arm
from binomap_core.nominal.model import NominalMotion, TrialPlacement, get_nominal_motion
from binomap_core.objects import get_category
from binomap_core.scenes.model import TableSpec
from binomap_core.scenes.world import spawn_table
from binomap_core.sensing.camera import CameraExtrinsics, CameraIntrinsics, CameraSpec
from binomap_core.sensing.noise import DepthNoise
from binomap_core.sensing.render import render
from binomap_core.stages.hand_pose import canonical_hand_joints, contact_point
from binomap_core.tasks.model import TaskPair, get_task_pair
from binomap_planners.leads import IDLE_TRAVEL_M

GROUND_TRUTH_FILE = "ground_truth.json"
JOINT_RADIUS_M = 0.009
"""Radius of the disc drawn at each hand joint [m]."""
SKIN_RGB = (224, 172, 140)
WALL_DEPTH_M = 2.5
"""Depth an outlier frame reads at a hand's contact pixel (the wall behind) [m]."""


@dataclass(frozen=True)
class HumanGap:
    """How the human differs from the robot.

    Fields:
        along_min_m, along_max_m: range of the contact offset along the inter-arm line [m]; its
            sign (farther from or deeper into the object) is seeded per hand.
        tangential_m: standard deviation of each tangential offset component [m].
        rotation_deg: turn of the human hand frame from the robot's [deg].
        wobble_deg: amplitude of the slow orientation wobble [deg].
        time_warp: amplitude of the monotone time warp, in (-1, 1) of the motion's duration [-].
        hand_scale: range of hand sizes relative to a 19 cm adult hand [-].
        pinch_gap_m: range of the thumb-tip/index-tip distance [m].
    """

    along_min_m: float = 0.006
    along_max_m: float = 0.015
    tangential_m: float = 0.003
    rotation_deg: float = 6.0
    wobble_deg: float = 1.5
    time_warp: float = 0.12
    hand_scale: tuple[float, float] = (0.9, 1.1)
    pinch_gap_m: tuple[float, float] = (0.015, 0.03)

    def __post_init__(self) -> None:
        if not 0.0 <= self.along_min_m <= self.along_max_m or self.tangential_m < 0.0:
            raise ConfigError("need 0 <= along_min_m <= along_max_m and tangential_m >= 0")
        if min(self.rotation_deg, self.wobble_deg) < 0.0 or not 0.0 <= self.time_warp < 1.0:
            raise ConfigError("rotation_deg and wobble_deg must be >= 0 and time_warp in [0, 1)")
        if (
            not 0.0 < self.hand_scale[0] <= self.hand_scale[1]
            or not 0.0 <= self.pinch_gap_m[0] <= self.pinch_gap_m[1]
        ):
            raise ConfigError("hand_scale and pinch_gap_m must be ordered non-negative ranges")


@dataclass(frozen=True)
class TrackerNoise:
    """The hand tracker's and the depth camera's errors.

    Fields:
        pixel_jitter_px: standard deviation of the 2D joints [px].
        joint_noise_m: standard deviation of the 3D joints before the non-metric scaling [m].
        non_metric_scale: range of the factor on the tracker's 3D (1: metric) [-].
        mislabel_fraction: frames whose handedness labels are swapped [-].
        outlier_fraction: frames whose contact pixel of one hand reads the wall behind [-].
        missing_fraction: frames in which one hand is not detected [-].
        depth: the depth camera's noise and dropouts.
    """

    pixel_jitter_px: float = 1.5
    joint_noise_m: float = 0.008
    non_metric_scale: tuple[float, float] = (2.0, 4.0)
    mislabel_fraction: float = 0.08
    outlier_fraction: float = 0.03
    missing_fraction: float = 0.02
    depth: DepthNoise = field(default_factory=DepthNoise)

    def __post_init__(self) -> None:
        if min(self.pixel_jitter_px, self.joint_noise_m) < 0.0 or self.non_metric_scale[0] <= 0.0:
            raise ConfigError("noise levels must be non-negative and the 3D scale positive")
        for name in ("mislabel_fraction", "outlier_fraction", "missing_fraction"):
            if not 0.0 <= getattr(self, name) < 0.5:
                raise ConfigError(f"{name} must be in [0, 0.5)")


@dataclass(frozen=True)
class SynthSettings:
    """Recording settings of the synthetic demonstrator.

    Fields:
        fps: frame rate [Hz].
        width, height: image size [px].
        fov_y_deg: the camera's vertical field of view [deg].
        camera_offset_m: the camera's eye relative to the object's centre, task frame [m] (the
            demonstrator's side is -x).
        approach_s, retreat_s: durations of the approach and retreat segments [s].
        approach_m: how far away (outwards and up) the hands start and end [m].
        annotate_window: write the contact window into ``demo.json`` (else stage 1 detects it).
        gap: the human-to-robot gap.
        noise: the tracker's and the camera's noise.
    """

    fps: float = 30.0
    width: int = 320
    height: int = 240
    fov_y_deg: float = 55.0
    camera_offset_m: tuple[float, float, float] = (-0.45, 0.0, 0.40)
    approach_s: float = 0.8
    retreat_s: float = 0.6
    approach_m: float = 0.10
    annotate_window: bool = True
    gap: HumanGap = field(default_factory=HumanGap)
    noise: TrackerNoise = field(default_factory=TrackerNoise)

    def __post_init__(self) -> None:
        if self.fps <= 0.0 or min(self.approach_s, self.retreat_s) <= 0.0 or self.approach_m < 0.0:
            raise ConfigError("fps, approach_s and retreat_s must be positive and approach_m >= 0")


@dataclass(frozen=True)
class SynthResult:
    """A written synthetic demo: its folder, the ground truth and the nominal motion it humanised."""

    folder: Path
    truth: DemoGroundTruth
    nominal: BimanualPrimitive


@dataclass(frozen=True)
class _Motion:
    """Both hands over the demo timeline: contact points (n,3) [m] and hand frames, per arm."""

    times: np.ndarray
    positions: dict[Arm, np.ndarray]
    rotations: dict[Arm, Rotation]
    t_s: int
    t_e: int


def _idle_arms(nominal: BimanualPrimitive) -> set[Arm]:
    return {
        a
        for a in ARMS
        if float(np.linalg.norm(np.diff(nominal.arm(a).positions, axis=0), axis=1).sum()) < IDLE_TRAVEL_M
    }


def _interpolants(nominal: BimanualPrimitive) -> dict[Arm, tuple[PchipInterpolator, Slerp]]:
    """Shape-preserving cubic positions (no overshoot at the keys' rests) and slerped orientations."""
    return {
        a: (
            PchipInterpolator(nominal.arm(a).times, nominal.arm(a).positions),
            Slerp(nominal.times, nominal.arm(a).rotations()),
        )
        for a in ARMS
    }


def contact_window(nominal: BimanualPrimitive) -> tuple[float, float]:
    """The contact window of a keyframed nominal motion [s]: from the end of its first segment
    (the approach into contact) to the start of its last (the release).

    Keyframed motions are densified evenly within each segment, so a segment boundary is where the
    sample spacing changes. Without two boundaries the whole motion is the window.
    """
    dt = np.diff(nominal.times)
    change = np.flatnonzero(~np.isclose(dt[1:], dt[:-1], rtol=1e-6, atol=1e-9)) + 1
    if change.size < 2:
        return float(nominal.times[0]), float(nominal.times[-1])
    return float(nominal.times[change[0]]), float(nominal.times[change[-1]])


def _line_directions(nominal: BimanualPrimitive, at: float, idle: set[Arm]) -> dict[Arm, np.ndarray]:
    """Per working arm, the unit inter-arm direction pointing away from the object at time ``at``."""
    pos = {
        a: np.array([np.interp(at, nominal.times, nominal.arm(a).positions[:, c]) for c in range(3)])
        for a in ARMS
    }
    centre = nominal.base_object.centroid
    out = {}
    for arm in ARMS:
        other = other_arm(arm)
        ref = centre if other in idle else pos[other]
        d = pos[arm] - ref
        out[arm] = d / max(float(np.linalg.norm(d)), 1e-9)
    return out


def _humanise(
    nominal: BimanualPrimitive, s: SynthSettings, rng: np.random.Generator
) -> tuple[_Motion, dict[Arm, HandGap]]:
    g = s.gap
    idle = _idle_arms(nominal)
    t0, t1 = float(nominal.times[0]), float(nominal.times[-1])
    win_s, win_e = contact_window(nominal)
    duration = t1 - t0
    n = round((s.approach_s + duration + s.retreat_s) * s.fps) + 1
    times = np.arange(n) / s.fps
    # a person's timing: a monotone warp of the nominal time, fixed at both ends
    u = np.clip((times - s.approach_s) / duration, 0.0, 1.0)
    warp = float(rng.uniform(-g.time_warp, g.time_warp))
    nominal_t = t0 + duration * (u + warp * np.sin(2.0 * np.pi * u) / (2.0 * np.pi))
    splines = _interpolants(nominal)
    directions = _line_directions(nominal, win_s, idle)
    lead = np.clip((s.approach_s - times) / s.approach_s, 0.0, 1.0)
    trail = np.clip((times - s.approach_s - duration) / s.retreat_s, 0.0, 1.0)
    positions: dict[Arm, np.ndarray] = {}
    rotations: dict[Arm, Rotation] = {}
    gaps: dict[Arm, HandGap] = {}
    for arm in ARMS:
        spline, rspline = splines[arm]
        base_pos = np.asarray(spline(nominal_t))
        base_rot = rspline(nominal_t)
        scale = float(rng.uniform(*g.hand_scale))
        if arm in idle:
            positions[arm], rotations[arm] = base_pos, base_rot
            gaps[arm] = HandGap(
                offset_m=[0.0, 0.0, 0.0], along_line_m=0.0, rotation_deg=0.0, hand_scale=scale, idle=True
            )
            continue
        line = directions[arm]
        along = float(rng.uniform(g.along_min_m, g.along_max_m) * rng.choice([-1.0, 1.0]))
        tangent = rng.normal(0.0, g.tangential_m, 3)
        tangent -= (tangent @ line) * line
        offset = along * line + tangent
        # the offset is rigid in the hand frame at first contact
        R_s = rspline(np.array([win_s]))[0]
        local = R_s.inv().apply(offset)
        turn = Rotation.from_rotvec(_unit(rng.normal(size=3)) * math.radians(g.rotation_deg))
        phase = rng.uniform(0.0, 2.0 * np.pi, 3)
        wobble = Rotation.from_rotvec(
            math.radians(g.wobble_deg) * np.sin(2.0 * np.pi * u[:, None] + phase[None, :]) / math.sqrt(3.0)
        )
        rot = base_rot * turn * wobble
        pos = base_pos + base_rot.apply(local)
        outwards = pos[[0, -1]] - nominal.base_object.centroid
        outwards[:, 2] = 0.0
        for k, weight in ((0, minimum_jerk(lead)), (1, minimum_jerk(trail))):
            direction = _unit(outwards[k]) + np.array([0.0, 0.0, 1.0])
            pos = pos + s.approach_m * np.outer(weight, direction / np.linalg.norm(direction))
        positions[arm], rotations[arm] = pos, rot
        gaps[arm] = HandGap(
            offset_m=offset.tolist(),
            along_line_m=along,
            rotation_deg=g.rotation_deg,
            hand_scale=scale,
        )
    t_s = int(np.searchsorted(nominal_t, win_s - 1e-9))
    t_e = int(np.searchsorted(nominal_t, win_e + 1e-9, side="right") - 1)
    return _Motion(times, positions, rotations, t_s, t_e), gaps


def _unit(v: np.ndarray) -> np.ndarray:
    out: np.ndarray = v / max(float(np.linalg.norm(v)), 1e-12)
    return out


def _camera(target: np.ndarray, s: SynthSettings) -> CameraSpec:
    return CameraSpec(
        name="demo",
        intrinsics=CameraIntrinsics(
            width=s.width, height=s.height, fov_y_deg=s.fov_y_deg, near_m=0.05, far_m=3.0
        ),
        extrinsics=CameraExtrinsics(eye=target + np.asarray(s.camera_offset_m), target=target),
    )


def demo_camera(spec: CameraSpec) -> Camera:
    """The demo-format camera (OpenCV axes: x right, y down, z forward) of a rendering camera.

    The renderer's pixel (row, col) looks along OpenGL row ``H - 1 - row``, so the OpenCV principal
    row is ``cy - 1`` (see :func:`binomap_core.sensing.render.back_project`).
    """
    K = spec.intrinsics
    T = spec.extrinsics.camera_to_world() @ np.diag([1.0, -1.0, -1.0, 1.0])
    intr = Intrinsics(fx=K.fx, fy=K.fy, cx=K.cx, cy=K.cy - 1.0, width=K.width, height=K.height)
    return Camera(intrinsics=intr, camera_to_world=T)


@dataclass(frozen=True)
class _Scene:
    rgb: np.ndarray
    depth_m: np.ndarray
    mask: np.ndarray


def _render_scene(pair: TaskPair, size: Mapping[str, float], spec: CameraSpec) -> _Scene:
    """The table (top at z = 0) and the object in its initial state at the task-frame origin."""
    cid = p.connect(p.DIRECT)
    try:
        spawn_table(
            cid, TableSpec(size_m=np.array([1.2, 1.2, 0.04]), top_height_m=0.0, centre_xy_m=np.zeros(2))
        )
        body = get_category(pair.category).spawn(
            cid,
            dict(size),
            Pose(position=np.zeros(3), quaternion=np.array([0.0, 0.0, 0.0, 1.0])),
            state=pair.initial_state,
        )
        frame = render(cid, spec)
    finally:
        p.disconnect(cid)
    return _Scene(frame.rgb, frame.depth_m.astype(np.float64), frame.segmentation == body)


def _paint(
    depth: np.ndarray,
    rgb: np.ndarray,
    hand_px: np.ndarray,
    hand_z: np.ndarray,
    radii: np.ndarray,
    on_top: int,
) -> np.ndarray:
    """Draw discs into depth [m] and RGB, far first except the last ``on_top`` (the tracker's
    contact points, which read the hand); returns the mask of hand pixels."""
    h, w = depth.shape
    covered = np.zeros((h, w), dtype=bool)
    m = len(hand_z) - on_top
    for i in [*np.argsort(-hand_z[:m]), *range(m, len(hand_z))]:
        (u, v), r = hand_px[i], radii[i]
        if hand_z[i] <= 0.0:
            continue
        u0, u1 = max(0, int(u - r)), min(w, int(u + r) + 2)
        v0, v1 = max(0, int(v - r)), min(h, int(v + r) + 2)
        if u0 >= u1 or v0 >= v1:
            continue
        vv, uu = np.mgrid[v0:v1, u0:u1]
        disc = (uu - u) ** 2 + (vv - v) ** 2 <= r * r
        depth[v0:v1, u0:u1][disc] = hand_z[i]
        rgb[v0:v1, u0:u1][disc] = SKIN_RGB
        covered[v0:v1, u0:u1] |= disc
    return covered


def _project(points_c: np.ndarray, intr: Intrinsics) -> np.ndarray:
    return points_c[:, :2] / points_c[:, 2:] * [intr.fx, intr.fy] + [intr.cx, intr.cy]


def _pick(rng: np.random.Generator, n: int, fraction: float, lo: int, hi: int) -> set[int]:
    count = min(round(fraction * n), max(hi - lo, 0))
    return set(rng.choice(np.arange(lo, hi), size=count, replace=False).tolist()) if count else set()


def synthesize(
    pair_name: str,
    folder: str | Path,
    *,
    size: str | Mapping[str, float] = "base",
    seed: int = 0,
    robot: str = "dual_panda",
    settings: SynthSettings | None = None,
    motion: NominalMotion | None = None,
    force: bool = False,
) -> SynthResult:
    """Write a synthetic human demonstration of task pair ``pair_name`` into ``folder``.

    Args:
        pair_name: a registered task pair (its skill, object category and initial state).
        folder: the demo folder to create.
        size: the object instance: an instance name or size parameters [m] over the base's.
        seed: seed of every random choice.
        robot: the embodiment whose nominal motion is humanised (a motion fitted to the hand, such as
            the face-down basket's grip height, is fitted to this robot's); recorded in the ground truth.
        settings: recording, gap and noise settings.
        motion: the nominal motion (default: the one registered for the pair).
        force: overwrite an existing demo.

    Raises:
        UnknownPluginError: no such task pair or nominal motion.
        InputError: an invalid size.
        OutputExistsError: the folder holds a demo and ``force`` is false.
    """
    s = settings or SynthSettings()
    root = Path(folder)
    if (root / "demo.json").exists() and not force:
        raise OutputExistsError(root / "demo.json")
    pair = get_task_pair(pair_name)
    motion = motion or get_nominal_motion(pair_name)
    resolved = get_category(pair.category).resolve_size(size).size
    placement = TrialPlacement(0.0, 0.0, 0.0)
    nominal = motion.primitive(resolved, placement, plugins.get("robot", robot))
    rng = np.random.default_rng(seed)
    human, gaps = _humanise(nominal, s, rng)
    if human.t_e <= human.t_s:
        raise InputError(f"the nominal motion of '{pair_name}' has no contact window", field="motion")
    spec = _camera(nominal.base_object.centroid, s)
    camera = demo_camera(spec)
    scene = _render_scene(pair, resolved, spec)
    frames, rgbs, depths, masks, counts = _frames(human, gaps, camera, scene, s, rng)
    active: list[Arm] = [a for a in ARMS if not gaps[a].idle]
    if pair.skill_category is SkillCategory.SINGLE_ARM and pair.primary_arm is not None:
        active = [pair.primary_arm]
    times = human.times
    window = slice(human.t_s, human.t_e + 1)
    truth = DemoGroundTruth(
        task_pair=pair.name,
        size=resolved,
        placement=ObjectPlacement(x=placement.x, y=placement.y, yaw=placement.yaw),
        masks_dir=MASKS_DIR,
        robot=robot,
        t_s=human.t_s,
        t_e=human.t_e,
        gaps=dict(gaps),
        frame_counts=counts,
        **{
            arm: PoseTrajectory(
                times=times[window],
                positions=human.positions[arm][window],
                quaternions=human.rotations[arm][window].as_quat(),
            )
            for arm in active
        },
    )
    meta = DemoMeta(
        skill=pair.skill,
        object_query=pair.category.replace("_", " "),
        fps=s.fps,
        n_frames=len(times),
        camera=camera,
        active_hands=active,
        t_s=human.t_s if s.annotate_window else None,
        t_e=human.t_e if s.annotate_window else None,
        ground_truth_file=GROUND_TRUTH_FILE,
        object_category=pair.category,
    )
    write_demo(root, meta, HandKeypoints(frames=frames), rgbs, depths, force=True)
    write_masks(root, MASKS_DIR, masks)
    save_model(truth, root / GROUND_TRUTH_FILE, force=True)
    return SynthResult(root, truth, nominal)


def _frames(
    human: _Motion,
    gaps: dict[Arm, HandGap],
    camera: Camera,
    scene: _Scene,
    s: SynthSettings,
    rng: np.random.Generator,
) -> tuple[list[list[HandObservation]], list[np.ndarray], list[np.ndarray], list[np.ndarray], dict[str, int]]:
    noise = s.noise
    n = len(human.times)
    intr = camera.intrinsics
    T = camera.camera_to_world
    R_wc, t_wc = T[:3, :3].T, -T[:3, :3].T @ T[:3, 3]
    mislabelled = _pick(rng, n, noise.mislabel_fraction, 0, n)
    outliers = _pick(rng, n, noise.outlier_fraction, 0, n)
    missing = _pick(rng, n, noise.missing_fraction, 0, n)
    pinch = {a: float(rng.uniform(*s.gap.pinch_gap_m)) for a in ARMS}
    nm_scale = float(rng.uniform(*noise.non_metric_scale))
    frames: list[list[HandObservation]] = []
    rgbs, depths, masks = [], [], []
    for i in range(n):
        depth, rgb = scene.depth_m.copy(), scene.rgb.copy()
        hands: list[HandObservation] = []
        pixels, zs, radii = [], [], []
        contacts: dict[Arm, tuple[np.ndarray, float]] = {}
        for arm in ARMS:
            joints_w = canonical_hand_joints(
                human.rotations[arm][i].as_matrix(),
                human.positions[arm][i],
                arm == "left",
                scale=gaps[arm].hand_scale,
                pinch_gap_m=pinch[arm],
            )
            joints_c = joints_w @ R_wc.T + t_wc
            uv = _project(joints_c, intr)
            contact_c = contact_point(joints_c)
            cuv = _project(contact_c[None], intr)[0]
            pixels += list(uv)
            zs += list(joints_c[:, 2])
            radii += list(JOINT_RADIUS_M * intr.fx / np.maximum(joints_c[:, 2], 0.05))
            contacts[arm] = (cuv, float(contact_c[2]))
            if i in missing and arm == ARMS[i % 2]:
                continue
            noisy = joints_c + rng.normal(0.0, noise.joint_noise_m, joints_c.shape)
            label: Arm = other_arm(arm) if i in mislabelled else arm
            hands.append(
                HandObservation(
                    handedness=label,
                    confidence=float(rng.uniform(0.6, 0.99)),
                    joints_2d=uv + rng.normal(0.0, noise.pixel_jitter_px, uv.shape),
                    joints_3d=nm_scale * (noisy - noisy[0]) + np.array([0.0, 0.0, 1.0]),
                )
            )
        for cuv, cz in contacts.values():
            pixels.append(cuv)
            zs.append(cz)
            radii.append(JOINT_RADIUS_M * intr.fx / max(cz, 0.05))
        covered = _paint(depth, rgb, np.array(pixels), np.array(zs), np.array(radii), len(contacts))
        if i in outliers:
            arm = ARMS[int(rng.integers(2))]
            (cu, cv), _ = contacts[arm]
            vv, uu = np.mgrid[0 : intr.height, 0 : intr.width]
            depth[(uu - cu) ** 2 + (vv - cv) ** 2 <= 36.0] = WALL_DEPTH_M
        if rng.random() < 0.5:
            hands.reverse()
        frames.append(hands)
        depths.append(noise.depth.apply(depth, int(rng.integers(2**31))))
        rgbs.append(rgb)
        masks.append(scene.mask & ~covered)
    counts = {"mislabelled": len(mislabelled), "outlier": len(outliers), "missing": len(missing)}
    return frames, rgbs, depths, masks, counts
