"""Outlier rejection shared by stage 1 and the real-data import: orientation jumps, position
spikes, and (for recorded clips) the longest physically possible track, with its orientation
half turns undone, and hands exchanged between the two columns. Every function returns masks or
indices; nothing is smoothed here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.ndimage import median_filter
from scipy.spatial.transform import Rotation


def quaternion_angles(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Geodesic angles between unit quaternions qa (...,4) and qb (...,4) [rad]."""
    dots = np.abs(np.sum(qa * qb, axis=-1))
    return 2.0 * np.arccos(np.clip(dots, 0.0, 1.0))


def orientation_inliers(rotations: Rotation, max_deviation_rad: float, half_window: int = 4) -> np.ndarray:
    """Reject orientation jumps: frames farther than ``max_deviation_rad`` from their local medoid.

    The medoid of the ``2*half_window+1`` neighbouring frames (the member with the least summed
    geodesic distance to the others) is robust to up to half of them being outliers.

    Returns:
        (n,) bool, True for inliers.
    """
    if max_deviation_rad <= 0.0 or half_window < 1:
        raise ValueError("max_deviation_rad must be positive and half_window at least 1")
    q = rotations.as_quat()
    n = len(q)
    offsets = np.arange(-half_window, half_window + 1)
    idx = np.arange(n)[:, None] + offsets[None, :]  # (n, w): each frame's window, in time order
    valid = (idx >= 0) & (idx < n)
    idx = np.clip(idx, 0, n - 1)
    block = q[idx]  # (n, w, 4)
    angles = quaternion_angles(block[:, :, None, :], block[:, None, :, :])  # (n, w, w)
    sums = np.where(valid[:, None, :], angles, 0.0).sum(axis=2)
    sums[~valid] = np.inf
    medoid = idx[np.arange(n), np.argmin(sums, axis=1)]
    dev = quaternion_angles(q, q[medoid])
    inliers: np.ndarray = dev <= max_deviation_rad
    return inliers


def position_inliers(
    positions: np.ndarray, half_window: int = 3, k_sigma: float = 5.0, floor_m: float = 0.01
) -> np.ndarray:
    """Reject position spikes: samples farther than ``max(k_sigma*sigma, floor_m)`` from the running median.

    Args:
        positions: (n,3) in time order [m].
        half_window: half-width of the running median [samples].
        k_sigma: threshold in robust standard deviations of the residual [-].
        floor_m: smallest threshold [m], so that a noise-free track keeps its samples.

    Returns:
        (n,) bool, True for inliers.
    """
    if len(positions) < 2 * half_window + 1:
        return np.ones(len(positions), dtype=bool)
    med = median_filter(positions, size=(2 * half_window + 1, 1), mode="nearest")
    resid = np.linalg.norm(positions - med, axis=1)
    sigma = 1.4826 * float(np.median(resid))
    inliers: np.ndarray = resid <= max(k_sigma * sigma, floor_m)
    return inliers


@dataclass(frozen=True)
class MotionLimits:
    """What a human hand can do between two detections, for :func:`continuity_track`.

    Fields:
        max_speed_m_s: largest speed of a hand [m/s].
        jitter_m: the tracker's position noise allowed on top of it [m].
        max_turn_rate_deg_s: largest rotation rate of a hand [deg/s].
        turn_jitter_deg: the tracker's orientation noise allowed on top of it [deg].
        max_gap_s: longest stretch of missing time that may be bridged [s].
        frame_period_s: the recording's frame period, the time between neighbouring frames [s].
    """

    max_speed_m_s: float
    jitter_m: float
    max_turn_rate_deg_s: float
    turn_jitter_deg: float
    max_gap_s: float
    frame_period_s: float


HALF_TURNS = Rotation.from_euler("xyz", [[0, 0, 0], [np.pi, 0, 0], [0, np.pi, 0], [0, 0, np.pi]])
"""The identity and the half turns about a hand frame's own x, y and z axes. A tracker that gets
the signs of two of the frame's axes wrong (the palm normal under the wrong handedness, a
finger direction reversed) reports the true orientation times one of them; as a group, the
product of two is the index XOR of theirs ([I, X, Y, Z] = 0, 1, 2, 3)."""


class Track(NamedTuple):
    """Result of :func:`continuity_track`: which samples are on the track, and the index into
    :data:`HALF_TURNS` that corrects each one's orientation (0: as recorded)."""

    keep: np.ndarray
    turns: np.ndarray


