"""``binomap bench``: learn a primitive from a synthetic demonstration, then run seeded trials.

The result (``--json``, ``--out``) holds the series (``skill``, ``object``, ``robot``, ``level``,
``trials``, ``successes``, ``success_rate``, ``wall_s``, ``per_trial``) and:

- ``seed``, ``perception``, ``sizes`` (name -> parameters [m]), ``environment``;
- ``primitive``: the primitive the trials ran (:class:`~binomap_core.runtime.benchmark.record.PrimitiveRecord`):
  ``sha256`` of its content, ``path`` (the ``--primitive`` file, or the learned primitive written
  beside ``--out`` as ``<out>.primitive.json``; null when it was learned and no ``--out`` was
  given), ``learned``, and ``ablated``: the learning components that were off when it was learned,
  read from the primitive itself, so a row that runs a primitive learned with ``--ablate`` elsewhere
  records it too (``[]``: the full method; left out for a primitive that records no learning);
- ``learn_s`` when the run learned its primitive (synthesis, stages 1-2, Eq. 4), or ``load_s``
  when it read ``--primitive`` [s];
- ``learn_verified`` and ``contact_adjustment``: the primitive's Eq. 4 history;
- ``ran_unverified``: the primitive's contact adjustment ran and no iteration succeeded, and
  ``--allow-unverified`` ran it anyway (without that flag such a primitive is refused, exit 2).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from binomap_core.io import save_model, write_json
from binomap_core.runtime.cli.common import (
    CommandResult,
    add_output_options,
    add_pair_options,
    load_primitive,
    progress,
)

if TYPE_CHECKING:
    from binomap_core.runtime.execution.results import TrialResult


def _bench(args: argparse.Namespace) -> CommandResult:
    from binomap_core.errors import InputError, OutputExistsError
    from binomap_core.runtime.benchmark import environment
    from binomap_core.runtime.benchmark.learning import learn_for_bench
    from binomap_core.runtime.benchmark.plan import bench_sizes, plan_trials
    from binomap_core.runtime.benchmark.record import PrimitiveRecord, learned_primitive_path
    from binomap_core.runtime.benchmark.series import SeriesJob, run_bench
    from binomap_core.runtime.cli.objects_cmd import parse_size
    from binomap_core.tasks.model import find_task_pair

    if args.workers < 1:
        raise InputError("--workers must be at least 1", field="--workers")
    pair = find_task_pair(args.skill, args.object)
    sizes = bench_sizes(pair, args.level, [parse_size(s) for s in args.size or []])
    trials = plan_trials(pair, sizes, args.trials, args.seed)
    learned = args.primitive is None
    kept: Path | None = args.primitive
    if learned and args.out is not None:
        kept = learned_primitive_path(args.out)
        if kept.exists() and not args.force:
            raise OutputExistsError(kept)
    tic = time.perf_counter()
    if args.primitive is not None:
        if args.ablate is not None:
            raise InputError("--ablate acts on learning: it cannot be combined with --primitive")
        primitive, _ = load_primitive(args.primitive)
        if primitive.skill != pair.skill:
            raise InputError(
                f"the primitive is a '{primitive.skill}' primitive, not '{pair.skill}'", path=args.primitive
            )
    else:
        primitive = learn_for_bench(
            pair.skill, pair.category, args.robot, args.seed, args.ablate, args.workers
        )
    elapsed_s = time.perf_counter() - tic
    history = primitive.provenance.contact_adjustment
    unverified = bool(history) and not any(step.success for step in history)
    if unverified and not args.allow_unverified:
        if learned and kept is not None:
            save_model(primitive, kept, force=args.force)  # minutes of learning are not thrown away
        where = f" learned into {kept}" if learned and kept is not None else ""
        raise InputError(
            f"the primitive{where} is not verified: its contact adjustment did not succeed in "
            f"{len(history)} iteration(s) (last: {history[-1].reason or 'failed'}); its trials would "
            "measure an unverified motion. Give --allow-unverified to run it anyway",
            path=args.primitive,
            field="--allow-unverified",
        )
    timing = "learn_s" if learned else "load_s"
    record = PrimitiveRecord.of(primitive, kept, learned)
    job = SeriesJob(primitive, pair.name, args.robot, args.level, args.perception, args.video)

    def bar(items: Iterable[TrialResult], total: int) -> Iterable[TrialResult]:
        return progress(items, total, desc=f"{pair.name} {args.level} on {args.robot}")

    series = run_bench(job, trials, args.workers, bar)
    data = {
        **series.to_dict(),
        "seed": args.seed,
        "perception": args.perception,
        "sizes": {s.name: s.size for s in sizes},
        "primitive": record.to_dict(),
        timing: elapsed_s,
        "learn_verified": any(step.success for step in history),
        "contact_adjustment": [step.model_dump() for step in history],
        "ran_unverified": unverified,
        "environment": environment.describe(),
    }
    n = len(series.results)
    text = (
        f"{pair.name} ({args.level}) on {args.robot}: {series.successes}/{n} ({100 * series.success_rate:.1f} %), "
        f"{sum(r.wall_s for r in series.results) / n:.2f} s per trial, "
        f"{'learning' if learned else 'loading'} {elapsed_s:.1f} s; failures: {series.failure_text()}"
    )

    def write_out(out: Path, force: bool) -> None:
        """The learned primitive first, so that a result never names a primitive file not written."""
        if out.exists() and not force:
            raise OutputExistsError(out)
        if learned and kept is not None:
            save_model(primitive, kept, force=force)
        write_json(out, data, force=force)

    return CommandResult(data, text, write_out=write_out)


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``bench``."""
    from binomap_core.runtime.benchmark.learning import ABLATIONS
    from binomap_core.runtime.benchmark.levels import BENCH_LEVELS

    p = sub.add_parser("bench", help="learn a primitive from a synthetic demo and measure its success rate")
    add_pair_options(p)
    p.add_argument(
        "--level",
        choices=BENCH_LEVELS,
        default="instance",
        help="instance: seeded placements of the base instance; category: the other instances (default instance)",
    )
    p.add_argument("--trials", type=int, default=30, help="trials (per size at category level; default 30)")
    p.add_argument(
        "--seed", type=int, default=0, help="series seed; learning and trial seeds derive from it (default 0)"
    )
    p.add_argument(
        "--size",
        action="append",
        help="category level: an instance name or k=v,... size parameters [m]; repeatable (default: every non-base instance)",
    )
    p.add_argument("--ablate", choices=ABLATIONS, help="switch one learning component off")
    p.add_argument("--primitive", type=Path, help="use this learned primitive instead of learning one")
    p.add_argument(
        "--allow-unverified",
        action="store_true",
        help="run a primitive whose contact adjustment never succeeded (refused by default; the result says so)",
    )
    p.add_argument("--perception", default="sim", help="perception backend of stage 3 (default sim)")
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        help="worker processes, for learning's verification rollouts and for the trials (default 1)",
    )
    p.add_argument("--video", type=Path, help="write one MP4 per trial into this directory")
    add_output_options(
        p, out_help="write the result to this file (a primitive it learns beside it, as <out>.primitive.json)"
    )
    p.set_defaults(handler=_bench)
