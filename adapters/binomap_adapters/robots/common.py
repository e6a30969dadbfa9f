"""Helpers shared by the built-in embodiments."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet_data
from scipy.spatial.transform import Rotation

from binomap_core.models import Pose


def data_path(relative: str) -> str:
    """Absolute path of a file shipped in ``pybullet_data``."""
    path = Path(pybullet_data.getDataPath()) / relative
    if not path.is_file():
        raise FileNotFoundError(f"{path}: not found in pybullet_data")
    return str(path)


def yaw_pose(x: float, y: float, z: float, yaw_rad: float) -> Pose:
    """A pose at (x, y, z) [m] rotated by ``yaw_rad`` about world z [rad]."""
    return Pose(position=np.array([x, y, z]), quaternion=Rotation.from_euler("z", yaw_rad).as_quat())


def translation(z: float) -> np.ndarray:
    """A 4x4 translation along z by ``z`` [m]."""
    T = np.eye(4)
    T[2, 3] = z
    return T
