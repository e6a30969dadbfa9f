"""The rollout runner end to end (one proven pair), its failure paths, seeds, results, video and CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from binomap_core import plugins
from binomap_core.errors import UnreachablePose, UnsafeTrajectory
from binomap_core.models import BimanualPrimitive, PoseTrajectory
from binomap_core.models.outcome import Outcome
from binomap_core.nominal import TrialPlacement, get_nominal_motion
from binomap_core.objects import get_category
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.execution import RolloutRunner, TrialSpec
from binomap_core.runtime.execution.clearance import tilt_away
from binomap_core.runtime.execution.runner import OBJECT_LABEL, RunnerSettings
from binomap_core.runtime.execution.trials import run_series, trial_seeds
from binomap_core.runtime.execution.video import FrameRecorder, VideoSettings
from binomap_core.runtime.world import PlacedObject, World, WorldLayout
from binomap_core.tasks import get_task_pair
from binomap_skills.wrapping.pairs import BALL_CARRY_XY_M
from tests.conftest import TRIAL_KEYS
from tests.test_adapt import box_cloud, synthetic_primitive


def test_ball_wrap_succeeds_end_to_end_and_reports_link_frame_poses(runner: RolloutRunner) -> None:
    pair = get_task_pair("wrapping-ball")
    size = get_category("ball").base
    placement = TrialPlacement(0.01, -0.01, 0.0)
    result = runner.run(
        TrialSpec(pair, size, placement, get_nominal_motion(pair.name).build(size, placement), 3)
    )
    assert result.success, result.failure_reason
    start, end = np.array(result.initial_object_pose.position), np.array(result.final_object_pose.position)
    table_top = runner.adapter.embodiment.table.top_height_m
    assert start[2] == pytest.approx(table_top, abs=2e-3)  # link frame at the footprint, not the COM
    assert np.linalg.norm(end[:2] - start[:2] - BALL_CARRY_XY_M) < 0.02
    assert 0.0 < result.peak_force_n < pair.max_force_n
    assert set(result.to_dict()) >= TRIAL_KEYS


def test_a_resting_object_sleeps_and_a_finger_wakes_it(runner: RolloutRunner) -> None:
    pair = get_task_pair("wrapping-ball")
    size = get_category("ball").base
    placement = TrialPlacement(0.0, 0.0, 0.0)
    spec = TrialSpec(pair, size, placement, get_nominal_motion(pair.name).build(size, placement), 3)
    layout = WorldLayout.single(PlacedObject(OBJECT_LABEL, "ball", size, "upright", placement), pair.physics)
    backend = runner.backend(pair.physics)
    for allow, expect_frozen in ((False, False), (True, True)):
        world = World(backend, layout, 0, allow)
        backend.step(round(3.0 / pair.physics.timestep_s))  # longer than Bullet's 2 s sleep timeout
        body = world.spawned(OBJECT_LABEL).body_id
        speed = np.abs(np.concatenate(backend.client.getBaseVelocity(body))).max()
        assert (speed == 0.0) == expect_frozen, speed
    sleepy = RolloutRunner(runner.adapter, RunnerSettings(allow_sleeping=True))
    try:
        results = [r.run(spec) for r in (sleepy, runner)]
    finally:
        sleepy.close()
    # the approach outlasts the sleep timeout, so the sleeping ball was woken by the fingers
    assert all(r.success for r in results), [r.failure_reason for r in results]
    ends = [np.array(r.final_object_pose.position) for r in results]
    assert np.linalg.norm(ends[0] - ends[1]) < 1e-3


def test_the_arms_approach_together_and_one_at_a_time_when_together_they_meet(
    runner: RolloutRunner, monkeypatch: pytest.MonkeyPatch
) -> None:
    pair = get_task_pair("wrapping-ball")
    size = get_category("ball").base
    placement = TrialPlacement(0.0, 0.0, 0.0)
    motion = get_nominal_motion(pair.name).build(size, placement)
    start = {a: runner.adapter.embodiment.arms[a].home for a in ("left", "right")}
    together = runner.plan(start, motion).trajectory
    moving = [np.abs(together.arms[a].positions - start[a]).max(axis=1) > 1e-3 for a in ("left", "right")]
    assert np.any(moving[0] & moving[1])  # both arms leave home at the same instants
    real_plan, orders = runner._plan, []

    entries = []

    def meeting(entry, approach, seed):  # type: ignore[no-untyped-def]
        orders.append(approach.one_arm_at_a_time)
        entries.append(entry)
        if not approach.one_arm_at_a_time:
            raise UnsafeTrajectory("inter_arm_gap", "both", 1.0, 0.001, 0.005)
        return real_plan(entry, approach, seed)

    monkeypatch.setattr(runner, "_plan", meeting)
    planned = runner.plan(start, motion)
    assert orders == [False, True]
    assert entries[0] is entries[1]  # the via configurations are searched for once
    arms = [
        np.abs(planned.trajectory.arms[a].positions - start[a]).max(axis=1) > 1e-3 for a in ("left", "right")
    ]
    first_moves = [int(np.argmax(m)) for m in arms]
    assert max(first_moves) > min(first_moves) + 10  # one arm waits for the other


def test_a_via_configuration_whose_line_leaves_the_box_comes_last(runner: RolloutRunner) -> None:
    from binomap_planners.approach import ApproachSettings, _line_configurations, via_configuration

    arm, s = runner.ik.arms["right"], ApproachSettings()
    home = runner.adapter.embodiment.arms["right"].home
    target = arm.fk(home)
    target[:3, 3] += [0.05, -0.10, -0.15]
    path = target[None]
    first = via_configuration(arm, home, path, s)
    assert first.inside  # no box: every line counts as inside
    line = np.stack([arm.fk(q) for q in _line_configurations(home, first.q, s)])

    def not_that_line(poses: np.ndarray) -> bool:
        return poses.shape != line.shape or not np.allclose(poses, line, atol=1e-9)

    other = via_configuration(arm, home, path, s, not_that_line)
    assert other.inside and not np.allclose(other.q, first.q, atol=1e-3)
    assert np.allclose(arm.fk(other.q)[:3, 3], target[:3, 3], atol=1e-3)
    nowhere = via_configuration(arm, home, path, s, lambda poses: False)
    assert not nowhere.inside  # every line leaves: the best of them all the same


def test_the_via_search_follows_the_least_swing_first_and_stops_at_a_roomy_one(
    runner: RolloutRunner, monkeypatch: pytest.MonkeyPatch
) -> None:
    from binomap_core.errors import UnreachablePose
    from binomap_planners import approach

    arm, s = runner.ik.arms["right"], approach.ApproachSettings()
    home = runner.adapter.embodiment.arms["right"].home
    target = arm.fk(home)
    target[:3, 3] += [0.05, -0.05, -0.05]
    path = np.repeat(target[None], 6, axis=0)
    path[:, 2, 3] -= np.linspace(0.0, 0.05, 6)  # a 5 cm descent
    rng = np.random.default_rng(s.seed)
    seeds = [home] + [rng.uniform(arm.spec.lower, arm.spec.upper) for _ in range(s.branch_candidates)]
    tried: list[np.ndarray] = []
    follows: list[int] = []
    solve = arm.solve_path

    def counted(targets: np.ndarray, seed_q: np.ndarray | None = None) -> object:
        if len(targets) > 1:
            follows.append(len(targets))
        return solve(targets, seed_q)

    monkeypatch.setattr(arm, "solve_path", counted)
    followed, _ = approach._followed(arm, home, path, seeds, tried, s, None, None)
    monkeypatch.undo()
    assert len(tried) > 1 and len(follows) < len(tried)  # not every solution was followed
    chosen = approach._least_swing(followed, s)
    assert chosen.margin_rad >= s.limit_margin_rad
    for q in tried:  # every solution that swings less fails to follow the path, or has no room
        if float(np.max(np.abs(q - home))) >= chosen.swing_rad:
            continue
        entry = np.stack([arm.fk(p) for p in approach._line_configurations(home, q, s)])
        try:
            qs = arm.solve_path(np.concatenate([entry, path[1:]]), seed_q=home).q
        except UnreachablePose:
            continue
        assert np.min(np.minimum(qs - arm.spec.lower, arm.spec.upper - qs)) < s.limit_margin_rad


def test_a_motion_refused_for_the_inter_arm_gap_is_planned_on_another_branch(
    runner: RolloutRunner, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The ball's wrap (no primary arm) with its first plan refused: the left arm enters on another
    branch, the right keeps its own; with no branches allowed the refusal stands."""
    motion = get_nominal_motion("wrapping-ball").build(
        get_category("ball").base, TrialPlacement(0.0, 0.0, 0.0)
    )
    start = {a: runner.adapter.embodiment.arms[a].home for a in ("left", "right")}
    first = runner._entry(start, motion, None)
    plan = runner._plan_entry
    seen = []

    def refuse_the_first_branch(entry, seed_from_start):  # type: ignore[no-untyped-def]
        seen.append(entry)
        if all(np.allclose(entry.goal[a], first.goal[a]) for a in ("left", "right")):
            raise UnsafeTrajectory("inter_arm_gap", "both", 1.0, 0.004, 0.005, "distance [m]")
        return plan(entry, seed_from_start)

    monkeypatch.setattr(runner, "_plan_entry", refuse_the_first_branch)
    planned = runner.plan_skill(start, motion)
    assert len(seen) == 2 and planned.primitive_from > 0
    assert not np.allclose(seen[-1].goal["left"], first.goal["left"], atol=1e-2)
    assert np.array_equal(seen[-1].goal["right"], first.goal["right"])
    monkeypatch.setattr(runner, "settings", RunnerSettings(gap_branches=0))
    with pytest.raises(UnsafeTrajectory, match="inter_arm_gap"):
        runner.plan_skill(start, motion)


