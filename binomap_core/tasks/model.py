"""The task-pair model and the settled physics state its predicate judges.

Units: metres, radians, seconds, newtons. Poses are 4x4 link-frame transforms in the task frame of
the placement region's centre (PyBullet's centre-of-mass frame already undone).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from binomap_core.errors import ConfigError, UnknownPluginError
from binomap_core.models import Arm, SkillCategory
from binomap_core.models.primitive import HyperValue
from binomap_core.objects.category import OBJECT_STATES
from binomap_core.scenes.model import PhysicsSettings
from binomap_core.scenes.region import PlacementRegion
from binomap_core.tasks.predicates import Goal, judge_common
from binomap_core.verifiers import Verdict

if TYPE_CHECKING:
    from binomap_core.skill.base import Skill

DEFAULT_FORCE_BOUND_N = 250.0
"""Peak object-gripper contact force above which a trial fails as over-compression [N]. The nominal
motions peak at 5-60 N; a jammed hand showed 290 N (DESIGN.md)."""
REST_DURATION_S = 1.0
"""How long the object (and its companions) must stay still after the motion [s]."""
PAIR_PHYSICS = PhysicsSettings(timestep_s=1.0 / 240.0, solver_iterations=150)
"""The physics of a task pair that declares none: 240 Hz and 150 solver iterations (pivoting needs
more than 50 to flip the bowl reliably; DESIGN.md)."""


@dataclass(frozen=True, eq=False)
class SettledState:
    """What a predicate judges: the physics state after the motion and the settling.

    Fields:
        initial_pose: 4x4 link pose of the object before the motion, task frame [m].
        final_pose: 4x4 link pose after settling, task frame [m].
        at_rest: the object (and companions) stayed still for :data:`REST_DURATION_S`.
        on_table: the object rests on the table and on nothing else.
        body_centre: (3,) the object's centre in its link frame
            (:meth:`~binomap_core.objects.category.ObjectCategory.centre`) [m]. The link origin lies
            on the support surface, and a ball that rolls carries it around its centre, so how far
            an object moved is measured at :attr:`initial_centre` and :attr:`final_centre`.
        touching_grippers: arms still touching the object at the end.
        peak_force_n: largest summed contact force between the object and an arm [N].
        companions_final: 4x4 link poses of companion bodies (a basket's load), task frame [m].
        companions_supported: per companion, whether the object supports it from below.
    """

    initial_pose: np.ndarray
    final_pose: np.ndarray
    at_rest: bool
    on_table: bool
    body_centre: np.ndarray
    touching_grippers: tuple[Arm, ...] = ()
    peak_force_n: float = 0.0
    companions_final: tuple[np.ndarray, ...] = ()
    companions_supported: tuple[bool, ...] = ()

    def __post_init__(self) -> None:
        for name in ("initial_pose", "final_pose"):
            T = np.asarray(getattr(self, name), dtype=np.float64)
            if T.shape != (4, 4) or not np.all(np.isfinite(T)):
                raise ValueError(f"{name} must be a finite 4x4 transform")
            object.__setattr__(self, name, T)
        centre = np.asarray(self.body_centre, dtype=np.float64)
        if centre.shape != (3,) or not np.all(np.isfinite(centre)):
            raise ValueError("body_centre must be a finite 3-vector")
        object.__setattr__(self, "body_centre", centre)
        if len(self.companions_final) != len(self.companions_supported):
            raise ValueError("companions_final and companions_supported must have the same length")
        if not (math.isfinite(self.peak_force_n) and self.peak_force_n >= 0.0):
            raise ValueError("peak_force_n must be finite and non-negative")

    @property
    def initial_centre(self) -> np.ndarray:
        """(3,) the object's centre before the motion, task frame [m]."""
        return np.asarray(self.initial_pose[:3, :3] @ self.body_centre + self.initial_pose[:3, 3])

    @property
    def final_centre(self) -> np.ndarray:
        """(3,) the object's centre after settling, task frame [m]."""
        return np.asarray(self.final_pose[:3, :3] @ self.body_centre + self.final_pose[:3, 3])


NARROW = PlacementRegion.centred(0.03, 0.03)
"""The placements of ``binomap bench``'s trials: within +-3 cm of the task-frame origin, yaw 0 (the
default of a pair)."""
NARROW_YAWED = PlacementRegion.centred(0.03, 0.03, math.radians(15.0))
"""``binomap bench``'s placements of an object whose yaw matters: +-3 cm and +-15 deg."""


@dataclass(frozen=True)
class TaskPair:
    """One object-task pair, defined once and referenced by skills, nominal motions and benchmarks.

    Fields:
        name: unique id, ``<skill>-<category>``.
        skill: the skill name (poking, pivoting, pushing, wrapping).
        skill_category: the skill's category (single arm, primary/support, cooperative).
        primary_arm: the arm that manipulates (``None`` for cooperative skills).
        category: the object category name.
        initial_state: the object's initial state (one of the category states).
        goal: the pair's own success predicate.
        placements: the region of ``binomap bench``'s trial placements, offsets from the task-frame
            origin, centred on it (default :data:`NARROW`).
        description: one line for people.
        max_force_n: over-compression bound on the object-arm contact force [N].
        physics: the physics its trials run with (the scenes a benchmark makes for it carry them).
        hyperparameters: skill hyperparameters this pair overrides for its demonstrations, e.g.
            stage 2's ``n_anchors`` or Eq. 4's ``press_m`` (the skill's defaults otherwise); keys
            of the skill's :class:`~binomap_core.skill.hyperparameters.Hyperparameters` model,
            checked when the pair is looked up (:func:`check_task_pair`).
    """

    name: str
    skill: str
    skill_category: SkillCategory
    primary_arm: Arm | None
    category: str
    initial_state: str
    goal: Goal
    placements: PlacementRegion = NARROW
    description: str = ""
    max_force_n: float = DEFAULT_FORCE_BOUND_N
    physics: PhysicsSettings = PAIR_PHYSICS
    hyperparameters: Mapping[str, HyperValue] = field(default_factory=dict, hash=False)

    def __post_init__(self) -> None:
        if self.name != f"{self.skill}-{self.category}":
            raise ConfigError(f"task pair name must be '<skill>-<category>', got '{self.name}'")
        if self.initial_state not in OBJECT_STATES:
            raise ConfigError(
                f"unknown initial state '{self.initial_state}' (states: {', '.join(OBJECT_STATES)})"
            )
        if (self.skill_category is SkillCategory.COOPERATIVE) != (self.primary_arm is None):
            raise ConfigError("cooperative pairs have no primary arm; the others need one")
        if self.max_force_n <= 0.0:
            raise ConfigError("max_force_n must be positive")
        if self.placements.centre_xy.any():
            raise ConfigError(
                "a task pair's placements must be centred on the task-frame origin "
                f"(x, y centre {tuple(self.placements.centre_xy)} m)"
            )

    def hyperparameter_overrides(self) -> dict[str, HyperValue]:
        """The skill hyperparameters this pair overrides (a copy of :attr:`hyperparameters`)."""
        return dict(self.hyperparameters)

    def judge(self, state: SettledState) -> Verdict:
        """The common conditions (force bound, at rest, on the table, released), then the goal."""
        common = judge_common(state, self.max_force_n)
        return common if not common.success else self.goal.judge(state)


def check_task_pair(pair: TaskPair) -> TaskPair:
    """``pair``, once its hyperparameter overrides are checked against its skill's model.

    Raises:
        ConfigError: an override names no hyperparameter of the skill (the message names the pair,
            the key and the closest valid one) or has the wrong type.
        UnknownPluginError: the pair's skill is not registered.
    """
    from binomap_core import plugins

    skill: Skill = plugins.get("skill", pair.skill)
    try:
        skill.hyperparameter_values(pair.hyperparameters)
    except ConfigError as err:
        raise ConfigError(f"task pair '{pair.name}': {err.message}", field=err.field) from None
    return pair


def get_task_pair(name: str) -> TaskPair:
    """The registered task pair ``name``, checked (:func:`check_task_pair`).

    Raises:
        UnknownPluginError: no such pair; the message lists the registered ones.
        ConfigError: what :func:`check_task_pair` raises.
    """
    from binomap_core import plugins

    return check_task_pair(plugins.get("task_pair", name))


def find_task_pair(skill: str, category: str) -> TaskPair:
    """The registered task pair of ``skill`` on object ``category``, checked (:func:`check_task_pair`).

    Raises:
        UnknownPluginError: no such pair; the message lists the registered ones.
        ConfigError: what :func:`check_task_pair` raises.
    """
    from binomap_core import plugins

    reg = plugins.registry("task_pair")
    for entry in reg:
        if entry.obj.skill == skill and entry.obj.category == category:
            return check_task_pair(entry.obj)
    raise UnknownPluginError("task pair", f"{skill}-{category}", reg.names())
