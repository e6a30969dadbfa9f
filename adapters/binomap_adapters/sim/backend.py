"""PyBullet execution of joint trajectories: embodiment + table + objects, position control.

Each backend owns its own PyBullet client (``BulletClient``), so several backends in one process
do not interfere. DIRECT (headless) by default; ``gui=True`` opens a window. Nothing is rendered
unless :meth:`SimBackend.render` is called.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet
from scipy.spatial.transform import Rotation

from binomap_adapters.backend import ContactRecord, ExecutionBackend, ExecutionLog, GripperState
from binomap_adapters.sim.jaws import JawCommand, move_jaws
from binomap_core.errors import ConfigError, InputError, SimulationError
from binomap_core.models import ARMS, Arm, JointTrajectory, Pose
from binomap_core.robot.description import BoxSpec, RobotAdapter
from binomap_core.scenes.model import PhysicsSettings
from binomap_core.scenes.state import arm_label
from binomap_core.scenes.world import apply_physics
from binomap_core.sensing.bullet import bullet_client


@dataclass(frozen=True)
class ControlSettings:
    """How the simulated motors drive the robot.

    Fields:
        joint_force_n: force/torque cap of the arms' position controllers [N or N m]; each joint is
            also held to its URDF effort limit (Panda: 87 N m on joints 1-4, 12 N m on 5-7), so
            a hand pressing on an object cannot push harder than the real arm.
        position_gain: position gain of the position controllers [-].
        gripper_force_n: the jaw force of a gripper command that sets no force limit [N]; a reset
            holds every gripper joint closed with this effort [N or N m].
    """

    joint_force_n: float = 500.0
    position_gain: float = 0.3
    gripper_force_n: float = 100.0

    def __post_init__(self) -> None:
        if self.joint_force_n <= 0.0 or self.gripper_force_n <= 0.0 or not 0.0 < self.position_gain <= 1.0:
            raise ConfigError("forces must be positive and position_gain in (0, 1]")


@dataclass(frozen=True, eq=False)
class CameraImage:
    """A rendered frame: rgb (H,W,3) uint8 and depth (H,W) metric [m]."""

    rgb: np.ndarray
    depth_m: np.ndarray


class SimBackend(ExecutionBackend):
    """A PyBullet world with the embodiment of ``adapter`` and its table.

    Args:
        adapter: the robot.
        physics: the world's physics settings.
        control: how the motors drive the robot.
        gui: open a GUI window instead of running headless.
    """

    kind = "simulation"

    def __init__(
        self,
        adapter: RobotAdapter,
        physics: PhysicsSettings | None = None,
        control: ControlSettings | None = None,
        gui: bool = False,
    ) -> None:
        self.adapter = adapter
        self.physics = physics or PhysicsSettings()
        self.control = control or ControlSettings()
        self.client = bullet_client(pybullet.GUI if gui else pybullet.DIRECT)
        self._stop = False
        self.rng = np.random.default_rng(0)
        self.time_s = 0.0
        self.labels: dict[int, str] = {}
        self.robots: dict[Arm, int] = {}
        self._joints: dict[Arm, list[int]] = {}
        self._effort: dict[Arm, list[float]] = {}
        self._grip: dict[Arm, list[int]] = {}
        self._ee: dict[Arm, int] = {}
        self._jaws: dict[Arm, tuple[int, int] | None] = {}
        self.reset(0)

    @property
    def client_id(self) -> int:
        """The PyBullet physics client's id, for the module-level ``pybullet`` calls of the scene
        and perception code (``BulletClient`` keeps it private)."""
        return int(self.client._client)

    # ------------------------------------------------------------------ scene
    def reset(self, seed: int = 0) -> None:
        """Rebuild the scene (embodiment with its finger pads, table, mounts) at home with closed grippers; reseed
        :attr:`rng`. Objects added before are removed: add them again after a reset."""
        c = self.client
        c.resetSimulation()
        apply_physics(self.client_id, self.physics, deterministic_pairs=True)
        self.rng = np.random.default_rng(seed)
        self.time_s = 0.0
        self._stop = False
        self.labels = {}
        emb = self.adapter.embodiment
        for box in (emb.table, *emb.mounts):
            self.labels[self._add_box(box)] = box.name
        for arm in ARMS:
            pose = emb.base_poses[arm]
            body = c.loadURDF(
                emb.urdfs[arm],
                pose.position.tolist(),
                pose.quaternion.tolist(),
                useFixedBase=True,
                flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
            )
            self.robots[arm] = body
            self.labels[body] = arm_label(arm)
            index = {c.getJointInfo(body, j)[12].decode(): j for j in range(c.getNumJoints(body))}
            names = {c.getJointInfo(body, j)[1].decode(): j for j in range(c.getNumJoints(body))}
            spec = emb.arms[arm]
            try:
                self._joints[arm] = [names[n] for n in spec.joint_names]
                self._grip[arm] = [names[n] for n in spec.gripper.joint_names]
                self._ee[arm] = index[spec.ee_frame]
                self._effort[arm] = [
                    self._effort_limit(c.getJointInfo(body, j)[10]) for j in self._joints[arm]
                ]
                pads = [index[n] for n in spec.finger_pads.links] if spec.finger_pads else []
                jaws = spec.gripper.jaw_links
                self._jaws[arm] = (index[jaws[0]], index[jaws[1]]) if jaws is not None else None
            except KeyError as exc:
                raise SimulationError(f"{emb.urdfs[arm]}: no joint or link {exc} for the {arm} arm") from None
            if spec.finger_pads is not None:
                for link in pads:
                    c.changeDynamics(
                        body,
                        link,
                        lateralFriction=spec.finger_pads.lateral_friction,
                        spinningFriction=spec.finger_pads.spinning_friction,
                    )
            self.set_arm_joints(arm, spec.home)
            for j, v in zip(self._grip[arm], spec.gripper.closed, strict=True):
                c.resetJointState(body, j, float(v))
            self.set_gripper(arm, 0.0)

    def _add_box(self, box: BoxSpec) -> int:
        c = self.client
        half = (box.size / 2.0).tolist()
        col = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
        vis = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=[0.6, 0.5, 0.4, 1.0])
        body: int = c.createMultiBody(0.0, col, vis, box.pose.position.tolist(), box.pose.quaternion.tolist())
        return body

    def add_urdf(
        self, path: str | Path, pose: Pose, *, fixed: bool = False, scale: float = 1.0, label: str = ""
    ) -> int:
        """Load a URDF at ``pose`` [m, xyzw] (its link frame); returns the body id.

        Raises:
            SimulationError: the file cannot be loaded.
        """
        try:
            body: int = self.client.loadURDF(
                str(path),
                pose.position.tolist(),
                pose.quaternion.tolist(),
                useFixedBase=fixed,
                globalScaling=scale,
            )
        except pybullet.error as exc:
            raise SimulationError(f"{path}: cannot load URDF ({exc})") from None
        self.labels[body] = label or f"object_{body}"
        return body

    # ------------------------------------------------------------------ state
    def set_arm_joints(self, arm: Arm, q: np.ndarray) -> None:
        """Teleport ``arm``'s joints to ``q`` (n,) [rad] (set-up only, never during a task) and
        hold them there."""
        body = self.robots[arm]
        for j, v in zip(self._joints[arm], q, strict=True):
            self.client.resetJointState(body, j, float(v))
        self._command(arm, np.asarray(q, dtype=np.float64).tolist())

    def set_gripper(self, arm: Arm, opening: float) -> None:
        """Command the jaws of ``arm`` to an opening fraction [-] (0 closed, 1 fully open)."""
        targets = self.adapter.embodiment.arms[arm].gripper.targets(opening)
        self.client.setJointMotorControlArray(
            self.robots[arm],
            self._grip[arm],
            pybullet.POSITION_CONTROL,
            targetPositions=targets.tolist(),
            forces=[self.control.gripper_force_n] * len(targets),
        )

    def open_gripper(self, arm: Arm) -> GripperState:
        """Open ``arm``'s jaws fully with the default jaw force and step until they stop."""
        grip = self.adapter.embodiment.arms[arm].gripper
        return self._move_jaws(arm, 1.0, grip.width_at(1.0), self.control.gripper_force_n)

    def close_gripper(
        self, arm: Arm, width_m: float | None = None, force_n: float | None = None
    ) -> GripperState:
        """Close ``arm``'s jaws to ``width_m`` [m] (None: fully) pressing with at most ``force_n`` per
        jaw [N] (None: :attr:`ControlSettings.gripper_force_n`), and step until they stop.

        The driven gripper joints get the jaw force times the gripper's ``effort_per_newton`` as
        their force cap, so jaws that close on an object squeeze it with that force; the mimic
        joints follow their leaders while the command runs and hold where it leaves them.

        Raises:
            InputError: a width outside the jaws' range or a force that is not positive.
        """
        grip = self.adapter.embodiment.arms[arm].gripper
        force = self.control.gripper_force_n if force_n is None else force_n
        if not (np.isfinite(force) and force > 0.0):
            raise InputError(f"gripper force must be positive, got {force} N", field="force_n")
        opening = 0.0 if width_m is None else grip.opening_for(width_m)
        return self._move_jaws(arm, opening, grip.width_at(opening), force)

    def gripper_width(self, arm: Arm) -> float:
        """The jaw gap of ``arm`` from its gripper joints' positions [m]."""
        grip = self.adapter.embodiment.arms[arm].gripper
        q = np.array([s[0] for s in self.client.getJointStates(self.robots[arm], self._grip[arm])])
        return grip.width_at(grip.opening_of(q))

    def jaw_links(self, arm: Arm) -> tuple[int, int] | None:
        """Link indices of ``arm``'s two jaws in its body (``None`` if the gripper declares none)."""
        return self._jaws[arm]

    def _move_jaws(self, arm: Arm, opening: float, target_width_m: float, force_n: float) -> GripperState:
        move_jaws(
            self.client,
            self.robots[arm],
            self._grip[arm],
            self.adapter.embodiment.arms[arm].gripper,
            JawCommand(opening, force_n, self.control.gripper_force_n, self.control.position_gain),
            self.physics.timestep_s,
            self.step,
        )
        return GripperState(self.gripper_width(arm), target_width_m)

    def _effort_limit(self, urdf_effort: float) -> float:
        """Motor force cap [N or N m]: the URDF's effort limit (0 when it declares none), at most
        :attr:`ControlSettings.joint_force_n`."""
        cap = self.control.joint_force_n
        return min(cap, urdf_effort) if urdf_effort > 0.0 else cap

    def _command(self, arm: Arm, q: list[float]) -> None:
        self._commander()(arm, q)

    def _commander(self) -> Callable[[Arm, list[float]], None]:
        """A function commanding an arm's joint positions [rad], its client call bound once (a
        BulletClient builds a new partial on every attribute access)."""
        control = self.client.setJointMotorControlArray
        gains = {a: [self.control.position_gain] * len(self._joints[a]) for a in self.robots}

        def command(arm: Arm, q: list[float]) -> None:
            control(
                self.robots[arm],
                self._joints[arm],
                pybullet.POSITION_CONTROL,
                targetPositions=q,
                forces=self._effort[arm],
                positionGains=gains[arm],
            )

        return command

    def joint_positions(self, arm: Arm) -> np.ndarray:
        """Current joint positions (n,) [rad]."""
        states = self.client.getJointStates(self.robots[arm], self._joints[arm])
        return np.array([s[0] for s in states])

    def tcp_pose(self, arm: Arm) -> Pose:
        """Current TCP pose in the world [m, xyzw]."""
        return Pose.from_matrix(self.link_pose(arm) @ self.adapter.embodiment.arms[arm].tcp_offset)

    def link_pose(self, arm: Arm) -> np.ndarray:
        """4x4 world pose of ``arm``'s end-effector link frame [m]."""
        st = self.client.getLinkState(self.robots[arm], self._ee[arm], computeForwardKinematics=True)
        T = np.eye(4)
        T[:3, :3] = np.array(self.client.getMatrixFromQuaternion(st[5])).reshape(3, 3)
        T[:3, 3] = st[4]
        return T

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` steps."""
        for _ in range(n):
            self.client.stepSimulation()
            self.time_s += self.physics.timestep_s

    # ------------------------------------------------------------------ execution
    def stop(self) -> None:
        """Stop the running :meth:`execute` at its next step; the arms hold their position."""
        self._stop = True

    def execute(
        self, trajectory: JointTrajectory, after_step: Callable[[float], None] | None = None
    ) -> ExecutionLog:
        """Track ``trajectory`` with position control at the physics rate (targets linearly
        interpolated between samples) and log joints, TCP poses and contacts.

        Joints and TCP poses are logged once per trajectory sample, from the first physics step
        at or after the sample time (samples closer together than one step share that step).
        Contacts are read after every step, so the peak force per body pair is exact.
        ``after_step``, if given, is called after every physics step with the time since the
        start [s] (e.g. to render a frame); it must not step the physics itself.

        Raises:
            UnsafeTrajectory: a safety check failed (see :meth:`ExecutionBackend.check`).
            SimulationError: the trajectory's joints do not match the robot.
        """
        emb = self.adapter.embodiment
        for arm in ARMS:
            if arm not in trajectory.arms or list(trajectory.arms[arm].joint_names) != list(
                emb.arms[arm].joint_names
            ):
                raise SimulationError(f"trajectory joints do not match the {arm} arm of '{emb.name}'")
        c = self.client
        dt = self.physics.timestep_s
        t_rel = trajectory.times - trajectory.times[0]
        n_steps = int(np.ceil(t_rel[-1] / dt - 1e-9)) + 1
        step_t = np.minimum(np.arange(n_steps) * dt, t_rel[-1])
        cmd = {a: _interp(step_t, t_rel, trajectory.arms[a].positions) for a in ARMS}
        cmd_lists = {a: cmd[a].tolist() for a in ARMS}
        log_at = np.clip(np.searchsorted(step_t, t_rel), 0, n_steps - 1)
        # Samples logged after each step: counts[k] of them at step k (usually 0 or 1).
        counts = np.bincount(log_at, minlength=n_steps).tolist()
        tcp_offset = {a: _pose_tuple(emb.arms[a].tcp_offset) for a in ARMS}
        t0 = self.time_s
        times: list[float] = []
        steps_logged: list[int] = []
        joint_rows: dict[Arm, list[tuple[float, ...]]] = {a: [] for a in ARMS}
        tcp_rows: dict[Arm, list[tuple[float, ...]]] = {a: [] for a in ARMS}
        peaks: dict[tuple[str, str], list[float]] = {}
        # Bound methods fetched once: BulletClient builds a new partial on every attribute access.
        get_contacts, get_joints, get_link = c.getContactPoints, c.getJointStates, c.getLinkState
        compose, step, command = c.multiplyTransforms, c.stepSimulation, self._commander()
        pair_keys: dict[tuple[int, int], tuple[str, str] | None] = {}
        self._stop = False
        stopped = False
        for k in range(n_steps):
            if self._stop:
                stopped = True
                break
            for a in ARMS:
                command(a, cmd_lists[a][k])
            step()
            self.time_s += dt
            t = self.time_s - t0
            pts = get_contacts()
            if pts:
                _accumulate_peaks(peaks, pts, self.labels, t, pair_keys)
            if after_step is not None:
                after_step(t)
            if counts[k]:
                for a in ARMS:
                    body = self.robots[a]
                    row = tuple(s[0] for s in get_joints(body, self._joints[a]))
                    link = get_link(body, self._ee[a], computeForwardKinematics=True)
                    pos, quat = compose(link[4], link[5], *tcp_offset[a])
                    for _ in range(counts[k]):
                        joint_rows[a].append(row)
                        tcp_rows[a].append((*pos, *quat))
                for _ in range(counts[k]):
                    times.append(t)
                    steps_logged.append(k)
        if stopped:
            for a in ARMS:
                self._command(a, self.joint_positions(a).tolist())
        n_arm = {a: emb.arms[a].dof for a in ARMS}
        return ExecutionLog(
            times=np.array(times),
            joint_positions={a: np.array(joint_rows[a]).reshape(-1, n_arm[a]) for a in ARMS},
            commanded_positions={a: cmd[a][steps_logged].reshape(-1, n_arm[a]) for a in ARMS},
            tcp_poses={a: np.array(tcp_rows[a]).reshape(-1, 7) for a in ARMS},
            contacts=tuple(ContactRecord(k[0], k[1], v[0], v[1]) for k, v in sorted(peaks.items())),
            stopped=stopped,
        )

    # ------------------------------------------------------------------ rendering
    def render(
        self,
        eye_m: np.ndarray,
        target_m: np.ndarray,
        width: int = 320,
        height: int = 240,
        fov_deg: float = 60.0,
        near_m: float = 0.05,
        far_m: float = 5.0,
    ) -> CameraImage:
        """Render one frame with TinyRenderer from ``eye_m`` looking at ``target_m`` (world, [m])."""
        c = self.client
        view = c.computeViewMatrix(list(map(float, eye_m)), list(map(float, target_m)), [0.0, 0.0, 1.0])
        proj = c.computeProjectionMatrixFOV(fov_deg, width / height, near_m, far_m)
        _, _, rgba, depth, _ = c.getCameraImage(width, height, view, proj, renderer=pybullet.ER_TINY_RENDERER)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
        d = np.asarray(depth, dtype=np.float64).reshape(height, width)
        return CameraImage(rgb, far_m * near_m / (far_m - (far_m - near_m) * d))

    def close(self) -> None:
        """Disconnect the PyBullet client."""
        self.client.disconnect()

    @contextmanager
    def session(self) -> Iterator[SimBackend]:
        """``with backend.session():`` closes the client on exit."""
        try:
            yield self
        finally:
            self.close()


def _interp(t: np.ndarray, tp: np.ndarray, values: np.ndarray) -> np.ndarray:
    out: np.ndarray = np.column_stack([np.interp(t, tp, values[:, j]) for j in range(values.shape[1])])
    return out


def _pose_tuple(T: np.ndarray) -> tuple[list[float], list[float]]:
    """A 4x4 transform [m] as PyBullet's (position, quaternion xyzw) lists."""
    return T[:3, 3].tolist(), Rotation.from_matrix(T[:3, :3]).as_quat().tolist()


def _pair_key(labels: dict[int, str], a: int, b: int) -> tuple[str, str] | None:
    """The sorted label pair of bodies ``a`` and ``b`` (unlabelled ones as ``body_<id>``), or None
    for two bodies of one label."""
    la = labels.get(a) or f"body_{a}"
    lb = labels.get(b) or f"body_{b}"
    if la == lb:
        return None
    return (la, lb) if la < lb else (lb, la)


def _accumulate_peaks(
    peaks: dict[tuple[str, str], list[float]],
    points: tuple,
    labels: dict[int, str],
    t: float,
    keys: dict[tuple[int, int], tuple[str, str] | None],
) -> None:
    """Sum one step's normal forces [N] per labelled body pair; keep each pair's peak force [N] and
    first contact time ``t`` [s] in ``peaks`` (pairs with one label are ignored). ``keys`` caches
    each body id pair's label pair over the steps of one execution."""
    step: dict[tuple[str, str], float] = {}
    for cp in points:
        ids = (cp[1], cp[2])
        if ids in keys:
            key = keys[ids]
        else:
            key = keys[ids] = _pair_key(labels, *ids)
        if key is not None:
            step[key] = step.get(key, 0.0) + cp[9]
    for key, force in step.items():
        entry = peaks.get(key)
        if entry is None:
            peaks[key] = [force, t]
        elif force > entry[0]:
            entry[0] = force
