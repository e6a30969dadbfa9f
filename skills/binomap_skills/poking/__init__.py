"""Poking (one arm): hook a toppled cup or mug through its mouth and turn it upright.

A self-contained skill package: the skill class (:mod:`.skill`), its task pairs (:mod:`.pairs`),
its nominal motions for the synthetic demonstrator (:mod:`.nominal`), registered by :mod:`.plugin`.
"""

from binomap_skills.poking.skill import PokingSkill

__all__ = ["PokingSkill"]
