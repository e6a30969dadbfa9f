"""Import a real recorded bimanual trajectory CSV (21 columns) as a :class:`CoarseTrajectory`.

Columns: ``ts_ms`` (device time [ms]), then for L and then R: ``valid, interp, side, px, py, pz,
qx, qy, qz, qw`` (positions [m] in the table frame, quaternions xyzw whose columns are Algorithm
1's [v_x v_y v_z]; ``side`` 0 left, 1 right, -1 none). Rows with ``valid`` 0 are all zeros and
are missing samples. Handedness labels are unreliable: an orientation computed with the wrong
label is turned half a turn about v_y; such flips are undone by continuity (the column, not the
label, names the hand), and the remaining orientation jumps and position spikes are rejected.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.errors import ConfigError, InputError
from binomap_core.io import read_text
from binomap_core.models import ARMS, Arm, PoseTrajectory
from binomap_core.stages.filters import orientation_inliers, position_inliers, resolve_flips
from binomap_core.stages.trajectories import CoarseTrajectory

ARM_COLUMNS = ("valid", "interp", "side", "px", "py", "pz", "qx", "qy", "qz", "qw")
COLUMNS = ("ts_ms", *(f"{c}_{s}" for s in "LR" for c in ARM_COLUMNS))
"""The 21 CSV columns in order (the header may name the position/quaternion columns pLx...qRw)."""
QUATERNION_NORM_SLACK = 0.05
"""Largest deviation of a recorded quaternion's norm from 1 that is accepted (then normalised) [-]."""


@dataclass(frozen=True)
class ImportSettings:
    """Settings of the CSV import.

    Fields:
        max_orientation_deviation_deg: a frame farther than this from its local medoid
            orientation is an orientation jump and rejected [deg].
        orientation_half_window: half-width of the medoid window [frames].
        position_floor_m: smallest position-spike threshold [m].
    """

    max_orientation_deviation_deg: float = 35.0
    orientation_half_window: int = 4
    position_floor_m: float = 0.01

    def __post_init__(self) -> None:
        if not 0.0 < self.max_orientation_deviation_deg <= 180.0:
            raise ConfigError("max_orientation_deviation_deg must be in (0, 180]")
        if self.orientation_half_window < 1 or self.position_floor_m <= 0.0:
            raise ConfigError("orientation_half_window must be >= 1 and position_floor_m > 0")


def _read_rows(path: Path) -> np.ndarray:
    lines = read_text(path).splitlines()
    try:
        rows = list(csv.reader(lines))
    except csv.Error as exc:
        raise InputError(f"malformed CSV: {exc}", path=path) from None
    if not rows:
        raise InputError("empty CSV file", path=path)
    if len(rows[0]) != len(COLUMNS):
        raise InputError(f"expected {len(COLUMNS)} columns, the header has {len(rows[0])}", path=path, line=1)
    data = []
    for lineno, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        if len(row) != len(COLUMNS):
            raise InputError(f"expected {len(COLUMNS)} columns, got {len(row)}", path=path, line=lineno)
        try:
            values = [float(v) for v in row]
        except ValueError:
            raise InputError("non-numeric value", path=path, line=lineno) from None
        if not np.all(np.isfinite(values)):
            raise InputError("non-finite value", path=path, line=lineno)
        data.append(values)
    if len(data) < 2:
        raise InputError("fewer than 2 data rows", path=path)
    table = np.array(data)
    if np.any(np.diff(table[:, 0]) <= 0.0):
        bad = int(np.flatnonzero(np.diff(table[:, 0]) <= 0.0)[0]) + 3
        raise InputError("ts_ms must be strictly increasing", path=path, line=bad)
    return table


def _arm_block(table: np.ndarray, arm: Arm) -> np.ndarray:
    start = 1 + (0 if arm == "left" else len(ARM_COLUMNS))
    return table[:, start : start + len(ARM_COLUMNS)]


def import_trajectory_csv(path: str | Path, settings: ImportSettings | None = None) -> CoarseTrajectory:
    """Read a 21-column trajectory CSV as a coarse trajectory of the wrists.

    Raises:
        InputError: the file is malformed (naming the line), or no arm has 2 valid rows.
    """
    settings = settings or ImportSettings()
    p = Path(path)
    table = _read_rows(p)
    times = (table[:, 0] - table[0, 0]) / 1000.0
    trajectories: dict[str, PoseTrajectory | None] = {}
    valid_masks: dict[str, np.ndarray] = {}
    rejections: dict[str, int] = {}
    relabelled = 0
    for arm_id, arm in enumerate(ARMS):
        block = _arm_block(table, arm)
        quats = block[:, 6:10]
        norms = np.linalg.norm(quats, axis=1)
        # All-zero rows are the recorder's "missing"; a quaternion far from unit norm (or not
        # finite) is a corrupt row and counts as missing too.
        valid = (block[:, 0] == 1.0) & (np.abs(norms - 1.0) <= QUATERNION_NORM_SLACK)
        rejections[f"{arm}.missing"] = int((~valid).sum())
        idx = np.flatnonzero(valid)
        if idx.size < 2:
            trajectories[arm], valid_masks[arm] = None, np.zeros(len(times), dtype=bool)
            continue
        relabelled += int(np.sum(block[idx, 2] == 1 - arm_id))
        # The recorder computed each orientation with the column's handedness, so most stored
        # frames are right whatever their label: the twin that keeps the majority unturned wins.
        choice = resolve_flips(Rotation.from_quat(quats[idx] / norms[idx, None]), np.ones(idx.size))
        rejections[f"{arm}.flip_undone"] = int(choice.flipped.sum())
        keep = orientation_inliers(
            choice.rotations,
            np.deg2rad(settings.max_orientation_deviation_deg),
            settings.orientation_half_window,
        )
        rejections[f"{arm}.orientation_jump"] = int((~keep).sum())
        pos_keep = position_inliers(block[idx, 3:6], floor_m=settings.position_floor_m)
        rejections[f"{arm}.position_spike"] = int((keep & ~pos_keep).sum())
        keep &= pos_keep
        valid = np.zeros(len(times), dtype=bool)
        valid[idx[keep]] = True
        if keep.sum() < 2:
            trajectories[arm], valid_masks[arm] = None, np.zeros(len(times), dtype=bool)
            continue
        trajectories[arm] = PoseTrajectory(
            times=times[valid], positions=block[valid, 3:6], quaternions=choice.rotations[keep].as_quat()
        )
        valid_masks[arm] = valid
    if trajectories["left"] is None and trajectories["right"] is None:
        raise InputError("neither hand has 2 valid rows", path=p)
    return CoarseTrajectory(
        source=f"csv:{p}",
        tracked_point="wrist",
        fps=float(1.0 / np.median(np.diff(times))),
        frame_times=times,
        left=trajectories["left"],
        right=trajectories["right"],
        left_valid=valid_masks["left"].tolist(),
        right_valid=valid_masks["right"].tolist(),
        t_s=float(times[0]),
        t_e=float(times[-1]),
        rejections=rejections,
        relabelled=relabelled,
    )
