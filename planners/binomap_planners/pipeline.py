"""The one entry point from task-space motion to a timed joint trajectory: IK + ruckig (+ checks)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from binomap_core.errors import UnreachablePose
from binomap_core.models import ARMS, Arm, BimanualPrimitive, JointTrajectory, PoseTrajectory
from binomap_core.robot.description import RobotAdapter
from binomap_planners.collision import CollisionSettings, check_collisions
from binomap_planners.ik import ArmIKResult, BimanualIK, IKSettings
from binomap_planners.timing import TimingError, TimingSettings, time_joint_path


@dataclass(frozen=True, eq=False)
class WorldMotion:
    """Both arms' TCP trajectories already in the robot world (TCP orientation, not hand frame).

    Fields:
        left, right: TCP pose trajectories [m, xyzw] on identical times [s].
    """

    left: PoseTrajectory
    right: PoseTrajectory

    def __post_init__(self) -> None:
        if not np.array_equal(self.left.times, self.right.times):
            raise ValueError("left and right must share the same times")


@dataclass(frozen=True, eq=False)
class PlannedMotion:
    """The result of :func:`plan_joint_trajectory`.

    Fields:
        trajectory: both arms on one timeline at the control rate.
        tcp_targets: arm -> (N,4,4) world TCP targets the IK solved [m].
        ik: arm -> the per-waypoint IK result.
        waypoint_times: (N,) time each waypoint is reached [s].
    """

    trajectory: JointTrajectory
    tcp_targets: dict[Arm, np.ndarray]
    ik: dict[Arm, ArmIKResult]
    waypoint_times: np.ndarray


HALF_TURN_ABOUT_APPROACH = np.diag([-1.0, -1.0, 1.0, 1.0])
"""A half turn about the TCP's z (approach) axis: the same contact for symmetric closed jaws."""


def tcp_targets(
    adapter: RobotAdapter,
    motion: BimanualPrimitive | WorldMotion,
    object_origin: np.ndarray | None = None,
    turned: frozenset[Arm] = frozenset(),
) -> dict[Arm, np.ndarray]:
    """World TCP targets (N,4,4) [m] per arm: a primitive is mapped from its task/hand frames.

    Arms in ``turned`` get every target turned half about its approach axis.
    """
    if isinstance(motion, WorldMotion):
        targets = {a: getattr(motion, a).matrices() for a in ARMS}
    else:
        targets = {a: adapter.hand_to_tcp_world(motion.arm(a).matrices(), object_origin) for a in ARMS}
    return {a: targets[a] @ HALF_TURN_ABOUT_APPROACH if a in turned else targets[a] for a in ARMS}


def plan_joint_trajectory(
    adapter: RobotAdapter,
    motion: BimanualPrimitive | WorldMotion,
    *,
    object_origin: np.ndarray | None = None,
    ik: BimanualIK | None = None,
    timing: TimingSettings | None = None,
    collisions: CollisionSettings | None = None,
    check: bool = True,
    seed_q: Mapping[Arm, np.ndarray] | None = None,
) -> PlannedMotion:
    """Map a bimanual primitive (task frame) or world motion to a timed :class:`JointTrajectory`.

    Args:
        adapter: the robot.
        motion: a :class:`BimanualPrimitive` (task frame, hand frames) or a :class:`WorldMotion`.
        object_origin: 4x4 pose of the object's task frame relative to the nominal one [m].
        ik: a reusable IK solver of ``adapter`` (built with default settings if omitted).
        timing: timing settings.
        collisions: collision-check settings.
        check: run the arm-arm / arm-table check before returning.
        seed_q: arm -> (n,) the IK seed of the first waypoint [rad] (default: the home
            configuration). A motion that starts where the arms are gives their configuration, so
            that its first sample is that configuration and not another IK branch of the same pose.

    When an arm's path is unreachable or overshoots a joint limit and its jaws are symmetric, the
    path is planned again with that arm's TCP turned half about its approach axis.

    Raises:
        UnreachablePose: a waypoint cannot be reached (names the arm and the waypoint).
        TimingError: ruckig refused a segment.
        UnsafeTrajectory: the arms hit each other or the table.
    """
    solver = ik if ik is not None else BimanualIK(adapter, IKSettings())
    if solver.adapter is not adapter:
        raise ValueError(f"the IK solver was built for '{solver.adapter.name}', not '{adapter.name}'")
    turned: frozenset[Arm] = frozenset()
    while True:
        targets = tcp_targets(adapter, motion, object_origin, turned)
        try:
            result = solver.solve(targets, seed_q)
            timed = time_joint_path(adapter, {a: result[a].q for a in ARMS}, motion.left.times, timing)
            break
        except (UnreachablePose, TimingError) as exc:
            # A closed parallel-jaw gripper touches the same way turned half about its approach
            # axis: that turn takes a wrist joint away from its limit. Try it once per arm.
            failing = (exc.arm,) if isinstance(exc, UnreachablePose) else exc.arms
            retry = {
                a
                for a in failing
                if a in ARMS and a not in turned and adapter.embodiment.arms[a].symmetric_jaws
            }
            if not retry:
                raise
            turned = turned | retry
    if check:
        check_collisions(adapter, timed.trajectory, collisions)
    return PlannedMotion(timed.trajectory, targets, result, timed.waypoint_times)
