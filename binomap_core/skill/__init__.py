"""What a skill plugin is written against: the :class:`Skill` base class, beside the stage maths whose
settings its defaults are made of, and the named rules stage 3 applies for it.

- :class:`Skill`: subclass it, register an instance through the hook ``binomap_skills``.
- :class:`Hyperparameters`: the typed model of a skill's hyperparameters; subclass it for keys
  of your own and set it as the skill's ``hyperparameters``.
- :class:`SizeRule` and :class:`Resized`: a size rule of your own, registered through
  ``binomap_size_rules`` and named by your skill's ``size_rule``; :class:`SizeMeasure` and
  :class:`AdaptSettings` are what it is given.
- :class:`FollowingRule`: a height or depth rule, registered through ``binomap_height_rules`` or
  ``binomap_depth_rules`` and named by the ``height_rule`` or ``depth_rule`` hyperparameter.
- :func:`inter_arm_direction` and :func:`approach_direction`: the two measuring directions the
  built-in skills use.

Stage 3 run for a skill is :mod:`binomap_core.skill.adapt`.
"""

from binomap_core.skill.base import Skill
from binomap_core.skill.hyperparameters import Hyperparameters
from binomap_core.stages.adapt.following import FollowingRule
from binomap_core.stages.adapt.measure import SizeMeasure, approach_direction, inter_arm_direction
from binomap_core.stages.adapt.settings import AdaptSettings
from binomap_core.stages.adapt.size_rules import Resized, SizeRule

__all__ = [
    "AdaptSettings",
    "FollowingRule",
    "Hyperparameters",
    "Resized",
    "SizeMeasure",
    "SizeRule",
    "Skill",
    "approach_direction",
    "inter_arm_direction",
]
