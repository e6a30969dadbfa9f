"""The PyBullet backend: isolated clients, deterministic reset, execution log."""

from __future__ import annotations

import numpy as np
from binomap_adapters.sim.backend import SimBackend

from binomap_core import plugins
from binomap_core.models import ArmJoints, JointTrajectory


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


def test_two_backends_do_not_interfere_and_reset_is_deterministic() -> None:
    robot = plugins.get("robot", "dual_xarm6")
    a, b = SimBackend(robot), SimBackend(robot)
    try:
        assert a.client._client != b.client._client
        log1 = a.execute(_hold_trajectory("dual_xarm6", 0.2))
        assert np.allclose(b.joint_positions("left"), robot.embodiment.arms["left"].home)
        a.reset(seed=1)
        log2 = a.execute(_hold_trajectory("dual_xarm6", 0.2))
        assert np.array_equal(log1.joint_positions["left"], log2.joint_positions["left"])
        assert log1.max_tracking_error_rad() < 0.05
        assert log1.tcp_poses["right"].shape == (51, 7)
    finally:
        a.close()
        b.close()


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
