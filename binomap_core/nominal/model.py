"""The nominal-motion registry entry and the trial placement it is built for."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.models import BimanualPrimitive
from binomap_core.robot.description import ArmSpec, RobotAdapter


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
HandBuilder = Callable[[Mapping[str, float], TrialPlacement, ArmSpec], BimanualPrimitive]


@dataclass(frozen=True)
class NominalMotion:
    """The nominal motion of one task pair.

    Fields:
        name: the task pair's name.
        build: (size parameters [m], placement) -> the primitive in the task frame; its first
            waypoint is the pre-contact pose of both arms and its last leaves the object free.
        notes: how the motion works, for people.
        for_hand: the same motion fitted to one robot's hand (the arm's declared geometry), for a
            motion whose contacts depend on more than the TCP; ``None`` if none does.
    """

    name: str
    build: MotionBuilder
    notes: str = ""
    for_hand: HandBuilder | None = None

    def primitive(
        self, size: Mapping[str, float], placement: TrialPlacement, adapter: RobotAdapter | None = None
    ) -> BimanualPrimitive:
        """The motion for ``size`` [m] and ``placement``, fitted to ``adapter``'s hand if given and
        the motion has :attr:`for_hand` (both arms of a robot carry the same hand)."""
        if self.for_hand is None or adapter is None:
            return self.build(size, placement)
        return self.for_hand(size, placement, adapter.embodiment.arms["left"])


def get_nominal_motion(name: str) -> NominalMotion:
    """The registered nominal motion of task pair ``name`` (raises UnknownPluginError)."""
    from binomap_core import plugins

    motion: NominalMotion = plugins.get("nominal_motion", name)
    return motion
