"""Closed-loop runs of tasks: each step judged by physics after it runs, the recovery ladder climbed
in order as far as a step allows, ``--no-recovery``, the JSONL record and ``binomap report``."""

from __future__ import annotations

import contextlib
import io
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import imageio.v3 as iio
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from binomap_core import plugins
from binomap_core.io import save_model
from binomap_core.models.outcome import Outcome
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.compose import load_task
from binomap_core.runtime.compose.closed_loop import _Executor, _Tried, run
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.world import World, WorldLayout
from binomap_core.verifiers import Verdict
from tests.test_bench_support import fixture_primitive

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "tasks"
HEAD = "kind: task\nschema_version: 1\nname: {name}\nscene: scene.yaml\nsteps:\n"
POKE = """\
  - perceive: the toppled cup
    category: cup
    as: cup
  - id: poke
    skill: poking
    object: "{cup}"
    primitive: poking-cup.json
    pre:
      - {predicate: on_table, object: "{cup}"}
    post:
      - {predicate: upright, object: "{cup}"}
      - {predicate: at_rest, object: "{cup}"}
  - check: upright
    object: "{cup}"
  - move: home
"""
CHECK_THEN_FALL_BACK = """\
  - id: upright
    check: upright
    object: cup
    fallback:
      - skill: poking
        object: cup
        primitive: poking-cup.json
"""


def _tilt_deg(pose: dict[str, list[float]]) -> float:
    z = Rotation.from_quat(pose["quaternion"]).apply([0.0, 0.0, 1.0])
    return float(np.degrees(np.arccos(np.clip(z[2], -1.0, 1.0))))


