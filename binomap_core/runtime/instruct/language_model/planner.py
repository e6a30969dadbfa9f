"""The ``transformers`` task planner: a local language or vision-language model writes the task in
the flat form (:mod:`.flat_form`), its output constrained to that grammar while it is generated, so
that every output parses; the flat steps are then expanded into the composer's task file."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from binomap_core.errors import ConfigError, ModelMissingError
from binomap_core.runtime.compose.keys import TaskFile
from binomap_core.runtime.instruct.base import Critique, PlanRequest, TaskPlanner
from binomap_core.runtime.instruct.language_model.expansion import expand
from binomap_core.runtime.instruct.language_model.flat_form import FlatForm
from binomap_core.runtime.instruct.language_model.generation import Generation, TextGenerator
from binomap_core.runtime.instruct.language_model.prompt import build_prompt
from binomap_core.runtime.instruct.language_model.settings import MODEL_ENV, PlannerSettings

OFFLINE_ENV = ("HF_HUB_OFFLINE", "TRANSFORMERS_OFFLINE")
"""The Hugging Face switches that forbid the network, set before transformers is imported (the hub
reads them then); every load also passes ``local_files_only``."""


@dataclass(frozen=True)
class Proposal:
    """A proposed ``task`` and the ``generation`` it was expanded from."""

    task: TaskFile
    generation: Generation


class LanguageModelPlanner(TaskPlanner):
    """A task planner driven by a local transformers model (``--planner transformers``).

    Options (``--planner-option KEY=VALUE``): those of
    :class:`~binomap_core.runtime.instruct.language_model.settings.PlannerSettings`; ``model`` (or
    ``$BINOMAP_PLANNER_MODEL``) names the model folder. A model is loaded once per folder and kept.

    Args:
        generator: the text generator to use instead of a model loaded from the ``model`` option
            (a scripted stand-in, in tests).
    """

    name = "transformers"
    description = "a local language or vision-language model (transformers), its output constrained to the task's grammar"

    def __init__(self, generator: TextGenerator | None = None) -> None:
        self._generator = generator
        self._models: dict[Path, TextGenerator] = {}

    def propose(self, request: PlanRequest, critiques: Sequence[Critique] = ()) -> TaskFile:
        """The model's task for ``request``; ``critiques`` go into the prompt with their errors
        (see :meth:`proposal`)."""
        return self.proposal(request, critiques).task

    def proposal(self, request: PlanRequest, critiques: Sequence[Critique] = ()) -> Proposal:
        """The model's task for ``request`` with the generation it came from (its tokens and time).

        Raises:
            ConfigError: an unknown option, a value out of range, or no model folder given.
            ModelMissingError: torch or transformers missing, or no model in the folder.
            PlanRefused: nothing was perceived.
        """
        settings = PlannerSettings.from_options(request.options)
        form = FlatForm.build(request.catalog, request.observation, settings.max_steps)
        generator = self.generator(settings)
        generation = generator.generate(build_prompt(request, form, critiques), form.grammar, settings)
        return Proposal(expand(form.parse(generation.text), request), generation)

    def generator(self, settings: PlannerSettings) -> TextGenerator:
        """The generator for ``settings``: the one given, else the model of its folder, loaded on
        first use."""
        if self._generator is not None:
            return self._generator
        if settings.model is None:
            raise ConfigError(
                f"the transformers planner needs a model folder: --planner-option model=DIR or ${MODEL_ENV}",
                field="model",
            )
        key = settings.model.resolve()
        if key not in self._models:
            self._models[key] = load_model(settings.model)
        return self._models[key]


def load_model(folder: Path) -> TextGenerator:
    """The transformers model saved in ``folder`` (imports torch and transformers now).

    Raises:
        ModelMissingError: torch or transformers is not installed, or the folder holds no model.
    """
    for name in OFFLINE_ENV:
        os.environ[name] = "1"
    try:
        from binomap_core.runtime.instruct.language_model.local_model import LocalModel
    except ImportError as exc:
        raise ModelMissingError(
            f"the transformers planner needs torch and transformers ({exc.name or exc} is missing): "
            "pip install -e '.[vlm]'"
        ) from None
    return LocalModel.load(folder)
