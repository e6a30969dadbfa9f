"""``binomap execute``: a primitive adapted to a scene's object, run and judged in physics; the same
primitive file on both robots (cross-embodiment). Success rates are never asserted here."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from binomap_core import plugins
from binomap_core.io import save_model
from binomap_core.nominal.model import TrialPlacement
from binomap_core.objects import get_category
from binomap_core.runtime.cli.main import main
from binomap_skills.wrapping.pairs import BALL_CARRY_XY_M
from tests.test_bench_support import fixture_primitive, scene_file

MOVED = TrialPlacement(0.015, -0.01, 0.0)


@pytest.fixture(scope="session")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("execute")
    primitive = tmp / "primitive.json"
    save_model(fixture_primitive(), primitive)
    return {"primitive": primitive, "scene": scene_file(tmp, MOVED), "small": scene_file(tmp, MOVED, "small")}


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, dict[str, Any]]:
    code = main(["execute", *args, "--json"])
    out = capsys.readouterr().out
    return code, json.loads(out) if code == 0 else {}


@pytest.fixture(scope="session")
def on_both_robots(files: dict[str, Path]) -> dict[str, dict[str, Any]]:
    """One run per robot of the same primitive file; the dual_panda run also writes a video."""
    out = {}
    for robot in ("dual_panda", "dual_xarm6"):
        path = files["primitive"].with_name(f"run-{robot}.json")
        video = ["--video", str(path.with_suffix(".mp4"))] if robot == "dual_panda" else []
        args = [str(files["primitive"]), "--scene", str(files["scene"]), "--robot", robot, *video]
        assert main(["execute", *args, "--out", str(path), "--force"]) == 0
        out[robot] = json.loads(path.read_text())
    return out


def test_execute_reports_the_outcome_and_the_link_frame_poses(
    on_both_robots: dict[str, dict[str, Any]],
) -> None:
    data = on_both_robots["dual_panda"]
    assert data["skill"] == "wrapping" and data["robot"] == "dual_panda"
    assert isinstance(data["success"], bool)
    assert data["success"] == (data["failure_reason"] == "")
    # The object starts where the scene puts it, in the robot's world (task-frame origin + placement).
    origin = plugins.get("robot", "dual_panda").task_to_world()[:3, 3]
    x, y, z = data["initial_object_pose"]["position"]
    assert abs(x - origin[0] - MOVED.x) < 5e-3 and abs(y - origin[1] - MOVED.y) < 5e-3
    assert abs(z - origin[2]) < 5e-3  # the link origin is the footprint centre on the table
    # Stage 3 saw the displacement of the object from o_base.
    assert abs(data["adapt"]["dx_m"] - MOVED.x) < 3e-3 and abs(data["adapt"]["dy_m"] - MOVED.y) < 3e-3


def test_a_primitive_adapted_to_a_moved_object_succeeds_on_dual_panda(
    on_both_robots: dict[str, dict[str, Any]],
) -> None:
    # The fixture works at the origin; stage 3 moves it by the perceived (dx, dy) and physics judges.
    data = on_both_robots["dual_panda"]
    assert data["success"], data["failure_reason"]
    moved = np.subtract(data["final_object_pose"]["position"], data["initial_object_pose"]["position"])
    assert np.linalg.norm(moved[:2] - BALL_CARRY_XY_M) < 0.02  # the ball was carried to its target


def test_the_same_primitive_file_runs_on_both_robots(on_both_robots: dict[str, dict[str, Any]]) -> None:
    panda, xarm = on_both_robots["dual_panda"], on_both_robots["dual_xarm6"]
    assert xarm["robot"] == "dual_xarm6"
    # Adaptation happens in the task frame: identical for both embodiments; only the adapter maps it.
    assert panda["adapt"] == xarm["adapt"]
    assert panda["placement"] == xarm["placement"]
    # The object started at the same task-frame pose in two different worlds.
    for data, robot in ((panda, "dual_panda"), (xarm, "dual_xarm6")):
        T = plugins.get("robot", robot).task_to_world()
        local = T[:3, :3].T @ (data["initial_object_pose"]["position"] - T[:3, 3])
        assert abs(local[0] - MOVED.x) < 5e-3 and abs(local[1] - MOVED.y) < 5e-3


def test_category_adaptation_applies_to_a_smaller_instance(
    files: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    code, data = _run([str(files["primitive"]), "--scene", str(files["small"])], capsys)
    assert code == 0
    expected = 2 * (get_category("ball").instances["small"]["radius"] - get_category("ball").base["radius"])
    assert abs(data["adapt"]["delta_size_m"] - expected) < 5e-3
    assert data["adapt"]["height_ratio"] < 1.0


def test_execute_writes_a_video(on_both_robots: dict[str, dict[str, Any]]) -> None:
    video = Path(on_both_robots["dual_panda"]["video"])
    assert video.stat().st_size > 1000 and video.read_bytes()[4:8] == b"ftyp"
    assert on_both_robots["dual_xarm6"]["video"] is None


def test_execute_refuses_bad_input_with_exit_2(
    files: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["execute", str(tmp_path / "missing.json"), "--scene", str(files["scene"])]) == 2
    assert main(["execute", str(files["primitive"]), "--scene", str(files["scene"]), "--object", "cup"]) == 2
    assert "no object 'cup'" in capsys.readouterr().err
    assert (
        main(["execute", str(files["primitive"]), "--scene", str(files["scene"]), "--robot", "dual_ur5"]) == 2
    )
    assert "dual_ur5" in capsys.readouterr().err


def test_execute_with_geometric_perception_sees_the_same_placement(
    files: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    code, data = _run(
        [str(files["primitive"]), "--scene", str(files["scene"]), "--perception", "geometric"], capsys
    )
    assert code == 0
    assert abs(data["adapt"]["dx_m"] - MOVED.x) < 5e-3 and abs(data["adapt"]["dy_m"] - MOVED.y) < 5e-3
