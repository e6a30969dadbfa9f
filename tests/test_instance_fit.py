"""The size and placement of a category instance fitted to one rendered view of it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from binomap_core.errors import ConfigError, PerceptionError
from binomap_core.objects import get_category
from binomap_core.perception.instance_fit import FitSettings, ObjectView, fit_instance, yaw_free
from binomap_core.perception.measure import TableWorld
from binomap_core.sensing import CameraExtrinsics, CameraIntrinsics, CameraSpec, render

SIZE = {"thickness": 0.035, "width": 0.15, "height": 0.18}
PLACE = (0.03, -0.02, 0.3)


@pytest.fixture(scope="module")
def box_view() -> ObjectView:
    """A face-down box of a non-base size, turned and off the origin, seen by one camera from the
    demonstrator's side; the view in the task frame (table top at z = 0)."""
    box = get_category("box")
    with TableWorld() as world:
        origin = np.array([*world.table.centre_xy_m, world.table.top_height_m])
        x, y, yaw = PLACE
        body = world.spawn(box, SIZE, (origin[0] + x, origin[1] + y), yaw_rad=yaw, state="face_down").body_id
        eye, target = np.array([-0.45, 0.0, 0.45]), np.array([0.0, 0.0, 0.03])
        camera = CameraSpec(
            name="demo",
            intrinsics=CameraIntrinsics(width=320, height=240, fov_y_deg=55.0),
            extrinsics=CameraExtrinsics(eye=origin + eye, target=origin + target),
        )
        frame = render(world.client_id, camera)
    task_camera = camera.model_copy(update={"extrinsics": CameraExtrinsics(eye=eye, target=target)})
    occluded = np.zeros(frame.depth_m.shape, dtype=bool)
    return ObjectView.from_frame(task_camera, frame.depth_m, frame.segmentation == body, occluded)


def test_the_fit_recovers_size_and_placement(box_view: ObjectView) -> None:
    est = fit_instance(get_category("box"), "face_down", [box_view])
    errors = {k: abs(est.size[k] - v) for k, v in SIZE.items()}
    assert max(errors.values()) < 0.004, errors
    # a face-down box looks the same turned by pi about its centre: compare where its middle is
    centre = np.array([est.placement.x, est.placement.y]) + 0.5 * est.size["height"] * np.array(
        [math.cos(est.placement.yaw), math.sin(est.placement.yaw)]
    )
    truth = np.array(PLACE[:2]) + 0.5 * SIZE["height"] * np.array([math.cos(PLACE[2]), math.sin(PLACE[2])])
    assert np.linalg.norm(centre - truth) < 0.004
    turn = (est.placement.yaw - PLACE[2] + 0.5 * math.pi) % math.pi - 0.5 * math.pi
    assert abs(turn) < math.radians(2.0)
    assert est.depth_rms_m < 0.003


def test_which_yaws_matter() -> None:
    assert not yaw_free(get_category("bowl"), "inverted")  # a body of revolution standing on its axis
    assert yaw_free(get_category("cup"), "toppled")  # lying, its axis has a direction
    assert yaw_free(get_category("basket"), "upright")  # a yawed category


def test_bad_fit_input() -> None:
    with pytest.raises(ConfigError):
        FitSettings(truncation_m=0.0)
    with pytest.raises(PerceptionError, match="no view"):
        fit_instance(get_category("box"), "face_down", [])
