"""The grammar task planner over the shipped instructions (``benchmarks/planner/instructions.yaml``).

Each instruction names an example scene and either the step sequence its task must have or the
kind of refusal it must get (the file says how each was written: a tuning set the planner was
developed on, and a held-out set written before it existed). Each scene is observed once with the
``sim`` perception backend (its World built and let settle, as ``binomap plan`` does), so that the
figures measure the planner alone. Every instruction then goes through what ``binomap plan`` does
(:func:`~binomap_core.runtime.instruct.pipeline.plan_instruction`): the proposal, the schema and
name checks, the check of the perceived objects and the dry-run, with up to two repairs.

Figures, per set and together:

- feasible instructions: the share whose task passed the dry-run and whose step sequence (as
  :func:`~binomap_core.runtime.instruct.sequence.step_sequence` reads it from the loaded task) is
  the expected one;
- infeasible ones: the share refused with a reason, and the share refused for the expected kind of
  reason; a sample of them (the first of each kind) also through the command line in a process of
  its own, which must exit with code 2 and print one line;
- the time of the proposal and of the schema, name and perception checks per instruction [ms],
  without the dry-run, after one warm-up instruction (the plugin registries and imports are built
  then), and the dry-run's own time [s]. A dry-run is deterministic in its task, so a task planned
  from several phrasings is dry-run once and its plan reused (the count of distinct dry-runs is
  reported).

``--no-dry-run`` is a quick pass without the dry-runs; its figures are not the reported ones.
Records go to ``--out`` (``benchmarks/results/planner``): ``results.json`` (one row per
instruction, the summary, the arguments and the machine) and ``table.md``.

Run: ``.venv/bin/python benchmarks/bench_planner.py [--no-dry-run] [--only t01,h05]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, model_validator

import binomap_core.sensing.bullet  # noqa: F401  (first: PyBullet imported without its banner)
from binomap_core.io import load_model, write_json, write_text
from binomap_core.runtime.benchmark import environment
from binomap_core.runtime.compose import Catalog, task_json_schema
from binomap_core.runtime.compose.planning import TaskPlan
from binomap_core.runtime.compose.task import Task
from binomap_core.runtime.heap import freeze_long_lived
from binomap_core.runtime.instruct import (
    DryRunner,
    PlanFailed,
    PlanRefused,
    PlanRequest,
    Refusal,
    SceneObservation,
)
from binomap_core.runtime.instruct.grammar import GrammarPlanner
from binomap_core.runtime.instruct.observe import observe
from binomap_core.runtime.instruct.pipeline import PlanResult, plan_instruction

ROOT = Path(__file__).resolve().parents[1]
INSTRUCTIONS = ROOT / "benchmarks" / "planner" / "instructions.yaml"
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "planner"
PRIMITIVES = ROOT / "out" / "primitives"
TARGET_FEASIBLE = 0.9
"""The issue's target share of feasible instructions planned right [-]."""
TARGET_MS = 100.0
"""The issue's target time of the proposal and its checks, without the dry-run [ms]."""


class Instruction(BaseModel):
    """One instruction of the set: exactly one of ``expect`` (a sequence, or a key of
    ``sequences``) and ``refuse``."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    id: str
    set: Literal["tuning", "held_out"]
    scene: str
    text: str
    expect: str | list[str] | None = None
    refuse: Refusal | None = None

    @model_validator(mode="after")
    def _one_expectation(self) -> Instruction:
        if (self.expect is None) == (self.refuse is None):
            raise ValueError(f"instruction {self.id}: give exactly one of 'expect' and 'refuse'")
        return self


class InstructionSet(BaseModel):
    """The instruction file: scenes by key (relative to the file), named sequences, instructions."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    scenes: dict[str, str]
    sequences: dict[str, list[str]]
    instructions: list[Instruction]

    def expected(self, item: Instruction) -> list[str] | None:
        """The sequence ``item`` must give."""
        return self.sequences[item.expect] if isinstance(item.expect, str) else item.expect


@dataclass(frozen=True)
class Row:
    """What one instruction gave."""

    item: Instruction
    sequence: list[str] | None
    feasible: bool | None
    refused: Refusal | None
    reason: str
    plan_ms: float
    dry_run_s: float | None
    reused: bool
    proposals: int

    def correct(self, expected: list[str] | None) -> bool:
        if self.item.refuse is not None:
            return self.refused is self.item.refuse
        return self.sequence == expected and self.feasible is not False

    def to_dict(self, expected: list[str] | None) -> dict[str, Any]:
        return {
            "id": self.item.id,
            "set": self.item.set,
            "scene": self.item.scene,
            "text": self.item.text,
            "expected": expected if self.item.refuse is None else self.item.refuse.value,
            "sequence": self.sequence,
            "dry_run_feasible": self.feasible,
            "refused": None if self.refused is None else self.refused.value,
            "reason": self.reason,
            "correct": self.correct(expected),
            "plan_ms": self.plan_ms,
            "dry_run_s": self.dry_run_s,
            "dry_run_reused": self.reused,
            "proposals": self.proposals,
        }