def continuity_track(
    times: np.ndarray, positions: np.ndarray, rotations: Rotation, limits: MotionLimits
) -> Track:
    """The longest physically possible track through a hand's samples.

    Each sample's orientation is taken as recorded or times one of :data:`HALF_TURNS` (axis
    signs the tracker got wrong). Two samples may follow each other in the track when the hand
    could have moved and turned between them (``|dp| <= max_speed * dt + jitter``, ``angle <=
    max_turn_rate * dt + turn_jitter``) and at most ``max_gap_s`` of time lies between them
    beyond one frame period: a longer gap is not bridged. The track with the most samples is
    found exactly by dynamic programming over (sample, correction) states; ties go to the least
    bridged time plus turning. A track corrected by any one half turn throughout is as
    continuous as the track itself: of those four, the one leaving the most samples as recorded
    wins (most frames are computed right). Samples off the track are a second object the
    tracker jumped to, spikes, or islands beyond an unbridged gap.

    Args:
        times: (n,) strictly increasing [s].
        positions: (n,3) [m].
        rotations: n orientations.
    """
    n, k = len(times), len(HALF_TURNS)
    if n == 0:
        return Track(np.zeros(0, dtype=bool), np.zeros(0, dtype=np.int64))
    period = limits.frame_period_s
    hyp = np.stack([(rotations * h).as_quat() for h in HALF_TURNS], axis=1)  # (n,k,4)
    turn_rate, turn_jitter = np.deg2rad(limits.max_turn_rate_deg_s), np.deg2rad(limits.turn_jitter_deg)
    count = np.ones((n, k), dtype=np.int64)
    cost = np.zeros((n, k))  # bridged time [s] plus turning [rad] of the best track ending here
    back = np.full((n, k, 2), -1, dtype=np.int64)  # (previous sample, its correction)
    big = 1e6
    for i in range(1, n):
        lo = int(np.searchsorted(times, times[i] - period - limits.max_gap_s - 1e-6, side="left"))
        if lo >= i:
            continue
        dt = times[i] - times[lo:i]  # (w,)
        moved = np.linalg.norm(positions[lo:i] - positions[i], axis=1)
        turn = quaternion_angles(hyp[lo:i, :, None, :], hyp[i][None, None, :, :])  # (w, previous, this)
        ok = (moved <= limits.max_speed_m_s * dt + limits.jitter_m)[:, None, None] & (
            turn <= (turn_rate * dt + turn_jitter)[:, None, None]
        )
        score = np.where(
            ok, count[lo:i, :, None] * big - (cost[lo:i, :, None] + dt[:, None, None] + turn), -np.inf
        )
        for h in range(k):
            j, hp = np.unravel_index(int(np.argmax(score[:, :, h])), (i - lo, k))
            if np.isfinite(score[j, hp, h]):
                count[i, h] = count[lo + j, hp] + 1
                cost[i, h] = cost[lo + j, hp] + dt[j] + turn[j, hp, h]
                back[i, h] = (lo + j, hp)
    end, state = np.unravel_index(int(np.argmax(count * big - cost)), (n, k))
    keep, turns = np.zeros(n, dtype=bool), np.zeros(n, dtype=np.int64)
    while end >= 0:
        keep[end], turns[end] = True, state
        end, state = back[end, state]
    on = turns[keep]
    best = max(range(k), key=lambda g: int(np.sum((on ^ g) == 0)))
    turns[keep] = on ^ best
    return Track(keep, turns)


def hand_swaps(
    left: np.ndarray, right: np.ndarray, left_valid: np.ndarray, right_valid: np.ndarray, margin: float = 0.5
) -> np.ndarray:
    """Frames where the tracker put each hand in the other's column: a mask (n,).

    Each hand is followed by continuity from its last seen position; at a frame where both hands
    are seen, the two columns are exchanged when that brings the hands' summed jump below
    ``margin`` times the unexchanged one. The columns name the hands at the first frame seeing both.

    Args:
        left, right: (n,3) the two columns' positions [m] (any value where not valid).
        left_valid, right_valid: (n,) bool, the column holds a detection.
        margin: how much closer the exchanged assignment must be [-].
    """
    n = len(left)
    swapped = np.zeros(n, dtype=bool)
    last: list[np.ndarray | None] = [None, None]
    for i in range(n):
        pl, pr = left[i], right[i]
        if left_valid[i] and right_valid[i] and last[0] is not None and last[1] is not None:
            straight = np.linalg.norm(pl - last[0]) + np.linalg.norm(pr - last[1])
            crossed = np.linalg.norm(pl - last[1]) + np.linalg.norm(pr - last[0])
            if crossed < margin * straight:
                swapped[i] = True
                pl, pr = pr, pl
        if swapped[i] or left_valid[i]:
            last[0] = pl
        if swapped[i] or right_valid[i]:
            last[1] = pr
    return swapped
