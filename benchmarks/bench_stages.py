"""Benchmarks of stages 1-2.

- load + extract + refine (no verification) on a 200-frame synthetic demo; target < 1 s;
- with ``--accuracy``: raw (stage 1) and refined (stage 2 smoothing) RMSE against the ground truth
  of the synthetic demonstrator, per registered task pair with a nominal motion, over ``--seeds``
  demonstrator seeds from ``--seed-base`` (20 from 1000 by default: seeds stage 2 was never tuned
  on; its settings were chosen on seeds 0-2). Per pair: the median and the worst seed, raw and
  refined, the seeds meeting the targets (position <= 3 mm, orientation <= 5 deg) and every seed
  where refining made either error worse. "Refined" is stage 2's smoothing; a pair with a grip
  rule (the bowl's ``level_grip``) also gets the errors with the rule applied, which moves the hands
  off the demonstrated path on purpose. ``--pairs`` reruns some pairs and keeps the others' rows.
  The demonstrator's noise model is the default
  :class:`~binomap_core.runtime.demo_synth.TrackerNoise`, recorded with the results
  (``--out``, default ``benchmarks/results/stages/accuracy.json``);
- with ``--learn PAIR``: one full ``binomap learn`` with simulated verification; target < 60 s
  (``--workers N``: the verifier's rollouts in N processes);
- with ``--learn-seeds N``: every pair (or ``--pairs``) learned from N demonstrator seeds from
  ``--seed-base``, each learn in one process (``--workers`` learns at a time): how many verify, the
  iterations each used, every failed candidate's outcome and the wall time; target: at least 9 of
  10 per pair verify, each in under 60 s. Resumable: the run folder (``--out``, default
  ``benchmarks/results/stages/learn-seeds-<seed-base>``) keeps each finished learn.

Run: ``.venv/bin/python benchmarks/bench_stages.py [--width 640 --height 480] [--accuracy [--seeds 20]
[--workers 2]] [--learn wrapping-ball] [--learn-seeds 10 --seed-base 5000 --workers 2]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import binomap_core.sensing.bullet  # noqa: F401  (first: PyBullet imported without its banner)
from binomap_core.demo.loader import load_demo
from binomap_core.models import ARMS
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
    parser.add_argument("--seeds", type=int, default=20, help="seeds per pair for --accuracy")
    parser.add_argument("--seed-base", type=int, default=1000, help="first seed for --accuracy")
    parser.add_argument(
        "--out", type=Path, help="the --accuracy results file, or the --learn-seeds run folder"
    )
    parser.add_argument("--learn", metavar="PAIR", help="time one full learn with the sim verifier")
    parser.add_argument(
        "--learn-seeds", type=int, metavar="N", help="learn every pair from N demonstrator seeds"
    )
    parser.add_argument(
        "--pairs", help="comma-separated task pairs for --accuracy and --learn-seeds (default: all)"
    )
    parser.add_argument(
        "--schedule",
        default="bracket",
        choices=("bracket", "monotone"),
        help="the contact schedule of --learn-seeds (default bracket)",
    )
    parser.add_argument(
        "--hyper",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="--learn-seeds: a hyperparameter override, VALUE in JSON (face_grip=true); repeatable",
    )
    parser.add_argument("--force", action="store_true", help="--learn-seeds: start over")
    parser.add_argument(
        "--workers",
        type=int,
        default=1,
        help="processes for --accuracy and --learn-seeds, verifier ones for --learn",
    )
    args = parser.parse_args()
    if args.accuracy:
        pairs = [p for p in (args.pairs or "").split(",") if p] or None
        accuracy(
            range(args.seed_base, args.seed_base + args.seeds), args.workers, args.out or ACCURACY_OUT, pairs
        )
    if args.learn_seeds:
        from learn_sweep import sweep

        out = args.out or RESULTS / f"learn-seeds-{args.seed_base}"
        pairs = [p for p in (args.pairs or "").split(",") if p] or None
        seeds = range(args.seed_base, args.seed_base + args.learn_seeds)
        from binomap_core.runtime.cli.common import hyper_values

        sweep(pairs, seeds, args.schedule, args.workers, out, args.force, hyper_values(args.hyper))
        return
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


POSITION_TARGET_M = 0.003
ORIENTATION_TARGET_DEG = 5.0
RESULTS = Path(__file__).resolve().parent / "results" / "stages"
ACCURACY_OUT = RESULTS / "accuracy.json"


def accuracy_row(job: tuple[str, int]) -> dict[str, Any]:
    """Raw and refined RMSE of one pair's demonstration at one seed against the demonstrator's
    ground truth (stage 2 with the skill's and task pair's settings, as ``learn`` refines it)."""
    from binomap_core import plugins
    from binomap_core.demo.ground_truth import trajectory_errors
    from binomap_core.runtime.demo_synth import synthesize

    pair, seed = job
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        synth = synthesize(pair, Path(tmp) / f"{pair}-{seed}", seed=seed)
        t1 = time.perf_counter()
        coarse = extract(load_demo(synth.folder))
        task = plugins.get("task_pair", pair)
        settings = skill_settings(task.skill, task.category)
        result = refine(coarse, settings)
        raw = trajectory_errors(synth.truth, {a: coarse.arm(a) for a in ARMS})
        ref = trajectory_errors(synth.truth, {a: result.smoothed.arm(a) for a in ARMS})
        grip = None
        if result.refined is not result.smoothed:
            grip = trajectory_errors(synth.truth, {a: result.refined.arm(a) for a in ARMS}).as_dict()
    return {
        "pair": pair,
        "seed": seed,
        "frames": len(coarse.frame_times),
        "synth_s": round(t1 - t0, 2),
        "raw": raw.as_dict(),
        "refined": ref.as_dict(),
        **({} if grip is None else {"grip": grip}),
    }


def _summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """One pair's seeds: median and worst, raw and refined; targets met; seeds made worse."""
    out: dict[str, Any] = {"seeds": len(rows)}
    for stage in ("raw", "refined"):
        for key in ("position_rmse_m", "orientation_rmse_deg"):
            values = [r[stage][key] for r in rows]
            out[f"{stage}_{key}"] = {"median": statistics.median(values), "worst": max(values)}
    out["refined_meets_targets"] = sum(
        r["refined"]["position_rmse_m"] <= POSITION_TARGET_M
        and r["refined"]["orientation_rmse_deg"] <= ORIENTATION_TARGET_DEG
        for r in rows
    )
    grips = [r["grip"] for r in rows if "grip" in r]
    if grips:
        for key in ("position_rmse_m", "orientation_rmse_deg"):
            values = [g[key] for g in grips]
            out[f"grip_{key}"] = {"median": statistics.median(values), "worst": max(values)}
    out["worse_than_raw"] = [
        {"seed": r["seed"], "errors": [k for k in r["raw"] if r["refined"][k] > r["raw"][k]]}
        for r in rows
        if any(r["refined"][k] > r["raw"][k] for k in r["raw"])
    ]
    return out


