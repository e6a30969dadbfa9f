"""Wrapping (both arms): carry a ball, turn a face-down basket face-up.

A self-contained skill package: the skill class (:mod:`.skill`), its task pairs (:mod:`.pairs`),
its nominal motions for the synthetic demonstrator (:mod:`.nominal`), registered by :mod:`.plugin`.
"""

from binomap_skills.wrapping.skill import WrappingSkill

__all__ = ["WrappingSkill"]
