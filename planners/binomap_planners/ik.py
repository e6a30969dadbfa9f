"""Inverse kinematics for both arms with placo (pinocchio): seeded, hard joint limits, checked.

Each waypoint is solved from the previous waypoint's solution; the first waypoint tries the home
configuration and then seeded random restarts. A waypoint that stays above the tolerances, or a
joint step above the continuity bound, raises :class:`~binomap_core.errors.UnreachablePose`: no
far-off solution is ever returned.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache

import numpy as np
import placo
from scipy.spatial.transform import Rotation, Slerp

from binomap_core.errors import ConfigError, UnreachablePose
from binomap_core.models import ARMS, Arm, Pose
from binomap_core.robot.description import ArmSpec, RobotAdapter
from binomap_core.robot.frames import invert


@dataclass(frozen=True)
class IKSettings:
    """Settings of the IK solver.

    Fields:
        orientation_weight: weight of the orientation error against the position error [m/rad].
        posture_weight: weight of the regulariser towards the seed configuration [-].
        max_iterations: solver iterations per waypoint when following a path [-].
        first_waypoint_iterations: solver iterations per restart for the first waypoint [-].
        restarts: random restarts for the first waypoint after the home seed [-].
        position_tolerance_m: largest accepted position residual [m].
        orientation_tolerance_rad: largest accepted orientation residual [rad].
        max_joint_step_rad: continuity bound: largest joint change between waypoints [rad].
        homotopy_steps: steps of the straight TCP path from a seed's pose to the first waypoint,
            tried (seed by seed) when no direct solve from the seeds converges [-].
        limit_margin_rad: solutions stay this far inside the position limits [rad].
        seed: seed of the restarts' random configurations.
    """

    orientation_weight: float = 1.0
    posture_weight: float = 1e-6
    max_iterations: int = 40
    first_waypoint_iterations: int = 100
    restarts: int = 8
    position_tolerance_m: float = 1e-4
    orientation_tolerance_rad: float = 1e-3
    max_joint_step_rad: float = 0.35
    homotopy_steps: int = 20
    limit_margin_rad: float = 1e-3
    seed: int = 0

    def __post_init__(self) -> None:
        if self.orientation_weight <= 0.0 or self.posture_weight < 0.0:
            raise ConfigError("orientation_weight must be positive and posture_weight non-negative")
        if min(self.max_iterations, self.first_waypoint_iterations) < 1 or self.restarts < 0:
            raise ConfigError("iteration counts must be >= 1 and restarts >= 0")
        if min(self.position_tolerance_m, self.orientation_tolerance_rad, self.max_joint_step_rad) <= 0.0:
            raise ConfigError("tolerances and max_joint_step_rad must be positive")


MEMO_SIZE = 4096
"""First-waypoint solves an :class:`ArmIK` remembers (then it starts afresh) [-]."""


@dataclass(frozen=True, eq=False)
class ArmIKResult:
    """IK of one arm along a path.

    Fields:
        q: (T,n) joint positions [rad].
        position_residual_m: (T,) [m]; orientation_residual_rad: (T,) [rad].
        iterations: (T,) solver iterations used per waypoint [-].
    """

    q: np.ndarray
    position_residual_m: np.ndarray
    orientation_residual_rad: np.ndarray
    iterations: np.ndarray


@cache
def load_robot(urdf: str) -> placo.RobotWrapper:
    """Load (once per process) a placo robot from a URDF file path (meshes beside it)."""
    return placo.RobotWrapper(urdf, placo.Flags.ignore_collisions)


def _pose_error(T: np.ndarray, T_target: np.ndarray) -> tuple[float, float]:
    """Position [m] and rotation-angle [rad] distance between two 4x4 poses (scalar math: this
    runs once or twice per waypoint, where numpy's per-call overhead dominates)."""
    d = T[:3, 3] - T_target[:3, 3]
    # trace(R^T R_target) is the element-wise dot product of the two rotation blocks.
    cos = 0.5 * (float(np.vdot(T[:3, :3], T_target[:3, :3])) - 1.0)
    return math.sqrt(float(d @ d)), math.acos(min(1.0, max(-1.0, cos)))


class ArmIK:
    """IK of one arm of an embodiment. Arms built on the same URDF share one placo robot, so every
    public call first puts that robot at this arm's base pose and configuration.

    Args:
        arm: ``"left"`` or ``"right"``.
        spec: the arm's declaration.
        urdf: URDF file path.
        base_pose: the URDF root's pose in the world [m, xyzw].
        settings: solver settings.
    """

    def __init__(self, arm: Arm, spec: ArmSpec, urdf: str, base_pose: Pose, settings: IKSettings) -> None:
        self.arm = arm
        self.spec = spec
        self.settings = settings
        self.robot = load_robot(urdf)
        self._T_world_base = base_pose.matrix()
        self._T_tcp_ee = invert(spec.tcp_offset)
        missing = [j for j in spec.joint_names if j not in self.robot.joint_names()]
        if missing:
            raise ConfigError(
                f"{arm} arm: joints {missing} not in the URDF (has {list(self.robot.joint_names())})"
            )
        self._idx = np.array([self.robot.get_joint_offset(j) for j in spec.joint_names])
        self._grip_idx = np.array(
            [self.robot.get_joint_offset(j) for j in spec.gripper.joint_names], dtype=int
        )
        self.solver = placo.KinematicsSolver(self.robot)
        self.solver.mask_fbase(True)
        self.solver.enable_joint_limits(True)
        for name in self.robot.joint_names():
            if name not in spec.joint_names:
                self.solver.mask_dof(name)
        for name, lo, hi in zip(spec.joint_names, spec.lower, spec.upper, strict=True):
            self.robot.set_joint_limits(
                name, float(lo) + settings.limit_margin_rad, float(hi) - settings.limit_margin_rad
            )
        self._attempts: dict[tuple[bool, bytes, bytes], tuple[np.ndarray, float, float, int]] = {}
        self._task = self.solver.add_frame_task(spec.ee_frame, np.eye(4))
        self._task.configure(f"{arm}_ee", "soft", 1.0, settings.orientation_weight)
        self._posture = self.solver.add_joints_task()
        self._posture.configure(f"{arm}_posture", "soft", settings.posture_weight)

    def _activate(self, q: np.ndarray) -> None:
        self.robot.set_T_world_fbase(self._T_world_base)
        state = np.array(self.robot.state.q)
        state[self._idx] = q
        state[self._grip_idx] = self.spec.gripper.closed
        self.robot.state.q = state
        self.robot.update_kinematics()

    def _q(self) -> np.ndarray:
        out: np.ndarray = np.array(self.robot.state.q)[self._idx]
        return out

    def fk(self, q: np.ndarray) -> np.ndarray:
        """4x4 world pose of the TCP [m] at joint positions ``q`` (n,) [rad]."""
        self._activate(np.asarray(q, dtype=np.float64))
        out: np.ndarray = self.robot.get_T_world_frame(self.spec.ee_frame) @ self.spec.tcp_offset
        return out

    def _converge(self, T_ee: np.ndarray, iterations: int) -> tuple[float, float, int]:
        self._task.T_world_frame = T_ee
        self._posture.set_joints(dict(zip(self.spec.joint_names, self._q().tolist(), strict=True)))
        s = self.settings
        err_p = err_o = math.inf
        for it in range(iterations + 1):
            err_p, err_o = _pose_error(self.robot.get_T_world_frame(self.spec.ee_frame), T_ee)
            if (err_p <= s.position_tolerance_m and err_o <= s.orientation_tolerance_rad) or it == iterations:
                return err_p, err_o, it
            self.solver.solve(True)
            self.robot.update_kinematics()
        return err_p, err_o, iterations

    def _solve_first(self, T_ee: np.ndarray, seed_q: np.ndarray) -> tuple[np.ndarray, float, float, int]:
        # Cheapest first: a direct solve from the seed, then from each seeded random restart; the
        # homotopy (a walk of small steps, ~20x the cost) only when no direct solve converges.
        s = self.settings
        rng = np.random.default_rng(s.seed)
        seeds = [seed_q] + [rng.uniform(self.spec.lower, self.spec.upper) for _ in range(s.restarts)]
        best: tuple[np.ndarray, float, float, int] | None = None
        for homotopy in (False, True):
            for start in seeds:
                q, err_p, err_o, it = self._attempt(homotopy, start, T_ee)
                if err_p <= s.position_tolerance_m and err_o <= s.orientation_tolerance_rad:
                    return q, err_p, err_o, it
                if best is None or err_p + err_o < best[1] + best[2]:
                    best = (q, err_p, err_o, it)
        assert best is not None
        return best

    def _attempt(
        self, homotopy: bool, start: np.ndarray, T_ee: np.ndarray
    ) -> tuple[np.ndarray, float, float, int]:
        # One solve of the first waypoint from ``start``, remembered: the solve is a pure function of
        # (start, target) once _activate has set the robot, and the restarts are the same seeds on
        # every call, so a pose that many via seeds try (one out of reach: 9 direct solves and 9
        # homotopies each) is solved from each restart once. The result is the same to the bit.
        key = (homotopy, start.tobytes(), T_ee.tobytes())
        hit = self._attempts.get(key)
        if hit is None:
            err_p, err_o, it = (self._homotopy if homotopy else self._direct)(start, T_ee)
            q = self._q()
            q.setflags(write=False)
            hit = (q, err_p, err_o, it)
            if len(self._attempts) >= MEMO_SIZE:
                self._attempts.clear()
            self._attempts[key] = hit
        return hit

    def _direct(self, start: np.ndarray, T_ee: np.ndarray) -> tuple[float, float, int]:
        self._activate(start)
        return self._converge(T_ee, self.settings.first_waypoint_iterations)

    def _homotopy(self, start: np.ndarray, T_ee: np.ndarray) -> tuple[float, float, int]:
        # Follow a straight TCP path from the seed's pose to the target (slerp on rotation): the
        # solver tracks small steps far more reliably than one large jump.
        self._activate(start)
        T0 = self.robot.get_T_world_frame(self.spec.ee_frame)
        rots = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([T0[:3, :3], T_ee[:3, :3]])))
        a = np.linspace(0.0, 1.0, self.settings.homotopy_steps + 1)[1:]
        steps = np.tile(np.eye(4), (len(a), 1, 1))
        steps[:, :3, :3] = rots(a).as_matrix()
        steps[:, :3, 3] = (1.0 - a)[:, None] * T0[:3, 3] + a[:, None] * T_ee[:3, 3]
        total = 0
        for T in steps:
            _, _, it = self._converge(T, self.settings.max_iterations)
            total += it
        err_p, err_o, it = self._converge(T_ee, self.settings.first_waypoint_iterations)
        return err_p, err_o, total + it

    def solve_path(self, targets: np.ndarray, seed_q: np.ndarray | None = None) -> ArmIKResult:
        """Joint positions for (T,4,4) world TCP targets [m], each seeded from the previous one.

        Args:
            targets: (T,4,4) TCP poses in the robot world [m].
            seed_q: (n,) seed of the first waypoint [rad]; the home configuration if omitted.

        Raises:
            UnreachablePose: a waypoint's residual exceeds the tolerances, or a joint jumps
                more than ``max_joint_step_rad`` between waypoints.
        """
        targets = np.asarray(targets, dtype=np.float64)
        if targets.ndim != 3 or targets.shape[1:] != (4, 4) or len(targets) == 0:
            raise ValueError(f"targets must have shape (T, 4, 4), got {targets.shape}")
        s = self.settings
        T_ee = targets @ self._T_tcp_ee
        n = len(targets)
        q = np.zeros((n, self.spec.dof))
        res_p = np.zeros(n)
        res_o = np.zeros(n)
        iters = np.zeros(n, dtype=int)
        start = self.spec.home if seed_q is None else np.asarray(seed_q, dtype=np.float64)
        q[0], res_p[0], res_o[0], iters[0] = self._solve_first(T_ee[0], start)
        self._check(0, targets[0], res_p[0], res_o[0])
        self._activate(q[0])
        tol_p, tol_o = s.position_tolerance_m, s.orientation_tolerance_rad
        for i in range(1, n):
            res_p[i], res_o[i], iters[i] = self._converge(T_ee[i], s.max_iterations)
            q[i] = self._q()
            if res_p[i] > tol_p or res_o[i] > tol_o:
                self._check_jumps(q[:i], targets, res_p, res_o)
                self._check(i, targets[i], res_p[i], res_o[i])
        self._check_jumps(q, targets, res_p, res_o)
        for arr in (q, res_p, res_o, iters):
            arr.setflags(write=False)
        return ArmIKResult(q, res_p, res_o, iters)

    def _check_jumps(self, q: np.ndarray, targets: np.ndarray, res_p: np.ndarray, res_o: np.ndarray) -> None:
        # The first waypoint of q (m,n) [rad] whose largest joint step exceeds the bound raises.
        step = np.abs(np.diff(q, axis=0))
        over = np.flatnonzero(np.max(step, axis=1, initial=0.0) > self.settings.max_joint_step_rad)
        if len(over) == 0:
            return
        i = int(over[0]) + 1
        j = int(np.argmax(step[i - 1]))
        raise UnreachablePose(
            self.arm,
            i,
            targets[i],
            float(res_p[i]),
            float(res_o[i]),
            reason=f"joint '{self.spec.joint_names[j]}' jumps {step[i - 1, j]:.3f} rad "
            f"(bound {self.settings.max_joint_step_rad} rad)",
        )

    def _check(self, index: int, target: np.ndarray, err_p: float, err_o: float) -> None:
        s = self.settings
        if err_p > s.position_tolerance_m or err_o > s.orientation_tolerance_rad:
            raise UnreachablePose(
                self.arm,
                index,
                target,
                err_p,
                err_o,
                reason=f"tolerance {s.position_tolerance_m * 1000:.2f} mm, "
                f"{np.degrees(s.orientation_tolerance_rad):.2f} deg",
            )


class BimanualIK:
    """IK of both arms of a robot adapter (see :class:`ArmIK`)."""

    def __init__(self, adapter: RobotAdapter, settings: IKSettings | None = None) -> None:
        self.adapter = adapter
        self.settings = settings or IKSettings()
        emb = adapter.embodiment
        self.arms: dict[Arm, ArmIK] = {
            arm: ArmIK(arm, emb.arms[arm], emb.urdfs[arm], emb.base_poses[arm], self.settings) for arm in ARMS
        }

    def solve(
        self, targets: dict[Arm, np.ndarray], seed_q: Mapping[Arm, np.ndarray] | None = None
    ) -> dict[Arm, ArmIKResult]:
        """Solve both arms' (T,4,4) world TCP targets [m], each arm's first waypoint seeded from
        ``seed_q`` (arm -> (n,) [rad]; the home configuration if omitted; see
        :meth:`ArmIK.solve_path`)."""
        return {
            arm: self.arms[arm].solve_path(targets[arm], None if seed_q is None else seed_q[arm])
            for arm in ARMS
        }
