"""The persistent World: built from a scene file, rebuilt bit for bit, an object held and lifted by
the jaws judged mid-task, perception of the live world."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from binomap_adapters.sim.backend import SimBackend
from binomap_core import plugins
from binomap_core.errors import InputError
from binomap_core.nominal.model import TrialPlacement
from binomap_core.runtime.world import PlacedObject, World, WorldLayout
from binomap_core.scenes.model import PhysicsSettings, SceneFile, load_scene

SCENE = Path(__file__).resolve().parents[1] / "examples" / "scenes" / "default.yaml"
BALL = {"radius": 0.02}
"""A ball small enough for the Panda's jaws (77.8 mm open) [m]."""


def ball_scene() -> SceneFile:
    """The example scene with a small ball where its bowl stands, at the default physics."""
    scene = load_scene(SCENE)
    ball = scene.objects[0].model_copy(
        update={"name": "ball", "category": "ball", "size": BALL, "state": "upright"}
    )
    return scene.model_copy(update={"objects": [ball], "physics": PhysicsSettings()})


@pytest.fixture(scope="module")
def backend() -> Iterator[SimBackend]:
    sim = SimBackend(plugins.get("robot", "dual_panda"), PhysicsSettings())
    yield sim
    sim.close()


def test_a_world_is_built_from_a_scene_and_rebuilt_bit_for_bit(backend: SimBackend) -> None:
    world = World(backend, WorldLayout.from_scene(ball_scene()))
    assert world.names == ("ball",)
    world.settle(0.1, 0.5)
    first = world.pose("ball")
    # the scene's object sits at the region's centre: the task-frame origin on the robot's table
    origin = world.adapter.task_to_world()[:3, 3]
    assert np.linalg.norm(first[:2, 3] - origin[:2]) < 2e-3
    world.reset(0)
    world.settle(0.1, 0.5)
    assert np.array_equal(world.pose("ball"), first)
    status = world.status("ball")
    assert status.released_on_table and status.resting_on("table") and not status.held
    assert abs(status.height_m) < 2e-3, status.height_m
    with pytest.raises(InputError, match="no body 'cup'"):
        world.pose("cup")


def test_an_object_may_not_take_a_label_of_the_robots_world(backend: SimBackend) -> None:
    table = PlacedObject("table", "ball", BALL, "upright", TrialPlacement(0.0, 0.0, 0.0))
    with pytest.raises(InputError, match="'table' is taken"):
        World(backend, WorldLayout.single(table, PhysicsSettings()))


def test_a_ball_squeezed_by_the_jaws_is_held_and_lifted_then_falls_when_released(backend: SimBackend) -> None:
    ball = PlacedObject("ball", "ball", BALL, "upright", TrialPlacement(0.0, 0.0, 0.0))
    world = World(backend, WorldLayout.single(ball, PhysicsSettings()))
    world.settle(0.1, 0.5)
    assert world.status("ball").on_table
    world.close_gripper("left", 0.045)  # just wider than the ball, so the jaws close on it at once
    tcp = backend.tcp_pose("left")
    centre = tcp.position - 0.005 * tcp.matrix()[:3, 2]
    backend.client.resetBasePositionAndOrientation(
        world.spawned("ball").body_id, centre.tolist(), [0, 0, 0, 1]
    )
    grip = world.close_gripper("left", force_n=20.0)
    assert grip.blocked and grip.width_m == pytest.approx(0.04, abs=2e-3)
    backend.step(60)
    state = world.state()
    status = state.status("ball")
    assert status.touching_arms == ("left",) and status.held and status.lifted
    assert status.height_m > 0.2 and not status.on_table
    assert state.gripper_widths_m["left"] == pytest.approx(grip.width_m, abs=1e-3)
    world.open_gripper("left")
    world.settle(0.2, 3.0)
    assert world.status("ball").released_on_table


def test_the_world_perceives_its_object_in_the_task_frame(backend: SimBackend) -> None:
    world = World(backend, WorldLayout.from_scene(ball_scene()))
    world.settle(0.1, 0.5)
    seen = world.perceive("ball")
    T_task = np.linalg.inv(seen.T_world_task) @ world.pose("ball")
    lo, hi = seen.cloud.min(axis=0), seen.cloud.max(axis=0)
    assert seen.name == "ball" and len(seen.cloud) > 100
    assert np.linalg.norm(0.5 * (lo + hi)[:2] - T_task[:2, 3]) < 0.005
    assert hi[2] == pytest.approx(2 * BALL["radius"], abs=0.003)


def test_an_object_hidden_behind_the_arms_is_reported_so(backend: SimBackend) -> None:
    """A camera looking at the ball through the left hand sees only the hand: the error says the arms
    are in the way; the default cameras see the ball."""
    from binomap_core.errors import PerceptionError
    from binomap_core.sensing.camera import CameraExtrinsics, CameraSpec

    probe = World(backend, WorldLayout.from_scene(ball_scene()))
    probe.settle(0.1, 0.5)
    T_task_world = np.linalg.inv(probe.adapter.task_to_world())
    ball = probe.pose("ball")[:3, 3]
    tcp = backend.tcp_pose("left")
    hand = tcp.position - 0.06 * tcp.matrix()[:3, 2]  # 6 cm up the approach axis: in the hand
    eye = hand + 0.25 * (hand - ball) / np.linalg.norm(hand - ball)
    to_task = lambda p: T_task_world[:3, :3] @ p + T_task_world[:3, 3]  # noqa: E731
    camera = CameraSpec(
        name="through_the_hand", extrinsics=CameraExtrinsics(eye=to_task(eye), target=to_task(ball))
    )
    layout = WorldLayout.from_scene(ball_scene())
    world = World(backend, WorldLayout(layout.physics, layout.objects, (camera,)))
    world.settle(0.1, 0.5)
    with pytest.raises(PerceptionError, match="arms stand between it and every camera"):
        world.perceive("ball")


def test_a_camera_projects_a_point_to_its_pixel() -> None:
    from binomap_core.sensing.camera import CameraExtrinsics, CameraSpec

    camera = CameraSpec(
        name="c", extrinsics=CameraExtrinsics(eye=np.array([1.0, 0.0, 0.5]), target=np.zeros(3))
    )
    K = camera.intrinsics
    assert camera.pixel(np.zeros(3)) == (K.height // 2, K.width // 2)
    assert camera.pixel(np.array([2.0, 0.0, 1.0])) is None  # behind the camera
    assert camera.pixel(np.array([0.0, 5.0, 0.0])) is None  # far outside the image
    row, col = camera.pixel(np.array([0.0, 0.0, 0.1]))  # higher up: a row nearer the top
    assert row < K.height // 2 and col == K.width // 2
