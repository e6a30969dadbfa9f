"""A transformers model loaded from a local folder, generating under the flat form's grammar.

This module imports torch and transformers; the planner imports it only when it first proposes,
so that binomap without the ``vlm`` extra still imports and lists the planner.

A folder whose ``config.json`` names a vision-language model type (one transformers loads with
``AutoModelForImageTextToText``: LLaVA, Qwen2-VL, Idefics3/SmolVLM, PaliGemma, ...) is loaded with
its processor and given the scene camera's image; any other is loaded as a causal language model
with its tokenizer. Nothing is downloaded: every load passes ``local_files_only`` (and the planner
sets the Hugging Face offline switches before it imports this module).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from transformers import (
    AutoModelForCausalLM,
    AutoModelForImageTextToText,
    AutoProcessor,
    AutoTokenizer,
    GenerationConfig,
    LogitsProcessor,
    LogitsProcessorList,
    StoppingCriteria,
    StoppingCriteriaList,
)
from transformers.models.auto.modeling_auto import MODEL_FOR_IMAGE_TEXT_TO_TEXT_MAPPING_NAMES

from binomap_core.errors import ConfigError, ModelMissingError
from binomap_core.runtime.instruct.language_model.constraint import TokenConstraint
from binomap_core.runtime.instruct.language_model.generation import Generation
from binomap_core.runtime.instruct.language_model.grammar import Grammar, State
from binomap_core.runtime.instruct.language_model.prompt import Prompt
from binomap_core.runtime.instruct.language_model.settings import PlannerSettings

ANSWER_CUE = "\nTask (JSON): "
"""What follows the prompt for a model without a chat template."""


class _Reader:
    """The grammar state of the tokens generated so far, brought up to date from ``input_ids``
    (one row) on each call, for the processor and the stopping rule alike."""

    def __init__(self, constraint: TokenConstraint, prompt_tokens: int) -> None:
        self.constraint = constraint
        self.prompt_tokens = prompt_tokens
        self.state: State = constraint.start()
        self.read = 0

    def sync(self, input_ids: torch.Tensor) -> State:
        """The state after every generated token of ``input_ids`` (1, length)."""
        for token in input_ids[0, self.prompt_tokens + self.read :].tolist():
            self.state = self.constraint.advance(self.state, int(token))
            self.read += 1
        return self.state


class GrammarProcessor(LogitsProcessor):
    """Masks every token that would leave the grammar, or leave too little of ``max_new_tokens``
    to finish the document, to ``-inf``. The model's own generation defaults are cleared when it
    loads, so no processor before this one excludes tokens."""

    def __init__(self, reader: _Reader, max_new_tokens: int) -> None:
        self.reader = reader
        self.max_new_tokens = max_new_tokens

    def __call__(self, input_ids: torch.Tensor, scores: torch.Tensor) -> torch.Tensor:
        state = self.reader.sync(input_ids)
        allowed = torch.from_numpy(
            self.reader.constraint.allowed(state, self.max_new_tokens - self.reader.read)
        )
        masked = torch.full_like(scores, float("-inf"))
        masked[:, allowed] = scores[:, allowed]
        return masked


class GrammarStop(StoppingCriteria):
    """Stops as soon as the output is a whole document."""

    def __init__(self, reader: _Reader) -> None:
        self.reader = reader

    def __call__(self, input_ids: torch.Tensor, scores: torch.Tensor, **kwargs: Any) -> torch.Tensor:
        done = self.reader.constraint.done(self.reader.sync(input_ids))
        return torch.full((input_ids.shape[0],), done, dtype=torch.bool, device=input_ids.device)


class SeededSampler(LogitsProcessor):
    """Samples one token from the scores at ``temperature`` with its own seeded generator and
    leaves only it, so that greedy decoding takes it: generation samples without the warpers a
    model's defaults would add (a top-k before the grammar could cut every allowed token)."""

    def __init__(self, temperature: float, seed: int) -> None:
        self.temperature = temperature
        self.generator = torch.Generator().manual_seed(seed)

    def __call__(self, input_ids: torch.Tensor, scores: torch.Tensor) -> torch.Tensor:
        probs = torch.softmax(scores.float() / self.temperature, dim=-1)
        pick = torch.multinomial(probs, 1, generator=self.generator)
        out = torch.full_like(scores, float("-inf"))
        out.scatter_(1, pick, 0.0)
        return out


