"""An incremental validator for a small subset of JSON: it reads text one character at a time and
says whether the text so far is still the beginning of a valid document, whether it is a whole one,
and how many characters at the fewest would finish it.

A language model's output is constrained with it while it is generated: at each step only the
tokens whose text keeps the output a valid prefix may be chosen (:mod:`.constraint`), and near the
token budget only those that still leave room to finish it. The subset is what the flattened task
form needs (:mod:`.flat_form`), written compactly (no whitespace):

- :class:`Choice`: one of a fixed set of JSON values (strings, ``true``/``false``);
- :class:`Number`: a decimal number in a closed range, with at most a set number of decimals;
- :class:`Sequence`: a fixed-length array (``[x, y]``);
- :class:`Array`: an array of one kind of value, between a least and a most number of items;
- :class:`Object`: an object whose keys come in a fixed order, some optional; its first key names
  its variant and fixes which keys may follow (a task step's type key).

Every state is an immutable, hashable value (a string or a tuple), so that a state reached again
is looked up, not recomputed (:class:`Grammar` memoises its transitions).
"""

from __future__ import annotations

import json
import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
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


class Choice(Node):
    """One of ``values`` (strings or booleans), written as JSON. State: the text typed so far.

    ``label`` names the set in :meth:`describe` (``OBJECT``); without it the values are listed.
    JSON strings and the literals ``true``/``false`` are prefix-free, so a complete value is never
    the beginning of another one.
    """

    def __init__(self, values: tuple[str | bool, ...], label: str | None = None) -> None:
        if not values:
            raise ValueError("a choice needs at least one value")
        self.values = values
        self.label = label
        self._texts = frozenset(json.dumps(v) for v in values)
        self._rest: dict[str, int] = {}
        for text in self._texts:
            for i in range(len(text) + 1):
                self._rest[text[:i]] = min(self._rest.get(text[:i], len(text)), len(text) - i)

    def start(self) -> State:
        return ""

    def feed(self, state: State, ch: str) -> State | None:
        text = state + ch
        return text if text in self._rest else None

    def done(self, state: State) -> bool:
        return state in self._texts

    def rest(self, state: State) -> int:
        return self._rest[state]

    def alphabet(self) -> frozenset[str]:
        return frozenset("".join(self._texts))

    def describe(self) -> str:
        return self.label or "|".join(sorted(self._texts))


class Number(Node):
    """A decimal number in ``[minimum, maximum]`` with at most ``decimals`` digits after the point
    (``decimals == 0``: an integer), written without an exponent. State: the text typed so far.

    A prefix is valid when some completion within the digit limits lies in the range, so the
    decoder can always finish a number it has begun. Values are compared exactly, in units of
    ``10 ** -decimals``.
    """

    def __init__(
        self,
        minimum: float,
        maximum: float,
        decimals: int,
        *,
        strict_min: bool = False,
        strict_max: bool = False,
    ) -> None:
        if not (math.isfinite(minimum) and math.isfinite(maximum)) or decimals < 0:
            raise ValueError("a number needs finite bounds and a non-negative count of decimals")
        self.minimum, self.maximum, self.decimals = minimum, maximum, decimals
        self._unit = 10**decimals
        scaled_lo, scaled_hi = minimum * self._unit, maximum * self._unit
        self._lo = (
            math.floor(scaled_lo) + 1 if strict_min and scaled_lo.is_integer() else math.ceil(scaled_lo)
        )
        self._hi = (
            math.ceil(scaled_hi) - 1 if strict_max and scaled_hi.is_integer() else math.floor(scaled_hi)
        )
        if self._lo > self._hi:
            raise ValueError(f"no number with {decimals} decimals lies in [{minimum}, {maximum}]")
        self._strict = (strict_min, strict_max)
        self._rests: dict[str, int] = {}

    def start(self) -> State:
        return ""

    def _parts(self, text: str) -> tuple[bool, str, str | None] | None:
        """(negative, integer digits, fraction digits or ``None``) of a well-formed prefix."""
        negative = text.startswith("-")
        if negative and self._lo >= 0:
            return None
        body = text[1:] if negative else text
        integer, point, fraction = body.partition(".")
        if not integer.isdigit() and integer != "":
            return None
        if len(integer) > 1 and integer.startswith("0"):
            return None
        if point:
            if integer == "" or self.decimals == 0 or len(fraction) > self.decimals:
                return None
            if fraction and not fraction.isdigit():
                return None
            return negative, integer, fraction
        return negative, integer, None

    def _magnitudes(self, negative: bool) -> tuple[int, int]:
        """The range of the magnitude [units] for a value of this sign (empty if lo > hi)."""
        if negative:
            return max(-self._hi, 0), -self._lo
        return max(self._lo, 0), self._hi

    def _reachable(self, text: str) -> bool:
        parts = self._parts(text)
        if parts is None:
            return False
        negative, integer, fraction = parts
        lo, hi = self._magnitudes(negative)
        if lo > hi:
            return False
        if integer == "":
            return True
        whole, unit = int(integer), self._unit
        if fraction is not None:
            step = 10 ** (self.decimals - len(fraction))
            first = whole * unit + (int(fraction) if fraction else 0) * step
            return first <= hi and first + step - 1 >= lo
        extra = 0
        while whole * 10**extra * unit <= hi:
            if (whole + 1) * 10**extra * unit - 1 >= lo:
                return True
            if whole == 0:
                return False
            extra += 1
        return False

    def feed(self, state: State, ch: str) -> State | None:
        text = state + ch
        return text if self._reachable(text) else None

    def done(self, state: State) -> bool:
        parts = self._parts(state)
        if parts is None or parts[1] == "" or parts[2] == "":
            return False
        negative, integer, fraction = parts
        digits = fraction or ""
        value = int(integer) * self._unit + (
            int(digits) * 10 ** (self.decimals - len(digits)) if digits else 0
        )
        lo, hi = self._magnitudes(negative)
        return lo <= value <= hi

    def rest(self, state: State) -> int:
        cached = self._rests.get(state)
        if cached is None:
            cached = self._rests[state] = self._search(state)
        return cached

    def _search(self, state: str) -> int:
        """Breadth-first over the characters that keep the number reachable: the shortest ending is
        found after few characters, since every prefix on the way must stay in the range."""
        frontier, depth = [state], 0
        symbols = sorted(self.alphabet())
        while frontier:
            if any(self.done(t) for t in frontier):
                return depth
            frontier = [t + c for t in frontier for c in symbols if self._reachable(t + c)]
            depth += 1
        raise ValueError(f"'{state}' cannot be completed")

    def alphabet(self) -> frozenset[str]:
        return frozenset("0123456789" + ("-" if self._lo < 0 else "") + ("." if self.decimals else ""))

    def describe(self) -> str:
        kind = "integer" if self.decimals == 0 else "number"
        low = "(" if self._strict[0] else "["
        high = ")" if self._strict[1] else "]"
        return f"{kind} in {low}{self.minimum:g}, {self.maximum:g}{high}"


