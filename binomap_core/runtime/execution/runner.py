"""The rollout runner: one trial of a task pair with a task-space bimanual motion, judged by physics.

A trial runs in a :class:`~binomap_core.runtime.world.World` (robot, table, the object in its
initial state, settled): it plans the approach, the primitive and the retreat on one timeline
through :func:`plan_joint_trajectory`, executes it by position control (the object is moved by
contact only; with :attr:`RunnerSettings.allow_sleeping`, Bullet may deactivate it while it rests
untouched, until a finger touches it), settles, and judges the pair's predicate on the settled
state. :meth:`RolloutRunner.run` builds the World of one trial's object; :meth:`RolloutRunner.run_in`
runs in a World built from a scene.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from binomap_adapters.sim.backend import SimBackend
from binomap_core.errors import ConfigError, UnreachablePose, UnsafeTrajectory
from binomap_core.models import ARMS, Arm, BimanualPrimitive, JointTrajectory, PoseTrajectory, other_arm
from binomap_core.nominal.model import TrialPlacement
from binomap_core.objects import get_category
from binomap_core.robot.description import RobotAdapter
from binomap_core.runtime.execution.clearance import tilt_away
from binomap_core.runtime.execution.refusals import refusal_verdict
from binomap_core.runtime.execution.results import ObjectPose, TrialResult
from binomap_core.runtime.execution.set_down import SetDownGuard, SetDownSettings, set_down_start_s
from binomap_core.runtime.execution.video import FrameRecorder, VideoSettings
from binomap_core.runtime.world import PlacedObject, World, WorldLayout
from binomap_core.runtime.world.stepping import Recorder
from binomap_core.runtime.world.world import StepResult
from binomap_core.scenes.model import PhysicsSettings
from binomap_core.tasks.model import REST_DURATION_S, SettledState, TaskPair
from binomap_core.verifiers import Verdict
from binomap_planners.approach import ApproachSettings, Entry, assemble, plan_entry
from binomap_planners.collision import CollisionSettings
from binomap_planners.ik import BimanualIK, IKSettings
from binomap_planners.pipeline import PlannedMotion, WorldMotion, plan_joint_trajectory
from binomap_planners.safety import SafetySettings, safety_box
from binomap_planners.timing import TimingError

IK_SETTINGS = IKSettings(position_tolerance_m=5e-4, orientation_tolerance_rad=5e-3)
"""IK tolerances of rollouts: 0.5 mm and 0.3 deg are far below the contact tolerances [m, rad]."""
ARM_GAP_M = 0.005
"""Smallest arm-arm distance the plan keeps: the backend's safety layer refuses closer [m]."""
ARM_ARM_CHECKS = ("arm_arm_collision", "inter_arm_gap")
"""Collision checks that moving the arms to their via poses one at a time can cure."""
OBJECT_LABEL = "object"
"""Name (and contact label) of the object of a trial that :meth:`RolloutRunner.run` builds."""
INITIAL_REST_S = 0.2
"""How long the object must stay still in the settling before the motion [s]."""


@dataclass(frozen=True)
class RunnerSettings:
    """Settling and checking of a trial.

    Fields:
        initial_settle_s: longest settling of the object before the motion [s].
        final_settle_s: longest settling after the motion, the rest duration included [s].
        collision: the pre-execution collision check (arm-arm, arm-table).
        check_collisions: run that check (off only to watch what a colliding motion would do).
        approach: approach and retreat.
        gap_tilts_deg: turns of the support hand about its contact point, away from the primary, tried
            in order when a motion with a primary arm plans within the inter-arm gap [deg] (none:
            such a motion is refused). A support hand learned leaning a few degrees towards the
            primary brings the wrists within the gap on a narrow object; turned away, it keeps its
            contact point and clears the gap.
        gap_branches: when no turn clears the gap either, each arm in turn (the support first)
            enters on up to this many other IK branches (via configurations), the other arm on its
            own, until a plan keeps the gap [-] (0: none). The Panda's seven joints reach the same
            hand poses with the elbow elsewhere, and the forearm of one arm may pass the other's
            hand closer on one branch than on another.
        set_down: the guarded set-down at the end of a skill's motion (:mod:`.set_down`).
        allow_sleeping: let Bullet deactivate the trial's objects once they have been still for
            its sleep timeout (2 s); any contact with a moving body (a finger) wakes them. A
            deactivated object's contacts with the fixed table are not computed: the inverted
            bowl's rim contacts cost most of a step while the arms approach. Off by default: a
            woken object's contacts start afresh, which changes the outcome of chaotic trials
            (the bowl flip, the face-down basket) against the committed figures.
    """

    initial_settle_s: float = 2.0
    final_settle_s: float = 5.0
    collision: CollisionSettings = field(default_factory=lambda: CollisionSettings(min_arm_gap_m=ARM_GAP_M))
    check_collisions: bool = True
    approach: ApproachSettings = field(default_factory=ApproachSettings)
    gap_tilts_deg: tuple[float, ...] = (3.0, 6.0, 9.0)
    gap_branches: int = 3
    set_down: SetDownSettings = field(default_factory=SetDownSettings)
    allow_sleeping: bool = False

    def __post_init__(self) -> None:
        if self.initial_settle_s <= 0.0 or self.final_settle_s < REST_DURATION_S:
            raise ConfigError("settling times must be positive and the final one at least the rest duration")
        if any(not 0.0 < a <= 15.0 for a in self.gap_tilts_deg):
            raise ConfigError("gap_tilts_deg must each be in (0, 15] deg")
        if self.gap_branches < 0:
            raise ConfigError("gap_branches must be non-negative")


