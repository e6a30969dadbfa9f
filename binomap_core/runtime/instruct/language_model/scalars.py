"""The grammar's single values: :class:`Choice` (one of a fixed set of JSON values) and
:class:`Number` (a decimal number in a range, with a limited number of decimals)."""

from __future__ import annotations

import json
import math

from binomap_core.runtime.instruct.language_model.grammar import Node, State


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
