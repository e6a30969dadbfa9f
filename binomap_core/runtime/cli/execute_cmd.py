"""``binomap execute``: one primitive, adapted to a scene's object, run in physics and judged."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from binomap_core.runtime.cli.common import CommandResult, add_output_options, load_primitive


def _pose_text(label: str, pose: dict[str, list[float]]) -> str:
    p, q = pose["position"], pose["quaternion"]
    return f"{label}: position [{', '.join(f'{v:.4f}' for v in p)}] m, quaternion xyzw [{', '.join(f'{v:.4f}' for v in q)}]"


def _execute(args: argparse.Namespace) -> CommandResult:
    from binomap_core import plugins
    from binomap_core.runtime.benchmark.episode import run_episode
    from binomap_core.runtime.benchmark.gui import GuiRunner
    from binomap_core.runtime.execution.runner import RolloutRunner
    from binomap_core.scenes.model import load_scene

    primitive, _ = load_primitive(args.primitive)
    scene = load_scene(args.scene)
    robot = args.robot or scene.robot
    adapter = plugins.get("robot", robot)
    runner = GuiRunner(adapter) if args.gui else RolloutRunner(adapter)
    try:
        episode = run_episode(
            runner, primitive, scene, args.object, args.perception, args.seed, "both", args.video
        )
    finally:
        runner.close()
    result = episode.result
    data: dict[str, Any] = {
        "primitive": str(args.primitive),
        "scene": str(args.scene),
        "robot": robot,
        "skill": primitive.skill,
        **result.to_dict(),
        "perceive_adapt_s": episode.perceive_adapt_s,
        "adapt": episode.adapt_record,
        "video": None if args.video is None else str(args.video),
    }
    verdict = "success" if result.success else f"failure: {result.failure_reason}"
    text = "\n".join(
        [
            f"{primitive.skill} on {robot}: {verdict} ({result.wall_s:.2f} s, peak force {result.peak_force_n:.0f} N)",
            _pose_text("initial object pose", data["initial_object_pose"]),
            _pose_text("final object pose", data["final_object_pose"]),
        ]
    )
    return CommandResult(data, text)


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``execute``."""
    p = sub.add_parser(
        "execute",
        help="run a primitive adapted to a scene's object: approach, primitive, retreat; judge by physics",
    )
    p.add_argument("primitive", type=Path, help="a learned (or adapted) primitive file")
    p.add_argument(
        "--scene", type=Path, required=True, help="the scene file (object, its state and placement)"
    )
    p.add_argument("--robot", help="robot embodiment (default: the scene's)")
    p.add_argument("--object", help="the scene object to manipulate (default: the first)")
    p.add_argument("--perception", default="sim", help="perception backend (sim or geometric; default sim)")
    p.add_argument(
        "--seed", type=int, default=0, help="seed of the rendering noise and the physics (default 0)"
    )
    p.add_argument("--gui", action="store_true", help="show the run in a PyBullet window")
    p.add_argument("--video", type=Path, help="write an MP4 of the run here")
    add_output_options(p, "write the JSON result here")
    p.set_defaults(handler=_execute)