def accuracy_table(summary: dict[str, dict[str, Any]]) -> str:
    """The per-pair Markdown table of :func:`accuracy`'s summary."""
    lines = [
        "| pair | raw position median / worst [mm] | refined position median / worst [mm] "
        "| raw orientation median / worst [deg] | refined orientation median / worst [deg] "
        "| refined within 3 mm and 5 deg | seeds refined worse than raw |",
        "|---|---|---|---|---|---|---|",
    ]
    for pair, s in summary.items():
        mm = {k: s[k] for k in s if k.endswith("position_rmse_m")}
        worse = ", ".join(
            f"{w['seed']} ({' and '.join(e.split('_')[0] for e in w['errors'])})" for w in s["worse_than_raw"]
        )
        lines.append(
            f"| {pair} | {mm['raw_position_rmse_m']['median'] * 1000:.2f} / {mm['raw_position_rmse_m']['worst'] * 1000:.2f} "
            f"| {mm['refined_position_rmse_m']['median'] * 1000:.2f} / {mm['refined_position_rmse_m']['worst'] * 1000:.2f} "
            f"| {s['raw_orientation_rmse_deg']['median']:.2f} / {s['raw_orientation_rmse_deg']['worst']:.2f} "
            f"| {s['refined_orientation_rmse_deg']['median']:.2f} / {s['refined_orientation_rmse_deg']['worst']:.2f} "
            f"| {s['refined_meets_targets']}/{s['seeds']} | {worse or 'none'} |"
        )
    grips = {pair: s for pair, s in summary.items() if "grip_position_rmse_m" in s}
    if grips:
        lines += [
            "",
            "| pair with a grip rule | refined + grip rule, position median / worst [mm] "
            "| refined + grip rule, orientation median / worst [deg] |",
            "|---|---|---|",
        ]
        for pair, s in grips.items():
            pos, ang = s["grip_position_rmse_m"], s["grip_orientation_rmse_deg"]
            lines.append(
                f"| {pair} | {pos['median'] * 1000:.2f} / {pos['worst'] * 1000:.2f} "
                f"| {ang['median']:.2f} / {ang['worst']:.2f} |"
            )
    return "\n".join(lines) + "\n"


def accuracy(seeds: range, workers: int, out: Path, pairs: list[str] | None = None) -> None:
    """Every pair with a nominal motion (or those of ``pairs``) at every seed
    (:func:`accuracy_row`, ``workers`` processes); writes ``out`` (rows, per-pair summary, the
    noise model, the machine) and prints the table. With ``pairs``, the other pairs' rows of an
    existing ``out`` over the same seeds are kept."""
    from binomap_core import plugins
    from binomap_core.io import write_json, write_text
    from binomap_core.runtime.benchmark import environment
    from binomap_core.runtime.demo_synth import TrackerNoise
    from binomap_core.runtime.evaluate.executors import LocalExecutor

    names = list(plugins.registry("nominal_motion").names())
    jobs = [(pair, seed) for pair in pairs or names for seed in seeds]
    kept: list[dict[str, Any]] = []
    if pairs and out.is_file():
        before = json.loads(out.read_text(encoding="utf-8"))
        if before.get("seeds") == [seeds.start, seeds.stop - 1]:
            kept = [r for r in before["rows"] if r["pair"] not in pairs]
    with LocalExecutor(workers) as executor:
        rows = sorted(
            [*kept, *executor.map_unordered(accuracy_row, jobs)], key=lambda r: (r["pair"], r["seed"])
        )
    summary = {pair: _summary(group) for pair in names if (group := [r for r in rows if r["pair"] == pair])}
    noise = TrackerNoise()
    write_json(
        out,
        {
            "seeds": [seeds.start, seeds.stop - 1],
            "targets": {"position_rmse_m": POSITION_TARGET_M, "orientation_rmse_deg": ORIENTATION_TARGET_DEG},
            "noise": json.loads(json.dumps(asdict(noise), default=lambda o: o.model_dump(mode="json"))),
            "environment": environment.describe(),
            "summary": summary,
            "rows": rows,
        },
        force=True,
    )
    table = accuracy_table(summary)
    write_text(out.with_suffix(".md"), table, force=True)
    print(table)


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
