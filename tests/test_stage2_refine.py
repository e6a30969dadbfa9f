"""Stage 2 smoothing: accuracy against the noise-free truth, Eq. 2, stable ends, ablation switches."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from binomap_core.models import PoseTrajectory
from binomap_core.stages.refine import RefineSettings, estimate_noise, fit_plane, refine
from binomap_core.stages.trajectories import CoarseTrajectory

from .test_stage1_extract import coarse120, demo120, errors_against  # noqa: F401  (session fixtures)


def _coarse(traj: PoseTrajectory, right: PoseTrajectory | None = None) -> CoarseTrajectory:
    n = len(traj)
    return CoarseTrajectory(
        fps=30.0,
        frame_times=traj.times,
        left=traj,
        right=right,
        left_valid=[True] * n,
        right_valid=[right is not None] * n,
        t_s=float(traj.times[0]),
        t_e=float(traj.times[-1]),
    )


def _noisy_arc(n: int = 150, sigma: float = 0.004, seed: int = 0) -> tuple[PoseTrajectory, PoseTrajectory]:
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 30.0
    a = np.linspace(0.0, np.pi / 2, n)
    truth_pos = np.stack([0.2 * np.cos(a), 0.2 * np.sin(a), 0.1 + 0.05 * a], axis=1)
    truth_rot = Rotation.from_rotvec(np.outer(a, [0.0, 0.0, 1.0]))
    noisy_rot = Rotation.from_rotvec(rng.normal(0.0, np.deg2rad(8.0), (n, 3))) * truth_rot
    truth = PoseTrajectory(times=t, positions=truth_pos, quaternions=truth_rot.as_quat())
    noisy = PoseTrajectory(
        times=t, positions=truth_pos + rng.normal(0.0, sigma, (n, 3)), quaternions=noisy_rot.as_quat()
    )
    return truth, noisy


def test_synthetic_demo_meets_the_accuracy_targets(demo120, coarse120: CoarseTrajectory) -> None:  # noqa: F811
    refined = refine(coarse120).refined
    for arm in ("left", "right"):
        raw_pos, raw_ang = errors_against(demo120.truth[arm], coarse120.arm(arm))
        pos, ang = errors_against(demo120.truth[arm], refined.arm(arm))  # type: ignore[arg-type]
        assert pos <= 0.003 and ang <= 5.0, (arm, pos, ang)
        assert pos < raw_pos and ang < raw_ang


def test_plane_fit_is_eq2() -> None:
    rng = np.random.default_rng(1)
    normal = np.array([1.0, 2.0, 2.0]) / 3.0
    basis = np.linalg.svd(normal[None])[2][1:]
    points = rng.uniform(-1, 1, (50, 2)) @ basis + 0.4 * normal
    plane = fit_plane(points)
    assert abs(abs(plane.normal @ normal) - 1.0) < 1e-9
    assert np.allclose(points @ plane.normal + plane.offset, 0.0, atol=1e-9)
    assert plane.rms_residual_m < 1e-9


def test_noise_estimate_matches_white_noise() -> None:
    _, noisy = _noisy_arc(sigma=0.003)
    assert estimate_noise(noisy.positions) == pytest.approx(0.003, rel=0.25)


def test_smoothing_reduces_error_and_ends_are_stable() -> None:
    truth, noisy = _noisy_arc(sigma=0.004)
    result = refine(_coarse(noisy))
    out = result.refined.left
    assert out is not None
    pos, ang = errors_against(truth, out)
    assert pos < 0.002 and ang < 5.0  # raw: 4 mm and about 14 deg
    # no blip at the ends: the first and last refined points are close to the truth
    assert np.linalg.norm(out.positions[0] - truth.positions[0]) < 0.005
    assert np.linalg.norm(out.positions[-1] - truth.positions[-1]) < 0.005
    rep = result.reports["left"]
    assert rep.end_deviation_m < 0.01 and rep.max_position_step_m < 0.01
    assert len(rep.anchor_times_s) == 5


def test_position_spikes_are_rejected() -> None:
    truth, noisy = _noisy_arc(sigma=0.002)
    spiky = noisy.positions.copy()
    spiky[[20, 70, 71]] += [0.0, 0.0, 0.06]
    traj = PoseTrajectory(times=noisy.times, positions=spiky, quaternions=noisy.quaternions)
    result = refine(_coarse(traj))
    assert result.reports["left"].rejected_spikes >= 3
    pos, _ = errors_against(truth, result.refined.left)  # type: ignore[arg-type]
    assert pos < 0.002


def test_ablation_switches_keep_the_raw_data() -> None:
    _, noisy = _noisy_arc()
    raw = refine(_coarse(noisy), RefineSettings(smooth_points=False, smooth_pose=False)).refined.left
    assert raw is not None
    assert np.allclose(raw.positions, noisy.positions)
    assert np.allclose(np.abs(np.sum(raw.quaternions * noisy.quaternions, axis=1)), 1.0)
    smooth = refine(_coarse(noisy)).refined.left
    assert smooth is not None and not np.allclose(smooth.positions, noisy.positions, atol=1e-3)


def test_both_arms_on_one_timeline_and_single_arm() -> None:
    _, a = _noisy_arc(seed=1)
    _, b = _noisy_arc(seed=2)
    later = PoseTrajectory(times=b.times[10:], positions=b.positions[10:], quaternions=b.quaternions[10:])
    coarse = CoarseTrajectory(
        fps=30.0,
        frame_times=a.times,
        left=a,
        right=later,
        left_valid=[True] * len(a),
        right_valid=[False] * 10 + [True] * (len(a) - 10),
        t_s=float(a.times[0]),
        t_e=float(a.times[-1]),
    )
    refined = refine(coarse).refined
    assert refined.left is not None and refined.right is not None
    assert np.array_equal(refined.left.times, refined.right.times)
    assert np.allclose(np.diff(refined.times), 1.0 / 30.0)
    # before its first valid sample the right arm holds its first refined pose
    assert np.allclose(refined.right.positions[:10], refined.right.positions[10])
    single = refine(_coarse(a)).refined
    assert single.right is None and single.left is not None


def _opening_arc(n: int = 180, sigma: float = 0.001, seed: int = 3) -> tuple[PoseTrajectory, PoseTrajectory]:
    """A hand that turns in its x-z plane, opens 3 cm sideways (y), closes and turns again."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 30.0
    a = np.linspace(0.0, np.pi, n)
    phase = np.clip(3.0 * a / np.pi - 1.0, 0.0, 1.0)  # 0 -> 1 over the middle third of the turn
    y = 0.03 * 0.5 * (1.0 - np.cos(2.0 * np.pi * phase))
    truth_pos = np.stack([0.1 * np.cos(a), 0.12 + y, 0.1 + 0.05 * np.sin(a)], axis=1)
    quats = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    truth = PoseTrajectory(times=t, positions=truth_pos, quaternions=quats)
    noisy = PoseTrajectory(times=t, positions=truth_pos + rng.normal(0.0, sigma, (n, 3)), quaternions=quats)
    return truth, noisy


