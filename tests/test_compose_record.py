"""Task records read back (``binomap report``), hostile records, and objects placed anew by seed."""

from __future__ import annotations

import json
import math
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from binomap_core.errors import InputError
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.compose import Task, load_task, placed_anew, read_log
from binomap_core.scenes.world import footprint_radius
from tests.conftest import REPO

from .hostile import check_loader, mutations

HEADER: dict[str, Any] = {
    "kind": "task_record",
    "schema_version": 1,
    "task": "t",
    "robot": "dual_panda",
    "seed": None,
    "recovery": True,
    "initial_poses": {"cup": {"position": [0.0, 0.0, 0.7], "quaternion": [0.0, 0.0, 0.0, 1.0]}},
}
STEP_END: dict[str, Any] = {
    "event": "step_end",
    "data": {
        "step": "poke",
        "type": "skill",
        "success": False,
        "outcome": "not_upright",
        "reason": "not upright (80 deg)",
        "recovery": None,
        "attempts": [{"rung": "first"}, {"rung": "re_perceive"}],
        "wall_s": 3.5,
    },
}
END: dict[str, Any] = {"event": "end", "data": {"success": False, "wall_s": 4.0}}


def _write(path: Path, lines: list[Any]) -> Path:
    path.write_text("".join(json.dumps(line) + "\n" for line in lines))
    return path


def test_report_prints_the_summary_and_exits_1_for_a_failed_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    record = _write(tmp_path / "run.jsonl", [HEADER, {"event": "step_start", "data": {}}, STEP_END, END])
    assert main(["report", str(record)]) == 1
    out = capsys.readouterr().out
    assert "poke  skill  not_upright  2 (first+re_perceive)  -" in out
    assert "t on dual_panda (recovery on): FAILED in 4.0 s" in out
    assert "step 'poke': not upright (80 deg)" in out


def test_a_run_cut_short_reports_that_it_did_not_finish(tmp_path: Path) -> None:
    log = read_log(_write(tmp_path / "run.jsonl", [HEADER, STEP_END]))
    assert log.success is None and len(log.steps) == 1


@pytest.mark.parametrize(
    ("lines", "message"),
    [
        ([{**HEADER, "kind": "evaluation_run"}], ":1: kind must be 'task_record'"),
        ([{**HEADER, "schema_version": 2}], ":1, field 'schema_version'"),
        ([HEADER, "not json"], ":2: "),
        ([HEADER, {"event": "explode", "data": {}}], ":2, field 'event'"),
        ([HEADER, END, STEP_END], ":3: an event after the 'end' line"),
        ([HEADER, {"event": "end", "data": {"success": "yes"}}], ":2: the 'end' line needs"),
    ],
)
def test_a_bad_record_is_one_located_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], lines: list[Any], message: str
) -> None:
    path = tmp_path / "run.jsonl"
    path.write_text("".join((line if isinstance(line, str) else json.dumps(line)) + "\n" for line in lines))
    assert main(["report", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}" in err and message in err and "Traceback" not in err


FOLDER = Path(tempfile.mkdtemp(prefix="binomap_record_hostile_"))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    header=mutations(HEADER),
    step=mutations(STEP_END),
    junk=st.lists(st.text(max_size=30), max_size=3),
)
def test_hostile_records_give_a_binomap_error_naming_the_file(
    header: Any, step: Any, junk: list[str]
) -> None:
    path = FOLDER / "hostile.jsonl"
    lines = [json.dumps(header, allow_nan=True), json.dumps(step, allow_nan=True), *junk]
    path.write_text("\n".join(lines) + "\n")
    check_loader(read_log, path)


@pytest.fixture(scope="module")
def two_bowls() -> Task:
    return load_task(REPO / "examples" / "tasks" / "flip_two_bowls.yaml", require_primitives=False)


def test_seeded_placements_are_new_deterministic_and_keep_their_clearance(two_bowls: Task) -> None:
    # Each bowl of the shipped scene is drawn from its own region, the pair kept apart.
    first, again, other = placed_anew(two_bowls, 3), placed_anew(two_bowls, 3), placed_anew(two_bowls, 4)
    xy = {o.name: tuple(o.position_xy_m) for o in first.scene.objects}
    assert xy == {o.name: tuple(o.position_xy_m) for o in again.scene.objects}
    assert xy != {o.name: tuple(o.position_xy_m) for o in other.scene.objects}
    assert xy != {o.name: tuple(o.position_xy_m) for o in two_bowls.scene.objects}
    for o, written in zip(first.scene.objects, two_bowls.scene.objects, strict=True):
        own = written.placement_region
        assert own is not None
        assert own.x_min_m <= o.position_xy_m[0] <= own.x_max_m
        assert own.y_min_m <= o.position_xy_m[1] <= own.y_max_m
        assert own.yaw_min_rad <= o.yaw_rad <= own.yaw_max_rad
    a, b = first.scene.objects
    gap = math.dist(a.position_xy_m, b.position_xy_m) - footprint_radius(a) - footprint_radius(b)
    assert gap >= two_bowls.scene.placement_region.clearance_m
    assert [(o.name, o.size, o.state) for o in first.scene.objects] == [
        (o.name, o.size, o.state) for o in two_bowls.scene.objects
    ]


def test_an_object_without_a_region_of_its_own_is_drawn_from_the_scenes(two_bowls: Task) -> None:
    wide = two_bowls.scene.placement_region.model_copy(
        update={"x_min_m": 0.35, "x_max_m": 0.75, "y_min_m": -0.2, "y_max_m": 0.2}
    )
    objects = [o.model_copy(update={"placement_region": None}) for o in two_bowls.scene.objects]
    task = replace(
        two_bowls, scene=two_bowls.scene.model_copy(update={"placement_region": wide, "objects": objects})
    )
    for o in placed_anew(task, 3).scene.objects:
        assert wide.x_min_m <= o.position_xy_m[0] <= wide.x_max_m
        assert wide.y_min_m <= o.position_xy_m[1] <= wide.y_max_m


def test_read_log_rejects_a_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot read the task record"):
        read_log(tmp_path / "none.jsonl")


def test_a_region_too_small_for_its_objects_is_an_error_naming_the_scene(two_bowls: Task) -> None:
    # Two inverted 16 cm bowls (footprint radius 11.3 cm) do not fit 2 cm apart when bowl_b's
    # region is a 4 x 4 cm square at bowl_a's.
    a, b = two_bowls.scene.objects
    assert a.placement_region is not None
    cramped = b.model_copy(update={"placement_region": a.placement_region.model_copy(
        update={"x_min_m": 0.65, "x_max_m": 0.69, "y_min_m": -0.02, "y_max_m": 0.02})})  # fmt: skip
    task = replace(two_bowls, scene=two_bowls.scene.model_copy(update={"objects": [a, cramped]}))
    with pytest.raises(InputError, match="no collision-free placement for 'bowl_b'") as err:
        placed_anew(task, 3)
    assert str(two_bowls.scene_path) in str(err.value) and "placement_region" in str(err.value)
