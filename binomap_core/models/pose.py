"""Poses and pose trajectories: positions in metres, quaternions xyzw, times in seconds."""

from __future__ import annotations

import numpy as np
from pydantic import field_validator, model_validator
from scipy.spatial.transform import Rotation

from binomap_core.models.arrays import FloatArray, require_shape
from binomap_core.models.base import FrozenModel

QUATERNION_NORM_TOLERANCE = 1e-6
"""Largest accepted deviation of a quaternion's norm from 1 [-]."""


def check_unit_quaternions(quats: np.ndarray) -> None:
    """Raise ``ValueError`` naming the first row of ``quats`` (N,4) that is not of unit norm."""
    norms = np.linalg.norm(quats, axis=-1)
    bad = np.flatnonzero(np.abs(norms - 1.0) > QUATERNION_NORM_TOLERANCE)
    if bad.size:
        raise ValueError(
            f"index {int(bad[0])}: quaternion norm is {norms.flat[bad[0]]:.6g}, expected 1 (xyzw)"
        )


def make_sign_continuous(quats: np.ndarray) -> np.ndarray:
    """Flip quaternions (N,4) so that consecutive ones have a non-negative dot product."""
    out = np.array(quats, dtype=np.float64, copy=True)
    for i in range(1, len(out)):
        if float(np.dot(out[i], out[i - 1])) < 0.0:
            out[i] = -out[i]
    out.setflags(write=False)
    return out


class Pose(FrozenModel):
    """A rigid pose: ``position`` (3,) [m] and ``quaternion`` (4,) xyzw of unit norm."""

    position: FloatArray
    quaternion: FloatArray

    @field_validator("position")
    @classmethod
    def _position_shape(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (3,), "position")
        return v

    @field_validator("quaternion")
    @classmethod
    def _quaternion_unit(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (4,), "quaternion")
        check_unit_quaternions(v[None])
        return v

    @classmethod
    def from_matrix(cls, T: np.ndarray) -> Pose:
        """Build from a 4x4 homogeneous transform."""
        return cls(position=T[:3, 3], quaternion=Rotation.from_matrix(T[:3, :3]).as_quat())

    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous transform of this pose."""
        T = np.eye(4)
        T[:3, :3] = Rotation.from_quat(self.quaternion).as_matrix()
        T[:3, 3] = self.position
        return T


class PoseTrajectory(FrozenModel):
    """A timed sequence of poses of one end effector.

    Fields:
        times: (T,) strictly increasing [s].
        positions: (T,3) [m].
        quaternions: (T,4) xyzw, unit norm; sign flips (q against -q) are made continuous on load.
    """

    times: FloatArray
    positions: FloatArray
    quaternions: FloatArray

    @field_validator("times")
    @classmethod
    def _times_increasing(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (None,), "times")
        if v.size < 2:
            raise ValueError("at least 2 samples are needed")
        bad = np.flatnonzero(np.diff(v) <= 0.0)
        if bad.size:
            i = int(bad[0]) + 1
            raise ValueError(
                f"index {i}: times must be strictly increasing ({float(v[i - 1])!r} then {float(v[i])!r})"
            )
        return v

    @field_validator("positions")
    @classmethod
    def _positions_shape(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (None, 3), "positions")
        return v

    @field_validator("quaternions")
    @classmethod
    def _quaternions_unit(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (None, 4), "quaternions")
        check_unit_quaternions(v)
        return make_sign_continuous(v)

    @model_validator(mode="after")
    def _same_length(self) -> PoseTrajectory:
        n = len(self.times)
        if len(self.positions) != n or len(self.quaternions) != n:
            raise ValueError(
                f"times, positions and quaternions must have the same length "
                f"({n}, {len(self.positions)}, {len(self.quaternions)})"
            )
        return self

    def __len__(self) -> int:
        return len(self.times)

    @property
    def duration(self) -> float:
        """Time from first to last sample [s]."""
        return float(self.times[-1] - self.times[0])

    def rotations(self) -> Rotation:
        """All orientations as one scipy ``Rotation``."""
        return Rotation.from_quat(self.quaternions)

    def with_positions(self, positions: np.ndarray) -> PoseTrajectory:
        """The same times and orientations with ``positions`` (T,3) [m] instead."""
        return PoseTrajectory(times=self.times, positions=positions, quaternions=self.quaternions)

    def matrices(self) -> np.ndarray:
        """(T,4,4) homogeneous transforms."""
        T = np.tile(np.eye(4), (len(self), 1, 1))
        T[:, :3, :3] = self.rotations().as_matrix()
        T[:, :3, 3] = self.positions
        return T

    @classmethod
    def from_matrices(cls, times: np.ndarray, mats: np.ndarray) -> PoseTrajectory:
        """Build from times (T,) [s] and (T,4,4) transforms."""
        return cls(
            times=times, positions=mats[:, :3, 3], quaternions=Rotation.from_matrix(mats[:, :3, :3]).as_quat()
        )
