"""Noun phrases: the words that name objects, read into a :class:`NounPhrase` and resolved against
the objects perception found.

A phrase names objects by their name (``bowl_a``), a noun of their category (``bowl``, ``jug``,
``cup`` for a mug when the scene holds no cup), a pronoun (``it``, ``them``: the objects named last
that the clause does not name already) or ``one`` (the category named last). Before the noun,
adjectives narrow them: a state (``inverted``, ``toppled``), a colour, a size (an instance name
such as ``large``, or the largest or smallest one when no object is of that instance), a
superlative (``the smallest``) or a place (``the far bowl``, ``the one on the left``). The
determiner says how many: ``the bowl`` must name exactly one, ``a bowl`` the first that fits,
``the bowls``, ``all``, ``every`` and ``each`` all of them, ``both``, ``the two`` or ``all three``
exactly that many. Phrases joined by ``and`` or commas name the objects of each in turn, and a
phrase without a noun takes the next one's (``the small and the large bowl``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from enum import StrEnum

from binomap_core.runtime.instruct.base import ObservedObject, PlanRefused, Refusal
from binomap_core.runtime.instruct.grammar import facts
from binomap_core.runtime.instruct.grammar.lexicon import (
    ARTICLES,
    COLOURS,
    CONJUNCTIONS,
    CONTENTS_NOUNS,
    GENERIC_NOUNS,
    LYING_ALIKE,
    NUMBERS,
    ONE_NOUNS,
    PARTITIVE,
    POSITIONS,
    PRONOUNS_MANY,
    PRONOUNS_ONE,
    RECIPROCALS,
    SIZE_WORDS,
    STATE_WORDS,
    SUPERLATIVES,
    UNIVERSAL,
    Lexicon,
)

TIE_M = 0.005
"""Objects whose widths or places differ by less than this cannot be told apart by a size or
place word [m]."""


class Amount(StrEnum):
    """How many objects a phrase names: exactly one (``the bowl``), any one (``a bowl``), or all
    that fit (``the bowls``, ``every bowl``), or exactly :attr:`NounPhrase.count`."""

    ONE = "one"
    ANY = "any"
    ALL = "all"


@dataclass(frozen=True)
class NounPhrase:
    """One noun phrase as read (module docstring).

    Fields:
        text: its words.
        amount: how many objects it names.
        count: the number it asks for (``the two bowls``), if any.
        universal: ``all``, ``every``, ``each`` or a plural: every object that fits.
        pronoun: ``it`` or ``them``, if it is one.
        reciprocal: ``each other``.
        contents: it names what a container holds (``water``).
        names: object names it gives.
        noun: its noun (singular), if any.
        one: its noun is ``one`` / ``ones``.
        colours, sizes, positions, states: its adjectives, as the lexicon writes them.
        superlative: +1 the largest, -1 the smallest.
    """

    text: str
    amount: Amount = Amount.ONE
    count: int | None = None
    universal: bool = False
    pronoun: str | None = None
    reciprocal: bool = False
    contents: bool = False
    names: tuple[str, ...] = ()
    noun: str | None = None
    one: bool = False
    colours: tuple[str, ...] = ()
    sizes: tuple[str, ...] = ()
    positions: tuple[str, ...] = ()
    states: tuple[str, ...] = ()
    superlative: int | None = None

    @property
    def headless(self) -> bool:
        """It has no noun, name or pronoun of its own (``the small``)."""
        return self.noun is None and not (self.one or self.names or self.pronoun or self.contents)


@dataclass
class Discourse:
    """The objects named so far, group by group, and the category named last (for ``one``)."""

    groups: list[tuple[ObservedObject, ...]] = field(default_factory=list)
    category: str | None = None

    def add(self, group: Sequence[ObservedObject]) -> None:
        """Remember ``group`` as named last."""
        if group:
            self.groups.append(tuple(group))
            self.category = group[-1].category

    def antecedent(self, many: bool, exclude: set[str], phrase: str) -> tuple[ObservedObject, ...]:
        """The objects a pronoun stands for: the group named last, less the objects in
        ``exclude`` (those the clause names already); ``it`` needs one object.

        Raises:
            PlanRefused: nothing was named before, or ``it`` would stand for several objects.
        """
        for group in reversed(self.groups):
            left = tuple(o for o in group if o.name not in exclude)
            if not left:
                continue
            if many or len(left) == 1:
                return left
            raise PlanRefused(
                f"'{phrase}' may stand for any of {_listed(left)}: name the one meant", kind=Refusal.AMBIGUOUS
            )
        raise PlanRefused(f"'{phrase}' stands for nothing named before it", kind=Refusal.AMBIGUOUS)


def read_phrases(words: Sequence[str], lexicon: Lexicon, names: Sequence[str]) -> list[NounPhrase]:
    """The noun phrases of ``words`` (one or more joined by ``and`` or commas); a phrase without a
    noun takes the noun of the phrase after it (or before it)."""
    parts: list[list[str]] = [[]]
    for word in words:
        if word in CONJUNCTIONS:
            parts.append([])
        else:
            parts[-1].append(word)
    phrases = [_read(p, lexicon, set(names)) for p in parts if p]
    for i, phrase in enumerate(phrases):
        if phrase.headless:
            donor = next((p for p in (*phrases[i + 1 :], *reversed(phrases[:i])) if not p.headless), None)
            if donor is not None:
                phrases[i] = replace(phrase, noun=donor.noun, one=donor.one)
    return phrases


def _read(words: list[str], lexicon: Lexicon, names: set[str]) -> NounPhrase:
    """One phrase without conjunctions."""
    read = _Reading()
    for i, word in enumerate(words):
        read.word(word, words[i + 1] if i + 1 < len(words) else None, lexicon, names)
    return read.phrase(" ".join(words))


@dataclass
class _Reading:
    """A phrase being read, word by word."""

    names: list[str] = field(default_factory=list)
    pronoun: str | None = None
    reciprocal: bool = False
    contents: bool = False
    noun: str | None = None
    one: bool = False
    generic: bool = False
    plural: bool = False
    indefinite: bool = False
    universal: bool = False
    count: int | None = None
    superlative: int | None = None
    colours: list[str] = field(default_factory=list)
    sizes: list[str] = field(default_factory=list)
    positions: list[str] = field(default_factory=list)
    states: list[str] = field(default_factory=list)

    @property
    def headed(self) -> bool:
        return bool(self.names or self.pronoun or self.reciprocal or self.contents or self.noun)

    @property
    def has_head(self) -> bool:
        return self.headed or self.one or self.generic

    def word(self, word: str, after: str | None, lexicon: Lexicon, names: set[str]) -> None:
        """Take ``word`` (``after`` is the word after it)."""
        noun = lexicon.noun(word)
        if word in names and noun is None:  # an object called ``cup`` is read as the noun
            self.names.append(word)
        elif word in PRONOUNS_ONE:
            self.pronoun = "it"
        elif word in PRONOUNS_MANY:
            self.pronoun = "them"
        elif word in RECIPROCALS:
            self.reciprocal = True
        elif word in CONTENTS_NOUNS:
            self.contents = True
        elif word in ARTICLES:
            self.indefinite = self.indefinite or word in {"a", "an"}
            self.plural = self.plural or word in {"these", "those"}
        elif word in PARTITIVE:
            self.indefinite = True
        elif word in UNIVERSAL:
            self.universal = True
        elif word in NUMBERS and not (word == "one" and (after is None or after in ONE_NOUNS)):
            self.count = NUMBERS[word]
            if word == "both" and after is None:
                self.pronoun = "them"
        elif word.isdigit():
            self.count = int(word)
        elif word in ONE_NOUNS:
            self.one = True
            self.plural = self.plural or word == "ones"
        elif word in GENERIC_NOUNS or noun in GENERIC_NOUNS:
            self.generic = True
            self.plural = self.plural or word != noun or word in {"everything", "all"}
            self.universal = self.universal or word in {"everything", "all"}
        elif noun is not None:
            self.noun = noun
            self.plural = self.plural or word != noun
        elif self.has_head:
            return  # after the noun: a verb's result (``over``, ``upright``) or a filler
        elif word in SUPERLATIVES:
            self.superlative = SUPERLATIVES[word]
        elif word in COLOURS:
            self.colours.append(COLOURS[word])
        elif word in SIZE_WORDS:
            self.sizes.append(word)
        elif word in STATE_WORDS:
            self.states.append(STATE_WORDS[word])
        elif word in POSITIONS:
            self.positions.append(word)

    def phrase(self, text: str) -> NounPhrase:
        """The phrase read."""
        many = (self.count is not None and self.count > 1) or self.plural or self.universal
        amount = Amount.ALL if many else Amount.ANY if self.indefinite else Amount.ONE
        return NounPhrase(
            text,
            amount,
            self.count if self.count is not None and self.count > 1 else None,
            amount is Amount.ALL,
            self.pronoun,
            self.reciprocal,
            self.contents,
            tuple(self.names),
            None if self.generic else self.noun,
            self.one,
            tuple(self.colours),
            tuple(self.sizes),
            tuple(self.positions),
            tuple(self.states),
            self.superlative,
        )


def is_place(words: Sequence[str]) -> bool:
    """Whether ``words`` name a place on the table, not an object (``the middle``, ``the left``)."""
    content = [w for w in words if w not in ARTICLES]
    return bool(content) and all(w in POSITIONS or w in {"end", "side", "of", "table"} for w in content)


def resolve(
    phrase: NounPhrase,
    objects: Sequence[ObservedObject],
    lexicon: Lexicon,
    discourse: Discourse,
    exclude: set[str],
) -> tuple[ObservedObject, ...]:
    """The perceived objects ``phrase`` names, in the scene's order (module docstring).

    Raises:
        PlanRefused: the phrase names nothing perceived (or not as many as it says), or names
            several objects where it means one.
    """
    if phrase.pronoun is not None:
        found = discourse.antecedent(phrase.pronoun == "them", exclude, phrase.text)
        return _counted(phrase, found, found[0].category)
    candidates, what = _candidates(phrase, objects, lexicon, discourse)
    for state in phrase.states:
        kept = [o for o in candidates if o.state == state or (state == "toppled" and o.state in LYING_ALIKE)]
        if not kept:
            raise _unseen(f"no {what} perceived is {state}", candidates, "state")
        candidates = kept
    for colour in phrase.colours:
        kept = [o for o in candidates if o.colour == colour]
        if not kept:
            raise _unseen(f"nothing perceived is a {colour} {what}", candidates, "colour")
        candidates = kept
    for word in phrase.sizes:
        candidates = _sized(phrase, candidates, word, what)
    for word in phrase.positions:
        candidates = _placed(phrase, candidates, word, what)
    if phrase.superlative is not None:
        candidates = [_extreme(phrase, candidates, lambda o: o.width_m, phrase.superlative, "size")]
    return _counted(phrase, tuple(candidates), what)


def _candidates(
    phrase: NounPhrase, objects: Sequence[ObservedObject], lexicon: Lexicon, discourse: Discourse
) -> tuple[list[ObservedObject], str]:
    """The objects the phrase's noun, name or contents word names, and a word for them."""
    perceived = f"(perceived: {_listed(objects, categories=True)})"
    if phrase.names:
        known = {o.name: o for o in objects}
        missing = [n for n in phrase.names if n not in known]
        if missing:
            raise PlanRefused(
                f"nothing perceived is called '{missing[0]}' {perceived}", kind=Refusal.NOT_PERCEIVED
            )
        return [known[n] for n in phrase.names], "object"
    if phrase.contents:
        holders = [o for o in objects if facts.holds_liquid(o)]
        if not holders:
            raise PlanRefused(
                f"nothing perceived holds {phrase.text} {perceived}", kind=Refusal.NOT_PERCEIVED
            )
        return holders, "container"
    if phrase.noun is not None:
        for table in (lexicon.nouns, lexicon.related):
            found = [o for o in objects if o.category in table.get(phrase.noun, ())]
            if found:
                return found, phrase.noun
        raise PlanRefused(f"nothing perceived is a {phrase.noun} {perceived}", kind=Refusal.NOT_PERCEIVED)
    if phrase.one and discourse.category is not None:
        found = [o for o in objects if o.category == discourse.category]
        return found, discourse.category.replace("_", " ")
    if not objects:
        raise PlanRefused("nothing was perceived in the scene", kind=Refusal.NOT_PERCEIVED)
    return list(objects), "object"


