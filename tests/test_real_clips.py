"""Real clips with gaps, flips, swapped hands and one idle hand: the shared clips meet the step
targets, and hostile variants built from them are cleaned with the expected counts."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from binomap_core.errors import InputError
from binomap_core.models import Arm
from binomap_core.runtime.cli.main import main
from binomap_core.stages.arm_use import select_arms
from binomap_core.stages.filters import HALF_TURNS
from binomap_core.stages.real_import import ARM_COLUMNS, ImportSettings, import_trajectory_csv
from binomap_core.stages.refine import refine
from binomap_core.stages.tally import ArmTally, arm_tally
from binomap_core.stages.trajectories import CoarseTrajectory

REAL = Path(__file__).resolve().parents[2] / "shared" / "data" / "real_demos"
BASE_CLIP = REAL / "box_flip_mediapipe_wrist.csv"
pytestmark = pytest.mark.skipif(not BASE_CLIP.exists(), reason="the shared real clips are not available")

MAX_ORIENTATION_STEP_DEG, MAX_POSITION_STEP_M, MAX_END_DEVIATION_M = 3.0, 0.010, 0.020
CLIP_ARMS = [
    ("box_flip_mediapipe_wrist.csv", "left"),
    ("box_flip_mediapipe_wrist.csv", "right"),
    ("box_rotation_mediapipe_wrist.csv", "left"),
    ("box_rotation_mediapipe_wrist.csv", "right"),
    ("box_flip_mediapipe_midpoint.csv", "left"),
    ("one_hand_mediapipe_wrist.csv", "left"),
]
FAST_LEFT = "box_flip_mediapipe_midpoint.csv-left"
"""This clip's left hand really moves 10.0-10.7 mm per frame for five consecutive detected frames
(0.8 mm noise): a faithful refinement keeps that speed, over the 10 mm step target."""


def _columns(arm: Arm) -> slice:
    start = 1 + (0 if arm == "left" else len(ARM_COLUMNS))
    return slice(start, start + len(ARM_COLUMNS))


@pytest.fixture(scope="module")
def table() -> np.ndarray:
    """The base clip's rows (ts_ms, then 10 columns per hand)."""
    return np.loadtxt(BASE_CLIP, delimiter=",", skiprows=1)


@pytest.fixture(scope="module")
def base() -> CoarseTrajectory:
    return import_trajectory_csv(BASE_CLIP)


def _write(tmp_path: Path, rows: np.ndarray) -> Path:
    path = tmp_path / "variant.csv"
    header = BASE_CLIP.read_text().splitlines()[0]
    np.savetxt(path, rows, delimiter=",", header=header, comments="", fmt="%.6f")
    return path


PAD = 6
"""Kept frames around a variant's run, wider than the import's medoid and median windows."""


def _kept_run(coarse: CoarseTrajectory, length: int, arms: tuple[Arm, ...], pad: int = PAD) -> int:
    """The first frame of a run of ``length`` frames that every arm in ``arms`` keeps, with
    ``pad`` kept frames on either side and at least 20 frames from either end."""
    kept = np.all([getattr(coarse, f"{arm}_valid") for arm in arms], axis=0)
    for s in range(20, len(kept) - length - 20):
        if kept[s - pad : s + length + pad].all():
            return s
    raise AssertionError(f"no kept run of {length} frames")


def _refine_meets_targets(coarse: CoarseTrajectory) -> None:
    for arm, rep in refine(coarse).reports.items():
        assert rep.max_orientation_step_deg <= MAX_ORIENTATION_STEP_DEG, (arm, rep)
        assert rep.max_position_step_m <= MAX_POSITION_STEP_M, (arm, rep)
        assert rep.end_deviation_m <= MAX_END_DEVIATION_M, (arm, rep)


def _variant(
    tmp_path: Path, table: np.ndarray, change: Callable[[np.ndarray], None]
) -> tuple[CoarseTrajectory, dict[Arm, ArmTally]]:
    rows = table.copy()
    change(rows)
    coarse = import_trajectory_csv(_write(tmp_path, rows))
    return coarse, {arm: arm_tally(coarse, arm) for arm in coarse.arms()}


