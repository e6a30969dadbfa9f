"""Rollouts of bimanual motions in PyBullet: scene, approach / primitive / retreat, settling, judging."""

from binomap_core.runtime.execution.results import ObjectPose, TrialResult
from binomap_core.runtime.execution.runner import RolloutRunner, TrialSpec

__all__ = ["ObjectPose", "RolloutRunner", "TrialResult", "TrialSpec"]