def _sized(
    phrase: NounPhrase, candidates: list[ObservedObject], word: str, what: str
) -> list[ObservedObject]:
    """The candidates of the instance ``word`` means, else the one at its end of the size order."""
    instance, end = SIZE_WORDS[word]
    exact = [o for o in candidates if o.size == instance]
    if exact:
        return exact
    if (
        len(candidates) > 1
        and max(o.width_m for o in candidates) - min(o.width_m for o in candidates) > TIE_M
    ):
        return [_extreme(phrase, candidates, lambda o: o.width_m, end, "size")]
    sizes = sorted({o.size or "of unknown size" for o in candidates})
    raise _unseen(f"no {what} perceived is {word} (the {what}s are {', '.join(sizes)})", candidates, "size")


def _placed(
    phrase: NounPhrase, candidates: list[ObservedObject], word: str, what: str
) -> list[ObservedObject]:
    """The one candidate at the place ``word`` names."""
    axis, end = POSITIONS[word]
    return [_extreme(phrase, candidates, lambda o: o.position_xy_m[axis], end, "place")]


def _extreme(
    phrase: NounPhrase,
    candidates: Sequence[ObservedObject],
    key: Callable[[ObservedObject], float],
    end: int,
    by: str,
) -> ObservedObject:
    """The candidate at ``end`` of the order by ``key`` (+1 highest, -1 lowest, 0 the middle one
    of an odd number).

    Raises:
        PlanRefused: two candidates tie there, or the middle of an even number is asked for.
    """
    ranked = sorted(candidates, key=key)
    values = [key(o) for o in ranked]
    if len(ranked) == 1:
        return ranked[0]
    if end == 0:
        if len(ranked) % 2 == 0:
            raise PlanRefused(
                f"'{phrase.text}': no one of {_listed(ranked)} is in the middle by {by}",
                kind=Refusal.AMBIGUOUS,
            )
        i = len(ranked) // 2
        if min(values[i] - values[i - 1], values[i + 1] - values[i]) < TIE_M:
            raise _tied(phrase, ranked, by)
        return ranked[i]
    if (end > 0 and values[-1] - values[-2] < TIE_M) or (end < 0 and values[1] - values[0] < TIE_M):
        raise _tied(phrase, ranked, by)
    return ranked[-1] if end > 0 else ranked[0]