@dataclass
class LocalModel:
    """A model and its tokenizer (and processor, for a model that takes images) from one folder.

    Fields:
        folder: where it was loaded from.
        model: the transformers model, in eval mode.
        tokenizer: its tokenizer.
        processor: its processor, for a vision-language model (``None``: text only).
        texts: each token's text as it reads after other text (``None``: a special token).
    """

    folder: Path
    model: Any
    tokenizer: Any
    processor: Any
    texts: tuple[str | None, ...]

    @property
    def takes_images(self) -> bool:
        """Whether the model is given the scene camera's image."""
        return self.processor is not None

    @classmethod
    def load(cls, folder: Path) -> LocalModel:
        """The model saved in ``folder``.

        Raises:
            ModelMissingError: no such folder, no ``config.json`` in it, or transformers cannot
                load a model and a tokenizer from it.
        """
        config = folder / "config.json"
        if not config.is_file():
            raise ModelMissingError(
                f"the transformers planner's model folder {folder} has no config.json: save a model and its "
                "tokenizer (or processor) there with save_pretrained"
            )
        try:
            model_type = json.loads(config.read_text()).get("model_type", "")
            if model_type in MODEL_FOR_IMAGE_TEXT_TO_TEXT_MAPPING_NAMES:
                processor = AutoProcessor.from_pretrained(folder, local_files_only=True)
                tokenizer = processor.tokenizer
                model = AutoModelForImageTextToText.from_pretrained(folder, local_files_only=True)
            else:
                processor = None
                tokenizer = AutoTokenizer.from_pretrained(folder, local_files_only=True)
                model = AutoModelForCausalLM.from_pretrained(folder, local_files_only=True)
        except (OSError, ValueError, KeyError) as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise ModelMissingError(f"cannot load a model from {folder}: {first}") from None
        model.eval()
        model.generation_config = GenerationConfig()  # no defaults (top-k, penalties, forced tokens)
        return cls(folder, model, tokenizer, processor, token_texts(tokenizer, _vocab_size(model)))

    def inputs(self, prompt: Prompt) -> dict[str, torch.Tensor]:
        """The model's inputs for ``prompt``: through the chat template when the tokenizer (or
        processor) has one, with the image for a model that takes images."""
        if self.processor is not None:
            content: list[dict[str, str]] = [{"type": "text", "text": prompt.text}]
            images = None
            if prompt.image is not None:
                content.insert(0, {"type": "image"})
                images = [prompt.image]
            text = self.processor.apply_chat_template(
                [{"role": "user", "content": content}], tokenize=False, add_generation_prompt=True
            )
            return dict(self.processor(text=[text], images=images, return_tensors="pt"))
        if getattr(self.tokenizer, "chat_template", None):
            text = self.tokenizer.apply_chat_template(
                [{"role": "user", "content": prompt.text}], tokenize=False, add_generation_prompt=True
            )
            return dict(self.tokenizer(text, return_tensors="pt", add_special_tokens=False))
        return dict(self.tokenizer(prompt.text + ANSWER_CUE, return_tensors="pt"))

    def generate(self, prompt: Prompt, grammar: Grammar, settings: PlannerSettings) -> Generation:
        """A whole document of ``grammar``, generated for ``prompt`` within ``settings.max_tokens``.

        Raises:
            ConfigError: the prompt and the token budget do not fit the model's context, or the
                budget cannot hold even the shortest document.
        """
        constraint = TokenConstraint(grammar, self.texts)
        shortest = grammar.rest(grammar.start())
        if shortest > settings.max_tokens:
            raise ConfigError(
                f"max_tokens {settings.max_tokens} cannot hold the shortest task ({shortest} tokens)",
                field="max_tokens",
            )
        inputs = self.inputs(prompt)
        prompt_tokens = int(inputs["input_ids"].shape[1])
        reader = _Reader(constraint, prompt_tokens)
        processors: list[LogitsProcessor] = [GrammarProcessor(reader, settings.max_tokens)]
        tokens, seconds = self._run(inputs, processors, settings, settings.max_tokens, GrammarStop(reader))
        return Generation(constraint.text(tokens), len(tokens), seconds, prompt_tokens)

    def generate_free(self, prompt: Prompt, tokens: int, settings: PlannerSettings) -> Generation:
        """Exactly ``tokens`` tokens for ``prompt`` without the grammar (the speed baseline); the
        text is the tokenizer's decoding."""
        inputs = self.inputs(prompt)
        out, seconds = self._run(inputs, [], settings, tokens, None)
        text = self.tokenizer.decode(out, skip_special_tokens=True)
        return Generation(text, len(out), seconds, int(inputs["input_ids"].shape[1]))

    def _run(
        self,
        inputs: dict[str, torch.Tensor],
        processors: list[LogitsProcessor],
        settings: PlannerSettings,
        max_new_tokens: int,
        stop: StoppingCriteria | None,
    ) -> tuple[list[int], float]:
        """Greedy generation through ``processors`` (then the sampler, at a temperature above 0):
        the new token ids and the wall time [s]."""
        prompt_tokens = int(inputs["input_ids"].shape[1])
        limit = _context(self.model)
        if limit is not None and prompt_tokens + max_new_tokens > limit:
            raise ConfigError(
                f"the prompt is {prompt_tokens} tokens and max_tokens {max_new_tokens}, but the model at "
                f"{self.folder} takes at most {limit} tokens",
                field="max_tokens",
            )
        if settings.temperature > 0.0:
            processors = [*processors, SeededSampler(settings.temperature, settings.seed)]
        config = GenerationConfig(
            max_new_tokens=max_new_tokens, do_sample=False, num_beams=1, pad_token_id=self._pad_id()
        )
        tic = time.perf_counter()
        with torch.no_grad():
            out = self.model.generate(
                **inputs,
                generation_config=config,
                logits_processor=LogitsProcessorList(processors),
                stopping_criteria=StoppingCriteriaList([] if stop is None else [stop]),
            )
        seconds = time.perf_counter() - tic
        return [int(t) for t in out[0, prompt_tokens:].tolist()], seconds

    def _pad_id(self) -> int:
        """The padding id generation reports (one row is never padded): the tokenizer's pad or end
        token, else 0."""
        for token in (self.tokenizer.pad_token_id, self.tokenizer.eos_token_id):
            if token is not None:
                return int(token)
        return 0


