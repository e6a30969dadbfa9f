"""The guarded set-down: a skill's motion that ends by lowering the hands stops when a hand comes
down on the object again after letting go of it, and the hands then rise clear.

A demonstrated set-down lowers the hands with the object between them. When the object leaves the
hands before that (the face-down basket slips out of its second grip and falls the rest of its turn
by itself), it lands where the hands were not planned to be, and the rest of the descent can put a
finger on its rim, tip it and drag it off the table. A real robot's set-down is guarded by the
force it meets; here the guard is the contact the physics reports: from the start of the motion's
final descent, once the object has been free of both arms for :attr:`SetDownSettings.free_s`, the
first arm contact with it stops the motion (the arms hold where they are), and both hands go
straight up by :attr:`SetDownSettings.rise_m`. An object the hands still hold, and one they let go
of and never touch again, run the motion to its end as planned: the guard only reads contacts, so
such a rollout is the one without it, step for step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from binomap_core.errors import ConfigError
from binomap_core.runtime.world import World
from binomap_planners.pipeline import PlannedMotion


@dataclass(frozen=True)
class SetDownSettings:
    """When a set-down is guarded, and how the hands clear the object after a stop.

    Fields:
        drop_m: the least descent of the hands' mean height [m] that makes a motion's end a
            set-down (the face-down basket's is 11 cm, the ball's carry 3 cm).
        step_tolerance_m: how far the hands' mean height may turn back [m] and still count as one
            descent (the learned trajectory's wiggle); the turn between a grip's slow lowering and
            the set-down is 1 mm.
        free_s: how long the object must have been free of both arms [s] before a touch stops the
            motion (a grip's contacts flicker for a step or two).
        rise_m: how far both hands go straight up after a stop [m].
        rise_speed_m_s: the TCP speed of that rise [m/s].
    """

    drop_m: float = 0.05
    step_tolerance_m: float = 0.0005
    free_s: float = 0.1
    rise_m: float = 0.10
    rise_speed_m_s: float = 0.15

    def __post_init__(self) -> None:
        if (
            min(self.drop_m, self.free_s, self.rise_m, self.rise_speed_m_s) <= 0.0
            or self.step_tolerance_m < 0.0
        ):
            raise ConfigError("set-down distances, times and speeds must be positive")


def set_down_start_s(
    planned: PlannedMotion, up: np.ndarray, settings: SetDownSettings, primitive_from: int = 0
) -> float | None:
    """The time [s] at which ``planned``'s final descent starts, or None when its end is no
    set-down.

    The hands' mean height along ``up`` (3,) (the task frame's z in the world) is followed back
    from the end: down the retreat's rise and along the level release to the lowest point, then up
    the descent before it for as long as it keeps rising (within ``settings.step_tolerance_m`` of
    the highest point so far), to where the descent began. A descent of less than
    ``settings.drop_m`` is none, and so is one that starts before waypoint ``primitive_from``
    (where the primitive starts): a motion whose only descent is the approach onto the object
    (a push) sets nothing down.
    """
    heights = np.mean([targets[:, :3, 3] @ up for targets in planned.tcp_targets.values()], axis=0)
    tol = settings.step_tolerance_m
    k = len(heights) - 1
    lowest = k
    while k > 0 and heights[k - 1] <= heights[lowest] + tol:
        k -= 1
        lowest = k if heights[k] < heights[lowest] else lowest
    k = top = lowest
    while k > 0 and heights[k - 1] >= heights[top] - tol:
        k -= 1
        top = k if heights[k] > heights[top] else top
    if top < primitive_from or heights[top] - heights[lowest] < settings.drop_m:
        return None
    return float(planned.waypoint_times[top])


class SetDownGuard:
    """The stop condition of a guarded set-down (module docstring), for object ``name`` of
    ``world``, active from ``start_s`` [s] of the motion; :attr:`stopped_s` is when it fired."""

    def __init__(self, world: World, name: str, start_s: float, settings: SetDownSettings) -> None:
        self.world = world
        self.name = name
        self.start_s = start_s
        self.settings = settings
        self.free_since_s: float | None = None
        self.stopped_s: float | None = None

    def __call__(self, t: float) -> bool:
        """Whether the motion stops after the physics step ending ``t`` [s] into it."""
        if t < self.start_s:
            return False
        if not self.world.touching_arms(self.name):
            if self.free_since_s is None:
                self.free_since_s = t
            return False
        if self.free_since_s is None or t - self.free_since_s < self.settings.free_s:
            self.free_since_s = None
            return False
        self.stopped_s = t
        return True
