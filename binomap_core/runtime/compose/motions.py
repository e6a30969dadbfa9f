"""The motions of a task's steps, planned on a World's robot without stepping its physics: a
``skill`` step's primitive adapted by stage 3 to its object's cloud and planned with its approach
and retreat (IK, timing, the collision checks and the backend's safety layer), a ``move`` step's
joint motion to a named pose.

A motion that cannot be planned is a :class:`MotionPlan` whose verdict names the typed outcome and
the evidence (an unreachable waypoint's arm and index), never an exception.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from binomap_core.errors import PerceptionError, UnreachablePose, UnsafeTrajectory
from binomap_core.io import load_model
from binomap_core.models import ARMS, Arm, BimanualPrimitive, JointTrajectory
from binomap_core.models.outcome import Evidence, Outcome
from binomap_core.runtime.benchmark.episode import executed_motion
from binomap_core.runtime.compose.steps.skill import SkillRun
from binomap_core.runtime.compose.steps.world import Move
from binomap_core.runtime.compose.task import Location, Step
from binomap_core.runtime.execution.refusals import refusal_verdict
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.world import World
from binomap_core.skill.adapt import adapt
from binomap_core.stages.embodiment import fit_to_fingers
from binomap_core.verifiers import Verdict
from binomap_planners.collision import check_collisions
from binomap_planners.timing import TimingError, time_joint_path

MOVING_RAD = 1e-4
"""An arm whose joints change by more than this over a motion moves in it [rad]."""

JointState = Mapping[Arm, np.ndarray]
"""Each arm's joint positions (n,) [rad]."""


@dataclass(frozen=True)
class MotionPlan:
    """One planned motion of a task.

    Fields:
        step: the id of the step it belongs to.
        location: where that step is written.
        action: what it does, in words (``pivoting bowl_a``, ``move home``).
        arms: the arms that move in it (empty if it could not be planned).
        duration_s: its duration [s] (0 if it could not be planned).
        verdict: success when it is feasible; otherwise the typed failure and its evidence.
        trajectory: both arms' joint trajectory (``None`` if it could not be planned).
        primitive: the adapted primitive it runs (``None`` for a ``move`` or a failed adaptation).
        set_down_s: when a skill's final descent starts, the set-down guarded from then on
            (:mod:`~binomap_core.runtime.execution.set_down`) [s]; ``None``: none.
    """

    step: str
    location: Location
    action: str
    arms: tuple[Arm, ...]
    duration_s: float
    verdict: Verdict
    trajectory: JointTrajectory | None = field(default=None, repr=False)
    primitive: BimanualPrimitive | None = field(default=None, repr=False)
    set_down_s: float | None = None

    @classmethod
    def planned(
        cls,
        step: Step,
        action: str,
        trajectory: JointTrajectory,
        primitive: BimanualPrimitive | None = None,
        set_down_s: float | None = None,
    ) -> MotionPlan:
        """A feasible motion of ``step``: ``trajectory``, its moving arms and its duration."""
        return cls(
            step.id,
            step.location,
            action,
            _moving(trajectory),
            trajectory.duration,
            Verdict(True, "feasible"),
            trajectory,
            primitive,
            set_down_s,
        )

    @classmethod
    def refused(
        cls, step: Step, action: str, verdict: Verdict, primitive: BimanualPrimitive | None = None
    ) -> MotionPlan:
        """A motion of ``step`` that could not be planned, and why (``verdict``)."""
        return cls(step.id, step.location, action, (), 0.0, verdict, None, primitive)

    @property
    def feasible(self) -> bool:
        """It was planned, and every check passed."""
        return self.verdict.success

    def problem(self) -> str:
        """Why it is not feasible, with the step's file and line and, for an unreachable pose, the
        waypoint ("" when feasible)."""
        if self.feasible:
            return ""
        where = f"{self.location}: step '{self.step}' ({self.action})"
        waypoint = self.verdict.evidence.waypoint
        at = "" if waypoint is None else f" at waypoint {waypoint} of its approach, primitive and retreat"
        return f"{where}: {self.verdict.reason}{at}"

    def end(self, start: JointState) -> JointState:
        """The arms' joint positions after it (``start`` if it could not be planned) [rad]."""
        if self.trajectory is None:
            return start
        return {a: np.asarray(self.trajectory.arms[a].positions[-1]) for a in ARMS}


