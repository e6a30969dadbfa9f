"""The grammar's containers: arrays (:class:`Array`, and :class:`Sequence` of a fixed length) and
objects with keys in a fixed order (:class:`Object`)."""

from __future__ import annotations

import json
import math
from abc import abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass

from binomap_core.runtime.instruct.language_model.grammar import Node, State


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
