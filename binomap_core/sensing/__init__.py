"""RGB-D sensing: camera models, PyBullet rendering, depth noise and back-projection, and PyBullet
clients without native prints (:mod:`binomap_core.sensing.bullet`, imported first so that the
renderer's ``import pybullet`` is silent)."""

from binomap_core.sensing.bullet import bullet_client
from binomap_core.sensing.camera import CameraExtrinsics, CameraIntrinsics, CameraSpec, default_cameras
from binomap_core.sensing.noise import DepthNoise, masked_median
from binomap_core.sensing.render import BACKGROUND, PixelCloud, RGBDFrame, back_project, render, render_all

__all__ = [
    "BACKGROUND",
    "CameraExtrinsics",
    "CameraIntrinsics",
    "CameraSpec",
    "DepthNoise",
    "PixelCloud",
    "RGBDFrame",
    "back_project",
    "bullet_client",
    "default_cameras",
    "masked_median",
    "render",
    "render_all",
]
