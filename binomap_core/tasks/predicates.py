"""Success predicates of the task pairs, judged on a settled physics state.

Every failure names its :class:`~binomap_core.models.outcome.Outcome` and the measured value in
its :class:`~binomap_core.models.outcome.Evidence`; the reason in words repeats the value in
brackets (``not upright (40 deg)``).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING

from binomap_core.errors import ConfigError
from binomap_core.models.outcome import Evidence, Outcome
from binomap_core.scenes.predicates import plane_motion, tilt_deg
from binomap_core.verifiers import Verdict

if TYPE_CHECKING:
    from binomap_core.tasks.model import SettledState

ORIENTATION_TOLERANCE_DEG = 20.0
"""Tolerance of the orientation goals [deg]."""
POSITION_TOLERANCE_M = 0.02
"""Tolerance of the displacement goals [m]."""


def judge_common(state: SettledState, max_force_n: float) -> Verdict:
    """The conditions every pair shares: peak force within ``max_force_n`` [N], at rest, on the
    table and released by both hands."""
    if state.peak_force_n > max_force_n:
        return Verdict.failed(
            Outcome.OVER_COMPRESSION,
            f"over-compression ({state.peak_force_n:.0f} N)",
            Evidence(force_n=state.peak_force_n),
        )
    if not state.at_rest:
        return Verdict.failed(Outcome.NOT_AT_REST, "not at rest")
    if not state.on_table:
        return Verdict.failed(Outcome.NOT_ON_TABLE, "not on the table")
    if state.touching_grippers:
        return Verdict.failed(
            Outcome.NOT_RELEASED,
            f"not released ({'+'.join(state.touching_grippers)})",
            Evidence(arms=state.touching_grippers),
        )
    return Verdict(True)


class Goal(ABC):
    """The pair-specific part of a success predicate."""

    @abstractmethod
    def judge(self, state: SettledState) -> Verdict:
        """Whether ``state`` reaches the goal; a failure names its outcome and evidence."""

    @abstractmethod
    def describe(self) -> str:
        """One line for people."""


@dataclass(frozen=True)
class UprightGoal(Goal):
    """The body's up axis within ``tolerance_deg`` [deg] of world up."""

    tolerance_deg: float = ORIENTATION_TOLERANCE_DEG

    def judge(self, state: SettledState) -> Verdict:
        """Upright within the tolerance."""
        tilt = tilt_deg(state.final_pose)
        if tilt > self.tolerance_deg:
            return Verdict.failed(
                Outcome.NOT_UPRIGHT, f"not upright ({tilt:.0f} deg)", Evidence(angle_deg=tilt)
            )
        return Verdict(True)

    def describe(self) -> str:
        """One line for people."""
        return f"upright within {self.tolerance_deg:g} deg"


@dataclass(frozen=True)
class FaceGoal(Goal):
    """Standing on a narrow face: one of the body axes ``standing_axes`` (0 x, 1 y, 2 z) within
    ``tolerance_deg`` [deg] of world up or down (a box lies on its large x faces)."""

    standing_axes: tuple[int, ...] = (1, 2)
    tolerance_deg: float = ORIENTATION_TOLERANCE_DEG

    def __post_init__(self) -> None:
        if not self.standing_axes or any(a not in (0, 1, 2) for a in self.standing_axes):
            raise ConfigError("standing_axes must be a non-empty subset of (0, 1, 2)")

    def judge(self, state: SettledState) -> Verdict:
        """On one of the narrow faces within the tolerance."""
        R = state.final_pose[:3, :3]
        angles = [math.degrees(math.acos(min(1.0, abs(float(R[2, a]))))) for a in self.standing_axes]
        best = min(angles)
        if best > self.tolerance_deg:
            return Verdict.failed(
                Outcome.NOT_ON_NARROW_FACE, f"not on a narrow face ({best:.0f} deg)", Evidence(angle_deg=best)
            )
        return Verdict(True)

    def describe(self) -> str:
        """One line for people."""
        return f"standing on a narrow face within {self.tolerance_deg:g} deg"


