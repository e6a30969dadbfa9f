"""Subcommands of stage 3 and inspection: ``adapt`` and ``show``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from binomap_core.errors import InputError
from binomap_core.io import load_model, save_model
from binomap_core.models import ARMS, BimanualPrimitive
from binomap_core.runtime.cli.common import CommandResult, add_output_options, load_primitive


def load_cloud(path: Path) -> np.ndarray:
    """An (N,3) cloud [m] from a ``.npy`` array or a ``.ply`` point cloud.

    Raises:
        InputError: the file is missing, of another type, unreadable or not (N,3).
    """
    if not path.is_file():
        raise InputError("no such file", path=path)
    suffix = path.suffix.lower()
    if suffix == ".npy":
        try:
            arr = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise InputError(f"not a numpy array file: {exc}", path=path) from None
    elif suffix == ".ply":
        import open3d as o3d

        arr = np.asarray(o3d.io.read_point_cloud(path).points)
    else:
        raise InputError(f"unknown cloud format '{suffix}' (use .npy or .ply)", path=path)
    if arr.ndim != 2 or arr.shape[1:] != (3,) or not np.issubdtype(arr.dtype, np.number):
        raise InputError(f"expected an (N, 3) numeric cloud, got shape {arr.shape}", path=path)
    return np.asarray(arr, dtype=np.float64)


def _adapt(args: argparse.Namespace) -> CommandResult:
    from binomap_core.perception.scene import perceive_scene_object
    from binomap_core.scenes.model import load_scene
    from binomap_core.skill.adapt import ADAPT_KEY, adapt

    if args.out is None:
        raise InputError("--out is required: where to write the adapted primitive")
    primitive, skill = load_primitive(args.primitive, args.skill)
    source: dict[str, Any]
    if args.scene is not None:
        seen = perceive_scene_object(load_scene(args.scene), args.object, args.perception, args.seed)
        cloud, source = (
            seen.cloud,
            {"scene": str(args.scene), "object": seen.name, "perception": args.perception},
        )
    else:
        cloud, source = load_cloud(args.object_cloud), {"object_cloud": str(args.object_cloud)}
    adapted = adapt(primitive, cloud, skill.name, level=args.level)
    record = adapted.provenance.stage_settings[ADAPT_KEY]
    violations = skill.check_constraints(adapted)
    data = {"primitive": str(args.primitive), **source, "adapt": record, "constraint_violations": violations}
    parts = [f"adapted '{primitive.skill}' ({args.level})"]
    if "dx_m" in record:
        parts.append(
            f"dx {float(record['dx_m']) * 1000:+.1f} mm, dy {float(record['dy_m']) * 1000:+.1f} mm, "
            f"yaw {np.degrees(float(record['yaw_rad'])):+.1f} deg"
        )
    if "delta_size_m" in record:
        parts.append(
            f"delta_size {float(record['delta_size_m']) * 1000:+.1f} mm, scale {float(record['scale']):.3f}, "
            f"height ratio {float(record['height_ratio']):.3f}"
        )
    text = "; ".join(parts) + "".join(f"\nconstraint: {v}" for v in violations)
    return CommandResult(data, text, write_out=lambda p, force: save_model(adapted, p, force=force))


def primitive_summary(primitive: BimanualPrimitive) -> dict[str, Any]:
    """What ``binomap show`` reports: skill, category, duration [s], waypoints, per-arm path length
    [m] and the base object."""
    from binomap_core.skill.base import path_length

    geo = primitive.base_object
    return {
        "skill": primitive.skill,
        "category": primitive.category.value,
        "primary_arm": primitive.primary_arm,
        "duration_s": primitive.left.duration,
        "waypoints": len(primitive.times),
        "path_length_m": {arm: path_length(primitive.arm(arm).positions) for arm in ARMS},
        "base_object": {
            "category": geo.category,
            "size": geo.size,
            "centroid_m": [float(v) for v in geo.centroid],
            "extents_m": [float(v) for v in geo.extents],
            "characteristic_dimension_m": geo.characteristic_dimension_m,
            "slice_height_m": geo.slice_height_m,
            "cloud_points": 0 if primitive.base_cloud is None else len(primitive.base_cloud),
        },
        "adapt": primitive.provenance.stage_settings.get("adapt", {}),
    }


VIEWS = (("top (x-y)", 0, 1), ("front (y-z)", 1, 2), ("side (x-z)", 0, 2))
"""The three projections of ``binomap show``: title and the two axes plotted."""


def plot_primitive(primitive: BimanualPrimitive, path: Path, force: bool = False) -> None:
    """A PNG of both arms' paths in three views, with the base object's cloud [m]."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from binomap_core.io import write_bytes

    fig, axes = plt.subplots(1, 3, figsize=(13, 4.4))
    labels = "xyz"
    cloud = primitive.base_cloud
    for ax, (title, i, j) in zip(axes, VIEWS, strict=True):
        if cloud is not None:
            ax.scatter(cloud[:, i], cloud[:, j], s=1, c="0.6", label="base object")
        else:
            ax.plot(*primitive.base_object.centroid[[i, j]], "x", c="0.4", label="base object centroid")
        for arm, colour in zip(ARMS, ("tab:blue", "tab:red"), strict=True):
            pos = primitive.arm(arm).positions
            ax.plot(pos[:, i], pos[:, j], c=colour, lw=1.5, label=f"{arm} arm")
            ax.plot(pos[0, i], pos[0, j], "o", c=colour, ms=4)
        ax.set_title(title)
        ax.set_xlabel(f"{labels[i]} [m]")
        ax.set_ylabel(f"{labels[j]} [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    fig.suptitle(f"{primitive.skill} ({primitive.category.value}): {primitive.left.duration:.2f} s")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    write_bytes(path, buffer.getvalue(), force=force)


def _show(args: argparse.Namespace) -> CommandResult:
    primitive = load_model(BimanualPrimitive, args.primitive)
    data = primitive_summary(primitive)
    lengths = data["path_length_m"]
    geo = data["base_object"]
    text = (
        f"{data['skill']} ({data['category']}"
        + (f", primary {data['primary_arm']}" if data["primary_arm"] else "")
        + f"): {data['duration_s']:.2f} s, {data['waypoints']} waypoints\n"
        + f"path length: left {lengths['left']:.3f} m, right {lengths['right']:.3f} m\n"
        + f"base object: {geo['category'] or 'unknown'}, D {geo['characteristic_dimension_m'] * 1000:.1f} mm "
        + f"at z {geo['slice_height_m'] * 1000:.1f} mm, {geo['cloud_points']} cloud points"
    )

    def write_out(path: Path, force: bool) -> None:
        plot_primitive(primitive, path, force=force)

    return CommandResult(data, text, write_out=write_out)


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``adapt`` and ``show``."""
    from binomap_core.skill.adapt import LEVELS

    p = sub.add_parser("adapt", help="stage 3: adapt a primitive to a new object placement and size")
    p.add_argument("primitive", type=Path, help="a primitive file")
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument(
        "--object-cloud", type=Path, help="o_new: an (N,3) cloud in the task frame (.npy or .ply)"
    )
    source.add_argument("--scene", type=Path, help="perceive o_new in this scene file")
    p.add_argument("--object", help="the scene object to perceive (default: the first)")
    p.add_argument("--perception", default="sim", help="perception backend for --scene (default sim)")
    p.add_argument("--seed", type=int, default=0, help="seed of the rendering noise (default 0)")
    p.add_argument("--skill", help="the skill whose rules apply (default: the primitive's own)")
    p.add_argument("--level", choices=LEVELS, default="both", help="instance, category or both (default)")
    add_output_options(p, "write the adapted primitive (JSON) here (required)")
    p.set_defaults(handler=_adapt)

    p = sub.add_parser("show", help="summarise a primitive; --out plots both arms' paths to a PNG")
    p.add_argument("primitive", type=Path, help="a primitive file")
    add_output_options(p, "write the plot (PNG) here")
    p.set_defaults(handler=_show)
