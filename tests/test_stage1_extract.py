"""Stage 1 on synthetic demos: Algorithm 1, continuity assignment, depth lifting, window detection."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from binomap_core.demo.loader import load_demo
from binomap_core.errors import InputError
from binomap_core.io import load_model
from binomap_core.models import PoseTrajectory
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.demo_builder import SceneNoise, SyntheticDemo, build_demo
from binomap_core.runtime.demo_object import extract_demo, segment_demo_object
from binomap_core.stages.extract import ExtractSettings, extract
from binomap_core.stages.hand_pose import canonical_hand_joints, contact_point, hand_rotation
from binomap_core.stages.trajectories import CoarseTrajectory


def errors_against(truth: PoseTrajectory, traj: PoseTrajectory) -> tuple[float, float]:
    """Position RMSE [m] and orientation RMSE [deg] of ``traj`` at its times against ``truth``."""
    idx = np.searchsorted(truth.times, traj.times - 1e-9)
    pos = np.linalg.norm(traj.positions - truth.positions[idx], axis=1)
    ang = (traj.rotations() * truth.rotations()[idx].inv()).magnitude()
    return float(np.sqrt(np.mean(pos**2))), float(np.rad2deg(np.sqrt(np.mean(ang**2))))


@pytest.fixture(scope="session")
def demo120(tmp_path_factory: pytest.TempPathFactory) -> SyntheticDemo:
    return build_demo(tmp_path_factory.mktemp("stage1") / "ball", n_frames=120, seed=1)


@pytest.fixture(scope="session")
def coarse120(demo120: SyntheticDemo) -> CoarseTrajectory:
    return extract(load_demo(demo120.folder))


@pytest.mark.parametrize("left", [False, True])
def test_algorithm1_recovers_the_hand_frame(left: bool) -> None:
    rot = Rotation.from_rotvec([0.3, -1.1, 0.7]).as_matrix()
    joints = canonical_hand_joints(rot, np.array([0.1, 0.2, 0.3]), left, scale=0.9)
    frame = hand_rotation(joints, left)
    assert np.allclose(frame, rot, atol=1e-5)
    assert np.linalg.det(frame) == pytest.approx(1.0, abs=1e-5)
    assert np.allclose(contact_point(joints), [0.1, 0.2, 0.3])
    # the wrong handedness gives the half-turn flip the pitfalls warn about
    wrong = Rotation.from_matrix(hand_rotation(joints, not left).T @ rot).magnitude()
    assert np.rad2deg(wrong) == pytest.approx(180.0, abs=0.1)


def test_algorithm1_is_scale_free() -> None:
    rot = Rotation.from_rotvec([0.5, 0.2, -0.4]).as_matrix()
    joints = canonical_hand_joints(rot, np.zeros(3), False)
    assert np.allclose(hand_rotation(3.7 * joints + 5.0, False), hand_rotation(joints, False), atol=1e-6)


def test_extract_tracks_both_hands_despite_swaps(demo120: SyntheticDemo, coarse120: CoarseTrajectory) -> None:
    assert coarse120.relabelled == 20  # the tracker swapped both labels in 10 frames
    for arm in ("left", "right"):
        traj = coarse120.arm(arm)  # type: ignore[arg-type]
        assert traj is not None
        pos_rmse, ang_rmse = errors_against(demo120.truth[arm], traj)  # type: ignore[index]
        assert pos_rmse < 0.008 and ang_rmse < 10.0
        assert np.allclose(np.linalg.det(traj.rotations().as_matrix()), 1.0)
    assert coarse120.t_s == pytest.approx(demo120.t_s / 30.0)
    assert coarse120.t_e == pytest.approx(demo120.t_e / 30.0)


def test_depth_outlier_frames_are_rejected(coarse120: CoarseTrajectory) -> None:
    rejected = coarse120.rejections["left.workspace"] + coarse120.rejections["right.workspace"]
    assert rejected >= 2  # the wall-depth frames inside the window are dropped, not kept as spikes
    for arm in ("left", "right"):
        traj = coarse120.arm(arm)  # type: ignore[arg-type]
        assert traj is not None and np.abs(traj.positions).max() < 0.5


def test_without_map_points_the_non_metric_3d_is_far_off(demo120: SyntheticDemo) -> None:
    coarse = extract(load_demo(demo120.folder), ExtractSettings(map_points=False))
    assert coarse.left is not None
    pos_rmse, _ = errors_against(demo120.truth["left"], coarse.left)
    assert pos_rmse > 0.1


def test_window_detected_from_object_distance(tmp_path: Path) -> None:
    demo = build_demo(tmp_path / "nowin", n_frames=60, seed=2, with_window=False)
    # the synthetic hands hold 8 mm off the ball and approach slowly: 15 mm separates contact
    coarse, seen = extract_demo(load_demo(demo.folder), ExtractSettings(contact_distance_m=0.015))
    assert coarse.object_cloud is not None and len(coarse.object_cloud) > 100
    assert abs(coarse.t_s * 30.0 - demo.t_s) <= 3 and abs(coarse.t_e * 30.0 - demo.t_e) <= 3
    assert seen.view.index == round(coarse.t_s * 30.0)  # o_base is segmented at the detected t_s
    with pytest.raises(InputError, match="no object cloud"):
        extract(load_demo(demo.folder))  # stage 1 alone reads no object: the window must be given


def test_segmented_cloud_lies_on_the_ball_without_the_hands(demo120: SyntheticDemo) -> None:
    seen = segment_demo_object(load_demo(demo120.folder), demo120.t_s)
    radius = np.linalg.norm(seen.cloud - [0.0, 0.0, 0.06], axis=1)
    assert np.median(np.abs(radius - 0.06)) < 0.003 and np.abs(radius - 0.06).max() < 0.01
    assert not (seen.mask & seen.view.occluded).any()  # the hands' pixels are left out
    assert (seen.mask & demo120.ball_mask).sum() >= 0.7 * demo120.ball_mask.sum()


def test_single_arm_demo(demo120: SyntheticDemo, tmp_path: Path) -> None:
    folder = tmp_path / "single"
    shutil.copytree(demo120.folder, folder)
    hands = json.loads((folder / "hands.json").read_text())
    for frame in hands["frames"]:  # keep the right hand only (right of the image), whatever its label
        frame[:] = [max(frame, key=lambda h: h["joints_2d"][0][0])]
    (folder / "hands.json").write_text(json.dumps(hands))
    meta = json.loads((folder / "demo.json").read_text())
    meta["active_hands"] = ["right"]
    (folder / "demo.json").write_text(json.dumps(meta))
    coarse = extract(load_demo(folder))
    assert coarse.left is None and coarse.right is not None
    assert not any(coarse.left_valid)


def test_noise_free_extraction_is_exact(tmp_path: Path) -> None:
    demo = build_demo(tmp_path / "clean", n_frames=40, noise=SceneNoise(0, 0, 0, 0, 0, 0, 1.0), seed=0)
    coarse = extract(load_demo(demo.folder))
    assert coarse.right is not None
    pos_rmse, ang_rmse = errors_against(demo.truth["right"], coarse.right)
    assert pos_rmse < 0.002 and ang_rmse < 0.01


def test_cli_extract_writes_a_coarse_file(demo120: SyntheticDemo, tmp_path: Path) -> None:
    out = tmp_path / "coarse.json"
    assert main(["extract", str(demo120.folder), "--out", str(out)]) == 0
    coarse = load_model(CoarseTrajectory, out)
    assert coarse.left is not None and coarse.right is not None
    assert main(["validate", str(out)]) == 0