class CachedDryRun:
    """A :class:`DryRunner` that plans each distinct task once (keyed by its scene, robot and every
    step's keys) and hands the same plan back for the same task."""

    def __init__(self, runner: DryRunner) -> None:
        self.runner = runner
        self.plans: dict[tuple[str, ...], tuple[TaskPlan, float]] = {}
        self.last_reused = False

    def __call__(self, task: Task) -> TaskPlan:
        key = (str(task.scene_path.resolve()), task.robot, *(s.keys.model_dump_json() for s in task.walk()))
        self.last_reused = key in self.plans
        if not self.last_reused:
            tic = time.perf_counter()
            self.plans[key] = (self.runner(task), time.perf_counter() - tic)
        return self.plans[key][0]


def _plan(
    item: Instruction,
    seen: SceneObservation,
    catalog: Catalog,
    schema: dict[str, Any],
    task_dir: Path,
    dry: Any,
) -> Row:
    request = PlanRequest(item.text, seen, catalog, schema, task_dir, primitives_dir=PRIMITIVES)
    tic = time.perf_counter()
    try:
        result: PlanResult = plan_instruction(GrammarPlanner(), request, dry_run=dry)
    except PlanRefused as exc:
        return Row(item, None, None, exc.kind, exc.message, 1e3 * (time.perf_counter() - tic), None, False, 1)
    except PlanFailed as exc:
        last = exc.attempts[-1]
        ms = sum(a.propose_ms + a.check_ms for a in exc.attempts)
        return Row(item, None, False, None, exc.message, ms, last.dry_run_s, False, len(exc.attempts))
    ms = sum(a.propose_ms + a.check_ms for a in result.attempts)
    reused = bool(dry is not None and dry.last_reused)
    dry_s = None if dry is None or result.dry_run is None else result.dry_run.wall_s
    feasible = None if result.dry_run is None else result.dry_run.feasible
    return Row(item, list(result.sequence), feasible, None, "", ms, dry_s, reused, len(result.attempts))


def _cli_sample(rows: list[Row], spec: InstructionSet, base: Path) -> list[dict[str, Any]]:
    """The first refused instruction of each kind through ``binomap plan`` in its own process."""
    out: list[dict[str, Any]] = []
    kinds: set[Refusal] = set()
    with tempfile.TemporaryDirectory() as tmp:
        for row in rows:
            kind = row.item.refuse
            if kind is None or kind in kinds:
                continue
            kinds.add(kind)
            scene = (base / spec.scenes[row.item.scene]).resolve()
            argv = [sys.executable, "-m", "binomap_core.runtime.cli.main", "plan", row.item.text]
            argv += ["--scene", str(scene), "--out", str(Path(tmp) / f"{row.item.id}.yaml"), "--no-dry-run"]
            done = subprocess.run(argv, capture_output=True, text=True, cwd=ROOT, check=False)
            lines = done.stderr.strip().splitlines()
            out.append(
                {
                    "id": row.item.id,
                    "text": row.item.text,
                    "exit_code": done.returncode,
                    "stderr_lines": len(lines),
                    "stderr": lines[-1] if lines else "",
                    "ok": done.returncode == 2 and len(lines) == 1 and "Traceback" not in done.stderr,
                }
            )
    return out


def _share(rows: list[dict[str, Any]]) -> tuple[int, int]:
    return sum(r["correct"] for r in rows), len(rows)


def _percent(hit: int, total: int) -> str:
    return f"{hit}/{total} ({100.0 * hit / total:.0f} %)" if total else "-"


def summarize(rows: list[dict[str, Any]], dry_run: bool, cli: list[dict[str, Any]]) -> dict[str, Any]:
    """The figures of the instructions' records ``rows`` (:meth:`Row.to_dict`), per set and in all."""
    summary: dict[str, Any] = {"sets": []}
    for name in ("tuning", "held_out", "all"):
        chosen = [r for r in rows if name in ("all", r["set"])]
        if not chosen:
            continue
        summary["sets"].append(name)
        feasible = [r for r in chosen if isinstance(r["expected"], list)]
        infeasible = [r for r in chosen if isinstance(r["expected"], str)]
        times = [r["plan_ms"] for r in chosen]
        summary[name] = {
            "feasible": _share(feasible),
            "infeasible_refused": (sum(r["refused"] is not None for r in infeasible), len(infeasible)),
            "infeasible_right_kind": _share(infeasible),
            "feasible_refused": sum(r["refused"] is not None for r in feasible),
            "plan_ms_median": statistics.median(times),
            "plan_ms_max": max(times),
            "over_target_ms": sum(t > TARGET_MS for t in times),
        }
    dry = [r["dry_run_s"] for r in rows if r["dry_run_s"] is not None and not r["dry_run_reused"]]
    summary["dry_run"] = dry_run
    summary["distinct_dry_runs"] = len(dry)
    summary["dry_run_s_median"] = statistics.median(dry) if dry else None
    summary["dry_run_s_total"] = sum(dry)
    summary["cli_sample_ok"] = (sum(c["ok"] for c in cli), len(cli))
    return summary


