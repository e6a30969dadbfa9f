"""Reach of the Panda-learned primitives on dual_xarm6 under other shoulder mounts (IK and safety
layer only, no physics).

For each mount and each pair, the primitive is fitted to the xArm's fingers and placed at 13
placements around its base placement (the centre, +-4 cm along x and y and the four diagonals,
+-7 cm along x and y). A placement counts when its motion plans from home and passes the safety
layer, as a workspace cell does (:class:`~binomap_core.runtime.workspace.compute.ReachCheck`). The
grid of mounts is given per parameter; the default is the upright mount and the mount
``dual_xarm6`` uses, with the primitives in ``out/primitives/dual_panda/`` (``binomap learn`` or
``make demo`` writes them).

Run: ``.venv/bin/python benchmarks/bench_mounts.py [--heights 0.05,0.25 --rolls 0,60 ...]``
(writes ``benchmarks/results/mounts/results.json`` and ``table.md``).
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import binomap_core.sensing.bullet  # noqa: F401  (first: PyBullet imported without its banner)
from binomap_adapters.robots.dual_xarm6 import UPRIGHT_MOUNT, DualXarm6, ShoulderMount
from binomap_core.io import load_model, write_json, write_text
from binomap_core.models import BimanualPrimitive
from binomap_core.nominal.model import TrialPlacement
from binomap_core.runtime.benchmark import environment
from binomap_core.runtime.workspace.compute import ReachCheck, nearest_equivalent_base, placed_motion
from binomap_core.stages.embodiment import fit_to_fingers
from binomap_core.tasks.model import get_task_pair

ROOT = Path(__file__).resolve().parents[1]
PAIRS = ("wrapping-basket", "pivoting-bowl", "poking-cup")
OFFSETS_M = (
    (0.0, 0.0),
    (0.04, 0.0),
    (-0.04, 0.0),
    (0.0, 0.04),
    (0.0, -0.04),
    (0.04, 0.04),
    (-0.04, 0.04),
    (0.04, -0.04),
    (-0.04, -0.04),
    (0.07, 0.0),
    (-0.07, 0.0),
    (0.0, 0.07),
    (0.0, -0.07),
)
"""Placement offsets (dx, dy) from the primitive's base placement [m]."""


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def reach(mount: ShoulderMount, pair_name: str, fitted: BimanualPrimitive) -> dict[str, Any]:
    """How many of the placements plan and pass the safety layer on ``mount`` for the primitive
    ``fitted`` to the xArm's fingers, and why the others do not (outcome, and the waypoint IK
    stopped at)."""
    base = nearest_equivalent_base(fitted, 0.0)
    check = ReachCheck(DualXarm6(mount), get_task_pair(pair_name))
    refusals = []
    try:
        for dx, dy in OFFSETS_M:
            verdict = check.verdict(placed_motion(fitted, TrialPlacement(base.x + dx, base.y + dy, base.yaw)))
            if not verdict.success:
                refusals.append(
                    {"offset_m": [dx, dy], "reason": verdict.reason, "waypoint": verdict.evidence.waypoint}
                )
    finally:
        check.close()
    return {"reached": len(OFFSETS_M) - len(refusals), "placements": len(OFFSETS_M), "refusals": refusals}


def table(rows: list[dict[str, Any]], pairs: list[str]) -> str:
    """The Markdown table: one line per mount, placements reached per pair."""
    lines = [
        "| height above table [m] | half width [m] | roll [deg] | pitch [deg] | " + " | ".join(pairs) + " |",
        "|---|---|---|---|" + "---|" * len(pairs),
    ]
    for r in rows:
        m = r["mount"]
        cells = [f"{r['pairs'][p]['reached']}/{r['pairs'][p]['placements']}" for p in pairs]
        lines.append(
            f"| {m['height_m']:.2f} | {m['half_width_m']:.2f} | {m['roll_deg']:.0f} | {m['pitch_deg']:.0f} | "
            + " | ".join(cells)
            + " |"
        )
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--heights", type=_floats, help="shoulder heights above the table [m], comma-separated"
    )
    parser.add_argument("--half-widths", type=_floats, help="half the distance between the bases [m]")
    parser.add_argument("--rolls", type=_floats, help="outward rolls of the bases [deg]")
    parser.add_argument("--pitches", type=_floats, help="forward pitches of the bases [deg]")
    parser.add_argument("--pairs", default=",".join(PAIRS), help="task pairs, comma-separated")
    parser.add_argument("--primitives", type=Path, default=ROOT / "out" / "primitives" / "dual_panda")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "mounts")
    args = parser.parse_args()
    pairs = [p for p in args.pairs.split(",") if p]
    primitives = {  # fitted once: the fingers do not depend on the mount
        p: fit_to_fingers(load_model(BimanualPrimitive, args.primitives / f"{p}.json"), "dual_xarm6")
        for p in pairs
    }
    grid = (args.heights, args.half_widths, args.rolls, args.pitches)
    if all(g is None for g in grid):
        mounts = [UPRIGHT_MOUNT, ShoulderMount()]
    else:
        default = ShoulderMount()
        values = [
            g if g is not None else [d]
            for g, d in zip(
                grid,
                (
                    default.height_m,
                    default.half_width_m,
                    np.degrees(default.roll_rad),
                    np.degrees(default.pitch_rad),
                ),
                strict=True,
            )
        ]
        mounts = [
            ShoulderMount(h, w, float(np.radians(r)), float(np.radians(p)))
            for h, w, r, p in itertools.product(*values)
        ]
    rows = []
    tic = time.perf_counter()
    for i, mount in enumerate(mounts, 1):
        described = {
            "height_m": mount.height_m,
            "half_width_m": mount.half_width_m,
            "roll_deg": float(np.degrees(mount.roll_rad)),
            "pitch_deg": float(np.degrees(mount.pitch_rad)),
        }
        rows.append({"mount": described, "pairs": {p: reach(mount, p, primitives[p]) for p in pairs}})
        print(f"mount {i}/{len(mounts)}: " + table(rows[-1:], pairs).splitlines()[-1], file=sys.stderr)
    results = {
        "pairs": pairs,
        "offsets_m": [list(o) for o in OFFSETS_M],
        "wall_s": time.perf_counter() - tic,
        "environment": environment.describe(),
        "mounts": rows,
    }
    write_json(args.out / "results.json", results, force=True)
    text = table(rows, pairs)
    write_text(args.out / "table.md", text, force=True)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
