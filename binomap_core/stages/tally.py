"""What stage 1 (or the CSV import) did to each arm's samples, for the refine report."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from binomap_core.models import Arm
from binomap_core.stages.trajectories import CoarseTrajectory

OUTLIER_REASONS = ("speed_outlier", "orientation_jump", "position_spike", "workspace")
"""The ``CoarseTrajectory.rejections`` reasons that reject a detection as an outlier."""


@dataclass(frozen=True)
class ArmTally:
    """Counts of one arm's frames [-].

    Fields:
        tracked: frames with a pose.
        frames_bridged: frames without a pose between the arm's first and last pose, which
            stage 2 interpolates (each gap at most the import's ``max_gap_s``).
        longest_gap: the longest of those runs of frames.
        outliers_rejected: detections rejected as outliers (``OUTLIER_REASONS``).
        flips_fixed: orientations corrected by a half turn (wrong axis signs).
        swaps_fixed: frames whose two hands were exchanged back.
        unbridged: detections dropped because a gap too long to bridge separates them from the
            arm's track (reported, never joined).
    """

    tracked: int
    frames_bridged: int
    longest_gap: int
    outliers_rejected: int
    flips_fixed: int
    swaps_fixed: int
    unbridged: int

    def as_dict(self) -> dict[str, Any]:
        """The counts as JSON-ready values."""
        return asdict(self)


def arm_tally(coarse: CoarseTrajectory, arm: Arm) -> ArmTally:
    """The counts of ``arm`` in ``coarse``."""
    valid = np.asarray(getattr(coarse, f"{arm}_valid"), dtype=bool)
    idx = np.flatnonzero(valid)
    gaps = np.diff(idx) - 1 if idx.size else np.zeros(0, dtype=np.int64)
    r = coarse.rejections
    return ArmTally(
        tracked=int(idx.size),
        frames_bridged=int(gaps.sum()),
        longest_gap=int(gaps.max(initial=0)),
        outliers_rejected=sum(r.get(f"{arm}.{reason}", 0) for reason in OUTLIER_REASONS),
        flips_fixed=r.get(f"{arm}.flip_undone", 0),
        swaps_fixed=r.get(f"{arm}.swap_fixed", 0),
        unbridged=r.get(f"{arm}.unbridged", 0),
    )
