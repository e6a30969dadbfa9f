"""Pivoting (one arm pivots, one stabilises): flip a bowl, raise a thin box, help a bottle up.

A self-contained skill package: the skill class (:mod:`.skill`), its task pairs (:mod:`.pairs`),
its nominal motions for the synthetic demonstrator (:mod:`.nominal`), registered by :mod:`.plugin`.
"""

from binomap_skills.pivoting.skill import PivotingSkill

__all__ = ["PivotingSkill"]
