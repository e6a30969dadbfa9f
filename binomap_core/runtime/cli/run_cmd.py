"""``binomap run``: a task file planned before anything moves (``--dry-run``) or run closed loop
with recovery; ``binomap report``: a run's summary table again, from its record."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from binomap_core.errors import ConfigError, OutputExistsError
from binomap_core.runtime.cli.common import CommandResult, progress

if TYPE_CHECKING:
    from binomap_core.runtime.compose import Step, Task
    from binomap_core.runtime.execution.runner import RolloutRunner
    from binomap_core.runtime.world import World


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


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse before anything runs: options that do not go together, outputs that exist (``args``
    as ``binomap run`` parses them)."""
    if args.plan_out is not None and not args.dry_run:
        raise ConfigError("--plan-out goes with --dry-run", field="--plan-out")
    if args.dry_run and (args.record is not None or args.video is not None or args.no_recovery):
        raise ConfigError(
            "--record, --video and --no-recovery go with a run, not with --dry-run", field="--dry-run"
        )
    out: Path | None = args.plan_out
    if out is not None and out.is_dir() and any(out.iterdir()) and not args.force:
        raise OutputExistsError(out)
    for out_file in (args.record, args.video):
        if out_file is not None and out_file.exists() and not args.force:
            raise OutputExistsError(out_file)


def _dry_run(args: argparse.Namespace, task: Task, world: World, runner: RolloutRunner) -> CommandResult:
    from binomap_core.runtime.compose.planning import plan

    task_plan = plan(task, world, runner)
    task_plan.check_graspable()
    data = task_plan.to_dict()
    files: list[str] = []
    if args.plan_out is not None:
        files = [str(p) for p in task_plan.write_trajectories(args.plan_out, force=args.force)]
        data["plan_out"] = files
    return CommandResult(data, task_plan.table(), exit_code=0 if task_plan.feasible else 1, files=files)


def _shown(task: Task) -> Callable[[Sequence[Step]], Iterable[Step]]:
    """The task's top-level steps through the project's progress bar on stderr (on a terminal): the
    count done, the last step's id, the elapsed time."""

    def shown(steps: Sequence[Step]) -> Iterable[Step]:
        return progress(steps, total=len(steps), desc=task.name, postfix=lambda step: step.id)

    return shown


def _closed_loop(args: argparse.Namespace, task: Task, world: World, runner: RolloutRunner) -> CommandResult:
    from binomap_core.runtime.compose.closed_loop import run
    from binomap_core.runtime.compose.log import LogWriter, record_log, summary_table

    recovery = not args.no_recovery
    writer = (
        None
        if args.record is None
        else LogWriter(args.record, task.name, task.robot, args.seed, recovery, force=args.force)
    )

    try:
        record = run(
            task, world, runner, recovery=recovery, listener=writer, video=args.video, shown=_shown(task)
        )
        if writer is not None:
            writer.end(record)
    finally:
        if writer is not None:
            writer.close()
    data = {
        "task": record.task,
        "robot": record.robot,
        "seed": args.seed,
        "recovery": recovery,
        "success": record.success,
        "wall_s": record.wall_s,
        "steps": [s.to_dict() for s in record.steps],
        "record": None if args.record is None else str(args.record),
        "video": None if args.video is None else str(args.video),
    }
    files = [str(f) for f in (args.record, args.video) if f is not None]
    return CommandResult(
        data, summary_table(record_log(record, args.seed)), exit_code=0 if record.success else 1, files=files
    )


def run_task(args: argparse.Namespace) -> CommandResult:
    """``binomap run``: the task ``args.task`` planned (``--dry-run``) or run closed loop, with the
    options as ``binomap run`` parses them (``binomap plan --run`` passes its own)."""
    from binomap_core import plugins
    from binomap_core.runtime.benchmark.gui import GuiRunner
    from binomap_core.runtime.compose.placement import placed_anew
    from binomap_core.runtime.execution.runner import RolloutRunner
    from binomap_core.runtime.world import WorldLayout

    check_outputs(args)
    task = load_runnable(args.task, args.robot)
    if args.seed is not None:
        task = placed_anew(task, args.seed)
    adapter = plugins.get("robot", task.robot)
    runner = GuiRunner(adapter) if args.gui else RolloutRunner(adapter)
    try:
        world = runner.world(WorldLayout.from_scene(task.scene), args.seed or 0)
        return (_dry_run if args.dry_run else _closed_loop)(args, task, world, runner)
    finally:
        runner.close()


def _report(args: argparse.Namespace) -> CommandResult:
    from binomap_core.runtime.compose.log import read_log, summary_table

    log = read_log(args.record)
    return CommandResult(log.model_dump(mode="json"), summary_table(log), exit_code=0 if log.success else 1)


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``run`` and ``report``."""
    p = sub.add_parser(
        "run",
        help="run a task file closed loop with recovery; --dry-run plans every motion and moves nothing",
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
    p.add_argument("--no-recovery", action="store_true", help="switch the recovery ladder off")
    p.add_argument("--record", type=Path, help="write the run's JSONL event log here")
    p.add_argument("--video", type=Path, help="write an MP4 of the run here (320x240, 12 frames a second)")
    p.add_argument(
        "--seed",
        type=int,
        help="place every object anew by this seed inside the scene's placement region "
        "(default: the scene as written)",
    )
    p.add_argument("--gui", action="store_true", help="show the run in a PyBullet window")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON on stdout")
    p.set_defaults(handler=run_task)

    p = sub.add_parser("report", help="print the summary table of a task run from its JSONL record")
    p.add_argument("record", type=Path, help="a record written by 'binomap run --record'")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON on stdout")
    p.set_defaults(handler=_report)
