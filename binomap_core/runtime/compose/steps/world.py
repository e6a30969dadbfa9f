"""The built-in step types that look at the world or move the arms without an object: ``perceive``,
``check`` and ``move``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from pydantic import Field

from binomap_core.models import ARMS, Arm
from binomap_core.runtime.compose.keys import IDENTIFIER, StepKeys
from binomap_core.runtime.compose.resolve import StepContext
from binomap_core.runtime.compose.step_type import StepType
from binomap_core.runtime.compose.task import Binding, Condition, Resolved

NAMED_POSES: tuple[str, ...] = ("home",)
"""The poses a ``move`` step may go to: ``home``, the robot's home configuration."""


class PerceiveKeys(StepKeys):
    """``perceive: QUERY``: look for objects in words with a perception ``backend`` and bind the
    one found (or, with ``all: true``, the list of all found) as ``as``. ``category`` narrows the
    scene objects the name may stand for; without it, any scene object."""

    perceive: str = Field(min_length=1)
    backend: str = "sim"
    as_: str = Field(alias="as", pattern=IDENTIFIER)
    category: str | None = None
    all_: bool = Field(default=False, alias="all", strict=True)


@dataclass(frozen=True)
class Perception:
    """A resolved ``perceive``: the text ``query``, the perception ``backend``, the ``category``
    asked for (or ``None``) and the ``binding`` it makes."""

    query: str
    backend: str
    category: str | None
    binding: Binding


class PerceiveStep(StepType[PerceiveKeys]):
    """``perceive``: bind scene objects found by a perception backend."""

    name = "perceive"
    model = PerceiveKeys

    def resolve(self, keys: PerceiveKeys, ctx: StepContext) -> Resolved[Perception]:
        """The backend and category must be registered; the scene must hold an object it may find."""
        query = ctx.text("perceive", keys.perceive)
        ctx.lookup(ctx.catalog.perception, keys.backend, "backend")
        objects = list(ctx.scene.objects)
        if keys.category is not None:
            ctx.lookup(ctx.catalog.categories, keys.category, "category", "object category")
            objects = [o for o in objects if o.category == keys.category]
        if not objects:
            held = ", ".join(f"{o.name} ({o.category})" for o in ctx.scene.objects) or "none"
            raise ctx.error(
                "category" if keys.category else "perceive",
                f"the scene holds no {keys.category or 'object'} to perceive (its objects: {held})",
            )
        binding = ctx.new_binding("as", keys.as_, many=keys.all_, candidates=[o.name for o in objects])
        return Resolved(Perception(query, keys.backend, keys.category, binding), binds=(binding,))


class CheckKeys(StepKeys):
    """``check: PREDICATE``: judge a registered predicate of ``object`` (and ``other``)."""

    check: str = Field(min_length=1)
    object: str = Field(min_length=1)
    other: str | None = Field(default=None, min_length=1)


class CheckStep(StepType[CheckKeys]):
    """``check``: a predicate that must hold at this point of the task."""

    name = "check"
    model = CheckKeys

    def resolve(self, keys: CheckKeys, ctx: StepContext) -> Resolved[Condition]:
        """The predicate and its objects must be known."""
        return Resolved(ctx.condition((), "check", keys.check, keys.object, keys.other))


class MoveKeys(StepKeys):
    """``move: POSE``: bring ``arms`` (``both``, ``left`` or ``right``) to a named pose."""

    move: str = Field(min_length=1)
    arms: Literal["both", "left", "right"] = "both"


@dataclass(frozen=True)
class Move:
    """A resolved ``move``: the named ``pose`` and the ``arms`` that go there."""

    pose: str
    arms: tuple[Arm, ...]


class MoveStep(StepType[MoveKeys]):
    """``move``: arms to a named pose."""

    name = "move"
    model = MoveKeys

    def resolve(self, keys: MoveKeys, ctx: StepContext) -> Resolved[Move]:
        """The pose must be one of :data:`NAMED_POSES`."""
        if keys.move not in NAMED_POSES:
            raise ctx.error("move", f"unknown pose '{keys.move}'", choices=NAMED_POSES, value=keys.move)
        arms: tuple[Arm, ...] = ARMS if keys.arms == "both" else (keys.arms,)
        return Resolved(Move(keys.move, arms))