def test_an_unreachable_motion_is_a_failed_trial_not_an_exception(runner: RolloutRunner) -> None:
    pair = get_task_pair("wrapping-ball")
    size = get_category("ball").base
    far = get_nominal_motion(pair.name).build(size, TrialPlacement(0.9, 0.0, 0.0))
    result = runner.run(TrialSpec(pair, size, TrialPlacement(0.0, 0.0, 0.0), far, 0))
    assert not result.success and result.failure_reason.startswith("unreachable")
    assert result.outcome is Outcome.UNREACHABLE and result.evidence.waypoint is not None
    assert len(result.evidence.arms) == 1 and result.evidence.arms[0] in result.failure_reason
    assert result.initial_object_pose == result.final_object_pose


def test_trial_seeds_and_placements_are_deterministic_and_in_range() -> None:
    assert trial_seeds(7, 5) == trial_seeds(7, 5) and trial_seeds(7, 5) != trial_seeds(8, 5)
    assert len(set(trial_seeds(0, 20))) == 20
    pair = get_task_pair("pivoting-box")
    for seed in trial_seeds(1, 10):
        pl = pair.placements.sample(seed)
        assert pair.placements.contains(pl) and pl == pair.placements.sample(seed)
    with pytest.raises(ValueError, match="trials"):
        trial_seeds(0, 0)


