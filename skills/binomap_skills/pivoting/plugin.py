"""Registers the pivoting skill, its task pairs and its nominal motions through the ``binomap`` plugin
manager: one :class:`~binomap_core.skill.package.SkillPackage`, as a third-party skill registers."""

from binomap_core.skill.package import SkillPackage
from binomap_skills.pivoting.nominal import nominal_motions
from binomap_skills.pivoting.pairs import task_pairs
from binomap_skills.pivoting.skill import PivotingSkill

PLUGIN = SkillPackage(PivotingSkill, task_pairs=task_pairs(), nominal_motions=nominal_motions())
"""The plugin object :data:`binomap_core.plugins.BUILTIN_PLUGINS` names."""
