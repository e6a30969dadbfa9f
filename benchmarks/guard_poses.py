"""Refactor guard: the first trials of every row of ``table-d`` and ``cross-embodiment`` and of every
designed motion, recorded so that a change which must keep results can be proven to keep them bit
for bit.

``record DIR`` runs ``binomap evaluate table-d --trials N --no-baselines`` into ``DIR``/table-d
(learning each pair's primitive afresh: stages 1-2 and the contact adjustment), then
``cross-embodiment --trials N`` into ``DIR``/cross-embodiment with the same primitives, and
``binomap nominal --trials N`` for every designed motion into ``DIR``/nominal. Each of these
resumes, so an interrupted record goes on where it stopped.

``compare BEFORE AFTER`` compares two such folders: every learned primitive's content (its
provenance, which holds wall times, left out), and every trial's outcome and final object pose,
must be bit-identical (``--atol`` allows a tolerance instead, for runs on different machines). It
prints one line per row and exits 1 on any difference.

Run: ``.venv/bin/python benchmarks/guard_poses.py record out/guard-before`` before a refactor,
``... record out/guard-after`` after it, then ``... compare out/guard-before out/guard-after``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

from binomap_core.errors import BinomapError
from binomap_core.runtime.cli.main import main as binomap
from binomap_core.runtime.evaluate.engine import EvalSettings, ExecutionSettings, evaluate
from binomap_core.runtime.evaluate.store import TRIALS_FILE
from binomap_core.runtime.evaluate.suites import ALL_PAIRS, SECOND_ROBOT, TRANSFERRED

SUITES = ("table-d", "cross-embodiment")
"""The suites recorded, in order: the second reuses the first's primitives."""
COMPARED = ("seed", "outcome", "final_object_pose")
"""What must match trial by trial (the failure reason's wording is free to change)."""


def digest(path: Path) -> str:
    """SHA-256 of a primitive file's arrays and hyperparameters (its provenance holds wall times)."""
    data = json.loads(path.read_text())
    data.pop("provenance", None)
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def record(folder: Path, trials: int, seed: int, workers: int) -> int:
    """Record the guard trials into ``folder`` (resuming what is there)."""
    execution = ExecutionSettings("local", workers)
    for suite in SUITES:
        run = folder / suite
        if suite != SUITES[0] and not (run / "primitives").is_dir():
            shutil.copytree(folder / SUITES[0] / "primitives", run / "primitives")
        sys.stderr.write(f"== guard: {suite}\n")
        evaluate(EvalSettings(suite, trials=trials, seed=seed, baselines=False), run, execution)
    nominal = folder / "nominal"
    nominal.mkdir(parents=True, exist_ok=True)
    motions = [(p, "dual_panda") for p in ALL_PAIRS] + [(p, SECOND_ROBOT) for p in TRANSFERRED]
    for pair, robot in motions:
        out = nominal / f"{pair}@{robot}.json"
        if out.is_file():
            continue
        sys.stderr.write(f"== guard: nominal {pair} on {robot}\n")
        skill, category = pair.split("-", 1)
        argv = ["nominal", "--skill", skill, "--object", category, "--robot", robot,
                "--trials", str(trials), "--seed", str(seed), "--out", str(out)]  # fmt: skip
        if binomap(argv) != 0:
            raise SystemExit(f"nominal {pair} on {robot} did not run")
    return 0


def rows_of(folder: Path) -> dict[str, dict[str, Any]]:
    """Every recorded row of ``folder``: its trials (the compared fields, in index order) and the
    digests of the primitives its suite learned."""
    rows: dict[str, dict[str, Any]] = {}
    for suite in SUITES:
        run = folder / suite
        if not (run / TRIALS_FILE).is_file():
            continue
        primitives = {
            p.relative_to(run).as_posix(): digest(p) for p in sorted(run.glob("primitives/*/*.json"))
        }
        by_row: dict[str, list[dict[str, Any]]] = defaultdict(list)
        for line in (run / TRIALS_FILE).read_text().splitlines():
            trial = json.loads(line)
            by_row[trial["row"]].append(trial)
        for name, trials in by_row.items():
            trials.sort(key=lambda t: t["index"])
            rows[f"{suite}:{name}"] = {
                "trials": [{k: t[k] for k in COMPARED} for t in trials],
                "primitives": primitives,
            }
    for path in sorted((folder / "nominal").glob("*.json")):
        result = json.loads(path.read_text())
        trials = [{k: t[k] for k in COMPARED} for t in result["per_trial"]]
        rows[f"nominal:{path.stem}"] = {"trials": trials, "primitives": {}}
    return rows


def _close(a: Any, b: Any, atol: float) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k], atol) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y, atol) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float):
        return a == b if atol == 0 else abs(a - b) <= atol
    return bool(a == b)


def compare(before: Path, after: Path, atol: float, only: list[str]) -> int:
    """Print one line per row of ``before`` (or those whose name contains one of ``only``) and
    return 1 if any row differs or is missing."""
    a_rows, b_rows = rows_of(before), rows_of(after)
    if not a_rows:
        print(f"no recorded rows in {before}")
        return 1
    bad = 0
    for name, a in a_rows.items():
        if only and not any(o in name for o in only):
            continue
        b = b_rows.get(name)
        if b is None:
            print(f"MISSING  {name}")
            bad += 1
            continue
        same_primitive = a["primitives"] == b["primitives"]
        diffs = [
            i
            for i, (x, y) in enumerate(zip(a["trials"], b["trials"], strict=False))
            if not _close(x, y, atol)
        ]
        ok = same_primitive and not diffs and len(a["trials"]) == len(b["trials"])
        bad += not ok
        note = "" if same_primitive else " primitives differ;"
        note += f" trials differ: {diffs}" if diffs else ""
        print(f"{'SAME' if ok else 'DIFFERS':8s} {name} ({len(a['trials'])} trials){note}")
    print("all rows identical" if not bad else f"{bad} rows differ")
    return 1 if bad else 0


def run() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="record the guard trials into a folder")
    rec.add_argument("dir", type=Path)
    rec.add_argument("--trials", type=int, default=3, help="trials per row and held-out size (default: 3)")
    rec.add_argument("--seed", type=int, default=0)
    rec.add_argument("--workers", type=int, default=2)
    cmp_ = sub.add_parser("compare", help="compare two recorded folders")
    cmp_.add_argument("before", type=Path)
    cmp_.add_argument("after", type=Path)
    cmp_.add_argument("--atol", type=float, default=0.0, help="tolerance on floats (default: bit-identical)")
    cmp_.add_argument("--only", action="append", default=[], help="rows whose name contains this")
    args = parser.parse_args()
    if args.command == "compare":
        return compare(args.before, args.after, args.atol, args.only)
    try:
        return record(args.dir, args.trials, args.seed, args.workers)
    except BinomapError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(run())
