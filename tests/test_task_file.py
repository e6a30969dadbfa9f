"""Task files: every validation error, one test each, names ``file:line:column`` and the key, says
what was expected (and the closest name for an unknown one), and makes ``binomap validate`` exit 2
with one line; valid tasks load with their names resolved."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml

from binomap_core.errors import ConfigError, InputError
from binomap_core.io import save_model
from binomap_core.models import BimanualPrimitive
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.compose import Recovery, Task, load_task
from binomap_core.runtime.compose.steps.skill import SkillRun
from tests.conftest import REPO

EXAMPLES = REPO / "examples" / "tasks"
HEAD = "kind: task\nschema_version: 1\nname: t\nscene: two_bowls.yaml\nsteps:\n"
"""A task file's first five lines: its first step starts on line 6."""
SKILL = "  - skill: pivoting\n    object: bowl_a\n    primitive: p.json\n"
"""A valid skill step (lines 6-8 after HEAD; ``p.json`` need not exist for validate)."""


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    """A folder holding the two-bowl example scene."""
    shutil.copy(EXAMPLES / "two_bowls.yaml", tmp_path / "two_bowls.yaml")
    return tmp_path


def _write(folder: Path, text: str, name: str = "t.yaml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def _fails(
    capsys: pytest.CaptureFixture[str],
    path: Path,
    line: int,
    column: int,
    field: str | None,
    *words: str,
    require_primitives: bool = False,
) -> InputError:
    """``load_task(path)`` raises one InputError at ``path:line:column`` about ``field`` holding
    ``words``, and ``binomap validate path`` prints it in one line and exits 2."""
    with pytest.raises(InputError) as info:
        load_task(path, require_primitives=require_primitives)
    err = info.value
    text = str(err)
    assert f"{path}:{line}:{column}" in text, text
    assert err.field == field, text
    for word in words:
        assert word in text, text
    if not require_primitives:
        assert main(["validate", str(path)]) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and f"{path}:{line}:{column}" in lines[0] and "Traceback" not in lines[0]
    return err


# ------------------------------------------------------------------------------ the errors, one by one
def test_yaml_syntax_error(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + "  - check: upright\n    object: [bowl_a\n")
    _fails(capsys, path, 8, 1, None, "invalid YAML")


def test_unknown_key_suggests_the_closest(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + SKILL + "    retyr: 2\n")
    _fails(capsys, path, 9, 5, "steps[0].retyr", "unknown key 'retyr'", "did you mean 'retry'")


def test_wrong_type(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + SKILL + "    retry: two\n")
    _fails(capsys, path, 9, 12, "steps[0].retry", "expected a valid integer", "'two'")


def test_a_negative_retry_count(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + SKILL + "    retry: -1\n")
    _fails(capsys, path, 9, 12, "steps[0].retry", "expected greater than or equal to 0")


