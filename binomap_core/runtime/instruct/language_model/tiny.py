"""A tiny language model with random weights, built offline, for testing and measuring the
planner's plumbing (prompt, constrained decoding, expansion) without a downloaded model: a 2-layer
GPT-2 and a byte-level BPE tokenizer trained on a few strings, saved as a model folder.

Its tasks are valid (the constraint sees to that) but mean nothing: the weights are random. This
module imports torch, transformers and tokenizers.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import torch
from tokenizers import Tokenizer, decoders, models, pre_tokenizers, trainers
from transformers import GPT2Config, GPT2LMHeadModel, PreTrainedTokenizerFast

CORPUS = (
    '{"steps":[{"skill":"pivoting","object":"bowl_large"},{"grasp":"bowl_base","arms":"both"}]}',
    '{"lift":"basket","height_m":0.1},{"place":"pitcher","at_xy_m":[0.7,-0.13]},{"move":"home"}',
    "flip all the bowls and stack them; the objects perceived: a bowl, inverted, at x 0.55",
)
"""What the tokenizer's merges are learned from: a few flat-form steps and prompt words, so that
tokens span several characters as a real model's do."""
END_TOKEN = "<eos>"
"""The tokenizer's end-of-text token."""


def build_tiny_model(
    folder: Path,
    *,
    corpus: Sequence[str] = CORPUS,
    vocab_size: int = 400,
    layers: int = 2,
    width: int = 32,
    context: int = 4096,
    seed: int = 0,
) -> Path:
    """Build and save the tiny model in ``folder`` (created if needed) and return it.

    Args:
        corpus: the strings the tokenizer's merges are learned from.
        vocab_size: the most tokens the tokenizer has (256 bytes, the end token, the merges).
        layers: transformer layers; width: embedding size; context: the most positions [tokens].
        seed: the seed of the random weights.
    """
    bpe = Tokenizer(models.BPE())
    bpe.pre_tokenizer = pre_tokenizers.ByteLevel(add_prefix_space=False)
    bpe.decoder = decoders.ByteLevel()
    trainer = trainers.BpeTrainer(
        vocab_size=vocab_size,
        initial_alphabet=pre_tokenizers.ByteLevel.alphabet(),
        special_tokens=[END_TOKEN],
    )
    bpe.train_from_iterator(list(corpus) * 4, trainer)
    tokenizer = PreTrainedTokenizerFast(tokenizer_object=bpe, eos_token=END_TOKEN)
    end = tokenizer.eos_token_id
    config = GPT2Config(
        vocab_size=len(tokenizer), n_positions=context, n_embd=width, n_layer=layers, n_head=2,
        eos_token_id=end, bos_token_id=end,
    )  # fmt: skip
    torch.manual_seed(seed)
    folder.mkdir(parents=True, exist_ok=True)
    GPT2LMHeadModel(config).save_pretrained(folder)
    tokenizer.save_pretrained(folder)
    return folder
