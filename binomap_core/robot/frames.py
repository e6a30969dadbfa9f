"""The task-frame mapping: task frame -> robot world, and Algorithm 1's hand frame -> TCP.

The task frame is object-centred: origin at the base object's centroid projected onto the table,
x forward (away from the demonstrator), y left, z up. The hand frame has columns
[v_x v_y v_z]; by default v_y is the approach axis (TCP z) and v_x the closing axis (TCP y).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from binomap_core.errors import ConfigError

HAND_TO_TCP_DEFAULT = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
"""Columns are the TCP axes in the hand frame: x_tcp = v_z, y_tcp = v_x (closing), z_tcp = v_y (approach)."""


def rigid(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """A 4x4 transform from a 3x3 rotation and a (3,) translation [m]."""
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = translation
    return T


def invert(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid (…,4,4) transform."""
    R = np.swapaxes(T[..., :3, :3], -1, -2)
    out = np.zeros_like(T)
    out[..., :3, :3] = R
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", R, T[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def _is_rotation(R: np.ndarray) -> bool:
    return bool(np.allclose(R @ R.T, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0.0)


def axis_order(R: np.ndarray) -> str:
    """Where each task axis points in the world, e.g. ``'+x +y +z'`` or ``'+y -x +z'``.

    Only meaningful for axis-aligned mappings; other rotations give ``'oblique'``.
    """
    names = []
    for col in R.T:
        k = int(np.argmax(np.abs(col)))
        if abs(abs(col[k]) - 1.0) > 1e-9:
            return "oblique"
        names.append(("+" if col[k] > 0 else "-") + "xyz"[k])
    return " ".join(names)


@dataclass(frozen=True, eq=False)
class TaskFrameMapping:
    """The fixed transforms between a skill's frames and a robot's world.

    Fields:
        T_world_task: 4x4 pose of the nominal task frame in the robot world [m]; its rotation is
            the axis order (task axes expressed in world axes), its origin lies on the table top.
        R_hand_tcp: 3x3 rotation from Algorithm 1's hand frame to the TCP frame
            (R_world_tcp = R_world_hand @ R_hand_tcp).
    """

    T_world_task: np.ndarray
    R_hand_tcp: np.ndarray = field(default_factory=lambda: HAND_TO_TCP_DEFAULT.copy())

    def __post_init__(self) -> None:
        T = np.array(self.T_world_task, dtype=np.float64)
        R = np.array(self.R_hand_tcp, dtype=np.float64)
        if T.shape != (4, 4) or not _is_rotation(T[:3, :3]) or not np.allclose(T[3], [0, 0, 0, 1]):
            raise ConfigError("T_world_task must be a 4x4 rigid transform (a proper rotation)")
        if R.shape != (3, 3) or not _is_rotation(R):
            raise ConfigError("R_hand_tcp must be a proper 3x3 rotation (not a reflection)")
        T.setflags(write=False)
        R.setflags(write=False)
        object.__setattr__(self, "T_world_task", T)
        object.__setattr__(self, "R_hand_tcp", R)

    @property
    def axis_order(self) -> str:
        """The task axes in world axes, e.g. ``'+y -x +z'``."""
        return axis_order(self.T_world_task[:3, :3])

    def task_to_world(self, T_task_object_origin: np.ndarray | None = None) -> np.ndarray:
        """World pose (4x4) [m] of an object's task frame, given its pose (4x4) relative to the
        nominal task frame (identity if omitted)."""
        if T_task_object_origin is None:
            return np.array(self.T_world_task)
        T = np.asarray(T_task_object_origin, dtype=np.float64)
        if T.shape != (4, 4):
            raise ValueError(f"T_task_object_origin must be 4x4, got {T.shape}")
        out: np.ndarray = self.T_world_task @ T
        return out

    def hand_to_tcp_world(
        self, hand_poses_task: np.ndarray, T_task_object_origin: np.ndarray | None = None
    ) -> np.ndarray:
        """(T,4,4) hand-frame poses in the task frame -> (T,4,4) TCP poses in the world [m]."""
        Tr = np.eye(4)
        Tr[:3, :3] = self.R_hand_tcp
        out: np.ndarray = self.task_to_world(T_task_object_origin) @ np.asarray(hand_poses_task) @ Tr
        return out

    def tcp_world_to_hand(
        self, tcp_poses_world: np.ndarray, T_task_object_origin: np.ndarray | None = None
    ) -> np.ndarray:
        """Inverse of :meth:`hand_to_tcp_world` [m]."""
        Tr = np.eye(4)
        Tr[:3, :3] = self.R_hand_tcp.T
        out: np.ndarray = invert(self.task_to_world(T_task_object_origin)) @ np.asarray(tcp_poses_world) @ Tr
        return out