@pytest.fixture(scope="session")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The toppled-cup scene, the nominal poking-cup motion as the primitive, and the tasks."""
    tmp = tmp_path_factory.mktemp("run")
    (tmp / "scene.yaml").write_text((EXAMPLES / "toppled_cup.yaml").read_text())
    save_model(fixture_primitive("poking-cup"), tmp / "poking-cup.json")
    (tmp / "poke.yaml").write_text(HEAD.format(name="poke") + POKE)
    (tmp / "fallback.yaml").write_text(HEAD.format(name="fallback") + CHECK_THEN_FALL_BACK)
    return tmp


def _cli(argv: list[str]) -> tuple[int, dict[str, Any]]:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main([*argv, "--json"])
    return code, json.loads(buf.getvalue()) if buf.getvalue() else {}


@pytest.fixture(scope="session")
def poked(folder: Path) -> tuple[int, dict[str, Any], Path]:
    record = folder / "poke.jsonl"
    code, data = _cli(["run", str(folder / "poke.yaml"), "--record", str(record)])
    return code, data, record


def test_a_run_judges_every_step_by_physics(poked: tuple[int, dict[str, Any], Path]) -> None:
    code, data, _ = poked
    assert code == 0 and data["success"] is True
    steps = {s["step"]: s for s in data["steps"]}
    assert list(steps) == ["steps[0]", "poke", "steps[2]", "steps[3]"]
    home = steps["steps[3]"]
    assert home["type"] == "move" and home["success"] and home["attempts"][0]["motion"]["duration_s"] > 0.5
    poke = steps["poke"]
    assert poke["outcome"] == "success" and poke["recovery"] is None
    assert [a["rung"] for a in poke["attempts"]] == ["first"]
    motion = poke["attempts"][0]["motion"]
    assert motion["feasible"] and motion["duration_s"] > 1.0
    # The cup lay on its side and stands after the poke: the physics moved it.
    assert _tilt_deg(steps["steps[0]"]["poses"]["cup"]) > 60.0
    assert _tilt_deg(poke["poses"]["cup"]) < 20.0


def test_the_record_is_a_versioned_event_log_that_report_reads(
    poked: tuple[int, dict[str, Any], Path], capsys: pytest.CaptureFixture[str]
) -> None:
    _, data, record = poked
    lines = [json.loads(line) for line in record.read_text().splitlines()]
    header = lines[0]
    assert header["kind"] == "task_record" and header["schema_version"] == 1
    assert header["task"] == "poke" and header["recovery"] is True and header["seed"] is None
    assert _tilt_deg(header["initial_poses"]["cup"]) > 60.0
    events = [line["event"] for line in lines[1:]]
    assert events == ["step_start", "step_end"] * 4 + ["end"]
    assert lines[-1]["data"]["success"] is True
    ends = [line["data"] for line in lines[1:] if line["event"] == "step_end"]
    assert ends == data["steps"]
    capsys.readouterr()
    assert main(["report", str(record)]) == 0
    table = capsys.readouterr().out
    assert "poke      skill     success  1 (first)" in table
    assert "poke on dual_panda (recovery on): succeeded" in table


def test_the_record_refuses_to_overwrite_without_force(
    poked: tuple[int, dict[str, Any], Path], folder: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, _, record = poked
    before = record.read_bytes()
    assert main(["run", str(folder / "poke.yaml"), "--record", str(record)]) == 2
    assert "exists already; pass --force" in capsys.readouterr().err
    assert record.read_bytes() == before


def test_a_failed_check_is_recovered_by_its_fallback(folder: Path) -> None:
    video = folder / "fallback.mp4"
    code, data = _cli(["run", str(folder / "fallback.yaml"), "--video", str(video)])
    assert code == 0, data
    step = data["steps"][0]
    assert step["recovery"] == "fallback"
    assert [(a["rung"], a["outcome"]) for a in step["attempts"]] == [
        ("first", Outcome.NOT_UPRIGHT.value),
        ("re_perceive", Outcome.NOT_UPRIGHT.value),
        ("fallback", "success"),
    ]
    assert step["attempts"][0]["evidence"]["angle_deg"] > 60.0
    assert [c["step"] for c in step["children"]] == ["steps[0].fallback[0]"]
    assert _tilt_deg(step["poses"]["cup"]) < 20.0
    # The video: 320x240, 12 frames for each second of motion, a frame at the start and after each step.
    frames = iio.imread(video)
    motion = step["children"][0]["attempts"][0]["motion"]
    assert frames.shape[1:] == (240, 320, 3)
    assert abs(len(frames) - (12 * motion["duration_s"] + 3)) <= 3


def test_no_recovery_fails_at_the_first_failure(folder: Path) -> None:
    code, data = _cli(["run", str(folder / "fallback.yaml"), "--no-recovery"])
    assert code == 1 and data["success"] is False and data["recovery"] is False
    step = data["steps"][0]
    assert step["outcome"] == Outcome.NOT_UPRIGHT.value and step["recovery"] is None
    assert [a["rung"] for a in step["attempts"]] == ["first"] and step["children"] == []


# ---------------------------------------------------------------------- the ladder, scripted
LADDER = """\
  - id: poke
    skill: poking
    object: cup
    primitive: poking-cup.json
    retry: 2
    recovery: {recovery}
    post:
      - {{predicate: on_table, object: cup}}
{extra}  - check: on_table
    object: cup
