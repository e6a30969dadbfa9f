"""The nominal-motion registry entry and the trial placement it is built for."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.models import BimanualPrimitive


@dataclass(frozen=True)
class TrialPlacement:
    """Where a trial puts the object: (x, y) [m] and yaw [rad] relative to the task-frame origin."""

    x: float
    y: float
    yaw: float

    def __post_init__(self) -> None:
        if not all(math.isfinite(v) for v in (self.x, self.y, self.yaw)):
            raise ValueError("a placement must be finite")

    def matrix(self) -> np.ndarray:
        """The 4x4 pose of the object's footprint centre on the table, task frame [m]."""
        T = np.eye(4)
        T[:3, :3] = Rotation.from_euler("z", self.yaw).as_matrix()
        T[:3, 3] = (self.x, self.y, 0.0)
        return T


MotionBuilder = Callable[[Mapping[str, float], TrialPlacement], BimanualPrimitive]


@dataclass(frozen=True)
class NominalMotion:
    """The nominal motion of one task pair.

    Fields:
        name: the task pair's name.
        build: (size parameters [m], placement) -> the primitive in the task frame; its first
            waypoint is the pre-contact pose of both arms and its last leaves the object free.
        notes: how the motion works, for people.
    """

    name: str
    build: MotionBuilder
    notes: str = ""


def get_nominal_motion(name: str) -> NominalMotion:
    """The registered nominal motion of task pair ``name`` (raises UnknownPluginError)."""
    from binomap_core import plugins

    motion: NominalMotion = plugins.get("nominal_motion", name)
    return motion
