"""``binomap plan``: an instruction in words made into a task file by a task planner, checked
against the task schema and the scene as perceived, dry-run, and only then written; ``--run`` runs
it closed loop as ``binomap run`` does (``docs/planners.md``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from binomap_core.errors import ConfigError, OutputExistsError
from binomap_core.runtime.cli.common import CommandResult, key_values
from binomap_core.runtime.cli.run_cmd import check_outputs, run_task

if TYPE_CHECKING:
    from binomap_core.runtime.instruct import PlanResult


def _note(text: str) -> None:
    sys.stderr.write(f"binomap: {text}\n")
    sys.stderr.flush()


def _run_args(args: argparse.Namespace) -> argparse.Namespace:
    """``binomap run``'s arguments for the written task."""
    return argparse.Namespace(
        task=args.task_out,
        robot=args.robot,
        dry_run=False,
        plan_out=None,
        no_recovery=False,
        record=args.record,
        video=args.video,
        seed=None,
        gui=False,
        force=args.force,
    )


def _check(args: argparse.Namespace) -> None:
    """Refuse before anything is perceived: options that do not go together, outputs that exist."""
    if args.run and args.no_dry_run:
        raise ConfigError(
            "--run needs the dry-run: binomap runs only a task it has planned", field="--no-dry-run"
        )
    if (args.record is not None or args.video is not None) and not args.run:
        raise ConfigError(
            "--record and --video go with --run", field="--record" if args.record else "--video"
        )
    if args.task_out.exists() and not args.force:
        raise OutputExistsError(args.task_out)
    if args.run:
        check_outputs(_run_args(args))


def _header(args: argparse.Namespace, planner: str, backend: str) -> list[str]:
    checked = "dry-run" if not args.no_dry_run else "not dry-run (--no-dry-run)"
    return [
        f"Planned by `binomap plan` (planner: {planner}) from the instruction:",
        f"  {' '.join(args.instruction.split())}",
        f"Checked against the task schema and the scene as perceived ({backend}), {checked}; edit it freely.",
    ]


def _counted(n: int, word: str) -> str:
    return f"{n} {word}{'s' if n != 1 else ''}"


def _summary(args: argparse.Namespace, result: PlanResult) -> str:
    last = result.attempts[-1]
    planned = (
        "not dry-run"
        if result.dry_run is None
        else f"dry-run feasible ({_counted(len(result.dry_run.motions), 'motion')} planned in "
        f"{result.dry_run.wall_s:.1f} s)"
    )
    return (
        f"wrote {args.task_out}: {_counted(len(result.sequence), 'motion')}; planned in {last.propose_ms:.0f} ms, "
        f"checked in {last.check_ms:.0f} ms, {planned}; {_counted(len(result.attempts), 'proposal')}"
    )


def _plan(args: argparse.Namespace) -> CommandResult:
    from binomap_core import plugins
    from binomap_core.io import write_text
    from binomap_core.runtime.compose import Catalog, task_json_schema
    from binomap_core.runtime.heap import freeze_long_lived
    from binomap_core.runtime.instruct import DryRunner, PlanRequest, plan_instruction
    from binomap_core.runtime.instruct.observe import observe
    from binomap_core.scenes.model import load_scene

    _check(args)
    options = key_values(args.planner_option, "--planner-option")
    planners = plugins.registry("task_planner")
    if args.planner not in planners:
        raise ConfigError(
            f"unknown planner '{args.planner}'",
            field="--planner",
            choices=planners.names(),
            value=args.planner,
        )
    planner = planners.get(args.planner)
    catalog = Catalog.build()
    robot = args.robot or load_scene(args.scene).robot
    if robot not in catalog.robots:
        raise ConfigError(
            f"unknown robot '{robot}'", field="--robot", choices=catalog.robots.names(), value=robot
        )
    with DryRunner() as dry_run:
        observation = observe(args.scene, robot, args.backend, runner=dry_run.runner(robot), catalog=catalog)
        freeze_long_lived()  # no full collection walks the start-up heap during the checks
        request = PlanRequest(
            args.instruction, observation, catalog, task_json_schema(), args.task_out.parent, options
        )
        result = plan_instruction(
            planner,
            request,
            max_repairs=args.max_repairs,
            dry_run=None if args.no_dry_run else dry_run,
            robot=args.robot,
            note=_note,
            header=_header(args, planner.name, observation.backend),
        )
    write_text(args.task_out, result.text, force=args.force)
    data: dict[str, Any] = {
        "instruction": args.instruction,
        "planner": planner.name,
        "scene": str(args.scene),
        "backend": observation.backend,
        "out": str(args.task_out),
        "task": result.mapping,
        "sequence": list(result.sequence),
        "attempts": [a.to_dict() for a in result.attempts],
        "dry_run": None if result.dry_run is None else result.dry_run.to_dict(),
        "run": None,
    }
    text = f"{result.text}\n{_summary(args, result)}"
    if not args.run:
        return CommandResult(data, text, files=[str(args.task_out)])
    ran = run_task(_run_args(args))
    data["run"] = ran.data
    return CommandResult(
        data, f"{text}\n{ran.text}", exit_code=ran.exit_code, files=[str(args.task_out), *ran.files]
    )


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``plan``."""
    p = sub.add_parser(
        "plan",
        help="make a task file of an instruction in words: planned, checked, dry-run, then written; "
        "--run runs it",
    )
    p.add_argument("instruction", help='what to do, in words ("flip all the bowls and stack them")')
    p.add_argument("--scene", type=Path, required=True, help="the scene file the task runs in")
    p.add_argument("--out", dest="task_out", type=Path, required=True, help="the task file to write")
    p.add_argument("--planner", default="grammar", help="a registered task planner (default: grammar)")
    p.add_argument(
        "--planner-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a setting of the planner (repeatable), such as a model folder",
    )
    p.add_argument(
        "--max-repairs",
        type=int,
        default=2,
        help="how many times a proposal that fails its checks goes back to the planner (default: 2)",
    )
    p.add_argument("--robot", help="robot embodiment (default: the scene's)")
    p.add_argument(
        "--backend", default="sim", help="the perception backend that finds the objects (default: sim)"
    )
    p.add_argument(
        "--no-dry-run",
        action="store_true",
        help="check the task's schema, names and objects but plan no motion (quicker; not with --run)",
    )
    p.add_argument(
        "--run", action="store_true", help="run the written task closed loop, as 'binomap run' does"
    )
    p.add_argument("--record", type=Path, help="with --run: write the run's JSONL event log here")
    p.add_argument("--video", type=Path, help="with --run: write an MP4 of the run here")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON on stdout")
    p.set_defaults(handler=_plan)
