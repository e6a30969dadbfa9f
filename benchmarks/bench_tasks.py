"""The task composer's figures: the example tasks run many times in physics, and their dry-run time.

Cases (``examples/tasks/``, on dual_panda unless ``--robot`` says otherwise):

- ``bowls``: ``flip_three_bowls.yaml`` over N seeded scenes. Each scene seed places the bowls anew
  inside the scene's placement region (what ``binomap run --seed K`` does). A placement whose
  dry-run is not feasible is drawn again and counted, so every scene is one where the dry-run says
  the skill reaches both bowls. Each scene then runs twice, each time in a fresh World: with the
  recovery ladder and with ``--no-recovery``. Success: the task succeeded, that is every bowl was
  judged upright by physics at the end.
- ``cup``: ``poke_cup.yaml`` over N seeded scenes, with and without recovery: poke the toppled
  cup upright, knock it over with the rod (by contact), and put it right again. The knock counts
  when the check after it fails (the cup no longer upright); the run is recovered when the task
  then succeeds. Without recovery the fallback poke never runs, so a knock is a failure.
- ``pre_grasping``, ``rearrangement``, ``error_recovery``: the paper's three applications
  (``examples/tasks/``), each over N seeded scenes with recovery, with ``--no-recovery`` and with
  one ``disturb`` injected (``--variants``). Success is judged from the physics state at the end,
  not from the task's own steps: pre-grasping, the basket upright, held by both grippers and its
  bottom at least 8 cm above the table it stood on; rearrangement, every bowl upright and each resting in the
  one below (the base bowl on the large one, the small one on the base one); error recovery, the
  mug upright with at least 70 % of the water spheres inside it. The disturbed variant knocks the
  object of a seeded ``skill`` or ``grasp`` step with the rod (a seeded heading, 3 cm past its
  centre at 0.2 m/s, 4 cm above the table) just before that step, with recovery on.
- ``dry-run``: each example's ``binomap run TASK --dry-run``, one new process each, timed from its
  start to its exit as a user waits for it (imports, the World, the plan), three times; and the
  planning alone (``plan()``'s own clock, as the dry-run's table prints it).

Seeds: the reported scenes are seeds ``--seed-base`` (1000) onwards. The examples, the
placement regions and the disturbance were designed on seeds 0-99 and the scenes as written;
none of the reported seeds was looked at before it was reported.

Records go to ``--out`` (``benchmarks/results/tasks``): ``trials.jsonl`` (one line per finished
run, fsynced; a rerun with the same arguments resumes), ``timings.csv``, ``run.json`` (the
arguments and the machine), ``dry_run.json`` and ``table.md``. Primitives are the examples' own
(``out/primitives/ROBOT/PAIR.json``), learned first where missing, as ``binomap run`` does.

Run: ``.venv/bin/python benchmarks/bench_tasks.py [--scenes 20] [--workers 2] [--only cup,bowls,dry-run]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

import binomap_core.sensing.bullet  # noqa: F401  (first: PyBullet imported without its banner)
from binomap_core import plugins
from binomap_core.errors import InputError
from binomap_core.io import write_json, write_text
from binomap_core.runtime.benchmark import environment
from binomap_core.runtime.compose import Task, load_task
from binomap_core.runtime.compose.closed_loop import run
from binomap_core.runtime.compose.keys import Recovery
from binomap_core.runtime.compose.learning import learn_missing
from binomap_core.runtime.compose.placement import placed_anew
from binomap_core.runtime.compose.planning import plan
from binomap_core.runtime.compose.predicates import PredicateArgs
from binomap_core.runtime.compose.record import Record, in_event_order
from binomap_core.runtime.compose.steps.disturb import Disturbance, DisturbKeys
from binomap_core.runtime.compose.steps.handling import Grasp
from binomap_core.runtime.compose.steps.skill import SkillRun
from binomap_core.runtime.compose.task import Step
from binomap_core.runtime.evaluate.executors import LocalExecutor
from binomap_core.runtime.evaluate.store import RunStore
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.world import World, WorldLayout

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples" / "tasks"
CASES = {
    "cup": EXAMPLES / "poke_cup.yaml",
    "bowls": EXAMPLES / "flip_three_bowls.yaml",
    "pre_grasping": EXAMPLES / "pre_grasping.yaml",
    "rearrangement": EXAMPLES / "rearrangement.yaml",
    "error_recovery": EXAMPLES / "error_recovery.yaml",
}
APPLICATIONS = ("pre_grasping", "rearrangement", "error_recovery")
"""The cases judged by :data:`CRITERIA` from the physics state at the end."""
LIFT_TARGET_M = 0.08
"""Pre-grasping: how far above the table, where it started once wrapped upright, the basket's
bottom must be held [m]."""
BOX_LOW_M = 0.002
"""How far below an object's bottom Bullet's bounding box reads (its collision margin) [m]."""
VARIANTS = ("recovery", "no-recovery", "disturbed")
DRY_RUN_EXAMPLES = ("flip_two_bowls.yaml", "flip_three_bowls.yaml", "poke_cup.yaml")
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "tasks"
MAX_DRAWS = 10
"""Placements drawn for one scene seed before the scene is given up as unreachable [-]."""
DRAW_STRIDE = 1_000_003
"""Placement seed of draw k of scene seed s: ``s + k * DRAW_STRIDE`` (draw 0 is ``--seed s``)."""
DRY_RUN_REPEATS = 3


@dataclass(frozen=True)
class TaskTrial:
    """One seeded scene of one case, run with or without the recovery ladder, or disturbed."""

    case: str
    robot: str
    seed: int
    recovery: bool
    disturbed: bool = False

    @property
    def variant(self) -> str:
        return "disturbed" if self.disturbed else "recovery" if self.recovery else "no-recovery"

    @property
    def key(self) -> str:
        return f"{self.case}/{self.robot}/{self.seed}/{self.variant}"


def _judge(world: World, name: str, predicate: str, other: str | None = None) -> bool:
    return bool(
        plugins.get("composer_predicate", predicate).judge(world.state(), PredicateArgs(name, other)).success
    )


def _lifted_by_both(world: World, record: Record) -> dict[str, bool]:
    status = world.status("basket")
    return {
        "upright": _judge(world, "basket", "upright"),
        "held_by_both": status.held and set(status.touching_arms) == {"left", "right"},
        # It started on the table (its bottom at 0); the box reads about 2 mm low (LIFT_CLEARANCE_M).
        "raised_8cm": status.height_m + BOX_LOW_M >= LIFT_TARGET_M,
    }


def _stacked(world: World, record: Record) -> dict[str, bool]:
    return {
        "upright": all(_judge(world, n, "upright") for n in ("bowl_large", "bowl_base", "bowl_small")),
        "base_in_large": _judge(world, "bowl_base", "on_top", "bowl_large"),
        "small_in_base": _judge(world, "bowl_small", "on_top", "bowl_base"),
    }


def _poured(world: World, record: Record) -> dict[str, bool]:
    return {
        "mug_upright": _judge(world, "mug", "upright"),
        "contains": _judge(world, "mug", "contains", "pitcher"),
    }


CRITERIA: dict[str, Callable[[World, Record], dict[str, bool]]] = {
    "pre_grasping": _lifted_by_both,
    "rearrangement": _stacked,
    "error_recovery": _poured,
}
"""The applications' success, judged from the physics state at the end of a run."""


