"""Jerk-limited timing with ruckig on ONE shared timeline for both arms.

Both arms' joints form one ruckig problem, so every segment starts and ends at the same instant
for both arms: they cannot drift apart. The community ruckig has no offline intermediate
waypoints (its waypoint feature calls a cloud service), so the path is timed as a chain of
state-to-state segments: waypoint i -> i+1. Each waypoint's target velocity and acceleration come
from a clamped cubic spline (scipy) through the waypoints, on a timeline that first stretches the
input times locally wherever that spline would exceed a velocity, acceleration or jerk limit. The
targets then agree with each other and with the segment durations, so ruckig keeps those
durations and a primitive runs at its demonstrated pace (targets estimated waypoint by waypoint,
with zero acceleration, run dense waypoints several times slower). Every ruckig result code is
checked and kept on the :class:`TimingError`.

The community ruckig does not keep a segment inside the position limits either, so each segment's
extrema are checked: a joint that would pass a limit arrives at rest at the segment's end instead,
and if it still passes it (it came in too fast), it comes to rest at the waypoint before and the
segment into that one is timed again, back to the start if need be, so that a joint driven fast
at a waypoint just short of a limit slows down in time instead of failing the plan.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import ruckig
from scipy.interpolate import CubicSpline
from scipy.ndimage import maximum_filter1d

from binomap_core.errors import BinomapError, ConfigError
from binomap_core.models import ARMS, Arm, ArmJoints, JointTrajectory
from binomap_core.robot.description import RobotAdapter


class TimingError(BinomapError):
    """A segment could not be timed: ruckig refused it (``code``), or ruckig timed it but some
    joints pass their position limits even when they arrive at rest (``joints``).

    Fields:
        segment: the failing segment (waypoint ``segment`` -> ``segment + 1``).
        code: ruckig's result code, None for a position-limit overshoot.
        joints: the overshooting joints (both arms' joints, left first), empty for a ruckig refusal.
        arms: the arms those joints belong to.
    """

    def __init__(
        self,
        segment: int,
        code: ruckig.Result | None = None,
        joints: tuple[int, ...] = (),
        arms: tuple[Arm, ...] = (),
    ) -> None:
        self.segment = segment
        self.code = code
        self.joints = joints
        self.arms = arms
        why = (
            f"ruckig {code.name}"
            if code is not None
            else f"position limits exceeded by joints {list(joints)}"
        )
        super().__init__(f"timing failed at segment {segment} (waypoint {segment} -> {segment + 1}): {why}")


@dataclass(frozen=True)
class TimingSettings:
    """Settings of the timing step.

    Fields:
        control_rate_hz: rate the output is sampled at [Hz].
        limit_scale: share of the adapter's velocity, acceleration and jerk limits used, in (0, 1] [-].
        respect_input_times: never go faster than the input waypoint times (segments last at
            least their input duration) [-].
        spline_margin: share of the (scaled) limits that the waypoint spline may use; the rest is
            ruckig's room between waypoints, in (0, 1] [-].
        stretch_window: waypoints on each side of a segment whose stretch it shares, so that the
            timeline slows down and speeds up gradually [-].
        stretch_rounds: most rounds of stretching (each re-fits the spline) [-].
    """

    control_rate_hz: float = 100.0
    limit_scale: float = 1.0
    respect_input_times: bool = True
    spline_margin: float = 0.8
    stretch_window: int = 3
    stretch_rounds: int = 6

    def __post_init__(self) -> None:
        if not self.control_rate_hz > 0.0:
            raise ConfigError("control_rate_hz must be positive")
        if not 0.0 < self.limit_scale <= 1.0:
            raise ConfigError("limit_scale must be in (0, 1]")
        if not 0.0 < self.spline_margin <= 1.0:
            raise ConfigError("spline_margin must be in (0, 1]")
        if self.stretch_window < 0 or self.stretch_rounds < 0:
            raise ConfigError("stretch_window and stretch_rounds must be non-negative")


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


def _spline(q: np.ndarray, times: np.ndarray) -> CubicSpline:
    """The cubic spline through the waypoints ``q`` (N,d) [rad] at ``times`` (N,) [s], at rest at
    both ends."""
    return CubicSpline(times, q, axis=0, bc_type="clamped")


def _stretch_factors(
    spline: CubicSpline, times: np.ndarray, limits: tuple[np.ndarray, np.ndarray, np.ndarray]
) -> np.ndarray:
    """Per segment (N-1,), the factor [-] by which its duration must grow for the spline to keep
    within the velocity, acceleration and jerk ``limits`` ((d,) each): time scaled by f divides
    velocity by f, acceleration by f^2 and jerk by f^3."""
    vmax, amax, jmax = limits
    v = np.abs(spline(times, 1)) / vmax
    a = np.abs(spline(times, 2)) / amax
    jerk = np.abs(6.0 * spline.c[0]) / jmax  # the cubic's constant third derivative per segment
    # A cubic's acceleration is linear over a segment, so it peaks at an end; its speed is taken
    # at the ends too (``spline_margin`` leaves the room for a peak between them).
    speed = np.maximum(v[:-1], v[1:])
    accel = np.sqrt(np.maximum(a[:-1], a[1:]))
    out: np.ndarray = np.max(np.maximum(np.maximum(speed, accel), np.cbrt(jerk)), axis=1)
    return out


def _stretched_times(
    q: np.ndarray, times: np.ndarray, limits: tuple[np.ndarray, np.ndarray, np.ndarray], s: TimingSettings
) -> tuple[np.ndarray, CubicSpline]:
    """``times`` (N,) [s] with every segment lengthened where the waypoint spline through ``q``
    would exceed ``spline_margin`` of ``limits`` (velocity, acceleration, jerk), each segment taking
    the largest stretch within ``stretch_window`` of it; and the spline on those times."""
    vmax, amax, jmax = (s.spline_margin * lim for lim in limits)
    out = times
    spline = _spline(q, out)
    for _ in range(s.stretch_rounds):
        f = _stretch_factors(spline, out, (vmax, amax, jmax))
        if np.all(f <= 1.0 + 1e-6):
            break
        f = maximum_filter1d(np.maximum(f, 1.0), size=2 * s.stretch_window + 1, mode="nearest")
        out = np.concatenate([[0.0], np.cumsum(np.diff(out) * f)])
        spline = _spline(q, out)
    return out, spline


def _waypoint_states(
    spline: CubicSpline, times: np.ndarray, vmax: np.ndarray, amax: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Target velocities and accelerations (N,d) of the waypoints at ``times``: those of the waypoint
    ``spline``, within 0.9 of the limits, at rest at both ends [rad/s, rad/s^2]."""
    v: np.ndarray = np.clip(spline(times, 1), -0.9 * vmax, 0.9 * vmax)
    a: np.ndarray = np.clip(spline(times, 2), -0.9 * amax, 0.9 * amax)
    v[[0, -1]] = 0.0
    a[[0, -1]] = 0.0
    return v, a


def _outside_limits(traj: ruckig.Trajectory, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    ext = traj.position_extrema
    lo = np.array([e.min for e in ext])
    hi = np.array([e.max for e in ext])
    out: np.ndarray = (lo < lower) | (hi > upper)
    return out


def _segment(
    otg: ruckig.Ruckig,
    inp: ruckig.InputParameter,
    Q: np.ndarray,
    V: np.ndarray,
    A: np.ndarray,
    i: int,
    t_plan: np.ndarray,
    respect_input_times: bool,
    lower: np.ndarray,
    upper: np.ndarray,
) -> tuple[ruckig.Trajectory, np.ndarray, float]:
    """Segment ``i`` (waypoint i -> i + 1) from the states ``V``, ``A`` [rad/s, rad/s^2], the joints
    it takes past a limit (none when it fits) and ruckig's calculation time [s]. A joint that would
    overshoot arrives at rest instead (its target state in ``V``, ``A`` is set to zero).

    Raises:
        TimingError: ruckig refused the segment.
    """
    inp.current_position = Q[i].tolist()
    inp.current_velocity = V[i].tolist()
    inp.current_acceleration = A[i].tolist()
    inp.target_position = Q[i + 1].tolist()
    inp.minimum_duration = float(t_plan[i + 1] - t_plan[i]) if respect_input_times else None
    traj = ruckig.Trajectory(len(Q[i]))
    spent = 0.0
    over = np.zeros(len(Q[i]), dtype=bool)
    for _ in range(2):
        inp.target_velocity = V[i + 1].tolist()
        inp.target_acceleration = A[i + 1].tolist()
        tic = time.perf_counter()
        result = otg.calculate(inp, traj)
        spent += time.perf_counter() - tic
        if result != ruckig.Result.Working:
            raise TimingError(i, code=result)
        over = _outside_limits(traj, lower, upper)
        if not over.any():
            break
        V[i + 1, over] = 0.0
        A[i + 1, over] = 0.0
    return traj, over, spent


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
    t_plan, spline = _stretched_times(Q, t_in, (vmax, amax, jmax), s)
    V, A = _waypoint_states(spline, t_plan, vmax, amax)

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
    calc = 0.0
    i = 0
    while i < len(Q) - 1:
        traj, over, spent = _segment(otg, inp, Q, V, A, i, t_plan, s.respect_input_times, lower, upper)
        calc += spent
        if not over.any():
            segments.append(traj)
            i += 1
            continue
        moving = over & ((V[i] != 0.0) | (A[i] != 0.0))
        if i == 0 or not moving.any():
            joints = np.flatnonzero(over)
            dof_left = adapter.embodiment.arms["left"].dof
            culprits = tuple(a for a in ARMS if np.any((joints < dof_left) == (a == "left")))
            raise TimingError(i, joints=tuple(int(j) for j in joints), arms=culprits)
        # Still past a limit though it arrives at rest: it came in too fast, so it comes to rest on
        # those joints at the waypoint before, and the segment into that one is timed again.
        V[i, moving] = 0.0
        A[i, moving] = 0.0
        segments.pop()
        i -= 1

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
