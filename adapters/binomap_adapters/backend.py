"""The execution-backend interface (simulation or a real robot) and its execution log."""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from binomap_core.models import Arm, JointTrajectory
from binomap_core.robot.description import RobotAdapter
from binomap_planners.safety import BackendKind, SafetyReport, SafetySettings, check_trajectory


@dataclass(frozen=True)
class ContactRecord:
    """Contacts between two bodies during an execution.

    Fields:
        body_a, body_b: the body labels (e.g. ``left_arm``, ``table``, ``object_3``), sorted.
        peak_normal_force_n: largest summed normal force between them in one step [N].
        first_contact_s: time of the first contact [s].
    """

    body_a: str
    body_b: str
    peak_normal_force_n: float
    first_contact_s: float


@dataclass(frozen=True, eq=False)
class ExecutionLog:
    """What an execution did.

    Fields:
        times: (K,) log times [s].
        joint_positions: arm -> (K,n) executed joint positions [rad].
        commanded_positions: arm -> (K,n) commanded joint positions [rad].
        tcp_poses: arm -> (K,7) executed TCP poses, position [m] + quaternion xyzw.
        contacts: one record per body pair that touched.
        stopped: the execution was stopped before the end.
    """

    times: np.ndarray
    joint_positions: dict[Arm, np.ndarray]
    commanded_positions: dict[Arm, np.ndarray]
    tcp_poses: dict[Arm, np.ndarray]
    contacts: tuple[ContactRecord, ...]
    stopped: bool = False

    @property
    def peak_force_n(self) -> float:
        """The largest contact force of any pair [N] (0 without contact)."""
        return max((c.peak_normal_force_n for c in self.contacts), default=0.0)

    def max_tracking_error_rad(self) -> float:
        """Largest |executed - commanded| joint position over the log [rad]."""
        return max(
            float(np.max(np.abs(self.joint_positions[a] - self.commanded_positions[a])))
            for a in self.joint_positions
        )


GRIP_TOLERANCE_M = 0.002
"""Jaws that stop further than this from their target width have closed on something [m]."""


@dataclass(frozen=True)
class GripperState:
    """Where a gripper command left the jaws: the gap they reached and the gap they were sent to [m]."""

    width_m: float
    target_width_m: float

    @property
    def blocked(self) -> bool:
        """The jaws stopped more than :data:`GRIP_TOLERANCE_M` short of their target (closing on an
        object, or opening against one)."""
        return abs(self.width_m - self.target_width_m) > GRIP_TOLERANCE_M


class ExecutionBackend(ABC):
    """Something that executes a :class:`JointTrajectory`: the simulation or a real robot.

    A subclass declares ``kind`` (``"real"`` unless it says ``"simulation"``) and ``adapter``, and
    implements :meth:`reset`, :meth:`execute`, :meth:`stop` and the gripper commands
    (:meth:`open_gripper`, :meth:`close_gripper`).
    Every subclass's :meth:`execute` is wrapped so that :meth:`check` runs first: a trajectory
    that fails a safety check raises :class:`~binomap_core.errors.UnsafeTrajectory` before
    anything moves, and there is no way around it on a real backend (``safety.allow_override``
    is honoured by a simulation only). Set :attr:`safety` (e.g. with the object's pose) before
    executing.
    """

    kind: ClassVar[BackendKind] = "real"
    adapter: RobotAdapter
    safety: SafetySettings = SafetySettings()

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        if cls.kind not in ("simulation", "real"):
            raise TypeError(f"{cls.__name__}.kind must be 'simulation' or 'real', got {cls.kind!r}")
        run = cls.__dict__.get("execute")
        if run is not None:
            cls.execute = _checked(run)  # type: ignore[method-assign]

    def check(self, trajectory: JointTrajectory) -> SafetyReport:
        """Run the safety layer (:func:`binomap_planners.safety.check_trajectory`) on ``trajectory``.

        Raises:
            UnsafeTrajectory: the first violation, unless overridden on a simulation.
        """
        return check_trajectory(self.adapter, trajectory, self.safety, backend_kind=self.kind)

    @abstractmethod
    def reset(self, seed: int = 0) -> None:
        """Bring the robot to its home configuration and reseed; deterministic for a seed."""

    @abstractmethod
    def execute(self, trajectory: JointTrajectory) -> ExecutionLog:
        """Track ``trajectory`` and return what happened."""

    @abstractmethod
    def stop(self) -> None:
        """Stop motion as soon as possible (the current ``execute`` returns ``stopped=True``)."""

    @abstractmethod
    def open_gripper(self, arm: Arm) -> GripperState:
        """Open ``arm``'s jaws fully (the gripper's widest ``widths_m``) and return once they stop."""

    @abstractmethod
    def close_gripper(
        self, arm: Arm, width_m: float | None = None, force_n: float | None = None
    ) -> GripperState:
        """Close ``arm``'s jaws to ``width_m`` [m] (None: fully), squeezing what they meet with at most
        ``force_n`` per jaw [N] (None: the backend's default), and return once they stop.

        Raises:
            InputError: ``width_m`` outside the jaws' range or ``force_n`` not positive.
        """


def _checked(run: Callable[..., ExecutionLog]) -> Callable[..., ExecutionLog]:
    @functools.wraps(run)
    def execute(self: ExecutionBackend, trajectory: JointTrajectory, **options: Any) -> ExecutionLog:
        self.check(trajectory)
        return run(self, trajectory, **options)

    return execute