def test_series_result_has_the_bench_keys(runner: RolloutRunner) -> None:
    pair = get_task_pair("wrapping-ball")
    size = get_category("ball").resolve_size({"radius": 0.09})
    series = run_series(runner, pair, get_nominal_motion(pair.name), [size], seed=0, trials=1)
    data = series.to_dict()
    assert {
        "skill",
        "object",
        "robot",
        "level",
        "trials",
        "successes",
        "success_rate",
        "wall_s",
        "per_trial",
    } <= set(data)
    assert data["trials"] == 1 and data["level"] == "category" and len(data["per_trial"]) == 1


def test_videos_of_the_xarm_look_from_its_open_side() -> None:
    assert VideoSettings.for_robot("dual_panda") == VideoSettings()
    xarm = VideoSettings.for_robot("dual_xarm6")
    assert xarm.eye_task_m[0] > 0.0 > VideoSettings().eye_task_m[0]  # its torso stands on -x
    assert RolloutRunner(plugins.get("robot", "dual_xarm6")).video == xarm


def test_frame_recorder_writes_an_mp4(runner: RolloutRunner, tmp_path: Path) -> None:
    backend = runner.backend(get_task_pair("wrapping-ball").physics)
    recorder = FrameRecorder(backend, VideoSettings(width=64, height=48))
    recorder.capture()
    recorder.capture()
    out = tmp_path / "trial.mp4"
    recorder.write(out)
    assert out.stat().st_size > 0
    with pytest.raises(ValueError, match="16 px"):
        VideoSettings(width=8)


def test_a_video_records_the_same_rollout_as_without_one(runner: RolloutRunner, tmp_path: Path) -> None:
    pair = get_task_pair("wrapping-ball")
    size = get_category("ball").base
    placement = TrialPlacement(0.01, 0.0, 0.0)
    spec = TrialSpec(pair, size, placement, get_nominal_motion(pair.name).build(size, placement), 3)
    filmed = RolloutRunner(runner.adapter, video=VideoSettings(width=32, height=24))
    try:
        results = [runner.run(spec), filmed.run(spec, tmp_path / "trial.mp4")]
    finally:
        filmed.close()
    # frames are rendered between physics steps: the same steps run, to the last bit
    assert results[0].final_object_pose == results[1].final_object_pose
    assert results[0].peak_force_n == results[1].peak_force_n
    assert (tmp_path / "trial.mp4").stat().st_size > 0


def test_cli_nominal_runs_a_pair_and_prints_the_bench_keys(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(
        ["nominal", "--skill", "wrapping", "--object", "ball", "--trials", "1", "--seed", "2", "--json"]
    )
    data = json.loads(capsys.readouterr().out)
    assert (
        code == 0
        and data["skill"] == "wrapping"
        and data["object"] == "ball"
        and data["robot"] == "dual_panda"
    )
    assert set(data["per_trial"][0]) >= TRIAL_KEYS


def test_cli_nominal_unknown_pair_is_an_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["nominal", "--skill", "wrapping", "--object", "teapot", "--trials", "1"]) == 2
    assert "unknown task pair" in capsys.readouterr().err


