"""Clearance between the arms: a support hand turned about its contact point, away from the other hand.

On the narrow boxes (tea, small: 8-9 cm wide against the base's 14 cm) the learned and adapted
pivots planned with the wrists 4.5-4.9 mm apart at the top of the arc, and the safety layer's 5 mm
inter-arm gap refused every one of them. The learned support hand leans 4-6 deg towards the primary
(the demonstrator's hand sat turned from the robot's), and its wrist, 10-20 cm behind the contact,
carries that lean into the other arm. Turning the support hand about its TCP keeps the point it
presses where it was and swings its wrist away.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.models import Arm, BimanualPrimitive, PoseTrajectory, other_arm

APPROACH_COLUMN = 1
"""Column of a hand frame's rotation that is its approach axis (Algorithm 1: v_y)."""


def tilt_away(motion: BimanualPrimitive, arm: Arm, angle_rad: float) -> BimanualPrimitive:
    """``motion`` with every pose of ``arm``'s hand turned by ``angle_rad`` [rad] about its TCP, so that
    a point behind the TCP on the approach axis (the wrist) moves away from the other hand.

    "Away" is the horizontal direction from the other hand's TCP to this hand's, averaged over the
    motion. Each pose turns about the axis normal to its approach axis and that direction; the TCP
    positions and the other hand are left exactly as they were.

    Raises:
        ValueError: the hands are not apart horizontally, or a hand points along that direction
            (no turn moves its wrist away).
    """
    poses = motion.arm(arm).matrices()
    others = motion.arm(other_arm(arm)).matrices()
    away = np.mean(poses[:, :3, 3] - others[:, :3, 3], axis=0)
    away[2] = 0.0
    norm = float(np.linalg.norm(away))
    if norm < 1e-6:
        raise ValueError("the hands are not apart horizontally: no direction to turn away in")
    away /= norm
    behind = -poses[:, :3, APPROACH_COLUMN]
    axes = np.cross(behind, away)
    lengths = np.linalg.norm(axes, axis=1)
    if np.any(lengths < 1e-6):
        raise ValueError(f"the {arm} hand points along the direction away from the other hand")
    turns = Rotation.from_rotvec(angle_rad * axes / lengths[:, None]).as_matrix()
    out = poses.copy()
    out[:, :3, :3] = turns @ poses[:, :3, :3]
    return motion.model_copy(update={arm: PoseTrajectory.from_matrices(motion.times, out)})
