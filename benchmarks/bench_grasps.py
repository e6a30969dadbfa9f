"""The grasp generator's own figures over the category instances of the cup, mug, bottle and bowl.

Every instance of each category stands upright at the table's centre of a robot-less scene; its
cloud is what the ``sim`` perception backend segments in the scene's default cameras (front-left
and front-right), in the task frame. The gripper is the robot's left arm's
(:meth:`GripperGeometry.of_arm`).

Modes:

- ``--speed``: the ``antipodal`` generator's candidates per second on each cloud: the candidates it
  returns divided by the wall time of :meth:`generate` (normal estimation included, perception
  not), with the default settings and seeds ``0 .. --repeats - 1``; also the frames it tried per
  second (``samples x axes_per_sample``, before the tilt limit) as a measure independent of how
  many pass.

- ``--hold``: the share of chosen grasps that hold through a 10 cm lift. Each instance stands in a
  World on the robot's table; the composer's ``grasp`` step perceives it (the robot in view),
  chooses a grasp (either arm, from above) and closes the jaws by force, then its ``lift`` step
  raises the hand 10 cm and holds it still for 1 s. The grasp holds when the arm alone carries the
  object at the end, at least 9 cm above where it stood (1 cm of slip allowed). A grasp that could
  not be chosen or closed on nothing counts as not holding.

Records go to ``--out`` (``benchmarks/results/grasps``): ``MODE.json`` (one row per instance and
seed, the per-category summary, the arguments and the machine) and ``MODE.md``.

Run: ``.venv/bin/python benchmarks/bench_grasps.py --speed [--repeats 3] [--categories cup,mug,bottle,bowl]``
and ``... --hold``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

import binomap_core.sensing.bullet  # noqa: F401  (first: PyBullet imported without its banner)
from binomap_core import plugins
from binomap_core.grasping import GraspRequest, GraspSettings, GripperGeometry, get_generator
from binomap_core.io import write_json, write_text
from binomap_core.objects import get_category
from binomap_core.perception.scene import perceive_scene_object
from binomap_core.runtime.benchmark import environment
from binomap_core.runtime.compose import load_task
from binomap_core.runtime.compose.closed_loop import run
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.world import WorldLayout
from binomap_core.scenes.model import PlacementRegion, SceneFile, SceneObject, TableSpec

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "grasps"
CATEGORIES = ("cup", "mug", "bottle", "bowl")


@dataclass(frozen=True)
class Instance:
    """One category instance as perception sees it: its names and its cloud (N,3), task frame [m]."""

    category: str
    size: str
    cloud: np.ndarray


def instance_scene(category: str, size: str, robot: str) -> SceneFile:
    """A robot-less scene holding one upright instance at the default table's centre."""
    table = TableSpec()
    cx, cy = (float(v) for v in table.centre_xy_m)
    obj = SceneObject(name=category, category=category, size=size, position_xy_m=np.array([cx, cy]))
    region = PlacementRegion(x_min_m=cx - 0.05, x_max_m=cx + 0.05, y_min_m=cy - 0.05, y_max_m=cy + 0.05)
    return SceneFile(
        name=f"grasps-{category}-{size}", robot=robot, table=table, objects=[obj], placement_region=region
    )


def perceived_instances(categories: tuple[str, ...], robot: str) -> list[Instance]:
    """Every instance of ``categories``, perceived by the ``sim`` backend."""
    out = []
    for category in categories:
        for size in get_category(category).instances:
            cloud = perceive_scene_object(instance_scene(category, size, robot)).cloud
            out.append(Instance(category, size, cloud))
    return out


def speed(instances: list[Instance], gripper: GripperGeometry, args: argparse.Namespace) -> dict[str, Any]:
    """The ``--speed`` rows and their per-category summary."""
    generator = get_generator(args.generator)
    rows = []
    for inst in instances:
        for seed in range(args.repeats):
            settings = replace(GraspSettings(), seed=seed)
            request = GraspRequest(inst.cloud, gripper, settings=settings)
            tic = time.perf_counter()
            found = generator.generate(request)
            wall = time.perf_counter() - tic
            frames = settings.samples * settings.axes_per_sample
            rows.append(
                {
                    "category": inst.category,
                    "size": inst.size,
                    "seed": seed,
                    "points": len(inst.cloud),
                    "candidates": len(found),
                    "wall_s": wall,
                    "candidates_per_s": len(found) / wall,
                    "frames_per_s": frames / wall,
                    "best_score": found[0].score if found else None,
                }
            )
            print(f"{inst.category}/{inst.size} seed {seed}: {len(found)} candidates in {wall:.2f} s",
                  file=sys.stderr)  # fmt: skip
    return {"rows": rows, "summary": by_category(rows, _summary)}


def by_category(
    rows: list[dict[str, Any]], summarise: Callable[[list[dict[str, Any]]], dict[str, Any]]
) -> dict[str, Any]:
    """``summarise`` of each category's rows, in the order they first come, then of ``all``."""
    categories = list(dict.fromkeys(str(r["category"]) for r in rows))
    summary = {c: summarise([r for r in rows if r["category"] == c]) for c in categories}
    summary["all"] = summarise(rows)
    return summary


