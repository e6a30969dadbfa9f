"""The safety layer: every :class:`JointTrajectory` is checked here before any backend runs it.

Checks, in this order (each reports its earliest violation):

1. ``position_limit``, ``velocity_limit``, ``acceleration_limit``, ``jerk_limit`` per arm, on the
   *sampled* trajectory: the k-th derivative is estimated as k! times the k-th divided difference
   of the positions (a weighted mean of the true derivative, so it never over-reports a smooth
   motion), and the declared velocities and accelerations are checked too;
2. ``workspace``: each TCP stays in its arm's workspace box (task frame), grown by margins;
3. ``tcp_speed_near_object``: a TCP within ``near_object_radius_m`` of the object moves no faster
   than ``max_tcp_speed_near_object_mps`` (only when an object pose is given);
4. ``self_collision``, ``arm_arm_collision``, ``inter_arm_gap``, ``arm_table_collision`` with
   :func:`binomap_planners.collision.check_configurations`, on configurations interpolated in joint
   space so that no link frame origin and no TCP moves more than ``max_step_m`` between two
   checked configurations (a link's points lie between its frame origin and its child's, and a
   rigid motion's displacement is largest at such end points, so a 1 cm obstacle cannot slip
   through with the default 5 mm).

Forward kinematics comes from the collision module's kinematic PyBullet world. A violation
raises :class:`~binomap_core.errors.UnsafeTrajectory`; only a simulation backend may pass
``allow_override`` (then the violations are listed in the report instead).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import factorial
from typing import Literal

import numpy as np

from binomap_core.errors import BinomapError, ConfigError, UnsafeTrajectory
from binomap_core.models import ARMS, Arm, JointTrajectory, Pose
from binomap_core.robot.description import RobotAdapter, WorkspaceBox
from binomap_planners.collision import CollisionSettings, check_configurations, collision_world

BackendKind = Literal["simulation", "real"]
"""What an execution backend drives: the simulator or real arms."""

LIMIT_CHECKS = ("position_limit", "velocity_limit", "acceleration_limit", "jerk_limit")


@dataclass(frozen=True)
class SafetySettings:
    """Settings of :func:`check_trajectory`.

    Fields:
        limit_tolerance: relative slack on every joint limit, for floating-point rounding [-].
        workspace_margin_m: growth of each declared workspace box along task x and y [m].
        workspace_headroom_m: growth of each box upwards (the home pose sits above it) [m].
        min_tcp_height_m: lowest TCP height above the table top (the box's floor) [m].
        min_clearance_m: smallest self, arm-arm and arm-table distance [m] (0 allows touching).
        min_arm_gap_m: smallest arm-arm distance that is not yet a collision [m].
        max_step_m: largest motion of any link frame or TCP between checked configurations [m].
        object_pose: the manipulated object's pose in the robot world [m, xyzw], or ``None``.
        near_object_radius_m: a TCP this close to the object's origin is near it [m].
        max_tcp_speed_near_object_mps: fastest allowed TCP near the object [m/s].
        allow_override: report violations instead of raising; honoured on a simulation only.
    """

    limit_tolerance: float = 1e-6
    workspace_margin_m: float = 0.25
    workspace_headroom_m: float = 0.40
    min_tcp_height_m: float = 0.0
    min_clearance_m: float = 0.0
    min_arm_gap_m: float = 0.005
    max_step_m: float = 0.005
    object_pose: Pose | None = None
    near_object_radius_m: float = 0.15
    max_tcp_speed_near_object_mps: float = 0.3
    allow_override: bool = False

    def __post_init__(self) -> None:
        if not 0.0 <= self.limit_tolerance < 0.1:
            raise ConfigError("limit_tolerance must be in [0, 0.1)")
        if min(self.workspace_margin_m, self.workspace_headroom_m) < 0.0:
            raise ConfigError("workspace margins must be non-negative")
        if not self.max_step_m > 0.0 or not self.near_object_radius_m > 0.0:
            raise ConfigError("max_step_m and near_object_radius_m must be positive")
        if not self.max_tcp_speed_near_object_mps > 0.0:
            raise ConfigError("max_tcp_speed_near_object_mps must be positive")
        CollisionSettings(min_clearance_m=self.min_clearance_m, min_arm_gap_m=self.min_arm_gap_m)


@dataclass(frozen=True)
class CheckResult:
    """One check of one arm (``both`` for the pairwise ones).

    Fields:
        check: the check's name.
        arm: ``left``, ``right`` or ``both``.
        worst: the value closest to (or past) the limit, in the check's unit.
        limit: the bound it is compared with, same unit.
        margin: how far inside the bound the worst value is (negative: violated), same unit.
        unit: the unit, e.g. ``rad/s`` or ``m``.
    """

    check: str
    arm: str
    worst: float
    limit: float
    margin: float
    unit: str


@dataclass(frozen=True)
class SafetyReport:
    """What :func:`check_trajectory` checked.

    Fields:
        checks: one result per check and arm, in check order.
        configurations_checked: configurations the collision checks visited (interpolated ones
            included) [-].
        violations: the first violation of each failed check; empty unless overridden.
        overridden: the checks ran under ``allow_override`` on a simulation.
    """

    checks: tuple[CheckResult, ...]
    configurations_checked: int
    violations: tuple[UnsafeTrajectory, ...] = field(default=())
    overridden: bool = False

    @property
    def safe(self) -> bool:
        """True when no check failed."""
        return not self.violations


@dataclass(frozen=True, eq=False)
class DenseConfigurations:
    """Joint-space interpolated configurations of both arms for the collision checks.

    Fields:
        times: (K,) times [s].
        q: arm -> (K,n) joint positions [rad].
        tcp_world: arm -> (T,3) TCP positions at the trajectory's own samples [m].
        max_step_m: largest link-origin or TCP motion between two consecutive configurations,
            estimated from the samples' forward kinematics [m].
    """

    times: np.ndarray
    q: dict[Arm, np.ndarray]
    tcp_world: dict[Arm, np.ndarray]
    max_step_m: float


class _Checker:
    """Collects violations (raising the first one unless overridden) and check results."""

    def __init__(self, override: bool) -> None:
        self.override = override
        self.results: list[CheckResult] = []
        self.violations: list[UnsafeTrajectory] = []

    def violated(self, error: UnsafeTrajectory) -> None:
        if not self.override:
            raise error
        self.violations.append(error)

    def ratio(
        self,
        check: str,
        arm: str,
        times: np.ndarray,
        values: np.ndarray,
        limits: np.ndarray,
        unit: str,
        names: tuple[str, ...],
        slack: float,
    ) -> None:
        """``values`` (K,m) against per-column ``limits`` (m,) at ``times`` (K,) [s]."""
        if values.size == 0:
            return
        use = np.abs(values) / limits
        k, j = np.unravel_index(int(np.argmax(use)), use.shape)
        worst, limit = float(np.abs(values[k, j])), float(limits[j])
        self.results.append(CheckResult(check, arm, worst, limit, limit - worst, unit))
        bad = np.argwhere(use > 1.0 + slack)
        if bad.size:
            k, j = bad[0]
            self.violated(
                UnsafeTrajectory(
                    check,
                    arm,
                    float(times[k]),
                    float(values[k, j]),
                    float(limits[j]),
                    f"joint '{names[j]}' [{unit}]",
                )
            )


def _derivatives(q: np.ndarray, t: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(times, k-th derivative estimate) for k = 1, 2, 3: k! times the k-th divided difference,
    dated at the last sample it uses [s]."""
    out = []
    dd = q
    for k in (1, 2, 3):
        if len(dd) < 2:
            break
        dd = (dd[1:] - dd[:-1]) / (t[k:] - t[:-k])[:, None]
        out.append((t[k:], factorial(k) * dd))
    return out


def _check_limits(adapter: RobotAdapter, traj: JointTrajectory, s: SafetySettings, chk: _Checker) -> None:
    t = traj.times
    for arm in ARMS:
        spec = adapter.embodiment.arms[arm]
        joints = traj.arms[arm]
        names = spec.joint_names
        q = joints.positions
        centre, half = (spec.upper + spec.lower) / 2.0, (spec.upper - spec.lower) / 2.0
        # position: distance past the nearer limit, as a ratio to the half range
        use = np.abs(q - centre) / half
        k, j = np.unravel_index(int(np.argmax(use)), use.shape)
        bound = spec.upper[j] if q[k, j] > centre[j] else spec.lower[j]
        chk.results.append(
            CheckResult(
                "position_limit", arm, float(q[k, j]), float(bound), float(half[j] * (1 - use[k, j])), "rad"
            )
        )
        bad = np.argwhere(use > 1.0 + s.limit_tolerance)
        if bad.size:
            k, j = bad[0]
            bound = spec.upper[j] if q[k, j] > centre[j] else spec.lower[j]
            chk.violated(
                UnsafeTrajectory(
                    "position_limit",
                    arm,
                    float(t[k]),
                    float(q[k, j]),
                    float(bound),
                    f"joint '{names[j]}' [rad]",
                )
            )
        estimates = _derivatives(q, t)
        declared = {1: joints.velocities, 2: joints.accelerations}
        for order, (check, limits, unit) in enumerate(
            zip(
                LIMIT_CHECKS[1:],
                (spec.max_velocity, spec.max_acceleration, spec.max_jerk),
                ("rad/s", "rad/s^2", "rad/s^3"),
                strict=True,
            ),
            start=1,
        ):
            times = [t] if order in declared else []
            values = [declared[order]] if order in declared else []
            if len(estimates) >= order:
                times.append(estimates[order - 1][0])
                values.append(estimates[order - 1][1])
            if not values:
                continue
            order_t = np.concatenate(times)
            order_v = np.concatenate(values)
            sort = np.argsort(order_t, kind="stable")
            chk.ratio(check, arm, order_t[sort], order_v[sort], limits, unit, names, s.limit_tolerance)


def safety_box(adapter: RobotAdapter, arm: Arm, s: SafetySettings) -> WorkspaceBox:
    """The task-frame box [m] ``arm``'s TCP must stay in: its declared workspace grown by the
    margins of ``s``, with the floor at ``s.min_tcp_height_m``."""
    box = adapter.embodiment.workspaces[arm]
    grow = np.array([s.workspace_margin_m, s.workspace_margin_m, 0.0])
    upper = box.upper + grow + np.array([0.0, 0.0, s.workspace_headroom_m])
    lower = box.lower - grow
    lower[2] = min(s.min_tcp_height_m, upper[2] - 1e-3)
    return WorkspaceBox(lower, upper)


def dense_configurations(
    adapter: RobotAdapter, trajectory: JointTrajectory, max_step_m: float
) -> DenseConfigurations:
    """Configurations along ``trajectory``, linear in joint space between samples, spaced so that
    no link frame origin or TCP moves more than ``max_step_m`` [m] between two of them (samples
    of a slow motion are skipped, fast segments are subdivided)."""
    world = collision_world(adapter)
    t = trajectory.times
    n = len(t)
    points: dict[Arm, np.ndarray] = {}
    for arm in ARMS:
        q = trajectory.arms[arm].positions
        pts = []
        for k in range(n):
            world.set_configuration(arm, q[k])
            pts.append(world.link_points(arm))
        points[arm] = np.array(pts)
    # the largest point motion over each sample interval, both arms
    seg = np.zeros(max(n - 1, 0))
    for arm in ARMS:
        if n > 1:
            seg = np.maximum(seg, np.linalg.norm(np.diff(points[arm], axis=0), axis=2).max(axis=1))
    length = np.concatenate([[0.0], np.cumsum(seg)])
    count = int(np.ceil(length[-1] / max_step_m)) + 1
    marks = np.linspace(0.0, length[-1], count) if length[-1] > 0.0 else np.zeros(1)
    seg_of = np.clip(np.searchsorted(length, marks, side="left") - 1, 0, max(n - 2, 0))
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = (
            np.where(seg[seg_of] > 0.0, (marks - length[seg_of]) / seg[seg_of], 0.0)
            if n > 1
            else np.zeros_like(marks)
        )
    u = np.unique(np.concatenate([[0.0], seg_of + np.clip(frac, 0.0, 1.0), [float(n - 1)]]))
    lo = np.minimum(np.floor(u).astype(int), max(n - 2, 0))
    w = (u - lo)[:, None]
    hi = np.minimum(lo + 1, n - 1)
    times = t[lo] + (u - lo) * (t[hi] - t[lo])
    q_dense = {
        a: (1 - w) * trajectory.arms[a].positions[lo] + w * trajectory.arms[a].positions[hi] for a in ARMS
    }
    step = float(np.max(np.diff(marks))) if len(marks) > 1 else 0.0
    return DenseConfigurations(times, q_dense, {a: points[a][:, -1] for a in ARMS}, step)


def _check_workspace(
    adapter: RobotAdapter, t: np.ndarray, tcp: dict[Arm, np.ndarray], s: SafetySettings, chk: _Checker
) -> None:
    T_task_world = np.linalg.inv(adapter.task_to_world())
    for arm in ARMS:
        box = safety_box(adapter, arm, s)
        p = tcp[arm] @ T_task_world[:3, :3].T + T_task_world[:3, 3]
        outside = np.maximum(box.lower - p, p - box.upper).max(axis=1)
        k = int(np.argmax(outside))
        chk.results.append(CheckResult("workspace", arm, float(outside[k]), 0.0, float(-outside[k]), "m"))
        bad = np.flatnonzero(outside > 0.0)
        if bad.size:
            k = int(bad[0])
            chk.violated(
                UnsafeTrajectory(
                    "workspace",
                    arm,
                    float(t[k]),
                    float(outside[k]),
                    0.0,
                    f"TCP at task-frame ({p[k, 0]:+.3f}, {p[k, 1]:+.3f}, {p[k, 2]:+.3f}) m is this far "
                    f"outside [{', '.join(f'{a:+.2f}..{b:+.2f}' for a, b in zip(box.lower, box.upper, strict=True))}] m",
                )
            )


def _check_tcp_speed(t: np.ndarray, tcp: dict[Arm, np.ndarray], s: SafetySettings, chk: _Checker) -> None:
    if s.object_pose is None or len(t) < 2:
        return
    centre = s.object_pose.position
    limit = s.max_tcp_speed_near_object_mps
    for arm in ARMS:
        p = tcp[arm]
        speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(t)
        near = np.linalg.norm(p - centre, axis=1) <= s.near_object_radius_m
        near_seg = near[1:] | near[:-1]
        worst = float(speed[near_seg].max()) if near_seg.any() else 0.0
        chk.results.append(CheckResult("tcp_speed_near_object", arm, worst, limit, limit - worst, "m/s"))
        bad = np.flatnonzero(near_seg & (speed > limit))
        if bad.size:
            k = int(bad[0])
            chk.violated(
                UnsafeTrajectory(
                    "tcp_speed_near_object", arm, float(t[k + 1]), float(speed[k]), limit, "TCP speed [m/s]"
                )
            )


def _check_collisions(
    adapter: RobotAdapter, dense: DenseConfigurations, s: SafetySettings, chk: _Checker
) -> None:
    settings = CollisionSettings(
        min_clearance_m=s.min_clearance_m, check_self=True, min_arm_gap_m=s.min_arm_gap_m, check_table=True
    )
    try:
        report = check_configurations(adapter, dense.times, dense.q, settings)
    except UnsafeTrajectory as err:
        chk.violated(err)
        return
    gap = report.min_arm_arm_distance_m
    chk.results += [
        CheckResult("arm_arm_collision", "both", gap, s.min_clearance_m, gap - s.min_clearance_m, "m"),
        CheckResult("inter_arm_gap", "both", gap, s.min_arm_gap_m, gap - s.min_arm_gap_m, "m"),
        CheckResult(
            "arm_table_collision",
            "both",
            report.min_arm_table_distance_m,
            s.min_clearance_m,
            report.min_arm_table_distance_m - s.min_clearance_m,
            "m",
        ),
    ]


def check_trajectory(
    adapter: RobotAdapter,
    trajectory: JointTrajectory,
    settings: SafetySettings | None = None,
    *,
    backend_kind: BackendKind = "real",
) -> SafetyReport:
    """Run every safety check on ``trajectory`` for ``adapter`` (see the module docstring).

    Args:
        adapter: the robot.
        trajectory: both arms' joint trajectory.
        settings: thresholds; the defaults if omitted.
        backend_kind: the backend that would execute it; ``allow_override`` needs ``simulation``.

    Raises:
        UnsafeTrajectory: the first violation (naming the check, the arm, the time [s], the
            value and the limit), unless overridden on a simulation.
        BinomapError: the trajectory's arms or joints do not match the robot, or an override was
            asked for on a real backend.
    """
    s = settings or SafetySettings()
    if s.allow_override and backend_kind != "simulation":
        raise BinomapError(f"the safety checks cannot be overridden on a {backend_kind} backend")
    emb = adapter.embodiment
    for arm in ARMS:
        if arm not in trajectory.arms or list(trajectory.arms[arm].joint_names) != list(
            emb.arms[arm].joint_names
        ):
            raise BinomapError(f"trajectory joints do not match the {arm} arm of '{emb.name}'")
    chk = _Checker(s.allow_override)
    _check_limits(adapter, trajectory, s, chk)
    dense = dense_configurations(adapter, trajectory, s.max_step_m)
    _check_workspace(adapter, trajectory.times, dense.tcp_world, s, chk)
    _check_tcp_speed(trajectory.times, dense.tcp_world, s, chk)
    _check_collisions(adapter, dense, s, chk)
    return SafetyReport(tuple(chk.results), len(dense.times), tuple(chk.violations), s.allow_override)
