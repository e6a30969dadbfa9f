"""``binomap nominal``: run a task pair's nominal motion over seeded placements in PyBullet."""

from __future__ import annotations

import argparse
from collections.abc import Iterable
from pathlib import Path

from binomap_core import plugins
from binomap_core.objects import get_category
from binomap_core.runtime.cli.common import CommandResult, add_output_options, add_pair_options, progress
from binomap_core.runtime.cli.objects_cmd import parse_size


def _nominal(args: argparse.Namespace) -> CommandResult:
    from binomap_core.nominal.model import get_nominal_motion
    from binomap_core.runtime.execution.runner import RolloutRunner
    from binomap_core.runtime.execution.trials import run_series
    from binomap_core.tasks.model import find_task_pair

    pair = find_task_pair(args.skill, args.object)
    motion = get_nominal_motion(pair.name)
    category = get_category(pair.category)
    sizes = [category.resolve_size(parse_size(s)) for s in (args.size or ["base"])]
    runner = RolloutRunner(plugins.get("robot", args.robot))
    try:

        def bar(items: Iterable[int], total: int) -> Iterable[int]:
            return progress(items, total, desc=f"{pair.name} on {args.robot}")

        series = run_series(runner, pair, motion, sizes, args.seed, args.trials, args.video, bar)
    finally:
        runner.close()
    text = (
        f"{pair.name} on {args.robot}: {series.successes}/{len(series.results)} "
        f"({100 * series.success_rate:.0f} %), {series.wall_s / len(series.results):.2f} s per trial; "
        f"failures: {series.failure_text()}"
    )
    return CommandResult(series.to_dict(), text)


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``nominal``."""
    p = sub.add_parser(
        "nominal", help="run a task pair's nominal motion over seeded placements (feasibility)"
    )
    add_pair_options(p)
    p.add_argument("--trials", type=int, default=20, help="number of trials (default: 20)")
    p.add_argument("--seed", type=int, default=0, help="series seed; trial seeds derive from it (default: 0)")
    p.add_argument(
        "--size",
        action="append",
        help="instance name or k=v,... size parameters [m]; repeatable (default: base)",
    )
    p.add_argument("--video", type=Path, help="write one MP4 per trial into this directory")
    add_output_options(p)
    p.set_defaults(handler=_nominal)
