"""`binomap conformance` and `binomap robots`: CI runs the conformance suite for both built-in robots."""

from __future__ import annotations

import argparse

import pytest

from binomap_core.errors import UnknownPluginError
from binomap_core.runtime.cli import robot_cmds


def _parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    robot_cmds.add_parsers(parser.add_subparsers())
    return parser.parse_args(list(argv))


@pytest.mark.parametrize("name", ["dual_panda", "dual_xarm6"])
def test_conformance_suite_passes_for_builtin_robot(name: str) -> None:
    args = _parse("conformance", name)
    result = args.handler(args)
    assert result.exit_code == 0, result.text
    assert result.data == {"robot": name, "passed": True, "pytest_exit_code": 0}


def test_conformance_unknown_robot_lists_available_names() -> None:
    args = _parse("conformance", "dual_pandaa")
    with pytest.raises(UnknownPluginError) as info:
        args.handler(args)
    message = str(info.value)
    assert "\n" not in message and "dual_panda" in message and "dual_xarm6" in message


def test_robots_lists_limits_and_workspaces() -> None:
    args = _parse("robots", "--json")
    data = args.handler(args).data
    names = [r["name"] for r in data["robots"]]
    assert names == ["dual_panda", "dual_xarm6"]
    xarm = data["robots"][1]
    assert xarm["task_axis_order"] == "+y -x +z"
    assert len(xarm["arms"]["left"]["max_jerk_rad_s3"]) == 6
