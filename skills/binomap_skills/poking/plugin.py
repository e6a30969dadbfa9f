"""Registers the poking skill, its task pairs and its nominal motions through the ``binomap`` plugin
manager: one :class:`~binomap_core.skill.package.SkillPackage`, as a third-party skill registers."""

from binomap_core.skill.package import SkillPackage
from binomap_skills.poking.nominal import nominal_motions
from binomap_skills.poking.pairs import task_pairs
from binomap_skills.poking.skill import PokingSkill

PLUGIN = SkillPackage(PokingSkill, task_pairs=task_pairs(), nominal_motions=nominal_motions())
"""The plugin object :data:`binomap_core.plugins.BUILTIN_PLUGINS` names."""
