"""The :class:`Skill` base class that every skill plugin subclasses, beside the stage maths whose
settings its defaults are made of."""

from binomap_core.skill.base import Skill

__all__ = ["Skill"]
