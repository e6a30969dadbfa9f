"""An incremental validator for a small subset of JSON: it reads text one character at a time and
says whether the text so far is still the beginning of a valid document, whether it is a whole one,
and how many characters at the fewest would finish it.

A language model's output is constrained with it while it is generated: at each step only the
tokens whose text keeps the output a valid prefix may be chosen (:mod:`.constraint`), and near the
token budget only those that still leave room to finish it. The subset is what the flattened task
form needs (:mod:`.flat_form`), written compactly (no whitespace):

- :class:`~.scalars.Choice`: one of a fixed set of JSON values (strings, ``true``/``false``);
- :class:`~.scalars.Number`: a decimal number in a closed range, with at most a set number of
  decimals;
- :class:`~.containers.Sequence`: a fixed-length array (``[x, y]``);
- :class:`~.containers.Array`: an array of one kind of value, between a least and a most number of
  items;
- :class:`~.containers.Object`: an object whose keys come in a fixed order, some optional; its first
  key names its variant and fixes which keys may follow (a task step's type key).

This module holds the interface of a value (:class:`Node`) and the whole document
(:class:`Grammar`). Every state is an immutable, hashable value (a string or a tuple), so that a state reached again
is looked up, not recomputed (:class:`Grammar` memoises its transitions).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from functools import cached_property
from typing import Any

State = Any
"""A node's state: an immutable, hashable value (each node documents its own form)."""


class Node(ABC):
    """One kind of JSON value of the grammar."""

    @abstractmethod
    def start(self) -> State:
        """The state before the value's first character."""

    @abstractmethod
    def feed(self, state: State, ch: str) -> State | None:
        """The state after ``ch``, or ``None`` if ``ch`` cannot come next. A value that is complete
        rejects the character after it (a delimiter), which its container then reads."""

    @abstractmethod
    def done(self, state: State) -> bool:
        """Whether the value may end in ``state``."""

    @abstractmethod
    def rest(self, state: State) -> int:
        """The fewest characters that make the value complete from ``state`` [characters]."""

    @abstractmethod
    def alphabet(self) -> frozenset[str]:
        """Every character the value may hold."""

    @abstractmethod
    def describe(self) -> str:
        """The value's form in a few words, for a prompt."""

    @cached_property
    def shortest(self) -> int:
        """The length of the shortest complete value [characters]."""
        return self.rest(self.start())


class Grammar:
    """A whole document of ``root``, with memoised transitions and distances, so that the states a
    decoder comes back to (the start of every step) cost a dictionary look-up."""

    def __init__(self, root: Node) -> None:
        self.root = root
        self._feed: dict[tuple[State, str], State | None] = {}
        self._rest: dict[State, int] = {}

    def start(self) -> State:
        """The state before the document."""
        return self.root.start()

    def feed(self, state: State, ch: str) -> State | None:
        """The state after ``ch`` (``None``: not allowed)."""
        key = (state, ch)
        if key not in self._feed:
            self._feed[key] = self.root.feed(state, ch)
        return self._feed[key]

    def advance(self, state: State, text: str) -> State | None:
        """The state after all of ``text`` (``None``: it leaves the grammar)."""
        for ch in text:
            state = self.feed(state, ch)
            if state is None:
                return None
        return state

    def done(self, state: State) -> bool:
        """Whether the document is complete."""
        return self.root.done(state)

    def rest(self, state: State) -> int:
        """The fewest characters that complete the document from ``state`` [characters]."""
        if state not in self._rest:
            self._rest[state] = self.root.rest(state)
        return self._rest[state]

    def accepts(self, text: str) -> bool:
        """Whether ``text`` is one whole document."""
        state = self.advance(self.start(), text)
        return state is not None and self.done(state)

    def alphabet(self) -> frozenset[str]:
        """Every character a document may hold."""
        return self.root.alphabet()
