"""The PyBullet backend: isolated clients, deterministic reset, execution log, contact peaks."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pybullet_data
import pytest

from binomap_adapters.robots.dual_xarm6 import DualXarm6
from binomap_adapters.sim.backend import SimBackend
from binomap_core import plugins
from binomap_core.errors import SimulationError
from binomap_core.models import ARMS, Arm, ArmJoints, JointTrajectory, Pose
from binomap_core.robot.description import Embodiment, FingerPads

ROBOTS = ("dual_panda", "dual_xarm6")


def _hold_trajectory(robot_name: str, delta: float) -> JointTrajectory:
    emb = plugins.get("robot", robot_name).embodiment
    t = np.linspace(0.0, 0.5, 51)
    arms = {}
    for arm in ("left", "right"):
        spec = emb.arms[arm]
        q = spec.home + delta * np.sin(np.pi * t / 0.5)[:, None]
        arms[arm] = ArmJoints(
            joint_names=list(spec.joint_names),
            positions=q,
            velocities=np.gradient(q, t, axis=0),
            accelerations=np.zeros_like(q),
        )
    return JointTrajectory(times=t, arms=arms, robot=robot_name)


@pytest.mark.parametrize("name", ROBOTS)
def test_two_backends_do_not_interfere_and_reset_is_deterministic(name: str) -> None:
    robot = plugins.get("robot", name)
    a, b = SimBackend(robot), SimBackend(robot)
    try:
        assert a.client._client != b.client._client
        log1 = a.execute(_hold_trajectory(name, 0.05))
        assert np.allclose(b.joint_positions("left"), robot.embodiment.arms["left"].home)
        a.reset(seed=1)
        log2 = a.execute(_hold_trajectory(name, 0.05))
        assert np.array_equal(log1.joint_positions["left"], log2.joint_positions["left"])
        assert log1.max_tracking_error_rad() < 0.05
        assert log1.tcp_poses["right"].shape == (51, 7)
        end = log1.tcp_poses["right"][-1]
        assert np.allclose(end[:3], a.tcp_pose("right").position, atol=1e-6)
        assert abs(abs(float(end[3:] @ a.tcp_pose("right").quaternion)) - 1.0) < 1e-6
        assert not any("arm" in c.body_a and "arm" in c.body_b for c in log1.contacts), "arms touched"
    finally:
        a.close()
        b.close()


def test_contact_peak_force_is_recorded_every_step() -> None:
    robot = plugins.get("robot", "dual_panda")
    sim = SimBackend(robot)
    try:
        top = robot.embodiment.table.top_height_m
        cube = sim.add_urdf(
            f"{pybullet_data.getDataPath()}/cube_small.urdf",
            Pose(position=np.array([0.0, 0.0, top + 0.05]), quaternion=np.array([0.0, 0.0, 0.0, 1.0])),
            label="cube",
        )
        mass = sim.client.getDynamicsInfo(cube, -1)[0]
        log = sim.execute(_hold_trajectory("dual_panda", 0.0))
        rec = {(c.body_a, c.body_b): c for c in log.contacts}[("cube", "table")]
        # Dropped 2.5 cm: the impact peak exceeds the weight; the first touch is after ~70 ms of fall.
        assert rec.peak_normal_force_n > 2.0 * mass * 9.81
        assert 0.05 < rec.first_contact_s < 0.1
    finally:
        sim.close()


def test_gripper_opening_moves_the_jaws() -> None:
    robot = plugins.get("robot", "dual_xarm6")
    sim = SimBackend(robot)
    try:
        sim.set_gripper("left", 1.0)
        sim.step(240)
        joint = sim._grip["left"][0]
        assert sim.client.getJointState(sim.robots["left"], joint)[0] < 0.2
    finally:
        sim.close()


def test_the_closed_xarm_gripper_rests_inside_its_joint_limits() -> None:
    # Resting on a limit keeps Bullet's joint-limit constraint active at every step (the idle
    # dual_xarm6 world stepped 24 % slower with its closed targets on the URDF's upper limit).
    robot = plugins.get("robot", "dual_xarm6")
    sim = SimBackend(robot)
    try:
        sim.step(240)
        c, body = sim.client, sim.robots["left"]
        for joint in sim._grip["left"]:
            upper = c.getJointInfo(body, joint)[9]
            assert c.getJointState(body, joint)[0] < upper - 5e-4
    finally:
        sim.close()


def _friction(sim: SimBackend, arm: Arm, link_name: str) -> tuple[float, float]:
    c, body = sim.client, sim.robots[arm]
    link = next(j for j in range(c.getNumJoints(body)) if c.getJointInfo(body, j)[12].decode() == link_name)
    info = c.getDynamicsInfo(body, link)
    return float(info[1]), float(info[7])


def test_declared_finger_pads_set_the_fingers_friction_after_every_reset() -> None:
    robot = plugins.get("robot", "dual_xarm6")
    pads = robot.embodiment.arms["left"].finger_pads
    assert pads is not None
    sim = SimBackend(robot)
    try:
        for seed in (0, 1):
            sim.reset(seed)
            for arm in ARMS:
                for link in pads.links:
                    lateral, spinning = _friction(sim, arm, link)
                    assert lateral == pytest.approx(pads.lateral_friction)
                    assert spinning == pytest.approx(pads.spinning_friction)
                assert _friction(sim, arm, "link6")[0] == pytest.approx(0.5), "only the pads change"
    finally:
        sim.close()


def test_finger_pads_on_a_link_the_urdf_lacks_are_refused() -> None:
    class Padded(DualXarm6):
        def build_embodiment(self) -> Embodiment:
            emb = super().build_embodiment()
            arm = replace(emb.arms["left"], finger_pads=FingerPads(("no_such_link",), 1.0))
            return replace(emb, arms={"left": arm, "right": emb.arms["right"]})

    with pytest.raises(SimulationError, match="no_such_link"):
        SimBackend(Padded())


@pytest.mark.parametrize(
    ("links", "lateral", "spinning"),
    [((), 1.0, 0.0), (("a", "a"), 1.0, 0.0), (("a",), 0.0, 0.0), (("a",), 1.0, -0.1)],
)
def test_finger_pads_are_validated(links: tuple[str, ...], lateral: float, spinning: float) -> None:
    with pytest.raises(ValueError, match="finger pad"):
        FingerPads(links, lateral, spinning)