def with_disturbance(task: Task, seed: int) -> tuple[Task, dict[str, Any]]:
    """``task`` with a rod's knock before one of its top-level ``skill`` or ``grasp`` steps, on
    that step's object, all drawn from ``seed``: the step, the heading."""
    rng = np.random.default_rng(seed)
    options = [i for i, s in enumerate(task.steps) if isinstance(s.args, SkillRun | Grasp)]
    index = int(rng.choice(options))
    target = task.steps[index]
    ref = target.args.object
    heading = float(rng.uniform(-180.0, 180.0))
    keys = DisturbKeys.model_validate({"disturb": ref.text, "heading_deg": heading, "travel_m": 0.03})
    knock = Step(
        id="injected_disturb",
        type="disturb",
        keys=keys,
        args=Disturbance(ref, float(np.radians(heading)), keys.height_m, keys.speed_m_s, keys.travel_m),
        location=target.location,
        pre=(),
        post=(),
        retry=0,
        recovery=Recovery.NONE,
        fallback=(),
        on_failure=(),
        children=(),
        binds=(),
    )
    steps = (*task.steps[:index], knock, *task.steps[index:])
    return replace(task, steps=steps), {"before": target.id, "object": ref.text, "heading_deg": heading}


def _reachable(task: Task, seed: int, runner: RolloutRunner) -> tuple[Task, int, int]:
    """The scene of ``seed`` placed anew, drawn again while its dry-run is not feasible (or the
    objects drawn first left no collision-free room for a later one): the task placed, its
    placement seed and the draws rejected."""
    for draw in range(MAX_DRAWS):
        placement_seed = seed + draw * DRAW_STRIDE
        try:
            placed = placed_anew(task, placement_seed)
        except InputError:  # the objects drawn first left no room for a later one: draw them all again
            continue
        world = runner.world(WorldLayout.from_scene(placed.scene), placement_seed)
        if plan(placed, world, runner).feasible:
            return placed, placement_seed, draw
    raise RuntimeError(f"no reachable placement for scene seed {seed} in {MAX_DRAWS} draws")


