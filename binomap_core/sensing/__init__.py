"""RGB-D sensing: camera models, PyBullet rendering, depth noise and back-projection."""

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
    "default_cameras",
    "masked_median",
    "render",
    "render_all",
]