def test_a_path_that_leaves_its_plane_is_not_flattened() -> None:
    truth, noisy = _opening_arc()
    result = refine(_coarse(noisy))
    rep = result.reports["left"]
    assert not rep.projected and rep.plane_rms_m > 5.0 * rep.noise_m
    pos, _ = errors_against(truth, result.refined.left)  # type: ignore[arg-type]
    assert pos < 0.002
    flattened = refine(_coarse(noisy), RefineSettings(planar_noise_ratio=1e3))
    assert flattened.reports["left"].projected
    flat_pos, _ = errors_against(truth, flattened.refined.left)  # type: ignore[arg-type]
    assert flat_pos > 2.0 * pos  # Eq. 2's projection removes the opening


def test_a_noisy_planar_path_is_projected() -> None:
    _, noisy = _noisy_arc(sigma=0.004)
    assert refine(_coarse(noisy)).reports["left"].projected


def test_level_grip_gives_both_hands_their_mean_height() -> None:
    _, left = _noisy_arc(seed=4)
    _, right = _noisy_arc(seed=5)
    raised = left.with_positions(left.positions + np.array([0.0, 0.0, 0.006]))  # the left hand 6 mm higher
    coarse = _coarse(raised, right)
    free = refine(coarse)
    level = refine(coarse, RefineSettings(level_grip=True))
    a, b = free.refined.left, free.refined.right
    la, lb = level.refined.left, level.refined.right
    assert a is not None and b is not None and la is not None and lb is not None
    assert np.abs(a.positions[:, 2] - b.positions[:, 2]).max() > 0.004
    assert np.array_equal(la.positions[:, 2], lb.positions[:, 2])
    assert np.allclose(la.positions[:, 2], 0.5 * (a.positions[:, 2] + b.positions[:, 2]))
    # only the heights change, and the report says by how much
    assert np.array_equal(la.positions[:, :2], a.positions[:, :2])
    assert np.array_equal(la.quaternions, a.quaternions)
    change = np.abs(la.positions[:, 2] - a.positions[:, 2]).max()
    assert level.reports["left"].levelled_m == pytest.approx(change) and change > 0.002
    assert free.reports["left"].levelled_m == 0.0
    # the smoothing before the grip rule is kept: the demonstrated path, as without the rule
    assert free.smoothed is free.refined and level.smoothed is not level.refined
    assert level.smoothed.left is not None and free.smoothed.left is not None
    assert np.array_equal(level.smoothed.left.positions, free.smoothed.left.positions)
    # a single arm has nothing to level against
    single = refine(_coarse(raised), RefineSettings(level_grip=True))
    assert single.reports["left"].levelled_m == 0.0


def test_face_grip_turns_each_hand_to_face_the_other_along_the_line() -> None:
    _, left = _noisy_arc(seed=6)
    _, right = _noisy_arc(seed=7)
    right = right.with_positions(right.positions + np.array([0.0, -0.15, 0.0]))  # 15 cm apart along y
    coarse = _coarse(left, right)
    free = refine(coarse)
    faced = refine(coarse, RefineSettings(face_grip=True))
    assert faced.smoothed is not faced.refined
    unit = faced.refined.right.positions[0] - faced.refined.left.positions[0]  # type: ignore[union-attr]
    unit /= np.linalg.norm(unit)
    for arm, target in (("left", unit), ("right", -unit)):
        before, after = free.refined.arm(arm), faced.refined.arm(arm)
        assert before is not None and after is not None
        assert np.array_equal(after.positions, before.positions)  # only the orientations change
        frame = after.rotations()[0].as_matrix()
        assert np.max(np.abs(frame.T @ target)) == pytest.approx(1.0, abs=1e-9)  # one hand axis on the line
        # one constant turn in the hand frame: R_after(t) = R_before(t) C for every t
        c = before.rotations().inv() * after.rotations()
        assert np.allclose((c[0].inv() * c).magnitude(), 0.0, atol=1e-9)
        assert faced.reports[arm].faced_deg == pytest.approx(np.degrees(c[0].magnitude()))
        assert faced.reports[arm].faced_deg > 0.5 and free.reports[arm].faced_deg == 0.0
