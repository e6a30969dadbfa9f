"""The built-in step types that hold other steps: ``sequence``, ``for_each`` and ``include``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pydantic import Field

from binomap_core.runtime.compose.keys import IDENTIFIER, StepData, StepKeys
from binomap_core.runtime.compose.resolve import VARIABLE, StepContext
from binomap_core.runtime.compose.step_type import StepType
from binomap_core.runtime.compose.task import Binding, Resolved


class SequenceKeys(StepKeys):
    """``sequence: [STEPS]``: steps run in order as one step (one retry, fallback or post
    condition for all of them)."""

    sequence: tuple[StepData, ...] = Field(min_length=1)


class SequenceStep(StepType[SequenceKeys]):
    """``sequence``: a group of steps."""

    name = "sequence"
    model = SequenceKeys

    def resolve(self, keys: SequenceKeys, ctx: StepContext) -> Resolved[None]:
        """Its steps, resolved where it stands."""
        return Resolved(None, children=ctx.steps("sequence", keys.sequence))


class ForEachKeys(StepKeys):
    """``for_each: LIST``: run ``steps`` once for each object of a bound list, with the object bound
    as ``as``. The list is named bare (``bowls``) or as ``{bowls}``."""

    for_each: str = Field(min_length=1)
    as_: str = Field(alias="as", pattern=IDENTIFIER)
    steps: tuple[StepData, ...] = Field(min_length=1)


@dataclass(frozen=True)
class ForEach:
    """A resolved ``for_each``: the list it goes ``over`` and the ``item`` binding of its body."""

    over: Binding
    item: Binding


class ForEachStep(StepType[ForEachKeys]):
    """``for_each``: the same steps for every object of a list."""

    name = "for_each"
    model = ForEachKeys

    def resolve(self, keys: ForEachKeys, ctx: StepContext) -> Resolved[ForEach]:
        """The list must be bound; the body sees each object as ``as``."""
        braced = VARIABLE.fullmatch(keys.for_each)
        over = ctx.binding("for_each", braced.group(1) if braced else keys.for_each, many=True)
        item = ctx.new_binding("as", keys.as_, many=False, candidates=over.candidates)
        return Resolved(ForEach(over, item), children=ctx.steps("steps", keys.steps, binds=(item,)))


class IncludeKeys(StepKeys):
    """``include: FILE``: the steps of another task file (relative to this one), which names the
    same scene."""

    include: str = Field(min_length=1)


@dataclass(frozen=True)
class Include:
    """A resolved ``include``: the task file's ``path``."""

    path: Path


class IncludeStep(StepType[IncludeKeys]):
    """``include``: another task's steps, in place."""

    name = "include"
    model = IncludeKeys

    def resolve(self, keys: IncludeKeys, ctx: StepContext) -> Resolved[Include]:
        """The file must exist, be a task on the same scene and not include itself."""
        path = ctx.path("include", keys.include)
        return Resolved(Include(path), children=ctx.include("include", path))
