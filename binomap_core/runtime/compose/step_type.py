"""The step-type interface of the task composer: what a plugin registers through the
``binomap_composer_steps`` hook to add a kind of step."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, Generic, TypeVar

from binomap_core.runtime.compose.keys import StepKeys
from binomap_core.runtime.compose.resolve import StepContext
from binomap_core.runtime.compose.task import Resolved

K = TypeVar("K", bound=StepKeys)


class StepType(ABC, Generic[K]):
    """A kind of step.

    A step names its type with one key, :attr:`name`, whose value is its main argument
    (``skill: pivoting``). :attr:`model` validates all of the step's keys: it subclasses
    :class:`~binomap_core.runtime.compose.keys.StepKeys`, which adds the keys every step has, and
    has a field (or alias) called :attr:`name`. :meth:`resolve` then checks the values against the
    task: object and skill names, bound ``{name}`` variables, files.

    A step type validates; the composer plans and runs the built-in step types only
    (:func:`~binomap_core.runtime.compose.planning.plan`,
    :func:`~binomap_core.runtime.compose.closed_loop.run`), and refuses a task holding a plugin's
    step type before anything moves.

    Attributes:
        name: the key that names the type in a task file.
        model: the pydantic model of the step's keys.
        override: replace a registration of the same name on purpose.
    """

    name: str
    model: type[K]
    override: bool = False

    @abstractmethod
    def resolve(self, keys: K, ctx: StepContext) -> Resolved[Any]:
        """Check ``keys`` against the task and return the resolved arguments, the steps the step
        contains (``ctx.steps``, ``ctx.include``) and the names it binds.

        Raises:
            ConfigError: a value that the task cannot use, located with ``ctx.error`` (or one of
                ``ctx``'s helpers) at its key.
        """