"""


@pytest.fixture(scope="module")
def bench(folder: Path) -> Iterator[tuple[World, RolloutRunner]]:
    runner = RolloutRunner(plugins.get("robot", "dual_panda"))
    scene = load_task(folder / "poke.yaml").scene
    yield runner.world(WorldLayout.from_scene(scene)), runner
    runner.close()


def _scripted(monkeypatch: pytest.MonkeyPatch, successes: set[int]) -> list[str]:
    """Each skill attempt fails (no motion runs) but those numbered in ``successes`` (1-based);
    re-adaptation always plans. Returns the log of calls."""
    calls: list[str] = []
    failed = Verdict.failed(Outcome.GOAL_MISSED, "scripted failure")

    def skill(self: _Executor, *args: object) -> _Tried:
        calls.append("skill")
        return _Tried(
            Verdict(True) if len(calls_of(calls, "skill")) in successes else failed, None, lambda: failed
        )

    def replan_skill(self: _Executor, *args: object) -> _Tried:
        calls.append("plan")
        return _Tried(Verdict(True, "feasible"))

    monkeypatch.setattr(_Executor, "skill", skill)
    monkeypatch.setattr(_Executor, "replan_skill", replan_skill)
    return calls


def calls_of(calls: list[str], kind: str) -> list[str]:
    return [c for c in calls if c == kind]


def _ladder(folder: Path, name: str, recovery: str, extra: str = "") -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(HEAD.format(name=name) + LADDER.format(recovery=recovery, extra=extra))
    return path


def test_the_ladder_climbs_in_order_up_to_the_steps_setting(
    folder: Path, bench: tuple[World, RolloutRunner], monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = _scripted(monkeypatch, successes=set())
    task = load_task(_ladder(folder, "ladder-retry", "retry"))
    record = run(task, *bench)
    assert not record.success and len(record.steps) == 1  # the run stops at the failed step
    rungs = [a.rung for a in record.steps[0].attempts]
    assert rungs == ["first", *(["re_perceive", "re_adapt", "retry"] * 2), "re_perceive"]
    assert calls_of(calls, "skill") == ["skill"] * 3  # the first attempt and two retries
    assert record.steps[0].verdict.outcome is Outcome.GOAL_MISSED

    calls.clear()
    record = run(task, *bench, recovery=False)
    assert [a.rung for a in record.steps[0].attempts] == ["first"] and calls == ["skill"]


def test_a_retry_that_succeeds_recovers_and_replans_the_rest(
    folder: Path, bench: tuple[World, RolloutRunner], monkeypatch: pytest.MonkeyPatch
) -> None:
    _scripted(monkeypatch, successes={2})
    record = run(load_task(_ladder(folder, "ladder-ok", "retry")), *bench)
    assert record.success
    assert [a.rung for a in record.steps[0].attempts] == ["first", "re_perceive", "re_adapt", "retry"]
    assert record.steps[0].recovery == "retry"
    assert [after for after, _ in record.replans] == ["poke"]


def test_on_failure_steps_recover_only_when_the_post_conditions_then_hold(
    folder: Path, bench: tuple[World, RolloutRunner], monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = _scripted(monkeypatch, successes=set())
    extra = "    on_failure:\n      - check: on_table\n        object: cup\n"
    record = run(load_task(_ladder(folder, "ladder-last", "on_failure", extra)), *bench)
    step = record.steps[0]
    assert [a.rung for a in step.attempts][-2:] == ["re_perceive", "on_failure"]
    assert step.recovery == "on_failure" and record.success  # the toppled cup lies on the table
    assert [c.step for c in step.children] == ["steps[0].on_failure[0]"]
    assert calls_of(calls, "skill") == ["skill"] * 3

    # With an upright post condition the on_failure steps succeed, but the cup still lies toppled.
    upright = _ladder(folder, "ladder-upright", "on_failure", extra)
    upright.write_text(
        upright.read_text().replace("predicate: on_table, object: cup", "predicate: upright, object: cup")
    )
    record = run(load_task(upright), *bench)
    assert not record.success and record.steps[0].attempts[-1].rung == "on_failure"
    assert record.steps[0].verdict.outcome is Outcome.NOT_UPRIGHT


def test_a_seeded_run_places_the_cup_anew(poked: tuple[int, dict[str, Any], Path], folder: Path) -> None:
    _, _, as_written = poked
    record = folder / "seeded.jsonl"
    code, data = _cli(["run", str(folder / "poke.yaml"), "--seed", "5", "--record", str(record)])
    assert data["seed"] == 5 and code == (0 if data["success"] else 1)
    header = json.loads(record.read_text().splitlines()[0])
    written = json.loads(as_written.read_text().splitlines()[0])
    assert header["seed"] == 5
    moved = np.subtract(
        header["initial_poses"]["cup"]["position"], written["initial_poses"]["cup"]["position"]
    )
    assert 0.005 < float(np.linalg.norm(moved[:2])) < 0.2


# ---------------------------------------------------------------------- disturb
KNOCK = """\
  - id: knock
    disturb: cup
    height_m: {height}
    speed_m_s: 1.0
  - check: upright
    object: cup
    recovery: none
