"""ruckig timing: one timeline, limits, and no path to the cloud waypoint API."""

from __future__ import annotations

import ast
import socket
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import ruckig

import binomap_adapters
import binomap_planners
from binomap_core import plugins
from binomap_planners import timing

CLOUD_ATTRIBUTE = "intermediate" + "_positions"


class RecordingInput(ruckig.InputParameter):  # type: ignore[misc]
    """An InputParameter that fails the test if the cloud-waypoint attribute is ever set."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name == CLOUD_ATTRIBUTE:
            raise AssertionError("the ruckig cloud waypoint API was reached")
        super().__setattr__(name, value)


def _path(n: int = 30) -> dict[str, np.ndarray]:
    robot = plugins.get("robot", "dual_panda")
    s = np.linspace(0.0, 1.0, n)[:, None]
    return {arm: robot.embodiment.arms[arm].home + 0.3 * np.sin(np.pi * s) for arm in ("left", "right")}


def test_no_code_path_sets_intermediate_waypoints(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_network(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("network access attempted")

    monkeypatch.setattr(timing.ruckig, "InputParameter", RecordingInput)
    monkeypatch.setattr(socket.socket, "connect", no_network)
    robot = plugins.get("robot", "dual_panda")
    timed = timing.time_joint_path(robot, _path(), np.linspace(0.0, 2.0, 30))
    assert timed.trajectory.duration >= 2.0 - 1e-9


def test_no_source_mentions_the_cloud_attribute() -> None:
    for package in (binomap_planners, binomap_adapters):
        for path in Path(next(iter(package.__path__))).rglob("*.py"):
            tree = ast.parse(path.read_text())
            names = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
            names |= {
                n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
            }
            assert CLOUD_ATTRIBUTE not in names, path


def test_shared_timeline_respects_limits_and_input_times() -> None:
    robot = plugins.get("robot", "dual_panda")
    times = np.linspace(0.0, 3.0, 30)
    timed = timing.time_joint_path(robot, _path(), times, timing.TimingSettings(control_rate_hz=200.0))
    traj = timed.trajectory
    assert np.all(np.diff(timed.waypoint_times) >= np.diff(times) - 1e-9)
    assert np.allclose(np.diff(traj.times)[:-1], 1 / 200.0)
    for arm in ("left", "right"):
        spec = robot.embodiment.arms[arm]
        assert np.all(np.abs(traj.arms[arm].velocities) <= spec.max_velocity * (1 + 1e-9))
        assert np.allclose(traj.arms[arm].positions[-1], _path()[arm][-1])


def test_mismatched_waypoint_counts_are_rejected() -> None:
    robot = plugins.get("robot", "dual_panda")
    q = _path()
    q["right"] = q["right"][:-1]
    with pytest.raises(ValueError, match="same number"):
        timing.time_joint_path(robot, q)


def _dense_path(robot: Any, n: int, amplitude: float, noise: float) -> dict[str, np.ndarray]:
    """A 30 Hz sweep of both arms with seeded joint noise [rad], like a learned primitive's IK."""
    rng = np.random.default_rng(0)
    s = np.linspace(0.0, 1.0, n)[:, None]
    sweep = amplitude * (1.0 - np.cos(2.0 * np.pi * s))
    return {
        arm: robot.embodiment.arms[arm].home + sweep + noise * rng.standard_normal((n, 7))
        for arm in ("left", "right")
    }


def test_a_path_within_the_limits_keeps_its_input_times() -> None:
    """Waypoints every 33 ms whose spline is well within the limits: no segment is stretched
    (targets estimated waypoint by waypoint used to run such paths several times slower)."""
    robot = plugins.get("robot", "dual_panda")
    times = np.arange(240) / 30.0
    timed = timing.time_joint_path(robot, _dense_path(robot, 240, 0.2, 0.0), times)
    assert np.allclose(timed.waypoint_times, times, atol=1e-6)


