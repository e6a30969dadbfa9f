"""A basic pre-execution check: do the arms hit each other or the table along a trajectory?

A kinematic PyBullet world (its own DIRECT client, no stepping) holds the two arms and the table;
each checked sample puts the joints there and asks for the closest points.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import pybullet
from binomap_adapters.base import RobotAdapter
from pybullet_utils.bullet_client import BulletClient  # type: ignore[import-untyped]

from binomap_core.errors import UnsafeTrajectory
from binomap_core.models import ARMS, Arm, JointTrajectory


@dataclass(frozen=True)
class CollisionSettings:
    """Settings of :func:`check_collisions`.

    Fields:
        min_clearance_m: smallest allowed distance between an arm and the other arm or the
            table [m]; 0 allows touching, negative values allow that much penetration.
        sample_period_s: time between checked samples (the last sample is always checked) [s].
        check_table: also check each arm against the table.
    """

    min_clearance_m: float = 0.0
    sample_period_s: float = 0.02
    check_table: bool = True

    def __post_init__(self) -> None:
        if not self.sample_period_s > 0.0:
            raise ValueError("sample_period_s must be positive")


@dataclass(frozen=True)
class CollisionReport:
    """What :func:`check_collisions` found on a safe trajectory.

    Fields:
        samples_checked: number of samples checked [-].
        min_arm_arm_distance_m: smallest arm-arm distance seen, capped at the query range [m].
        min_arm_table_distance_m: smallest arm-table distance seen, capped likewise [m].
    """

    samples_checked: int
    min_arm_arm_distance_m: float
    min_arm_table_distance_m: float


QUERY_RANGE_M = 0.05
"""Distances beyond this are not resolved (reported as this value) [m]."""


class CollisionWorld:
    """The two arms of ``adapter`` and its table in a kinematic PyBullet client."""

    def __init__(self, adapter: RobotAdapter) -> None:
        emb = adapter.embodiment
        self.client = BulletClient(connection_mode=pybullet.DIRECT)
        self.bodies: dict[Arm, int] = {}
        self.joints: dict[Arm, list[int]] = {}
        self.gripper: dict[Arm, list[int]] = {}
        for arm in ARMS:
            pose = emb.base_poses[arm]
            body = self.client.loadURDF(
                emb.urdfs[arm], pose.position.tolist(), pose.quaternion.tolist(), useFixedBase=True
            )
            index = {
                self.client.getJointInfo(body, j)[1].decode(): j
                for j in range(self.client.getNumJoints(body))
            }
            self.bodies[arm] = body
            self.joints[arm] = [index[n] for n in emb.arms[arm].joint_names]
            self.gripper[arm] = [index[n] for n in emb.arms[arm].gripper.joint_names]
            for j, v in zip(self.gripper[arm], emb.arms[arm].gripper.closed, strict=True):
                self.client.resetJointState(body, j, float(v))
        t = emb.table
        shape = self.client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=(t.size / 2).tolist())
        self.table = self.client.createMultiBody(
            0.0, shape, -1, t.pose.position.tolist(), t.pose.quaternion.tolist()
        )

    def set_configuration(self, arm: Arm, q: np.ndarray) -> None:
        """Put ``arm``'s joints at ``q`` (n,) [rad]."""
        for j, v in zip(self.joints[arm], q, strict=True):
            self.client.resetJointState(self.bodies[arm], j, float(v))

    def distance(self, body_a: int, body_b: int) -> float:
        """Smallest distance between two bodies, capped at :data:`QUERY_RANGE_M` [m]."""
        pts = self.client.getClosestPoints(body_a, body_b, QUERY_RANGE_M)
        return min((p[8] for p in pts), default=QUERY_RANGE_M)


@cache
def collision_world(adapter: RobotAdapter) -> CollisionWorld:
    """The cached :class:`CollisionWorld` of ``adapter`` (one per adapter object and process)."""
    return CollisionWorld(adapter)


def check_collisions(
    adapter: RobotAdapter, trajectory: JointTrajectory, settings: CollisionSettings | None = None
) -> CollisionReport:
    """Check ``trajectory`` for arm-arm and arm-table collisions before execution.

    Raises:
        UnsafeTrajectory: check ``arm_arm_collision`` (arm ``both``) or ``arm_table_collision``
            (the arm concerned) at the first offending sample; value and limit are distances [m].
    """
    s = settings or CollisionSettings()
    world = collision_world(adapter)
    times = trajectory.times
    step = (
        max(1, round(s.sample_period_s / max(float(np.median(np.diff(times))), 1e-9)))
        if len(times) > 1
        else 1
    )
    indices = sorted(set(range(0, len(times), step)) | {len(times) - 1})
    min_aa = min_at = QUERY_RANGE_M
    for k in indices:
        for arm in ARMS:
            world.set_configuration(arm, trajectory.arms[arm].positions[k])
        d = world.distance(world.bodies["left"], world.bodies["right"])
        min_aa = min(min_aa, d)
        if d < s.min_clearance_m:
            raise UnsafeTrajectory(
                "arm_arm_collision", "both", float(times[k]), d, s.min_clearance_m, "distance [m]"
            )
        if s.check_table:
            for arm in ARMS:
                d = world.distance(world.bodies[arm], world.table)
                min_at = min(min_at, d)
                if d < s.min_clearance_m:
                    raise UnsafeTrajectory(
                        "arm_table_collision", arm, float(times[k]), d, s.min_clearance_m, "distance [m]"
                    )
    return CollisionReport(len(indices), min_aa, min_at)