def token_texts(tokenizer: Any, size: int) -> tuple[str | None, ...]:
    """The text of each of the first ``size`` token ids as it reads after other text (a leading
    space marker or a byte-level character decoded in context): each is decoded after an anchor
    token and the anchor's own text removed. Special tokens, ids the tokenizer does not know and
    tokens that decode to part of a character get ``None``."""
    anchor = tokenizer.encode("{", add_special_tokens=False)[-1]
    lead = tokenizer.decode([anchor], clean_up_tokenization_spaces=False)
    known = min(size, len(tokenizer))
    decoded = tokenizer.batch_decode([[anchor, i] for i in range(known)], clean_up_tokenization_spaces=False)
    special = set(tokenizer.all_special_ids)
    texts: list[str | None] = []
    for token, text in enumerate(decoded):
        ok = token not in special and text.startswith(lead) and "\ufffd" not in text
        texts.append(text[len(lead) :] if ok else None)
    return tuple(texts) + (None,) * (size - known)


def _vocab_size(model: Any) -> int:
    """The number of scores the model gives per step (its output layer's rows)."""
    return int(model.get_output_embeddings().weight.shape[0])


def _context(model: Any) -> int | None:
    """The most tokens the model's positions allow, if its configuration says."""
    text = model.config.get_text_config()
    for name in ("max_position_embeddings", "n_positions"):
        value = getattr(text, name, None)
        if isinstance(value, int):
            return value
    return None
