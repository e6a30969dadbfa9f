"""Benchmarks of stages 1-2.

- load + extract + refine (no verification) on a 200-frame synthetic demo; target < 1 s;
- with ``--accuracy``: raw (stage 1) and refined (stage 2 smoothing) RMSE against the ground truth
  of the synthetic demonstrator, per registered task pair with a nominal motion, over seeds;
- with ``--learn PAIR``: one full ``binomap learn`` with simulated verification; target < 60 s
  (``--workers N``: the verifier's rollouts in N processes).

Run: ``.venv/bin/python benchmarks/bench_stages.py [--width 640 --height 480] [--accuracy] [--learn wrapping-ball]``.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import binomap_core.sensing.bullet  # noqa: F401  (first: PyBullet imported without its banner)
from binomap_core.demo.loader import load_demo
from binomap_core.runtime.demo_builder import build_demo
from binomap_core.runtime.learn import skill_settings
from binomap_core.stages.extract import extract
from binomap_core.stages.refine import refine


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--accuracy", action="store_true", help="raw vs refined RMSE per task pair")
    parser.add_argument("--seeds", type=int, default=3, help="seeds per pair for --accuracy")
    parser.add_argument("--learn", metavar="PAIR", help="time one full learn with the sim verifier")
    parser.add_argument("--workers", type=int, default=1, help="verifier processes for --learn")
    args = parser.parse_args()
    if args.accuracy:
        accuracy(args.seeds)
    if args.learn:
        time_learn(args.learn, args.workers)
    with tempfile.TemporaryDirectory() as tmp:
        demo = build_demo(Path(tmp) / "demo", n_frames=args.frames, width=args.width, height=args.height)
        best: dict[str, float] = {}
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            loaded = load_demo(demo.folder)
            t1 = time.perf_counter()
            coarse = extract(loaded)
            t2 = time.perf_counter()
            refine(coarse)
            t3 = time.perf_counter()
            for key, value in {
                "load": t1 - t0,
                "extract": t2 - t1,
                "refine": t3 - t2,
                "total": t3 - t0,
            }.items():
                best[key] = min(best.get(key, float("inf")), value)
    print(
        json.dumps(
            {
                "frames": args.frames,
                "size": [args.width, args.height],
                "best_of": args.repeats,
                "seconds": {k: round(v, 4) for k, v in best.items()},
                "target_total_s": 1.0,
            }
        )
    )


def accuracy(seeds: int) -> None:
    """Print raw and refined RMSE against the synthetic ground truth per pair and seed (stage 2 with
    the demonstrated skill's and task pair's smoothing settings, as ``learn`` runs it)."""
    from binomap_core import plugins
    from binomap_core.demo.ground_truth import trajectory_errors
    from binomap_core.runtime.demo_synth import synthesize

    with tempfile.TemporaryDirectory() as tmp:
        for pair in plugins.registry("nominal_motion").names():
            for seed in range(seeds):
                t0 = time.perf_counter()
                synth = synthesize(pair, Path(tmp) / f"{pair}-{seed}", seed=seed)
                t1 = time.perf_counter()
                coarse = extract(load_demo(synth.folder))
                task = plugins.get("task_pair", pair)
                settings = skill_settings(task.skill, task.category)  # as learn refines it
                refined = refine(coarse, settings).refined
                arms = ("left", "right")
                raw = trajectory_errors(synth.truth, {a: coarse.arm(a) for a in arms})
                ref = trajectory_errors(synth.truth, {a: refined.arm(a) for a in arms})
                print(
                    json.dumps(
                        {
                            "pair": pair,
                            "seed": seed,
                            "frames": len(coarse.frame_times),
                            "n_anchors": settings.n_anchors,
                            "synth_s": round(t1 - t0, 2),
                            "raw": {k: round(v, 4) for k, v in raw.as_dict().items()},
                            "refined": {k: round(v, 4) for k, v in ref.as_dict().items()},
                        }
                    )
                )


def time_learn(pair: str, workers: int = 1) -> None:
    """Print the wall time of one synth + learn with the sim verifier (k_max of the skill), its
    rollouts in ``workers`` processes."""
    from binomap_core.runtime.demo_synth import synthesize
    from binomap_core.runtime.learn import learn
    from binomap_core.runtime.learn_truth import ground_truth_report
    from binomap_core.runtime.sim_verifier import SimVerifier

    with tempfile.TemporaryDirectory() as tmp:
        synth = synthesize(pair, Path(tmp) / pair, seed=0)
        verifier = SimVerifier(workers=workers)
        t0 = time.perf_counter()
        result = learn(synth.folder, verifier)
        wall = time.perf_counter() - t0
        verifier.close()
        truth = ground_truth_report(synth.folder, result)
    steps = result.adjustment.steps
    print(
        json.dumps(
            {
                "learn": pair,
                "wall_s": round(wall, 2),
                "target_s": 60.0,
                "workers": workers,
                "iterations": len(steps),
                "success": result.adjustment.success,
                "reasons": [s.reason for s in steps],
                "timings_s": {k: round(v, 3) for k, v in result.report["timings_s"].items()},
                "ground_truth": truth,
            }
        )
    )


if __name__ == "__main__":
    main()
