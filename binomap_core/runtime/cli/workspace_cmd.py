"""``binomap workspace``: the object placements a robot can reach with a skill's learned primitive,
printed as a map and plotted as a PNG."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from binomap_core.runtime.cli.common import (
    CommandResult,
    add_output_options,
    add_pair_options,
    load_primitive,
    progress,
)

if TYPE_CHECKING:
    from binomap_core.runtime.workspace import WorkspaceGrid
    from binomap_core.verifiers import Verdict

LEARN_SEED = 0
"""The seed of the primitive learned without ``--primitive`` (``binomap bench``'s default)."""
SUBREGION_HALF_M = 0.08
"""Half side of the centred square whose reachable share is reported beside the whole grid's [m]:
the smallest region that trials may be drawn from."""


def parse_grid(text: str) -> WorkspaceGrid:
    """``HALF_X,HALF_Y,STEP`` [cm], optionally followed by ``,HALF_YAW,YAW_STEPS`` [deg, -].

    Raises:
        InputError: malformed, or not a valid grid (naming ``--grid``).
    """
    from pydantic import ValidationError

    from binomap_core.errors import InputError
    from binomap_core.io import validation_error
    from binomap_core.runtime.workspace import WorkspaceGrid

    parts = text.split(",")
    try:
        if len(parts) not in (3, 5):
            raise ValueError(text)
        half_x, half_y, step = (float(v) / 100.0 for v in parts[:3])
        half_yaw, yaw_steps = (math.radians(float(parts[3])), int(parts[4])) if len(parts) == 5 else (0.0, 1)
    except ValueError:
        raise InputError(
            f"expected HALF_X,HALF_Y,STEP [cm] or HALF_X,HALF_Y,STEP,HALF_YAW,YAW_STEPS [cm, deg], got '{text}'",
            field="--grid",
        ) from None
    try:
        return WorkspaceGrid(
            half_x_m=half_x, half_y_m=half_y, step_m=step, half_yaw_rad=half_yaw, yaw_steps=yaw_steps
        )
    except ValidationError as exc:
        raise InputError(f"'{text}': {validation_error(exc, None).message}", field="--grid") from None


def _workspace(args: argparse.Namespace) -> CommandResult:
    from binomap_core import plugins
    from binomap_core.errors import InputError, OutputExistsError
    from binomap_core.io import save_model
    from binomap_core.runtime.benchmark.learning import learn_for_bench
    from binomap_core.runtime.evaluate.executors import LocalExecutor
    from binomap_core.runtime.workspace import compute_workspace
    from binomap_core.runtime.workspace.plot import plot_workspace, text_map
    from binomap_core.scenes.region import PlacementRegion
    from binomap_core.tasks.model import find_task_pair

    pair = find_task_pair(args.skill, args.object)
    plugins.get("robot", args.robot)
    if args.workers < 1:
        raise InputError("--workers must be at least 1", field="--workers")
    grid = None if args.grid is None else parse_grid(args.grid)
    if not args.force:
        for path in (args.out, args.plot):
            if path is not None and path.exists():
                raise OutputExistsError(path)
    if args.primitive is not None:
        primitive, _ = load_primitive(args.primitive)
        if primitive.skill != pair.skill:
            raise InputError(
                f"the primitive is a '{primitive.skill}' primitive, not '{pair.skill}'", path=args.primitive
            )
        source = str(args.primitive)
    else:
        sys.stderr.write(
            f"no --primitive: learning one for {pair.name} on {args.robot} from a synthetic demonstration "
            f"(seed {LEARN_SEED}), as binomap bench does\n"
        )
        primitive = learn_for_bench(pair.skill, pair.category, args.robot, LEARN_SEED)
        source = f"learned from a synthetic demonstration (seed {LEARN_SEED})"

    def bar(items: Iterable[tuple[int, Verdict]], total: int) -> Iterable[tuple[int, Verdict]]:
        return progress(items, total, desc=f"workspace of {pair.name} on {args.robot}")

    with LocalExecutor(args.workers) as pool:
        workspace = compute_workspace(primitive, pair.name, args.robot, grid, bar, pool.map_unordered)
    square = PlacementRegion.centred(SUBREGION_HALF_M, SUBREGION_HALF_M, math.pi)
    if args.plot is not None:
        regions = {"bench": pair.placements, f"±{100 * SUBREGION_HALF_M:.0f} cm": square}
        plot_workspace(workspace, args.plot, regions=regions, force=args.force)
    whole, inner = workspace.reachable_fraction(), workspace.reachable_fraction(square)
    refusals = ", ".join(f"{o.value} x{n}" for o, n in workspace.refusals()) or "none"
    cells = len(workspace.cells)
    text = "\n".join(
        [
            f"{pair.name} on {args.robot}, primitive {source}",
            f"{int(workspace.reachable.sum())}/{cells} cells reachable: {100 * whole:.0f} % of the grid, "
            f"{100 * inner:.0f} % within +-{100 * SUBREGION_HALF_M:.0f} cm; refused: {refusals}; "
            f"{workspace.seconds_per_cell:.2f} s per cell",
            "",
            text_map(workspace),
        ]
    )
    data = {
        "pair": pair.name,
        "robot": args.robot,
        "primitive": source,
        "reachable_fraction": whole,
        "reachable_fraction_within_8cm": inner,
        "refusals": {o.value: n for o, n in workspace.refusals()},
        "workspace": workspace.model_dump(mode="json"),
    }
    files = [str(p) for p in (args.out, args.plot) if p is not None]

    def write_out(path: Path, force: bool) -> None:
        save_model(workspace, path, force=force)

    return CommandResult(data, text, write_out=write_out, files=files)


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``workspace``."""
    p = sub.add_parser(
        "workspace", help="the object placements a robot can reach with a skill's primitive (map and PNG)"
    )
    add_pair_options(p)
    p.add_argument(
        "--primitive",
        type=Path,
        help=f"a learned primitive (default: learn one from a synthetic demo, seed {LEARN_SEED}, like bench)",
    )
    p.add_argument(
        "--grid",
        help="HALF_X,HALF_Y,STEP [cm], optionally ,HALF_YAW,YAW_STEPS [deg]: the grid of placements "
        "(default 12,12,3, with 30,3 for an object whose yaw matters)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        help="processes the cells are checked in (default 1; the same result)",
    )
    p.add_argument("--plot", type=Path, help="write a PNG of the workspace, one panel per yaw")
    add_output_options(p, out_help="write the workspace file (kind workspace) here")
    p.set_defaults(handler=_workspace)
