"""Trial time on one core: ``binomap evaluate table-d`` with one worker, then each row's mean and
maximum wall time per trial against the 5 s / 8 s target.

Run: ``.venv/bin/python benchmarks/bench_trial_time.py --out DIR [--trials N] [--seed K]
[--pairs PAIR ...]``.

A trial's wall time is ``binomap evaluate``'s (``DIR/timings.csv``): perception, stage 3's
adaptation, planning, the physics from the approach until the object has settled, and the judging;
learning and the workspace check are not in it. One worker runs the trials in the evaluating process
itself, so each trial has one core; run the benchmark alone on the machine, since another process on
the same core stretches the wall times (the success counts do not change). ``DIR`` is an evaluate run
directory: rerun to resume, or point it at a finished run to tabulate it again. Writes
``DIR/trial_time.json`` (every row's figures, the machine and package versions) and prints a
Markdown table.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np

from binomap_core.io import write_json
from binomap_core.runtime.benchmark import environment
from binomap_core.runtime.evaluate.store import TIMINGS_FILE, TRIALS_FILE

MEAN_TARGET_S = 5.0
"""Target mean wall time per trial of every row [s]."""
MAX_TARGET_S = 8.0
"""Target maximum wall time per trial of every row [s]."""


def run_evaluate(out: Path, trials: int, seed: int, pairs: list[str]) -> int:
    """``binomap evaluate table-d`` into ``out`` with one worker (resumes a run directory); its exit
    code (it reports its own errors)."""
    command = [
        sys.executable,
        "-m",
        "binomap_core.runtime.cli.main",
        "evaluate",
        "table-d",
        "--no-baselines",
        "--workers",
        "1",
        "--trials",
        str(trials),
        "--seed",
        str(seed),
        "--out",
        str(out),
    ]
    for pair in pairs:
        command += ["--only", pair]
    return subprocess.run(command, check=False).returncode


def row_figures(out: Path) -> list[dict[str, object]]:
    """Each row's trial count, mean and max wall time [s] and outcomes, from the run directory."""
    row_of: dict[str, str] = {}
    outcomes: dict[str, Counter[str]] = {}
    with (out / TRIALS_FILE).open() as f:
        for line in f:
            trial = json.loads(line)
            row_of[trial["key"]] = trial["row"]
            outcomes.setdefault(trial["row"], Counter())[trial["outcome"]] += 1
    walls: dict[str, list[float]] = {}
    with (out / TIMINGS_FILE).open() as f:
        for rec in csv.DictReader(f):
            walls.setdefault(row_of[rec["key"]], []).append(float(rec["wall_s"]))
    rows = []
    for key in sorted(walls):
        w = np.array(walls[key])
        mean, peak = round(float(w.mean()), 3), round(float(w.max()), 3)
        rows.append(
            {
                "row": key,
                "trials": len(w),
                "mean_s": mean,
                "max_s": peak,
                "meets_target": mean <= MEAN_TARGET_S and peak <= MAX_TARGET_S,
                "outcomes": dict(outcomes.get(key, Counter())),
            }
        )
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="evaluate run directory")
    parser.add_argument("--trials", type=int, default=5, help="trials per row (default 5)")
    parser.add_argument("--seed", type=int, default=0, help="evaluate's base seed (default 0)")
    parser.add_argument("--pairs", nargs="+", default=[], help="only these task pairs (default: all)")
    args = parser.parse_args()
    code = run_evaluate(args.out, args.trials, args.seed, args.pairs)
    if code != 0:
        return code
    rows = row_figures(args.out)
    print(f"| row | trials | mean [s] | max [s] | target ({MEAN_TARGET_S:g} / {MAX_TARGET_S:g} s) |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['row']} | {r['trials']} | {r['mean_s']:.2f} | {r['max_s']:.2f} | "
            f"{'met' if r['meets_target'] else 'missed'} |"
        )
    write_json(
        args.out / "trial_time.json",
        {"seed": args.seed, "rows": rows, "environment": environment.describe()},
        force=True,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
