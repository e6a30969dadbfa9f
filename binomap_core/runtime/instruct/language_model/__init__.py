"""The ``transformers`` task planner: a local language or vision-language model whose output is
constrained, token by token, to a flattened form of the task schema, then expanded into a task
file (``docs/planners.md``)."""

from __future__ import annotations

from binomap_core.runtime.instruct.language_model.flat_form import FlatForm
from binomap_core.runtime.instruct.language_model.generation import Generation, TextGenerator
from binomap_core.runtime.instruct.language_model.grammar import Grammar
from binomap_core.runtime.instruct.language_model.planner import LanguageModelPlanner, Proposal
from binomap_core.runtime.instruct.language_model.prompt import Prompt, build_prompt
from binomap_core.runtime.instruct.language_model.settings import MODEL_ENV, PlannerSettings

__all__ = [
    "MODEL_ENV",
    "FlatForm",
    "Generation",
    "Grammar",
    "LanguageModelPlanner",
    "PlannerSettings",
    "Prompt",
    "Proposal",
    "TextGenerator",
    "build_prompt",
]
