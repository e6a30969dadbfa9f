"""The persistent World: one execution backend (the robot and its table), the named objects of a
layout and its cameras, in which every step of a task happens.

Building a World resets its backend and creates the objects in the layout's order, each at its
task-frame placement mapped into the robot's world; :meth:`World.reset` does the same again, so a
World rebuilt with the same seed starts bit for bit where the first one did. Nothing steps the
physics but :meth:`World.settle`, :meth:`World.execute`, :meth:`World.push_with_rod` and the gripper
commands (the rod's push drives a rod, never an object, by velocity); reading the state, rendering
and perceiving leave it untouched.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pybullet

from binomap_adapters.backend import ExecutionLog, GripperState
from binomap_adapters.sim.backend import SimBackend
from binomap_core.errors import ConfigError, InputError, PerceptionError
from binomap_core.models import ARMS, Arm, JointTrajectory, Pose
from binomap_core.objects import SpawnedObject, get_category, link_pose
from binomap_core.perception.scene import SceneCloud, segment_object
from binomap_core.robot.description import RobotAdapter
from binomap_core.runtime.world.layout import WorldLayout, moved_camera
from binomap_core.runtime.world.rod import ROD_RADIUS_M, RodPush, drive_rod
from binomap_core.runtime.world.stepping import Guard, Recorder, execute_recorded
from binomap_core.scenes.predicates import SettleResult, settle
from binomap_core.scenes.state import ObjectRecord, ObjectStatus, WorldState, arm_label, read_body
from binomap_core.sensing import RGBDFrame, render_all

ROD_CLEARANCE_M = 0.02
"""Gap between a disturbing rod's start and the object's bounding box [m]."""
SLEEP_THRESHOLD = 1e-8
"""Bullet lets a body sleep once the sum of its squared base velocities [m^2/s^2 + rad^2/s^2]
stays below this for 2 s. Bullet's default, 0.05 (0.2 m/s or rad/s), froze a slowly rocking
bowl at 42 deg; 1e-8 (1e-4 m/s or rad/s) freezes only a body at rest (a resting bowl: 3e-7)."""


@dataclass(frozen=True)
class StepResult:
    """What one executed trajectory did: the backend's ``log`` and the world's ``state`` right after
    it (before any settling)."""

    log: ExecutionLog
    state: WorldState

    def peak_arm_force_n(self, name: str) -> float:
        """The largest summed contact force between object ``name`` and an arm in one step [N]
        (0 if no arm touched it)."""
        arms = {arm_label(a) for a in ARMS}
        return max(
            (
                c.peak_normal_force_n
                for c in self.log.contacts
                if name in (c.body_a, c.body_b) and (c.body_a in arms or c.body_b in arms)
            ),
            default=0.0,
        )


class World:
    """A physical world built once from a layout (:meth:`WorldLayout.from_scene` for a scene file)
    on an execution backend with the layout's physics.

    Args:
        backend: the robot's simulation backend; the World resets it and owns it until the next
            World is built on it.
        layout: physics, objects (task frame) and cameras (task frame).
        seed: the backend's seed.
        allow_sleeping: let Bullet deactivate the objects once they have been still for its sleep
            timeout (2 s); a moving body that touches one wakes it.

    Raises:
        InputError: an object's name is a label of the robot's world (``table``, an arm, a mount),
            or its category or size is invalid.
        ValueError: the backend's physics are not the layout's.
    """

    def __init__(
        self, backend: SimBackend, layout: WorldLayout, seed: int = 0, allow_sleeping: bool = False
    ) -> None:
        if backend.physics != layout.physics:
            raise ConfigError("the backend's physics settings differ from the layout's", field="physics")
        emb = backend.adapter.embodiment
        taken = {emb.table.name, *(m.name for m in emb.mounts), *(arm_label(a) for a in ARMS)}
        for obj in layout.objects:
            if obj.name in taken:
                raise InputError(
                    f"object name '{obj.name}' is taken by the robot's world ({', '.join(sorted(taken))})",
                    field="objects",
                )
        self.backend = backend
        self.layout = layout
        self.allow_sleeping = allow_sleeping
        self._objects: dict[str, SpawnedObject] = {}
        self._bodies: dict[str, int] = {}
        self._records: dict[str, ObjectRecord] = {}
        self.reset(seed)

    def reset(self, seed: int = 0) -> None:
        """Rebuild the world as new: reset the backend (robot at home, grippers closed) with
        ``seed`` and create the objects in the layout's order."""
        backend = self.backend
        backend.reset(seed)
        cid = backend.client_id
        self._objects, self._bodies, self._records = {}, {}, {}
        for obj in self.layout.objects:
            T = self.adapter.task_to_world(obj.placement.matrix())
            category = get_category(obj.category)
            spawned = category.spawn_object(cid, dict(obj.size), Pose.from_matrix(T), obj.material, obj.state)
            backend.labels[spawned.body_id] = obj.name
            self._bodies[obj.name] = spawned.body_id
            for i, c in enumerate(spawned.companion_ids):
                backend.labels[c] = self._companion_label(obj.name, i)
                self._bodies[backend.labels[c]] = c
            if self.allow_sleeping:
                for body in (spawned.body_id, *spawned.companion_ids):
                    backend.client.changeDynamics(
                        body,
                        -1,
                        activationState=pybullet.ACTIVATION_STATE_ENABLE_SLEEPING,
                        sleepThreshold=SLEEP_THRESHOLD,
                    )
            self._objects[obj.name] = spawned
            self._records[obj.name] = ObjectRecord(
                obj.category, category.cavity(dict(obj.size)), self.companions(obj.name)
            )

    # ------------------------------------------------------------------ what is in it
    @property
    def adapter(self) -> RobotAdapter:
        """The robot."""
        return self.backend.adapter

    @property
    def names(self) -> tuple[str, ...]:
        """The objects' names, in the layout's order."""
        return tuple(self._objects)

    def spawned(self, name: str) -> SpawnedObject:
        """The bodies of object ``name``.

        Raises:
            InputError: no such object (the message lists them).
        """
        if name not in self._objects:
            self.layout.object(name)
        return self._objects[name]

    def companions(self, name: str) -> tuple[str, ...]:
        """Labels of the companion bodies of object ``name`` (a basket's load), in order."""
        return tuple(self._companion_label(name, i) for i in range(len(self.spawned(name).companion_ids)))

    def pose(self, label: str) -> np.ndarray:
        """4x4 link pose of the object or companion ``label`` in the robot's world [m].

        Raises:
            InputError: no such body.
        """
        return link_pose(self.backend.client_id, self._body_id(label))

    @staticmethod
    def _companion_label(name: str, index: int) -> str:
        return f"{name}_load{index}"

    def _body_id(self, label: str) -> int:
        if label not in self._bodies:
            raise InputError(
                f"the world has no body '{label}' (bodies: {', '.join(self._bodies)})", field="name"
            )
        return self._bodies[label]

    # ------------------------------------------------------------------ state
    def state(self) -> WorldState:
        """Every object's and companion's pose, velocity and contacts now, and the jaw gaps."""
        b = self.backend
        cid = b.client_id
        bodies = {label: read_body(cid, body, b.labels) for label, body in self._bodies.items()}
        widths = {a: b.gripper_width(a) for a in ARMS}
        return WorldState(bodies, self.adapter.embodiment.table.top_height_m, widths, dict(self._records))

    def touches_other(self, name: str, arms: tuple[Arm, ...] = ()) -> bool:
        """Whether object ``name`` touches, in the last physics step, a body other than ``arms``'
        robots and its own companions (a carried object meeting what it is set down on). One
        contact query of the object, cheap enough to ask after every step of a guarded move.

        Raises:
            InputError: no such object.
        """
        own = self.spawned(name)
        ignore = {*own.companion_ids, *(self.backend.robots[a] for a in arms)}
        return any(c[2] not in ignore for c in self.backend.client.getContactPoints(bodyA=own.body_id))

    def touching_arms(self, name: str) -> tuple[Arm, ...]:
        """The arms that touch object ``name`` in the last physics step. One contact query of the
        object, cheap enough to ask after every step of a guarded move.

        Raises:
            InputError: no such object.
        """
        touched = {c[2] for c in self.backend.client.getContactPoints(bodyA=self.spawned(name).body_id)}
        return tuple(a for a in ARMS if self.backend.robots[a] in touched)

    def jaws_on(self, name: str, arm: Arm) -> bool:
        """Whether both of ``arm``'s jaw links touch object ``name`` in the last physics step (a
        pinch; a thin compliant wall may let the jaws close to within a millimetre of each other).

        Raises:
            InputError: no such object.
        """
        jaws = self.backend.jaw_links(arm)
        if jaws is None:
            return False
        points = self.backend.client.getContactPoints(
            bodyA=self.backend.robots[arm], bodyB=self.spawned(name).body_id
        )
        touching = {c[3] for c in points}
        return all(j in touching for j in jaws)

    def status(self, label: str) -> ObjectStatus:
        """What the world says about object or companion ``label`` now (held, lifted, resting on
        another body, released on the table).

        Raises:
            InputError: no such body.
        """
        self._body_id(label)
        return self.state().status(label)

    def joint_positions(self) -> dict[Arm, np.ndarray]:
        """Each arm's joint positions (n,) [rad]."""
        return {a: self.backend.joint_positions(a) for a in ARMS}

    # ------------------------------------------------------------------ steps
    def settle(self, rest_duration_s: float, max_time_s: float) -> SettleResult:
        """Step until every object and companion has been still for ``rest_duration_s`` [s], or
        ``max_time_s`` [s] has passed."""
        bodies = [i for s in self._objects.values() for i in (s.body_id, *s.companion_ids)]
        return settle(
            self.backend.client_id, bodies, self.backend.physics.timestep_s, rest_duration_s, max_time_s
        )

    def execute(
        self,
        trajectory: JointTrajectory,
        frame_period_s: float | None = None,
        recorder: Recorder | None = None,
        until: Guard | None = None,
    ) -> StepResult:
        """Run ``trajectory`` on the backend (its safety layer checks it first), with a frame from
        ``recorder`` every ``frame_period_s`` [s] if both are given; with ``until``, stop after the
        first physics step at which ``until(t)`` holds, ``t`` being the time since the start [s] (a
        guarded move; the log says ``stopped``).

        Raises:
            UnsafeTrajectory: the safety layer refused it; nothing moved.
        """
        log = execute_recorded(self.backend, trajectory, frame_period_s, recorder, until)
        return StepResult(log, self.state())

    def open_gripper(self, arm: Arm) -> GripperState:
        """Open ``arm``'s jaws fully (the physics steps until they stop)."""
        return self.backend.open_gripper(arm)

    def close_gripper(
        self, arm: Arm, width_m: float | None = None, force_n: float | None = None
    ) -> GripperState:
        """Close ``arm``'s jaws to ``width_m`` [m] (None: fully), squeezing with at most ``force_n``
        per jaw [N] (None: the backend's default); the physics steps until they stop.

        Raises:
            InputError: a width outside the jaws' range or a force that is not positive.
        """
        return self.backend.close_gripper(arm, width_m, force_n)

    def push_with_rod(
        self,
        name: str,
        heading_rad: float,
        bottom_m: float,
        speed_m_s: float,
        travel_m: float,
        frame_period_s: float | None = None,
        recorder: Recorder | None = None,
    ) -> RodPush:
        """Knock object ``name`` with a rod driven by velocity (:func:`drive_rod`): the rod's bottom
        end, ``bottom_m`` [m] above the table top, runs horizontally along ``heading_rad`` [rad]
        (task frame: 0 is +x, away from the demonstrator) from just outside the object's bounding
        box to ``travel_m`` [m] past its centre, at ``speed_m_s`` [m/s], then rises and is removed.

        Raises:
            InputError: no such object.
        """
        body = self._body_id(name)
        lower, upper = (np.asarray(v) for v in self.backend.client.getAABB(body))
        centre = 0.5 * (lower + upper)
        R = self.adapter.task_to_world()[:3, :3]
        heading = R @ np.array([np.cos(heading_rad), np.sin(heading_rad), 0.0])
        reach = 0.5 * float(np.abs(upper - lower)[:2] @ np.abs(heading[:2]))
        z = self.adapter.embodiment.table.top_height_m + bottom_m
        start = centre - (reach + ROD_RADIUS_M + ROD_CLEARANCE_M) * heading
        end = centre + travel_m * heading
        start[2] = end[2] = z
        return drive_rod(self.backend, body, start, end, speed_m_s, frame_period_s, recorder)

    # ------------------------------------------------------------------ perception
    def frames(self, seed: int = 0, limit: int | None = None) -> list[RGBDFrame]:
        """The layout's cameras (the first ``limit`` of them; all if ``None``) rendered as the world
        is now, the robot in view, each camera moved with the task frame into the robot's world."""
        T = self.adapter.task_to_world()
        cameras = [moved_camera(c, T[:3, :3], T[:3, 3]) for c in self.layout.cameras[:limit]]
        return render_all(self.backend.client_id, cameras, None, seed)

    def _behind_the_arms(self, frames: Sequence[RGBDFrame], name: str) -> bool:
        """Whether the centre of object ``name``'s bounding box is hidden by a robot link in every
        frame that it falls in (and falls in at least one): the pixel it projects to shows the
        robot."""
        lower, upper = pybullet.getAABB(self.spawned(name).body_id, physicsClientId=self.backend.client_id)
        centre = 0.5 * (np.asarray(lower) + np.asarray(upper))
        robots = set(self.backend.robots.values())
        pixels = [(f, f.camera.pixel(centre)) for f in frames]
        seen = [int(f.segmentation[px]) in robots for f, px in pixels if px is not None]
        return bool(seen) and all(seen)

    @property
    def labels(self) -> dict[str, int]:
        """Object name -> its body id (the ``sim`` perception backend's labels)."""
        return {n: s.body_id for n, s in self._objects.items()}

    def perceive(self, name: str, backend: str = "sim", seed: int = 0) -> SceneCloud:
        """Render the world's cameras as it is now (the robot in view) and segment object ``name``
        with perception ``backend``; the cloud comes in the task frame [m].

        Raises:
            InputError: no such object.
            PerceptionError: the object is not seen.
            UnknownPluginError: an unknown perception backend.
        """
        return self.perceive_many((name,), backend, seed, skip_unseen=False)[name]

    def perceive_many(
        self, names: Sequence[str], backend: str = "sim", seed: int = 0, *, skip_unseen: bool = True
    ) -> dict[str, SceneCloud]:
        """Objects ``names`` segmented with perception ``backend`` in one rendering of the world's
        cameras as it is now (see :meth:`perceive`); with ``skip_unseen`` an object not seen is
        left out rather than raising.

        Raises:
            InputError: no such object.
            PerceptionError: an object is not seen (without ``skip_unseen``).
            UnknownPluginError: an unknown perception backend.
        """
        placed = {n: self.layout.object(n) for n in names}
        T = self.adapter.task_to_world()
        frames = self.frames(seed)
        labels = self.labels
        table_top = self.adapter.embodiment.table.top_height_m
        out: dict[str, SceneCloud] = {}
        for name, obj in placed.items():
            try:
                cloud = segment_object(frames, labels, name, backend, table_top)
            except PerceptionError as exc:
                if skip_unseen:
                    continue
                if self._behind_the_arms(frames, name):
                    raise PerceptionError(
                        f"{exc}: the robot's arms stand between it and every camera (move them"
                        " away before perceiving, e.g. with a `move: home` step)"
                    ) from None
                raise
            out[name] = SceneCloud(name, obj.category, (cloud - T[:3, 3]) @ T[:3, :3], T)
        return out
