"""A workspace as a text map and as a PNG (matplotlib, Agg): one map per grid yaw, x in rows (+x,
away from the demonstrator, at the top) and y in columns (+y, the demonstrator's left, on the left),
as seen from above."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch, Rectangle

from binomap_core.io import atomic_open
from binomap_core.models.outcome import Outcome
from binomap_core.runtime.workspace.model import Workspace
from binomap_core.scenes.region import PlacementRegion

REACHABLE = "o"
"""The map's mark of a reachable cell."""
LETTERS: dict[Outcome, str] = {
    Outcome.UNREACHABLE: "U",
    Outcome.UNSAFE_PLAN: "S",
    Outcome.INTER_ARM_GAP: "G",
    Outcome.TIMING_FAILED: "T",
}
"""The map's letter of each refusal (any other outcome: ``?``)."""
COLOURS: dict[str, str] = {
    REACHABLE: "#4daf4a",
    "U": "#e41a1c",
    "S": "#ff7f00",
    "G": "#984ea3",
    "T": "#377eb8",
    "?": "#999999",
}
"""The PNG's colour of each mark."""


def mark(outcome: Outcome) -> str:
    """The map's character of a cell that ended with ``outcome``."""
    return REACHABLE if outcome.success else LETTERS.get(outcome, "?")


def _marks(workspace: Workspace) -> np.ndarray:
    """The cells' marks as an (x, y, yaw) array, x and y decreasing (the maps' order)."""
    grid = np.array([mark(c.outcome) for c in workspace.cells]).reshape(workspace.grid.shape)
    return grid[::-1, ::-1, :]


def _legend(workspace: Workspace) -> dict[str, str]:
    """Mark -> words, for the marks the workspace uses."""
    words = {REACHABLE: "reachable", **{m: o.label for o, m in LETTERS.items()}, "?": "other"}
    used = {mark(c.outcome) for c in workspace.cells}
    return {m: w for m, w in words.items() if m in used}


def text_map(workspace: Workspace) -> str:
    """The workspace as text: one map per grid yaw, the offsets in cm, then the legend."""
    grid = workspace.grid
    marks = _marks(workspace)
    xs, ys = grid.xs[::-1] * 100.0, grid.ys[::-1] * 100.0
    lines = []
    for k, yaw in enumerate(grid.yaws):
        yaw_text = f"yaw {math.degrees(yaw):+.0f} deg" if grid.yaw_steps > 1 else "any yaw"
        lines.append(f"{yaw_text}: x [cm] down the rows, y [cm] across")
        lines.append("  x\\y " + "".join(f"{y:>5.0f}" for y in ys))
        for i, x in enumerate(xs):
            lines.append(f"{x:>5.0f} " + "".join(f"{m:>5}" for m in marks[i, :, k]))
        lines.append("")
    lines.append("  ".join(f"{m} {w}" for m, w in _legend(workspace).items()))
    return "\n".join(lines)


def plot_workspace(
    workspace: Workspace,
    path: str | Path,
    *,
    regions: Mapping[str, PlacementRegion] | None = None,
    force: bool = False,
) -> Path:
    """Write a PNG of ``workspace``: one panel per grid yaw, each cell coloured by its mark, and the
    x-y outlines of ``regions`` (label -> region, offsets from the task-frame origin) dashed.

    Raises:
        OutputExistsError: ``path`` exists and ``force`` is false.
    """
    grid = workspace.grid
    marks = _marks(workspace)
    legend = _legend(workspace)
    order = list(COLOURS)
    codes = np.vectorize(order.index)(marks)
    cmap = ListedColormap(list(COLOURS.values()))
    h = 50.0 * grid.step_m  # half a cell [cm]
    x_max, y_max = 100.0 * grid.half_x_m + h, 100.0 * grid.half_y_m + h
    fig, axes = plt.subplots(1, grid.yaw_steps, figsize=(4.2 * grid.yaw_steps + 1.0, 4.6), squeeze=False)
    for k, (ax, yaw) in enumerate(zip(axes[0], grid.yaws, strict=True)):
        ax.imshow(
            codes[:, :, k],
            cmap=cmap,
            vmin=-0.5,
            vmax=len(order) - 0.5,
            extent=(y_max, -y_max, -x_max, x_max),
            interpolation="nearest",
        )
        for label, region in (regions or {}).items():
            ax.add_patch(
                Rectangle(
                    (100.0 * region.y_min_m, 100.0 * region.x_min_m),
                    100.0 * (region.y_max_m - region.y_min_m),
                    100.0 * (region.x_max_m - region.x_min_m),
                    fill=False,
                    linestyle="--",
                    linewidth=1.2,
                    edgecolor="black",
                )
            )
            ax.annotate(label, (100.0 * region.y_max_m, 100.0 * region.x_max_m), fontsize=7, va="bottom")
        ax.set_title(f"yaw {math.degrees(yaw):+.0f} deg" if grid.yaw_steps > 1 else "any yaw")
        ax.set_xlabel("y [cm] (+y: demonstrator's left)")
        ax.set_ylabel("x [cm] (+x: away from the demonstrator)")
    handles = [Patch(color=COLOURS[m], label=w) for m, w in legend.items()]
    fraction = workspace.reachable_fraction()
    fig.suptitle(f"{workspace.pair} on {workspace.robot}: {100.0 * fraction:.0f} % of the grid reachable")
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False)
    fig.tight_layout(rect=(0.0, 0.07, 1.0, 1.0))
    target = Path(path)
    with atomic_open(target, force=force, binary=True) as handle:
        fig.savefig(handle, format="png", dpi=110)
    plt.close(fig)
    return target
