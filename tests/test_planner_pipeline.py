"""What every proposal goes through: the schema and name checks, the perceived objects, the
dry-run, and the repairs (a scripted planner fails first and is fixed by the critique, or gives up
after the repairs allowed); ``binomap plan`` on good and bad input."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
import yaml

from binomap_core import plugins
from binomap_core.errors import InputError
from binomap_core.plugins import Registration, Registry
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.compose import TaskFile, load_task
from binomap_core.runtime.compose.planning import TaskPlan
from binomap_core.runtime.compose.task import Task
from binomap_core.runtime.instruct import Critique, PlanFailed, PlanRequest, TaskPlanner
from binomap_core.runtime.instruct.pipeline import plan_instruction
from tests.test_planner_grammar import EXAMPLES, PRIMITIVES, declared, request

SCENE = EXAMPLES / "two_bowls.yaml"


def flip(*names: str) -> TaskFile:
    """A task flipping ``names`` in the two-bowl scene, written from ``tmp`` next to it."""
    steps = [
        {"skill": "pivoting", "object": n, "primitive": "../../out/primitives/{robot}/pivoting-bowl.json"}
        for n in names
    ]
    return TaskFile(name="scripted", scene="two_bowls.yaml", steps=tuple(steps))


class Scripted(TaskPlanner):
    """Proposes its tasks in turn (the last one again when they run out), keeping the critiques."""

    name = "scripted"

    def __init__(self, *tasks: TaskFile) -> None:
        self.tasks = list(tasks)
        self.seen: list[tuple[Critique, ...]] = []

    def propose(self, request: PlanRequest, critiques: Sequence[Critique] = ()) -> TaskFile:
        self.seen.append(tuple(critiques))
        return self.tasks[min(len(critiques), len(self.tasks) - 1)]


def scripted_request() -> PlanRequest:
    return replace(request("flip the bowls", SCENE), task_dir=EXAMPLES, primitives_dir=PRIMITIVES)


def test_a_failed_proposal_is_repaired_after_its_critique() -> None:
    planner = Scripted(flip("bowl_a", "bowl_z"), flip("bowl_a", "bowl_b"))
    result = plan_instruction(planner, scripted_request())
    assert [a.stage for a in result.attempts] == ["schema", "passed"] and result.repairs == 1
    (critique,) = planner.seen[1]
    assert critique.task["steps"][1]["object"] == "bowl_z"
    assert "unknown object 'bowl_z'" in critique.errors[0] and "the proposed task:" in critique.errors[0]
    assert result.sequence == ("pivoting bowl_a", "pivoting bowl_b")
    assert result.attempts[0].check_ms > 0.0 and result.attempts[-1].dry_run_s is None


def test_the_repairs_end_at_their_limit_and_on_a_proposal_made_before() -> None:
    three = Scripted(flip("bowl_x"), flip("bowl_y"), flip("bowl_z"), flip("bowl_a"))
    with pytest.raises(PlanFailed) as info:
        plan_instruction(three, scripted_request(), max_repairs=2)
    assert len(info.value.attempts) == 3 and "after 3 proposals" in str(info.value)
    assert "bowl_z" in str(info.value) and "\n" not in str(info.value)
    same = Scripted(flip("bowl_x"))
    with pytest.raises(PlanFailed, match="proposed the same task again"):
        plan_instruction(same, scripted_request(), max_repairs=5)
    assert len(same.seen) == 2
    with pytest.raises(PlanFailed, match="after 1 proposal:"):
        plan_instruction(Scripted(flip("bowl_x"), flip("bowl_a")), scripted_request(), max_repairs=0)


def test_an_object_perception_did_not_find_is_an_error() -> None:
    seen = declared(SCENE)
    req = replace(scripted_request(), observation=replace(seen, objects=seen.objects[:1]))
    planner = Scripted(flip("bowl_a", "bowl_b"), flip("bowl_a"))
    result = plan_instruction(planner, req)
    assert result.attempts[0].stage == "perceived"
    assert (
        "names 'bowl_b', which perception (sim) did not find (found: bowl_a)" in result.attempts[0].errors[0]
    )


def test_a_dry_run_failure_goes_back_to_the_planner() -> None:
    def dry_run(task: Task) -> TaskPlan:
        if len(task.steps) == 2:
            raise InputError("step 'steps[1]' (grasp bowl_b): no grasp can reach it: out of reach")
        return TaskPlan(task.name, task.robot, (), 0.0)

    planner = Scripted(flip("bowl_a", "bowl_b"), flip("bowl_a"))
    result = plan_instruction(planner, scripted_request(), dry_run=dry_run)
    assert [a.stage for a in result.attempts] == ["dry_run", "passed"]
    assert result.dry_run is not None and result.attempts[-1].dry_run_s is not None
    assert "no grasp can reach it" in planner.seen[1][0].errors[0]


def test_a_dry_run_needs_the_primitives_unless_they_may_be_learned() -> None:
    missing = flip("bowl_a").model_copy(
        update={"steps": ({"skill": "pivoting", "object": "bowl_a", "primitive": "none/{robot}/x.json"},)}
    )
    assert plan_instruction(Scripted(missing), scripted_request()).attempts[-1].passed  # not dry-run
    with pytest.raises(PlanFailed, match=r"primitive .*none/dual_panda/x.json is not learned yet"):
        plan_instruction(
            Scripted(missing), scripted_request(), max_repairs=0, dry_run=lambda t: TaskPlan("", "", (), 0)
        )


# ------------------------------------------------------------------ the command line
CUP = EXAMPLES / "toppled_cup.yaml"


def cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("binomap: error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize(
    ("instruction", "said"),
    [
        ("wobble the cup", "unknown verb 'wobble'"),
        ("flp the cup", "the closest known: flip"),
        ("poke the red cup", "nothing perceived is a red cup (cup is blue)"),
        ("poke the bottle", "nothing perceived is a bottle (perceived: cup (cup))"),
    ],
)
def test_plan_refuses_bad_instructions_in_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, instruction: str, said: str
) -> None:
    code, _, err = cli(capsys, "plan", instruction, "--scene", str(CUP), "--out", str(tmp_path / "t.yaml"))
    assert code == 2 and said in one_line_error(err)
    assert not (tmp_path / "t.yaml").exists()


def test_plan_refuses_bad_options_and_files_in_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = str(tmp_path / "t.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("kind: scene\nschema_version: 1\nname: [unclosed\n")
    cases = [
        (
            ["--planner", "gramar"],
            "unknown planner 'gramar' (valid: grammar, transformers); did you mean 'grammar'?",
        ),
        (["--scene", str(tmp_path / "nope.yaml")], "no such file"),
        (["--scene", str(bad)], str(bad)),
        (["--planner-option", "model"], "expected KEY=VALUE"),
        (["--run", "--no-dry-run"], "--run needs the dry-run"),
        (["--record", str(tmp_path / "r.jsonl")], "--record and --video go with --run"),
        (["--robot", "dual_pnada"], "did you mean 'dual_panda'"),
    ]
    for extra, said in cases:
        argv = ["plan", "poke the cup", "--scene", str(CUP), "--out", out, *extra]
        code, _, err = cli(capsys, *argv)
        assert code == 2 and said in one_line_error(err), (extra, err)
    (tmp_path / "t.yaml").write_text("taken\n")
    code, _, err = cli(capsys, "plan", "poke the cup", "--scene", str(CUP), "--out", out)
    assert code == 2 and "exists already; pass --force" in one_line_error(err)


def test_plan_exits_2_when_the_repairs_run_out(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    broken = TaskFile(
        name="x", scene=str(CUP), steps=({"skill": "pivoting", "object": "cup_z", "primitive": "p"},)
    )
    original = plugins.registry

    def registry(kind: str) -> Registry[Any]:
        if kind != "task_planner":
            return original(kind)
        return Registry(kind, [Registration(kind, "scripted", Scripted(broken), "test", "local")])

    monkeypatch.setattr(plugins, "registry", registry)
    argv = [
        "plan",
        "poke the cup",
        "--scene",
        str(CUP),
        "--out",
        str(tmp_path / "t.yaml"),
        "--planner",
        "scripted",
    ]
    code, _, err = cli(capsys, *argv, "--no-dry-run")
    assert code == 2 and "proposed the same task again" in one_line_error(err) and "cup_z" in err


def test_plan_writes_a_task_that_loads_and_prints_it(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "tasks" / "poke.yaml"
    code, text, _ = cli(
        capsys, "plan", "poke the cup", "--scene", str(CUP), "--out", str(out), "--no-dry-run"
    )
    assert code == 0 and out.read_text() in text and f"wrote {out}" in text
    assert out.read_text().startswith(
        "# Planned by `binomap plan` (planner: grammar) from the instruction:\n"
    )
    assert "not dry-run (--no-dry-run)" in out.read_text()
    task = load_task(out, require_primitives=False)
    assert [s.type for s in task.steps] == ["skill"] and task.scene_path.resolve() == CUP.resolve()
    code, text, _ = cli(
        capsys,
        "plan",
        "poke the cup",
        "--scene",
        str(CUP),
        "--out",
        str(out),
        "--no-dry-run",
        "--json",
        "--force",
    )
    data = yaml.safe_load(text)
    assert code == 0 and data["sequence"] == ["poking cup"] and data["attempts"][0]["stage"] == "passed"


def test_plan_dry_runs_before_it_writes(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "poke.yaml"
    code, text, err = cli(
        capsys, "plan", "stand the cup up", "--scene", str(CUP), "--out", str(out), "--json"
    )
    data = yaml.safe_load(text)
    assert code == 0, err
    assert data["dry_run"]["feasible"] and [m["action"].split()[0] for m in data["dry_run"]["motions"]] == [
        "poking"
    ]
    assert data["attempts"][0]["dry_run_s"] > 0.0 and out.is_file()


@pytest.mark.slow
def test_plan_makes_the_rearrangement_of_flip_all_the_bowls_and_stack_them(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "rearrangement.yaml"
    scene = EXAMPLES / "rearrangement_scene.yaml"
    code, text, err = cli(
        capsys,
        "plan",
        "flip all the bowls and stack them",
        "--scene",
        str(scene),
        "--out",
        str(out),
        "--json",
    )
    assert code == 0, err
    data = yaml.safe_load(text)
    written = yaml.safe_load((EXAMPLES / "rearrangement.yaml").read_text())["steps"]
    assert written[2] == {"move": "home"}
    del written[2]  # the arms last flipped bowl_base, which the first grasp takes: no way home first
    planned = yaml.safe_load(out.read_text())["steps"]
    assert [{k: v for k, v in s.items() if k != "steps"} for s in planned] == [
        {k: v for k, v in s.items() if k != "steps"} for s in written
    ]
    assert data["dry_run"]["feasible"] and len(data["dry_run"]["motions"]) == 13
