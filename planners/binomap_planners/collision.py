"""A basic pre-execution check: do the arms hit each other, themselves or the table along a trajectory?

A kinematic PyBullet world (its own DIRECT client, no stepping) holds the two arms and the table;
each checked sample puts the joints there and asks for the closest points. The same world is the
forward kinematics of the safety layer (:mod:`binomap_planners.safety`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import pybullet

from binomap_core.errors import ConfigError, UnsafeTrajectory
from binomap_core.models import ARMS, Arm, JointTrajectory
from binomap_core.robot.description import RobotAdapter
from binomap_core.sensing.bullet import bullet_client


@dataclass(frozen=True)
class CollisionSettings:
    """Settings of :func:`check_collisions`.

    Fields:
        min_clearance_m: smallest allowed distance between an arm and the other arm or the
            table [m]; 0 allows touching, negative values allow that much penetration.
        sample_period_s: time between checked samples (the last sample is always checked) [s].
        check_table: also check each arm against the table.
        check_self: also check each arm against itself (the link pairs of
            :attr:`CollisionWorld.self_pairs`).
        min_arm_gap_m: smallest allowed arm-arm distance that is not yet a collision [m]; a
            distance from ``min_clearance_m`` up to this raises ``inter_arm_gap`` (0: off).
    """

    min_clearance_m: float = 0.0
    sample_period_s: float = 0.02
    check_table: bool = True
    check_self: bool = False
    min_arm_gap_m: float = 0.0

    def __post_init__(self) -> None:
        if not self.sample_period_s > 0.0:
            raise ConfigError("sample_period_s must be positive")
        if not 0.0 <= self.min_arm_gap_m < QUERY_RANGE_M:
            raise ConfigError(f"min_arm_gap_m must be in [0, {QUERY_RANGE_M}) m")


@dataclass(frozen=True)
class CollisionReport:
    """What :func:`check_collisions` found on a safe trajectory.

    Fields:
        samples_checked: number of samples checked [-].
        min_arm_arm_distance_m: smallest arm-arm distance seen, capped at the query range [m].
        min_arm_table_distance_m: smallest arm-table distance seen, capped likewise [m].
        self_pairs_checked: link pairs checked per arm and sample (0 without ``check_self``) [-].
    """

    samples_checked: int
    min_arm_arm_distance_m: float
    min_arm_table_distance_m: float
    self_pairs_checked: int = 0


QUERY_RANGE_M = 0.05
"""Distances beyond this are not resolved (reported as this value) [m]."""


class CollisionWorld:
    """The two arms of ``adapter`` and its table in a kinematic PyBullet client.

    ``self_pairs[arm]`` are the link pairs of one arm that can collide: both links have a collision
    shape, at least two of the arm's joints lie between them (the gripper stays closed), and they
    do not touch at the home configuration.
    """

    def __init__(self, adapter: RobotAdapter) -> None:
        emb = adapter.embodiment
        self.client = bullet_client()
        self.bodies: dict[Arm, int] = {}
        self.joints: dict[Arm, list[int]] = {}
        self.gripper: dict[Arm, list[int]] = {}
        self.ee: dict[Arm, int] = {}
        self.tcp_offset: dict[Arm, np.ndarray] = {}
        self.self_pairs: dict[Arm, list[tuple[int, int]]] = {}
        for arm in ARMS:
            pose = emb.base_poses[arm]
            body = self.client.loadURDF(
                emb.urdfs[arm], pose.position.tolist(), pose.quaternion.tolist(), useFixedBase=True
            )
            index = {
                self.client.getJointInfo(body, j)[1].decode(): j
                for j in range(self.client.getNumJoints(body))
            }
            links = {
                self.client.getJointInfo(body, j)[12].decode(): j
                for j in range(self.client.getNumJoints(body))
            }
            self.bodies[arm] = body
            self.joints[arm] = [index[n] for n in emb.arms[arm].joint_names]
            self.gripper[arm] = [index[n] for n in emb.arms[arm].gripper.joint_names]
            self.ee[arm] = links[emb.arms[arm].ee_frame]
            self.tcp_offset[arm] = emb.arms[arm].tcp_offset
            for j, v in zip(self.gripper[arm], emb.arms[arm].gripper.closed, strict=True):
                self.client.resetJointState(body, j, float(v))
            self.set_configuration(arm, emb.arms[arm].home)
            self.self_pairs[arm] = self._self_pairs(arm)
        t = emb.table
        shape = self.client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=(t.size / 2).tolist())
        self.table = self.client.createMultiBody(
            0.0, shape, -1, t.pose.position.tolist(), t.pose.quaternion.tolist()
        )

    def structural_pairs(self, arm: Arm) -> list[tuple[int, int]]:
        """The link pairs of ``arm`` that both have a collision shape and at least two of its joints
        between them (neighbours always touch)."""
        c, body = self.client, self.bodies[arm]
        n = c.getNumJoints(body)
        parent = {j: c.getJointInfo(body, j)[16] for j in range(n)}
        moving = set(self.joints[arm])

        def joints_above(link: int) -> set[int]:
            out = set()
            while link >= 0:
                if link in moving:
                    out.add(link)
                link = parent[link]
            return out

        shaped = [j for j in range(-1, n) if c.getCollisionShapeData(body, j)]
        return [
            (a, b)
            for i, a in enumerate(shaped)
            for b in shaped[i + 1 :]
            if len(joints_above(a) ^ joints_above(b)) >= 2
        ]

    def _self_pairs(self, arm: Arm) -> list[tuple[int, int]]:
        """:meth:`structural_pairs` that do not touch at the current (home) configuration."""
        c, body = self.client, self.bodies[arm]
        return [
            (a, b)
            for a, b in self.structural_pairs(arm)
            if not c.getClosestPoints(body, body, 0.0, linkIndexA=a, linkIndexB=b)
        ]

    def set_configuration(self, arm: Arm, q: np.ndarray) -> None:
        """Put ``arm``'s joints at ``q`` (n,) [rad] (one call for all of them: a call per joint took
        ten times as long)."""
        if len(q) != len(self.joints[arm]):
            raise ValueError(f"{arm} arm: {len(q)} joint positions for {len(self.joints[arm])} joints")
        self.client.resetJointStatesMultiDof(self.bodies[arm], self.joints[arm], [[float(v)] for v in q])

    def distance(self, body_a: int, body_b: int) -> float:
        """Smallest distance between two bodies, capped at :data:`QUERY_RANGE_M` [m]."""
        pts = self.client.getClosestPoints(body_a, body_b, QUERY_RANGE_M)
        return min((p[8] for p in pts), default=QUERY_RANGE_M)

    def self_contact(self, arm: Arm, clearance_m: float) -> tuple[tuple[int, int], float] | None:
        """The first of ``arm``'s :attr:`self_pairs` closer than ``clearance_m`` and its distance
        [m], or ``None``."""
        body = self.bodies[arm]
        for a, b in self.self_pairs[arm]:
            pts = self.client.getClosestPoints(body, body, clearance_m, linkIndexA=a, linkIndexB=b)
            if pts:
                return (a, b), min(p[8] for p in pts)
        return None

    def link_points(self, arm: Arm) -> np.ndarray:
        """(L+1,3) world positions [m] of every link frame of ``arm`` and, last, of its TCP."""
        c, body = self.client, self.bodies[arm]
        states = c.getLinkStates(body, list(range(c.getNumJoints(body))), computeForwardKinematics=True)
        ee = states[self.ee[arm]]
        T = np.eye(4)
        T[:3, :3] = np.array(c.getMatrixFromQuaternion(ee[5])).reshape(3, 3)
        T[:3, 3] = ee[4]
        tcp = (T @ self.tcp_offset[arm])[:3, 3]
        return np.vstack([np.array([s[4] for s in states]), tcp])

    def link_name(self, arm: Arm, link: int) -> str:
        """The URDF name of link ``link`` of ``arm`` (-1: the base link)."""
        if link < 0:
            return str(self.client.getBodyInfo(self.bodies[arm])[0].decode())
        return str(self.client.getJointInfo(self.bodies[arm], link)[12].decode())


@cache
def collision_world(adapter: RobotAdapter) -> CollisionWorld:
    """The cached :class:`CollisionWorld` of ``adapter`` (one per adapter object and process)."""
    return CollisionWorld(adapter)


def check_collisions(
    adapter: RobotAdapter, trajectory: JointTrajectory, settings: CollisionSettings | None = None
) -> CollisionReport:
    """Check ``trajectory`` for arm-arm and arm-table (and, if asked, self) collisions before
    execution, at samples ``sample_period_s`` apart (see :func:`check_configurations`)."""
    s = settings or CollisionSettings()
    times = trajectory.times
    step = (
        max(1, round(s.sample_period_s / max(float(np.median(np.diff(times))), 1e-9)))
        if len(times) > 1
        else 1
    )
    indices = sorted(set(range(0, len(times), step)) | {len(times) - 1})
    q = {arm: trajectory.arms[arm].positions[indices] for arm in ARMS}
    return check_configurations(adapter, times[indices], q, s)


def check_configurations(
    adapter: RobotAdapter, times: np.ndarray, q: dict[Arm, np.ndarray], settings: CollisionSettings
) -> CollisionReport:
    """Check both arms' configurations ``q[arm]`` (K,n) [rad] at ``times`` (K,) [s], in order.

    Raises:
        UnsafeTrajectory: check ``self_collision`` (the arm concerned), ``arm_arm_collision``
            (arm ``both``), ``inter_arm_gap`` (arm ``both``) or ``arm_table_collision`` (the arm
            concerned) at the first offending configuration; value and limit are distances [m].
    """
    s = settings
    world = collision_world(adapter)
    min_aa = min_at = QUERY_RANGE_M
    for k, t in enumerate(times):
        for arm in ARMS:
            world.set_configuration(arm, q[arm][k])
        if s.check_self:
            for arm in ARMS:
                hit = world.self_contact(arm, s.min_clearance_m)
                if hit is not None:
                    (a, b), d = hit
                    names = f"{world.link_name(arm, a)} - {world.link_name(arm, b)}"
                    raise UnsafeTrajectory(
                        "self_collision", arm, float(t), d, s.min_clearance_m, f"distance [m], {names}"
                    )
        d = world.distance(world.bodies["left"], world.bodies["right"])
        min_aa = min(min_aa, d)
        if d < s.min_clearance_m:
            raise UnsafeTrajectory(
                "arm_arm_collision", "both", float(t), d, s.min_clearance_m, "distance [m]"
            )
        if d < s.min_arm_gap_m:
            raise UnsafeTrajectory("inter_arm_gap", "both", float(t), d, s.min_arm_gap_m, "distance [m]")
        if s.check_table:
            for arm in ARMS:
                d = world.distance(world.bodies[arm], world.table)
                min_at = min(min_at, d)
                if d < s.min_clearance_m:
                    raise UnsafeTrajectory(
                        "arm_table_collision", arm, float(t), d, s.min_clearance_m, "distance [m]"
                    )
    pairs = max(len(world.self_pairs[a]) for a in ARMS) if s.check_self else 0
    return CollisionReport(len(times), min_aa, min_at, pairs)