"""


def _knock(folder: Path, height: float) -> Path:
    scene = folder / "upright_cup.yaml"
    scene.write_text((EXAMPLES / "toppled_cup.yaml").read_text().replace("state: toppled", "state: upright"))
    path = folder / f"knock-{height}.yaml"
    path.write_text(
        (HEAD.format(name="knock") + KNOCK.format(height=height)).replace("scene.yaml", "upright_cup.yaml")
    )
    return path


def test_a_disturbance_knocks_the_cup_over_by_contact_and_leaves_no_rod(folder: Path) -> None:
    task = load_task(_knock(folder, 0.09))
    runner = RolloutRunner(plugins.get("robot", "dual_panda"))
    try:
        world = runner.world(WorldLayout.from_scene(task.scene))
        bodies = world.backend.client.getNumBodies()
        record = run(task, world, runner)
        assert world.backend.client.getNumBodies() == bodies
        assert "rod" not in world.backend.labels.values()
    finally:
        runner.close()
    knock, check = record.steps
    assert knock.success and knock.verdict.reason.startswith("knocked cup")
    evidence = knock.attempts[0].verdict.evidence
    assert evidence.force_n is not None and evidence.force_n > 1.0
    assert evidence.distance_m is not None and evidence.distance_m < 0.05  # the rod kept to its path
    assert _tilt_deg(record.initial_poses["cup"].to_dict()) < 5.0
    assert not check.success and check.verdict.outcome is Outcome.NOT_UPRIGHT
    assert _tilt_deg(check.poses["cup"].to_dict()) > 60.0


def test_a_rod_that_misses_fails_the_step(folder: Path) -> None:
    code, data = _cli(["run", str(_knock(folder, 0.3))])  # above the 9.5 cm cup
    assert code == 1
    knock = data["steps"][0]
    assert knock["outcome"] == Outcome.GOAL_MISSED.value and knock["reason"] == "the rod missed cup"
    assert _tilt_deg(knock["poses"]["cup"]) < 5.0


def test_ctrl_c_stops_and_leaves_a_closed_record_and_video(
    folder: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def interrupted(self: _Executor, *args: object) -> _Tried:
        raise KeyboardInterrupt

    monkeypatch.setattr(_Executor, "disturb", interrupted)
    record, video = folder / "interrupted.jsonl", folder / "interrupted.mp4"
    task = _knock(folder, 0.09)
    assert main(["run", str(task), "--record", str(record), "--video", str(video)]) == 130
    lines = [json.loads(line) for line in record.read_text().splitlines()]
    assert lines[0]["kind"] == "task_record" and [line["event"] for line in lines[1:]] == ["step_start"]
    assert len(iio.imread(video)) >= 1
    capsys.readouterr()
    assert main(["report", str(record)]) == 1
    assert "knock on dual_panda (recovery on): did not finish" in capsys.readouterr().out


def test_a_plugins_predicate_judges_a_run_of_a_task_loaded_with_it(
    folder: Path, bench: tuple[World, RolloutRunner]
) -> None:
    from tests.test_task_plugins import PLUGIN

    pm = plugins.build_plugin_manager((PLUGIN,), load_entry_points=False)
    path = folder / "lying.yaml"
    path.write_text(HEAD.format(name="lying") + "  - check: lying\n    object: cup\n")
    record = run(load_task(path, plugins=pm), *bench, plugins=pm)
    assert record.success and record.steps[0].verdict.success  # the toppled cup lies on its side
