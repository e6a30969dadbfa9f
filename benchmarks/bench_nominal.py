"""Feasibility of the nominal motions: every task pair x 20 seeded placements on ``dual_panda`` and
the two cross-embodiment pairs (bowl, inverted basket) on ``dual_xarm6``.

Run: ``.venv/bin/python benchmarks/bench_nominal.py [--trials N] [--seed K] [--out FILE] [--frames DIR]``.
Prints the feasibility table (markdown); ``--out`` writes every series (the ``binomap nominal``
result keys) as JSON; ``--frames`` re-runs the first successful trial of each pair with video and
saves four PNG frames of it as ``DIR/<pair>-<robot>-<k>.png``; ``--pairs`` restricts the run to
some pairs (on both robots where they apply) and ``--robots`` to some robots.

``--level category`` runs each pair's nominal motion, built for the exact size, on the trials of
``binomap bench --level category``'s trials instead (every instance but the base, ``--trials`` per instance,
the same seeds, sizes and placements as ``binomap bench --level category``): what a motion designed
for each size achieves, against which the learned and adapted primitive can be read trial by trial.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import binomap_core.sensing.bullet  # noqa: F401  (first: PyBullet imported without its banner)
from binomap_core import plugins
from binomap_core.io import write_json
from binomap_core.nominal import TrialPlacement, get_nominal_motion
from binomap_core.objects import get_category
from binomap_core.runtime.benchmark.plan import bench_sizes, plan_trials
from binomap_core.runtime.execution.runner import RolloutRunner, TrialSpec
from binomap_core.runtime.execution.trials import SeriesResult, run_series
from binomap_core.tasks.model import TaskPair

CROSS_EMBODIMENT = ("pivoting-bowl", "wrapping-basket")
ROBOTS = ("dual_panda", "dual_xarm6")


FRAME_AT = (0.45, 0.6, 0.75, 0.95)
"""Where in a successful trial's clip the saved PNG frames are, as fractions of its length (the
approach from home takes about the first half) [-]."""


def series(
    robot: str, pairs: list[str], trials: int, seed: int, frames: Path | None, level: str = "instance"
) -> list[SeriesResult]:
    runner = RolloutRunner(plugins.get("robot", robot))
    out = []
    try:
        for name in pairs:
            pair = plugins.get("task_pair", name)
            if level == "category":
                result = category_series(runner, pair, trials, seed)
            else:
                base = get_category(pair.category).resolve_size("base")
                result = run_series(runner, pair, get_nominal_motion(name), [base], seed, trials)
            print(row(result), flush=True)
            out.append(result)
            if frames is not None:
                save_frames(runner, result, frames)
    finally:
        runner.close()
    return out


def category_series(runner: RolloutRunner, pair: TaskPair, trials_per_size: int, seed: int) -> SeriesResult:
    """The nominal motion, built for each exact size, on the planned trials of the pair's category
    row (:func:`plan_trials`: ``trials_per_size`` per instance other than the base)."""
    motion = get_nominal_motion(pair.name)
    tic = time.perf_counter()
    results = []
    for trial in plan_trials(pair, bench_sizes(pair, "category"), trials_per_size, seed):
        size = trial.size.size
        primitive = motion.primitive(size, trial.placement, runner.adapter)
        results.append(runner.run(TrialSpec(pair, size, trial.placement, primitive, trial.seed)))
    return SeriesResult(pair, runner.adapter.name, "category", tuple(results), time.perf_counter() - tic)


def save_frames(runner: RolloutRunner, result: SeriesResult, directory: Path) -> None:
    """Re-run the first successful trial with video and keep the frames at :data:`FRAME_AT`."""
    import imageio.v3 as iio
    import numpy as np

    success = next((r for r in result.results if r.success), None)
    if success is None:
        return
    placement = TrialPlacement(success.placement["x"], success.placement["y"], success.placement["yaw"])
    motion = get_nominal_motion(result.pair.name).primitive(success.size, placement, runner.adapter)
    with tempfile.TemporaryDirectory() as tmp:
        video = Path(tmp) / "trial.mp4"
        runner.run(TrialSpec(result.pair, success.size, placement, motion, success.seed), video)
        clip = iio.imread(video)
    directory.mkdir(parents=True, exist_ok=True)
    for k, i in enumerate((np.array(FRAME_AT) * (len(clip) - 1)).astype(int)):
        iio.imwrite(directory / f"{result.pair.name}-{result.robot}-{k}.png", clip[i])


def row(s: SeriesResult) -> str:
    n = len(s.results)
    reasons = ", ".join(f"{outcome.label} ({count})" for outcome, count in s.failure_tally()[:3]) or "-"
    return (
        f"| {s.pair.name} | {s.robot} | {s.successes}/{n} | {100 * s.success_rate:.0f} % | "
        f"{s.wall_s / n:.2f} | {reasons} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20, help="trials per pair (category: per instance)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path)
    parser.add_argument("--frames", type=Path)
    parser.add_argument("--pairs", nargs="+", help="only these task pairs (default: all)")
    parser.add_argument(
        "--robots", nargs="+", choices=ROBOTS, default=list(ROBOTS), help="only these robots (default: both)"
    )
    parser.add_argument(
        "--level",
        choices=("instance", "category"),
        default="instance",
        help="category: the trials of `binomap bench --level category`, on dual_panda (default: instance)",
    )
    args = parser.parse_args()
    print("| pair | robot | successes | rate | wall s / trial | main failure reasons |")
    print("|---|---|---|---|---|---|", flush=True)
    chosen = args.pairs or plugins.registry("task_pair").names()
    results = []
    if "dual_panda" in args.robots:
        results += series("dual_panda", chosen, args.trials, args.seed, args.frames, args.level)
    if "dual_xarm6" in args.robots and args.level == "instance":
        cross = [name for name in CROSS_EMBODIMENT if name in chosen]
        results += series("dual_xarm6", cross, args.trials, args.seed, args.frames)
    if args.out is not None:
        write_json(args.out, {"series": [s.to_dict() for s in results]}, force=True)


if __name__ == "__main__":
    main()
