"""Cameras: matrices against PyBullet's, depth conversion, back-projection, seeded noise, median."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from binomap_core.sensing import (
    CameraExtrinsics,
    CameraIntrinsics,
    CameraSpec,
    DepthNoise,
    back_project,
    default_cameras,
    masked_median,
    render,
)


def test_matrices_match_pybullet():
    K = CameraIntrinsics(width=320, height=240, fov_y_deg=50, near_m=0.1, far_m=2.0)
    ref = np.reshape(p.computeProjectionMatrixFOV(50, 320 / 240, 0.1, 2.0), (4, 4)).T
    assert np.allclose(K.projection_matrix(), ref, atol=1e-6)
    E = CameraExtrinsics(eye=[0.3, -0.4, 1.0], target=[0.5, 0.1, 0.7])
    view = np.reshape(p.computeViewMatrix([0.3, -0.4, 1.0], [0.5, 0.1, 0.7], [0, 0, 1]), (4, 4)).T
    assert np.allclose(E.view_matrix(), view, atol=1e-6)
    with pytest.raises(ValueError, match="far_m"):
        CameraIntrinsics(near_m=1.0, far_m=0.5)


def test_default_pair_sits_left_and_right_in_front():
    left, right = default_cameras((0.5, 0.0, 0.8))
    assert left.name == "front_left" and left.extrinsics.eye[1] > 0 > right.extrinsics.eye[1]
    assert left.extrinsics.eye[0] < 0.5 and (left.intrinsics.width, left.intrinsics.height) == (640, 480)


@pytest.fixture(scope="module")
def cube_frame():
    cid = p.connect(p.DIRECT)
    half = [0.05, 0.05, 0.05]
    body = p.createMultiBody(
        0,
        p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid),
        p.createVisualShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid),
        [0, 0, 0],
        physicsClientId=cid,
    )
    cam = CameraSpec(
        name="top",
        intrinsics=CameraIntrinsics(width=320, height=240),
        extrinsics=CameraExtrinsics(eye=[0, 0, 0.6], target=[0, 0, 0], up=[0, 1, 0]),
    )
    frame = render(cid, cam)
    p.disconnect(cid)
    return frame, body


def test_depth_and_back_projection_are_metric(cube_frame):
    frame, body = cube_frame
    mask = frame.segmentation == body
    pts = back_project(frame.depth_m, frame.camera, mask).points
    assert np.allclose(pts[:, 2], 0.05, atol=1e-5)
    px = 0.55 / frame.camera.intrinsics.fy
    assert np.allclose(pts[:, :2].min(axis=0), -0.05, atol=px) and np.allclose(
        pts[:, :2].max(axis=0), 0.05, atol=px
    )
    assert (frame.depth_m[~mask] == 0).all()  # nothing behind the cube: invalid depth


def test_noise_is_seeded_and_median_does_not_leak(cube_frame):
    frame, body = cube_frame
    noise = DepthNoise()
    a, b, c = noise.apply(frame.depth_m, 1), noise.apply(frame.depth_m, 1), noise.apply(frame.depth_m, 2)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    mask = frame.segmentation == body
    valid = (a > 0) & mask
    assert 0.8 < valid.sum() / mask.sum() < 1.0
    filtered = masked_median(a, mask)
    assert (filtered[~mask] == 0).all()
    err_raw = np.abs(a[valid] - frame.depth_m[valid]).mean()
    inner = (filtered > 0) & mask
    err_med = np.abs(filtered[inner] - frame.depth_m[inner]).mean()
    assert err_med < 0.5 * err_raw
