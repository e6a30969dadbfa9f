"""Import a real recorded bimanual trajectory CSV (21 columns) as a :class:`CoarseTrajectory`.

Columns: ``ts_ms`` (device time [ms]), then for L and then R: ``valid, interp, side, px, py, pz,
qx, qy, qz, qw`` (positions [m] in the table frame, quaternions xyzw whose columns are Algorithm
1's [v_x v_y v_z]; ``side`` 0 left, 1 right, -1 none). Rows with ``valid`` 0 are missing whatever
they hold (some keep a stale pose). Rows the recorder gap-filled (``interp`` 1) are straight-line
guesses across gaps of any length, often between outliers, so they count as missing too and the
gaps are bridged by stage 2 only up to :attr:`ImportSettings.max_gap_s`.

Cleaning, per frame and hand, in this order (each rejection is counted by reason in
``CoarseTrajectory.rejections``):

1. ``{arm}.swap_fixed``: frames where the two columns held each other's hand, exchanged back by
   position continuity (:func:`~binomap_core.stages.filters.hand_swaps`).
2. ``{arm}.speed_outlier`` / ``{arm}.unbridged``: frames off the longest track a hand could
   physically have followed (speed at most ``max_speed_m_s``, rotation rate at most
   ``max_turn_rate_deg_s``, each plus the tracker's jitter; gaps at most ``max_gap_s``;
   :func:`~binomap_core.stages.filters.continuity_track`). Off-track frames inside the track's
   span are outliers (a second object, a spike); those outside it lie beyond a gap too long to
   bridge and are reported, not joined.
3. ``{arm}.flip_undone``: kept orientations whose axis signs the tracker got wrong (a half turn
   about one hand axis, as a wrong handedness gives), undone along the same track by
   continuity; the column, not the ``side`` label, names the hand.
4. ``{arm}.orientation_jump`` and ``{arm}.position_spike``: frames far from their local medoid
   orientation or running-median position.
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
from binomap_core.stages.filters import (
    HALF_TURNS,
    MotionLimits,
    continuity_track,
    hand_swaps,
    orientation_inliers,
    position_inliers,
)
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
        max_gap_s: longest run of missing time within a hand's track that stage 2 may bridge;
            frames beyond a longer gap are dropped and reported as ``unbridged`` [s]. 0.4 s is
            12 frames at 30 Hz, longer than a blink of the tracker, shorter than a grasp.
        max_speed_m_s: largest speed of a hand in tabletop manipulation [m/s]; a faster jump
            between detections is a tracking error.
        jitter_m: the tracker's position noise allowed on top of ``max_speed_m_s`` [m].
        max_turn_rate_deg_s: largest rotation rate of a hand [deg/s]; a faster turn between
            detections is a tracking error.
        turn_jitter_deg: the tracker's orientation noise allowed on top of it [deg] (MediaPipe's
            hand frame wobbles by about 15 deg per frame on a still hand).
        recorder_fill: use the rows the recorder gap-filled (``interp`` 1) as detections.
        swap_margin: the columns are exchanged at a frame when that makes the hands' summed
            jump smaller than this fraction of the unexchanged one [-].
    """

    max_orientation_deviation_deg: float = 35.0
    orientation_half_window: int = 4
    position_floor_m: float = 0.01
    max_gap_s: float = 0.4
    max_speed_m_s: float = 1.0
    jitter_m: float = 0.01
    max_turn_rate_deg_s: float = 360.0
    turn_jitter_deg: float = 30.0
    recorder_fill: bool = False
    swap_margin: float = 0.5

    def __post_init__(self) -> None:
        if not 0.0 < self.max_orientation_deviation_deg <= 180.0:
            raise ConfigError("max_orientation_deviation_deg must be in (0, 180]")
        if self.orientation_half_window < 1 or self.position_floor_m <= 0.0:
            raise ConfigError("orientation_half_window must be >= 1 and position_floor_m > 0")
        if self.max_gap_s < 0.0 or self.max_speed_m_s <= 0.0 or self.jitter_m < 0.0:
            raise ConfigError("max_gap_s >= 0, max_speed_m_s > 0 and jitter_m >= 0 are required")
        if not 0.0 < self.swap_margin <= 1.0:
            raise ConfigError("swap_margin must be in (0, 1]")
        if self.max_turn_rate_deg_s <= 0.0 or self.turn_jitter_deg < 0.0:
            raise ConfigError("max_turn_rate_deg_s > 0 and turn_jitter_deg >= 0 are required")

    def limits(self, frame_period_s: float) -> MotionLimits:
        """The motion limits of :func:`continuity_track` for a recording at ``frame_period_s`` [s]."""
        return MotionLimits(
            self.max_speed_m_s,
            self.jitter_m,
            self.max_turn_rate_deg_s,
            self.turn_jitter_deg,
            self.max_gap_s,
            frame_period_s,
        )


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


def _sound(block: np.ndarray) -> np.ndarray:
    """Rows holding a pose: ``valid`` 1 and a quaternion of about unit norm (a row far from it is
    corrupt and missing too)."""
    norms = np.linalg.norm(block[:, 6:10], axis=1)
    sound: np.ndarray = (block[:, 0] == 1.0) & (np.abs(norms - 1.0) <= QUATERNION_NORM_SLACK)
    return sound


def _detected(block: np.ndarray, settings: ImportSettings) -> np.ndarray:
    """Sound rows that are detections: unless ``recorder_fill``, not gap-filled by the recorder."""
    detected = _sound(block)
    if not settings.recorder_fill:
        detected &= block[:, 1] != 1.0
    return detected


