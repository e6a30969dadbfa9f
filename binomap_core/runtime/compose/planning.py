"""The dry-run: every motion of a task planned from the predicted state before anything moves.

The predicted state is the World as built (every object at its scene pose, the arms at home) where
each step is taken to have done what it should: a skill step's post condition (and its pair's
goal) holds afterwards, a ``perceive`` finds what it may (a single name stands for its first
candidate, a list for all of them), and the arms end each motion where its trajectory ends. Every
skill step's primitive is adapted (stage 3) to its object as the World's cameras see it at its
scene pose, and planned from where the previous motion left the arms; nothing steps the physics.
Checks, disturbances (a rod, not the arms), ``fallback`` and ``on_failure`` steps hold no motion of
the predicted path: the latter two are planned when a run needs them.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from binomap_core.errors import InputError, OutputExistsError, PerceptionError
from binomap_core.io import save_model
from binomap_core.runtime.compose.bindings import NO_NAMES, Names, bind, object_of
from binomap_core.runtime.compose.motions import JointState, MotionPlan, MotionPlanner
from binomap_core.runtime.compose.steps.disturb import Disturbance
from binomap_core.runtime.compose.steps.flow import ForEach, Include
from binomap_core.runtime.compose.steps.skill import SkillRun
from binomap_core.runtime.compose.steps.world import Move, Perception
from binomap_core.runtime.compose.task import Condition, Step, Task
from binomap_core.runtime.compose.text import text_table
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.world import World


@dataclass(frozen=True)
class TaskPlan:
    """A task's motions as the dry-run planned them.

    Fields:
        task: the task's name.
        robot: the robot it is planned for.
        motions: one entry per motion, in the order they would run.
        wall_s: wall time of the planning, perception and adaptation included [s].
    """

    task: str
    robot: str
    motions: tuple[MotionPlan, ...]
    wall_s: float

    @property
    def feasible(self) -> bool:
        """Every motion can be planned and passes every check."""
        return all(m.feasible for m in self.motions)

    @property
    def duration_s(self) -> float:
        """The planned motions' total duration [s]."""
        return sum(m.duration_s for m in self.motions)

    def problems(self) -> list[str]:
        """Why each infeasible motion is, located (:meth:`MotionPlan.problem`)."""
        return [m.problem() for m in self.motions if not m.feasible]

    def table(self) -> str:
        """The plan as a text table: step, motion, arms, duration, feasibility; then the problems."""
        rows = [("step", "motion", "arms", "duration [s]", "feasible")]
        for m in self.motions:
            rows.append(
                (
                    m.step,
                    m.action,
                    "+".join(m.arms) or "-",
                    f"{m.duration_s:.2f}" if m.feasible else "-",
                    "yes" if m.feasible else m.verdict.outcome.value,
                )
            )
        lines = text_table(rows)
        verdict = "feasible" if self.feasible else "NOT feasible"
        lines.append(
            f"{self.task} on {self.robot}: {len(self.motions)} motions, {self.duration_s:.2f} s, {verdict} "
            f"(planned in {self.wall_s:.2f} s)"
        )
        return "\n".join([*lines, *self.problems()])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (no trajectories)."""
        return {
            "task": self.task,
            "robot": self.robot,
            "feasible": self.feasible,
            "duration_s": self.duration_s,
            "wall_s": self.wall_s,
            "motions": [
                {
                    "step": m.step,
                    "location": str(m.location),
                    "action": m.action,
                    "arms": list(m.arms),
                    "duration_s": m.duration_s,
                    "feasible": m.feasible,
                    "outcome": m.verdict.outcome.value,
                    "reason": m.verdict.reason,
                    "evidence": m.verdict.evidence.to_dict(),
                    "problem": m.problem(),
                }
                for m in self.motions
            ],
        }

    def write_trajectories(self, folder: Path, *, force: bool = False) -> list[Path]:
        """Write each planned motion's joint trajectory as a ``joint_trajectory`` file in ``folder``
        (``01-steps_0.json``, ...: the motion's number and its step id), ready for ``binomap
        export-trajectory``; motions that could not be planned have none.

        Raises:
            OutputExistsError: a file exists and ``force`` is not set (nothing is written then).
        """
        files = [
            (folder / f"{i:02d}-{re.sub(r'[^A-Za-z0-9_-]+', '_', m.step).strip('_')}.json", m.trajectory)
            for i, m in enumerate(self.motions, start=1)
            if m.trajectory is not None
        ]
        taken = [path for path, _ in files if path.exists()]
        if taken and not force:
            raise OutputExistsError(taken[0])
        folder.mkdir(parents=True, exist_ok=True)
        for path, trajectory in files:
            save_model(trajectory, path, force=force)
        return [path for path, _ in files]


class Predictor:
    """Walks a task's steps through the predicted state, planning each motion."""

    def __init__(self, planner: MotionPlanner) -> None:
        self.planner = planner
        self.motions: list[MotionPlan] = []
        self._clouds: dict[str, np.ndarray | None] = {}

    def cloud(self, name: str) -> np.ndarray | None:
        """Object ``name`` as the cameras see it at its scene pose (``None``: not seen; the motion
        then reports the perception failure)."""
        if name not in self._clouds:
            try:
                self._clouds[name] = self.planner.object_cloud(name)
            except PerceptionError:
                self._clouds[name] = None
        return self._clouds[name]

    def steps(self, steps: Iterable[Step], names: Names, q: JointState) -> JointState:
        for step in steps:
            names, q = self.step(step, names, q)
        return q

    def step(self, step: Step, names: Names, q: JointState) -> tuple[Names, JointState]:
        args = step.args
        if isinstance(args, SkillRun):
            name = _one(step, args, names)
            motion = self.planner.skill(step, args, name, q, self.cloud(name))
            self.motions.append(motion)
            return names, motion.end(q)
        if isinstance(args, Move):
            motion = self.planner.move(step, args, q)
            self.motions.append(motion)
            return names, motion.end(q)
        if isinstance(args, Perception):
            found = args.binding.candidates if args.binding.many else args.binding.candidates[:1]
            return bind(names, args.binding, found), q
        if isinstance(args, ForEach):
            for obj in names.get(args.over.name, ()):
                q = self.steps(step.children, bind(names, args.item, (obj,)), q)
            return names, q
        if isinstance(args, Condition | Disturbance):
            return names, q
        if args is None or isinstance(args, Include):
            return names, self.steps(step.children, names, q)
        raise unsupported(step)


def _one(step: Step, run: SkillRun, names: Names) -> str:
    name = object_of(run.object, names)
    if name is None:
        raise unsupported(step)
    return name


RUNNABLE = (SkillRun, Move, Perception, ForEach, Condition, Include, Disturbance, type(None))
"""The resolved arguments of the step types the composer plans and runs: the built-ins (``None``
is a ``sequence``'s)."""


def check_runnable(task: Task) -> None:
    """Refuse, before anything moves, a task holding a step the composer cannot plan or run (a
    plugin's step type, which only validates).

    Raises:
        InputError: the first such step, located.
    """
    for step in task.walk():
        if not isinstance(step.args, RUNNABLE):
            raise unsupported(step)


def unsupported(step: Step) -> InputError:
    """The error for a step the composer cannot plan or run (a plugin's step type without
    execution, or an object name bound to nothing)."""
    return InputError(
        f"step '{step.id}' of type '{step.type}' cannot be planned or run here",
        path=step.location.path,
        line=step.location.line,
        column=step.location.column,
    )


def plan(
    task: Task,
    world: World,
    runner: RolloutRunner | None = None,
    clock: Callable[[], float] = time.perf_counter,
) -> TaskPlan:
    """Plan every motion of ``task`` in ``world`` from the predicted state (module docstring),
    moving nothing.

    Args:
        task: a loaded task (:func:`~binomap_core.runtime.compose.load.load_task`).
        world: the World of the task's scene on its robot, as built (objects at their scene poses).
        runner: the rollout runner of that robot whose IK and approach settings plan the motions
            (default: a new one).
        clock: the wall clock [s].

    Raises:
        InputError: a primitive file is missing or malformed, or a step cannot be planned (a
            plugin's step type: :func:`check_runnable`).
    """
    check_runnable(task)
    tic = clock()
    own = runner is None
    runner = runner or RolloutRunner(world.adapter)
    try:
        predictor = Predictor(MotionPlanner(world, runner))
        predictor.steps(task.steps, NO_NAMES, world.joint_positions())
    finally:
        if own:
            runner.close()
    return TaskPlan(task.name, world.adapter.name, tuple(predictor.motions), clock() - tic)
