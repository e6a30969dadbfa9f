"""The rollout runner: one trial of a task pair with a task-space bimanual motion, judged by physics.

A trial builds the scene (robot, table, the object in its initial state, settled), plans the
approach, the primitive and the retreat on one timeline through :func:`plan_joint_trajectory`,
executes it by position control (the object is moved by contact only; with
:attr:`RunnerSettings.allow_sleeping`, Bullet may deactivate it while it rests untouched, until a
finger touches it), settles,
and judges the pair's predicate on the settled state.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pybullet

from binomap_adapters.sim.backend import PhysicsSettings, SimBackend
from binomap_core.errors import ConfigError, UnreachablePose, UnsafeTrajectory
from binomap_core.models import ARMS, Arm, BimanualPrimitive, Pose, other_arm
from binomap_core.nominal.model import TrialPlacement
from binomap_core.objects import get_category, link_pose
from binomap_core.robot.description import RobotAdapter
from binomap_core.runtime.execution.clearance import tilt_away
from binomap_core.runtime.execution.refusals import refusal_verdict
from binomap_core.runtime.execution.results import ObjectPose, TrialResult
from binomap_core.runtime.execution.stepping import execute_recorded
from binomap_core.runtime.execution.video import FrameRecorder, VideoSettings
from binomap_core.scenes.predicates import on_table, settle, stacked_on
from binomap_core.tasks.model import REST_DURATION_S, SettledState, TaskPair
from binomap_core.verifiers import Verdict
from binomap_planners.approach import ApproachSettings, Entry, assemble, plan_entry
from binomap_planners.collision import CollisionSettings
from binomap_planners.ik import BimanualIK, IKSettings
from binomap_planners.pipeline import PlannedMotion, plan_joint_trajectory
from binomap_planners.safety import SafetySettings, safety_box
from binomap_planners.timing import TimingError

IK_SETTINGS = IKSettings(position_tolerance_m=5e-4, orientation_tolerance_rad=5e-3)
"""IK tolerances of rollouts: 0.5 mm and 0.3 deg are far below the contact tolerances [m, rad]."""
ARM_GAP_M = 0.005
"""Smallest arm-arm distance the plan keeps: the backend's safety layer refuses closer [m]."""
ARM_ARM_CHECKS = ("arm_arm_collision", "inter_arm_gap")
"""Collision checks that moving the arms to their via poses one at a time can cure."""
OBJECT_LABEL = "object"
"""Contact label of the task's object in the backend's logs."""
SLEEP_THRESHOLD = 1e-8
"""Bullet lets a body sleep once the sum of its squared base velocities [m^2/s^2 + rad^2/s^2]
stays below this for 2 s. Bullet's default, 0.05 (0.2 m/s or rad/s), froze a slowly rocking
bowl at 42 deg; 1e-8 (1e-4 m/s or rad/s) freezes only a body at rest (a resting bowl: 3e-7)."""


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
            such a motion is refused). On the narrow boxes the learned support hand leaned 4-6 deg
            towards the primary and the wrists came 4.5-4.9 mm apart; with these turns the box's
            category row went from 19/70 to 36/70 (tea 0 -> 8, small 0 -> 9 of 10; 34/70 without
            the 9 deg turn).
        allow_sleeping: let Bullet deactivate the trial's objects once they have been still for
            its sleep timeout (2 s); any contact with a moving body (a finger) wakes them. A
            deactivated object's contacts with the fixed table are not computed: the inverted
            bowl's 120 rim contacts cost 1.0 ms of a 1.1 ms step while the arms approach, and one
            bowl learn took 143 s instead of 200 s. Off by default: a woken object's contacts
            start afresh, which changes the outcome of chaotic trials (nominal bowl flip on
            dual_xarm6 16/20 instead of 19/20, face-down basket 17/20 instead of 18/20).
    """

    initial_settle_s: float = 2.0
    final_settle_s: float = 5.0
    collision: CollisionSettings = field(default_factory=lambda: CollisionSettings(min_arm_gap_m=ARM_GAP_M))
    check_collisions: bool = True
    approach: ApproachSettings = field(default_factory=ApproachSettings)
    gap_tilts_deg: tuple[float, ...] = (3.0, 6.0, 9.0)
    allow_sleeping: bool = False

    def __post_init__(self) -> None:
        if self.initial_settle_s <= 0.0 or self.final_settle_s < REST_DURATION_S:
            raise ConfigError("settling times must be positive and the final one at least the rest duration")
        if any(not 0.0 < a <= 15.0 for a in self.gap_tilts_deg):
            raise ConfigError("gap_tilts_deg must each be in (0, 15] deg")


@dataclass(frozen=True)
class TrialSpec:
    """One trial: the pair, the object instance size [m], its placement, the motion and the seed."""

    pair: TaskPair
    size: Mapping[str, float]
    placement: TrialPlacement
    motion: BimanualPrimitive
    seed: int = 0


class RolloutRunner:
    """Runs trials on one robot adapter; backends (one per physics setting) and IK are reused.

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
        self._backends: dict[tuple[float, int], SimBackend] = {}

    def backend(self, pair: TaskPair) -> SimBackend:
        """The backend with the pair's physics settings (built once)."""
        key = (pair.timestep_s, pair.solver_iterations)
        if key not in self._backends:
            physics = PhysicsSettings(timestep_s=pair.timestep_s, solver_iterations=pair.solver_iterations)
            self._backends[key] = SimBackend(self.adapter, physics)
        return self._backends[key]

    def close(self) -> None:
        """Disconnect every backend."""
        for b in self._backends.values():
            b.close()
        self._backends.clear()

    def run(self, spec: TrialSpec, video_path: Path | None = None) -> TrialResult:
        """Run one trial; planning failures are failed trials with their reason, never exceptions."""
        tic = time.perf_counter()
        backend = self.backend(spec.pair)
        backend.reset(spec.seed)
        scene = _spawn(backend, spec, self.settings.allow_sleeping)
        cid = backend.client._client
        bodies = [scene.body, *scene.companions]
        settle(cid, bodies, backend.physics.timestep_s, 0.2, self.settings.initial_settle_s)
        T_task_world = np.linalg.inv(self.adapter.task_to_world())
        initial = link_pose(cid, scene.body)
        recorder = FrameRecorder(backend, self.video) if video_path is not None else None
        refused, peak = self._execute(backend, spec, recorder)
        if refused is not None:
            verdict = refused
            final = link_pose(cid, scene.body)
        else:
            done = settle(
                cid, bodies, backend.physics.timestep_s, REST_DURATION_S, self.settings.final_settle_s
            )
            final = link_pose(cid, scene.body)
            state = SettledState(
                initial_pose=T_task_world @ initial,
                final_pose=T_task_world @ final,
                at_rest=done.at_rest,
                on_table=on_table(cid, scene.body, scene.table),
                touching_grippers=_touching(backend, scene.body),
                peak_force_n=peak,
                companions_final=tuple(T_task_world @ link_pose(cid, c) for c in scene.companions),
                companions_supported=tuple(stacked_on(cid, c, scene.body) for c in scene.companions),
            )
            verdict = spec.pair.judge(state)
        if recorder is not None and video_path is not None:
            recorder.capture()
            recorder.write(video_path)
        return TrialResult(
            seed=spec.seed,
            placement={"x": spec.placement.x, "y": spec.placement.y, "yaw": spec.placement.yaw},
            size=dict(spec.size),
            verdict=verdict,
            wall_s=time.perf_counter() - tic,
            initial_object_pose=ObjectPose.from_matrix(initial),
            final_object_pose=ObjectPose.from_matrix(final),
            peak_force_n=peak,
        )

    def _execute(
        self, backend: SimBackend, spec: TrialSpec, recorder: FrameRecorder | None
    ) -> tuple[Verdict | None, float]:
        """Plan and execute ``spec``'s motion: the verdict of a refusal (None if it ran) and the
        peak object-arm contact force [N]."""
        start = {a: backend.joint_positions(a) for a in ARMS}
        try:
            planned = self.plan(start, spec.motion, backend.safety)
        except (UnreachablePose, UnsafeTrajectory, TimingError) as exc:
            return refusal_verdict(exc), 0.0
        frame_period = self.video.frame_period_s if recorder is not None else None
        try:
            log = execute_recorded(backend, planned.trajectory, frame_period, recorder)
        except UnsafeTrajectory as exc:
            return refusal_verdict(exc), 0.0
        peak = max(
            (
                c.peak_normal_force_n
                for c in log
                if OBJECT_LABEL in (c.body_a, c.body_b) and _is_arm(c.body_a, c.body_b)
            ),
            default=0.0,
        )
        return None, peak

    def plan(
        self, start_q: dict[Arm, np.ndarray], motion: BimanualPrimitive, safety: SafetySettings | None = None
    ) -> PlannedMotion:
        """Approach from ``start_q`` (arm -> (n,) [rad]), ``motion`` and the retreat, timed and
        checked, the approach kept inside the workspace boxes of ``safety`` (the backend's safety
        settings; default ones if omitted). When both arms moving to their via poses at once brings
        them too close, they move one at a time instead (with the same via configurations: the IK
        search for them runs once). When the arms still come within the inter-arm gap and the motion
        has a primary arm, the other (support) hand is turned about its contact point away from the
        primary by each of :attr:`RunnerSettings.gap_tilts_deg` in turn (:func:`tilt_away`).

        Raises:
            UnreachablePose, UnsafeTrajectory, TimingError: as :func:`plan_joint_trajectory` (when
                no turn helps, the untouched motion's refusal).
        """
        try:
            return self._plan_motion(start_q, motion, safety)
        except UnsafeTrajectory as exc:
            if exc.check != "inter_arm_gap" or motion.primary_arm is None:
                raise
            refused = exc
        support = other_arm(motion.primary_arm)
        for angle_deg in self.settings.gap_tilts_deg:
            try:
                turned = tilt_away(motion, support, math.radians(angle_deg))
            except ValueError:
                break
            try:
                return self._plan_motion(start_q, turned, safety)
            except UnsafeTrajectory as exc:
                if exc.check != "inter_arm_gap":
                    break
            except (UnreachablePose, TimingError):
                break
        raise refused

    def _plan_motion(
        self, start_q: dict[Arm, np.ndarray], motion: BimanualPrimitive, safety: SafetySettings | None
    ) -> PlannedMotion:
        approach = self.settings.approach
        boxes = {a: safety_box(self.adapter, a, safety or SafetySettings()) for a in ARMS}
        entry = plan_entry(self.adapter, self.ik, start_q, motion, approach, boxes)
        try:
            return self._plan(entry, approach)
        except UnsafeTrajectory as exc:
            if approach.one_arm_at_a_time or exc.check not in ARM_ARM_CHECKS:
                raise
        return self._plan(entry, replace(approach, one_arm_at_a_time=True))

    def _plan(self, entry: Entry, approach: ApproachSettings) -> PlannedMotion:
        return plan_joint_trajectory(
            self.adapter,
            assemble(self.ik, entry, approach),
            ik=self.ik,
            collisions=self.settings.collision,
            check=self.settings.check_collisions,
        )