def _summary(record: Record) -> dict[str, Any]:
    steps = in_event_order(record.steps)
    failed = next((s for s in record.steps if not s.success), None)
    return {
        "success": record.success,
        "failed_step": None
        if failed is None
        else {"step": failed.step, "outcome": failed.verdict.outcome.value, "reason": failed.verdict.reason},
        "steps": [
            {
                "step": s.step,
                "outcome": s.verdict.outcome.value,
                "reason": s.verdict.reason,
                "recovery": s.recovery,
                "attempts": [a.rung for a in s.attempts],
                "poses_after": {n: p.to_dict() for n, p in s.poses.items()},
            }
            for s in steps
        ],
        "task_wall_s": record.wall_s,
    }


def run_trial(trial: TaskTrial) -> tuple[TaskTrial, dict[str, Any], float]:
    """Place, dry-run and run one seeded scene in fresh Worlds; its record and wall time [s]."""
    tic = time.perf_counter()
    task = load_task(CASES[trial.case], robot=trial.robot)
    runner = RolloutRunner(plugins.get("robot", trial.robot))
    injected: dict[str, Any] | None = None
    criteria: dict[str, bool] | None = None
    try:
        placed, placement_seed, rejected = _reachable(task, trial.seed, runner)
        world = runner.world(WorldLayout.from_scene(placed.scene), placement_seed)
        running = placed
        if trial.disturbed:
            running, injected = with_disturbance(placed, trial.seed)
        record = run(running, world, runner, recovery=trial.recovery)
        if trial.case in CRITERIA:
            world.settle(1.0, 3.0)
            criteria = CRITERIA[trial.case](world, record)
    finally:
        runner.close()
    flags = "" if trial.recovery else " --no-recovery"
    summary = _summary(record)
    if criteria is not None:
        summary.update(task_success=summary["success"], criteria=criteria, success=all(criteria.values()))
    out = {
        "key": trial.key,
        "case": trial.case,
        "robot": trial.robot,
        "seed": trial.seed,
        "recovery": trial.recovery,
        "placement_seed": placement_seed,
        "rejected_draws": rejected,
        "placements": {
            o.name: {"x_m": float(o.position_xy_m[0]), "y_m": float(o.position_xy_m[1]), "yaw_rad": o.yaw_rad}
            for o in placed.scene.objects
        },
        "command": f"binomap run {CASES[trial.case].relative_to(ROOT)} --robot {trial.robot} "
        f"--seed {placement_seed}{flags}",
        "variant": trial.variant,
        "injected": injected,
        **summary,
    }
    return trial, out, time.perf_counter() - tic


def _knocked(record: dict[str, Any]) -> bool:
    """The cup's check after the knock failed at first: the rod knocked it over."""
    for step in record["steps"]:
        if step["step"] == "upright_again":
            return bool(step["attempts"]) and (step["outcome"] != "success" or step["recovery"] is not None)
    return False


def _variant(record: dict[str, Any]) -> str:
    """The variant of a record written before variants were recorded."""
    return "recovery" if record["recovery"] else "no-recovery"


def _rate(hits: int, n: int) -> str:
    return f"{hits}/{n} = {100.0 * hits / n:.1f} %" if n else "-"


def tables(records: list[dict[str, Any]], dry: dict[str, Any] | None) -> tuple[str, dict[str, Any]]:
    """The Markdown table and the JSON summary of the finished runs."""
    lines = ["| case | robot | runs | result |", "|---|---|---|---|"]
    summary: dict[str, Any] = {}
    for case in CASES:
        for robot in sorted({r["robot"] for r in records if r["case"] == case}):
            mine = [r for r in records if r["case"] == case and r["robot"] == robot]
            for variant in VARIANTS:
                rows = [r for r in mine if r.get("variant", _variant(r)) == variant]
                if not rows:
                    continue
                ok = sum(r["success"] for r in rows)
                label = {
                    "recovery": "recovery on",
                    "no-recovery": "--no-recovery",
                    "disturbed": "disturbed, recovery on",
                }[variant]
                entry: dict[str, Any] = {"runs": len(rows), "successes": ok}
                failures = Counter(
                    f"{r['failed_step']['step']} {r['failed_step']['outcome']}"
                    for r in rows
                    if r["failed_step"] is not None
                )
                entry["failures"] = dict(sorted(failures.items()))
                entry["rejected_draws"] = sum(r["rejected_draws"] for r in rows)
                text = _rate(ok, len(rows))
                if case == "cup":
                    knocked = [r for r in rows if _knocked(r)]
                    recovered = sum(r["success"] for r in knocked)
                    entry.update(knocked_over=len(knocked), recovered=recovered)
                    text += f"; knocked over {len(knocked)}, recovered {_rate(recovered, len(knocked))}"
                if case in CRITERIA:
                    unmet = Counter(k for r in rows for k, v in r["criteria"].items() if not v)
                    entry["unmet"] = dict(sorted(unmet.items()))
                    if unmet:
                        text += "; unmet: " + ", ".join(f"{k} x{n}" for k, n in sorted(unmet.items()))
                if failures:
                    text += " (failed: " + ", ".join(f"{k} x{n}" for k, n in sorted(failures.items())) + ")"
                summary[f"{case}/{robot}/{label}"] = entry
                lines.append(f"| {case} | {robot} | {label} | {text} |")
    if dry:
        lines += ["", "| example | dry-run, whole command [s] (median / max of 3) | planning alone [s] |",
                  "|---|---|---|"]  # fmt: skip
        for name, row in dry.items():
            lines.append(f"| {name} | {row['median_s']:.2f} / {row['max_s']:.2f} | {row['plan_s']:.2f} |")
    return "\n".join(lines) + "\n", summary


