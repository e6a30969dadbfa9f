"""How ``binomap evaluate`` scales: trials per second with ``--workers 1`` and ``--workers 2`` on the
local process pool, and Ray's overhead per trial against the local pool at the same worker count.

The same trials (table-a's poking-cup row at instance level, ``--trials N``) run in a fresh run
directory per configuration, all from one primitive learned (and its workspace mapped) first, so that
only the executor differs; each configuration's trial records must be identical (checked). Each
configuration is one ``binomap evaluate`` command in a new process, timed from its start to its
exit as a user waits for it: the imports, spawning the workers (or starting Ray), every trial and
the tables.

Run: ``.venv/bin/python benchmarks/bench_evaluate.py [--trials 48] [--out benchmarks/results/evaluate/scaling.json]``
with nothing else on the machine (2 cores for the issue's targets: at least 1.7x with 2 workers,
Ray's overhead under 10 % of a trial).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import binomap_core.sensing.bullet  # noqa: F401  (first: PyBullet imported without its banner)
from binomap_core.io import write_json
from binomap_core.runtime.benchmark import environment
from binomap_core.runtime.evaluate.engine import EvalSettings, evaluate
from binomap_core.runtime.evaluate.store import TRIALS_FILE

CONFIGS = (("local", 1), ("local", 2), ("ray", 1), ("ray", 2))
DEFAULT_OUT = Path(__file__).resolve().parent / "results" / "evaluate" / "scaling.json"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=48)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="binomap-bench-evaluate-") as tmp:
        learned = Path(tmp) / "learn"
        evaluate(EvalSettings("table-a", trials=1, baselines=False, only=("poking-cup",)), learned)
        rows: dict[str, dict[str, float]] = {}
        records: dict[str, list[str]] = {}
        for executor, workers in CONFIGS:
            run = Path(tmp) / f"{executor}-{workers}"
            for cached in ("primitives", "workspaces"):  # learned and mapped once, outside the timing
                shutil.copytree(learned / cached, run / cached)
            argv = [sys.executable, "-m", "binomap_core.runtime.cli.main", "evaluate", "table-a",
                    "--only", "poking-cup", "--no-baselines", "--trials", str(args.trials),
                    "--executor", executor, "--workers", str(workers), "--out", str(run)]  # fmt: skip
            tic = time.perf_counter()
            subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
            wall = time.perf_counter() - tic
            name = f"{executor} x{workers}"
            records[name] = sorted((run / TRIALS_FILE).read_text().splitlines())
            ran = len(records[name])
            rows[name] = {"wall_s": wall, "trials": ran, "trials_per_s": ran / wall}
            print(f"{name}: {ran} trials in {wall:.1f} s ({ran / wall:.3f} trials/s)", file=sys.stderr)
    same = all(r == records["local x1"] for r in records.values())
    trial_s = rows["local x1"]["wall_s"] / args.trials
    result = {
        "trials": args.trials,
        "configs": rows,
        "speedup_local_2_vs_1": rows["local x2"]["trials_per_s"] / rows["local x1"]["trials_per_s"],
        "ray_overhead_per_trial_fraction": {
            f"x{w}": (rows[f"ray x{w}"]["wall_s"] - rows[f"local x{w}"]["wall_s"]) / args.trials / trial_s
            for w in (1, 2)
        },
        "identical_records": same,
        "environment": environment.describe(),
    }
    write_json(args.out, result, force=True)
    print(
        f"| workers 2 vs 1 (local) | {result['speedup_local_2_vs_1']:.2f}x |\n"
        f"| Ray overhead per trial, 1 / 2 workers | {100 * result['ray_overhead_per_trial_fraction']['x1']:.1f} % / "
        f"{100 * result['ray_overhead_per_trial_fraction']['x2']:.1f} % of a trial |\n"
        f"| records identical across executors | {same} |"
    )
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