def _same_poses(
    a: CoarseTrajectory, b: CoarseTrajectory, arm: Arm, except_frames: slice | None = None
) -> None:
    """``a`` and ``b`` hold the same poses for ``arm``, but for the frames ``except_frames``."""
    va, vb = np.array(getattr(a, f"{arm}_valid")), np.array(getattr(b, f"{arm}_valid"))
    if except_frames is not None:
        va[except_frames] = vb[except_frames] = False
    assert np.array_equal(va, vb)
    ta, tb = a.arm(arm), b.arm(arm)
    assert ta is not None and tb is not None
    ia, ib = np.isin(ta.times, a.frame_times[va]), np.isin(tb.times, b.frame_times[vb])
    np.testing.assert_allclose(ta.positions[ia], tb.positions[ib], atol=1e-9)
    angles = (ta.rotations()[np.flatnonzero(ia)] * tb.rotations()[np.flatnonzero(ib)].inv()).magnitude()
    assert angles.max() < 1e-6


@pytest.mark.parametrize(("clip", "arm"), CLIP_ARMS, ids=[f"{c}-{a}" for c, a in CLIP_ARMS])
def test_every_shared_clip_meets_the_step_targets(clip: str, arm: Arm) -> None:
    use = select_arms(import_trajectory_csv(REAL / clip), "auto", bimanual=None)
    rep = refine(use.coarse).reports[arm]
    assert rep.max_orientation_step_deg <= MAX_ORIENTATION_STEP_DEG, rep
    assert rep.end_deviation_m <= MAX_END_DEVIATION_M, rep
    if f"{clip}-{arm}" == FAST_LEFT:  # over the target only by the hand's own speed
        raw = use.coarse.arm(arm)
        assert raw is not None
        consecutive = np.isclose(np.diff(raw.times), 1.0 / use.coarse.fps, rtol=0.01)
        raw_step = np.linalg.norm(np.diff(raw.positions, axis=0), axis=1)[consecutive].max()
        assert MAX_POSITION_STEP_M < rep.max_position_step_m <= raw_step + 1e-4, (rep, raw_step)
    else:
        assert rep.max_position_step_m <= MAX_POSITION_STEP_M, rep


@pytest.mark.parametrize("clip", sorted({c for c, _ in CLIP_ARMS}))
def test_no_gap_longer_than_the_bridge_is_left_to_stage_2(clip: str) -> None:
    coarse = import_trajectory_csv(REAL / clip)
    max_gap = round(ImportSettings().max_gap_s * coarse.fps)
    for arm in coarse.arms():
        assert arm_tally(coarse, arm).longest_gap <= max_gap, arm


def test_the_midpoint_clips_lost_right_hand_is_reported_not_bridged() -> None:
    """Its reliable detections stop for 0.77 s in mid-clip; the longer stretch left spans 20 %."""
    coarse = import_trajectory_csv(REAL / "box_flip_mediapipe_midpoint.csv")
    assert arm_tally(coarse, "right").unbridged > 0
    use = select_arms(coarse, "auto", bimanual=None)
    assert use.coarse.arms() == ["left"] and set(use.idle) == {"right"}
    with pytest.raises(InputError, match="right hand is idle"):
        select_arms(coarse, "both", bimanual=None)


@pytest.mark.parametrize("clip", sorted({c for c, _ in CLIP_ARMS}))
def test_stale_and_recorder_filled_rows_are_never_poses(clip: str) -> None:
    rows = np.loadtxt(REAL / clip, delimiter=",", skiprows=1)
    coarse = import_trajectory_csv(REAL / clip)
    for arm in coarse.arms():
        block = rows[:, _columns(arm)]
        detected = (block[:, 0] == 1.0) & (block[:, 1] == 0.0)
        valid = np.array(getattr(coarse, f"{arm}_valid"))
        assert not np.any(valid & ~detected), arm
    if clip == "box_flip_mediapipe_midpoint.csv":  # the stale rows are there, and left out
        right = rows[:, _columns("right")]
        assert np.any((right[:, 0] == 0.0) & (np.abs(right[:, 3:6]).sum(axis=1) > 0.0))


def test_a_dropped_run_of_10_frames_is_bridged(
    tmp_path: Path, table: np.ndarray, base: CoarseTrajectory
) -> None:
    s = _kept_run(base, 10, ("left",))

    def drop(rows: np.ndarray) -> None:
        rows[s : s + 10, _columns("left")] = 0.0
        rows[s : s + 10, _columns("left").start + 2] = -1.0

    coarse, tally = _variant(tmp_path, table, drop)
    before = arm_tally(base, "left")
    assert tally["left"].frames_bridged == before.frames_bridged + 10
    assert tally["left"].longest_gap == max(before.longest_gap, 10)
    assert tally["left"].unbridged == before.unbridged == 0
    _same_poses(coarse, base, "left", slice(s, s + 10))
    _refine_meets_targets(coarse)


