"""Benchmark: stages 1-2 (load + extract + refine, no verification) on a 200-frame synthetic demo.

Target: < 1 s. Run: ``.venv/bin/python benchmarks/bench_stages.py [--width 640 --height 480]``.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from binomap_core.demo.loader import load_demo
from binomap_core.demo.testing import build_demo
from binomap_core.stages.extract import extract
from binomap_core.stages.refine import refine


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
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


if __name__ == "__main__":
    main()
