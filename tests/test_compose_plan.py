"""The task composer's dry-run: every motion planned from the predicted state, nothing moved;
``binomap run --dry-run`` prints it, ``--plan-out`` writes joint_trajectory files that
``binomap export-trajectory`` reads, and a missing primitive is learned on first use."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from binomap_core import plugins
from binomap_core.errors import InputError
from binomap_core.io import load_model, save_model
from binomap_core.models import ARMS, BimanualPrimitive, JointTrajectory
from binomap_core.models.outcome import Outcome
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.compose import load_task
from binomap_core.runtime.compose.motions import MotionPlan
from binomap_core.runtime.compose.planning import TaskPlan, plan
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.world import WorldLayout
from tests.test_bench_support import fixture_primitive

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "tasks"
TASK = """\
kind: task
schema_version: 1
name: flip-two-bowls
scene: {scene}
steps:
  - skill: pivoting
    object: bowl_a
    primitive: pivoting-bowl.json
  - skill: pivoting
    object: bowl_b
    primitive: pivoting-bowl.json
  - check: upright
    object: bowl_a
  - move: home
"""


@pytest.fixture(scope="session")
def bowl_primitive() -> BimanualPrimitive:
    """The nominal pivoting-bowl motion with o_base attached: planned and adapted like a learned
    primitive, without learning one."""
    return fixture_primitive("pivoting-bowl")


def _task_dir(tmp: Path, primitive: BimanualPrimitive, bowl_a_xy: str | None = None) -> Path:
    """A folder holding the two-bowl scene (bowl_a moved to ``bowl_a_xy`` if given), a task on it
    and its primitive file; the task file's path."""
    scene = (EXAMPLES / "two_bowls.yaml").read_text()
    if bowl_a_xy is not None:
        scene = scene.replace("position_xy_m: [0.65, 0.0]", f"position_xy_m: [{bowl_a_xy}]")
    (tmp / "scene.yaml").write_text(scene)
    save_model(primitive, tmp / "pivoting-bowl.json")
    task = tmp / "task.yaml"
    task.write_text(TASK.format(scene="scene.yaml"))
    return task


@pytest.fixture(scope="session")
def two_bowls(tmp_path_factory: pytest.TempPathFactory, bowl_primitive: BimanualPrimitive) -> Path:
    return _task_dir(tmp_path_factory.mktemp("plan"), bowl_primitive)


