"""What a planner's text generator gives back, and the interface the planner needs of one (a local
transformers model, or a scripted stand-in in tests)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from binomap_core.runtime.instruct.language_model.grammar import Grammar
from binomap_core.runtime.instruct.language_model.prompt import Prompt
from binomap_core.runtime.instruct.language_model.settings import PlannerSettings


@dataclass(frozen=True)
class Generation:
    """One generated output: its ``text``, how many ``tokens`` it took, the wall time of the
    generation, the prompt's forward pass included [s], and the prompt's length [tokens] (0 for a
    stand-in that reads no tokens)."""

    text: str
    tokens: int
    seconds: float
    prompt_tokens: int = 0

    @property
    def tokens_per_s(self) -> float:
        """Tokens generated per second of wall time [1/s] (0 for an instant stand-in)."""
        return self.tokens / self.seconds if self.seconds > 0.0 else 0.0


class TextGenerator(Protocol):
    """Writes a document of a grammar for a prompt."""

    def generate(self, prompt: Prompt, grammar: Grammar, settings: PlannerSettings) -> Generation:
        """A whole document of ``grammar`` for ``prompt``, within ``settings.max_tokens`` tokens."""
        ...
