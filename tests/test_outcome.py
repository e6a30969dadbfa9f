"""Typed outcomes: the enum, verdicts, refusals' evidence, trial results and their tallies (no physics)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import ruckig

from binomap_core.errors import UnreachablePose, UnsafeTrajectory
from binomap_core.models.outcome import NO_EVIDENCE, Evidence, Outcome
from binomap_core.runtime.execution.refusals import refusal_verdict
from binomap_core.runtime.execution.results import ObjectPose, TrialResult, outcome_of
from binomap_core.runtime.execution.trials import SeriesResult
from binomap_core.tasks.model import get_task_pair
from binomap_core.verifiers import Verdict
from binomap_planners.timing import TimingError
from tests.conftest import TRIAL_KEYS

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"


def test_every_outcome_has_its_own_label() -> None:
    labels = [o.label for o in Outcome]
    assert len(set(labels)) == len(labels) and all(labels)
    assert [o for o in Outcome if o.success] == [Outcome.SUCCESS]


@pytest.mark.parametrize(
    ("success", "reason", "outcome"),
    [
        (True, "", Outcome.SUCCESS),
        (False, "not upright (41 deg)", Outcome.NOT_UPRIGHT),
        (False, "over-compression (257 N)", Outcome.OVER_COMPRESSION),
        (False, "not on the table", Outcome.NOT_ON_TABLE),
        (False, "unsafe plan (self_collision)", Outcome.UNSAFE_PLAN),
        (False, "unsafe plan (inter_arm_gap)", Outcome.INTER_ARM_GAP),
        (False, "unsafe plan (inter_arm_gap, both arms at t = 1.25 s)", Outcome.INTER_ARM_GAP),
        (False, "unsafe plan (table_collision, right arm at t = 3.42 s)", Outcome.UNSAFE_PLAN),
        (False, "unreachable (left arm) at offset (+1.5, -1.0) cm", Outcome.UNREACHABLE),
        (False, "perception failed (no object matches 'bowl')", Outcome.PERCEPTION_FAILED),
        (False, "not lying flat (30 deg)", Outcome.GOAL_MISSED),
    ],
)
def test_a_reason_written_before_outcomes_names_its_outcome(
    success: bool, reason: str, outcome: Outcome
) -> None:
    assert Outcome.from_reason(success, reason) is outcome


def test_every_committed_result_reads_as_known_outcomes() -> None:
    """The committed result files have no ``outcome``: each failure reason in them names one."""
    files = sorted(RESULTS.rglob("*.json"))
    assert files
    for path in files:
        for trial in json.loads(path.read_text()).get("per_trial", []):
            assert outcome_of(trial) is not Outcome.GOAL_MISSED, (path.name, trial["failure_reason"])
            assert outcome_of(trial).success == trial["success"]


def test_a_verdict_defaults_its_outcome_and_refuses_a_contradiction() -> None:
    assert Verdict(True).outcome is Outcome.SUCCESS and Verdict(True).evidence == NO_EVIDENCE
    assert Verdict(False, "not lying flat (30 deg)").outcome is Outcome.GOAL_MISSED
    failed = Verdict.failed(Outcome.NOT_UPRIGHT, "not upright (40 deg)", Evidence(angle_deg=40.0))
    assert not failed.success and failed.evidence.angle_deg == 40.0
    with pytest.raises(ValueError, match="cannot have the outcome 'not_upright'"):
        Verdict(True, "", Outcome.NOT_UPRIGHT)
    with pytest.raises(ValueError, match="cannot have the outcome 'success'"):
        Verdict.failed(Outcome.SUCCESS, "")


def test_evidence_serialises_only_what_applies() -> None:
    assert NO_EVIDENCE.to_dict() == {}
    evidence = Evidence(arms=("left",), waypoint=3, check="inter_arm_gap", offset_m=(0.015, -0.01))
    data = evidence.to_dict()
    assert data == {"arms": ["left"], "waypoint": 3, "check": "inter_arm_gap", "offset_m": [0.015, -0.01]}
    assert Evidence.model_validate(data) == evidence
    with pytest.raises(ValueError):
        Evidence(arms=("middle",))  # type: ignore[arg-type]


def test_refusals_carry_the_errors_evidence() -> None:
    unreachable = refusal_verdict(UnreachablePose("left", 7, np.eye(4), 0.012, 0.05))
    assert unreachable.outcome is Outcome.UNREACHABLE and unreachable.reason == "unreachable (left arm)"
    assert unreachable.evidence.to_dict() == {
        "arms": ["left"],
        "waypoint": 7,
        "position_residual_m": 0.012,
        "orientation_residual_rad": 0.05,
    }
    gap = refusal_verdict(UnsafeTrajectory("inter_arm_gap", "both", 1.25, 0.0046, 0.005))
    assert (
        gap.outcome is Outcome.INTER_ARM_GAP
        and gap.reason == "unsafe plan (inter_arm_gap, both arms at t = 1.25 s)"
    )
    assert gap.evidence.arms == ("left", "right") and gap.evidence.value == 0.0046
    assert gap.evidence.limit == 0.005 and gap.evidence.time_s == 1.25
    unsafe = refusal_verdict(UnsafeTrajectory("self_collision", "right", 0.5, 0.001, 0.002))
    assert unsafe.outcome is Outcome.UNSAFE_PLAN and unsafe.evidence.check == "self_collision"
    timing = refusal_verdict(TimingError(4, code=ruckig.Result.ErrorInvalidInput))
    assert timing.outcome is Outcome.TIMING_FAILED
    assert timing.evidence.to_dict() == {"waypoint": 4, "ruckig_result": "ErrorInvalidInput"}
    limits = refusal_verdict(TimingError(2, joints=(9,), arms=("right",)))
    assert limits.evidence.to_dict() == {"waypoint": 2, "joints": [9], "arms": ["right"]}


def _trial(verdict: Verdict) -> TrialResult:
    pose = ObjectPose((0.0, 0.0, 0.6), (0.0, 0.0, 0.0, 1.0))
    return TrialResult(0, {"x": 0.0, "y": 0.0, "yaw": 0.0}, {}, verdict, 1.0, pose, pose)


def test_a_trial_result_writes_its_outcome_and_keeps_the_sentence() -> None:
    failed = _trial(Verdict.failed(Outcome.NOT_UPRIGHT, "not upright (40 deg)", Evidence(angle_deg=40.0)))
    data = failed.to_dict()
    assert set(data) >= TRIAL_KEYS | {"outcome", "evidence"}
    assert data["success"] is False and data["failure_reason"] == "not upright (40 deg)"
    assert data["outcome"] == "not_upright" and data["evidence"] == {"angle_deg": 40.0}
    assert outcome_of(json.loads(json.dumps(data))) is Outcome.NOT_UPRIGHT
    passed = _trial(Verdict(True, "ignored on success")).to_dict()
    assert passed["outcome"] == "success" and passed["failure_reason"] == "" and passed["evidence"] == {}


def test_a_series_tallies_outcomes_most_frequent_first() -> None:
    verdicts = [
        Verdict(True),
        Verdict.failed(Outcome.UNREACHABLE, "unreachable (left arm)"),
        Verdict.failed(Outcome.NOT_UPRIGHT, "not upright (40 deg)"),
        Verdict.failed(Outcome.NOT_UPRIGHT, "not upright (90 deg)"),
    ]
    series = SeriesResult(
        get_task_pair("pivoting-bowl"), "dual_panda", "instance", tuple(map(_trial, verdicts)), 4.0
    )
    assert series.failure_tally() == [(Outcome.NOT_UPRIGHT, 2), (Outcome.UNREACHABLE, 1)]
    assert series.failure_text() == "not_upright x2, unreachable x1"
    clean = SeriesResult(series.pair, "dual_panda", "instance", (_trial(Verdict(True)),), 1.0)
    assert clean.failure_text() == "none"