@dataclass(frozen=True)
class TrialSpec:
    """One trial: the pair, the object instance size [m], its placement, the motion and the seed."""

    pair: TaskPair
    size: Mapping[str, float]
    placement: TrialPlacement
    motion: BimanualPrimitive
    seed: int = 0


class RolloutRunner:
    """Runs trials on one robot adapter; backends (one per physics setting, each holding the World
    built on it last) and IK are reused.

    Args:
        adapter: the robot.
        settings: settling, collision check and approach settings.
        video: frame settings (default: :meth:`VideoSettings.for_robot`); frames are rendered only
            when a trial asks for a video.
    """

    def __init__(
        self,
        adapter: RobotAdapter,
        settings: RunnerSettings | None = None,
        video: VideoSettings | None = None,
    ) -> None:
        self.adapter = adapter
        self.settings = settings or RunnerSettings()
        self.video = video or VideoSettings.for_robot(adapter.name)
        self.ik = BimanualIK(adapter, IK_SETTINGS)
        self._backends: dict[PhysicsSettings, SimBackend] = {}

    def backend(self, physics: PhysicsSettings) -> SimBackend:
        """The backend with these physics settings (built once)."""
        if physics not in self._backends:
            self._backends[physics] = self._new_backend(physics)
        return self._backends[physics]

    def _new_backend(self, physics: PhysicsSettings) -> SimBackend:
        return SimBackend(self.adapter, physics)

    def world(self, layout: WorldLayout, seed: int = 0) -> World:
        """A World of ``layout`` on the backend of its physics (the World built there before is
        gone: a backend holds one World at a time)."""
        return World(self.backend(layout.physics), layout, seed, self.settings.allow_sleeping)

    def close(self) -> None:
        """Disconnect every backend."""
        for b in self._backends.values():
            b.close()
        self._backends.clear()

    def run(self, spec: TrialSpec, video_path: Path | None = None) -> TrialResult:
        """Run one trial in a World of its object alone; planning failures are failed trials with
        their reason, never exceptions."""
        tic = time.perf_counter()
        obj = PlacedObject(
            OBJECT_LABEL, spec.pair.category, spec.size, spec.pair.initial_state, spec.placement
        )
        world = self.world(WorldLayout.single(obj, spec.pair.physics), spec.seed)
        result = self.run_in(world, spec.pair, OBJECT_LABEL, spec.motion, spec.seed, video_path)
        return replace(result, wall_s=time.perf_counter() - tic)

    def run_in(
        self,
        world: World,
        pair: TaskPair,
        name: str,
        motion: BimanualPrimitive,
        seed: int,
        video_path: Path | None = None,
    ) -> TrialResult:
        """Run ``motion`` on object ``name`` of a freshly built ``world`` and judge it with ``pair``'s
        predicate: settle, plan and execute, settle, judge. Planning failures are failed trials
        with their reason, never exceptions."""
        tic = time.perf_counter()
        world.settle(INITIAL_REST_S, self.settings.initial_settle_s)
        initial = world.pose(name)
        recorder = FrameRecorder(world.backend, self.video) if video_path is not None else None
        refused, peak = self._execute(world, name, motion, recorder)
        verdict = refused if refused is not None else self.settle_and_judge(world, pair, name, initial, peak)
        final = world.pose(name)
        if recorder is not None and video_path is not None:
            recorder.capture()
            recorder.write(video_path)
        placement = world.layout.object(name).placement
        return TrialResult(
            seed=seed,
            placement={"x": placement.x, "y": placement.y, "yaw": placement.yaw},
            size=dict(world.layout.object(name).size),
            verdict=verdict,
            wall_s=time.perf_counter() - tic,
            initial_object_pose=ObjectPose.from_matrix(initial),
            final_object_pose=ObjectPose.from_matrix(final),
            peak_force_n=peak,
        )

    def settle_and_judge(
        self, world: World, pair: TaskPair, name: str, initial: np.ndarray, peak_force_n: float
    ) -> Verdict:
        """Settle ``world`` after a motion (until the objects rest, at most
        :attr:`RunnerSettings.final_settle_s`) and judge object ``name`` with ``pair``'s predicate,
        ``initial`` being its 4x4 link pose before the motion [m] and ``peak_force_n`` the largest
        object-arm contact force during it [N]."""
        T_task_world = np.linalg.inv(self.adapter.task_to_world())
        done = world.settle(REST_DURATION_S, self.settings.final_settle_s)
        status = world.status(name)
        companions = world.companions(name)
        state = SettledState(
            initial_pose=T_task_world @ initial,
            final_pose=T_task_world @ world.pose(name),
            at_rest=done.at_rest,
            on_table=status.on_table,
            body_centre=_body_centre(world, name),
            touching_grippers=status.touching_arms,
            peak_force_n=peak_force_n,
            companions_final=tuple(T_task_world @ world.pose(c) for c in companions),
            companions_supported=tuple(name in world.status(c).supported_by for c in companions),
        )
        return pair.judge(state)

    def _execute(
        self, world: World, name: str, motion: BimanualPrimitive, recorder: FrameRecorder | None
    ) -> tuple[Verdict | None, float]:
        """Plan and execute ``motion`` on object ``name``: the verdict of a refusal (None if it ran)
        and the peak object-arm contact force [N]."""
        start = world.joint_positions()
        try:
            plan = self.plan_skill(start, motion, world.backend.safety)
        except (UnreachablePose, UnsafeTrajectory, TimingError) as exc:
            return refusal_verdict(exc), 0.0
        frame_period = self.video.frame_period_s if recorder is not None else None
        try:
            done = self.execute_skill(
                world, plan.planned.trajectory, name, self.set_down_start_s(plan), frame_period, recorder
            )
        except UnsafeTrajectory as exc:
            return refusal_verdict(exc), 0.0
        return None, done.peak_arm_force_n(name)

    def set_down_start_s(self, plan: SkillPlan) -> float | None:
        """When ``plan``'s final descent starts [s], if its primitive ends in a set-down to guard."""
        up = self.adapter.task_to_world()[:3, 2]
        return set_down_start_s(plan.planned, up, self.settings.set_down, plan.primitive_from)

    def execute_skill(
        self,
        world: World,
        trajectory: JointTrajectory,
        name: str,
        set_down_s: float | None,
        frame_period_s: float | None = None,
        recorder: Recorder | None = None,
    ) -> SkillExecution:
        """Execute a skill's ``trajectory`` on object ``name`` of ``world``, its set-down guarded from
        ``set_down_s`` [s] (None: unguarded; :mod:`.set_down`): after a stop both hands rise
        straight up, unless that rise cannot be planned or is refused (then they stay).

        Raises:
            UnsafeTrajectory: the safety layer refused ``trajectory``; nothing moved.
        """
        if set_down_s is None:
            return SkillExecution(world.execute(trajectory, frame_period_s, recorder))
        guard = SetDownGuard(world, name, set_down_s, self.settings.set_down)
        motion = world.execute(trajectory, frame_period_s, recorder, guard)
        if guard.stopped_s is None:
            return SkillExecution(motion)
        try:
            rise = world.execute(self._rise(world).trajectory, frame_period_s, recorder)
        except (UnreachablePose, UnsafeTrajectory, TimingError):
            return SkillExecution(motion, guard.stopped_s)
        return SkillExecution(motion, guard.stopped_s, rise)

    def _rise(self, world: World) -> PlannedMotion:
        """Both hands straight up by the set-down's ``rise_m`` from where the arms are, planned.

        Raises:
            UnreachablePose, UnsafeTrajectory, TimingError: it cannot be planned.
        """
        s = self.settings.set_down
        q = world.joint_positions()
        up = self.adapter.task_to_world()[:3, 2]
        n = 10
        times = np.linspace(0.0, s.rise_m / s.rise_speed_m_s, n)
        arms: dict[Arm, PoseTrajectory] = {}
        for a in ARMS:
            poses = np.repeat(self.ik.arms[a].fk(q[a])[None], n, axis=0)
            poses[:, :3, 3] += np.linspace(0.0, s.rise_m, n)[:, None] * up
            arms[a] = PoseTrajectory.from_matrices(times, poses)
        return plan_joint_trajectory(
            self.adapter,
            WorldMotion(arms["left"], arms["right"]),
            ik=self.ik,
            collisions=self.settings.collision,
            check=self.settings.check_collisions,
            seed_q=q,
        )

    def plan(
        self,
        start_q: dict[Arm, np.ndarray],
        motion: BimanualPrimitive,
        safety: SafetySettings | None = None,
        seed_from_start: bool = False,
    ) -> PlannedMotion:
        """:meth:`plan_skill`'s planned motion."""
        return self.plan_skill(start_q, motion, safety, seed_from_start).planned

    def plan_skill(
        self,
        start_q: dict[Arm, np.ndarray],
        motion: BimanualPrimitive,
        safety: SafetySettings | None = None,
        seed_from_start: bool = False,
    ) -> SkillPlan:
        """Approach from ``start_q`` (arm -> (n,) [rad]), ``motion`` and the retreat, timed and
        checked, the approach kept inside the workspace boxes of ``safety`` (the backend's safety
        settings; default ones if omitted). When both arms moving to their via poses at once brings
        them too close, they move one at a time instead (with the same via configurations: the IK
        search for them runs once). When the arms still come within the inter-arm gap and the motion
        has a primary arm, the other (support) hand is turned about its contact point away from the
        primary by each of :attr:`RunnerSettings.gap_tilts_deg` in turn (:func:`tilt_away`). When
        none clears the gap, or the motion has no primary, each arm in turn enters on other IK
        branches (:attr:`RunnerSettings.gap_branches`, :meth:`_branch_entries`).

        With ``seed_from_start`` the IK of the first waypoint is seeded from ``start_q``, so that
        the trajectory starts exactly there (a task's later motions, which start where the last one
        left the arms); otherwise from the home configuration, as a trial from home is planned.

        Returns the planned motion and where in it the primitive starts.

        Raises:
            UnreachablePose, UnsafeTrajectory, TimingError: as :func:`plan_joint_trajectory` (when
                no turn and no branch helps, the untouched motion's refusal).
        """
        first = self._entry(start_q, motion, safety)
        try:
            return self._plan_entry(first, seed_from_start)
        except UnsafeTrajectory as exc:
            if exc.check != "inter_arm_gap":
                raise
            refused = exc
        retries: list[Iterator[Entry]] = []
        arms: tuple[Arm, ...] = ARMS
        if motion.primary_arm is not None:
            retries.append(self._tilted_entries(start_q, motion, safety, first))
            arms = (other_arm(motion.primary_arm), motion.primary_arm)
        retries += [self._branch_entries(start_q, motion, safety, first, arm) for arm in arms]
        for entries in retries:
            planned = self._first_within_gap(entries, seed_from_start)
            if planned is not None:
                return planned
        raise refused

    def _tilted_entries(
        self,
        start_q: dict[Arm, np.ndarray],
        motion: BimanualPrimitive,
        safety: SafetySettings | None,
        refused: Entry,
    ) -> Iterator[Entry]:
        """The entries of ``motion`` with its support hand turned away from the primary by each of
        :attr:`RunnerSettings.gap_tilts_deg` in turn (:func:`tilt_away`; none once a turn cannot be
        made). The primary's motion is unchanged, so it keeps its via configuration in
        ``refused``, the untouched motion's entry."""
        assert motion.primary_arm is not None
        support = other_arm(motion.primary_arm)
        for angle_deg in self.settings.gap_tilts_deg:
            try:
                turned = tilt_away(motion, support, math.radians(angle_deg))
            except ValueError:
                return
            yield self._entry(start_q, turned, safety, found=refused, search=(support,))

    def _branch_entries(
        self,
        start_q: dict[Arm, np.ndarray],
        motion: BimanualPrimitive,
        safety: SafetySettings | None,
        refused: Entry,
        arm: Arm,
    ) -> Iterator[Entry]:
        """The entries of ``motion`` with ``arm`` on other IK branches: each avoids the via
        configurations of ``refused`` (the motion's first entry) and of the entries before it, up to
        :attr:`RunnerSettings.gap_branches` of them, while the other arm keeps its own."""
        avoid: dict[Arm, list[np.ndarray]] = {a: [] for a in ARMS}
        entry = refused
        for _ in range(self.settings.gap_branches):
            avoid[arm].append(entry.goal[arm])
            entry = self._entry(start_q, motion, safety, avoid, refused, (arm,))
            yield entry

    def _first_within_gap(self, entries: Iterator[Entry], seed_from_start: bool) -> SkillPlan | None:
        """The plan of the first of ``entries`` that keeps the inter-arm gap; None when each is
        refused for it, or at the first that cannot be built or planned for another reason
        (unreachable, untimed, unsafe otherwise)."""
        try:
            for entry in entries:
                try:
                    return self._plan_entry(entry, seed_from_start)
                except UnsafeTrajectory as exc:
                    if exc.check != "inter_arm_gap":
                        return None
        except (UnreachablePose, TimingError):
            return None
        return None

    def _entry(
        self,
        start_q: dict[Arm, np.ndarray],
        motion: BimanualPrimitive,
        safety: SafetySettings | None,
        avoid: Mapping[Arm, Sequence[np.ndarray]] | None = None,
        found: Entry | None = None,
        search: Sequence[Arm] = ARMS,
    ) -> Entry:
        """``motion``'s entry (:func:`plan_entry`) inside the safety layer's boxes, the via
        configurations in ``avoid`` ruled out, only the arms in ``search`` searched (the others
        as in ``found``)."""
        boxes = {a: safety_box(self.adapter, a, safety or SafetySettings()) for a in ARMS}
        return plan_entry(
            self.adapter, self.ik, start_q, motion, self.settings.approach, boxes, avoid, found, search
        )

    def _plan_entry(self, entry: Entry, seed_from_start: bool) -> SkillPlan:
        """``entry`` planned with both arms moving to their via poses at once, or one at a time when
        that brings them too close."""
        approach = self.settings.approach
        seed = entry.start_q if seed_from_start else None
        try:
            return self._plan(entry, approach, seed)
        except UnsafeTrajectory as exc:
            if approach.one_arm_at_a_time or exc.check not in ARM_ARM_CHECKS:
                raise
        return self._plan(entry, replace(approach, one_arm_at_a_time=True), seed)

    def _plan(
        self, entry: Entry, approach: ApproachSettings, seed: dict[Arm, np.ndarray] | None
    ) -> SkillPlan:
        planned = plan_joint_trajectory(
            self.adapter,
            assemble(self.ik, entry, approach),
            ik=self.ik,
            collisions=self.settings.collision,
            check=self.settings.check_collisions,
            seed_q=seed,
        )
        first = len(planned.waypoint_times) - len(entry.tail_t) - len(entry.primitive_t) + 1
        return SkillPlan(planned, first)


@dataclass(frozen=True)
class SkillPlan:
    """A skill's ``planned`` motion (the approach, the primitive and the retreat) and the index of
    the primitive's first waypoint in it (``primitive_from``): before it is the approach."""

    planned: PlannedMotion
    primitive_from: int


@dataclass(frozen=True)
class SkillExecution:
    """What a skill's motion did: the ``motion``'s step, when its guarded set-down stopped it
    (``stopped_s`` [s] into it; None: it ran to its end) and the hands' ``rise`` after the stop
    (None: no stop, or the rise could not be planned)."""

    motion: StepResult
    stopped_s: float | None = None
    rise: StepResult | None = None

    def peak_arm_force_n(self, name: str) -> float:
        """The largest object-arm contact force on object ``name`` in one step of the motion or the
        rise [N]."""
        steps = (self.motion,) if self.rise is None else (self.motion, self.rise)
        return max(s.peak_arm_force_n(name) for s in steps)


def _body_centre(world: World, name: str) -> np.ndarray:
    """(3,) the centre of object ``name`` of ``world`` in its link frame [m]."""
    obj = world.layout.object(name)
    return get_category(obj.category).centre(dict(obj.size))
