"""How much of one object's contents (its companion bodies: a pitcher's water) lies inside another
object's cavity, read from a world's state."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from binomap_core.errors import InputError
from binomap_core.scenes.state import WorldState


@dataclass(frozen=True)
class Containment:
    """``inside`` of the ``total`` companion bodies of the source object have their centre of mass
    inside the container's cavity."""

    inside: int
    total: int

    @property
    def fraction(self) -> float:
        """``inside / total`` [-]."""
        return self.inside / self.total


def containment(state: WorldState, container: str, source: str) -> Containment:
    """Count the companion bodies of object ``source`` whose centre of mass lies inside the cavity
    of object ``container`` (:meth:`~binomap_core.objects.cavity.Cavity.contains`, in the
    container's body frame as it is now, tilted or not).

    Raises:
        InputError: either object is unknown, ``container`` has no cavity (a closed or solid
            object), or ``source`` has no companion bodies.
    """
    cavity = state.record(container).cavity
    if cavity is None:
        raise InputError(
            f"'{container}' ({state.record(container).category}) has no open cavity to hold anything",
            field="object",
        )
    labels = state.record(source).companions
    if not labels:
        raise InputError(
            f"'{source}' ({state.record(source).category}) has no contents (no companion bodies)",
            field="other",
        )
    T = state.body(container).pose
    centres = np.array([state.body(label).centre_of_mass_m for label in labels])
    local = (centres - T[:3, 3]) @ T[:3, :3]
    return Containment(int(cavity.contains(local).sum()), len(labels))
