"""Refactor guard: the first trials of every skills-table row and of every designed motion, recorded
so that a change which must keep results can be proven to keep them bit for bit.

``record DIR`` learns each pair's primitive afresh (stages 1-2 and the contact adjustment, as
``bench_skills.py`` does), runs the first trials of every row of the skills table (5 at instance
level, one per unseen instance at category level) and 5 trials of every designed (nominal) motion,
and writes one JSON per row into ``DIR``: the learned primitive's digest, each trial's outcome and
its final object pose. A row already in ``DIR`` is skipped, so an interrupted run resumes.

``compare BEFORE AFTER`` compares two such folders: every trial's outcome and final pose must be
bit-identical (``--atol`` allows a tolerance instead, for runs on different machines). It prints
one line per row and exits 1 on any difference.

Run: ``.venv/bin/python benchmarks/guard_poses.py record out/guard-before`` before a refactor,
``... record out/guard-after`` after it, then ``... compare out/guard-before out/guard-after``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_skills import TRANSFERRED, Row, learned, rows

from binomap_core.io import write_json
from binomap_core.runtime.cli.main import main as binomap

INSTANCE_TRIALS = 5
"""Trials of an instance-level row and of a designed motion."""
CATEGORY_TRIALS = 1
"""Trials per unseen instance of a category-level row."""
COMPARED = ("seed", "success", "final_object_pose")
"""What must match trial by trial (the failure reason's wording is free to change)."""


def digest(path: Path) -> str:
    """SHA-256 of a primitive file's arrays and hyperparameters (its provenance holds wall times)."""
    data = json.loads(path.read_text())
    data.pop("provenance", None)
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def trials_of(result: dict[str, Any]) -> list[dict[str, Any]]:
    """Each trial's seed, success, failure reason and final object pose from a bench/nominal JSON."""
    keep = ("seed", "success", "failure_reason", "final_object_pose")
    return [{k: t.get(k) for k in keep} for t in result["per_trial"]]


def record_row(row: Row, folder: Path, seed: int, workers: int) -> dict[str, Any]:
    """Learn the row's primitive into ``folder``/primitives (once per pair) and run its first trials."""
    primitive = learned(row, folder, seed, workers=workers)
    trials = CATEGORY_TRIALS if row.level == "category" else INSTANCE_TRIALS
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "row.json"
        if binomap(row.argv(trials, seed, workers, primitive, out)) != 0:
            raise SystemExit(f"row {row.name} did not run")
        result = json.loads(out.read_text())
    return {"row": row.name, "primitive_sha256": digest(primitive), "trials": trials_of(result)}


def record_nominal(pair: str, robot: str, seed: int) -> dict[str, Any]:
    """The first trials of a pair's designed motion on ``robot``."""
    skill, category = pair.split("-", 1)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "nominal.json"
        argv = ["nominal", "--skill", skill, "--object", category, "--robot", robot,
                "--trials", str(INSTANCE_TRIALS), "--seed", str(seed), "--out", str(out), "--force"]  # fmt: skip
        if binomap(argv) != 0:
            raise SystemExit(f"nominal {pair} on {robot} did not run")
        result = json.loads(out.read_text())
    return {"row": f"nominal:{pair}@{robot}", "trials": trials_of(result)}


def record(folder: Path, seed: int, workers: int, only: list[str]) -> int:
    """Record every row (or those whose name contains one of ``only``) into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    jobs: list[tuple[str, Any]] = [(r.name, r) for r in rows()]
    pairs = list(dict.fromkeys(r.pair for r in rows()))
    jobs += [(f"nominal:{p}@dual_panda", (p, "dual_panda")) for p in pairs]
    jobs += [(f"nominal:{p}@dual_xarm6", (p, "dual_xarm6")) for p in TRANSFERRED]
    for name, job in jobs:
        if only and not any(o in name for o in only):
            continue
        path = folder / f"{name.replace(':', '_')}.json"
        if path.is_file():
            continue
        sys.stderr.write(f"== guard: {name}\n")
        entry = record_row(job, folder, seed, workers) if isinstance(job, Row) else record_nominal(*job, seed)
        write_json(path, entry, force=True)
    return 0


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
    bad = 0
    for path in sorted(before.glob("*.json")):
        a = json.loads(path.read_text())
        if only and not any(o in a["row"] for o in only):
            continue
        other = after / path.name
        if not other.is_file():
            print(f"MISSING  {path.stem}")
            bad += 1
            continue
        b = json.loads(other.read_text())
        same_primitive = a.get("primitive_sha256") == b.get("primitive_sha256")
        diffs = [
            i
            for i, (x, y) in enumerate(zip(a["trials"], b["trials"], strict=False))
            if not _close({k: x[k] for k in COMPARED}, {k: y[k] for k in COMPARED}, atol)
        ]
        ok = same_primitive and not diffs and len(a["trials"]) == len(b["trials"])
        bad += not ok
        note = "" if same_primitive else " primitive differs;"
        note += f" trials differ: {diffs}" if diffs else ""
        print(f"{'SAME' if ok else 'DIFFERS':8s} {a['row']} ({len(a['trials'])} trials){note}")
    print(f"{'all rows identical' if not bad else f'{bad} rows differ'}")
    return 1 if bad else 0


def run() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="record the guard trials into a folder")
    rec.add_argument("dir", type=Path)
    rec.add_argument("--seed", type=int, default=0)
    rec.add_argument("--workers", type=int, default=2)
    rec.add_argument("--only", action="append", default=[], help="rows whose name contains this")
    cmp_ = sub.add_parser("compare", help="compare two recorded folders")
    cmp_.add_argument("before", type=Path)
    cmp_.add_argument("after", type=Path)
    cmp_.add_argument("--atol", type=float, default=0.0, help="tolerance on floats (default: bit-identical)")
    cmp_.add_argument("--only", action="append", default=[], help="rows whose name contains this")
    args = parser.parse_args()
    if args.command == "record":
        return record(args.dir, args.seed, args.workers, args.only)
    return compare(args.before, args.after, args.atol, args.only)


if __name__ == "__main__":
    sys.exit(run())