def _moving(trajectory: JointTrajectory) -> tuple[Arm, ...]:
    """The arms whose joints change over ``trajectory``."""
    out: list[Arm] = []
    for arm in ARMS:
        q = np.asarray(trajectory.arms[arm].positions)
        if float(np.max(np.abs(q - q[0]))) > MOVING_RAD:
            out.append(arm)
    return tuple(out)


class MotionPlanner:
    """Plans the motions of steps on ``world``'s robot with ``runner``'s IK, approach and checks.

    Primitive files are read once each. Nothing here steps the physics: perception renders, and
    planning reads joint positions only.

    Args:
        world: the World whose robot, objects and safety settings the motions are planned for.
        runner: the rollout runner of the same robot (its IK solver and approach settings).
    """

    def __init__(self, world: World, runner: RolloutRunner) -> None:
        if runner.adapter is not world.adapter:
            raise ValueError(
                f"the runner is for '{runner.adapter.name}', the world for '{world.adapter.name}'"
            )
        self.world = world
        self.runner = runner
        self._primitives: dict[Path, BimanualPrimitive] = {}

    def primitive(self, path: Path) -> BimanualPrimitive:
        """The primitive file at ``path``, fitted to the robot's fingers (read once).

        Raises:
            InputError: the file is missing or malformed.
        """
        key = path.resolve()
        if key not in self._primitives:
            self._primitives[key] = fit_to_fingers(
                load_model(BimanualPrimitive, path), self.world.adapter.name
            )
        return self._primitives[key]

    def object_cloud(self, name: str, backend: str = "sim", seed: int = 0) -> np.ndarray:
        """Object ``name`` as the World's cameras see it now, (N,3) in the task frame [m].

        Raises:
            PerceptionError: it is not seen.
        """
        return self.world.perceive(name, backend, seed).cloud

    def skill(
        self, step: Step, run: SkillRun, name: str, start: JointState, cloud: np.ndarray | None
    ) -> MotionPlan:
        """The motion of ``step``: ``run``'s primitive adapted (stage 3, instance and category level)
        to object ``name`` seen as ``cloud`` (``None``: perceive it now), with its approach from
        ``start`` [rad] and its retreat, timed and checked.

        Raises:
            InputError: the primitive file is missing or malformed, or lacks what adaptation needs.
        """
        action = f"{run.skill} {name}"
        try:
            seen = self.object_cloud(name) if cloud is None else cloud
            adapted = adapt(self.primitive(run.primitive), seen, level="both")
        except PerceptionError as exc:
            verdict = Verdict.failed(
                Outcome.PERCEPTION_FAILED, f"perception failed ({exc})", Evidence(message=str(exc))
            )
            return MotionPlan.refused(step, action, verdict)
        motion = executed_motion(adapted)
        try:
            plan = self.runner.plan_skill(
                dict(start), motion, self.world.backend.safety, seed_from_start=True
            )
            self.world.backend.check(plan.planned.trajectory)
        except (UnreachablePose, UnsafeTrajectory, TimingError) as exc:
            return MotionPlan.refused(step, action, refusal_verdict(exc), adapted)
        return MotionPlan.planned(
            step, action, plan.planned.trajectory, adapted, self.runner.set_down_start_s(plan)
        )

    def move(self, step: Step, move: Move, start: JointState) -> MotionPlan:
        """The motion of a ``move`` step: ``move.arms`` from ``start`` [rad] to the named pose (the
        other arm stays), timed on one timeline and checked."""
        arms = self.world.adapter.embodiment.arms
        goal = {a: arms[a].home if a in move.arms else np.asarray(start[a]) for a in ARMS}
        action = f"move {move.pose}"
        try:
            path = {a: np.stack([np.asarray(start[a]), goal[a]]) for a in ARMS}
            trajectory = time_joint_path(self.world.adapter, path).trajectory
            check_collisions(self.world.adapter, trajectory, self.runner.settings.collision)
            self.world.backend.check(trajectory)
        except (TimingError, UnsafeTrajectory) as exc:
            return MotionPlan.refused(step, action, refusal_verdict(exc))
        return MotionPlan.planned(step, action, trajectory)
