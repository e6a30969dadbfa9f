"""``binomap evaluate``: suites, seeds, the run directory (resume, torn lines, arguments) and the
executors, which must give the same trials on a process pool and on Ray."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from binomap_core.errors import ConfigError, InputError
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.evaluate.engine import EvalSettings, LearnTask, PrimitiveCache, learn_task
from binomap_core.runtime.evaluate.plan import Protocol, derived_seeds, plan_row
from binomap_core.runtime.evaluate.store import RunStore
from binomap_core.runtime.evaluate.suites import HELD_OUT_SIZES, SUITES, Method, get_suite
from binomap_core.runtime.evaluate.tables import markdown_text, tally
from binomap_core.runtime.evaluate.trial import not_learned, prepare_worker
from binomap_core.scenes.region import TrialPlacement

ARGS = {"suite": "table-a", "trials": 2}
TABLES = ("table.md", "table.csv", "trials.jsonl")


def _record(key: str, row: str, success: bool, outcome: str = "success") -> dict[str, object]:
    return {"key": key, "row": row, "success": success, "outcome": outcome}


def test_suites_hold_the_papers_rows():
    a = get_suite("table-a")
    assert {r.pair for r in a.rows} == {
        "poking-cup", "poking-mug", "pivoting-bowl", "pivoting-box", "wrapping-ball", "wrapping-basket"
    }  # fmt: skip
    assert {r.method for r in a.rows} == set(Method)
    assert all(r.trials == 30 for r in a.rows)
    b = get_suite("table-b")
    assert len(b.rows) == 10 and {r.variant.ablate for r in b.rows} == {
        None, "map_points", "smooth_points", "smooth_pose", "adjust_contact"
    }  # fmt: skip
    assert len(get_suite("table-c").rows) == 15
    d = get_suite("table-d", baselines=False)
    assert {(r.level, r.trials) for r in d.rows} == {("instance", 30), ("category", 10)} and len(d.rows) == 16
    assert {r.robot for r in get_suite("cross-embodiment").rows} == {"dual_xarm6"}
    for name in SUITES:
        rows = get_suite(name).rows
        assert len({r.key for r in rows}) == len(rows)


def test_unknown_suite_and_pair_name_the_closest():
    with pytest.raises(ConfigError, match="table-a"):
        get_suite("table_a")
    with pytest.raises(ConfigError, match="poking-cup"):
        get_suite("table-a", only=("poking-cups",))


def test_groups_and_suites_never_share_placement_seeds():
    a = derived_seeds(0, 5, "table-a", "poking-cup@dual_panda@instance")
    assert a == derived_seeds(0, 5, "table-a", "poking-cup@dual_panda@instance")
    assert a[:3] == derived_seeds(0, 3, "table-a", "poking-cup@dual_panda@instance")
    others = [
        derived_seeds(0, 5, "table-d", "poking-cup@dual_panda@instance"),
        derived_seeds(0, 5, "table-a", "poking-mug@dual_panda@instance"),
        derived_seeds(1, 5, "table-a", "poking-cup@dual_panda@instance"),
    ]
    assert all(not set(a) & set(o) for o in others)


def test_store_drops_a_torn_last_line_and_refuses_other_arguments(tmp_path: Path, capsys):
    store = RunStore(tmp_path, ARGS, {})
    store.add("r#000", _record("r#000", "r", True), 1.0)
    store.add("r#001", _record("r#001", "r", False, "not_upright"), 2.0)
    with (tmp_path / "trials.jsonl").open("a") as f:
        f.write('{"key": "r#002", "row"')  # killed mid-write
    again = RunStore(tmp_path, ARGS, {})
    assert set(again.records) == {"r#000", "r#001"} and again.dropped_torn_line
    assert "torn" in capsys.readouterr().err
    assert (tmp_path / "trials.jsonl").read_text().endswith("\n")
    again.add("r#002", _record("r#002", "r", True), 1.5)
    assert len(RunStore(tmp_path, ARGS, {}).records) == 3
    with pytest.raises(InputError, match="--force"):
        RunStore(tmp_path, {**ARGS, "trials": 3}, {})
    assert RunStore(tmp_path, {**ARGS, "trials": 3}, {}, force=True).records == {}


def test_a_corrupt_line_before_the_last_is_an_error(tmp_path: Path):
    RunStore(tmp_path, ARGS, {})
    (tmp_path / "trials.jsonl").write_text("not json\n" + json.dumps(_record("a", "r", True)) + "\n")
    with pytest.raises(InputError, match=r"line 1|:1"):
        RunStore(tmp_path, ARGS, {})


def test_tables_follow_the_layout_and_are_stable():
    suite = get_suite("table-b")
    records = [
        _record(f"{r.key}#{i:03d}", r.key, i % 2 == 0, "success" if i % 2 == 0 else "slipped")
        for r in suite.rows
        for i in range(4)
    ]
    results = tally(suite, records)
    text = markdown_text(suite, results)
    assert "| map_points | smooth_points | smooth_pose | adjust_contact |" in text
    assert text.count("02/04") == len(suite.rows) * 2  # main table and failures table
    assert text == markdown_text(suite, tally(suite, list(reversed(records))))


def test_a_demonstration_that_learning_refused_fails_its_rows_as_not_learned(tmp_path: Path):
    """A refused demonstration is kept (a rerun does not learn it again) and every trial of its rows
    is recorded as not learned, with the trial's planned seed, placement and size."""
    suite = get_suite("table-b", only=("pivoting-bowl",))
    row = next(r for r in suite.rows if r.variant.name == "no-map_points")
    refused = tmp_path / "no-map_points" / "pivoting-bowl.not-learned.json"
    refused.parent.mkdir()
    refused.write_text(json.dumps({"error": "the left hand has 0 valid frame(s)"}))
    cache = PrimitiveCache(tmp_path, seed=0, workers=1, echo=lambda _: None)
    assert cache.get(row.variant, row.pair) is None
    assert cache.refused == {"no-map_points/pivoting-bowl": "the left hand has 0 valid frame(s)"}
    trial = plan_row(suite, row, 0, Protocol.WORKSPACE, lambda seed: TrialPlacement(0.01, -0.02, 0.0))[0]
    outcome = not_learned(row, trial, cache.refusal(row.variant, row.pair))
    assert outcome.record["outcome"] == "not_learned" and outcome.record["success"] is False
    assert outcome.record["placement"] == {"x": 0.01, "y": -0.02, "yaw": 0.0}
    assert outcome.record["seed"] == trial.seed and outcome.key == f"{row.key}#000"
    result = tally(suite, [outcome.record])[row.key]
    assert result.failures == (("not_learned", 1),)


