"""The committed records of ``benchmarks/bench_tasks.py``, behind the README's task figures."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "tasks"


def _bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_tasks", ROOT / "benchmarks" / "bench_tasks.py")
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
