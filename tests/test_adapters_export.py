"""JointTrajectory export (CSV, ROS 2 JSON) through `binomap export-trajectory`."""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np
import pytest

from binomap_adapters.export import to_ros2
from binomap_core.errors import OutputExistsError
from binomap_core.io import save_model
from binomap_core.models import ArmJoints, JointTrajectory
from binomap_core.runtime.cli import robot_cmds
from binomap_core.runtime.cli.common import emit


def _trajectory() -> JointTrajectory:
    t = np.array([0.0, 0.5, 1.25])
    arm = {
        a: ArmJoints(
            joint_names=["j1", "j2"],
            positions=np.arange(6.0).reshape(3, 2) * k,
            velocities=np.ones((3, 2)),
            accelerations=np.zeros((3, 2)),
        )
        for a, k in (("left", 1.0), ("right", -1.0))
    }
    return JointTrajectory(times=t, arms=arm, robot="dual_panda")


def _run(*argv: str) -> None:
    parser = argparse.ArgumentParser()
    robot_cmds.add_parsers(parser.add_subparsers())
    args = parser.parse_args(list(argv))
    emit(args.handler(args), args)


def test_csv_and_ros2_exports(tmp_path: Path) -> None:
    src = tmp_path / "traj.json"
    save_model(_trajectory(), src)
    _run("export-trajectory", str(src), "--format", "csv", "--out", str(tmp_path / "t.csv"))
    rows = list(csv.reader((tmp_path / "t.csv").open()))
    assert rows[0][:3] == ["time_s", "pos:left/j1", "pos:left/j2"]
    assert [float(v) for v in rows[3][:5]] == [1.25, 4.0, 5.0, -4.0, -5.0]
    _run("export-trajectory", str(src), "--format", "ros2", "--out", str(tmp_path / "t.json"))
    msg = json.loads((tmp_path / "t.json").read_text())
    assert msg["joint_names"] == ["left/j1", "left/j2", "right/j1", "right/j2"]
    assert msg["points"][2]["time_from_start"] == {"sec": 1, "nanosec": 250_000_000}
    assert msg["points"][2]["positions"] == [4.0, 5.0, -4.0, -5.0]
    with pytest.raises(OutputExistsError):
        _run("export-trajectory", str(src), "--format", "ros2", "--out", str(tmp_path / "t.json"))


def test_ros2_time_is_relative_to_first_sample() -> None:
    traj = _trajectory().model_copy(update={"times": np.array([10.0, 10.5, 11.25])})
    assert to_ros2(traj)["points"][0]["time_from_start"] == {"sec": 0, "nanosec": 0}
