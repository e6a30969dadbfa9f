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
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.errors import InputError, OutputExistsError, PerceptionError
from binomap_core.io import save_model
from binomap_core.models import Pose
from binomap_core.models.outcome import Evidence, Outcome
from binomap_core.objects import get_category
from binomap_core.objects.surface import surface_points
from binomap_core.perception.scene import perceive_scene_object
from binomap_core.runtime.compose.bindings import NO_NAMES, Names, bind, object_of
from binomap_core.runtime.compose.handling import (
    Footprint,
    HandlingPlanner,
    Hold,
    Lookahead,
    lift_legs,
    place_legs,
    release_legs,
)
from binomap_core.runtime.compose.motions import JointState, MotionPlan, MotionPlanner
from binomap_core.runtime.compose.pouring import pour_legs
from binomap_core.runtime.compose.steps.disturb import Disturbance
from binomap_core.runtime.compose.steps.flow import ForEach, Include
from binomap_core.runtime.compose.steps.handling import Grasp, Lift, Place, Pour, Release
from binomap_core.runtime.compose.steps.skill import SkillRun
from binomap_core.runtime.compose.steps.world import Move, Perception
from binomap_core.runtime.compose.task import Condition, ObjectRef, Step, Task
from binomap_core.runtime.compose.text import text_table
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.world import World
from binomap_core.scenes.model import SceneFile
from binomap_core.tasks.model import get_task_pair
from binomap_core.tasks.predicates import UprightGoal
from binomap_core.verifiers import Verdict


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

    def check_graspable(self) -> None:
        """Refuse a plan with an object no grasp can reach: that is bad input (the object is out
        of the arms' reach, or no grasp of it fits the jaws), not a failure to recover from.

        Raises:
            InputError: the first motion refused as :attr:`Outcome.NO_GRASP` (only a ``grasp``
                is), naming its step, file and line and why.
        """
        for m in self.motions:
            if m.verdict.outcome is Outcome.NO_GRASP:
                raise InputError(
                    f"step '{m.step}' ({m.action}): no grasp can reach it: {m.verdict.reason}",
                    path=m.location.path,
                    line=m.location.line,
                    column=m.location.column,
                )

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
    """Walks a task's steps through the predicted state, planning each motion.

    The predicted state holds each object's pose (task frame): its scene pose, upright where it
    lay after a skill whose goal is upright, following its TCP while held. A grasp is planned on
    the cloud of the object as the scene's cameras would see it in its predicted state, rendered
    in the scene's robot-less view (:func:`~binomap_core.perception.scene.perceive_scene_object`),
    or, once the object has been carried and so is in no state a scene can describe, on its surface
    cloud at its predicted pose (:func:`~binomap_core.objects.surface.surface_points`). Other
    objects enter a grasp's collision check as surface clouds.

    Args:
        planner: the motion planner of the World the task runs in.
        scene: the task's scene (its cameras and objects give the predicted views).
        holds: the objects held when the walk starts (a re-plan in the middle of a run).
    """

    def __init__(
        self, planner: MotionPlanner, scene: SceneFile, holds: Mapping[str, Hold] | None = None
    ) -> None:
        self.planner = planner
        self.scene = scene
        self.handling = HandlingPlanner(planner.world, planner.runner)
        self.motions: list[MotionPlan] = []
        self._clouds: dict[str, np.ndarray | None] = {}
        T_task_world = np.linalg.inv(planner.world.adapter.task_to_world())
        self.poses: dict[str, np.ndarray] = {
            n: T_task_world @ planner.world.pose(n) for n in planner.world.names
        }
        self.holds: dict[str, Hold | None] = dict(holds or {})
        self.after: tuple[Step, ...] = ()
        self.states: dict[str, str | None] = {
            o.name: (None if o.name in self.holds else o.state) for o in scene.objects
        }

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
        listed = list(steps)
        for i, step in enumerate(listed):
            self.after = tuple(listed[i + 1 :])
            names, q = self.step(step, names, q)
        return q

    def lookahead(self, name: str, after: Sequence[Step], names: Names) -> Lookahead:
        """A check of a grasp of ``name`` by the held object's next motions: the ``lift``,
        ``place`` and ``pour`` steps of ``after`` up to its ``release`` (or another grasp), planned
        from the grasp's end in a copy of this predicted state."""
        held = held_steps(name, after, names)

        def check(q: JointState, hold: Hold) -> str:
            if not held:
                return ""
            ahead = Predictor(
                self.planner, self.scene, {**{k: v for k, v in self.holds.items() if v}, name: hold}
            )
            ahead.poses = dict(self.poses)
            ahead.poses[name] = hold.object_pose(self.handling.tcps(q))
            ahead.states = {**self.states, name: None}
            ahead.steps(held, names, q)
            failed = [m for m in ahead.motions if not m.feasible]
            return "" if not failed else f"{failed[0].action} cannot be planned ({failed[0].verdict.reason})"

        return check

    def step(self, step: Step, names: Names, q: JointState) -> tuple[Names, JointState]:
        args = step.args
        if isinstance(args, SkillRun):
            name = _one(step, args, names)
            motion = self.planner.skill(step, args, name, q, self.cloud(name))
            self.motions.append(motion)
            if isinstance(get_task_pair(args.pair).goal, UprightGoal) and self.states.get(name):
                self.poses[name] = self.upright(name)
                self.states[name] = "upright"
            return names, motion.end(q)
        if isinstance(args, HANDLING):
            motion = self.handle(step, args, names, q)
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

    # ------------------------------------------------------------------ grasping steps
    def upright(self, name: str) -> np.ndarray:
        """Object ``name``'s predicted pose once a skill has set it upright where it lies [m]."""
        obj = self.planner.world.layout.object(name)
        pose = self.poses[name]
        yaw = float(np.arctan2(pose[1, 0], pose[0, 0]))
        surface = Pose.from_matrix(_yawed(pose[0, 3], pose[1, 3], yaw))
        return get_category(obj.category).spawn_pose_matrix(dict(obj.size), surface, "upright")

    def footprint(self, name: str) -> Footprint:
        """Object ``name``'s footprint at its predicted pose."""
        obj = self.planner.world.layout.object(name)
        return Footprint.of_bounds(*get_category(obj.category).world_bounds(dict(obj.size), self.poses[name]))

    def surface(self, name: str) -> np.ndarray:
        """Object ``name``'s surface cloud at its predicted pose, task frame [m]."""
        obj = self.planner.world.layout.object(name)
        return surface_points(get_category(obj.category).pieces(dict(obj.size)), self.poses[name])

    def view(self, name: str) -> np.ndarray:
        """Object ``name`` as the cameras would see it in its predicted state (task frame [m]): its
        scene state where it lies, rendered alone in the scene's robot-less view; its surface cloud
        once it has been carried."""
        state = self.states.get(name)
        if state is None:
            return self.surface(name)
        pose = self.poses[name]
        obj = next(o for o in self.scene.objects if o.name == name)
        centre = self.scene.placement_region.centre_xy
        moved = obj.model_copy(update={"state": state, "position_xy_m": pose[:2, 3] + centre})
        try:
            return perceive_scene_object(self.scene.model_copy(update={"objects": [moved]}), name).cloud
        except PerceptionError:
            return self.surface(name)

    def handle(self, step: Step, args: HandlingArgs, names: Names, q: JointState) -> MotionPlan:
        """The motion of a grasping step in the predicted state, which it then updates."""
        h = self.handling
        if isinstance(args, Grasp):
            name = _named(step, args.object, names)
            others = [self.surface(o) for o in self.poses if o != name and o not in self.holds]
            obstacles = np.concatenate(others) if others else np.empty((0, 3))
            facing = (
                None if args.facing is None else self.footprint(_named(step, args.facing, names)).centre_xy
            )
            motion, hold, _ = h.grasp(
                step, args, name, self.view(name), obstacles, self.poses[name], q, facing
            )
            self.holds[name] = hold
            self.states[name] = None
            return motion
        ref = args.container if isinstance(args, Pour) else args.object
        name = _named(step, ref, names)
        hold = self.holds.get(name)
        action = f"{step.type} {name}"
        if hold is None:
            why = Verdict.failed(
                Outcome.NOT_HELD, f"{name} is not held: its grasp could not be planned", Evidence()
            )
            return MotionPlan.refused(step, action, why)
        tcp = h.tcps(q)
        if isinstance(args, Lift):
            legs = lift_legs(tcp, hold, args.height_m, args.hold_s)
        elif isinstance(args, Release):
            legs = release_legs(tcp, hold, args.retreat_m)
        elif isinstance(args, Place):
            held = self.footprint(name)
            if args.on is None:
                assert args.at_xy is not None
                target_xy, top, floor = args.at_xy, 0.0, 0.0
            else:
                below = self.footprint(_named(step, args.on, names))
                target_xy, top, floor = below.centre_xy, below.top_z, below.bottom_z
            legs = place_legs(tcp, hold, held, target_xy, top + args.clearance_m, floor)
        else:
            into = self.footprint(_named(step, args.into, names))
            room = h.wrist_room(hold.arms[0], q)
            poured = pour_legs(
                tcp,
                hold,
                self.footprint(name),
                into,
                args.angle_rad,
                args.hold_s,
                args.clearance_m,
                room,
                h.gripper(hold.arms[0]),
            )
            if poured is None:
                return MotionPlan.refused(step, action, h.no_room(args.angle_rad, hold.arms[0]))
            legs = poured
        motion = h.planned(step, action, q, legs)
        if motion.trajectory is not None and not isinstance(args, Release):
            self.poses[name] = hold.object_pose(h.tcps(motion.end(q)))
        if isinstance(args, Release):
            del self.holds[name]
        return motion