def test_a_path_beyond_the_limits_is_stretched_and_stays_within_them() -> None:
    """The same sweep with centimetre-scale joint noise asks for accelerations and jerks far beyond
    the Panda's: the timeline stretches, and the sampled result keeps every limit."""
    robot = plugins.get("robot", "dual_panda")
    times = np.arange(240) / 30.0
    timed = timing.time_joint_path(
        robot, _dense_path(robot, 240, 0.2, 5e-3), times, timing.TimingSettings(control_rate_hz=500.0)
    )
    assert timed.waypoint_times[-1] > 1.2 * times[-1]
    traj = timed.trajectory
    dt = np.diff(traj.times)
    for arm in ("left", "right"):
        spec = robot.embodiment.arms[arm]
        a = traj.arms[arm]
        assert np.all(np.abs(a.velocities) <= spec.max_velocity * (1 + 1e-6))
        assert np.all(np.abs(a.accelerations) <= spec.max_acceleration * (1 + 1e-6))
        jerk = np.abs(np.diff(a.accelerations, axis=0)) / dt[:, None]
        assert np.all(jerk[:-1] <= spec.max_jerk * (1 + 1e-3))


def test_a_joint_rushing_at_its_limit_is_slowed_before_it_and_stays_within_it() -> None:
    """A joint that reaches a waypoint just short of its upper limit at speed would overshoot the
    limit on the way to the next, whatever its target state there: it comes to rest at the
    waypoint before instead (such a path used to fail with ``position limits exceeded``)."""
    robot = plugins.get("robot", "dual_panda")
    lower, upper, *_ = timing._limits(robot, timing.TimingSettings().limit_scale)
    q = {arm: np.tile(robot.embodiment.arms[arm].home, (12, 1)) for arm in ("left", "right")}
    top = upper[0] - 0.002  # the left arm's first joint
    q["left"][:, 0] = np.concatenate([np.linspace(top - 0.6, top, 10), [top + 0.001, top - 0.2]])
    times = np.concatenate([np.linspace(0.0, 0.3, 10), [0.32, 0.9]])  # 2 rad/s, near its maximum
    timed = timing.time_joint_path(robot, q, times)
    left = timed.trajectory.arms["left"].positions
    assert np.all(left[:, 0] <= upper[0] + 1e-9) and np.all(left[:, 0] >= lower[0] - 1e-9)
    np.testing.assert_allclose(left[-1], q["left"][-1], atol=1e-9)


class RefusingRuckig:
    """A ruckig solver that refuses every segment with one result code."""

    def __init__(self, dofs: int) -> None:
        self.dofs = dofs

    def calculate(self, inp: Any, traj: Any) -> ruckig.Result:
        return ruckig.Result.ErrorExecutionTimeCalculation


def test_a_refused_segment_keeps_ruckigs_result_code(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(timing.ruckig, "Ruckig", RefusingRuckig)
    robot = plugins.get("robot", "dual_panda")
    with pytest.raises(timing.TimingError, match="ErrorExecutionTimeCalculation") as caught:
        timing.time_joint_path(robot, _path(), np.linspace(0.0, 2.0, 30))
    assert caught.value.code is ruckig.Result.ErrorExecutionTimeCalculation
    assert caught.value.segment == 0 and caught.value.joints == () and caught.value.arms == ()


def test_a_waypoint_past_a_limit_names_its_joints_and_arm() -> None:
    robot = plugins.get("robot", "dual_panda")
    q = {arm: np.tile(robot.embodiment.arms[arm].home, (2, 1)) for arm in ("left", "right")}
    q["right"][1, 2] = robot.embodiment.arms["right"].upper[2] + 0.3
    with pytest.raises(timing.TimingError, match="position limits") as caught:
        timing.time_joint_path(robot, q)
    left_dof = robot.embodiment.arms["left"].dof
    assert caught.value.code is None and caught.value.joints == (left_dof + 2,)
    assert caught.value.arms == ("right",)
