"""``binomap run``: a task file planned before anything moves (``--dry-run``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from binomap_core.errors import ConfigError, OutputExistsError
from binomap_core.runtime.cli.common import CommandResult

if TYPE_CHECKING:
    from binomap_core.runtime.compose import Task


def _note(text: str) -> None:
    sys.stderr.write(f"binomap: {text}\n")
    sys.stderr.flush()


def load_runnable(path: Path, robot: str | None) -> Task:
    """The task at ``path`` with every primitive it names: those not learned yet are learned first
    into their files (:func:`~binomap_core.runtime.compose.learning.learn_missing`), said on stderr.

    Raises:
        InputError: the task is invalid (before anything is learned).
    """
    from binomap_core.runtime.compose import load_task
    from binomap_core.runtime.compose.learning import learn_missing

    task = load_task(path, robot=robot, require_primitives=False)
    if not task.missing_primitives:
        return task
    learn_missing(task, _note)
    return load_task(path, robot=robot)


def _run(args: argparse.Namespace) -> CommandResult:
    from binomap_core import plugins
    from binomap_core.runtime.compose.plan import plan
    from binomap_core.runtime.execution.runner import RolloutRunner
    from binomap_core.runtime.world import WorldLayout

    if not args.dry_run:
        raise ConfigError("running a task moves the arms: only '--dry-run' is available", field="--dry-run")
    out: Path | None = args.plan_out
    if out is not None and out.is_dir() and any(out.iterdir()) and not args.force:
        raise OutputExistsError(out)
    task = load_runnable(args.task, args.robot)
    runner = RolloutRunner(plugins.get("robot", task.robot))
    try:
        world = runner.world(WorldLayout.from_scene(task.scene))
        task_plan = plan(task, world, runner)
    finally:
        runner.close()
    data = task_plan.to_dict()
    files: list[str] = []
    if args.plan_out is not None:
        files = [str(p) for p in task_plan.write_trajectories(args.plan_out, force=args.force)]
        data["plan_out"] = files
    return CommandResult(data, task_plan.table(), exit_code=0 if task_plan.feasible else 1, files=files)


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``run``."""
    p = sub.add_parser(
        "run",
        help="run a task file; --dry-run plans every motion (IK, timing, safety) and moves nothing",
    )
    p.add_argument("task", type=Path, help="a task file (kind: task)")
    p.add_argument("--robot", help="robot embodiment (default: the task's, else its scene's)")
    p.add_argument(
        "--dry-run",
        action="store_true",
        help="plan every motion from the predicted state and print the plan; exit 1 if any is infeasible",
    )
    p.add_argument(
        "--plan-out",
        type=Path,
        help="with --dry-run: write each planned motion here as a joint_trajectory file",
    )
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON on stdout")
    p.set_defaults(handler=_run)
