"""``bench_stages.py --learn-seeds N``: every task pair learned from N demonstrator seeds.

Each job synthesises one pair's demonstration at one seed and runs the full ``learn`` on it (stage
1, stage 2, the contact adjustment with the sim verifier's rollouts in the job's own process, so a
job's wall time is a one-core figure). The record keeps whether a verified primitive came out, the
iterations, every candidate's distance and outcome, and stage 2's ground-truth accuracy; the wall
time goes to the run folder's ``timings.csv``. The run folder is a
:class:`~binomap_core.runtime.evaluate.store.RunStore`: a rerun with the same arguments resumes.
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from binomap_core.io import write_json, write_text
from binomap_core.models.primitive import HyperValue

TARGET_VERIFIED = 9
"""Of 10 seeds, at least this many give a verified primitive."""
TARGET_WALL_S = 60.0
"""Each learn, on one core [s]."""


@dataclass(frozen=True)
class LearnJob:
    """One pair learned from the demonstrator's seed ``seed`` with contact schedule ``schedule`` and
    the hyperparameter overrides ``hyper`` (over the skill's and the pair's)."""

    pair: str
    seed: int
    schedule: str
    hyper: tuple[tuple[str, HyperValue], ...] = ()

    @property
    def key(self) -> str:
        return f"{self.pair}/{self.seed}"


def learn_row(job: LearnJob) -> tuple[LearnJob, dict[str, Any], float]:
    """Synthesise and learn one job; the record and the learn's wall time [s] (synthesis excluded)."""
    from binomap_core.errors import BinomapError
    from binomap_core.models.outcome import Outcome
    from binomap_core.runtime.demo_synth import synthesize
    from binomap_core.runtime.learn import LearnSettings, learn
    from binomap_core.runtime.learn_truth import ground_truth_report
    from binomap_core.runtime.sim_verifier import SimVerifier

    with tempfile.TemporaryDirectory() as tmp:
        synth = synthesize(job.pair, Path(tmp) / "demo", seed=job.seed)
        verifier = SimVerifier(workers=1)
        t0 = time.perf_counter()
        try:
            result = learn(
                synth.folder,
                verifier,
                settings=LearnSettings(contact_schedule=job.schedule, hyperparameters=dict(job.hyper)),  # type: ignore[arg-type]
            )
        except BinomapError as error:
            wall = time.perf_counter() - t0
            record = {
                "key": job.key,
                "pair": job.pair,
                "seed": job.seed,
                "verified": False,
                "error": str(error),
            }
            return job, record, wall
        finally:
            verifier.close()
        wall = time.perf_counter() - t0
        truth = ground_truth_report(synth.folder, result)
    steps = result.adjustment.steps
    record = {
        "key": job.key,
        "pair": job.pair,
        "seed": job.seed,
        "verified": result.adjustment.success,
        "iterations": len(steps),
        "candidates": [
            {
                "distance_m": s.distance_m,
                "success": s.success,
                "outcome": Outcome.from_reason(s.success, s.reason).value,
                "reason": s.reason,
            }
            for s in steps
        ],
        "ground_truth": truth,
    }
    return job, record, wall


def _walls(folder: Path) -> dict[str, float]:
    path = folder / "timings.csv"
    if not path.is_file():
        return {}
    rows = [line.split(",") for line in path.read_text(encoding="utf-8").splitlines()[1:] if line]
    return {key: float(wall) for key, wall in rows}