def test_the_bracket_schedule_reaches_learning_and_the_run_record(monkeypatch):
    """``--contact-schedule bracket`` is recorded in run.json (a rerun must match it) and reaches
    the learn; Eq. 4's schedule is left out of the record, so the runs made before resume."""
    from binomap_core.runtime.benchmark import learning

    assert "schedule" not in EvalSettings("table-a").arguments()
    assert EvalSettings("table-a", schedule="bracket").arguments()["schedule"] == "bracket"
    seen: list[str] = []

    def fake_learn(*args, **kwargs):
        seen.append(kwargs["schedule"])
        raise InputError("stopped here")

    monkeypatch.setattr(learning, "learn_for_bench", fake_learn)
    result = learn_task(
        LearnTask("pushing-heavy_basket", get_suite("table-d").rows[0].variant, 9702, 1, "bracket")
    )
    assert seen == ["bracket"] and result.primitive is None and result.error == "stopped here"


def test_a_worker_is_set_up_once_before_its_first_trial_clock_starts():
    import sys

    from binomap_core.runtime.benchmark.series import runner_for
    from binomap_core.tasks.model import get_task_pair
    from binomap_planners.collision import collision_world

    prepare_worker("dual_panda", "pivoting-box")
    runner = runner_for("dual_panda")
    backend = runner.backend(get_task_pair("pivoting-box").physics)
    world = collision_world(runner.adapter)
    assert "open3d" in sys.modules
    prepare_worker("dual_panda", "pivoting-box")  # the second call builds nothing
    assert runner_for("dual_panda") is runner
    assert runner.backend(get_task_pair("pivoting-box").physics) is backend
    assert collision_world(runner.adapter) is world


