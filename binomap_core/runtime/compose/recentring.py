"""Looking again at a carried object once it is over its place target.

``place`` plans its carry from the held object's cloud as the cameras saw it before the carry. At
the table's near end the default cameras' view is cut (it ends about 0.35 m from the table's
centre), so the cloud of a bowl lifted there lacks its near side and its rim centre is 4-5 cm off:
the bowl is then carried that far off its target and set down on the rim of the bowl below. Over
the target, in the middle of the table, the cameras see it whole.

:class:`LookOver` is a guard for the place's execution: a little after the arms reach the point
over the target, it renders the cameras once (rendering does not step the physics) and measures
the held object's rim centre again. Off the target by no more than :data:`RECENTRE_M`, it lets the
descent go on, and the rollout is the one that runs without it, bit for bit; further off, it stops
the arms there, and the place is planned again from the new cloud.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from binomap_core.errors import PerceptionError
from binomap_core.models import Arm, JointTrajectory
from binomap_core.runtime.compose.handling import Footprint

RECENTRE_M = 0.015
"""How far off its target a carried object seen again over it may be and still be set down
without a correction [m]: a quarter of the room a small bowl has in a large one (their rims
differ by about 6 cm in radius), and above the 1-3 mm a whole cloud's rim centre moves between
views."""
LOOK_DELAY_S = 0.2
"""How long after the arms are commanded over the target the object is looked at [s]: the arms'
tracking lag and the carried object's swing die down, while the descent has gone at most 1.6 cm."""


def over_time(
    trajectory: JointTrajectory, arm: Arm, tcp: Callable[[np.ndarray], np.ndarray], over_xy: np.ndarray
) -> float:
    """The first time [s] of ``trajectory`` at which ``arm``'s TCP (``tcp(q)``, a 4x4 task-frame
    pose of joints ``q``) is within 1 mm of its closest horizontal approach to ``over_xy`` (2,)
    [m]: the end of the carry across, the descent being straight down from there."""
    q = np.asarray(trajectory.arms[arm].positions)
    xy = np.stack([tcp(qi)[:2, 3] for qi in q])
    gap = np.linalg.norm(xy - np.asarray(over_xy), axis=1)
    first = int(np.flatnonzero(gap <= float(np.min(gap)) + 1e-3)[0])
    return float(trajectory.times[first] - trajectory.times[0])


class LookOver:
    """A guard that, once, at ``look_s`` [s] into the place's execution, sees the held object again
    (``seen()``, its cloud now, task frame [m]) and holds (stops the motion) when the cloud's rim
    centre is more than :data:`RECENTRE_M` from ``target_xy`` (2,) [m]; :attr:`offset_m` is then
    that offset (target minus centre, (2,) [m]). Unseen, the object is left to the descent."""

    def __init__(self, seen: Callable[[], np.ndarray], target_xy: np.ndarray, look_s: float) -> None:
        self._seen = seen
        self._target = np.asarray(target_xy, dtype=np.float64)
        self._look_s = look_s
        self._looked = False
        self.offset_m: np.ndarray | None = None

    def __call__(self, t: float) -> bool:
        if self._looked or t < self._look_s:
            return False
        self._looked = True
        try:
            centre = Footprint.of_cloud(self._seen()).centre_xy
        except PerceptionError:
            return False
        offset = self._target - centre
        if float(np.linalg.norm(offset)) <= RECENTRE_M:
            return False
        self.offset_m = offset
        return True