def _result(row: dict[str, Any]) -> str:
    """An instruction's result in words."""
    expected, refused = row["expected"], row["refused"]
    if isinstance(expected, str):
        if row["correct"]:
            return f"ok, refused ({refused})"
        got = f"refused ({refused})" if refused else f"planned: {', '.join(row['sequence'] or [])}"
        return f"expected a refusal ({expected}), {got}"
    if row["correct"]:
        return "ok" + ("" if row["dry_run_feasible"] is None else ", dry-run feasible")
    if refused is not None:
        return f"refused ({refused}): {row['reason']}"
    if row["sequence"] is None:
        return f"failed: {row['reason']}"
    feasible = {None: "", True: " (dry-run feasible)", False: " (dry-run NOT feasible)"}[
        row["dry_run_feasible"]
    ]
    return f"got {', '.join(row['sequence'])}{feasible}"


def table(results: dict[str, Any]) -> str:
    """``table.md`` of a ``results.json`` record."""
    summary, env = results["summary"], results["environment"]
    checked = (
        "with the dry-run"
        if summary["dry_run"]
        else "WITHOUT the dry-run (--no-dry-run): not the reported figures"
    )
    lines = [
        "# Planner benchmark: the grammar planner over benchmarks/planner/instructions.yaml",
        "",
        f"`.venv/bin/python benchmarks/bench_planner.py`, {checked}, sim perception; "
        f"{env['cpu']}, Python {env['python']}.",
        "",
        "| set | feasible: dry-run passes and sequence matches | infeasible: refused with a reason | "
        "infeasible: refused for the expected reason | plan + checks, median / max [ms] | over 100 ms |",
        "|---|---|---|---|---|---|",
    ]
    for name in summary["sets"]:
        s = summary[name]
        lines.append(
            f"| {name.replace('_', '-')} | {_percent(*s['feasible'])} | {_percent(*s['infeasible_refused'])} | "
            f"{_percent(*s['infeasible_right_kind'])} | {s['plan_ms_median']:.1f} / {s['plan_ms_max']:.1f} | "
            f"{s['over_target_ms']} |"
        )
    if summary["dry_run"]:
        lines += [
            "",
            f"{summary['distinct_dry_runs']} distinct dry-runs, median {summary['dry_run_s_median']:.1f} s, "
            f"{summary['dry_run_s_total']:.0f} s in all (a task planned from several phrasings is dry-run once).",
        ]
    ok, total = summary["cli_sample_ok"]
    lines += [
        "",
        f"Through `binomap plan` in a process of its own: {ok}/{total} refused with exit code 2 and one line.",
        "",
        "| id | set | instruction | result | plan + checks [ms] |",
        "|---|---|---|---|---|",
    ]
    for row in results["instructions"]:
        lines.append(
            f"| {row['id']} | {row['set']} | {row['text']} | {_result(row)} | {row['plan_ms']:.1f} |"
        )
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--instructions", type=Path, default=INSTRUCTIONS)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--no-dry-run", action="store_true", help="a quick pass without the dry-runs")
    parser.add_argument("--only", help="comma-separated instruction ids")
    args = parser.parse_args()
    spec = load_model(InstructionSet, args.instructions)
    items = [i for i in spec.instructions if args.only is None or i.id in args.only.split(",")]
    base = args.instructions.parent
    catalog, schema = Catalog.build(), task_json_schema()
    rows: list[Row] = []
    tic = time.perf_counter()
    with DryRunner() as runner, tempfile.TemporaryDirectory() as tmp:
        seen = {
            key: observe(base / path, runner=runner.runner("dual_panda"), image=False, catalog=catalog)
            for key, path in spec.scenes.items()
            if any(i.scene == key for i in items)
        }
        freeze_long_lived()  # as binomap plan does after its observation
        dry = None if args.no_dry_run else CachedDryRun(runner)
        warm = items[0]
        _plan(warm, seen[warm.scene], catalog, schema, Path(tmp), None)
        for item in items:
            rows.append(_plan(item, seen[item.scene], catalog, schema, Path(tmp), dry))
            print(f"{item.id}: {rows[-1].to_dict(spec.expected(item))['correct']}", file=sys.stderr)
    cli = _cli_sample(rows, spec, base)
    records = [r.to_dict(spec.expected(r.item)) for r in rows]
    summary = summarize(records, not args.no_dry_run, cli)
    summary["wall_s"] = time.perf_counter() - tic
    arguments = {
        "instructions": os.path.relpath(args.instructions, ROOT),
        "dry_run": not args.no_dry_run,
        "only": args.only,
    }
    results = {
        "arguments": arguments,
        "environment": environment.describe(),
        "summary": summary,
        "cli_sample": cli,
        "instructions": records,
    }
    write_json(args.out / "results.json", results, force=True)
    text = table(results)
    write_text(args.out / "table.md", text, force=True)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