def test_cli_refuses_bad_arguments(tmp_path: Path, capsys):
    assert main(["evaluate", "table-a", "--only", "poking-cups", "--out", str(tmp_path / "x")]) == 2
    assert "poking-cup" in capsys.readouterr().err
    assert main(["evaluate", "table-a", "--trials", "0", "--out", str(tmp_path / "x")]) == 2
    assert main(["evaluate", "table-a", "--address", "1.2.3.4:6379", "--out", str(tmp_path / "y")]) == 2


def _tables(folder: Path) -> dict[str, bytes]:
    out = {name: (folder / name).read_bytes() for name in ("table.md", "table.csv")}
    lines = (folder / "trials.jsonl").read_text().splitlines()
    out["trials"] = "\n".join(sorted(lines)).encode()
    return out


@pytest.mark.slow
def test_killed_run_resumes_to_the_same_tables_and_ray_gives_the_same_trials(tmp_path: Path):
    pytest.importorskip("ray")
    argv = ["evaluate", "table-a", "--only", "poking-cup", "--no-baselines", "--trials", "2"]
    full = tmp_path / "full"
    assert main([*argv, "--out", str(full)]) == 0
    reference = _tables(full)
    records = (full / "trials.jsonl").read_text().splitlines()
    assert len(records) == 2 and all(json.loads(r)["primitive_sha256"] for r in records)
    assert (full / "chart.png").read_bytes()[:4] == b"\x89PNG"

    killed = tmp_path / "killed"
    shutil.copytree(full, killed)
    torn = records[0] + "\n" + records[1][: len(records[1]) // 2]
    (killed / "trials.jsonl").write_text(torn)
    assert main([*argv, "--out", str(killed), "--json"]) == 0
    assert _tables(killed) == reference

    on_ray = tmp_path / "ray"
    on_ray.mkdir()
    for learned in ("primitives", "workspaces"):  # learning and the workspace are not the executor's
        shutil.copytree(full / learned, on_ray / learned)
    assert main([*argv, "--out", str(on_ray), "--executor", "ray", "--workers", "1"]) == 0
    assert _tables(on_ray) == reference


COMMITTED_RUNS = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "evaluate"


@pytest.mark.parametrize(
    "name",
    [
        "table-a",
        "table-b",
        "table-c",
        "table-d",
        "cross-embodiment",
        "cross-embodiment-seed7000",
        "table-a-seed7000",
        "trial-time",
        *(f"instance-seeds/{p.name}" for p in sorted((COMMITTED_RUNS / "instance-seeds").iterdir())),
    ],
)
def test_the_committed_tables_are_what_their_trial_records_give(name: str):
    """The run records behind the README's tables: every committed table (and its failures) is the
    tally of the committed trials, and every row has all its trials."""
    folder = COMMITTED_RUNS / name
    args = json.loads((folder / "run.json").read_text())["arguments"]
    suite = get_suite(args["suite"], args["baselines"], args["only"])
    records = [json.loads(line) for line in (folder / "trials.jsonl").read_text().splitlines()]
    results = tally(suite, records)
    for row in suite.rows:
        assert results[row.key].trials == (args["trials"] or row.trials) * (
            HELD_OUT_SIZES if row.level == "category" else 1
        )
    assert (folder / "table.md").read_text().startswith(markdown_text(suite, results))
