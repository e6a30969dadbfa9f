"""The :class:`Skill` base class: what a skill plugin declares to stages 2 and 3.

A skill is registered through the hook ``binomap_skills`` and declares

- ``name``, ``category`` (:class:`SkillCategory`) and ``primary_arm`` (for a single-arm skill its
  handedness, ``"left"`` or ``"right"``; ``None`` for cooperative skills);
- ``task_pairs``: the names of the registered task pairs it serves (hook ``binomap_task_pairs``);
- ``hyperparameters``: its typed hyperparameter model (:class:`~binomap_core.skill.hyperparameters.Hyperparameters`
  or a subclass with the skill's own keys: stage 2's smoothing ``n_anchors``, ... and contact
  adjustment ``d1_m``, ``gamma``, ..., and stage 3's bounds and rule names), turned into settings by
  :meth:`Skill.refine_settings`, :meth:`Skill.contact_settings` and :meth:`Skill.adapt_settings`;
  a task pair overrides only the ones it names;
- its **motion-pattern constraints** (:meth:`Skill.check_constraints`: every arm coplanar, plus
  the skill's own :meth:`Skill.motion_constraints`);
- its **parameterisation rule**: the characteristic dimension is measured on the horizontal slice
  at the initial contact height along :meth:`Skill.measuring_direction` (default: the inter-arm
  direction p^L_ts - p^R_ts), and δ_size modulates the verified primitive through the registered
  size rule that ``size_rule`` names (hook ``binomap_size_rules``,
  :mod:`binomap_core.stages.adapt.size_rules`); the contact height and depth follow the new object
  through the registered rules that the ``height_rule`` and ``depth_rule`` hyperparameters name
  (:mod:`binomap_core.stages.adapt.following`);
- its **adaptation rule** for new placements (:meth:`Skill.yaw_matters`: dx, dy and yaw for
  objects whose orientation on the table matters, dx, dy only for bodies of revolution; default:
  the object category's ``yaw_defined``).

Stage 3 itself, which asks a skill for these, is :mod:`binomap_core.skill.adapt`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from binomap_core.errors import ConfigError
from binomap_core.models import ARMS, Arm, BimanualPrimitive, SkillCategory
from binomap_core.models.primitive import HyperValue
from binomap_core.skill import rules
from binomap_core.skill.hyperparameters import COPLANAR_TOLERANCE_M as COPLANAR_TOLERANCE_M
from binomap_core.skill.hyperparameters import Hyperparameters, parse_hyperparameters
from binomap_core.skill.rules import RULE_KEYS
from binomap_core.stages.adapt.measure import inter_arm_direction
from binomap_core.stages.adapt.settings import AdaptSettings
from binomap_core.stages.contact import DEFAULT_RULE, RULES, ContactSettings, Rule
from binomap_core.stages.refine import RefineSettings


def plane_residual(positions: np.ndarray) -> float:
    """Largest distance of the points (T,3) from their least-squares plane [m] (0 for < 4 points)."""
    pts = np.asarray(positions, dtype=np.float64)
    if len(pts) < 4:
        return 0.0
    centred = pts - pts.mean(axis=0)
    normal = np.linalg.svd(centred, full_matrices=False)[2][-1]
    return float(np.abs(centred @ normal).max())


def path_length(positions: np.ndarray) -> float:
    """Length of the polyline through the points (T,3) [m]."""
    return float(np.linalg.norm(np.diff(np.asarray(positions), axis=0), axis=1).sum())


class Skill(ABC):
    """Base class of a skill plugin (hook ``binomap_skills``).

    Subclasses set the class attributes below and implement :meth:`motion_constraints`.

    Attributes:
        name: unique registry name.
        description: one line for people.
        category: the skill category.
        primary_arm: the manipulating arm (single arm: the handedness), ``None`` if cooperative.
        task_pairs: names of the task pairs the skill serves.
        size_rule: the name of the registered size rule its pairs get, unless a pair's
            ``size_rule`` hyperparameter names another (hook ``binomap_size_rules``).
        hyperparameters: the skill's hyperparameter model: :class:`Hyperparameters`, or a subclass
            that adds the skill's own keys or changes defaults (see :meth:`hyperparameter_values`).
        verbs: the words a person uses for what the skill does (``flip``, ``turn over``): a verb
            and the particles that go with it, lower case. The grammar task planner maps them to
            the skill, and through the skill's task pairs to the object's category and state
            (``docs/planners.md``). The verb of the skill's own name (``pivot``) names the skill
            alone; another verb may be served by any skill that sets the object upright, when the
            verb's own skills do not serve its category.
        override: replace a registration of the same name on purpose.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    category: ClassVar[SkillCategory]
    primary_arm: ClassVar[Arm | None] = None
    task_pairs: ClassVar[tuple[str, ...]] = ()
    size_rule: ClassVar[str]
    hyperparameters: ClassVar[type[Hyperparameters]] = Hyperparameters
    verbs: ClassVar[tuple[str, ...]] = ()
    override: ClassVar[bool] = False

    def __init__(self) -> None:
        if not self.name:
            raise ConfigError(f"{type(self).__name__} must set a name")
        if (self.category is SkillCategory.COOPERATIVE) != (self.primary_arm is None):
            raise ConfigError(
                f"skill '{self.name}': cooperative skills have no primary arm, the others need one"
            )
        if self.primary_arm is not None and self.primary_arm not in ARMS:
            raise ConfigError(f"skill '{self.name}': primary_arm must be 'left' or 'right'")
        if not (isinstance(self.hyperparameters, type) and issubclass(self.hyperparameters, Hyperparameters)):
            raise ConfigError(
                f"skill '{self.name}': hyperparameters must be binomap_core.skill.Hyperparameters or a "
                "subclass declaring the skill's own keys as fields",
                field="hyperparameters",
            )
        bad = [
            v
            for v in self.verbs
            if not isinstance(v, str) or not v.strip() or v != " ".join(v.lower().split())
        ]
        if bad:
            raise ConfigError(
                f"skill '{self.name}': verbs must be lower-case words separated by single spaces, got {bad}",
                field="verbs",
            )
        self.hyperparameter_values()  # the model checks its defaults' types

    # ------------------------------------------------------------------ hyperparameters
    def default_hyperparameters(self) -> dict[str, HyperValue]:
        """The defaults of every key of :attr:`hyperparameters`: stage 2's smoothing settings,
        contact rule and contact settings, stage 3's size rule and bounds, ``coplanar_tolerance_m``
        and the skill's own keys (see :meth:`hyperparameter_values`)."""
        return self.hyperparameter_values()

    def hyperparameter_values(
        self, overrides: Mapping[str, HyperValue] | None = None
    ) -> dict[str, HyperValue]:
        """Every hyperparameter of the skill: its defaults, with ``overrides`` (a task pair's, a
        primitive's own or a command line's) winning. The rules left ``None`` by the model are the
        skill's: its category's Eq. 4 rule and its ``size_rule``.

        Raises:
            ConfigError: an override names no hyperparameter of the skill (the message names the
                closest one) or has the wrong type.
        """
        return self._hyperparameters(overrides).model_dump()

    def _hyperparameters(self, overrides: Mapping[str, HyperValue] | None) -> Hyperparameters:
        given = parse_hyperparameters(self.hyperparameters, overrides or {}, f"skill '{self.name}'")
        rules = {"contact_rule": DEFAULT_RULE[self.category], "size_rule": str(self.size_rule)}
        return given.model_copy(update={k: v for k, v in rules.items() if getattr(given, k) is None})

    def rule_names(self, overrides: Mapping[str, HyperValue] | None = None) -> dict[str, str]:
        """The names of the rules in force under ``overrides``: ``contact_rule``, ``size_rule``,
        ``height_rule`` and ``depth_rule`` (:data:`~binomap_core.skill.rules.RULE_KEYS`)."""
        values = self.hyperparameter_values(overrides)
        return {key: str(values[key]) for key in RULE_KEYS}

    def contact_rule(self, overrides: Mapping[str, HyperValue] | None = None) -> Rule:
        """Stage 2's Eq. 4 rule (``primary_support``, ``symmetric`` or ``single_arm``).

        Raises:
            ConfigError: the hyperparameter names no rule (the message lists the rules), or what
                :meth:`hyperparameter_values` raises.
        """
        rule = str(self._hyperparameters(overrides).contact_rule)
        for known in RULES:
            if rule == known:
                return known
        raise ConfigError(
            f"skill '{self.name}': unknown contact_rule '{rule}'",
            field="contact_rule",
            choices=RULES,
            value=rule,
        )

    def refine_settings(self, overrides: Mapping[str, HyperValue] | None = None) -> RefineSettings:
        """Stage 2's smoothing settings from the hyperparameters (``overrides`` win).

        Raises:
            ConfigError: what :meth:`hyperparameter_values` raises, or a value out of range.
        """
        return self._hyperparameters(overrides).refine_settings()

    def contact_settings(self, overrides: Mapping[str, HyperValue] | None = None) -> ContactSettings:
        """Stage 2's settings from the hyperparameters (``overrides`` win, e.g. a primitive's own).

        Raises:
            ConfigError: what :meth:`hyperparameter_values` raises, or a value out of range.
        """
        return self._hyperparameters(overrides).contact_settings()

    def adapt_settings(self, overrides: Mapping[str, HyperValue] | None = None) -> AdaptSettings:
        """Stage 3's settings from the hyperparameters (``overrides`` win), once the size, height
        and depth rules they name are known to be registered.

        Raises:
            ConfigError: what :meth:`hyperparameter_values` raises, a value out of range, or a rule
                name that is not registered (the message lists the registered ones).
        """
        hyper = self._hyperparameters(overrides)
        settings = hyper.adapt_settings()
        rules.size_rule(str(hyper.size_rule))
        rules.height_rule(settings.height_rule)
        rules.depth_rule(settings.depth_rule)
        return settings

    # ------------------------------------------------------------------ constraints
    def check_constraints(self, primitive: BimanualPrimitive) -> list[str]:
        """Violations of the skill's motion pattern by ``primitive`` (empty when it conforms).

        Common checks: the primitive's skill, category and primary arm are the skill's, and every
        arm that moves lies in one plane within ``coplanar_tolerance_m``; then
        :meth:`motion_constraints`.
        """
        out: list[str] = []
        if primitive.skill != self.name:
            out.append(f"primitive is of skill '{primitive.skill}', not '{self.name}'")
        if primitive.category is not self.category:
            out.append(f"category is {primitive.category.value}, the skill's is {self.category.value}")
        if primitive.primary_arm != self.primary_arm:
            out.append(f"primary arm is {primitive.primary_arm}, the skill's is {self.primary_arm}")
        tolerance = self._hyperparameters(primitive.hyperparameters).coplanar_tolerance_m
        for arm in self.moving_arms():
            residual = plane_residual(primitive.arm(arm).positions)
            if residual > tolerance:
                out.append(
                    f"{arm} arm is not coplanar ({residual * 1000:.1f} mm > {tolerance * 1000:.1f} mm)"
                )
        return out + self.motion_constraints(primitive)

    def moving_arms(self) -> tuple[Arm, ...]:
        """The arms that manipulate (single arm: only the primary)."""
        if self.category is SkillCategory.SINGLE_ARM and self.primary_arm is not None:
            return (self.primary_arm,)
        return ARMS

    @abstractmethod
    def motion_constraints(self, primitive: BimanualPrimitive) -> list[str]:
        """The skill's own motion-pattern violations by ``primitive`` (empty when it conforms)."""

    # ------------------------------------------------------------------ stage 3 rules
    def yaw_matters(self, category: str | None) -> bool:
        """Whether new placements of a ``category`` object adapt by yaw too (default: the registered
        category's ``yaw_defined``; an unnamed object is treated as yaw-defined)."""
        if category is None:
            return True
        from binomap_core import plugins

        return bool(plugins.get("object_category", category).yaw_defined)

    def measuring_direction(self, primitive: BimanualPrimitive) -> np.ndarray:
        """Eq. 5's direction: p^L_ts - p^R_ts made horizontal (3,) [-]."""
        return inter_arm_direction(primitive)
