"""Closed-loop execution of a task on the persistent World.

Each step runs from the world as it is: a ``skill`` step perceives its object, adapts its primitive
(stage 3) to the pose and size seen, plans the motion from where the arms are, executes it by
position control (the object moves by contact only), lets the world settle and judges its task
pair's goal; then the step's ``post`` conditions are judged with the composer's predicates. A
``disturb`` step sweeps a rod through its object (:meth:`World.push_with_rod`) and lets the world
come to rest. A ``pre`` condition that does not hold fails the attempt before anything moves.
Every failure is a typed :class:`~binomap_core.models.outcome.Outcome` with its evidence.

A failed step climbs its recovery ladder as far as its ``recovery`` allows:

1. ``re_perceive``: after a judged motion, let the world settle, perceive again and judge again
   (an object still rocking may come to rest upright);
2. ``re_adapt``: before each retry of a skill step, its primitive is adapted anew to the object's
   new pose and size and planned from the arms' current configuration; a motion that can no
   longer be planned ends the retries (its refusal is the evidence). A re-adapted motion runs only
   as a retry, so a step whose ``recovery`` stops at ``re_adapt`` (and so has no retries) goes no
   further than re-perceiving;
3. ``retry``: run the step again, up to its ``retry`` count, each time after rungs 1 and 2; a skill
   runs its re-adapted motion, a step of another type runs again as it is;
4. ``fallback``: the alternative steps in order; one that succeeds, with the step's ``post``
   conditions holding after it, recovers the step;
5. ``on_failure``: the last-resort steps; when they all succeed and the step's ``post`` conditions
   hold after them, the step is recovered.

After a step that needed a recovery, the remaining steps are planned again from the state it left
(:class:`Record.replans`). The run stops at the first top-level step that fails.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pluggy

from binomap_core.errors import PerceptionError, UnsafeTrajectory
from binomap_core.models import ARMS, JointTrajectory
from binomap_core.models.outcome import Evidence, Outcome
from binomap_core.runtime.compose.bindings import NO_NAMES, Names, bind, object_of
from binomap_core.runtime.compose.catalog import Catalog
from binomap_core.runtime.compose.handling import (
    Footprint,
    HandlingPlanner,
    Hold,
    lift_legs,
    place_legs,
    release_legs,
)
from binomap_core.runtime.compose.keys import Recovery
from binomap_core.runtime.compose.motions import MotionPlan, MotionPlanner
from binomap_core.runtime.compose.planning import (
    HANDLING,
    HandlingArgs,
    Predictor,
    check_runnable,
    unsupported,
)
from binomap_core.runtime.compose.pouring import pour_legs
from binomap_core.runtime.compose.predicates import Predicate, PredicateArgs
from binomap_core.runtime.compose.recentring import LOOK_DELAY_S, LookOver, over_time
from binomap_core.runtime.compose.record import FIRST, Attempt, Poses, Record, StepRecord
from binomap_core.runtime.compose.steps.disturb import Disturbance
from binomap_core.runtime.compose.steps.flow import ForEach, Include
from binomap_core.runtime.compose.steps.handling import Grasp, Lift, Place, Pour, Release
from binomap_core.runtime.compose.steps.skill import SkillRun
from binomap_core.runtime.compose.steps.world import Move, Perception
from binomap_core.runtime.compose.task import Condition, ObjectRef, Step, Task
from binomap_core.runtime.execution.refusals import refusal_verdict
from binomap_core.runtime.execution.results import ObjectPose
from binomap_core.runtime.execution.runner import INITIAL_REST_S, RolloutRunner
from binomap_core.runtime.execution.video import FrameRecorder, VideoSettings
from binomap_core.runtime.world import World
from binomap_core.runtime.world.stepping import Guard, either
from binomap_core.runtime.world.world import StepResult
from binomap_core.scenes.model import SceneFile
from binomap_core.tasks.model import REST_DURATION_S, TaskPair
from binomap_core.verifiers import Verdict

VIDEO: dict[str, Any] = {"width": 320, "height": 240, "frame_period_s": 1.0 / 12.0}
"""A run's video frames: 320x240 [px], 12 a second [s] (TinyRenderer takes about 86 ms a frame)."""
DONE = Verdict(True, "done")
"""The verdict of a step that did what it does and has nothing to judge."""


