"""A skill plugin in one object: the skill, its task pairs, its nominal motions and any stage-3 rules
of its own, registered through the same hooks whether the skill is built in or comes from another
distribution.

A skill package's ``plugin.py`` builds one :class:`SkillPackage`; the ``binomap`` entry point (or,
for a built-in, :data:`binomap_core.plugins.BUILTIN_PLUGINS`) names it as ``module:PLUGIN``::

    PLUGIN = SkillPackage(TiltingSkill, task_pairs=[TILTING_BOX], nominal_motions=nominal_motions(),
                          size_rules=[STROKE_SCALE])
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from binomap_core.plugins import hookimpl
from binomap_core.skill.base import Skill
from binomap_core.stages.adapt.following import FollowingRule
from binomap_core.stages.adapt.size_rules import SizeRule


class SkillPackage:
    """The hook implementations of one skill (register the instance as a pluggy plugin).

    Args:
        skill: the :class:`Skill` subclass; it is instantiated when the skills are collected.
        task_pairs: the skill's task pairs (:class:`~binomap_core.tasks.TaskPair`).
        nominal_motions: one nominal motion (:class:`~binomap_core.nominal.NominalMotion`) per task
            pair the synthetic demonstrator can show; none for a skill learned only from real demos.
        size_rules: size rules of the skill's own (hook ``binomap_size_rules``).
        height_rules: contact-height rules of its own (hook ``binomap_height_rules``).
        depth_rules: contact-depth rules of its own (hook ``binomap_depth_rules``).
    """

    def __init__(
        self,
        skill: type[Skill],
        *,
        task_pairs: Sequence[Any],
        nominal_motions: Sequence[Any] = (),
        size_rules: Sequence[SizeRule] = (),
        height_rules: Sequence[FollowingRule] = (),
        depth_rules: Sequence[FollowingRule] = (),
    ) -> None:
        self.skill = skill
        self.task_pairs = tuple(task_pairs)
        self.nominal_motions = tuple(nominal_motions)
        self.size_rules = tuple(size_rules)
        self.height_rules = tuple(height_rules)
        self.depth_rules = tuple(depth_rules)

    def __repr__(self) -> str:
        return f"SkillPackage({self.skill.__name__})"

    @hookimpl
    def binomap_skills(self) -> list[Any]:
        """The skill, instantiated (its declarations are checked then)."""
        return [self.skill()]

    @hookimpl
    def binomap_task_pairs(self) -> list[Any]:
        """The skill's task pairs."""
        return list(self.task_pairs)

    @hookimpl
    def binomap_nominal_motions(self) -> list[Any]:
        """The nominal motions of its task pairs (for the synthetic demonstrator only)."""
        return list(self.nominal_motions)

    @hookimpl
    def binomap_size_rules(self) -> list[Any]:
        """Its own size rules."""
        return list(self.size_rules)

    @hookimpl
    def binomap_height_rules(self) -> list[Any]:
        """Its own contact-height rules."""
        return list(self.height_rules)

    @hookimpl
    def binomap_depth_rules(self) -> list[Any]:
        """Its own contact-depth rules."""
        return list(self.depth_rules)
