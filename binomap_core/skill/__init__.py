"""The :class:`Skill` base class that every skill plugin subclasses, and its typed
:class:`Hyperparameters`, beside the stage maths whose settings their defaults are made of."""

from binomap_core.skill.base import Skill
from binomap_core.skill.hyperparameters import Hyperparameters

__all__ = ["Hyperparameters", "Skill"]
