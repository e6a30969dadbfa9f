"""The real recorded CSV clips import, and stage 2 smooths them within the targets, without end blips."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from binomap_core.errors import InputError
from binomap_core.io import load_model
from binomap_core.runtime.cli.main import main
from binomap_core.stages.real_import import import_trajectory_csv
from binomap_core.stages.refine import refine
from binomap_core.stages.trajectories import CoarseTrajectory, RefinedTrajectory

REAL = Path(__file__).resolve().parents[2] / "shared" / "data" / "real_demos"
CLIPS = ["box_flip_mediapipe_wrist.csv", "box_rotation_mediapipe_wrist.csv"]


@pytest.mark.parametrize("clip", CLIPS)
def test_real_clip_imports_and_refines_within_targets(clip: str) -> None:
    coarse = import_trajectory_csv(REAL / clip)
    assert coarse.left is not None and coarse.right is not None
    assert np.all(np.abs(np.linalg.norm(coarse.left.quaternions, axis=1) - 1.0) < 1e-6)
    assert coarse.left.positions[:, 2].min() > 0.02  # wrists stay above the table top
    result = refine(coarse)
    for arm, rep in result.reports.items():
        assert rep.max_orientation_step_deg <= 3.0, (arm, rep)
        assert rep.max_position_step_m <= 0.010, (arm, rep)
        assert rep.end_deviation_m <= 0.020, (arm, rep)


def test_box_rotation_flips_and_mislabels_are_handled() -> None:
    coarse = import_trajectory_csv(REAL / "box_rotation_mediapipe_wrist.csv")
    assert sum(coarse.left_valid) <= 159  # invalid all-zero rows are missing, not poses
    assert coarse.rejections["left.missing"] == 182 - 159
    assert coarse.relabelled >= 140  # the left column is labelled "right" in 140 frames
    for arm in ("left", "right"):
        traj = coarse.arm(arm)  # type: ignore[arg-type]
        assert traj is not None
        rots = traj.rotations()
        steps = np.rad2deg((rots[1:] * rots[:-1].inv()).magnitude())
        assert np.median(steps) < 20.0


def test_cli_import_and_refine(tmp_path: Path) -> None:
    coarse_path, refined_path, report_path = tmp_path / "c.json", tmp_path / "r.json", tmp_path / "rep.json"
    assert main(["import-trajectory", str(REAL / CLIPS[1]), "--out", str(coarse_path)]) == 0
    assert load_model(CoarseTrajectory, coarse_path).tracked_point == "wrist"
    args = ["refine", str(coarse_path), "--out", str(refined_path), "--report", str(report_path)]
    assert main(args) == 0
    refined = load_model(RefinedTrajectory, refined_path)
    assert refined.left is not None and np.array_equal(refined.left.times, refined.times)
    report = json.loads(report_path.read_text())
    assert set(report["arms"]) == {"left", "right"}
    assert report["arms"]["left"]["max_orientation_step_deg"] <= 3.0
    assert report["timings_s"]["stage2"] > 0.0
    assert refined_path.with_suffix(".png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(args) == 2  # never overwrite without --force
    assert main([*args, "--force"]) == 0


def test_malformed_csv_names_the_line(tmp_path: Path) -> None:
    lines = (REAL / CLIPS[0]).read_text().splitlines()
    lines[5] = lines[5].replace(",", ";", 3)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as err:
        import_trajectory_csv(bad)
    assert err.value.line == 6 and err.value.path == str(bad)