@dataclass(frozen=True)
class Event:
    """Something a run reports as it goes: ``kind`` (``start`` with every object's initial pose,
    then ``step_start``, ``step_end`` and ``replan``) and its JSON-ready ``data``."""

    kind: str
    data: dict[str, object]


Listener = Callable[[Event], None]
"""Told each :class:`Event` as it happens (a record writer)."""
Shown = Callable[[Sequence[Step]], Iterable[Step]]
"""Iterates the task's top-level steps while showing them (a progress bar); each is yielded as it
starts."""


@dataclass(frozen=True)
class _Tried:
    """An attempt's verdict, the motion it planned and, when a motion ran and was judged, how to
    judge the world again without moving (the ``re_perceive`` rung)."""

    verdict: Verdict
    motion: MotionPlan | None = None
    rejudge: Callable[[], Verdict] | None = None


class _Executor:
    """Runs steps on a World; see the module docstring."""

    def __init__(
        self,
        world: World,
        runner: RolloutRunner,
        recovery: bool,
        listener: Listener | None,
        video: FrameRecorder | None,
        catalog: Catalog,
        scene: SceneFile,
    ) -> None:
        self.world = world
        self.scene = scene
        self.catalog = catalog
        self.runner = runner
        self.video = video
        self.planner = MotionPlanner(world, runner)
        self.recovery = recovery
        self.listener = listener
        self.replans: list[tuple[str, tuple[MotionPlan, ...]]] = []
        self.handling = HandlingPlanner(world, runner)
        self.holds: dict[str, Hold] = {}
        self.after: dict[str, tuple[Step, ...]] = {}

    # ------------------------------------------------------------------ state
    def poses(self) -> Poses:
        """Every object's pose now."""
        return {n: ObjectPose.from_matrix(self.world.pose(n)) for n in self.world.names}

    def tell(self, kind: str, data: dict[str, object]) -> None:
        """Tell the listener, if there is one."""
        if self.listener is not None:
            self.listener(Event(kind, data))

    def judge(self, conditions: Iterable[Condition], names: Names) -> Verdict:
        """The first condition that does not hold now, or success."""
        state = self.world.state()
        for c in conditions:
            name = object_of(c.object, names)
            if name is None:
                return _unbound(c.object.text)
            other = None
            if c.other is not None:
                other = object_of(c.other, names)
                if other is None:
                    return _unbound(c.other.text)
            predicate: Predicate = self.catalog.predicates.get(c.predicate)
            verdict = predicate.judge(state, PredicateArgs(name, other))
            if not verdict.success:
                return verdict
        return DONE

    def settled_judge(self, conditions: Iterable[Condition], names: Names) -> Verdict:
        """:meth:`judge` once the world has come to rest."""
        self.settle()
        return self.judge(conditions, names)

    # ------------------------------------------------------------------ steps
    def steps(
        self, steps: Sequence[Step], names: Names, top: Shown | None = None
    ) -> tuple[Names, list[StepRecord]]:
        """Run ``steps`` in order until one fails; their records. ``top``: they are the task's
        top-level steps, iterated through this display."""
        records: list[StepRecord] = []
        for i, step in enumerate(steps if top is None else top(steps)):
            self.after[step.id] = tuple(steps[i + 1 :])
            names, record = self.step(step, names)
            records.append(record)
            if not record.success:
                break
            if top is not None and record.recovery is not None and i + 1 < len(steps):
                self.replan(step, steps[i + 1 :], names)
        return names, records

    def replan(self, after: Step, remaining: Sequence[Step], names: Names) -> None:
        """Plan the ``remaining`` steps again from the state now."""
        predictor = Predictor(self.planner, self.scene, self.holds)
        predictor.steps(remaining, names, self.world.joint_positions())
        motions = tuple(predictor.motions)
        self.replans.append((after.id, motions))
        self.tell(
            "replan",
            {
                "after": after.id,
                "feasible": all(m.feasible for m in motions),
                "motions": [
                    {"step": m.step, "feasible": m.feasible, "duration_s": m.duration_s} for m in motions
                ],
            },
        )

    def step(self, step: Step, names: Names) -> tuple[Names, StepRecord]:
        """Run one step with its recovery ladder."""
        tic = time.perf_counter()
        self.tell("step_start", {"step": step.id, "type": step.type, "location": str(step.location)})
        attempts: list[Attempt] = []
        children: list[StepRecord] = []
        bound: list[Names] = [names]

        def attempt(rung: str, run: Callable[[], _Tried]) -> _Tried:
            t0 = time.perf_counter()
            tried = run()
            attempts.append(Attempt(rung, tried.verdict, tried.motion, time.perf_counter() - t0))
            return tried

        def act(motion: MotionPlan | None) -> Callable[[], _Tried]:
            def go() -> _Tried:
                tried, after, inner = self.act(step, names, motion)
                children.extend(inner)
                bound.append(after)
                return tried

            return go

        tried = attempt(FIRST, act(None))
        recovery = None if tried.verdict.success else self.recover(step, names, tried, attempt, act, children)
        verdict = attempts[-1].verdict if recovery is None else Verdict(True, f"recovered by {recovery}")
        record = StepRecord(
            step.id,
            step.type,
            step.location,
            verdict,
            tuple(attempts),
            recovery,
            tuple(children),
            self.poses(),
            time.perf_counter() - tic,
        )
        if self.video is not None:
            self.video.capture()
        self.tell("step_end", record.to_dict())
        return (bound[-1] if record.success else names), record

    def recover(
        self,
        step: Step,
        names: Names,
        tried: _Tried,
        attempt: Callable[[str, Callable[[], _Tried]], _Tried],
        act: Callable[[MotionPlan | None], Callable[[], _Tried]],
        children: list[StepRecord],
    ) -> str | None:
        """Climb ``step``'s ladder after the failed ``tried``; the rung that recovered it, or None."""
        ladder = step.recovery if self.recovery else Recovery.NONE
        retries = step.retry if ladder.reaches(Recovery.RETRY) else 0
        while True:
            rejudge = tried.rejudge
            if (
                ladder.reaches(Recovery.RE_PERCEIVE)
                and rejudge is not None
                and attempt(Recovery.RE_PERCEIVE.value, _judged(rejudge)).verdict.success
            ):
                return Recovery.RE_PERCEIVE.value
            if retries == 0:
                break
            retries -= 1
            motion: MotionPlan | None = None
            run = step.args
            if isinstance(run, SkillRun):
                planned = attempt(Recovery.RE_ADAPT.value, self.replanner(step, run, names))
                if not planned.verdict.success:
                    break
                motion = planned.motion
            elif isinstance(run, Grasp):
                self.clear_for_grasp(step, run, names)
            tried = attempt(Recovery.RETRY.value, act(motion))
            if tried.verdict.success:
                return Recovery.RETRY.value
        if ladder.reaches(Recovery.FALLBACK):
            for alt in step.fallback:
                if self.alternative(step, (alt,), names, attempt, children, Recovery.FALLBACK):
                    return Recovery.FALLBACK.value
        if (
            ladder.reaches(Recovery.ON_FAILURE)
            and step.on_failure
            and self.alternative(step, step.on_failure, names, attempt, children, Recovery.ON_FAILURE)
        ):
            return Recovery.ON_FAILURE.value
        return None

    def alternative(
        self,
        step: Step,
        steps: Sequence[Step],
        names: Names,
        attempt: Callable[[str, Callable[[], _Tried]], _Tried],
        children: list[StepRecord],
        rung: Recovery,
    ) -> bool:
        """Run ``steps`` in place of ``step``; whether they succeeded and ``step``'s post conditions
        (and a ``check`` step's own condition) hold after them."""

        def run() -> _Tried:
            _, inner = self.steps(steps, names)
            children.extend(inner)
            failed = [r for r in inner if not r.success]
            if failed:
                return _Tried(failed[0].verdict)
            own = (step.args,) if isinstance(step.args, Condition) else ()
            return _Tried(self.judge((*own, *step.post), names))

        return attempt(rung.value, run).verdict.success

    # ------------------------------------------------------------------ one attempt
    def act(
        self, step: Step, names: Names, motion: MotionPlan | None
    ) -> tuple[_Tried, Names, list[StepRecord]]:
        """One attempt of ``step``: its pre conditions, what its type does, its post conditions.
        ``motion`` is a skill's motion planned already (by the ``re_adapt`` rung)."""
        pre = self.judge(step.pre, names)
        if not pre.success:
            return _Tried(pre), names, []
        args = step.args
        inner: list[StepRecord] = []
        if isinstance(args, SkillRun):
            tried = self.skill(step, args, names, motion)
        elif isinstance(args, Move):
            tried = self.move(step, args)
        elif isinstance(args, HANDLING):
            tried = self.handle(step, args, names)
        elif isinstance(args, Perception):
            tried, names = self.perceive(args, names)
        elif isinstance(args, Disturbance):
            tried = self.disturb(args, names)
        elif isinstance(args, Condition):
            tried = _Tried(self.judge((args,), names), rejudge=lambda: self.settled_judge((args,), names))
        elif isinstance(args, ForEach):
            tried = _Tried(DONE)
            for obj in names.get(args.over.name, ()):
                _, records = self.steps(step.children, bind(names, args.item, (obj,)))
                inner.extend(records)
                if not records or not records[-1].success:
                    tried = _Tried(records[-1].verdict if records else _unbound(args.over.name))
                    break
        elif args is None or isinstance(args, Include):
            _, records = self.steps(step.children, names)
            inner.extend(records)
            failed = [r for r in records if not r.success]
            tried = _Tried(failed[0].verdict if failed else DONE)
        else:
            raise unsupported(step)
        verdict = self.judge(step.post, names) if tried.verdict.success and step.post else tried.verdict
        if tried.rejudge is None and not tried.verdict.success:
            return _Tried(verdict, tried.motion), names, inner
        own = tried.rejudge

        def rejudge() -> Verdict:
            """Settle, then judge the step's own judgement and its post conditions again."""
            if own is None:
                self.settle()
            else:
                again = own()
                if not again.success:
                    return again
            return self.judge(step.post, names)

        return _Tried(verdict, tried.motion, rejudge), names, inner

    def execute(self, trajectory: JointTrajectory, until: Guard | None = None) -> StepResult:
        """Execute ``trajectory`` in the world, with the video's frames if there is one, stopping
        early once ``until(t)`` holds (a guarded move)."""
        if self.video is None:
            return self.world.execute(trajectory, until=until)
        return self.world.execute(trajectory, self.video.settings.frame_period_s, self.video, until)

    # ------------------------------------------------------------------ grasping steps
    def seen(self, name: str) -> np.ndarray:
        """Object ``name``'s cloud as the cameras see it now, task frame [m].

        Raises:
            PerceptionError: it is not seen.
        """
        return self.world.perceive(name).cloud

    def footprint(self, ref: ObjectRef, names: Names) -> Footprint:
        """The footprint of the object ``ref`` stands for, as the cameras see it now.

        Raises:
            PerceptionError: it is not seen.
        """
        return Footprint.of_cloud(self.seen(object_of(ref, names) or ref.text))

    def handle(self, step: Step, args: HandlingArgs, names: Names) -> _Tried:
        """Perceive, plan from the arms' configuration now and execute a grasping step."""
        ref = args.container if isinstance(args, Pour) else args.object
        name = object_of(ref, names)
        if name is None:
            return _Tried(_unbound(ref.text))
        try:
            if isinstance(args, Grasp):
                return self.grasp(step, args, name, names)
            hold = self.holds.get(name)
            if hold is None:
                why = f"{name} is not held (its grasp failed or it was released)"
                return _Tried(Verdict.failed(Outcome.NOT_HELD, why, Evidence(message=why)))
            return self.move_held(step, args, names, hold)
        except PerceptionError as exc:
            return _Tried(
                Verdict.failed(
                    Outcome.PERCEPTION_FAILED, f"perception failed ({exc})", Evidence(message=str(exc))
                )
            )

    def grasp(self, step: Step, grasp: Grasp, name: str, names: Names) -> _Tried:
        """Perceive the object and its neighbours, choose and plan a grasp, open the jaws, approach,
        close them by force and judge: both jaws of every grasping arm touch the object."""
        cloud = self.seen(name)
        others = [n for n in self.world.names if n != name and n not in self.holds]
        views = [v.cloud for v in self.world.perceive_many(others).values()]  # one rendering
        obstacles = np.concatenate(views) if views else np.empty((0, 3))
        seen = Footprint.of_cloud(cloud)
        estimate = np.eye(4)
        estimate[:3, 3] = (*seen.centre_xy, seen.bottom_z)  # where an upright object's link frame is
        facing = None if grasp.facing is None else self.footprint(grasp.facing, names).centre_xy
        predictor = Predictor(self.planner, self.scene, self.holds)
        ahead = predictor.lookahead(name, self.after.get(step.id, ()), names)
        motion, hold, choice = self.handling.grasp(
            step, grasp, name, cloud, obstacles, estimate, self.world.joint_positions(), facing, ahead
        )
        if hold is None or choice is None or motion.trajectory is None:
            return _Tried(motion.verdict, motion)
        for arm in hold.arms:
            self.world.open_gripper(arm)
        try:
            self.execute(motion.trajectory)
        except UnsafeTrajectory as exc:
            return _Tried(refusal_verdict(exc), motion)
        jaws = {arm: self.world.close_gripper(arm, 0.0, grasp.force_n) for arm in hold.arms}
        missed = [a for a in hold.arms if not self.world.jaws_on(name, a)]
        evidence = choice.evidence()
        if missed:
            for arm in hold.arms:
                self.world.open_gripper(arm)
            gap = min(jaws[a].width_m for a in missed)
            why = f"the {'+'.join(missed)} jaws do not both touch {name} (closed to {1000 * gap:.1f} mm)"
            return _Tried(
                Verdict.failed(Outcome.NO_GRASP, why, evidence.model_copy(update={"value": gap})), motion
            )
        self.holds[name] = hold
        widths = ", ".join(f"{a} {1000 * jaws[a].width_m:.1f} mm" for a in hold.arms)
        return _Tried(Verdict(True, f"grasped {name} ({widths})", evidence=evidence), motion)

    def move_held(self, step: Step, args: HandlingArgs, names: Names, hold: Hold) -> _Tried:
        """Lift, place, release or pour a held object from where it is now, judged by physics."""
        if isinstance(args, Place):
            return self.place(step, args, names, hold)
        name = hold.object
        q = self.world.joint_positions()
        tcp = self.handling.tcps(q)
        if isinstance(args, Lift):
            legs = lift_legs(tcp, hold, args.height_m, args.hold_s)
        elif isinstance(args, Release):
            for arm in hold.arms:
                self.world.open_gripper(arm)
            del self.holds[name]
            legs = release_legs(tcp, hold, args.retreat_m)
        else:
            assert isinstance(args, Pour)
            into = self.footprint(args.into, names)
            room = self.handling.wrist_room(hold.arms[0], q)
            container = Footprint.of_cloud(self.seen(name))
            poured = pour_legs(
                tcp,
                hold,
                container,
                into,
                args.angle_rad,
                args.hold_s,
                args.clearance_m,
                room,
                self.handling.gripper(hold.arms[0]),
            )
            if poured is None:
                return _Tried(self.handling.no_room(args.angle_rad, hold.arms[0]))
            legs = poured
        motion = self.handling.planned(step, f"{step.type} {name}", q, legs)
        if motion.trajectory is None:
            return _Tried(motion.verdict, motion)
        try:
            self.execute(motion.trajectory)
        except UnsafeTrajectory as exc:
            return _Tried(refusal_verdict(exc), motion)
        if isinstance(args, Lift):
            lifted = self.catalog.predicates.get("lifted")
            return _Tried(lifted.judge(self.world.state(), PredicateArgs(name)), motion)
        if isinstance(args, Release):
            self.settle()
            touching = [a for a in self.world.status(name).touching_arms if a in hold.arms]
            if touching:
                why = f"the {'+'.join(touching)} jaws still touch {name}"
                return _Tried(
                    Verdict.failed(Outcome.NOT_RELEASED, why, Evidence(arms=tuple(touching))), motion
                )
        return _Tried(DONE, motion)

    def place(self, step: Step, place: Place, names: Names, hold: Hold) -> _Tried:
        """Carry the held object over its target and lower it until it touches down, judged by
        physics. Over the target it is looked at again (:class:`LookOver`): seen off it by more
        than :data:`RECENTRE_M`, the arms stop there and the place is planned once more from the
        new cloud (the verdict says by how much it was recentred)."""
        name = hold.object
        if place.on is None:
            assert place.at_xy is not None
            target_xy, top, floor = place.at_xy, 0.0, 0.0
        else:
            below = self.footprint(place.on, names)
            target_xy, top, floor = below.centre_xy, below.top_z, below.bottom_z
        arm = hold.arms[0]
        recentred: np.ndarray | None = None
        while True:
            q = self.world.joint_positions()
            held = Footprint.of_cloud(self.seen(name))
            legs = place_legs(self.handling.tcps(q), hold, held, target_xy, top + place.clearance_m, floor)
            motion = self.handling.planned(step, f"{step.type} {name}", q, legs)
            if motion.trajectory is None:
                return _Tried(motion.verdict, motion)
            landed = self.touch_down(name, hold)
            look: LookOver | None = None
            if recentred is None:
                over = over_time(
                    motion.trajectory, arm, lambda qa: self.handling.tcp(arm, qa), legs[1].targets[arm][:2, 3]
                )
                look = LookOver(lambda: self.seen(name), target_xy, over + LOOK_DELAY_S)
            until = landed if look is None else either(landed, look)
            try:
                result = self.execute(motion.trajectory, until)
            except UnsafeTrajectory as exc:
                return _Tried(refusal_verdict(exc), motion)
            if look is None or look.offset_m is None:
                break
            recentred = look.offset_m
            self.settle()
        if not result.log.stopped:
            why = f"{name} never touched down"
            return _Tried(Verdict.failed(Outcome.GOAL_MISSED, why, Evidence(message=why)), motion)
        if recentred is None:
            return _Tried(DONE, motion)
        off = float(np.linalg.norm(recentred))
        why = f"placed {name}; seen {1000 * off:.0f} mm off over the target, recentred"
        return _Tried(Verdict(True, why, evidence=Evidence(distance_m=off)), motion)

    def touch_down(self, name: str, hold: Hold) -> Guard:
        """A guard that holds once the carried object, having been clear of everything but the
        holding arms, touches something again."""
        clear = False

        def landed(t: float) -> bool:
            nonlocal clear
            touching = self.world.touches_other(name, hold.arms)
            clear = clear or not touching
            return clear and touching

        return landed

    def settle(self) -> None:
        """Let the world come to rest (at most the runner's final settling time)."""
        self.world.settle(REST_DURATION_S, self.runner.settings.final_settle_s)

    def replanner(self, step: Step, run: SkillRun, names: Names) -> Callable[[], _Tried]:
        """:meth:`replan_skill` of these arguments, to be called as an attempt."""
        return lambda: self.replan_skill(step, run, names)

    def replan_skill(self, step: Step, run: SkillRun, names: Names) -> _Tried:
        """The ``re_adapt`` rung: ``run``'s motion adapted to its object as seen now and planned from
        the arms' configuration now. An object the hands still carry (a failed squeeze-and-carry
        leaves a bowl wedged between them, above the table, where the cameras cannot measure it) is
        let go first (:meth:`let_go`)."""
        name = object_of(run.object, names)
        if name is None:
            return _Tried(_unbound(run.object.text))
        if self.world.status(name).held:
            self.let_go(step, name)
        motion = self.planner.skill(step, run, name, self.world.joint_positions(), None)
        return _Tried(motion.verdict, motion)

    def clear_for_grasp(self, step: Step, grasp: Grasp, names: Names) -> None:
        """Before a grasp is tried again, let go of its object (:meth:`let_go`): a missed grasp leaves
        the opened hands over it or against it, and a finger that came down on a rim leaves the
        object leaning on it, so the cameras would see it tilted and partly hidden and the
        candidates would be planned round the hands. From home it is perceived at rest, in the open."""
        name = object_of(grasp.object, names)
        if name is not None:
            self.let_go(step, name)

    def skill(self, step: Step, run: SkillRun, names: Names, motion: MotionPlan | None) -> _Tried:
        """Perceive, adapt and plan (unless ``motion`` is given), execute, settle, judge the pair's goal."""
        if motion is None:
            planned = self.replan_skill(step, run, names)
            if planned.motion is None or not planned.verdict.success:
                return planned
            motion = planned.motion
        name = object_of(run.object, names)
        if name is None or motion.trajectory is None:
            return _Tried(_unbound(run.object.text))
        pair: TaskPair = self.catalog.task_pairs.get(run.pair)
        initial = self.world.pose(name)
        try:
            period = None if self.video is None else self.video.settings.frame_period_s
            done = self.runner.execute_skill(
                self.world, motion.trajectory, name, motion.set_down_s, period, self.video
            )
        except UnsafeTrajectory as exc:
            return _Tried(refusal_verdict(exc), motion)
        peak = done.peak_arm_force_n(name)

        def judge_goal() -> Verdict:
            return self.runner.settle_and_judge(self.world, pair, name, initial, peak)

        return _Tried(judge_goal(), motion, judge_goal)

    def let_go(self, step: Step, name: str) -> None:
        """Let go of object ``name``: the jaws of every arm touching it open (a grasp that held it
        is over; a rim jammed between closed fingers comes free), both arms go home from where they
        are (also when neither touches it), the jaws that were not a grasp's close again (as skills
        run them) and the world settles, so that it drops where it is. A home move that cannot be
        planned or is refused leaves the arms where they are."""
        hold = self.holds.pop(name, None)
        grasping = () if hold is None else hold.arms
        touching = self.world.status(name).touching_arms
        for arm in dict.fromkeys((*grasping, *touching)):
            self.world.open_gripper(arm)
        self.move(step, Move("home", ARMS))
        for arm in touching:
            if arm not in grasping:
                self.world.close_gripper(arm)
        self.settle()

    def move(self, step: Step, move: Move) -> _Tried:
        """Plan the move from the arms' configuration now and execute it."""
        motion = self.planner.move(step, move, self.world.joint_positions())
        if motion.trajectory is None:
            return _Tried(motion.verdict, motion)
        try:
            self.execute(motion.trajectory)
        except UnsafeTrajectory as exc:
            return _Tried(refusal_verdict(exc), motion)
        return _Tried(DONE, motion)

    def disturb(self, disturbance: Disturbance, names: Names) -> _Tried:
        """Sweep the rod through the object; a rod that never touched it fails the step."""
        name = object_of(disturbance.object, names)
        if name is None:
            return _Tried(_unbound(disturbance.object.text))
        period = None if self.video is None else self.video.settings.frame_period_s
        push = self.world.push_with_rod(
            name,
            disturbance.heading_rad,
            disturbance.height_m,
            disturbance.speed_m_s,
            disturbance.travel_m,
            period,
            self.video,
        )
        evidence = Evidence(
            force_n=push.peak_force_n, time_s=push.duration_s, distance_m=push.max_deviation_m
        )
        if not push.touched:
            return _Tried(Verdict.failed(Outcome.GOAL_MISSED, f"the rod missed {name}", evidence))
        self.settle()
        return _Tried(Verdict(True, f"knocked {name} ({push.peak_force_n:.0f} N)", evidence=evidence))

    def perceive(self, perception: Perception, names: Names) -> tuple[_Tried, Names]:
        """Bind the candidates the backend sees now (the first one seen for a single name)."""
        seen: list[str] = []
        problems: list[str] = []
        for name in perception.binding.candidates:
            try:
                self.world.perceive(name, perception.backend)
            except PerceptionError as exc:
                problems.append(f"{name}: {exc}")
                continue
            seen.append(name)
            if not perception.binding.many:
                break
        if not seen:
            message = "; ".join(problems) or "no candidate"
            return _Tried(
                Verdict.failed(
                    Outcome.PERCEPTION_FAILED, f"'{perception.query}' not seen", Evidence(message=message)
                )
            ), names
        return _Tried(Verdict(True, f"{perception.binding.name} = {', '.join(seen)}")), bind(
            names, perception.binding, tuple(seen)
        )


