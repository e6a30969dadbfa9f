"""Verdicts of motions that never ran to the end: the planner's or the safety layer's refusal,
typed by its :class:`~binomap_core.models.outcome.Outcome` with the error's evidence."""

from __future__ import annotations

from binomap_core.errors import UnreachablePose, UnsafeTrajectory
from binomap_core.models import ARMS, Arm
from binomap_core.models.outcome import Evidence, Outcome
from binomap_core.verifiers import Verdict
from binomap_planners.timing import TimingError

Refusal = UnreachablePose | UnsafeTrajectory | TimingError
"""The errors by which planning or the backend's safety layer refuses a motion."""


def _arms(name: str) -> tuple[Arm, ...]:
    """The arms an error names: ``left``, ``right`` or ``both``."""
    return ARMS if name == "both" else tuple(a for a in ARMS if a == name)


def refusal_verdict(exc: Refusal) -> Verdict:
    """The failed verdict of a refused motion: :attr:`Outcome.UNREACHABLE` (IK), :attr:`Outcome.
    INTER_ARM_GAP` or :attr:`Outcome.UNSAFE_PLAN` (a safety or collision check), or
    :attr:`Outcome.TIMING_FAILED` (ruckig's result code or the joints past a limit)."""
    if isinstance(exc, UnreachablePose):
        return Verdict.failed(
            Outcome.UNREACHABLE,
            f"unreachable ({exc.arm} arm)",
            Evidence(
                arms=_arms(exc.arm),
                waypoint=exc.index,
                position_residual_m=float(exc.position_residual_m),
                orientation_residual_rad=float(exc.orientation_residual_rad),
            ),
        )
    if isinstance(exc, UnsafeTrajectory):
        outcome = Outcome.INTER_ARM_GAP if exc.check == "inter_arm_gap" else Outcome.UNSAFE_PLAN
        evidence = Evidence(
            arms=_arms(exc.arm),
            check=exc.check,
            time_s=float(exc.time_s),
            value=float(exc.value),
            limit=float(exc.limit),
        )
        where = "both arms" if exc.arm == "both" else f"{exc.arm} arm"
        return Verdict.failed(
            outcome, f"unsafe plan ({exc.check}, {where} at t = {exc.time_s:.2f} s)", evidence
        )
    evidence = Evidence(
        arms=exc.arms,
        waypoint=exc.segment,
        ruckig_result=None if exc.code is None else exc.code.name,
        joints=exc.joints,
    )
    return Verdict.failed(Outcome.TIMING_FAILED, "timing failed", evidence)
