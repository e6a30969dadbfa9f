"""Rendering RGB-D frames with PyBullet (only when asked) and back-projecting them to world points."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as p

from binomap_core.sensing.camera import CameraSpec
from binomap_core.sensing.noise import DepthNoise

BACKGROUND = -1
"""Segmentation value of pixels that show no body."""


@dataclass(frozen=True)
class RGBDFrame:
    """One rendered view.

    Fields:
        camera: the camera that took it.
        rgb: (H,W,3) uint8 colour image.
        depth_m: (H,W) float32 depth along the optical axis [m]; 0 where invalid.
        segmentation: (H,W) int32 body id per pixel, :data:`BACKGROUND` where none.
    """

    camera: CameraSpec
    rgb: np.ndarray
    depth_m: np.ndarray
    segmentation: np.ndarray

    def __post_init__(self) -> None:
        shape = (self.camera.intrinsics.height, self.camera.intrinsics.width)
        if self.rgb.shape != (*shape, 3) or self.depth_m.shape != shape or self.segmentation.shape != shape:
            raise ValueError(
                f"frame arrays must be {shape} (rgb with 3 channels) for camera {self.camera.name}"
            )


def render(client_id: int, camera: CameraSpec, noise: DepthNoise | None = None, seed: int = 0) -> RGBDFrame:
    """Render ``camera`` in PyBullet client ``client_id`` with the TinyRenderer (CPU, headless).

    Args:
        noise: an optional depth-noise model applied after conversion to metres.
        seed: seed of the noise [-].
    """
    K = camera.intrinsics
    view = camera.extrinsics.view_matrix()
    proj = K.projection_matrix()
    _, _, rgba, zbuf, seg = p.getCameraImage(
        K.width,
        K.height,
        view.T.ravel().tolist(),
        proj.T.ravel().tolist(),
        renderer=p.ER_TINY_RENDERER,
        physicsClientId=client_id,
    )
    rgb = np.reshape(np.asarray(rgba, dtype=np.uint8), (K.height, K.width, 4))[:, :, :3]
    z = np.reshape(np.asarray(zbuf, dtype=np.float64), (K.height, K.width))
    depth = np.where(z < 1.0, K.depth_to_metres(z), 0.0)
    segmentation = np.reshape(np.asarray(seg, dtype=np.int64), (K.height, K.width))
    segmentation = np.where(segmentation < 0, BACKGROUND, segmentation & ((1 << 24) - 1)).astype(np.int32)
    depth_m = noise.apply(depth, seed) if noise is not None else depth.astype(np.float32)
    return RGBDFrame(camera, np.ascontiguousarray(rgb), depth_m, segmentation)


def render_all(
    client_id: int, cameras: Sequence[CameraSpec], noise: DepthNoise | None = None, seed: int = 0
) -> list[RGBDFrame]:
    """Render every camera; camera i's noise uses seed ``seed + i``."""
    return [render(client_id, cam, noise, seed + i) for i, cam in enumerate(cameras)]


@dataclass(frozen=True)
class PixelCloud:
    """World points (N,3) [m] and the (row, column) pixels (N,2) they came from."""

    points: np.ndarray
    pixels: np.ndarray


def back_project(depth_m: np.ndarray, camera: CameraSpec, mask: np.ndarray | None = None) -> PixelCloud:
    """World-frame points [m] of the valid (> 0) depth pixels of ``mask`` (all pixels if None).

    PyBullet's TinyRenderer samples pixel (row, col) at column ``col`` and OpenGL row ``H - 1 - row``
    (integer positions, measured on a face of known size); the rays here follow the same convention.
    """
    K = camera.intrinsics
    valid = depth_m > 0.0
    if mask is not None:
        valid &= mask
    rows, cols = np.nonzero(valid)
    z = depth_m[rows, cols].astype(np.float64)
    x = (cols - K.cx) / K.fx * z
    y = (K.cy - 1.0 - rows) / K.fy * z
    cam = np.column_stack([x, y, -z, np.ones_like(z)])
    world = (camera.extrinsics.camera_to_world() @ cam.T).T[:, :3]
    return PixelCloud(world, np.column_stack([rows, cols]))
