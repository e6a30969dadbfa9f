"""What a run of a task did: per step its attempts, the recovery rung that settled it, the typed
outcome with its evidence, timings and every object's pose afterwards."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from binomap_core.runtime.compose.motions import MotionPlan
from binomap_core.runtime.compose.task import Location
from binomap_core.runtime.execution.results import ObjectPose
from binomap_core.verifiers import Verdict

Poses = dict[str, ObjectPose]
"""Object name -> its link pose in the robot's world [m, xyzw]."""

FIRST = "first"
"""The rung of a step's first attempt (no recovery)."""


def verdict_dict(verdict: Verdict) -> dict[str, Any]:
    """JSON-ready form of a verdict: ``success``, ``outcome``, ``reason`` and ``evidence``."""
    return {
        "success": verdict.success,
        "outcome": verdict.outcome.value,
        "reason": verdict.reason,
        "evidence": verdict.evidence.to_dict(),
    }


def motion_dict(motion: MotionPlan) -> dict[str, Any]:
    """JSON-ready summary of a planned motion (no trajectory)."""
    return {
        "action": motion.action,
        "arms": list(motion.arms),
        "duration_s": motion.duration_s,
        "feasible": motion.feasible,
        "problem": motion.problem(),
    }


@dataclass(frozen=True)
class Attempt:
    """One try of a step.

    Fields:
        rung: how it came about: ``first``, or the recovery rung (``re_perceive``: judged again
            after perceiving again, no motion; ``re_adapt``: the motion adapted anew to the object's
            new pose and size and planned, not run; ``retry``: run again, so adapted; ``fallback``:
            an alternative step; ``on_failure``: the last-resort steps).
        verdict: its judgement.
        motion: the motion it planned, if any.
        wall_s: its wall time [s].
    """

    rung: str
    verdict: Verdict
    motion: MotionPlan | None
    wall_s: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "rung": self.rung,
            **verdict_dict(self.verdict),
            "motion": None if self.motion is None else motion_dict(self.motion),
            "wall_s": self.wall_s,
        }


@dataclass(frozen=True)
class StepRecord:
    """One step as it ran.

    Fields:
        step: its id.
        type: its step type.
        location: where it is written.
        verdict: how it ended (its last attempt's judgement).
        attempts: its attempts, in order.
        recovery: the rung whose attempt succeeded (``None``: the first attempt did, or none did).
        children: the records of the steps it holds (a sequence's, a for_each's, an include's).
        poses: every object's pose after it.
        wall_s: its wall time [s].
    """

    step: str
    type: str
    location: Location
    verdict: Verdict
    attempts: tuple[Attempt, ...]
    recovery: str | None
    children: tuple[StepRecord, ...]
    poses: Poses
    wall_s: float

    @property
    def success(self) -> bool:
        """The step ended well."""
        return self.verdict.success

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "step": self.step,
            "type": self.type,
            "location": str(self.location),
            **verdict_dict(self.verdict),
            "recovery": self.recovery,
            "attempts": [a.to_dict() for a in self.attempts],
            "children": [c.to_dict() for c in self.children],
            "poses": {n: p.to_dict() for n, p in self.poses.items()},
            "wall_s": self.wall_s,
        }


@dataclass(frozen=True)
class Record:
    """A run of a task.

    Fields:
        task: the task's name.
        robot: the robot it ran on.
        recovery: whether the recovery ladder was on.
        initial_poses: every object's pose before the first step.
        steps: the top-level steps that ran, in order (it stops at the first that fails).
        replans: after each step that needed a recovery, the remaining steps planned again from
            the state it left: (the step's id, that plan's motions).
        wall_s: the run's wall time [s].
    """

    task: str
    robot: str
    recovery: bool
    initial_poses: Poses
    steps: tuple[StepRecord, ...]
    replans: tuple[tuple[str, tuple[MotionPlan, ...]], ...]
    wall_s: float

    @property
    def success(self) -> bool:
        """Every step ran and ended well."""
        return bool(self.steps) and all(s.success for s in self.steps)


def in_event_order(records: tuple[StepRecord, ...]) -> list[StepRecord]:
    """Every step record, each after the steps it holds: the order their ``step_end`` events come."""
    out: list[StepRecord] = []
    for r in records:
        out.extend(in_event_order(r.children))
        out.append(r)
    return out