def test_an_unquoted_bound_name_is_a_wrong_type_with_a_hint(
    folder: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(folder, HEAD + "  - check: upright\n    object: {bowl}\n")
    _fails(capsys, path, 7, 13, "steps[0].object", "expected a valid string", 'must be quoted: "{bowl}"')


def test_unknown_skill(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + SKILL.replace("pivoting", "pivotin"))
    _fails(capsys, path, 6, 12, "steps[0].skill", "unknown skill 'pivotin'", "did you mean 'pivoting'")


def test_unknown_object(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + SKILL.replace("bowl_a", "bowl_c"))
    _fails(
        capsys, path, 7, 13, "steps[0].object", "unknown object 'bowl_c'", "bowl_a, bowl_b", "did you mean"
    )


def test_unknown_predicate(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + "  - check: uprigt\n    object: bowl_a\n")
    _fails(capsys, path, 6, 12, "steps[0].check", "unknown predicate 'uprigt'", "did you mean 'upright'")


def test_unknown_predicate_in_a_post_condition(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + SKILL + "    post:\n      - {predicate: uprite, object: bowl_a}\n")
    _fails(capsys, path, 10, 21, "steps[0].post[0].predicate", "unknown predicate 'uprite'", "'upright'")


def test_unknown_step_type(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + "  - chek: upright\n    object: bowl_a\n")
    _fails(capsys, path, 6, 5, "steps[0].chek", "unknown step type 'chek'", "did you mean 'check'")


def test_unknown_robot_in_the_task(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = HEAD.replace("steps:\n", "robot: dual_pand\nsteps:\n") + SKILL
    _fails(capsys, _write(folder, text), 5, 8, "robot", "unknown robot 'dual_pand'", "'dual_panda'")


def test_unknown_robot_given_to_the_loader(folder: Path) -> None:
    with pytest.raises(ConfigError, match=r"unknown robot 'xarm6'.*did you mean 'dual_xarm6'") as info:
        load_task(_write(folder, HEAD + SKILL), robot="xarm6", require_primitives=False)
    assert info.value.field == "--robot"


def test_a_step_without_a_type_key(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + "  - retry: 1\n")
    _fails(capsys, path, 6, 5, "steps[0]", "a step needs one key naming its type", "skill")


def test_a_step_with_two_type_keys(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + "  - check: upright\n    skill: pivoting\n    object: bowl_a\n")
    _fails(capsys, path, 7, 5, "steps[0].skill", "exactly one key naming its type", "check, skill")


def test_an_unbound_variable(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = HEAD + "  - perceive: a bowl\n    as: bowl\n  - check: upright\n    object: '{bowel}'\n"
    path = _write(folder, text)
    _fails(capsys, path, 9, 13, "steps[1].object", "unbound name '{bowel}'", "did you mean 'bowl'")


def test_a_variable_bound_in_a_for_each_is_unbound_after_it(
    folder: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = HEAD + (
        "  - perceive: bowls\n    as: bowls\n    all: true\n"
        "  - for_each: bowls\n    as: bowl\n    steps:\n      - check: upright\n        object: '{bowl}'\n"
        "  - check: upright\n    object: '{bowl}'\n"
    )
    _fails(capsys, _write(folder, text), 15, 13, "steps[2].object", "unbound name '{bowl}'")


def test_a_list_used_as_one_object(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = (
        HEAD
        + "  - perceive: bowls\n    as: bowls\n    all: true\n  - check: upright\n    object: '{bowls}'\n"
    )
    _fails(capsys, _write(folder, text), 10, 13, "steps[1].object", "is a list of objects", "for_each")


def test_a_skill_whose_pair_does_not_match_the_category(
    folder: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(folder, HEAD + SKILL.replace("pivoting", "poking"))
    _fails(capsys, path, 7, 13, "steps[0].object", "skill 'poking' has no task pair", "'bowl_a', a bowl")


def test_a_primitive_of_another_schema_version(
    folder: Path, capsys: pytest.CaptureFixture[str], primitive: BimanualPrimitive
) -> None:
    save_model(primitive, folder / "p.json")
    data = json.loads((folder / "p.json").read_text())
    (folder / "p.json").write_text(json.dumps({**data, "schema_version": 2}))
    path = _write(folder, HEAD + SKILL)
    _fails(capsys, path, 8, 16, "steps[0].primitive", "not a usable primitive", "unknown schema_version 2")


def test_a_primitive_of_another_skill(
    folder: Path, capsys: pytest.CaptureFixture[str], primitive: BimanualPrimitive
) -> None:
    save_model(primitive.model_copy(update={"skill": "wrapping"}), folder / "p.json")
    path = _write(folder, HEAD + SKILL)
    _fails(capsys, path, 8, 16, "steps[0].primitive", "primitive of skill 'wrapping', not of 'pivoting'")


def test_a_primitive_learned_on_another_category(
    folder: Path, capsys: pytest.CaptureFixture[str], primitive: BimanualPrimitive
) -> None:
    geometry = primitive.base_object.model_copy(update={"category": "bottle"})
    save_model(primitive.model_copy(update={"base_object": geometry}), folder / "p.json")
    path = _write(folder, HEAD + SKILL)
    _fails(capsys, path, 8, 16, "steps[0].primitive", "learned on a bottle", "pivoting-bowl")


def test_a_missing_primitive_is_an_error_when_primitives_are_required(
    folder: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(folder, HEAD + SKILL)
    _fails(capsys, path, 8, 16, "steps[0].primitive", "no primitive file", require_primitives=True)


def test_an_include_cycle(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _write(folder, HEAD + "  - include: t.yaml\n", "inner.yaml")
    path = _write(folder, HEAD + "  - include: inner.yaml\n")
    err = _fails(capsys, path, 6, 14, "steps[0].include", "include cycle: t.yaml -> inner.yaml -> t.yaml")
    assert err.path == str(folder / "inner.yaml")


def test_a_missing_scene_file(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD.replace("two_bowls", "three_bowls") + SKILL)
    _fails(capsys, path, 4, 8, "scene", "no such scene file", "three_bowls.yaml")


def test_a_missing_included_file(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + "  - include: nowhere.yaml\n")
    _fails(capsys, path, 6, 14, "steps[0].include", "no such task file", "nowhere.yaml")


def test_an_error_in_an_included_file_names_that_file_and_the_include(folder: Path) -> None:
    inner = _write(folder, HEAD + "  - check: upright\n    object: bowl_z\n", "inner.yaml")
    path = _write(folder, HEAD + "  - include: inner.yaml\n")
    with pytest.raises(InputError) as info:
        load_task(path, require_primitives=False)
    text = str(info.value)
    assert f"{inner}:7:13" in text and f"included from {path}:6:14" in text and "bowl_z" in text


def test_an_included_task_on_another_scene(folder: Path) -> None:
    shutil.copy(EXAMPLES / "toppled_cup.yaml", folder / "toppled_cup.yaml")
    _write(folder, HEAD.replace("two_bowls", "toppled_cup") + "  - move: home\n", "inner.yaml")
    with pytest.raises(InputError, match="must name the scene of the task that includes it") as info:
        load_task(_write(folder, HEAD + "  - include: inner.yaml\n"), require_primitives=False)
    assert f"{folder / 'inner.yaml'}:4:8" in str(info.value)


def test_a_key_written_twice(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + SKILL + "    retry: 1\n    retry: 2\n")
    _fails(capsys, path, 10, 5, "steps[0].retry", "written twice", "first on line 9")


def test_a_step_id_used_twice(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    step = "  - move: home\n    id: home\n"
    _fails(
        capsys, _write(folder, HEAD + step + step), 9, 5, "steps[1].id", "'home' is used twice", "t.yaml:6:5"
    )


def test_a_retry_that_the_recovery_never_reaches(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + SKILL + "    retry: 2\n    recovery: re_adapt\n")
    _fails(capsys, path, 9, 5, "steps[0].retry", "never used", "'recovery: re_adapt' stops below 'retry'")


def test_an_unknown_recovery_rung_lists_the_ladder(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + SKILL + "    recovery: everything\n")
    _fails(capsys, path, 9, 15, "steps[0].recovery", "'re_perceive', 're_adapt', 'retry'", "'everything'")


def test_an_error_deep_in_a_fallback_names_its_path(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + SKILL + "    fallback:\n      - move: hom\n")
    _fails(capsys, path, 10, 15, "steps[0].fallback[0].move", "unknown pose 'hom'", "did you mean 'home'")


def test_a_relation_without_its_other_object(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD + "  - check: on_top\n    object: bowl_a\n")
    _fails(capsys, path, 6, 5, "steps[0]", "predicate 'on_top' relates two objects", "'other'")


def test_another_schema_version_of_the_task_file(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(folder, HEAD.replace("schema_version: 1", "schema_version: 3") + SKILL)
    _fails(capsys, path, 2, 17, "schema_version", "unknown schema_version 3 for a task file")


def test_an_unknown_object_category_in_the_scene(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = folder / "two_bowls.yaml"
    scene.write_text(scene.read_text().replace("category: bowl", "category: bowel", 1))
    with pytest.raises(InputError, match=r"unknown object category 'bowel'.*did you mean 'bowl'") as info:
        load_task(_write(folder, HEAD + SKILL), require_primitives=False)
    assert info.value.path == str(scene) and info.value.field == "objects[0].category"


# ------------------------------------------------------------------------------------- valid tasks
@pytest.fixture
def examples(tmp_path: Path) -> Path:
    """A copy of ``examples/tasks`` at the same depth, so that its primitives resolve into an empty
    ``out/`` (the checkout's own may hold learned ones)."""
    shutil.copytree(EXAMPLES, tmp_path / "examples" / "tasks")
    return tmp_path / "examples" / "tasks"


def test_the_examples_validate_and_list_their_unlearned_primitives(
    capsys: pytest.CaptureFixture[str], examples: Path
) -> None:
    for name, pair in (
        ("flip_two_bowls", "pivoting-bowl"),
        ("flip_three_bowls", "pivoting-bowl"),
        ("poke_cup", "poking-cup"),
    ):
        path = examples / f"{name}.yaml"
        assert main(["validate", str(path), "--json"]) == 0
        report = json.loads(capsys.readouterr().out)
        assert report["kind"] == "task" and report["valid"]
        assert [Path(p).name for p in report["missing_primitives"]] == [f"{pair}.json"]
        assert Path(report["missing_primitives"][0]).parent.name == "dual_panda"


def test_the_flip_example_resolves_its_steps(examples: Path) -> None:
    task = load_task(examples / "flip_two_bowls.yaml", require_primitives=False)
    assert isinstance(task, Task) and task.robot == "dual_panda"
    assert [o.name for o in task.scene.objects] == ["bowl_a", "bowl_b"]
    assert [(s.id, s.type) for s in task.steps] == [
        ("steps[0]", "skill"),
        ("steps[1]", "skill"),
        ("steps[2]", "check"),
        ("steps[3]", "check"),
    ]
    first = task.steps[0]
    assert isinstance(first.args, SkillRun) and first.args.pair == "pivoting-bowl" and not first.args.learned
    assert first.retry == 2 and first.recovery is Recovery.ON_FAILURE
    assert (first.location.line, first.location.column) == (8, 5)
    assert task.missing_primitives == (
        examples.parents[1] / "out" / "primitives" / "dual_panda" / "pivoting-bowl.json",
    )


def test_the_examples_need_their_primitives_by_default(examples: Path) -> None:
    with pytest.raises(InputError, match="no primitive file"):
        load_task(examples / "flip_two_bowls.yaml")


def test_the_robot_override_selects_the_primitive_folder() -> None:
    task = load_task(EXAMPLES / "poke_cup.yaml", robot="dual_xarm6", require_primitives=False)
    assert task.robot == "dual_xarm6"
    skills = [s.args for s in task.walk() if isinstance(s.args, SkillRun)]
    assert skills and all(run.primitive.parent.name == "dual_xarm6" for run in skills)
    # learned there or not (a checkout that ran the task has it), it is never the Panda's
    assert all(p.parent.name == "dual_xarm6" for p in task.missing_primitives)


def test_an_existing_primitive_is_checked_and_used(folder: Path, primitive: BimanualPrimitive) -> None:
    save_model(primitive, folder / "p.json", sidecar=True)
    task = load_task(_write(folder, HEAD + SKILL))
    run = task.steps[0].args
    assert isinstance(run, SkillRun) and run.learned and run.primitive == folder / "p.json"
    assert task.missing_primitives == ()


def test_names_bound_by_perceive_flow_into_for_each_fallbacks_and_includes(folder: Path) -> None:
    _write(folder, HEAD + "  - check: on_table\n    object: bowl_b\n    id: settled\n", "inner.yaml")
    text = HEAD + (
        "  - perceive: the inverted bowls\n    category: bowl\n    as: bowls\n    all: true\n"
        "  - for_each: bowls\n    as: bowl\n    steps:\n"
        "      - skill: pivoting\n        object: '{bowl}'\n        primitive: p.json\n"
        "        post: [{predicate: upright, object: '{bowl}'}]\n"
        "        fallback:\n          - sequence:\n              - move: home\n"
        "              - check: on_top\n                object: '{bowl}'\n                other: bowl_a\n"
        "  - include: inner.yaml\n"
    )
    task = load_task(_write(folder, text), require_primitives=False)
    ids = [s.id for s in task.walk()]
    assert ids == [
        "steps[0]",
        "steps[1]",
        "steps[1].steps[0]",
        "steps[1].steps[0].fallback[0]",
        "steps[1].steps[0].fallback[0].sequence[0]",
        "steps[1].steps[0].fallback[0].sequence[1]",
        "steps[2]",
        "steps[2].settled",
    ]
    skill = task.steps[1].children[0]
    assert skill.args.object.variable == "bowl" and skill.args.object.candidates == ("bowl_a", "bowl_b")
    assert skill.post[0].predicate == "upright" and skill.post[0].object.text == "{bowl}"
    relation = skill.fallback[0].children[1].args
    assert relation.predicate == "on_top" and relation.other.candidates == ("bowl_a",)
    assert task.steps[2].children[0].location.path == str(folder / "inner.yaml")


def test_a_perceive_without_a_category_makes_every_object_a_candidate(folder: Path) -> None:
    text = HEAD + "  - perceive: something\n    as: thing\n  - check: at_rest\n    object: '{thing}'\n"
    task = load_task(_write(folder, text))
    assert task.steps[0].binds[0].candidates == ("bowl_a", "bowl_b")
    assert task.steps[1].args.object.candidates == ("bowl_a", "bowl_b")


# ------------------------------------------------------------------------------------- the schema
def test_the_exported_schema_accepts_the_examples_and_rejects_two_type_keys(
    capsys: pytest.CaptureFixture[str],
) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    assert main(["schema", "task"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema["title"] == "TaskFile" and "TaskStep" in schema["$defs"]
    for name in ("flip_two_bowls", "flip_three_bowls", "poke_cup"):
        jsonschema.validate(yaml.safe_load((EXAMPLES / f"{name}.yaml").read_text()), schema)
    bad = yaml.safe_load(HEAD + "  - check: upright\n    skill: pivoting\n    object: bowl_a\n")
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, schema)
