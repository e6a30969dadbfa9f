"""The transformers planner's settings, from ``--planner-option KEY=VALUE`` (and the model folder
from the environment when no option names it)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from pydantic import Field, ValidationError

from binomap_core.errors import ConfigError
from binomap_core.io import validation_error
from binomap_core.models.base import FrozenModel

MODEL_ENV = "BINOMAP_PLANNER_MODEL"
"""Environment variable: the local model folder, when no ``model`` option is given."""


class PlannerSettings(FrozenModel):
    """How the transformers planner generates a task.

    Fields:
        model: the folder of a transformers model saved with ``save_pretrained`` (its
            ``config.json``, weights and tokenizer or processor); nothing is downloaded.
        max_tokens: the most tokens the model may generate for one task [tokens]; the constraint
            closes the output before the budget runs out.
        max_steps: the most steps a proposed task may hold [-].
        temperature: 0 chooses the likeliest allowed token at every step (the same task for the
            same prompt); above 0, tokens are sampled from the allowed ones at this temperature.
        seed: the seed of that sampling.
    """

    model: Path | None = None
    max_tokens: int = Field(default=512, ge=32, le=8192)
    max_steps: int = Field(default=16, ge=1, le=64)
    temperature: float = Field(default=0.0, ge=0.0, le=5.0)
    seed: int = Field(default=0, ge=0)

    @classmethod
    def from_options(cls, options: Mapping[str, str]) -> PlannerSettings:
        """The settings ``options`` give, the model folder defaulting to ``$BINOMAP_PLANNER_MODEL``.

        Raises:
            ConfigError: an unknown key (the known ones listed) or a value out of its range.
        """
        known = tuple(cls.model_fields)
        for key in options:
            if key not in known:
                raise ConfigError(
                    f"unknown option '{key}' of the transformers planner", field=key, choices=known, value=key
                )
        values: dict[str, str] = dict(options)
        if "model" not in values and os.environ.get(MODEL_ENV):
            values["model"] = os.environ[MODEL_ENV]
        try:
            return cls.model_validate(values)
        except ValidationError as exc:
            err = validation_error(exc, None)
            raise ConfigError(f"planner option: {err.message}", field=err.field) from None