def _unshown(steps: Sequence[Step]) -> Iterable[Step]:
    return steps


def _judged(judge: Callable[[], Verdict]) -> Callable[[], _Tried]:
    """An attempt that only judges again (the ``re_perceive`` rung)."""
    return lambda: _Tried(judge())


def _unbound(text: str) -> Verdict:
    return Verdict.failed(
        Outcome.PERCEPTION_FAILED, f"{text} stands for no object here", Evidence(message=f"{text} unbound")
    )


def run(
    task: Task,
    world: World,
    runner: RolloutRunner | None = None,
    *,
    recovery: bool = True,
    listener: Listener | None = None,
    video: Path | None = None,
    shown: Shown | None = None,
    plugins: pluggy.PluginManager | None = None,
) -> Record:
    """Run ``task`` closed loop in ``world`` (module docstring): settle the world, then each
    top-level step with its recovery ladder until one fails.

    Args:
        task: a loaded task whose primitives are all learned.
        world: the World of the task's scene on its robot.
        runner: the rollout runner of that robot (default: a new one).
        recovery: climb the recovery ladder (``False``: ``--no-recovery``, every failure is final).
        listener: told each step's start and end and each re-plan as they happen.
        video: write an MP4 here (:data:`VIDEO`: 320x240 at 12 frames a second of motion from the
            robot's video camera, and a frame after each step; settling is not filmed), also when
            the run stops on an error.
        shown: iterates the top-level steps while showing the run's progress (default: nothing
            shown).
        plugins: the plugin manager whose predicates and task pairs judge the steps (the one the
            task was loaded with; default: the process-wide one).

    On Ctrl-C (``KeyboardInterrupt``) the backend is told to stop the arms, the video so far is
    written and the interrupt goes on (the listener has had every event until then).

    Raises:
        InputError: a primitive file is missing or malformed, or a step cannot be run (a plugin's
            step type: :func:`~binomap_core.runtime.compose.planning.check_runnable`, before anything
            moves).
    """
    check_runnable(task)
    tic = time.perf_counter()
    own = runner is None
    runner = runner or RolloutRunner(world.adapter)
    recorder: FrameRecorder | None = None
    try:
        world.settle(INITIAL_REST_S, runner.settings.initial_settle_s)
        settings = replace(VideoSettings.for_robot(world.adapter.name), **VIDEO)
        if video is not None:
            recorder = FrameRecorder(world.backend, settings)
        executor = _Executor(world, runner, recovery, listener, recorder, Catalog.build(plugins), task.scene)
        initial = executor.poses()
        executor.tell("start", {"initial_poses": {n: p.to_dict() for n, p in initial.items()}})
        if recorder is not None:
            recorder.capture()
        try:
            _, records = executor.steps(task.steps, NO_NAMES, top=shown or _unshown)
        except KeyboardInterrupt:
            world.backend.stop()
            raise
    finally:
        if recorder is not None and video is not None:
            recorder.write(video)
        if own:
            runner.close()
    return Record(
        task.name,
        world.adapter.name,
        recovery,
        initial,
        tuple(records),
        tuple(executor.replans),
        time.perf_counter() - tic,
    )