def _summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    total_candidates = sum(r["candidates"] for r in rows)
    total_wall = sum(r["wall_s"] for r in rows)
    return {
        "runs": len(rows),
        "candidates_per_s": total_candidates / total_wall,
        "median_candidates_per_s": statistics.median(r["candidates_per_s"] for r in rows),
        "median_frames_per_s": statistics.median(r["frames_per_s"] for r in rows),
        "median_wall_s": statistics.median(r["wall_s"] for r in rows),
        "runs_without_candidates": sum(r["candidates"] == 0 for r in rows),
    }


def speed_table(result: dict[str, Any]) -> str:
    """The ``--speed`` summary as a Markdown table."""
    lines = [
        "| category | runs | candidates/s (total) | median candidates/s | median frames/s | median wall [s] | runs with none |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, s in result["summary"].items():
        lines.append(
            f"| {name} | {s['runs']} | {s['candidates_per_s']:.0f} | {s['median_candidates_per_s']:.0f} | "
            f"{s['median_frames_per_s']:.0f} | {s['median_wall_s']:.2f} | {s['runs_without_candidates']} |"
        )
    return "\n".join(lines) + "\n"


HOLD_TASK = """kind: task
schema_version: 1
name: hold
scene: scene.yaml
steps:
  - grasp: {name}
  - lift: {name}
    height_m: 0.10
    hold_s: 1.0
"""
HOLD_MIN_RISE_M = 0.09
"""How far above its start a held object must be after the lift and the hold [m]."""


def hold(instances: list[Instance], gripper: GripperGeometry, args: argparse.Namespace) -> dict[str, Any]:
    """The ``--hold`` rows (one per instance, seed 0) and their per-category summary."""
    rows = []
    adapter = plugins.get("robot", args.robot)
    for inst in instances:
        with tempfile.TemporaryDirectory(prefix="binomap_hold_") as folder:
            scene = instance_scene(inst.category, inst.size, args.robot)
            (Path(folder) / "scene.yaml").write_text(yaml.safe_dump(scene.model_dump(mode="json")))
            (Path(folder) / "task.yaml").write_text(HOLD_TASK.format(name=inst.category))
            task = load_task(Path(folder) / "task.yaml")
        runner = RolloutRunner(adapter)
        try:
            world = runner.world(WorldLayout.from_scene(task.scene))
            start = float(world.pose(inst.category)[2, 3])
            record = run(task, world, runner, recovery=False)
            status = world.status(inst.category)
            rise = float(world.pose(inst.category)[2, 3]) - start
        finally:
            runner.close()
        grasp = record.steps[0]
        held = bool(grasp.success and status.held and rise >= HOLD_MIN_RISE_M)
        rows.append(
            {
                "category": inst.category,
                "size": inst.size,
                "grasped": grasp.success,
                "grasp": grasp.verdict.evidence.message,
                "reason": record.steps[-1].verdict.reason,
                "rise_m": rise,
                "held": held,
            }
        )
        print(f"{inst.category}/{inst.size}: {'held' if held else 'NOT held'} ({record.steps[-1].verdict.reason})",
              file=sys.stderr)  # fmt: skip
    return {"rows": rows, "summary": by_category(rows, _held)}


def _held(rows: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "grasps": len(rows),
        "grasped": sum(r["grasped"] for r in rows),
        "held": sum(r["held"] for r in rows),
    }


def hold_table(result: dict[str, Any]) -> str:
    """The ``--hold`` summary as a Markdown table."""
    lines = [
        "| category | grasps | closed on the object | held through the 10 cm lift |",
        "|---|---|---|---|",
    ]
    for name, s in result["summary"].items():
        share = 100.0 * s["held"] / s["grasps"] if s["grasps"] else 0.0
        lines.append(f"| {name} | {s['grasps']} | {s['grasped']} | {s['held']} ({share:.0f} %) |")
    return "\n".join(lines) + "\n"


MODES: dict[str, tuple[Callable[[list[Instance], GripperGeometry, argparse.Namespace], dict[str, Any]],
                       Callable[[dict[str, Any]], str]]] = {"speed": (speed, speed_table), "hold": (hold, hold_table)}  # fmt: skip
"""Mode name -> (the rows and summary of the mode, their Markdown table)."""


def _shown(path: Path) -> str:
    """``path`` relative to the repository when it lies inside it."""
    resolved = path.resolve()
    return str(resolved.relative_to(ROOT)) if resolved.is_relative_to(ROOT) else str(path)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    for mode in MODES:
        parser.add_argument(f"--{mode}", action="store_true", help=f"run the {mode} figures")
    parser.add_argument("--categories", default=",".join(CATEGORIES), help="comma-separated categories")
    parser.add_argument("--robot", default="dual_panda", help="whose left gripper is used")
    parser.add_argument("--generator", default="antipodal", help="registered grasp generator")
    parser.add_argument("--repeats", type=int, default=3, help="seeds per instance")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args()
    modes = [m for m in MODES if getattr(args, m)]
    if not modes:
        parser.error(f"choose a mode: {', '.join('--' + m for m in MODES)}")
    categories = tuple(c for c in args.categories.split(",") if c)
    gripper = GripperGeometry.of_arm(plugins.get("robot", args.robot).embodiment.arms["left"])
    instances = perceived_instances(categories, args.robot)
    arguments = {k: (_shown(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    for mode in modes:
        run, table = MODES[mode]
        result = run(instances, gripper, args)
        record = {"arguments": arguments, "environment": environment.describe(), **result}
        write_json(args.out / f"{mode}.json", record, force=True)
        text = table(result)
        write_text(args.out / f"{mode}.md", text, force=True)
        print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