def _longest_bridged(times: np.ndarray, keep: np.ndarray, max_gap_s: float, period: float) -> np.ndarray:
    """The kept samples of the stretch with the most of them in which no two consecutive kept
    samples are more than ``max_gap_s`` of missing time apart (times (n,), frame ``period`` [s])."""
    idx = np.flatnonzero(keep)
    out = np.zeros(len(keep), dtype=bool)
    if idx.size == 0:
        return out
    breaks = np.flatnonzero(np.diff(times[idx]) - period > max_gap_s + 1e-6) + 1
    parts = np.split(idx, breaks)
    out[max(parts, key=len)] = True
    return out


@dataclass(frozen=True)
class _ArmImport:
    trajectory: PoseTrajectory | None
    valid: np.ndarray
    rejections: dict[str, int]
    relabelled: int


def _import_arm(
    times: np.ndarray, block: np.ndarray, detected: np.ndarray, arm_id: int, settings: ImportSettings
) -> _ArmImport:
    """Clean one hand's detections (steps 2-4 of the module docstring)."""
    arm = ARMS[arm_id]
    period = float(np.median(np.diff(times)))
    none = np.zeros(len(times), dtype=bool)
    sound = _sound(block)
    rejections = {
        f"{arm}.missing": int((~sound).sum()),
        f"{arm}.recorder_fill": int((sound & ~detected).sum()),
    }
    idx = np.flatnonzero(detected)
    if idx.size < 2:
        return _ArmImport(None, none, rejections, 0)
    quats = block[idx, 6:10]
    track = continuity_track(
        times[idx],
        block[idx, 3:6],
        Rotation.from_quat(quats / np.linalg.norm(quats, axis=1)[:, None]),
        settings.limits(period),
    )
    on_track = track.keep
    first, last = idx[on_track][[0, -1]]
    inside = (idx >= first) & (idx <= last)
    rejections[f"{arm}.speed_outlier"] = int((~on_track & inside).sum())
    rejections[f"{arm}.unbridged"] = int((~on_track & ~inside).sum())
    idx = idx[on_track]
    relabelled = int(np.sum(block[idx, 2] == 1 - arm_id))
    turns = track.turns[on_track]
    rotations = Rotation.from_quat(quats[on_track] / np.linalg.norm(quats[on_track], axis=1)[:, None])
    rotations = rotations * HALF_TURNS[turns]
    keep = orientation_inliers(
        rotations, np.deg2rad(settings.max_orientation_deviation_deg), settings.orientation_half_window
    )
    rejections[f"{arm}.orientation_jump"] = int((~keep).sum())
    pos_keep = position_inliers(block[idx, 3:6], floor_m=settings.position_floor_m)
    rejections[f"{arm}.position_spike"] = int((keep & ~pos_keep).sum())
    keep &= pos_keep
    # The rejections above can widen a bridged gap past max_gap_s: keep the longest stretch.
    within = _longest_bridged(times[idx], keep, settings.max_gap_s, period)
    rejections[f"{arm}.unbridged"] += int((keep & ~within).sum())
    keep &= within
    rejections[f"{arm}.flip_undone"] = int(np.count_nonzero(turns[keep]))
    if keep.sum() < 2:
        return _ArmImport(None, none, rejections, relabelled)
    valid = none.copy()
    valid[idx[keep]] = True
    trajectory = PoseTrajectory(
        times=times[valid], positions=block[valid, 3:6], quaternions=rotations[keep].as_quat()
    )
    return _ArmImport(trajectory, valid, rejections, relabelled)


def import_trajectory_csv(path: str | Path, settings: ImportSettings | None = None) -> CoarseTrajectory:
    """Read a 21-column trajectory CSV as a coarse trajectory of the tracked points.

    Raises:
        InputError: the file is malformed (naming the line), or no arm has 2 valid rows.
    """
    settings = settings or ImportSettings()
    p = Path(path)
    table = _read_rows(p)
    times = (table[:, 0] - table[0, 0]) / 1000.0
    blocks = [_arm_block(table, arm).copy() for arm in ARMS]
    detected = [_detected(b, settings) for b in blocks]
    swapped = hand_swaps(blocks[0][:, 3:6], blocks[1][:, 3:6], detected[0], detected[1], settings.swap_margin)
    blocks[0][swapped], blocks[1][swapped] = blocks[1][swapped], blocks[0][swapped].copy()
    arms = [_import_arm(times, blocks[k], detected[k], k, settings) for k in range(len(ARMS))]
    rejections: dict[str, int] = {}
    for arm, result in zip(ARMS, arms, strict=True):
        rejections.update(result.rejections)
        rejections[f"{arm}.swap_fixed"] = int(swapped.sum())
    if arms[0].trajectory is None and arms[1].trajectory is None:
        raise InputError("neither hand has 2 valid rows", path=p)
    return CoarseTrajectory(
        source=f"csv:{p}",
        tracked_point="wrist",
        fps=float(1.0 / np.median(np.diff(times))),
        frame_times=times,
        left=arms[0].trajectory,
        right=arms[1].trajectory,
        left_valid=arms[0].valid.tolist(),
        right_valid=arms[1].valid.tolist(),
        t_s=float(times[0]),
        t_e=float(times[-1]),
        rejections=rejections,
        relabelled=sum(a.relabelled for a in arms),
    )
