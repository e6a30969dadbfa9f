"""Typed outcomes: how a trial or a verification ended, and the measured evidence behind it.

Every judgement (a task pair's predicate, a contact verifier, a refused plan, a failed perception)
names one :class:`Outcome` and fills the :class:`Evidence` fields that apply. Tallies count
outcomes; the human sentence that goes with them is for people only.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Any

from binomap_core.models.base import FrozenModel
from binomap_core.models.primitive import Arm


class Outcome(StrEnum):
    """How a trial or a verification ended. The value is the stable name written to JSON results
    (``outcome``) and printed in tallies; :attr:`label` is the phrase of markdown tables."""

    SUCCESS = "success"
    """The settled state met the predicate (or the verifier accepted the candidate)."""
    OVER_COMPRESSION = "over_compression"
    """The peak object-arm contact force exceeded the pair's limit (evidence: ``force_n``)."""
    NOT_AT_REST = "not_at_rest"
    """The object was still moving when the final settling ended."""
    NOT_ON_TABLE = "not_on_table"
    """The object rests on something other than the table (or fell off it)."""
    NOT_RELEASED = "not_released"
    """A gripper still touches the object after the retreat (evidence: ``arms``)."""
    NOT_UPRIGHT = "not_upright"
    """The object's up axis is too far from world up (evidence: ``angle_deg``)."""
    NOT_HELD = "not_held"
    """The hands do not carry the object: no arm touches it, or something else holds it up
    (evidence: ``arms``, ``message``)."""
    NO_GRASP = "no_grasp"
    """No grasp of the object could be planned, or the jaws closed on nothing (evidence:
    ``message``, ``value`` the jaw gap reached [m])."""
    NOT_LIFTED = "not_lifted"
    """The object is not held clear of the table (evidence: ``value`` its height [m] and
    ``limit`` the clearance it needs [m], ``arms``)."""
    NOT_ON_TOP = "not_on_top"
    """The object does not rest on the other object named (evidence: ``message``)."""
    NOT_CONTAINED = "not_contained"
    """Too little of the other object's contents lies inside the object (evidence: ``value`` the
    share inside, ``limit`` the share needed, ``message`` the counts)."""
    NOT_ON_NARROW_FACE = "not_on_narrow_face"
    """The object does not stand on a narrow face (evidence: ``angle_deg``)."""
    OFF_TARGET = "off_target"
    """The object's displacement missed the target (evidence: ``distance_m``)."""
    YAWED = "yawed"
    """The object turned about the vertical more than allowed (evidence: ``angle_deg``)."""
    LOAD_OUT = "load_out"
    """A load fell out of its container."""
    LOAD_TIPPED = "load_tipped"
    """A load inside its container tipped over (evidence: ``angle_deg``)."""
    GOAL_MISSED = "goal_missed"
    """A goal that names no finer outcome was not reached (a plugin's own goal or verifier)."""
    UNREACHABLE = "unreachable"
    """Inverse kinematics could not reach a waypoint (evidence: ``arms``, ``waypoint``, residuals)."""
    UNSAFE_PLAN = "unsafe_plan"
    """A safety or collision check refused the joint trajectory (evidence: ``check``, ``arms``,
    ``time_s``, ``value``, ``limit``)."""
    INTER_ARM_GAP = "inter_arm_gap"
    """The arms came closer than the inter-arm gap that the backend's safety layer keeps, and no
    turn of the support hand cured it (evidence as :attr:`UNSAFE_PLAN`)."""
    TIMING_FAILED = "timing_failed"
    """Jerk-limited timing refused a segment (evidence: ``waypoint``, ``ruckig_result`` or the
    ``joints`` past a position limit, ``arms``)."""
    PERCEPTION_FAILED = "perception_failed"
    """Perception or the ICP placement found no object (evidence: ``message``)."""
    OPERATOR_REJECTED = "operator_rejected"
    """An operator judged the run a failure (manual verifier)."""
    NOT_LEARNED = "not_learned"
    """Learning gave no primitive to run: stage 1 or 2 refused the demonstration (evidence:
    ``message``). An evaluation counts every trial of such a row as this failure."""

    @property
    def success(self) -> bool:
        """Whether this is :attr:`SUCCESS`."""
        return self is Outcome.SUCCESS

    @property
    def label(self) -> str:
        """The outcome in words, for tables (``not upright``)."""
        return _LABELS[self]

    @classmethod
    def from_reason(cls, success: bool, reason: str) -> Outcome:
        """The outcome of a result written before outcomes were typed, from its ``success`` and
        its failure ``reason`` (whose words before any bracket name the failure). A reason that
        names no known failure is :attr:`GOAL_MISSED`."""
        if success:
            return cls.SUCCESS
        words = reason.split(" (", 1)[0]
        if words == _LABELS[cls.UNSAFE_PLAN] and "(inter_arm_gap" in reason:
            return cls.INTER_ARM_GAP
        return _BY_LABEL.get(words, cls.GOAL_MISSED)