def test_a_gap_longer_than_the_bridge_is_reported_not_joined(
    tmp_path: Path, table: np.ndarray, base: CoarseTrajectory
) -> None:
    max_gap = round(ImportSettings().max_gap_s * base.fps)
    n = 60
    s = len(table) - n - 30  # a stretch of 30 tracked frames after the gap, fewer than before it

    def drop(rows: np.ndarray) -> None:
        rows[s : s + n, _columns("left")] = 0.0

    coarse, tally = _variant(tmp_path, table, drop)
    assert tally["left"].longest_gap <= max_gap
    assert tally["left"].unbridged > 0
    assert not any(coarse.left_valid[s:])  # the frames after the gap are not joined to the track
    assert coarse.rejections["left.unbridged"] == tally["left"].unbridged


@pytest.mark.parametrize("turn", [1, 2, 3], ids=["x", "y", "z"])
def test_a_half_turn_every_other_frame_is_undone(
    tmp_path: Path, table: np.ndarray, base: CoarseTrajectory, turn: int
) -> None:
    """Every other frame of the middle third turned half a turn about one hand axis."""
    cols = _columns("right")
    quat = slice(cols.start + 6, cols.start + 10)
    third = len(table) // 3
    turned = np.zeros(len(table), dtype=bool)
    turned[third : 2 * third : 2] = True
    turned &= table[:, cols.start] == 1.0

    def flip(rows: np.ndarray) -> None:
        rows[turned, quat] = (Rotation.from_quat(rows[turned, quat]) * HALF_TURNS[turn]).as_quat()

    coarse, tally = _variant(tmp_path, table, flip)
    base_turns = _turns(base, table, "right")
    kept = np.array(base.right_valid)
    expected = np.where(turned, base_turns ^ turn, base_turns)[kept]
    assert tally["right"].flips_fixed == int(np.count_nonzero(expected))
    assert tally["right"].flips_fixed >= int((turned & kept).sum())
    _same_poses(coarse, base, "right")
    _refine_meets_targets(coarse)


def test_a_half_turn_on_every_other_frame_of_the_whole_clip_is_continuous(
    tmp_path: Path, table: np.ndarray, base: CoarseTrajectory
) -> None:
    """With every other frame turned, continuity cannot tell which half is turned: the result is
    the base clip's orientations up to one half turn for the whole track, so just as smooth."""
    cols = _columns("right")
    quat = slice(cols.start + 6, cols.start + 10)
    turned = np.zeros(len(table), dtype=bool)
    turned[::2] = table[::2, cols.start] == 1.0

    def flip(rows: np.ndarray) -> None:
        rows[turned, quat] = (Rotation.from_quat(rows[turned, quat]) * HALF_TURNS[2]).as_quat()

    coarse, _ = _variant(tmp_path, table, flip)
    assert coarse.right_valid == base.right_valid
    assert coarse.right is not None and base.right is not None
    offsets = base.right.rotations().inv() * coarse.right.rotations()
    angles = [(offsets[0].inv() * offsets[i]).magnitude() for i in range(len(offsets))]
    assert max(angles) < 1e-6  # one common correction for the whole track
    assert offsets[0].magnitude() < 1e-6 or abs(offsets[0].magnitude() - np.pi) < 1e-6
    _refine_meets_targets(coarse)


def _turns(coarse: CoarseTrajectory, rows: np.ndarray, arm: Arm) -> np.ndarray:
    """(T,) the index into HALF_TURNS that the import applied to each kept frame of ``arm``."""
    valid = np.array(getattr(coarse, f"{arm}_valid"))
    traj = coarse.arm(arm)
    assert traj is not None
    recorded = Rotation.from_quat(rows[valid][:, _columns(arm)][:, 6:10])
    residual = np.stack([(recorded * h).inv() * traj.rotations() for h in HALF_TURNS], axis=1)
    angles = np.array([[r.magnitude() for r in row] for row in residual])
    out = np.zeros(len(valid), dtype=np.int64)
    out[valid] = np.argmin(angles, axis=1)
    return out


