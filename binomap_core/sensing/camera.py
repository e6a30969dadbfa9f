"""Pinhole RGB-D camera models: intrinsics, extrinsics (look-at) and the OpenGL matrices PyBullet uses."""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field, field_validator, model_validator

from binomap_core.models.arrays import FloatArray, require_shape
from binomap_core.models.base import FrozenModel


class CameraIntrinsics(FrozenModel):
    """Image size [px], vertical field of view [deg] and clip planes [m] of a pinhole camera."""

    width: int = Field(default=640, ge=16, le=4096)
    height: int = Field(default=480, ge=16, le=4096)
    fov_y_deg: float = Field(default=45.0, gt=1.0, lt=170.0)
    near_m: float = Field(default=0.05, gt=0.0)
    far_m: float = Field(default=3.0, gt=0.0)

    @model_validator(mode="after")
    def _clip(self) -> CameraIntrinsics:
        if self.far_m <= self.near_m:
            raise ValueError("far_m must exceed near_m")
        return self

    @property
    def fy(self) -> float:
        """Focal length along rows [px]."""
        return 0.5 * self.height / math.tan(math.radians(0.5 * self.fov_y_deg))

    @property
    def fx(self) -> float:
        """Focal length along columns [px] (square pixels)."""
        return self.fy

    @property
    def cx(self) -> float:
        """Principal point column [px] (the image centre)."""
        return 0.5 * self.width

    @property
    def cy(self) -> float:
        """Principal point row [px]."""
        return 0.5 * self.height

    def projection_matrix(self) -> np.ndarray:
        """The 4x4 OpenGL projection matrix (as ``pybullet.computeProjectionMatrixFOV``)."""
        f = 1.0 / math.tan(math.radians(0.5 * self.fov_y_deg))
        n, fa = self.near_m, self.far_m
        aspect = self.width / self.height
        return np.array(
            [
                [f / aspect, 0.0, 0.0, 0.0],
                [0.0, f, 0.0, 0.0],
                [0.0, 0.0, (fa + n) / (n - fa), 2.0 * fa * n / (n - fa)],
                [0.0, 0.0, -1.0, 0.0],
            ]
        )

    def depth_to_metres(self, zbuffer: np.ndarray) -> np.ndarray:
        """Linear depth along the optical axis [m] from PyBullet's [0, 1] z-buffer."""
        n, fa = self.near_m, self.far_m
        return np.asarray(fa * n / (fa - (fa - n) * zbuffer))


class CameraExtrinsics(FrozenModel):
    """Where the camera is: ``eye`` and ``target`` in the world [m], and the world ``up`` hint [-]."""

    eye: FloatArray
    target: FloatArray
    up: FloatArray = Field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))

    @field_validator("eye", "target", "up")
    @classmethod
    def _vec3(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (3,), "vector")
        return v

    @model_validator(mode="after")
    def _non_degenerate(self) -> CameraExtrinsics:
        forward = self.target - self.eye
        if np.linalg.norm(forward) < 1e-6:
            raise ValueError("eye and target must differ")
        if np.linalg.norm(np.cross(forward, self.up)) < 1e-6 * np.linalg.norm(forward):
            raise ValueError("up must not be parallel to the viewing direction")
        return self

    def camera_to_world(self) -> np.ndarray:
        """4x4 pose of the OpenGL camera frame (x right, y up, looking along -z) in the world [m]."""
        back = self.eye - self.target
        back = back / np.linalg.norm(back)
        right = np.cross(self.up, back)
        right /= np.linalg.norm(right)
        T = np.eye(4)
        T[:3, :3] = np.column_stack([right, np.cross(back, right), back])
        T[:3, 3] = self.eye
        return T

    def view_matrix(self) -> np.ndarray:
        """The 4x4 world-to-camera OpenGL view matrix."""
        return np.asarray(np.linalg.inv(self.camera_to_world()))


class CameraSpec(FrozenModel):
    """A named camera: intrinsics and extrinsics."""

    name: str = Field(min_length=1)
    intrinsics: CameraIntrinsics = Field(default_factory=CameraIntrinsics)
    extrinsics: CameraExtrinsics

    def pixel(self, point_m: np.ndarray) -> tuple[int, int] | None:
        """The (row, column) pixel that world point ``point_m`` (3,) [m] falls on, or None when it
        lies behind the camera, nearer than its near plane or outside the image."""
        K = self.intrinsics
        clip = K.projection_matrix() @ self.extrinsics.view_matrix() @ np.append(point_m, 1.0)
        if clip[3] <= K.near_m:
            return None
        x, y = clip[0] / clip[3], clip[1] / clip[3]
        row, col = int((1.0 - y) * 0.5 * K.height), int((x + 1.0) * 0.5 * K.width)
        return (row, col) if 0 <= row < K.height and 0 <= col < K.width else None


DEFAULT_DISTANCE_M = 0.65
DEFAULT_ELEVATION_DEG = 35.0
DEFAULT_AZIMUTH_DEG = 75.0


def default_cameras(
    target: np.ndarray | tuple[float, float, float],
    distance_m: float = DEFAULT_DISTANCE_M,
    elevation_deg: float = DEFAULT_ELEVATION_DEG,
    azimuth_deg: float = DEFAULT_AZIMUTH_DEG,
    intrinsics: CameraIntrinsics | None = None,
) -> tuple[CameraSpec, CameraSpec]:
    """The default pair, ``front_left`` and ``front_right``, looking at ``target`` [m].

    Each sits ``distance_m`` [m] away, ``elevation_deg`` above the horizon and ``azimuth_deg`` from the
    demonstrator's side (-x) towards +y or -y [deg]: mostly beside the object, so that together they
    see both ends of the inter-arm (y) extent face-on and the back of the rim from above.
    """
    t = np.asarray(target, dtype=float)
    el, az = math.radians(elevation_deg), math.radians(azimuth_deg)
    cams = []
    for name, sign in (("front_left", 1.0), ("front_right", -1.0)):
        offset = distance_m * np.array(
            [-math.cos(el) * math.cos(az), sign * math.cos(el) * math.sin(az), math.sin(el)]
        )
        cams.append(
            CameraSpec(
                name=name,
                intrinsics=intrinsics or CameraIntrinsics(),
                extrinsics=CameraExtrinsics(eye=t + offset, target=t),
            )
        )
    return cams[0], cams[1]
