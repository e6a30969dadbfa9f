"""``binomap demo synth``: write a synthetic human demonstration of a task pair."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from binomap_core.runtime.cli.common import CommandResult
from binomap_core.runtime.cli.objects_cmd import parse_size


def _synth(args: argparse.Namespace) -> CommandResult:
    from binomap_core.runtime.demo_synth import synthesize
    from binomap_core.tasks.model import find_task_pair

    tic = time.perf_counter()
    pair = find_task_pair(args.skill, args.object)
    result = synthesize(
        pair.name, args.folder, size=parse_size(args.size), seed=args.seed, robot=args.robot, force=args.force
    )
    truth = result.truth
    data = {
        "folder": str(result.folder),
        "task_pair": pair.name,
        "size": truth.size,
        "t_s": truth.t_s,
        "t_e": truth.t_e,
        "gaps": {arm: gap.model_dump() for arm, gap in truth.gaps.items()},
        "frame_counts": truth.frame_counts,
        "wall_s": time.perf_counter() - tic,
    }
    along = ", ".join(f"{a} {g.along_line_m * 1000:+.1f} mm" for a, g in truth.gaps.items() if not g.idle)
    text = (
        f"wrote {result.folder}: {pair.name}, contact frames {truth.t_s}-{truth.t_e}; human-to-robot gap "
        f"along the inter-arm line: {along}; {data['wall_s']:.1f} s"
    )
    return CommandResult(data, text)


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``demo synth``."""
    demo = sub.add_parser("demo", help="demonstration folders: synthesise one")
    demo_sub = demo.add_subparsers(dest="demo_command", metavar="ACTION", parser_class=type(demo))
    p = demo_sub.add_parser("synth", help="a synthetic human demonstration of a skill's nominal motion")
    p.add_argument("skill", help="the skill (poking, pivoting, pushing, wrapping, or a plugin's)")
    p.add_argument("--object", required=True, help="object category of the task pair")
    p.add_argument(
        "--size", default="base", help="instance name or k=v,... size parameters [m] (default: base)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of every random choice (default: 0)")
    p.add_argument(
        "--robot", default="dual_panda", help="embodiment of the nominal motion (default: dual_panda)"
    )
    p.add_argument("--out", dest="folder", type=Path, required=True, help="the demo folder to write")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON on stdout")
    p.add_argument("--force", action="store_true", help="overwrite an existing demo")
    p.set_defaults(handler=_synth)
