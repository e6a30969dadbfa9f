"""The built-in ``skill`` step: a learned primitive run on a scene object.

The skill and the object's category select the task pair (pivoting and a bowl: ``pivoting-bowl``);
the primitive file must be one that ``binomap learn`` wrote for that skill and category.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pydantic import Field

from binomap_core.errors import ConfigError, InputError
from binomap_core.io import load_model
from binomap_core.models import BimanualPrimitive
from binomap_core.runtime.compose.keys import StepKeys
from binomap_core.runtime.compose.resolve import StepContext, is_file
from binomap_core.runtime.compose.step_type import StepType
from binomap_core.runtime.compose.task import ObjectRef, Resolved
from binomap_core.skill import Skill
from binomap_core.tasks.model import TaskPair


class SkillKeys(StepKeys):
    """``skill: NAME``: run the learned ``primitive`` (a file, relative to the task file; ``{robot}``
    stands for the task's robot) of a registered skill on ``object``."""

    skill: str = Field(min_length=1)
    object: str = Field(min_length=1)
    primitive: str = Field(min_length=1)


@dataclass(frozen=True)
class SkillRun:
    """A resolved ``skill`` step.

    Fields:
        skill: the skill's name.
        object: the object it acts on.
        pair: the task pair that the skill and the object's category select.
        primitive: the primitive file.
        learned: whether the primitive file exists (it was checked if so).
    """

    skill: str
    object: ObjectRef
    pair: str
    primitive: Path
    learned: bool


class SkillStep(StepType[SkillKeys]):
    """``skill``: one learned bimanual skill on one object."""

    name = "skill"
    model = SkillKeys

    def resolve(self, keys: SkillKeys, ctx: StepContext) -> Resolved[SkillRun]:
        """The skill must be registered, serve the object's category, and the primitive be its."""
        skill: Skill = ctx.lookup(ctx.catalog.skills, keys.skill, "skill")
        target = ctx.object("object", keys.object)
        pair = _task_pair(ctx, keys.skill, target)
        path = ctx.path("primitive", keys.primitive)
        learned = _check_primitive(ctx, path, skill, pair)
        return Resolved(SkillRun(keys.skill, target, pair.name, path, learned))


def _task_pair(ctx: StepContext, skill: str, target: ObjectRef) -> TaskPair:
    """The one task pair of ``skill`` on every object ``target`` may stand for."""
    pairs: dict[str, TaskPair] = {}
    for name in target.candidates:
        category = ctx.scene_object(name).category
        pair = ctx.catalog.task_pair(skill, category)
        if pair is None:
            served = sorted(e.obj.category for e in ctx.catalog.task_pairs if e.obj.skill == skill)
            what = f"'{name}'" if target.variable is None else f"'{name}' (which {target.text} may name)"
            raise ctx.error(
                "object",
                f"skill '{skill}' has no task pair for {what}, a {category} "
                f"(it serves: {', '.join(served) or 'nothing'})",
            )
        pairs[pair.name] = pair
    if len(pairs) > 1:
        raise ctx.error(
            "object",
            f"{target.text} may name objects of several categories ({', '.join(sorted(pairs))}), each "
            "with its own primitive: give its perceive step a category",
        )
    return next(iter(pairs.values()))


def _check_primitive(ctx: StepContext, path: Path, skill: Skill, pair: TaskPair) -> bool:
    """Whether the primitive file exists; if it does, it must be a valid primitive of ``pair``'s
    skill, learned on its category, with hyperparameters the skill knows."""
    if not is_file(path):
        if ctx.require_primitives:
            raise ctx.error("primitive", f"no primitive file at {path} (learn one with 'binomap learn')")
        ctx.note_missing_primitive(path)
        return False
    try:
        primitive = load_model(BimanualPrimitive, path)
    except InputError as exc:
        raise ctx.error("primitive", f"not a usable primitive: {exc}") from None
    if primitive.skill != pair.skill:
        raise ctx.error(
            "primitive", f"{path} is a primitive of skill '{primitive.skill}', not of '{pair.skill}'"
        )
    learned_on = primitive.base_object.category
    if learned_on is not None and learned_on != pair.category:
        raise ctx.error(
            "primitive",
            f"{path} was learned on a {learned_on}, but task pair {pair.name} needs one learned on a "
            f"{pair.category}",
        )
    try:
        skill.hyperparameter_values(primitive.hyperparameters)
    except ConfigError as err:
        raise ctx.error("primitive", f"{path}: hyperparameters.{err.field}: {err.message}") from None
    return True