def _counted(phrase: NounPhrase, found: tuple[ObservedObject, ...], what: str) -> tuple[ObservedObject, ...]:
    """``found`` checked against how many objects the phrase names."""
    if phrase.count is not None and len(found) != phrase.count:
        raise PlanRefused(
            f"'{phrase.text}' names {phrase.count}, but {len(found)} {what}"
            f"{'s are' if len(found) != 1 else ' is'} perceived ({_listed(found)})",
            kind=Refusal.NOT_PERCEIVED,
        )
    if phrase.amount is Amount.ANY:
        return found[:1]
    if phrase.amount is Amount.ONE and len(found) > 1 and phrase.pronoun is None:
        raise PlanRefused(
            f"'{phrase.text}' may be any of {_listed(found)}: say which (by its name, size, colour or place)",
            kind=Refusal.AMBIGUOUS,
        )
    return found


def _tied(phrase: NounPhrase, ranked: Sequence[ObservedObject], by: str) -> PlanRefused:
    return PlanRefused(
        f"'{phrase.text}': {_listed(ranked)} cannot be told apart by {by}", kind=Refusal.AMBIGUOUS
    )


def _unseen(message: str, candidates: Sequence[ObservedObject], attribute: str) -> PlanRefused:
    """A refusal for words that narrow the candidates to none, saying what the candidates are."""
    shown = {
        "state": lambda o: o.state,
        "colour": lambda o: o.colour or "of unknown colour",
        "size": lambda o: o.size or "of unknown size",
    }[attribute]
    described = ", ".join(f"{o.name} is {shown(o)}" for o in candidates)
    return PlanRefused(f"{message} ({described})", kind=Refusal.NOT_PERCEIVED)


def _listed(objects: Sequence[ObservedObject], categories: bool = False) -> str:
    if not objects:
        return "nothing"
    return ", ".join(f"{o.name} ({o.category})" if categories else o.name for o in objects)