def test_a_quaternion_sign_flip_every_other_frame_changes_nothing(
    tmp_path: Path, table: np.ndarray, base: CoarseTrajectory
) -> None:
    cols = _columns("left")

    def negate(rows: np.ndarray) -> None:
        rows[::2, cols.start + 6 : cols.start + 10] *= -1.0

    coarse, tally = _variant(tmp_path, table, negate)
    assert tally["left"] == arm_tally(base, "left")
    _same_poses(coarse, base, "left")


def test_hands_swapped_for_20_frames_are_swapped_back(
    tmp_path: Path, table: np.ndarray, base: CoarseTrajectory
) -> None:
    s = _kept_run(base, 20, ("left", "right"), pad=1)

    def swap(rows: np.ndarray) -> None:
        left, right = rows[s : s + 20, _columns("left")].copy(), rows[s : s + 20, _columns("right")].copy()
        rows[s : s + 20, _columns("left")], rows[s : s + 20, _columns("right")] = right, left

    coarse, tally = _variant(tmp_path, table, swap)
    assert tally["left"].swaps_fixed == tally["right"].swaps_fixed == 20
    assert arm_tally(base, "left").swaps_fixed == 0
    for arm in ("left", "right"):
        _same_poses(coarse, base, arm)
    _refine_meets_targets(coarse)


def test_a_5cm_single_frame_spike_is_rejected(
    tmp_path: Path, table: np.ndarray, base: CoarseTrajectory
) -> None:
    s = _kept_run(base, 1, ("left",))

    def spike(rows: np.ndarray) -> None:
        rows[s, _columns("left").start + 5] += 0.05

    coarse, tally = _variant(tmp_path, table, spike)
    before = arm_tally(base, "left")
    assert tally["left"].outliers_rejected == before.outliers_rejected + 1
    assert coarse.rejections["left.speed_outlier"] == base.rejections["left.speed_outlier"] + 1
    assert not coarse.left_valid[s]
    assert tally["left"].frames_bridged == before.frames_bridged + 1
    _same_poses(coarse, base, "left", slice(s, s + 1))
    _refine_meets_targets(coarse)


ONE_HAND = REAL / "one_hand_mediapipe_wrist.csv"


def test_one_hand_clip_refines_to_the_working_arm(tmp_path: Path) -> None:
    coarse_path, refined_path, report_path = tmp_path / "c.json", tmp_path / "r.json", tmp_path / "rep.json"
    assert main(["import-trajectory", str(ONE_HAND), "--out", str(coarse_path)]) == 0
    args = ["refine", str(coarse_path), "--out", str(refined_path), "--report", str(report_path)]
    assert main(args) == 0
    report = json.loads(report_path.read_text())
    assert set(report["arms"]) == {"left"}
    assert set(report["idle_arms"]) == {"right"}
    assert report["idle_arms"]["right"]["tracked_span"] < 0.25 * 234
    refined = json.loads(refined_path.read_text())
    assert refined["right"] is None and refined["left"] is not None
    for key in ("frames_bridged", "outliers_rejected", "swaps_fixed", "flips_fixed", "max_position_step_m"):
        assert key in report["arms"]["left"]


def test_one_hand_clip_is_an_error_when_both_hands_are_required(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    coarse_path = tmp_path / "c.json"
    assert main(["import-trajectory", str(ONE_HAND), "--out", str(coarse_path)]) == 0
    assert main(["refine", str(coarse_path), "--arms", "both", "--out", str(tmp_path / "r.json")]) == 2
    err = capsys.readouterr().err
    assert "right hand is idle" in err and "seen in 23 of 234 frames" in err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    ("bimanual", "primary", "reason"),
    [(True, None, "the skill uses both hands"), (False, "right", "the skill's primary arm")],
)
def test_an_idle_hand_the_skill_needs_is_named(bimanual: bool, primary: Arm | None, reason: str) -> None:
    coarse = import_trajectory_csv(ONE_HAND)
    with pytest.raises(InputError, match=reason) as info:
        select_arms(coarse, "auto", bimanual=bimanual, primary_arm=primary)
    assert "right hand" in str(info.value)
    single = select_arms(coarse, "auto", bimanual=False, primary_arm="left")
    assert single.coarse.arms() == ["left"] and set(single.idle) == {"right"}
