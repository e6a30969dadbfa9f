"""The robot-adapter interface: what a dual-arm embodiment declares.

Units: metres, radians, seconds; quaternions xyzw. Every array field is stored read-only.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from binomap_core.errors import ConfigError, InputError
from binomap_core.models import ARMS, Arm, Pose
from binomap_core.robot.frames import TaskFrameMapping


def frozen_array(value: object, shape: tuple[int, ...], what: str) -> np.ndarray:
    """``value`` as a read-only float64 array of ``shape``.

    Raises:
        ConfigError: wrong shape or a non-finite element.
    """
    arr = np.array(value, dtype=np.float64)
    if arr.shape != shape:
        raise ConfigError(f"{what} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{what} must be finite")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class GripperSpec:
    """The gripper: its joints, their targets for closed and fully open jaws, and how a jaw gap and
    a jaw force map onto them.

    Fields:
        joint_names: the gripper joints (mimic joints included: PyBullet does not enforce mimics).
        closed: (k,) joint positions with the jaws closed [rad or m].
        opened: (k,) joint positions with the jaws fully open [rad or m].
        max_opening_m: distance between the jaws when fully open [m].
        widths_m: (m,) the jaw gap at m opening fractions evenly spaced from 0 (closed) to 1 (open),
            m >= 2, increasing [m]; the gap between the jaw links' collision shapes, which may be
            negative where closed jaws' shapes overlap. Empty (the default): linear from 0 to
            ``max_opening_m``.
        jaw_links: the two URDF links that close on an object, where the gap is measured.
        effort_per_newton: joint effort per newton of jaw force [N/N for prismatic jaws; for
            revolute jaws the moment arm from the driving joint's axis to the grasp point, m].
        mimic: (follower, leader) joint pairs: the follower is held at the opening fraction its
            leader has reached (a linkage's passive joints); every other joint is driven.
    """

    joint_names: tuple[str, ...]
    closed: np.ndarray
    opened: np.ndarray
    max_opening_m: float
    widths_m: np.ndarray = field(default_factory=lambda: np.empty(0))
    jaw_links: tuple[str, str] | None = None
    effort_per_newton: float = 1.0
    mimic: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        k = len(self.joint_names)
        object.__setattr__(self, "closed", frozen_array(self.closed, (k,), "gripper closed"))
        object.__setattr__(self, "opened", frozen_array(self.opened, (k,), "gripper opened"))
        if not self.max_opening_m > 0.0:
            raise ConfigError("max_opening_m must be positive")
        raw = np.asarray(self.widths_m, dtype=np.float64).ravel()
        widths = frozen_array(
            (0.0, self.max_opening_m) if raw.size == 0 else raw, (max(raw.size, 2),), "widths_m"
        )
        if len(widths) < 2 or np.any(np.diff(widths) <= 0.0) or widths[-1] <= 0.0:
            raise ConfigError("gripper widths_m must hold at least 2 increasing widths, the last positive")
        object.__setattr__(self, "widths_m", widths)
        if not (np.isfinite(self.effort_per_newton) and self.effort_per_newton > 0.0):
            raise ConfigError("gripper effort_per_newton must be positive")
        followers = [f for f, _ in self.mimic]
        names = set(self.joint_names)
        if len(set(followers)) != len(followers) or any(
            f not in names or lead not in names or lead in followers for f, lead in self.mimic
        ):
            raise ConfigError(
                "gripper mimic pairs must name gripper joints, each follower once, no leader following"
            )
        span = dict(zip(self.joint_names, self.opened - self.closed, strict=True))
        if any(span[lead] == 0.0 for _, lead in self.mimic):
            raise ConfigError("a gripper mimic leader must move between closed and opened")

    def targets(self, opening: float) -> np.ndarray:
        """Joint targets (k,) [rad or m] for an opening fraction in [0, 1] [-] (0 closed, 1 open).

        The map is linear in joint space (an approximation for linkage grippers).

        Raises:
            ValueError: ``opening`` outside [0, 1].
        """
        if not 0.0 <= opening <= 1.0:
            raise ValueError(f"gripper opening must be in [0, 1], got {opening}")
        out: np.ndarray = self.closed + opening * (self.opened - self.closed)
        return out

    def _fractions(self) -> np.ndarray:
        return np.linspace(0.0, 1.0, len(self.widths_m))

    def width_at(self, opening: float) -> float:
        """The jaw gap at an opening fraction [-] (clipped to [0, 1]) [m]."""
        return float(np.interp(opening, self._fractions(), self.widths_m))

    def opening_for(self, width_m: float) -> float:
        """The opening fraction [-] whose jaw gap is ``width_m`` [m].

        Raises:
            InputError: ``width_m`` is negative or wider than the fully open jaws.
        """
        widest = float(self.widths_m[-1])
        if not 0.0 <= width_m <= widest:
            raise InputError(f"gripper width {width_m:.4f} m is outside [0, {widest:.4f}] m", field="width_m")
        return float(np.interp(width_m, self.widths_m, self._fractions()))

    def opening_of(self, positions: np.ndarray) -> float:
        """The opening fraction [-] of gripper joint positions (k,) [rad or m]: the mean over the
        driven joints (those that follow no other), clipped to [0, 1]."""
        followers = {f for f, _ in self.mimic}
        driven = [i for i, n in enumerate(self.joint_names) if n not in followers]
        span = self.opened[driven] - self.closed[driven]
        moving = np.abs(span) > 0.0
        fractions = (np.asarray(positions)[driven][moving] - self.closed[driven][moving]) / span[moving]
        return float(np.clip(np.mean(fractions), 0.0, 1.0)) if fractions.size else 0.0


@dataclass(frozen=True)
class FingerPads:
    """The contact material of the fingers' pads, set in simulation over what the URDF declares.

    Fields:
        links: the URDF links the pads are on.
        lateral_friction: Coulomb friction coefficient [-] (PyBullet combines two bodies'
            coefficients by multiplying them).
        spinning_friction: torsional friction about the contact normal [m] (PyBullet's unit).
    """

    links: tuple[str, ...]
    lateral_friction: float
    spinning_friction: float = 0.0

    def __post_init__(self) -> None:
        if not self.links or len(set(self.links)) != len(self.links):
            raise ConfigError("finger pad links must be non-empty and unique")
        if not (np.isfinite(self.lateral_friction) and self.lateral_friction > 0.0):
            raise ConfigError("finger pad lateral_friction must be positive")
        if not (np.isfinite(self.spinning_friction) and self.spinning_friction >= 0.0):
            raise ConfigError("finger pad spinning_friction must be non-negative")


@dataclass(frozen=True, eq=False)
class ArmSpec:
    """One arm: joints, limits, end effector, TCP and gripper.

    Fields:
        joint_names: the n actuated arm joints, in column order.
        lower, upper: (n,) position limits [rad].
        max_velocity: (n,) [rad/s]; max_acceleration: (n,) [rad/s^2]; max_jerk: (n,) [rad/s^3].
        ee_frame: the URDF link the TCP is attached to.
        tcp_offset: 4x4 transform ee_frame -> TCP [m]; the TCP's z axis is the approach axis and
            its y axis the jaws' closing axis.
        home: (n,) home configuration [rad], inside the limits.
        gripper: the opening control.
        finger_half_extents_m: (3,) half extents, along the TCP's x, y and z axes, of the box
            around the closed fingers that touches objects in non-prehensile work [m]; the
            distance from the TCP to the contact surface in a direction is this box's support.
        symmetric_jaws: the closed jaws look the same turned half about the approach axis, so a
            planner may use either orientation for a non-prehensile contact.
        palm_above_tcp_m: height above the TCP, along the approach axis, from which the hand (the
            palm) sticks out past the closed fingers' side faces by more than their half depth, so
            that it presses a flat wall those faces touch [m]; ``None`` if it is not declared. A
            side grip keeps a flat wall's edge below that height.
        finger_pads: the fingers' contact material, for a URDF that declares none (PyBullet then
            uses a friction of 0.5); ``None`` keeps the URDF's.
    """

    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    max_jerk: np.ndarray
    ee_frame: str
    tcp_offset: np.ndarray
    home: np.ndarray
    gripper: GripperSpec
    finger_half_extents_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    symmetric_jaws: bool = True
    palm_above_tcp_m: float | None = None
    finger_pads: FingerPads | None = None

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        if n == 0 or len(set(self.joint_names)) != n:
            raise ConfigError("joint_names must be non-empty and unique")
        for name in ("lower", "upper", "max_velocity", "max_acceleration", "max_jerk", "home"):
            object.__setattr__(self, name, frozen_array(getattr(self, name), (n,), name))
        object.__setattr__(self, "tcp_offset", frozen_array(self.tcp_offset, (4, 4), "tcp_offset"))
        extents = frozen_array(self.finger_half_extents_m, (3,), "finger_half_extents_m")
        if np.any(extents < 0.0):
            raise ConfigError("finger_half_extents_m must be non-negative")
        if self.palm_above_tcp_m is not None and not self.palm_above_tcp_m > 0.0:
            raise ConfigError("palm_above_tcp_m must be positive (or None)")
        object.__setattr__(self, "finger_half_extents_m", extents)
        if np.any(self.lower >= self.upper):
            raise ConfigError("every lower position limit must be below its upper limit")
        for name in ("max_velocity", "max_acceleration", "max_jerk"):
            if np.any(getattr(self, name) <= 0.0):
                raise ConfigError(f"{name} must be positive")
        if np.any(self.home < self.lower) or np.any(self.home > self.upper):
            raise ConfigError("home must lie inside the position limits")
        rot = self.tcp_offset[:3, :3]
        if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-9) or not np.allclose(
            self.tcp_offset[3], [0, 0, 0, 1]
        ):
            raise ConfigError("tcp_offset must be a rigid transform")

    @property
    def dof(self) -> int:
        """Number of arm joints [-]."""
        return len(self.joint_names)


@dataclass(frozen=True, eq=False)
class BoxSpec:
    """A static box in the world (table, pedestal, torso).

    Fields:
        name: a label for logs.
        size: (3,) full extents along the box's own x, y, z [m].
        pose: pose of the box centre in the robot world [m, xyzw].
    """

    name: str
    size: np.ndarray
    pose: Pose

    def __post_init__(self) -> None:
        object.__setattr__(self, "size", frozen_array(self.size, (3,), "box size"))
        if np.any(self.size <= 0.0):
            raise ConfigError("box size must be positive")

    @property
    def top_height_m(self) -> float:
        """World height of the top face, for an upright box [m]."""
        return float(self.pose.position[2] + self.size[2] / 2.0)


@dataclass(frozen=True, eq=False)
class WorkspaceBox:
    """An axis-aligned box in the task frame where an arm's TCP is expected to work [m]."""

    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "lower", frozen_array(self.lower, (3,), "workspace lower"))
        object.__setattr__(self, "upper", frozen_array(self.upper, (3,), "workspace upper"))
        if np.any(self.lower >= self.upper):
            raise ConfigError("workspace lower corner must be below the upper corner")

    def contains(self, points: np.ndarray) -> np.ndarray:
        """(N,) bool: which of the (N,3) task-frame points [m] lie inside."""
        p = np.atleast_2d(points)
        inside: np.ndarray = np.all((p >= self.lower) & (p <= self.upper), axis=1)
        return inside


@dataclass(frozen=True, eq=False)
class Embodiment:
    """A complete dual-arm robot in its world.

    Fields:
        name: registry name.
        urdfs: arm -> URDF file path (meshes beside it).
        base_poses: arm -> pose of the URDF root in the robot world [m, xyzw].
        arms: arm -> :class:`ArmSpec`.
        table: the table box; its top face is the task frame's z = 0 plane.
        mounts: other static boxes (pedestals, torso), loaded into the simulation.
        workspaces: arm -> the task-frame box its TCP works in [m].
        task_frame: the task-frame mapping (task -> world, axis order, hand -> TCP rotation).
    """

    name: str
    urdfs: dict[Arm, str]
    base_poses: dict[Arm, Pose]
    arms: dict[Arm, ArmSpec]
    table: BoxSpec
    workspaces: dict[Arm, WorkspaceBox]
    task_frame: TaskFrameMapping
    mounts: tuple[BoxSpec, ...] = field(default=())

    def __post_init__(self) -> None:
        for what in ("urdfs", "base_poses", "arms", "workspaces"):
            keys = set(getattr(self, what))
            if keys != set(ARMS):
                raise ConfigError(f"{what} must have exactly the arms {ARMS}, got {sorted(keys)}")
        origin_z = float(self.task_frame.T_world_task[2, 3])
        if abs(origin_z - self.table.top_height_m) > 1e-9:
            raise ConfigError(
                f"the task-frame origin (z={origin_z:.4f} m) must lie on the table top "
                f"(z={self.table.top_height_m:.4f} m)"
            )


class RobotAdapter(ABC):
    """A dual-arm robot as binomap sees it: an :class:`Embodiment` plus frame helpers.

    Subclasses set ``name`` and implement :meth:`build_embodiment`; the result is cached.
    """

    name: str = ""

    @abstractmethod
    def build_embodiment(self) -> Embodiment:
        """Declare the robot (URDFs, base poses, limits, table, workspaces, task frame)."""

    @cached_property
    def embodiment(self) -> Embodiment:
        """The declared embodiment (built once)."""
        emb = self.build_embodiment()
        if emb.name != self.name:
            raise ConfigError(f"adapter '{self.name}' built an embodiment named '{emb.name}'")
        return emb

    def task_to_world(self, T_task_object_origin: np.ndarray | None = None) -> np.ndarray:
        """World pose (4x4) [m] of the task frame of an object.

        Args:
            T_task_object_origin: 4x4 pose of the object's task-frame origin relative to the
                nominal task frame (the centre of the placement region) [m]; identity if omitted.
        """
        return self.embodiment.task_frame.task_to_world(T_task_object_origin)

    def hand_to_tcp_world(
        self, hand_poses_task: np.ndarray, T_task_object_origin: np.ndarray | None = None
    ) -> np.ndarray:
        """Map (T,4,4) hand-frame poses in the task frame to (T,4,4) TCP poses in the world [m]."""
        return self.embodiment.task_frame.hand_to_tcp_world(hand_poses_task, T_task_object_origin)

    def tcp_world_to_hand(
        self, tcp_poses_world: np.ndarray, T_task_object_origin: np.ndarray | None = None
    ) -> np.ndarray:
        """Inverse of :meth:`hand_to_tcp_world` [m]."""
        return self.embodiment.task_frame.tcp_world_to_hand(tcp_poses_world, T_task_object_origin)

    def contact_surface_offset(self, arm: Arm, R_task_hand: np.ndarray, direction_task: np.ndarray) -> float:
        """Distance from the TCP to the closed fingers' surface facing ``direction_task`` [m].

        Args:
            arm: the arm.
            R_task_hand: 3x3 orientation of Algorithm 1's hand frame in the task frame.
            direction_task: (3,) direction in the task frame (need not be unit) [-].
        """
        d = np.asarray(direction_task, dtype=np.float64)
        norm = float(np.linalg.norm(d))
        if norm == 0.0:
            raise ValueError("direction_task must be non-zero")
        R_task_tcp = np.asarray(R_task_hand) @ self.embodiment.task_frame.R_hand_tcp
        u = R_task_tcp.T @ (d / norm)
        return float(np.abs(u) @ self.embodiment.arms[arm].finger_half_extents_m)