def held_steps(name: str, after: Sequence[Step], names: Names) -> tuple[Step, ...]:
    """The steps of ``after`` that move object ``name`` while it is held: its ``lift``, ``place``
    and ``pour`` steps, up to its ``release`` or the next ``grasp``."""
    out: list[Step] = []
    for step in after:
        args = step.args
        if isinstance(args, Grasp):
            break
        ref = args.container if isinstance(args, Pour) else getattr(args, "object", None)
        if (
            not isinstance(args, Lift | Place | Pour | Release)
            or ref is None
            or object_of(ref, names) != name
        ):
            continue
        if isinstance(args, Release):
            break
        out.append(step)
    return tuple(out)


def _yawed(x: float, y: float, yaw: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("z", yaw).as_matrix()
    T[:2, 3] = (x, y)
    return T


def _named(step: Step, ref: ObjectRef, names: Names) -> str:
    name = object_of(ref, names)
    if name is None:
        raise unsupported(step)
    return name


def _one(step: Step, run: SkillRun, names: Names) -> str:
    name = object_of(run.object, names)
    if name is None:
        raise unsupported(step)
    return name


HANDLING = (Grasp, Lift, Place, Release, Pour)
"""The resolved arguments of the grasping steps."""
HandlingArgs = Grasp | Lift | Place | Release | Pour
RUNNABLE = (SkillRun, Move, Perception, ForEach, Condition, Include, Disturbance, *HANDLING, type(None))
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
        predictor = Predictor(MotionPlanner(world, runner), task.scene)
        predictor.steps(task.steps, NO_NAMES, world.joint_positions())
    finally:
        if own:
            runner.close()
    return TaskPlan(task.name, world.adapter.name, tuple(predictor.motions), clock() - tic)