class _List(Node):
    """An array whose item number ``i`` is :meth:`item` ``(i)``, ``min_items`` to ``max_items`` of
    them (at least one). State: ``("[",)`` before it, ``(count, None)`` where an item must begin
    after ``count`` complete ones, ``(count, item state)`` inside the item after ``count`` complete
    ones, ``("]",)`` after it."""

    min_items: int
    max_items: int

    @abstractmethod
    def item(self, index: int) -> Node:
        """The grammar of item number ``index``."""

    def start(self) -> State:
        return ("[",)

    def feed(self, state: State, ch: str) -> State | None:
        if state == ("[",):
            return (0, None) if ch == "[" else None
        if state == ("]",):
            return None
        count, inner = state
        item = self.item(count)
        if inner is None:
            first = item.feed(item.start(), ch)
            return None if first is None else (count, first)
        after = item.feed(inner, ch)
        if after is not None:
            return (count, after)
        if not item.done(inner):
            return None
        if ch == "," and count + 1 < self.max_items:
            return (count + 1, None)
        return ("]",) if ch == "]" and count + 1 >= self.min_items else None

    def done(self, state: State) -> bool:
        return bool(state == ("]",))

    def rest(self, state: State) -> int:
        if state == ("]",):
            return 0
        if state == ("[",):
            return 1 + self._least(0, self.min_items)
        count, inner = state
        if inner is None:
            return self._least(count, count + max(self.min_items - count, 1))
        return self.item(count).rest(inner) + 1 + self._least(count + 1, self.min_items)

    def _least(self, first: int, end: int) -> int:
        """The fewest characters of items ``first .. end - 1`` with their commas and the closing
        bracket [characters]."""
        return sum(self.item(i).shortest + 1 for i in range(first, end))


class Sequence(_List):
    """A fixed-length array of ``items``, ``[a,b]``."""

    def __init__(self, items: tuple[Node, ...]) -> None:
        if not items:
            raise ValueError("a sequence needs at least one item")
        self.items = items
        self.min_items = self.max_items = len(items)

    def item(self, index: int) -> Node:
        return self.items[index]

    def alphabet(self) -> frozenset[str]:
        return frozenset("[,]").union(*(i.alphabet() for i in self.items))

    def describe(self) -> str:
        return "[" + ", ".join(i.describe() for i in self.items) + "]"


class Array(_List):
    """An array of ``item`` values, ``min_items`` to ``max_items`` of them (at least one)."""

    def __init__(self, item: Node, min_items: int, max_items: int) -> None:
        if not 1 <= min_items <= max_items:
            raise ValueError("an array needs 1 <= min_items <= max_items")
        self.value, self.min_items, self.max_items = item, min_items, max_items

    def item(self, index: int) -> Node:
        return self.value

    def alphabet(self) -> frozenset[str]:
        return frozenset("[,]") | self.value.alphabet()

    def describe(self) -> str:
        return f"[{self.value.describe()}, ...] ({self.min_items} to {self.max_items})"


