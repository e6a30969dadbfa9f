"""Pushing (both arms): push a heavy basket a set distance.

A self-contained skill package: the skill class (:mod:`.skill`), its task pairs (:mod:`.pairs`),
its nominal motions for the synthetic demonstrator (:mod:`.nominal`), registered by :mod:`.plugin`.
"""

from binomap_skills.pushing.skill import PushingSkill

__all__ = ["PushingSkill"]
