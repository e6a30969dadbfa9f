"""The nominal-motion registry entry; the trial placement it is built for is
:class:`~binomap_core.scenes.region.TrialPlacement`."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from binomap_core.models import BimanualPrimitive
from binomap_core.robot.description import ArmSpec, RobotAdapter
from binomap_core.scenes.region import TrialPlacement

__all__ = ["HandBuilder", "MotionBuilder", "NominalMotion", "TrialPlacement", "get_nominal_motion"]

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
