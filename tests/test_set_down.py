"""The guarded set-down: where a motion's final descent starts, when the guard stops it, and what
the runner does then (the hands rise; a guard that never fires leaves the rollout as it was)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from binomap_core.errors import ConfigError
from binomap_core.models import Arm
from binomap_core.nominal import TrialPlacement, get_nominal_motion
from binomap_core.objects import get_category
from binomap_core.runtime.execution import RolloutRunner
from binomap_core.runtime.execution.runner import OBJECT_LABEL, RunnerSettings
from binomap_core.runtime.execution.set_down import SetDownGuard, SetDownSettings, set_down_start_s
from binomap_core.runtime.world import PlacedObject, World, WorldLayout
from binomap_core.tasks import get_task_pair
from binomap_planners.pipeline import PlannedMotion

UP = np.array([0.0, 0.0, 1.0])
SETTINGS = SetDownSettings()


def _planned(heights: np.ndarray) -> PlannedMotion:
    """A motion whose two hands are both at ``heights`` (N,) [m], one waypoint a second."""
    poses = np.tile(np.eye(4), (len(heights), 1, 1))
    poses[:, 2, 3] = heights
    return PlannedMotion(None, {"left": poses, "right": poses}, {}, np.arange(len(heights), dtype=float))  # type: ignore[arg-type]


def test_the_final_descent_starts_after_the_slow_lowering_before_it() -> None:
    """A lift, a slow lowering of 10 cm with a 1 mm turn at its end (a grip that turns and lowers
    the object), a steep 11 cm set-down, a level release and the retreat's rise: the guard starts
    at the top of the set-down, not at the lift's peak."""
    lift = np.linspace(0.80, 0.91, 5)
    lowering = np.linspace(0.91, 0.8176, 8)[1:]
    turn = [0.8185]
    set_down = np.linspace(0.8185, 0.7026, 6)[1:]
    release = [0.7026, 0.7026]
    retreat = [0.73, 0.78, 0.85]
    heights = np.concatenate([lift, lowering, turn, set_down, release, retreat])
    start = set_down_start_s(_planned(heights), UP, SETTINGS)
    assert start == float(len(lift) + len(lowering))  # the waypoint of the turn


def test_an_end_that_lowers_less_than_the_drop_is_no_set_down() -> None:
    heights = np.concatenate([np.linspace(0.7, 0.8, 5), np.linspace(0.8, 0.77, 4)[1:], [0.77, 0.85]])
    assert set_down_start_s(_planned(heights), UP, SETTINGS) is None
    assert set_down_start_s(_planned(heights), UP, replace(SETTINGS, drop_m=0.02)) == 4.0


def test_a_push_whose_only_descent_is_the_approach_sets_nothing_down() -> None:
    """The hands come down 15 cm from home onto the object, push it at one height and retreat: the
    descent ends before the primitive starts (waypoint 4), so nothing is guarded."""
    heights = np.concatenate([np.linspace(0.85, 0.70, 5), [0.70] * 4, [0.74, 0.80]])
    assert set_down_start_s(_planned(heights), UP, SETTINGS) == 0.0
    assert set_down_start_s(_planned(heights), UP, SETTINGS, primitive_from=4) is None


def test_the_settings_are_checked() -> None:
    with pytest.raises(ConfigError):
        SetDownSettings(free_s=0.0)
    with pytest.raises(ConfigError):
        SetDownSettings(step_tolerance_m=-1e-3)


class _Contacts:
    """A world whose object is touched by the arms of a script, one entry per call."""

    def __init__(self, script: list[tuple[Arm, ...]]) -> None:
        self.script = script

    def touching_arms(self, name: str) -> tuple[Arm, ...]:
        return self.script.pop(0)


def test_the_guard_stops_at_a_touch_after_the_object_was_free() -> None:
    """Held at the start, let go, touched again after 0.05 s (a flicker: no stop), free again for
    0.1 s, touched: the stop comes at that touch, and never before the guard's start."""
    held, free = ("left", "right"), ()
    script: list[tuple[Arm, ...]] = [held, held, free, free, ("left",), free, free, free, ("right",)]
    guard = SetDownGuard(_Contacts(script), "basket", 1.0, SETTINGS)  # type: ignore[arg-type]
    assert not guard(0.5)  # before the start: no contact query
    times = [1.0, 1.05, 1.10, 1.15, 1.20, 1.25, 1.30, 1.35, 1.40]
    fired = [guard(t) for t in times]
    assert fired == [False] * 8 + [True]
    assert guard.stopped_s == 1.40 and script == []


def _ball_world(runner: RolloutRunner) -> World:
    pair = get_task_pair("wrapping-ball")
    size = get_category("ball").base
    layout = WorldLayout.single(
        PlacedObject(OBJECT_LABEL, "ball", size, "upright", TrialPlacement(0, 0, 0)), pair.physics
    )
    world = runner.world(layout, 3)
    world.settle(0.2, 2.0)
    return world


def _ball_plan(runner: RolloutRunner, world: World) -> PlannedMotion:
    pair = get_task_pair("wrapping-ball")
    size = get_category("ball").base
    motion = get_nominal_motion(pair.name).build(size, TrialPlacement(0, 0, 0))
    return runner.plan(world.joint_positions(), motion, world.backend.safety)


@pytest.mark.slow
def test_a_guard_that_never_fires_leaves_the_rollout_as_it_was(runner: RolloutRunner) -> None:
    """The ball is carried, set down 3 cm lower and let go, and never touched again: guarded from
    the start of that set-down (a drop of 2 cm counting as one), its rollout ends on the same poses,
    bit for bit, as unguarded."""
    ends = []
    for guarded in (False, True):
        world = _ball_world(runner)
        planned = _ball_plan(runner, world)
        start = set_down_start_s(planned, UP, replace(SETTINGS, drop_m=0.02)) if guarded else None
        assert (start is not None) == guarded
        done = runner.execute_skill(world, planned.trajectory, OBJECT_LABEL, start)
        assert done.stopped_s is None and done.rise is None
        ends.append((world.pose(OBJECT_LABEL), world.joint_positions()))
    assert np.array_equal(ends[0][0], ends[1][0])
    assert all(np.array_equal(ends[0][1][a], ends[1][1][a]) for a in ("left", "right"))


@pytest.mark.slow
def test_a_stopped_set_down_raises_the_hands_clear(runner: RolloutRunner) -> None:
    """Guarded from the start of the ball's motion, the object is free while the hands approach, so
    their first touch (the squeeze) stops the motion; both hands then rise by ``rise_m``."""
    guarded = RolloutRunner(runner.adapter, RunnerSettings(set_down=SetDownSettings(free_s=0.05)))
    world = _ball_world(guarded)
    planned = _ball_plan(guarded, world)
    done = guarded.execute_skill(world, planned.trajectory, OBJECT_LABEL, 0.0)
    assert done.stopped_s is not None and done.stopped_s < planned.trajectory.duration - 1.0
    assert done.motion.log.stopped and done.rise is not None
    before = {a: done.motion.log.tcp_poses[a][-1, :3] for a in ("left", "right")}
    after = {a: done.rise.log.tcp_poses[a][-1, :3] for a in ("left", "right")}
    for a in ("left", "right"):
        assert after[a][2] - before[a][2] == pytest.approx(0.10, abs=0.01)
        assert np.linalg.norm(after[a][:2] - before[a][:2]) < 0.01
    guarded.close()
