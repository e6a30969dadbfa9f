"""Jerk-limited timing with ruckig on ONE shared timeline for both arms.

Both arms' joints form one ruckig problem, so every segment starts and ends at the same instant
for both arms: they cannot drift apart. The community ruckig has no offline intermediate
waypoints (its waypoint feature calls a cloud service), so the path is timed as a chain of
state-to-state segments: waypoint i -> i+1, each with a target velocity estimated from the
neighbouring waypoints. Every ruckig result code is checked.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import ruckig

from binomap_adapters.base import RobotAdapter
from binomap_core.errors import BinomapError
from binomap_core.models import ARMS, Arm, ArmJoints, JointTrajectory


class TimingError(BinomapError):
    """ruckig refused a segment (its result code is in the message).

    Fields:
        segment: the failing segment (waypoint ``segment`` -> ``segment + 1``).
        result: ruckig's result or the reason.
        arms: the arms whose joints caused it, when known (a joint-limit overshoot).
    """

    def __init__(self, segment: int, result: str, arms: tuple[Arm, ...] = ()) -> None:
        self.segment = segment
        self.result = result
        self.arms = arms
        super().__init__(
            f"timing failed at segment {segment} (waypoint {segment} -> {segment + 1}): {result}"
        )


@dataclass(frozen=True)
class TimingSettings:
    """Settings of the timing step.

    Fields:
        control_rate_hz: rate the output is sampled at [Hz].
        limit_scale: share of the adapter's velocity, acceleration and jerk limits used, in (0, 1] [-].
        respect_input_times: never go faster than the input waypoint times (segments last at
            least their input duration) [-].
    """

    control_rate_hz: float = 100.0
    limit_scale: float = 1.0
    respect_input_times: bool = True

    def __post_init__(self) -> None:
        if not self.control_rate_hz > 0.0:
            raise ValueError("control_rate_hz must be positive")
        if not 0.0 < self.limit_scale <= 1.0:
            raise ValueError("limit_scale must be in (0, 1]")


@dataclass(frozen=True, eq=False)
class TimedPath:
    """The timed trajectory and how it was computed.

    Fields:
        trajectory: both arms sampled at the control rate on one timeline.
        waypoint_times: (N,) time each waypoint is reached [s].
        calculation_time_s: wall time spent in ruckig's calculate [s].
    """

    trajectory: JointTrajectory
    waypoint_times: np.ndarray
    calculation_time_s: float


def _limits(adapter: RobotAdapter, scale: float) -> tuple[np.ndarray, ...]:
    arms = adapter.embodiment.arms
    return tuple(
        np.concatenate([getattr(arms[a], name) for a in ARMS]) * (scale if name.startswith("max") else 1.0)
        for name in ("lower", "upper", "max_velocity", "max_acceleration", "max_jerk")
    )


def _waypoint_velocities(q: np.ndarray, times: np.ndarray, vmax: np.ndarray) -> np.ndarray:
    v = np.zeros_like(q)
    if len(q) > 2:
        v[1:-1] = (q[2:] - q[:-2]) / (times[2:] - times[:-2])[:, None]
    limit: np.ndarray = 0.9 * vmax
    clipped: np.ndarray = np.clip(v, -limit, limit)
    return clipped


def _outside_limits(traj: ruckig.Trajectory, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    ext = traj.position_extrema
    lo = np.array([e.min for e in ext])
    hi = np.array([e.max for e in ext])
    out: np.ndarray = (lo < lower) | (hi > upper)
    return out


def _nominal_times(q: np.ndarray, vmax: np.ndarray) -> np.ndarray:
    step = np.max(np.abs(np.diff(q, axis=0)) / (0.5 * vmax), axis=1)
    out: np.ndarray = np.concatenate([[0.0], np.cumsum(np.maximum(step, 1e-3))])
    return out


def time_joint_path(
    adapter: RobotAdapter,
    q: dict[Arm, np.ndarray],
    times: np.ndarray | None = None,
    settings: TimingSettings | None = None,
) -> TimedPath:
    """Time both arms' joint paths with ruckig on one timeline and sample at the control rate.

    Args:
        adapter: supplies the joint names and limits.
        q: arm -> (N,n) joint waypoints [rad], the same N for both arms.
        times: (N,) input waypoint times [s], used for the waypoint velocities and (with
            ``respect_input_times``) as minimum segment durations; estimated if omitted.
        settings: timing settings.

    Raises:
        ValueError: waypoint counts differ or are below 2.
        TimingError: ruckig refused a segment.
    """
    s = settings or TimingSettings()
    arms = adapter.embodiment.arms
    n_wp = {len(q[a]) for a in ARMS}
    if len(n_wp) != 1 or n_wp.pop() < 2:
        raise ValueError("both arms need the same number (>= 2) of waypoints")
    Q = np.concatenate([np.asarray(q[a], dtype=np.float64) for a in ARMS], axis=1)
    lower, upper, vmax, amax, jmax = _limits(adapter, s.limit_scale)
    t_in = _nominal_times(Q, vmax) if times is None else np.asarray(times, dtype=np.float64) - times[0]
    if len(t_in) != len(Q) or np.any(np.diff(t_in) <= 0.0):
        raise ValueError("times must be strictly increasing, one per waypoint")
    V = _waypoint_velocities(Q, t_in, vmax)

    dofs = Q.shape[1]
    otg = ruckig.Ruckig(dofs)
    inp = ruckig.InputParameter(dofs)
    inp.max_velocity = vmax.tolist()
    inp.max_acceleration = amax.tolist()
    inp.max_jerk = jmax.tolist()
    inp.min_position = lower.tolist()
    inp.max_position = upper.tolist()
    inp.synchronization = ruckig.Synchronization.Phase
    segments: list[ruckig.Trajectory] = []
    acc = np.zeros(dofs)
    calc = 0.0
    for i in range(len(Q) - 1):
        inp.current_position = Q[i].tolist()
        inp.current_velocity = V[i].tolist()
        inp.current_acceleration = acc.tolist()
        inp.target_position = Q[i + 1].tolist()
        inp.target_velocity = V[i + 1].tolist()
        inp.target_acceleration = acc.tolist()
        inp.minimum_duration = float(t_in[i + 1] - t_in[i]) if s.respect_input_times else None
        traj = ruckig.Trajectory(dofs)
        for attempt in range(2):
            tic = time.perf_counter()
            result = otg.calculate(inp, traj)
            calc += time.perf_counter() - tic
            if result != ruckig.Result.Working:
                raise TimingError(i, str(result))
            over = _outside_limits(traj, lower, upper)
            if not over.any():
                break
            if attempt == 1:
                joints = np.flatnonzero(over)
                dof_left = adapter.embodiment.arms["left"].dof
                culprits = tuple(a for a in ARMS if np.any((joints < dof_left) == (a == "left")))
                raise TimingError(i, f"position limits exceeded by joints {joints.tolist()}", culprits)
            # Overshoot near a limit: arrive at rest on the joints concerned instead.
            V[i + 1, over] = 0.0
            inp.target_velocity = V[i + 1].tolist()
        segments.append(traj)

    durations = np.array([seg.duration for seg in segments])
    starts = np.concatenate([[0.0], np.cumsum(durations)])
    total = float(starts[-1])
    dt = 1.0 / s.control_rate_hz
    grid = np.arange(0.0, total, dt)
    if total - grid[-1] < 1e-9:
        grid = grid[:-1]
    grid = np.append(grid, total)
    seg_idx = np.clip(np.searchsorted(starts, grid, side="right") - 1, 0, len(segments) - 1)
    P = np.empty((len(grid), dofs))
    Vs = np.empty_like(P)
    A = np.empty_like(P)
    for k, (t, j) in enumerate(zip(grid, seg_idx, strict=True)):
        P[k], Vs[k], A[k] = segments[j].at_time(float(t - starts[j]))
    out_arms: dict[str, ArmJoints] = {}
    col = 0
    for a in ARMS:
        n = arms[a].dof
        sl = slice(col, col + n)
        out_arms[a] = ArmJoints(
            joint_names=list(arms[a].joint_names),
            positions=P[:, sl],
            velocities=Vs[:, sl],
            accelerations=A[:, sl],
        )
        col += n
    traj_out = JointTrajectory(
        kind=JointTrajectory.KIND,
        schema_version=JointTrajectory.SCHEMA_VERSION,
        times=grid,
        arms=out_arms,
        robot=adapter.name,
    )
    starts.setflags(write=False)
    return TimedPath(traj_out, starts, calc)
