"""Small synthetic demo folders with known hand trajectories, for tests and benchmarks.

A ball on a table seen by a pinhole camera; two canonical hands grip it from either side over a
known smooth motion, with approach and retreat segments, pixel jitter, 3D joint noise, non-metric
tracker 3D, depth noise and dropouts, outlier frames and left/right label swaps. This is not the
synthetic demonstrator (which performs each skill's nominal motion); it is a fixture whose
ground truth is exact.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.demo.models import Camera, DemoMeta, HandKeypoints, HandObservation, Intrinsics
from binomap_core.demo.writer import write_demo
from binomap_core.models import Arm, PoseTrajectory, other_arm
from binomap_core.stages.hand_pose import canonical_hand_joints

BALL_CENTRE = np.array([0.0, 0.0, 0.06])
BALL_RADIUS_M = 0.06


@dataclass(frozen=True)
class SceneNoise:
    """Noise of a synthetic demo.

    Fields:
        pixel_jitter_px: deviation of the 2D joints [px].
        joint_noise_m: deviation of the 3D joints (before the non-metric scaling) [m].
        depth_noise_m: deviation of each depth pixel [m].
        dropout_fraction: fraction of depth pixels with no reading [-].
        outlier_frames: frames whose hand depth lands on a far wall [-].
        swap_frames: frames whose handedness labels are swapped [-].
        non_metric_scale: factor applied to the tracker's 3D (1: metric) [-].
    """

    pixel_jitter_px: float = 1.5
    joint_noise_m: float = 0.004
    depth_noise_m: float = 0.002
    dropout_fraction: float = 0.02
    outlier_frames: int = 4
    swap_frames: int = 10
    non_metric_scale: float = 3.0


@dataclass(frozen=True)
class SyntheticDemo:
    """A written synthetic demo: its folder, the contact window [frame], each hand's truth and the
    ball's pixels (H,W) bool (the hands not drawn)."""

    folder: Path
    t_s: int
    t_e: int
    truth: dict[Arm, PoseTrajectory]
    ball_mask: np.ndarray


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """camera_to_world (4,4) of a camera at ``eye`` [m] looking at ``target`` [m] (x right, y down)."""
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    T = np.eye(4)
    T[:3, :3] = np.stack([right, np.cross(forward, right), forward], axis=1)
    T[:3, 3] = eye
    return T


def _hand_motion(n: int, t_s: int, t_e: int) -> dict[Arm, tuple[np.ndarray, Rotation]]:
    """Contact points (n,3) and orientations of both hands: approach, lift-and-tilt, retreat."""
    i = np.arange(n, dtype=np.float64)
    phase = np.clip((i - t_s) / (t_e - t_s), 0.0, 1.0)
    ease = 0.5 - 0.5 * np.cos(np.pi * phase)
    approach = np.clip((t_s - i) / max(t_s, 1), 0.0, 1.0) + np.clip((i - t_e) / max(n - 1 - t_e, 1), 0.0, 1.0)
    out: dict[Arm, tuple[np.ndarray, Rotation]] = {}
    sides: tuple[tuple[Arm, float], ...] = (("left", 1.0), ("right", -1.0))
    for arm, side in sides:
        gap = BALL_RADIUS_M + 0.008 + 0.10 * approach**2
        pos = np.stack(
            [0.03 * np.sin(np.pi * ease), side * gap, BALL_CENTRE[2] + 0.08 * ease + 0.02 * approach], axis=1
        )
        # palm normal v_z towards the ball, fingers v_y forward and down, then a tilt about the
        # inter-arm axis (y) as the ball is lifted
        v_z = np.array([0.0, -side, 0.0])
        v_y = np.array([1.0, 0.0, -0.5]) / np.sqrt(1.25)
        face = Rotation.from_matrix(np.stack([np.cross(v_y, v_z), v_y, v_z], axis=1))
        tilt = Rotation.from_rotvec(np.outer(-0.5 * ease, [0.0, 1.0, 0.0]))
        out[arm] = (pos, tilt * face)
    return out


