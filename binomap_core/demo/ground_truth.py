"""The ground truth a synthetic demo writes beside itself, and the errors measured against it.

It is for measurement only: learning never reads it. It holds the object instance's size and
placement, the renderer's object masks (``ground_truth/mask_XXXX.png``, 8-bit, non-zero = the
object) and the reference trajectory: the noise-free human contact-point trajectory (the humanised
nominal motion, before any perception noise) over the contact window ``[t_s, t_e]``, in the demo's
world frame (the task frame) [m, xyzw].
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from binomap_core.demo.images import read_png, write_png
from binomap_core.demo.models import ObjectPlacement
from binomap_core.errors import InputError
from binomap_core.models import ARMS, Arm, PoseTrajectory
from binomap_core.models.base import FrozenModel, VersionedFile

MASKS_DIR = "ground_truth"
"""Folder beside ``demo.json`` holding a synthetic demo's object masks."""


class HandGap(FrozenModel):
    """The human-to-robot gap of one hand.

    Fields:
        offset_m: (3,) the human contact point minus the robot's, at ``t_s``, task frame [m]; it
            moves rigidly with the hand afterwards.
        along_line_m: its component along the inter-arm line, away from the object (negative:
            deeper into it) [m].
        rotation_deg: the constant turn of the human hand frame from the robot's [deg].
        hand_scale: hand size relative to a 19 cm adult hand [-].
        idle: the hand rests throughout (single-arm skills).
    """

    offset_m: list[float]
    along_line_m: float
    rotation_deg: float
    hand_scale: float
    idle: bool = False


class DemoGroundTruth(VersionedFile):
    """``ground_truth.json`` of a synthetic demo.

    Fields:
        task_pair: the demonstrated task pair.
        size: the object instance's size parameters [m].
        placement: where the object stands: ``x``, ``y`` [m] of its body origin and ``yaw`` [rad]
            in the task frame.
        masks_dir: the folder (beside ``demo.json``) of the renderer's object mask of every frame,
            ``mask_XXXX.png``; ``None``: no masks.
        robot: the embodiment the nominal motion's TCP conventions are those of.
        t_s, t_e: the contact window [frame index], inclusive.
        left, right: the noise-free human contact-point trajectories over ``[t_s, t_e]``
            (``None``: the hand is idle).
        gaps: the human-to-robot gap of each hand.
        frame_counts: how many frames carry each injected perturbation (``mislabelled``,
            ``outlier``, ``missing``).
    """

    KIND = "demo_ground_truth"
    SCHEMA_VERSION = 2

    task_pair: str
    size: dict[str, float]
    placement: ObjectPlacement
    masks_dir: str | None = MASKS_DIR
    robot: str
    t_s: int = Field(ge=0)
    t_e: int = Field(ge=0)
    left: PoseTrajectory | None = None
    right: PoseTrajectory | None = None
    gaps: dict[str, HandGap] = Field(default_factory=dict)
    frame_counts: dict[str, int] = Field(default_factory=dict)

    def arm(self, name: Arm) -> PoseTrajectory | None:
        """The truth of arm ``name`` (``None`` if idle)."""
        return self.left if name == "left" else self.right

    def mask(self, folder: str | Path, index: int) -> np.ndarray:
        """(H,W) bool, the object's pixels in frame ``index`` of the demo in ``folder``.

        Raises:
            InputError: the ground truth has no masks, or the mask is missing or unreadable.
        """
        if self.masks_dir is None:
            raise InputError("the ground truth has no object masks", field="masks_dir")
        return np.asarray(read_png(mask_path(folder, self.masks_dir, index), index) > 0)


def mask_path(folder: str | Path, masks_dir: str, index: int) -> Path:
    """The ground-truth object mask of frame ``index`` of the demo in ``folder``."""
    return Path(folder) / masks_dir / f"mask_{index:04d}.png"


def write_masks(folder: str | Path, masks_dir: str, masks: list[np.ndarray]) -> None:
    """Write every frame's (H,W) bool object mask into ``folder/masks_dir``."""
    for i, mask in enumerate(masks):
        write_png(mask_path(folder, masks_dir, i), np.asarray(mask, dtype=np.uint8) * 255, force=True)


@dataclass(frozen=True)
class TrajectoryErrors:
    """RMS errors of a trajectory against the ground truth: position [m], orientation [deg]."""

    position_rmse_m: float
    orientation_rmse_deg: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready values."""
        return {"position_rmse_m": self.position_rmse_m, "orientation_rmse_deg": self.orientation_rmse_deg}


def trajectory_errors(
    truth: DemoGroundTruth, arms: dict[Arm, PoseTrajectory | None], arm_names: tuple[Arm, ...] = ARMS
) -> TrajectoryErrors:
    """RMS errors over every sample of the given arms inside the truth's time range.

    Each sample at time t is compared with the truth interpolated linearly (positions) and by the
    nearest truth sample's neighbours (orientations, slerped) at t. Arms without truth are skipped.

    Raises:
        InputError: no sample of any arm lies in the truth's range.
    """
    from scipy.spatial.transform import Slerp

    sq_pos: list[np.ndarray] = []
    sq_ang: list[np.ndarray] = []
    for arm in arm_names:
        ref, traj = truth.arm(arm), arms.get(arm)
        if ref is None or traj is None:
            continue
        inside = (traj.times >= ref.times[0] - 1e-9) & (traj.times <= ref.times[-1] + 1e-9)
        if not inside.any():
            continue
        t = np.clip(traj.times[inside], ref.times[0], ref.times[-1])
        pos = np.stack([np.interp(t, ref.times, ref.positions[:, c]) for c in range(3)], axis=1)
        rot = Slerp(ref.times, ref.rotations())(t)
        sq_pos.append(np.sum((traj.positions[inside] - pos) ** 2, axis=1))
        sq_ang.append((traj.rotations()[np.flatnonzero(inside)] * rot.inv()).magnitude() ** 2)
    if not sq_pos:
        raise InputError("no trajectory sample lies inside the ground truth's time range")
    return TrajectoryErrors(
        float(np.sqrt(np.mean(np.concatenate(sq_pos)))),
        float(np.rad2deg(np.sqrt(np.mean(np.concatenate(sq_ang))))),
    )