@dataclass(frozen=True)
class _Scene:
    body: int
    companions: tuple[int, ...]
    table: int


def _spawn(backend: SimBackend, spec: TrialSpec, allow_sleeping: bool) -> _Scene:
    category = get_category(spec.pair.category)
    T = backend.adapter.task_to_world(spec.placement.matrix())
    pose = Pose.from_matrix(T)
    spawned = category.spawn_object(
        backend.client._client, dict(spec.size), pose, state=spec.pair.initial_state
    )
    backend.labels[spawned.body_id] = OBJECT_LABEL
    for i, c in enumerate(spawned.companion_ids):
        backend.labels[c] = f"load{i}"
    if allow_sleeping:
        for body in (spawned.body_id, *spawned.companion_ids):
            backend.client.changeDynamics(
                body,
                -1,
                activationState=pybullet.ACTIVATION_STATE_ENABLE_SLEEPING,
                sleepThreshold=SLEEP_THRESHOLD,
            )
    table = next(b for b, label in backend.labels.items() if label == "table")
    return _Scene(spawned.body_id, spawned.companion_ids, table)


def _is_arm(a: str, b: str) -> bool:
    return any(label.endswith("_arm") for label in (a, b))


def _touching(backend: SimBackend, body: int) -> tuple[Arm, ...]:
    c = backend.client
    return tuple(arm for arm in ARMS if c.getContactPoints(bodyA=body, bodyB=backend.robots[arm]))
