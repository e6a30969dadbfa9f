"""Which arms a coarse trajectory really tracks, and which of them stage 2 refines.

A hand whose poses span fewer than :data:`MIN_TRACKED_FRACTION` of the frames (from its first
pose to its last) did not take part in the demonstration: stage 2 would hold its poses for most
of the motion. It is *idle*. Stage 2
refines a single-arm trajectory when the demonstrated skill is single-arm (or unknown) and the
idle hand is not its primary arm; a skill that needs both hands, or an explicit ``both``, makes an
idle or absent hand an :class:`~binomap_core.errors.InputError` naming it and its frame counts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from binomap_core.errors import ConfigError, InputError
from binomap_core.models import ARMS, Arm
from binomap_core.stages.trajectories import CoarseTrajectory

MIN_TRACKED_FRACTION = 0.25
"""A hand whose poses span fewer than this fraction of the frames is idle [-]."""

ArmChoice = Literal["auto", "both", "left", "right"]
ARM_CHOICES: tuple[ArmChoice, ...] = ("auto", "both", "left", "right")


@dataclass(frozen=True)
class ArmUse:
    """The arms stage 2 refines and the idle ones it leaves out.

    Fields:
        coarse: the coarse trajectory with the left-out arms removed.
        idle: each left-out arm's tracked span (:func:`tracked_span`) [frames].
        frames: the frames of the trajectory [-].
    """

    coarse: CoarseTrajectory
    idle: dict[Arm, int]
    frames: int


def tracked_span(coarse: CoarseTrajectory) -> dict[Arm, int]:
    """Frames from each arm's first pose to its last, both included (0: no pose) [frames]."""
    spans: dict[Arm, int] = {}
    for arm in ARMS:
        idx = np.flatnonzero(getattr(coarse, f"{arm}_valid"))
        spans[arm] = int(idx[-1] - idx[0] + 1) if idx.size else 0
    return spans


def _idle_error(coarse: CoarseTrajectory, arm: Arm, span: int, why: str) -> InputError:
    frames = len(coarse.frame_times)
    missing = coarse.rejections.get(f"{arm}.missing")
    seen = "" if missing is None else f"seen in {frames - missing} of {frames} frames, "
    return InputError(
        f"the {arm} hand is idle (or lost): {seen}its kept poses span {span} of {frames} frames "
        f"(fewer than {MIN_TRACKED_FRACTION:.0%}), but {why}; pass --arms with the working hand "
        "for a single-arm demonstration",
        field="--arms",
    )


def select_arms(
    coarse: CoarseTrajectory, choice: ArmChoice, *, bimanual: bool | None, primary_arm: Arm | None = None
) -> ArmUse:
    """The arms to refine.

    Args:
        coarse: the coarse trajectory.
        choice: ``auto`` (idle hands are left out unless the skill needs both), ``both`` (both
            hands required), ``left`` / ``right`` (only that hand is refined).
        bimanual: the demonstrated skill needs both hands (``None``: the skill is unknown).
        primary_arm: a single-arm skill's working arm, which must not be idle.

    Raises:
        InputError: a required hand is idle or absent (naming it and its frame counts).
        ConfigError: ``choice`` is not one of :data:`ARM_CHOICES`.
    """
    if choice not in ARM_CHOICES:
        raise ConfigError(f"unknown --arms '{choice}'", field="--arms", choices=list(ARM_CHOICES))
    frames = len(coarse.frame_times)
    seen = tracked_span(coarse)
    idle = [arm for arm in ARMS if seen[arm] < MIN_TRACKED_FRACTION * frames]
    if choice in ("left", "right"):
        keep: list[Arm] = [choice]
        why = "--arms asks for it"
    elif choice == "both" or bimanual:
        keep = list(ARMS)
        why = "both hands are required" if choice == "both" else "the skill uses both hands"
    else:
        keep = [arm for arm in ARMS if arm not in idle or arm == primary_arm]
        why = "it is the skill's primary arm"
        if not keep:
            keep = [max(ARMS, key=lambda a: seen[a])]
            why = "no hand is tracked for longer"
    for arm in keep:
        if arm in idle:
            raise _idle_error(coarse, arm, seen[arm], why)
    dropped = {arm: seen[arm] for arm in ARMS if arm not in keep}
    if not dropped:
        return ArmUse(coarse, {}, frames)
    update: dict[str, object] = {}
    for arm in dropped:
        update |= {arm: None, f"{arm}_valid": [False] * frames}
    return ArmUse(coarse.model_copy(update=update), dropped, frames)
