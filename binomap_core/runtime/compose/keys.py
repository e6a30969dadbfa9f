"""The task file's YAML keys as pydantic models: the file itself (kind ``task``), the keys every
step shares and the conditions its ``pre`` and ``post`` name.

A step is a mapping with exactly one key that names its type (``skill: pivoting``); that key's
value is the step's main argument. A step type's model subclasses :class:`StepKeys`, which adds
the common keys. Nested steps (``fallback``, ``on_failure``, a sequence's body) stay plain mappings
here: each is validated by the model of its own type once the loader has seen which type it is.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Annotated, Any

from pydantic import Field, WithJsonSchema

from binomap_core.models.base import FrozenModel, VersionedFile

STEP_DEF = "TaskStep"
"""Name of the step definition in the task's JSON Schema (any registered step type)."""
IDENTIFIER = r"^[A-Za-z_][A-Za-z0-9_]*$"
"""The form of a bound name (``as:``): a letter or underscore, then letters, digits, underscores."""
STEP_ID = r"^[A-Za-z0-9_-]+$"
"""The form of an explicit step ``id`` (letters, digits, ``_`` and ``-``; a default id is the
step's path in the file, ``steps[2].fallback[0]``, which holds brackets and so never collides)."""
MAX_RETRY = 100
"""The largest ``retry`` count [-]."""

StepData = Annotated[dict[str, Any], WithJsonSchema({"$ref": f"#/$defs/{STEP_DEF}"})]
"""A nested step, validated by its own type's model once its type key is known."""


class Recovery(StrEnum):
    """How far up the recovery ladder a failed step may go, lowest rung first: perceive the world
    again, re-run stage-3 adaptation from the object's new pose and size, retry up to ``retry``
    times, try the ``fallback`` steps in order, run the ``on_failure`` steps. ``none`` switches the
    ladder off for the step."""

    NONE = "none"
    RE_PERCEIVE = "re_perceive"
    RE_ADAPT = "re_adapt"
    RETRY = "retry"
    FALLBACK = "fallback"
    ON_FAILURE = "on_failure"

    @property
    def rank(self) -> int:
        """The rung's height: 0 for ``none``, 5 for ``on_failure``."""
        return list(Recovery).index(self)

    def reaches(self, rung: Recovery) -> bool:
        """Whether a step with this setting may go as far as ``rung``."""
        return self.rank >= rung.rank


class ConditionKeys(FrozenModel):
    """A condition: a registered ``predicate`` of ``object`` (a scene object's name or a bound
    ``{name}``), and ``other`` for a relation such as ``on_top``."""

    predicate: str = Field(min_length=1)
    object: str = Field(min_length=1)
    other: str | None = Field(default=None, min_length=1)


class StepKeys(FrozenModel):
    """The keys every step shares.

    Fields:
        id: the step's name in records; default its path in the file (``steps[2].fallback[0]``).
        pre: conditions that must hold before the step.
        post: conditions that must hold after it (besides a skill's own goal).
        retry: how many times the step may be run again after a failure [-].
        fallback: alternative steps, tried in order when the step and its retries failed.
        on_failure: steps run when everything else failed (pushing an object back, say).
        recovery: how far up the ladder a failure of this step may go (default: all of it).
    """

    id: str | None = Field(default=None, pattern=STEP_ID)
    pre: tuple[ConditionKeys, ...] = ()
    post: tuple[ConditionKeys, ...] = ()
    retry: int = Field(default=0, ge=0, le=MAX_RETRY, strict=True)
    fallback: tuple[StepData, ...] = ()
    on_failure: tuple[StepData, ...] = ()
    recovery: Recovery = Recovery.ON_FAILURE


COMMON_KEYS: tuple[str, ...] = tuple(StepKeys.model_fields)
"""The keys every step may have besides its type's own."""


class TaskFile(VersionedFile):
    """A task file (kind ``task``): its ``name``, the ``scene`` (a scene file, relative to the task
    file), an optional ``robot`` that overrides the scene's, and its ``steps``."""

    KIND = "task"
    SCHEMA_VERSION = 1

    name: str = Field(min_length=1)
    scene: str = Field(min_length=1)
    robot: str | None = Field(default=None, min_length=1)
    steps: tuple[StepData, ...] = Field(min_length=1)