def _render_depth(T: np.ndarray, intr: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """Depth along the optical axis [m] of a table (z=0) and the ball, and the ball's mask."""
    u, v = np.meshgrid(np.arange(intr.width) + 0.0, np.arange(intr.height) + 0.0)
    rays_cam = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones_like(u)], axis=-1)
    rays = rays_cam @ T[:3, :3].T
    eye = T[:3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        t_table = np.where(rays[..., 2] < 0.0, -eye[2] / rays[..., 2], np.inf)
    oc = eye - BALL_CENTRE
    b = np.sum(rays * oc, axis=-1)
    a = np.sum(rays * rays, axis=-1)
    disc = b**2 - a * (oc @ oc - BALL_RADIUS_M**2)
    t_ball = np.where(disc >= 0.0, (-b - np.sqrt(np.maximum(disc, 0.0))) / a, np.inf)
    depth = np.minimum(t_table, t_ball)  # the rays' z component in the camera frame is 1
    return np.where(np.isfinite(depth), depth, np.nan), t_ball < t_table


def build_demo(
    folder: str | Path,
    *,
    n_frames: int = 120,
    noise: SceneNoise | None = None,
    seed: int = 0,
    with_window: bool = True,
    width: int = 320,
    height: int = 240,
) -> SyntheticDemo:
    """Write a synthetic two-hand demo into ``folder`` and return its ground truth.

    Args:
        folder: the demo folder to create.
        n_frames: frames at 30 Hz.
        noise: the noise model (default :class:`SceneNoise`); ``SceneNoise(0, 0, 0, 0, 0, 0, 1)`` is noise-free.
        seed: seed of every random choice.
        with_window: write t_s/t_e into demo.json (else stage 1 detects the window).
        width, height: image size [px].
    """
    noise = noise or SceneNoise()
    rng = np.random.default_rng(seed)
    intr = Intrinsics(fx=width * 0.9, fy=width * 0.9, cx=width / 2, cy=height / 2, width=width, height=height)
    T = look_at(np.array([-0.55, 0.0, 0.45]), BALL_CENTRE)
    t_s, t_e = n_frames // 5, n_frames - 1 - n_frames // 5
    motion = _hand_motion(n_frames, t_s, t_e)
    scene, ball = _render_depth(T, intr)
    R_wc, t_wc = T[:3, :3].T, -T[:3, :3].T @ T[:3, 3]
    outliers = set(rng.choice(n_frames, size=noise.outlier_frames, replace=False).tolist())
    swaps = set(rng.choice(n_frames, size=noise.swap_frames, replace=False).tolist())
    frames, depths, rgbs = [], [], []
    vv, uu = np.mgrid[0:height, 0:width]
    for i in range(n_frames):
        depth = scene.copy()
        hands = []
        for arm, (pos, rot) in motion.items():
            joints_w = canonical_hand_joints(
                rot[i].as_matrix(), pos[i], arm == "left", scale=1.0 + 0.05 * (arm == "left")
            )
            joints_c = joints_w @ R_wc.T + t_wc
            uv = joints_c[:, :2] / joints_c[:, 2:] * [intr.fx, intr.fy] + [intr.cx, intr.cy]
            contact_c = pos[i] @ R_wc.T + t_wc
            cu, cv = contact_c[:2] / contact_c[2] * [intr.fx, intr.fy] + [intr.cx, intr.cy]
            disc = (uu - cu) ** 2 + (vv - cv) ** 2 <= 36.0
            depth[disc] = 2.5 if i in outliers else contact_c[2]
            noisy_3d = joints_c + rng.normal(0.0, noise.joint_noise_m, joints_c.shape)
            label = other_arm(arm) if i in swaps else arm
            hands.append(
                HandObservation(
                    handedness=label,
                    confidence=0.9,
                    joints_2d=uv + rng.normal(0.0, noise.pixel_jitter_px, uv.shape),
                    joints_3d=noise.non_metric_scale * (noisy_3d - noisy_3d[0]) + [0.0, 0.0, 1.0],
                )
            )
        if i in swaps:
            hands.reverse()
        frames.append(hands)
        depth = depth + rng.normal(0.0, noise.depth_noise_m, depth.shape)
        depth[rng.random(depth.shape) < noise.dropout_fraction] = np.nan
        depths.append(depth)
        rgb = np.full((height, width, 3), 150, dtype=np.uint8)
        rgb[ball] = (200, 40, 40)
        rgbs.append(rgb)
    meta = DemoMeta(
        skill="wrapping",
        object_query="red ball",
        fps=30.0,
        n_frames=n_frames,
        camera=Camera(intrinsics=intr, camera_to_world=T),
        t_s=t_s if with_window else None,
        t_e=t_e if with_window else None,
    )
    root = write_demo(folder, meta, HandKeypoints(frames=frames), rgbs, depths, force=True)
    times = np.arange(n_frames) / 30.0
    truth = {
        arm: PoseTrajectory(
            times=times[t_s : t_e + 1], positions=pos[t_s : t_e + 1], quaternions=rot[t_s : t_e + 1].as_quat()
        )
        for arm, (pos, rot) in motion.items()
    }
    return SyntheticDemo(root, t_s, t_e, truth, ball)
