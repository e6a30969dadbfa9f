"""Algorithm 1 (approximation of the 3D hand pose) and its inverse, a canonical 21-joint hand.

Joint order is OpenPose/MediaPipe: wrist 0, thumb tip 4, index tip 8, middle tip 12, ring tip 16,
pinky tip 20. The hand frame's columns are [v_x v_y v_z]: v_y points from the wrist along the
index and ring fingers, v_z is the normal of the index-wrist-ring plane, v_x = v_y x v_z.
"""

from __future__ import annotations

import numpy as np

WRIST, THUMB_TIP, INDEX_TIP, MIDDLE_TIP, RING_TIP, PINKY_TIP = 0, 4, 8, 12, 16, 20
EPS = 1e-8
"""Algorithm 1's guard against division by zero [-]."""


def contact_point(joints: np.ndarray) -> np.ndarray:
    """The thumb-tip/index-tip midpoint of joints (...,21,D) -> (...,D), in the joints' units."""
    return 0.5 * (joints[..., THUMB_TIP, :] + joints[..., INDEX_TIP, :])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / (np.linalg.norm(v, axis=-1, keepdims=True) + EPS)


def hand_rotation(joints: np.ndarray, left: np.ndarray | bool) -> np.ndarray:
    """Algorithm 1: the hand frames of joints (...,21,3) -> rotation matrices (...,3,3).

    v_z is negated for a left hand (a mirror image), so that every frame is a proper rotation
    whose axes mean the same for both hands.

    Args:
        joints: 3D joints [any length unit; the result is scale-free].
        left: True for a left hand; a bool array broadcast over the leading dimensions.
    """
    l_iw = joints[..., INDEX_TIP, :] - joints[..., WRIST, :]
    l_rw = joints[..., RING_TIP, :] - joints[..., WRIST, :]
    v_z = _unit(np.cross(l_iw, l_rw))
    sign = np.where(np.asarray(left, dtype=bool), -1.0, 1.0)[..., None]
    v_z = v_z * sign
    v_y = _unit(0.5 * (l_iw + l_rw))
    v_x = np.cross(v_y, v_z)
    return np.stack([v_x, v_y, v_z], axis=-1)


def canonical_hand_joints(
    rotation: np.ndarray, contact: np.ndarray, left: bool, scale: float = 1.0, pinch_gap_m: float = 0.02
) -> np.ndarray:
    """A plausible 21-joint hand whose Algorithm 1 frame is ``rotation`` and contact point ``contact``.

    Args:
        rotation: (3,3) the hand frame [v_x v_y v_z] in the output frame.
        contact: (3,) the thumb/index midpoint [m].
        left: a left hand (its index finger lies on the -v_x side).
        scale: hand size relative to an adult hand of 19 cm [-].
        pinch_gap_m: distance between the thumb tip and the index tip [m].

    Returns:
        (21,3) joints [m].
    """
    if scale <= 0.0 or pinch_gap_m < 0.0:
        raise ValueError("scale must be positive and pinch_gap_m non-negative")
    side = -1.0 if left else 1.0
    # Fingertips relative to the wrist in the hand frame (x across the palm, y along it) [m]:
    # index and ring tips are symmetric about v_y so that Algorithm 1 returns v_y exactly.
    tips = scale * np.array(
        [
            [side * 0.035, 0.150, 0.0],  # index
            [side * 0.010, 0.165, 0.0],  # middle
            [-side * 0.035, 0.140, 0.0],  # ring
            [-side * 0.055, 0.115, 0.0],  # pinky
        ]
    )
    tips[2, 0] = -tips[0, 0]  # keep index and ring symmetric about v_y
    index_tip = tips[0]
    thumb_tip = index_tip + np.array([side * 0.5, 0.0, -1.0]) / np.sqrt(1.25) * pinch_gap_m
    bases = scale * np.array(
        [
            [side * 0.025, 0.03, -0.01],
            [side * 0.030, 0.08, 0.0],
            [0.005 * side, 0.085, 0.0],
            [-side * 0.020, 0.080, 0.0],
            [-side * 0.040, 0.070, 0.0],
        ]
    )
    local = np.zeros((21, 3))
    for finger, tip in enumerate([thumb_tip, *tips]):
        base = bases[finger]
        for j, frac in enumerate((0.0, 0.45, 0.75, 1.0)):
            bend = np.array([0.0, 0.0, -0.008 * scale * np.sin(np.pi * frac)])
            local[1 + 4 * finger + j] = base + frac * (tip - base) + bend
    local -= 0.5 * (local[THUMB_TIP] + local[INDEX_TIP])
    return np.asarray(contact, dtype=np.float64) + local @ np.asarray(rotation, dtype=np.float64).T
