"""The execution-backend interface (simulation or a real robot) and its execution log."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from binomap_core.models import Arm, JointTrajectory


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


class ExecutionBackend(ABC):
    """Something that executes a :class:`JointTrajectory`: the simulation or a real robot."""

    @abstractmethod
    def reset(self, seed: int = 0) -> None:
        """Bring the robot to its home configuration and reseed; deterministic for a seed."""

    @abstractmethod
    def execute(self, trajectory: JointTrajectory) -> ExecutionLog:
        """Track ``trajectory`` and return what happened."""

    @abstractmethod
    def stop(self) -> None:
        """Stop motion as soon as possible (the current ``execute`` returns ``stopped=True``)."""