@dataclass(frozen=True)
class TargetGoal(Goal):
    """The object's centre moved by ``displacement_m`` (dx, dy) within ``tolerance_m`` [m]; the
    displacement is in the task frame, or with ``in_object_frame`` along the object's own initial x
    and y axes (projected on the table). The centre, not the link origin on the support surface:
    a ball that rolls as it is carried moves that origin around its centre. A miss's evidence
    holds the distance from the target and how far past it the object went along the way
    (``overshoot_m``, negative when short)."""

    displacement_m: tuple[float, float]
    tolerance_m: float = POSITION_TOLERANCE_M
    in_object_frame: bool = False

    def judge(self, state: SettledState) -> Verdict:
        """The centre's in-plane displacement within the tolerance of the target."""
        moved = state.final_centre - state.initial_centre
        dx, dy = self.displacement_m
        if self.in_object_frame:
            x_axis = state.initial_pose[:3, 0]
            yaw = math.atan2(x_axis[1], x_axis[0])
            dx, dy = dx * math.cos(yaw) - dy * math.sin(yaw), dx * math.sin(yaw) + dy * math.cos(yaw)
        error = math.hypot(float(moved[0]) - dx, float(moved[1]) - dy)
        if error > self.tolerance_m:
            length = math.hypot(dx, dy)
            past = (float(moved[0]) * dx + float(moved[1]) * dy) / length - length if length else None
            return Verdict.failed(
                Outcome.OFF_TARGET,
                f"off target ({100 * error:.1f} cm)",
                Evidence(distance_m=error, overshoot_m=past),
            )
        return Verdict(True)

    def describe(self) -> str:
        """One line for people."""
        dx, dy = self.displacement_m
        return f"moved by ({dx:g}, {dy:g}) m within {100 * self.tolerance_m:g} cm"


@dataclass(frozen=True)
class PushGoal(Goal):
    """Pushed by ``displacement_m`` (dx, dy) [m] along the object's own initial axes within
    ``tolerance_m`` [m] (measured at its centre, as :class:`TargetGoal`), yaw changed by at most
    ``max_yaw_deg`` [deg], and every companion (the load) still inside: supported by the object
    from below (a load that fell out rests on the table) and upright within ``load_tilt_deg`` [deg]."""

    displacement_m: tuple[float, float]
    tolerance_m: float = POSITION_TOLERANCE_M
    max_yaw_deg: float = 10.0
    load_tilt_deg: float = ORIENTATION_TOLERANCE_DEG

    def judge(self, state: SettledState) -> Verdict:
        """Distance, yaw, then the load."""
        target = TargetGoal(self.displacement_m, self.tolerance_m, in_object_frame=True).judge(state)
        if not target.success:
            return target
        yaw = math.degrees(abs(plane_motion(state.initial_pose, state.final_pose).yaw))
        if yaw > self.max_yaw_deg:
            return Verdict.failed(Outcome.YAWED, f"yawed ({yaw:.0f} deg)", Evidence(angle_deg=yaw))
        for T, supported in zip(state.companions_final, state.companions_supported, strict=True):
            if not supported:
                return Verdict.failed(Outcome.LOAD_OUT, "load out of the basket")
            tilt = tilt_deg(T)
            if tilt > self.load_tilt_deg:
                return Verdict.failed(
                    Outcome.LOAD_TIPPED, f"load tipped ({tilt:.0f} deg)", Evidence(angle_deg=tilt)
                )
        return Verdict(True)

    def describe(self) -> str:
        """One line for people."""
        dx, dy = self.displacement_m
        return (
            f"pushed by ({dx:g}, {dy:g}) m within {100 * self.tolerance_m:g} cm, yaw change <= "
            f"{self.max_yaw_deg:g} deg, load inside and upright"
        )