_LABELS: dict[Outcome, str] = {
    Outcome.SUCCESS: "success",
    Outcome.OVER_COMPRESSION: "over-compression",
    Outcome.NOT_AT_REST: "not at rest",
    Outcome.NOT_ON_TABLE: "not on the table",
    Outcome.NOT_RELEASED: "not released",
    Outcome.NOT_UPRIGHT: "not upright",
    Outcome.NOT_HELD: "not held",
    Outcome.NO_GRASP: "no grasp",
    Outcome.NOT_LIFTED: "not lifted",
    Outcome.NOT_ON_TOP: "not on top",
    Outcome.NOT_CONTAINED: "not contained",
    Outcome.NOT_ON_NARROW_FACE: "not on a narrow face",
    Outcome.OFF_TARGET: "off target",
    Outcome.YAWED: "yawed",
    Outcome.LOAD_OUT: "load out of the basket",
    Outcome.LOAD_TIPPED: "load tipped",
    Outcome.GOAL_MISSED: "goal missed",
    Outcome.UNREACHABLE: "unreachable",
    Outcome.UNSAFE_PLAN: "unsafe plan",
    Outcome.INTER_ARM_GAP: "inter-arm gap",
    Outcome.TIMING_FAILED: "timing failed",
    Outcome.PERCEPTION_FAILED: "perception failed",
    Outcome.OPERATOR_REJECTED: "operator: failure",
    Outcome.NOT_LEARNED: "not learned",
}
_BY_LABEL = {label: outcome for outcome, label in _LABELS.items()}


class Evidence(FrozenModel):
    """The measured values behind an outcome; a field that does not apply stays empty.

    Fields:
        angle_deg: the angle judged: tilt from upright, from the nearest narrow face, the yaw
            change, or a load's tilt [deg].
        force_n: the peak object-arm contact force [N].
        distance_m: the distance from the target displacement [m].
        overshoot_m: how far past the target the object went, along the target displacement
            (negative: short of it) [m].
        arms: the arms concerned (the one IK could not reach, those still touching, the one a
            check refused, the joints' arms of a timing failure).
        waypoint: the waypoint index (IK), or the first waypoint of the refused timing segment.
        position_residual_m, orientation_residual_rad: what IK left at that waypoint [m, rad].
        check: the name of the refusing safety or collision check (``inter_arm_gap``, ...).
        time_s: the time of the check's first violation on the trajectory [s].
        value, limit: the check's offending value and its bound, in the check's unit.
        ruckig_result: the name of ruckig's result code for the segment (``ErrorInvalidInput``, ...).
        joints: joint indices past a position limit (both arms' joints, left first) [-].
        offset_m: the sim verifier's placement offset (dx, dy) of the failed rollout [m].
        size_error_m: the sim verifier's error of the twin's characteristic dimension in the
            failed rollout [m].
        message: the error's own words (perception, learning).
    """

    angle_deg: float | None = None
    force_n: float | None = None
    distance_m: float | None = None
    overshoot_m: float | None = None
    arms: tuple[Arm, ...] = ()
    waypoint: int | None = None
    position_residual_m: float | None = None
    orientation_residual_rad: float | None = None
    check: str | None = None
    time_s: float | None = None
    value: float | None = None
    limit: float | None = None
    ruckig_result: str | None = None
    joints: tuple[int, ...] = ()
    offset_m: tuple[float, float] | None = None
    size_error_m: float | None = None
    message: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form holding only the fields that apply."""
        out: dict[str, Any] = self.model_dump(mode="json", exclude_defaults=True)
        return out


NO_EVIDENCE = Evidence()
"""Evidence with no field filled (a success, or a failure that measured nothing)."""
