"""Nominal bimanual motions per task pair: the source of the synthetic demonstrator, never used by a
skill at run time."""

from binomap_core.geometry.keyframes import HandKey, KeyTimeline, tcp_rotation
from binomap_core.nominal.model import NominalMotion, TrialPlacement, get_nominal_motion

__all__ = ["HandKey", "KeyTimeline", "NominalMotion", "TrialPlacement", "get_nominal_motion", "tcp_rotation"]
