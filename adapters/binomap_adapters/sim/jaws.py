"""Driving a simulated gripper's jaws: to an opening with a force cap, its linkage's passive joints
following their leaders, stepping until the jaws stop."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import pybullet
from pybullet_utils.bullet_client import BulletClient

from binomap_core.robot.description import GripperSpec

STILL_SPEED = 1e-3
"""Joint speed below which the jaws count as still [rad/s or m/s]."""
STILL_S = 0.05
"""How long the jaws must stay still for a gripper command to end [s]."""
TIMEOUT_S = 2.0
"""Longest a gripper command runs [s] (opening fully from closed takes the Panda 0.3 s, the xArm
0.45 s)."""


@dataclass(frozen=True)
class JawCommand:
    """Where the jaws go and how hard they press.

    Fields:
        opening: target opening fraction [-] (0 closed, 1 open).
        force_n: jaw force [N]; each driven joint's force cap is this times the gripper's
            ``effort_per_newton``.
        follower_force: force cap of the passive (mimic) joints [N or N m].
        follower_gain: position gain of the passive joints [-].
    """

    opening: float
    force_n: float
    follower_force: float
    follower_gain: float


def move_jaws(
    client: BulletClient,
    body: int,
    joints: list[int],
    grip: GripperSpec,
    command: JawCommand,
    timestep_s: float,
    step: Callable[[], None],
) -> None:
    """Drive gripper ``joints`` (body ``body``'s joint indices, in ``grip.joint_names`` order) to
    ``command``, calling ``step`` (one physics step) until every gripper joint has been still for
    :data:`STILL_S` or :data:`TIMEOUT_S` has passed. Before each step every passive joint is
    commanded to the opening its leader has reached, so a linkage keeps its shape."""
    targets = grip.targets(command.opening)
    order = {name: i for i, name in enumerate(grip.joint_names)}
    followers = [(order[f], order[lead]) for f, lead in grip.mimic]
    driven = [i for i in range(len(joints)) if i not in {f for f, _ in followers}]
    client.setJointMotorControlArray(
        body,
        [joints[i] for i in driven],
        pybullet.POSITION_CONTROL,
        targetPositions=[float(targets[i]) for i in driven],
        forces=[command.force_n * grip.effort_per_newton] * len(driven),
    )
    span = grip.opened - grip.closed
    still_steps = max(1, round(STILL_S / timestep_s))
    still = 0
    for _ in range(max(1, round(TIMEOUT_S / timestep_s))):
        if followers:
            q = [s[0] for s in client.getJointStates(body, joints)]
            client.setJointMotorControlArray(
                body,
                [joints[f] for f, _ in followers],
                pybullet.POSITION_CONTROL,
                targetPositions=[
                    float(grip.closed[f] + (q[lead] - grip.closed[lead]) / span[lead] * span[f])
                    for f, lead in followers
                ],
                forces=[command.follower_force] * len(followers),
                positionGains=[command.follower_gain] * len(followers),
            )
        step()
        speed = max(abs(s[1]) for s in client.getJointStates(body, joints))
        still = still + 1 if speed < STILL_SPEED else 0
        if still >= still_steps:
            return
