"""The grammar over a tokenizer's vocabulary: which tokens may come next in a state, and the state
each leads to.

The tokens' texts are walked as a trie from the current state, so a branch the grammar rejects is
dropped at its first character, and the answer for a state is kept: the decoder comes back to the
same states (the start of every step) again and again. A token is allowed only if, after it, the
document can still be finished within the tokens left (every character of the grammar has a token
of its own, so ``n`` characters take at most ``n`` tokens): the output always closes before the
budget ends.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from binomap_core.errors import ConfigError
from binomap_core.runtime.instruct.language_model.grammar import Grammar, State


@dataclass
class _TrieNode:
    """Tokens whose text ends here (``ids``) and the characters that continue a longer one."""

    ids: list[int] = field(default_factory=list)
    children: dict[str, _TrieNode] = field(default_factory=dict)


@dataclass(frozen=True)
class _Successors:
    """The tokens allowed in a state: their ids, the fewest characters left after each
    [characters], and the state each leads to."""

    ids: np.ndarray
    rests: np.ndarray
    states: dict[int, State]


class TokenConstraint:
    """``grammar`` over the vocabulary whose token texts are ``texts`` (``None``: a special token,
    never allowed).

    Raises:
        ConfigError: a character the grammar may need has no token of its own, so the output could
            not always be finished.
    """

    def __init__(self, grammar: Grammar, texts: Sequence[str | None]) -> None:
        self.grammar = grammar
        self.texts = texts
        alphabet = grammar.alphabet()
        self._root = _TrieNode()
        singles: set[str] = set()
        for token, text in enumerate(texts):
            if not text or not set(text) <= alphabet:
                continue
            node = self._root
            for ch in text:
                node = node.children.setdefault(ch, _TrieNode())
            node.ids.append(token)
            if len(text) == 1:
                singles.add(text)
        missing = sorted(alphabet - singles)
        if missing:
            raise ConfigError(
                "the model's tokenizer has no single token for "
                + ", ".join(repr(c) for c in missing)
                + ", which the task's grammar may need"
            )
        self._successors: dict[State, _Successors] = {}

    def start(self) -> State:
        """The state before the first token."""
        return self.grammar.start()

    def allowed(self, state: State, budget: int) -> np.ndarray:
        """The ids of the tokens allowed in ``state`` when ``budget`` tokens are left, this one
        included: their text keeps the output a valid prefix, and what is left after them takes
        fewer than ``budget`` characters."""
        successors = self._successors_of(state)
        return successors.ids[successors.rests < budget]

    def advance(self, state: State, token: int) -> State:
        """The state after ``token``, which must have been allowed in ``state``."""
        return self._successors_of(state).states[token]

    def done(self, state: State) -> bool:
        """Whether the output is a whole document."""
        return self.grammar.done(state)

    def text(self, tokens: Sequence[int]) -> str:
        """The text of ``tokens`` as the constraint read them."""
        return "".join(self.texts[t] or "" for t in tokens)

    def _successors_of(self, state: State) -> _Successors:
        cached = self._successors.get(state)
        if cached is not None:
            return cached
        ids: list[int] = []
        rests: list[int] = []
        states: dict[int, State] = {}
        stack = [(self._root, state)]
        while stack:
            node, at = stack.pop()
            for ch, child in node.children.items():
                after = self.grammar.feed(at, ch)
                if after is None:
                    continue
                if child.ids:
                    rest = self.grammar.rest(after)
                    for token in child.ids:
                        ids.append(token)
                        rests.append(rest)
                        states[token] = after
                if child.children:
                    stack.append((child, after))
        cached = _Successors(np.array(ids, dtype=np.int64), np.array(rests, dtype=np.int64), states)
        self._successors[state] = cached
        return cached
