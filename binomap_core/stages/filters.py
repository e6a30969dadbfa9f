"""Outlier rejection shared by stage 1 and the real-data import: orientation flips and jumps,
position spikes. Every function returns masks; nothing is smoothed here.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.ndimage import median_filter
from scipy.spatial.transform import Rotation

FLIP = Rotation.from_euler("y", np.pi)
"""A hand-frame orientation computed with the wrong handedness is the true one times this
(a half turn about v_y: v_x and v_z both change sign)."""


def quaternion_angles(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Geodesic angles between unit quaternions qa (...,4) and qb (...,4) [rad]."""
    dots = np.abs(np.sum(qa * qb, axis=-1))
    return 2.0 * np.arccos(np.clip(dots, 0.0, 1.0))


class FlipChoice(NamedTuple):
    """Result of :func:`resolve_flips`: the corrected orientations and which frames were turned."""

    rotations: Rotation
    flipped: np.ndarray


def resolve_flips(rotations: Rotation, votes: np.ndarray) -> FlipChoice:
    """Undo handedness flips: per frame choose R or R*FLIP so that the sequence is continuous.

    The most continuous choice is found exactly by dynamic programming over the two hypotheses
    per frame. Continuity alone cannot tell the whole sequence from its flipped twin, so the twin
    that agrees with more ``votes`` wins.

    Args:
        rotations: n orientations in time order.
        votes: (n,) +1 where the frame is believed unflipped, -1 flipped, 0 unknown.
    """
    q0 = rotations.as_quat()
    q1 = (rotations * FLIP).as_quat()
    hyp = np.stack([q0, q1], axis=1)  # (n,2,4)
    n = len(q0)
    cost = np.zeros(2)
    back = np.zeros((n, 2), dtype=np.int64)
    for i in range(1, n):
        step = quaternion_angles(hyp[i - 1][:, None, :], hyp[i][None, :, :])  # (prev, cur)
        total = cost[:, None] + step
        back[i] = np.argmin(total, axis=0)
        cost = total[back[i], [0, 1]]
    state = np.zeros(n, dtype=np.int64)
    state[-1] = int(np.argmin(cost))
    for i in range(n - 1, 0, -1):
        state[i - 1] = back[i, state[i]]
    agree = np.sum(np.where(state == 0, votes, -votes))
    if agree < 0:
        state = 1 - state
    flipped = state.astype(bool)
    quats = np.where(flipped[:, None], q1, q0)
    return FlipChoice(Rotation.from_quat(quats), flipped)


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