@dataclass(frozen=True)
class Key:
    """One key of an :class:`Object`: its ``name``, the ``value`` it holds, whether it is
    ``required``."""

    name: str
    value: Node
    required: bool = False


class Object(Node):
    """An object whose keys come in a fixed order. ``variants`` maps a variant's name to its keys;
    the first key of each is required and has the variant's name, so the first key typed chooses
    the variant and which keys may follow it. A later key may be left out unless it is required.

    State: ``("{",)`` before it; ``("key", variant, last, typed)`` while a key is typed after key
    number ``last`` of ``variant`` (``variant`` ``None`` and ``last`` -1 before the first key);
    ``(":", variant, index)`` after key ``index``; ``("value", variant, index, value state)``;
    ``("}",)`` after it.
    """

    def __init__(self, variants: Mapping[str, tuple[Key, ...]]) -> None:
        if not variants:
            raise ValueError("an object needs at least one variant")
        for name, keys in variants.items():
            if not keys or keys[0].name != name or not keys[0].required:
                raise ValueError(f"variant '{name}' must begin with its own required key '{name}'")
        self.variants = {name: tuple(keys) for name, keys in variants.items()}
        self._after = {name: self._closing(keys) for name, keys in self.variants.items()}
        self._closable = {
            name: tuple(not any(k.required for k in keys[i + 1 :]) for i in range(len(keys)))
            for name, keys in self.variants.items()
        }
        self._firsts = {json.dumps(name): name for name in self.variants}

    @staticmethod
    def _closing(keys: tuple[Key, ...]) -> tuple[int, ...]:
        """For each key, the fewest characters that close the object once its value is complete:
        the next required key, its value and what follows it, or the closing brace."""
        after = [0] * len(keys)
        for i in reversed(range(len(keys))):
            j = next((k for k in range(i + 1, len(keys)) if keys[k].required), None)
            after[i] = (
                1 if j is None else 1 + len(json.dumps(keys[j].name)) + 1 + keys[j].value.shortest + after[j]
            )
        return tuple(after)

    def _candidates(self, variant: str | None, last: int) -> dict[str, int]:
        """The keys that may be typed after key ``last``: JSON text -> index (0 for a variant)."""
        if variant is None:
            return dict.fromkeys(self._firsts, 0)
        keys = self.variants[variant]
        out: dict[str, int] = {}
        for index in range(last + 1, len(keys)):
            out[json.dumps(keys[index].name)] = index
            if keys[index].required:
                break
        return out

    def start(self) -> State:
        return ("{",)

    def feed(self, state: State, ch: str) -> State | None:
        tag = state[0]
        if tag == "{":
            return ("key", None, -1, "") if ch == "{" else None
        if tag == "key":
            _, variant, last, typed = state
            text = typed + ch
            candidates = self._candidates(variant, last)
            if text in candidates:
                index = candidates[text]
                return (":", self._firsts[text] if variant is None else variant, index)
            return ("key", variant, last, text) if any(c.startswith(text) for c in candidates) else None
        if tag == ":":
            _, variant, index = state
            return (
                ("value", variant, index, self.variants[variant][index].value.start()) if ch == ":" else None
            )
        if tag == "value":
            _, variant, index, inner = state
            value = self.variants[variant][index].value
            after = value.feed(inner, ch)
            if after is not None:
                return ("value", variant, index, after)
            if not value.done(inner):
                return None
            if ch == "," and self._candidates(variant, index):
                return ("key", variant, index, "")
            return ("}",) if ch == "}" and self._closable[variant][index] else None
        return None

    def done(self, state: State) -> bool:
        return bool(state == ("}",))

    def rest(self, state: State) -> int:
        tag = state[0]
        if tag == "}":
            return 0
        if tag == "{":
            return 1 + self.rest(("key", None, -1, ""))
        if tag == "key":
            _, variant, last, typed = state
            best = math.inf
            for text, index in self._candidates(variant, last).items():
                if text.startswith(typed):
                    chosen = self._firsts[text] if variant is None else variant
                    value = self.variants[chosen][index].value
                    best = min(best, len(text) - len(typed) + 1 + value.shortest + self._after[chosen][index])
            return int(best)
        if tag == ":":
            _, variant, index = state
            return 1 + self.variants[variant][index].value.shortest + self._after[variant][index]
        _, variant, index, inner = state
        return self.variants[variant][index].value.rest(inner) + self._after[variant][index]

    def alphabet(self) -> frozenset[str]:
        out = set('{}:,"')
        for keys in self.variants.values():
            for key in keys:
                out |= set(json.dumps(key.name)) | key.value.alphabet()
        return frozenset(out)

    def describe(self) -> str:
        return " or ".join(self.describe_variant(name) for name in self.variants)

    def describe_variant(self, name: str) -> str:
        """One variant's form: its keys in order, optional ones in brackets."""
        parts = [
            f"{json.dumps(k.name)}: {k.value.describe()}"
            if k.required
            else f"[{json.dumps(k.name)}: {k.value.describe()}]"
            for k in self.variants[name]
        ]
        return "{" + ", ".join(parts) + "}"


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
