"""Subcommands about robots: ``robots``, ``conformance`` and ``export-trajectory``."""

from __future__ import annotations

import argparse
import os
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from binomap_core import plugins
from binomap_core.io import load_model
from binomap_core.models import ARMS, JointTrajectory
from binomap_core.runtime.cli.common import CommandResult, add_output_options

CONFORMANCE_PLUGIN = "binomap_adapters.conformance.pytest_plugin"


def _robot_row(name: str) -> dict[str, Any]:
    emb = plugins.get("robot", name).embodiment
    arms = {}
    for arm in ARMS:
        spec = emb.arms[arm]
        arms[arm] = {
            "joints": list(spec.joint_names),
            "lower_rad": spec.lower.tolist(),
            "upper_rad": spec.upper.tolist(),
            "max_velocity_rad_s": spec.max_velocity.tolist(),
            "max_acceleration_rad_s2": spec.max_acceleration.tolist(),
            "max_jerk_rad_s3": spec.max_jerk.tolist(),
            "tcp_offset_m": spec.tcp_offset[:3, 3].tolist(),
            "workspace_task_m": {
                "lower": emb.workspaces[arm].lower.tolist(),
                "upper": emb.workspaces[arm].upper.tolist(),
            },
            "base_position_m": emb.base_poses[arm].position.tolist(),
        }
    return {
        "name": name,
        "table_top_m": emb.table.top_height_m,
        "task_axis_order": emb.task_frame.axis_order,
        "task_origin_world_m": emb.task_frame.T_world_task[:3, 3].tolist(),
        "arms": arms,
    }


def _robots(args: argparse.Namespace) -> CommandResult:
    rows = [_robot_row(name) for name in plugins.registry("robot").names()]
    lines = []
    for r in rows:
        left = r["arms"]["left"]
        lines.append(
            f"{r['name']:<12} {len(left['joints'])} joints/arm, table top {r['table_top_m']:.2f} m, "
            f"task axes {r['task_axis_order']}, workspace left "
            f"{[round(v, 2) for v in left['workspace_task_m']['lower']]}..{[round(v, 2) for v in left['workspace_task_m']['upper']]} m"
        )
    return CommandResult({"robots": rows}, "\n".join(lines) or "no robots")


def _plugin_autoloaded() -> bool:
    # pytest loads ``pytest11`` entry points itself; naming the module again with -p would
    # register it twice.
    if os.environ.get("PYTEST_DISABLE_PLUGIN_AUTOLOAD"):
        return False
    return any(ep.value == CONFORMANCE_PLUGIN for ep in entry_points(group="pytest11"))


def _conformance(args: argparse.Namespace) -> CommandResult:
    import pytest

    from binomap_adapters.conformance.pytest_plugin import OPTION, SUITE

    plugins.get("robot", args.name)  # an unknown name raises with the available ones
    pytest_args = [str(SUITE), OPTION, args.name, "-p", "no:cacheprovider", "-q"]
    if not _plugin_autoloaded():
        pytest_args += ["-p", CONFORMANCE_PLUGIN]
    pytest_args += list(args.pytest_args or [])
    code = int(pytest.main(pytest_args))
    return CommandResult(
        {"robot": args.name, "passed": code == 0, "pytest_exit_code": code},
        f"conformance {args.name}: {'passed' if code == 0 else f'FAILED (pytest exit code {code})'}",
        exit_code=code,
    )


def _export(args: argparse.Namespace) -> CommandResult:
    from binomap_adapters.export import export_trajectory

    traj = load_model(JointTrajectory, args.trajectory)

    def write(out: Path, force: bool) -> None:
        export_trajectory(traj, out, args.format, force=force)

    return CommandResult(
        {
            "input": str(args.trajectory),
            "format": args.format,
            "out": str(args.out),
            "samples": len(traj.times),
        },
        f"{args.out}: {len(traj.times)} samples as {args.format}",
        write_out=write,
        files=[str(args.out)],
    )


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``robots``, ``conformance`` and ``export-trajectory``."""
    p = sub.add_parser("robots", help="list the registered robot embodiments with limits and workspaces")
    add_output_options(p)
    p.set_defaults(handler=_robots)

    p = sub.add_parser("conformance", help="run the adapter conformance suite (pytest) against a robot")
    p.add_argument("name", help="registered robot name (see 'binomap robots')")
    p.add_argument("pytest_args", nargs=argparse.REMAINDER, help="extra pytest arguments")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON on stdout")
    p.set_defaults(handler=_conformance)

    p = sub.add_parser("export-trajectory", help="export a joint_trajectory file as CSV or ROS 2 JSON")
    p.add_argument("trajectory", type=Path, help="a joint_trajectory JSON file")
    p.add_argument("--format", choices=("csv", "ros2"), required=True)
    p.add_argument("--out", type=Path, required=True, help="output file")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.set_defaults(handler=_export)