def time_dry_runs(robot: str) -> dict[str, Any]:
    """Each example's dry-run as a new ``binomap`` process, ``DRY_RUN_REPEATS`` times [s]."""
    out: dict[str, Any] = {}
    for name in DRY_RUN_EXAMPLES:
        argv = [sys.executable, "-m", "binomap_core.runtime.cli.main", "run", str(EXAMPLES / name),
                "--robot", robot, "--dry-run", "--json"]  # fmt: skip
        walls, plans = [], []
        for _ in range(DRY_RUN_REPEATS):
            tic = time.perf_counter()
            done = subprocess.run(argv, check=True, capture_output=True, text=True)
            walls.append(time.perf_counter() - tic)
            plans.append(float(json.loads(done.stdout)["wall_s"]))
        out[name] = {"walls_s": walls, "median_s": statistics.median(walls), "max_s": max(walls),
                     "plan_s": statistics.median(plans)}  # fmt: skip
        print(f"{name}: dry-run {statistics.median(walls):.2f} s (plan {statistics.median(plans):.2f} s)",
              file=sys.stderr)  # fmt: skip
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", type=int, default=20, help="seeded scenes per case")
    parser.add_argument("--seed-base", type=int, default=1000, help="first scene seed")
    parser.add_argument("--robot", default="dual_panda")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--only", default="cup,bowls,dry-run", help="comma-separated cases")
    parser.add_argument(
        "--variants", default="recovery,no-recovery", help=f"comma-separated, of {', '.join(VARIANTS)}"
    )
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--force", action="store_true", help="start over instead of resuming")
    args = parser.parse_args()
    only = [c for c in args.only.split(",") if c]
    unknown = [c for c in only if c not in (*CASES, "dry-run")]
    if unknown:
        parser.error(f"unknown case(s) {unknown}: choose from {[*CASES, 'dry-run']}")
    for case in only:
        if case in CASES:
            missing = load_task(CASES[case], robot=args.robot, require_primitives=False)
            learn_missing(missing, lambda text: print(f"bench_tasks: {text}", file=sys.stderr))
    arguments = {"scenes": args.scenes, "seed_base": args.seed_base, "max_draws": MAX_DRAWS}
    store = RunStore(args.out, arguments, environment.describe(), force=args.force)
    variants = [v for v in args.variants.split(",") if v]
    if any(v not in VARIANTS for v in variants):
        parser.error(f"unknown variant(s) in {variants}: choose from {list(VARIANTS)}")
    trials = [
        TaskTrial(case, args.robot, args.seed_base + i, variant != "no-recovery", variant == "disturbed")
        for case in only
        if case in CASES
        for i in range(args.scenes)
        for variant in variants
    ]
    todo = [t for t in trials if t.key not in store.records]
    print(f"bench_tasks: {len(todo)} of {len(trials)} runs to do", file=sys.stderr)
    with LocalExecutor(args.workers) as executor:
        for done, (trial, record, wall) in enumerate(executor.map_unordered(run_trial, todo), start=1):
            store.add(trial.key, record, wall)
            print(f"[{done}/{len(todo)}] {trial.key}: {'ok' if record['success'] else 'FAILED'} "
                  f"({wall:.0f} s)", file=sys.stderr)  # fmt: skip
    dry_path = args.out / "dry_run.json"
    dry: dict[str, Any] | None = None
    if "dry-run" in only:
        dry = time_dry_runs(args.robot)
        write_json(
            dry_path,
            {"robot": args.robot, "environment": environment.describe(), "examples": dry},
            force=True,
        )
    elif dry_path.is_file():
        dry = json.loads(dry_path.read_text(encoding="utf-8"))["examples"]
    text, summary = tables(list(store.records.values()), dry)
    write_text(args.out / "table.md", text, force=True)
    write_json(args.out / "summary.json", summary, force=True)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
