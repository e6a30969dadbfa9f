"""The bowl flip alone, at placements along the table's length: where the learned pivoting primitive
still stands a bowl upright.

The rearrangement's scene (``examples/tasks/rearrangement_scene.yaml``) flips its small bowl first,
at the near end of its row; its regions are kept where this benchmark finds the flip holding. This
runs the same primitive on a scene holding one bowl alone, on the default table, at each task-frame x
offset given, ``--trials`` times each at a seeded y within +-4 cm (stage 3 at category level, as a
task's skill step adapts; judged by the pair's predicate, as every trial is).

Run: ``.venv/bin/python benchmarks/bench_flip_reach.py [--size small] [--xs -0.23,-0.17,0]
[--trials 4] [--seed 0]`` with the primitive in ``out/primitives/dual_panda/pivoting-bowl.json``
(``make demo`` or ``binomap learn`` writes it); writes ``benchmarks/results/flip-reach/results.json``
and ``table.md``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

import binomap_core.sensing.bullet  # noqa: F401  (first: PyBullet imported without its banner)
from binomap_core.io import load_model, write_json, write_text
from binomap_core.models import BimanualPrimitive
from binomap_core.nominal.model import TrialPlacement
from binomap_core.objects import get_category
from binomap_core.runtime.benchmark import environment
from binomap_core.runtime.benchmark.episode import run_episode, trial_scene
from binomap_core.runtime.benchmark.record import primitive_sha256
from binomap_core.runtime.benchmark.series import runner_for
from binomap_core.tasks.model import get_task_pair

ROOT = Path(__file__).resolve().parents[1]
PAIR = "pivoting-bowl"
Y_RANGE_M = 0.04
"""Half range of the seeded lateral offset of each trial [m]."""


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def main(argv: list[str] | None = None) -> int:
    """Run the flips and write the record; exit 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="small", help="bowl instance name or k=v,... [m]")
    parser.add_argument(
        "--xs", type=_floats, default=[-0.23, -0.19, -0.17, -0.15, 0.0], help="task-frame x offsets [m]"
    )
    parser.add_argument("--trials", type=int, default=4, help="trials per x offset")
    parser.add_argument("--seed", type=int, default=0, help="seed of the y offsets and the trials")
    parser.add_argument(
        "--primitive", type=Path, default=ROOT / "out/primitives/dual_panda/pivoting-bowl.json"
    )
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/flip-reach")
    args = parser.parse_args(argv)
    primitive = load_model(BimanualPrimitive, args.primitive)
    pair = get_task_pair(PAIR)
    size = get_category(pair.category).resolve_size(args.size)
    runner = runner_for("dual_panda")
    rng = np.random.default_rng(args.seed)
    rows: list[dict[str, Any]] = []
    for x in args.xs:
        trials = []
        for k in range(args.trials):
            y = float(rng.uniform(-Y_RANGE_M, Y_RANGE_M))
            scene = trial_scene(pair, size, TrialPlacement(x, y, 0.0), "dual_panda")
            result = run_episode(runner, primitive, scene, None, "sim", args.seed * 1000 + k, "both").result
            end = [float(v) for v in result.final_object_pose.position]
            trials.append({"y_m": y, "outcome": result.verdict.outcome.value, "end_position_m": end})
            print(f"x {x:+.2f} m, y {y:+.3f} m: {result.verdict.outcome.value}", file=sys.stderr, flush=True)
        rows.append({"x_m": x, "successes": sum(t["outcome"] == "success" for t in trials), "trials": trials})
    record = {
        "pair": PAIR,
        "size": dict(size.size),
        "size_name": size.name,
        "seed": args.seed,
        "primitive_sha256": primitive_sha256(primitive),
        "rows": rows,
        "environment": environment.describe(),
    }
    lines = ["| task-frame x [m] | upright | other outcomes |", "|---|---|---|"]
    for row in rows:
        others = sorted({t["outcome"] for t in row["trials"] if t["outcome"] != "success"})
        lines.append(
            f"| {row['x_m']:+.2f} | {row['successes']}/{len(row['trials'])} | {', '.join(others) or '-'} |"
        )
    args.out.mkdir(parents=True, exist_ok=True)
    write_json(args.out / "results.json", record, force=True)
    write_text(args.out / "table.md", "\n".join(lines) + "\n", force=True)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