@pytest.fixture(scope="session")
def dry_run(two_bowls: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[int, dict[str, Any], Path]:
    """``binomap run --dry-run --plan-out DIR --json`` on the two-bowl task, once."""
    out = tmp_path_factory.mktemp("plan-out") / "motions"
    code, data = _cli(["run", str(two_bowls), "--dry-run", "--plan-out", str(out)])
    return code, data, out


def _cli(argv: list[str]) -> tuple[int, dict[str, Any]]:
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main([*argv, "--json"])
    return code, json.loads(buf.getvalue()) if buf.getvalue() else {}


def test_the_dry_run_plans_every_skill_motion_and_exits_0(dry_run: tuple[int, dict[str, Any], Path]) -> None:
    code, data, _ = dry_run
    assert code == 0 and data["feasible"] is True
    motions = data["motions"]
    assert [m["step"] for m in motions] == ["steps[0]", "steps[1]", "steps[3]"]  # a check has none
    assert [m["action"] for m in motions] == ["pivoting bowl_a", "pivoting bowl_b", "move home"]
    assert motions[2]["feasible"] and motions[2]["arms"] == ["left", "right"]
    assert 0.0 < motions[2]["duration_s"] < 10.0
    for m in motions[:2]:
        assert m["feasible"] and m["outcome"] == "success" and m["problem"] == ""
        assert m["arms"] == ["left", "right"]
        assert 5.0 < m["duration_s"] < 60.0
        assert m["location"].endswith(("task.yaml:6:5", "task.yaml:9:5"))
    assert data["duration_s"] == pytest.approx(sum(m["duration_s"] for m in motions))


def test_plan_out_round_trips_through_export_trajectory(
    dry_run: tuple[int, dict[str, Any], Path], tmp_path: Path
) -> None:
    _, data, _ = dry_run
    files = [Path(f) for f in data["plan_out"]]
    assert [f.name for f in files] == ["01-steps_0.json", "02-steps_1.json", "03-steps_3.json"]
    home = plugins.get("robot", "dual_panda").embodiment.arms
    first = load_model(JointTrajectory, files[0])
    second = load_model(JointTrajectory, files[1])
    back = load_model(JointTrajectory, files[2])
    assert first.duration == pytest.approx(data["motions"][0]["duration_s"])
    for arm in ARMS:
        # The first motion starts at home, each next one where the last left the arms; the move
        # ends at home again.
        np.testing.assert_allclose(first.arms[arm].positions[0], home[arm].home, atol=1e-9)
        np.testing.assert_allclose(second.arms[arm].positions[0], first.arms[arm].positions[-1], atol=1e-9)
        np.testing.assert_allclose(back.arms[arm].positions[0], second.arms[arm].positions[-1], atol=1e-9)
        np.testing.assert_allclose(back.arms[arm].positions[-1], home[arm].home, atol=1e-9)
    csv_path = tmp_path / "first.csv"
    assert main(["export-trajectory", str(files[0]), "--format", "csv", "--out", str(csv_path)]) == 0
    rows = list(csv.reader(csv_path.open()))
    assert len(rows) == len(first.times) + 1
    assert float(rows[-1][0]) == pytest.approx(float(first.times[-1]))
    assert [float(v) for v in rows[1][1:8]] == pytest.approx(list(first.arms["left"].positions[0]))


def test_plan_out_refuses_to_overwrite_without_force(
    dry_run: tuple[int, dict[str, Any], Path], two_bowls: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, _, out = dry_run
    before = (out / "01-steps_0.json").read_bytes()
    assert main(["run", str(two_bowls), "--dry-run", "--plan-out", str(out)]) == 2
    assert "exists already; pass --force" in capsys.readouterr().err
    assert (out / "01-steps_0.json").read_bytes() == before


def test_the_plan_moves_nothing(two_bowls: Path) -> None:
    task = load_task(two_bowls)
    runner = RolloutRunner(plugins.get("robot", task.robot))
    try:
        world = runner.world(WorldLayout.from_scene(task.scene))
        poses = {n: world.pose(n) for n in world.names}
        q = world.joint_positions()
        clock = world.backend.time_s
        result = plan(task, world, runner)
        assert world.backend.time_s == clock  # the backend executed nothing
        assert isinstance(result, TaskPlan) and result.feasible and len(result.motions) == 3
        for n in world.names:
            np.testing.assert_array_equal(world.pose(n), poses[n])
        for arm in ARMS:
            np.testing.assert_array_equal(world.joint_positions()[arm], q[arm])
        assert "steps[0]  pivoting bowl_a  left+right" in result.table()
    finally:
        runner.close()


def test_an_unreachable_first_step_is_located_and_exits_1(
    tmp_path: Path, bowl_primitive: BimanualPrimitive
) -> None:
    task = _task_dir(tmp_path, bowl_primitive, bowl_a_xy="0.55, 0.45")  # far out on the left
    code, data = _cli(["run", str(task), "--dry-run"])
    assert code == 1 and data["feasible"] is False
    first = data["motions"][0]
    assert first["outcome"] == Outcome.UNREACHABLE.value
    assert first["evidence"]["waypoint"] is not None and first["evidence"]["arms"]
    assert first["problem"].startswith(f"{task}:6:5: step 'steps[0]' (pivoting bowl_a): unreachable")
    assert f"waypoint {first['evidence']['waypoint']}" in first["problem"]


def test_a_missing_primitive_is_learned_on_first_use(
    tmp_path: Path,
    bowl_primitive: BimanualPrimitive,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    task = _task_dir(tmp_path, bowl_primitive)
    (tmp_path / "pivoting-bowl.json").unlink()
    asked: list[tuple[str, str, str, int]] = []

    def learn(skill: str, category: str, robot: str, seed: int) -> BimanualPrimitive:
        asked.append((skill, category, robot, seed))
        return bowl_primitive

    monkeypatch.setattr("binomap_core.runtime.compose.learning.learn_for_bench", learn)
    assert main(["run", str(task), "--dry-run"]) == 0
    assert asked == [("pivoting", "bowl", "dual_panda", 0)]  # once, though two steps name it
    err = capsys.readouterr().err
    assert "learning the pivoting-bowl primitive on dual_panda" in err and "first use" in err
    assert load_model(BimanualPrimitive, tmp_path / "pivoting-bowl.json").skill == "pivoting"


def test_bad_input_exits_2_before_anything_is_planned(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    shutil.copy(EXAMPLES / "two_bowls.yaml", tmp_path / "scene.yaml")
    bad = tmp_path / "task.yaml"
    bad.write_text(TASK.format(scene="scene.yaml").replace("object: bowl_b", "object: bowl_c"))
    assert main(["run", str(bad), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:10:13" in err and "did you mean 'bowl_b'" in err and "Traceback" not in err


def test_a_plugin_step_type_validates_but_is_refused_before_anything_moves(tmp_path: Path) -> None:
    from binomap_core.runtime.compose.planning import check_runnable
    from tests.test_task_plugins import PLUGIN, TASK

    shutil.copy(EXAMPLES / "two_bowls.yaml", tmp_path)
    path = tmp_path / "t.yaml"
    path.write_text(TASK)
    task = load_task(path, plugins=plugins.build_plugin_manager((PLUGIN,), load_entry_points=False))
    with pytest.raises(
        InputError, match="step 'steps\\[0\\]' of type 'wait' cannot be planned or run"
    ) as info:
        check_runnable(task)
    assert f"{path}:6:5" in str(info.value)


WALK = """\
kind: task
schema_version: 1
name: walk
scene: scene.yaml
steps:
  - perceive: the bowls
    category: bowl
    as: bowls
    all: true
  - for_each: bowls
    as: bowl
    steps:
      - skill: pivoting
        object: "{bowl}"
        primitive: pivoting-bowl.json
        fallback:
          - move: home
  - perceive: a bowl
    category: bowl
    as: one
  - sequence:
      - skill: pivoting
        object: "{one}"
        primitive: pivoting-bowl.json
      - move: home
        arms: left
"""


def test_the_prediction_walks_lists_bindings_and_sequences_in_order(
    two_bowls: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from binomap_core.runtime.compose.motions import MotionPlanner
    from binomap_core.verifiers import Verdict

    planned: list[tuple[str, str]] = []

    def skill(self: MotionPlanner, step: Any, run: Any, name: str, start: Any, cloud: Any) -> Any:
        planned.append((step.id, name))
        return MotionPlan.refused(step, f"{run.skill} {name}", Verdict(True, "not planned here"))

    def move(self: MotionPlanner, step: Any, move: Any, start: Any) -> Any:
        planned.append((step.id, "+".join(move.arms)))
        return MotionPlan.refused(step, "move", Verdict(True, "not planned here"))

    monkeypatch.setattr(MotionPlanner, "skill", skill)
    monkeypatch.setattr(MotionPlanner, "move", move)
    path = two_bowls.with_name("walk.yaml")
    path.write_text(WALK)
    task = load_task(path)
    runner = RolloutRunner(plugins.get("robot", task.robot))
    try:
        result = plan(task, runner.world(WorldLayout.from_scene(task.scene)), runner)
    finally:
        runner.close()
    # for_each goes over every bowl, a single perceive stands for the first; fallbacks hold no motion
    assert planned == [
        ("steps[1].steps[0]", "bowl_a"),
        ("steps[1].steps[0]", "bowl_b"),
        ("steps[3].sequence[0]", "bowl_a"),
        ("steps[3].sequence[1]", "left"),
    ]
    assert len(result.motions) == 4