def _pivot() -> BimanualPrimitive:
    return synthetic_primitive("pivoting", box_cloud((0.06, 0.10, 0.08)), "box", 0.04)


def _turn_deg(a: PoseTrajectory, b: PoseTrajectory) -> np.ndarray:
    rel = Rotation.from_quat(a.quaternions).inv() * Rotation.from_quat(b.quaternions)
    return np.degrees(rel.magnitude())


def test_a_tilted_support_keeps_its_contact_points_and_swings_its_wrist_away() -> None:
    base = _pivot()
    turned = tilt_away(base, "left", np.radians(5.0))
    np.testing.assert_array_equal(turned.left.positions, base.left.positions)
    assert turned.right is base.right
    np.testing.assert_allclose(_turn_deg(base.left, turned.left), 5.0, atol=1e-9)
    away = np.mean(base.left.positions - base.right.positions, axis=0)
    away[2] = 0.0
    away /= np.linalg.norm(away)
    wrist = {
        name: traj.positions - 0.15 * traj.matrices()[:, :3, 1]
        for name, traj in (("base", base.left), ("turned", turned.left))
    }
    moved = (wrist["turned"] - wrist["base"]) @ away
    # The wrist swings on a 15 cm lever r about an axis normal to r and "away" (d): it moves along d by
    # |r| (sin a |r^ x d| - (1 - cos a) r^.d).
    behind = -base.left.matrices()[:, :3, 1]
    a = np.radians(5.0)
    lean = np.linalg.norm(np.cross(behind, away), axis=1)
    expected = 0.15 * (np.sin(a) * lean - (1.0 - np.cos(a)) * (behind @ away))
    np.testing.assert_allclose(moved, expected, rtol=1e-6)
    assert np.all(moved > 0.0)
    same_place = base.model_copy(update={"right": base.right.with_positions(base.left.positions)})
    with pytest.raises(ValueError, match="not apart"):
        tilt_away(same_place, "left", 0.1)


def test_a_support_hand_within_the_inter_arm_gap_is_turned_away_and_the_primary_kept(
    runner: RolloutRunner, monkeypatch: pytest.MonkeyPatch
) -> None:
    from types import SimpleNamespace

    base = _pivot()
    tried: list[float] = []
    planned = object()

    def entry_of(start, motion, safety, avoid=None, found=None, search=("left", "right")):  # type: ignore[no-untyped-def]
        return SimpleNamespace(motion=motion, found=found, search=tuple(search))

    def within_gap_below_6_deg(entry, seed_from_start):  # type: ignore[no-untyped-def]
        assert entry.motion.right is base.right
        turn = float(_turn_deg(base.left, entry.motion.left).max())
        tried.append(round(turn, 6))
        if turn > 1e-6:  # the primary keeps the untouched motion's via configuration
            assert entry.search == ("left",) and entry.found.motion is base
        if turn < 6.0 - 1e-6:
            raise UnsafeTrajectory("inter_arm_gap", "both", 1.0, 0.0046, 0.005)
        return planned

    monkeypatch.setattr(runner, "_entry", entry_of)
    monkeypatch.setattr(runner, "_plan_entry", within_gap_below_6_deg)
    monkeypatch.setattr(runner, "settings", RunnerSettings(gap_branches=0))  # the turns alone
    assert runner.plan_skill({}, base) is planned
    assert tried == [0.0, 3.0, 6.0]

    tried.clear()
    cooperative = base.model_copy(
        update={"skill": "wrapping", "category": "cooperative", "primary_arm": None}
    )
    with pytest.raises(UnsafeTrajectory, match="inter_arm_gap"):
        runner.plan({}, cooperative)
    assert tried == [0.0]

    def unreachable_when_turned(start, motion, safety, avoid=None, found=None, search=("left", "right")):  # type: ignore[no-untyped-def]
        if motion is not base:
            raise UnreachablePose("left", 3, np.eye(4), 0.01, 0.0)
        return SimpleNamespace(motion=motion)

    def refused(entry, seed_from_start):  # type: ignore[no-untyped-def]
        raise UnsafeTrajectory("inter_arm_gap", "both", 1.0, 0.0046, 0.005)

    monkeypatch.setattr(runner, "_entry", unreachable_when_turned)
    monkeypatch.setattr(runner, "_plan_entry", refused)
    with pytest.raises(UnsafeTrajectory, match="inter_arm_gap"):
        runner.plan({}, base)  # a turn that cannot be reached leaves the refusal as it was
