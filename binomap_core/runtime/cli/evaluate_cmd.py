"""``binomap evaluate``: a suite in the layout of one of the paper's tables, resumable, on a process
pool or a Ray cluster."""

from __future__ import annotations

import argparse
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from binomap_core.runtime.cli.common import CommandResult, progress
from binomap_core.stages.contact import SCHEDULES

if TYPE_CHECKING:
    from binomap_core.runtime.evaluate.trial import TrialOutcome

SUITE_NAMES = ("table-a", "table-b", "table-c", "table-d", "cross-embodiment")
"""The suites (the same as :data:`binomap_core.runtime.evaluate.suites.SUITES`, importable without
the physics stack for the parser)."""


def _evaluate(args: argparse.Namespace) -> CommandResult:
    from binomap_core.errors import InputError
    from binomap_core.runtime.evaluate.engine import EvalSettings, ExecutionSettings, evaluate
    from binomap_core.runtime.evaluate.plan import Protocol

    if args.trials is not None and args.trials < 1:
        raise InputError("--trials must be at least 1", field="--trials")
    settings = EvalSettings(
        suite=args.suite,
        trials=args.trials,
        seed=args.seed,
        protocol=Protocol(args.protocol),
        baselines=not args.no_baselines,
        perception=args.perception,
        only=tuple(args.only or ()),
        schedule=args.contact_schedule,
    )
    execution = ExecutionSettings(args.executor, args.workers, args.address, args.force)
    done = [0, 0]

    def running(outcome: TrialOutcome) -> str:
        done[0] += 1
        done[1] += bool(outcome.record["success"])
        return f"success {100 * done[1] / done[0]:.0f} %"

    def bar(items: Iterable[TrialOutcome], total: int) -> Iterable[TrialOutcome]:
        return progress(items, total, desc=f"{args.suite} ({args.executor})", postfix=running)

    summary = evaluate(settings, args.run_dir, execution, bar)
    data = {
        "suite": summary.suite.name,
        "out": str(args.run_dir),
        "ran": summary.ran,
        "resumed": summary.resumed,
        "dropped_torn_line": summary.dropped_torn_line,
        "rows": [
            {"row": r.row.key, "trials": r.trials, "successes": r.successes, "failures": dict(r.failures)}
            for r in summary.results.values()
        ],
        "files": [str(p) for p in summary.files],
    }
    return CommandResult(data, summary.text())


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``evaluate``."""
    p = sub.add_parser(
        "evaluate",
        help="run an evaluation suite (the paper's tables) into a resumable run directory",
        description="Learn the primitives a suite needs, run its trials (resuming a run directory), "
        "and write Markdown and CSV tables, a JSONL record of every trial and a PNG chart.",
    )
    p.add_argument("suite", choices=SUITE_NAMES, help="the suite")
    p.add_argument("--out", dest="run_dir", type=Path, required=True, help="run directory (rerun to resume)")
    p.add_argument(
        "--only", action="append", metavar="PAIR", help="run only this task pair's rows (repeatable)"
    )
    p.add_argument(
        "--trials",
        type=int,
        help="trials per row (per held-out size at category level), overriding every row's count",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="base seed: the demonstration, sizes and placements derive from it (default 0)",
    )
    p.add_argument("--protocol", choices=("workspace", "legacy"), default="workspace",
                   help="workspace: placements over the reachable +-8 cm region, held-out sizes (default); "
                   "legacy: binomap bench's +-3 cm placements and named instances")  # fmt: skip
    p.add_argument("--no-baselines", action="store_true", help="skip the raw-replay and no-adaptation rows")
    p.add_argument(
        "--contact-schedule",
        choices=SCHEDULES,
        default="monotone",
        help="the contact adjustment's schedule in learning: monotone (Eq. 4, default) or bracket",
    )
    p.add_argument("--perception", default="sim", help="perception backend of stage 3 (default sim)")
    p.add_argument(
        "--executor", choices=("local", "ray"), default="local", help="where trials run (default local)"
    )
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        help="worker processes (local) or trials in flight (ray) (default 1)",
    )
    p.add_argument("--address", help="Ray cluster address (default: start a local Ray instance)")
    p.add_argument(
        "--force", action="store_true", help="start the run directory over if its arguments differ"
    )
    p.add_argument("--json", action="store_true", help="print machine-readable JSON on stdout")
    p.set_defaults(handler=_evaluate)