def summarise(records: list[dict[str, Any]], walls: dict[str, float]) -> tuple[str, dict[str, Any]]:
    """Per pair: seeds verified, iterations (median, max), wall time (median, max) and the
    outcomes of the failed candidates; the Markdown table and the summary."""
    summary: dict[str, Any] = {}
    for pair in sorted({r["pair"] for r in records}):
        rows = sorted((r for r in records if r["pair"] == pair), key=lambda r: r["seed"])
        iterations = sorted(r.get("iterations", 0) for r in rows)
        times = sorted(walls.get(r["key"], float("nan")) for r in rows)
        outcomes = Counter(c["outcome"] for r in rows for c in r.get("candidates", []) if not c["success"])
        summary[pair] = {
            "seeds": len(rows),
            "verified": sum(r["verified"] for r in rows),
            "failed_seeds": [r["seed"] for r in rows if not r["verified"]],
            "iterations_median": iterations[len(iterations) // 2],
            "iterations_max": iterations[-1],
            "wall_s_median": times[len(times) // 2],
            "wall_s_max": times[-1],
            "failed_candidate_outcomes": dict(outcomes.most_common()),
            "errors": {r["seed"]: r["error"] for r in rows if "error" in r},
        }
    lines = [
        "| pair | verified | failed seeds | iterations median / max | learn wall median / max [s] "
        "| failed candidates' outcomes |",
        "|---|---|---|---|---|---|",
    ]
    for pair, s in summary.items():
        named = ", ".join(f"{k.replace('_', ' ')} x{v}" for k, v in s["failed_candidate_outcomes"].items())
        lines.append(
            f"| {pair} | {s['verified']}/{s['seeds']} | {', '.join(map(str, s['failed_seeds'])) or 'none'} "
            f"| {s['iterations_median']} / {s['iterations_max']} "
            f"| {s['wall_s_median']:.1f} / {s['wall_s_max']:.1f} | {named or 'none'} |"
        )
    return "\n".join(lines) + "\n", summary


def sweep(
    pairs: list[str] | None,
    seeds: range,
    schedule: str,
    workers: int,
    out: Path,
    force: bool,
    hyper: dict[str, HyperValue] | None = None,
) -> None:
    """Learn every pair of ``pairs`` (default: all with a nominal motion) at every seed with the
    hyperparameter overrides ``hyper``, ``workers`` learns at a time, into the run folder ``out``;
    writes ``table.md`` and ``summary.json`` there."""
    from binomap_core import plugins
    from binomap_core.errors import BinomapError
    from binomap_core.runtime.benchmark import environment
    from binomap_core.runtime.evaluate.executors import LocalExecutor
    from binomap_core.runtime.evaluate.store import RunStore

    names = pairs or list(plugins.registry("nominal_motion").names())
    for name in names:  # a bad pair or override stops the sweep before any learn, in one line
        try:
            pair = plugins.get("task_pair", name)
            plugins.get("skill", pair.skill).hyperparameter_values(
                {**pair.hyperparameter_overrides(), **(hyper or {})}
            )
        except BinomapError as error:
            print(f"learn sweep: {error}", file=sys.stderr)
            raise SystemExit(2) from None
    overrides = tuple(sorted((hyper or {}).items()))
    arguments: dict[str, Any] = {"seeds": [seeds.start, seeds.stop - 1], "schedule": schedule}
    if overrides:
        arguments["hyperparameters"] = dict(overrides)
    store = RunStore(out, arguments, environment.describe(), force=force)
    jobs = [LearnJob(p, s, schedule, overrides) for p in names for s in seeds]
    todo = [j for j in jobs if j.key not in store.records]
    print(f"learn sweep: {len(todo)} of {len(jobs)} learns to do", file=sys.stderr)
    with LocalExecutor(workers) as executor:
        bar = tqdm(executor.map_unordered(learn_row, todo), total=len(todo), desc="learn", unit="demo")
        for job, record, wall in bar:
            store.add(job.key, record, wall)
            bar.write(f"{job.key}: {'verified' if record['verified'] else 'NOT verified'} ({wall:.0f} s)")
    keys = {j.key for j in jobs}
    records = [r for k, r in store.records.items() if k in keys]
    text, summary = summarise(records, _walls(out))
    write_text(out / "table.md", text, force=True)
    write_json(
        out / "summary.json",
        {"targets": {"verified_of_10": TARGET_VERIFIED, "wall_s": TARGET_WALL_S}, "pairs": summary},
        force=True,
    )
    print(text)
