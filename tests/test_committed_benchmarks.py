"""The committed records of ``benchmarks/bench_tasks.py`` and ``bench_stages.py --accuracy``, behind
the README's figures: each committed table is what its records give."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "tasks"


def _bench(name: str = "bench_tasks") -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_the_committed_task_tables_are_what_their_run_records_give() -> None:
    bench = _bench()
    arguments = json.loads((RESULTS / "run.json").read_text())["arguments"]
    records = [json.loads(line) for line in (RESULTS / "trials.jsonl").read_text().splitlines()]
    dry = json.loads((RESULTS / "dry_run.json").read_text())["examples"]
    text, summary = bench.tables(records, dry)
    assert (RESULTS / "table.md").read_text() == text
    assert json.loads((RESULTS / "summary.json").read_text()) == summary
    # every case ran every scene with and without recovery, each key once
    keys = [r["key"] for r in records]
    assert len(keys) == len(set(keys))
    for entry in summary.values():
        assert entry["runs"] == arguments["scenes"]
    seeds = {r["seed"] for r in records}
    assert seeds == set(range(arguments["seed_base"], arguments["seed_base"] + arguments["scenes"]))
    # a run's success is its steps' (the tally cannot disagree with the records)
    for r in records:
        assert r["success"] == (r["failed_step"] is None)


def test_the_committed_accuracy_table_is_what_its_rows_give() -> None:
    bench = _bench("bench_stages")
    path = ROOT / "benchmarks" / "results" / "stages" / "accuracy.json"
    record = json.loads(path.read_text())
    first, last = record["seeds"]
    pairs = list(record["summary"])
    assert len(record["rows"]) == len(pairs) * (last - first + 1)
    for pair in pairs:
        rows = [r for r in record["rows"] if r["pair"] == pair]
        assert sorted(r["seed"] for r in rows) == list(range(first, last + 1))
        assert bench._summary(rows) == record["summary"][pair]
    assert path.with_suffix(".md").read_text() == bench.accuracy_table(record["summary"])


def test_the_committed_application_tables_are_what_their_records_give() -> None:
    """The three applications' runs (``benchmarks/results/applications/``): each folder's table is
    the tally of its records, and a run's success is that every physics criterion was met."""
    bench = _bench()
    folders = sorted(p for p in (ROOT / "benchmarks" / "results" / "applications").iterdir() if p.is_dir())
    assert folders
    for folder in folders:
        arguments = json.loads((folder / "run.json").read_text())["arguments"]
        records = [json.loads(line) for line in (folder / "trials.jsonl").read_text().splitlines()]
        text, summary = bench.tables(records, None)
        assert (folder / "table.md").read_text() == text
        assert json.loads((folder / "summary.json").read_text()) == summary
        keys = [r["key"] for r in records]
        assert len(keys) == len(set(keys))
        seeds = {r["seed"] for r in records}
        assert seeds == set(range(arguments["seed_base"], arguments["seed_base"] + arguments["scenes"]))
        for r in records:
            assert r["case"] in bench.APPLICATIONS
            assert r["success"] == all(r["criteria"].values())


def test_the_committed_planner_table_is_what_its_results_give() -> None:
    bench = _bench("bench_planner")
    results = json.loads((ROOT / "benchmarks" / "results" / "planner" / "results.json").read_text())
    assert (ROOT / "benchmarks" / "results" / "planner" / "table.md").read_text() == bench.table(results)
    rows = results["instructions"]
    summary = bench.summarize(rows, results["summary"]["dry_run"], results["cli_sample"])
    assert json.loads(json.dumps(summary)) == {k: v for k, v in results["summary"].items() if k != "wall_s"}
    # every instruction of the shipped set was run, once
    spec = bench.load_model(bench.InstructionSet, ROOT / "benchmarks" / "planner" / "instructions.yaml")
    assert [r["id"] for r in rows] == [i.id for i in spec.instructions]


LEARN_SWEEPS = sorted((ROOT / "benchmarks" / "results" / "stages").glob("learn-seeds-*"))


@pytest.mark.parametrize("folder", LEARN_SWEEPS, ids=[f.name for f in LEARN_SWEEPS])
def test_the_committed_learn_sweep_tables_are_what_their_records_give(folder: Path) -> None:
    """``bench_stages.py --learn-seeds 10 --seed-base S``: every pair at every seed, once, and the
    table and summary are the records' (``benchmarks/results/stages/learn-seeds-*``)."""
    sweep = _bench("learn_sweep")
    first, last = json.loads((folder / "run.json").read_text())["arguments"]["seeds"]
    records = [json.loads(line) for line in (folder / "trials.jsonl").read_text().splitlines()]
    keys = [r["key"] for r in records]
    assert len(keys) == len(set(keys))
    pairs = {r["pair"] for r in records}
    for pair in pairs:
        assert sorted(r["seed"] for r in records if r["pair"] == pair) == list(range(first, last + 1))
    text, summary = sweep.summarise(records, sweep._walls(folder))
    assert (folder / "table.md").read_text() == text
    assert json.loads((folder / "summary.json").read_text())["pairs"] == json.loads(json.dumps(summary))
    # a verified learn has one successful candidate: its last, or one that failed only on a
    # twin's size and was kept when no candidate held at every size
    for r in records:
        if "candidates" in r:
            assert sum(c["success"] for c in r["candidates"]) == int(r["verified"])
            kept = [c for c in r["candidates"] if c["success"] and "kept: no candidate" in c["reason"]]
            assert r["verified"] == (r["candidates"][-1]["success"] or bool(kept))


def test_the_learn_sweeps_behind_the_readme_are_committed() -> None:
    names = {f.name for f in LEARN_SWEEPS}
    assert {"learn-seeds-5000", "learn-seeds-6000", "learn-seeds-6000-face_grip"} <= names


def test_the_committed_trial_times_are_what_their_run_records_give() -> None:
    bench = _bench("bench_trial_time")
    folder = ROOT / "benchmarks" / "results" / "evaluate" / "trial-time"
    record = json.loads((folder / "trial_time.json").read_text())
    rows = bench.row_figures(folder)
    assert record["rows"] == rows
    assert len(rows) == 16 and all(r["trials"] in (3, 9) for r in rows)
    for r in rows:
        assert r["meets_target"] == (r["mean_s"] <= bench.MEAN_TARGET_S and r["max_s"] <= bench.MAX_TARGET_S)
        assert sum(r["outcomes"].values()) == r["trials"]
