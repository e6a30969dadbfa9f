"""PNG plots of stage 2: raw against smoothed positions and orientations per arm (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from binomap_core.io import atomic_open
from binomap_core.stages.trajectories import CoarseTrajectory, RefinedTrajectory


def plot_refinement(
    coarse: CoarseTrajectory,
    refined: RefinedTrajectory,
    path: str | Path,
    *,
    force: bool = False,
    title: str = "",
) -> Path:
    """Write a PNG: one row per arm, positions [m] and orientations against time [s].

    Orientations are rotation vectors [rad] relative to the refined mean orientation, so that
    they stay clear of the wrap-around at pi.

    Raw samples are dots, refined curves are lines.
    """
    arms = refined.arms()
    fig, axes = plt.subplots(len(arms), 2, figsize=(11, 3.2 * len(arms)), squeeze=False)
    for row, arm in enumerate(arms):
        raw, ref = coarse.arm(arm), refined.arm(arm)
        assert raw is not None and ref is not None
        for col, (name, raw_v, ref_v, unit) in enumerate(
            [
                ("position", raw.positions, ref.positions, "m"),
                (
                    "orientation (rotation vector from the mean)",
                    (raw.rotations() * ref.rotations().mean().inv()).as_rotvec(),
                    (ref.rotations() * ref.rotations().mean().inv()).as_rotvec(),
                    "rad",
                ),
            ]
        ):
            ax = axes[row, col]
            for k, (axis, colour) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"), strict=True)):
                ax.plot(raw.times, raw_v[:, k], ".", ms=3, color=colour, alpha=0.45, label=f"raw {axis}")
                ax.plot(ref.times, ref_v[:, k], "-", lw=1.6, color=colour, label=f"refined {axis}")
            ax.set_title(f"{arm} arm: {name}")
            ax.set_xlabel("time [s]")
            ax.set_ylabel(f"[{unit}]")
            ax.grid(alpha=0.3)
        axes[row, 0].legend(fontsize=7, ncol=2)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    target = Path(path)
    with atomic_open(target, force=force, binary=True) as handle:
        fig.savefig(handle, format="png", dpi=90)
    plt.close(fig)
    return target
