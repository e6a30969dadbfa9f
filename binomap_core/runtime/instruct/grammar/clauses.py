"""One clause read into an :class:`Action`: its verb (and particles), the objects it acts on, where
they go or come from, and its modifiers (which hands, from which side, how high, how long, which
way up a stack goes).

The verb is the clause's first word that is a form of a verb's head (``flipping`` is ``flip``);
a clause whose first word is no word of the lexicon at all has an unknown verb. Of the entries with
that head, the one with the most particles found in the clause is taken (``turn ... over``, ``put
... upright``); one that needs a place (``put``) only with a place (``into the bowl``). A clause
without a verb (``then the near bowl``) takes the verb of the clause before it.

After the verb, prepositions open the clause's roles: ``onto``, ``on``, ``into``, ``in`` a target,
``from`` a source (``from the side`` and ``from above`` an approach), ``with`` and ``using``
the hands (``with both hands``) or what a container is filled with. ``in`` / ``on`` / ``at`` a place
on the table (``in the middle``) narrows the noun phrase before it instead.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from dataclasses import dataclass

from binomap_core.runtime.instruct.base import ObservedObject, PlanRefused, Refusal
from binomap_core.runtime.instruct.grammar.lexicon import (
    ARTICLES,
    BIMANUAL_WORDS,
    COLOURS,
    CONJUNCTIONS,
    CONTENTS_NOUNS,
    FILLERS,
    GENERIC_NOUNS,
    HAND_WORDS,
    INSTRUMENT_PREPOSITIONS,
    NUMBERS,
    ONE_NOUNS,
    OPENERS,
    PARTITIVE,
    PLACE_PREPOSITIONS,
    POSITIONS,
    PRONOUNS_MANY,
    PRONOUNS_ONE,
    RECIPROCALS,
    SEQUENCERS,
    SIZE_WORDS,
    SOURCE_PREPOSITIONS,
    STATE_WORDS,
    SUPERLATIVES,
    TARGET_PREPOSITIONS,
    UNITS_M,
    UNITS_S,
    UNIVERSAL,
    Intent,
    Lexicon,
    VerbEntry,
)
from binomap_core.runtime.instruct.grammar.phrases import Discourse, is_place, read_phrases, resolve

CLOSEST_VERBS = 3
"""How many close verbs an unknown verb's refusal names."""
ORDER_ANCHORS: dict[str, int] = {"bottom": +1, "base": +1, "first": +1, "below": +1, "top": -1, "last": -1}
"""Words that place a superlative in a stack: ``largest at the bottom`` (+1), ``smallest on top``
(the same: -1 times -1)."""
ORDER_REACH = 4
"""How many words after a superlative its anchor may come [-]."""
APPROACHES: dict[str, str] = {"side": "side", "sides": "side", "above": "down", "top": "down"}


@dataclass(frozen=True)
class Action:
    """What one clause asks for.

    Fields:
        intent: the kind of action.
        verb: the verb entry.
        text: the clause as written.
        objects: what it acts on, in the order named.
        universal: they were named as all of a kind (``all the bowls``, ``the bowls``).
        target: where they go (``into the base bowl``), or what is poured into.
        reciprocal: they go into each other (``nest them into each other``).
        source: what is poured from (``from the pitcher``).
        arms: ``left``, ``right`` or ``both``, if the clause says which hands.
        approach: ``down`` or ``side``, if it says from where.
        height_m: how far up [m], if it says.
        hold_s: how long to hold [s], if it says.
        order: a stack's order: +1 largest at the bottom, -1 smallest at the bottom.
    """

    intent: Intent
    verb: VerbEntry
    text: str
    objects: tuple[ObservedObject, ...] = ()
    universal: bool = False
    target: tuple[ObservedObject, ...] = ()
    reciprocal: bool = False
    source: tuple[ObservedObject, ...] = ()
    arms: str | None = None
    approach: str | None = None
    height_m: float | None = None
    hold_s: float | None = None
    order: int = +1


@dataclass(frozen=True)
class _Roles:
    """A clause's words by role."""

    objects: list[list[str]]
    target: list[str] | None
    source: list[str] | None
    instrument: list[list[str]]


def read_clause(
    words: Sequence[str],
    lexicon: Lexicon,
    objects: Sequence[ObservedObject],
    discourse: Discourse,
    previous: VerbEntry | None,
) -> Action:
    """The action of the clause ``words`` (module docstring); its noun phrases are resolved
    against the perceived ``objects`` and remembered in ``discourse``.

    Raises:
        PlanRefused: an unknown verb (naming the closest known ones), or a phrase that names
            nothing perceived or is ambiguous.
    """
    names = [o.name for o in objects]
    at = _verb_at(words, lexicon, names)
    if at is None:
        if previous is None:
            raise _unknown_verb(_first_content(words), lexicon)
        verb, rest = previous, list(words)
    else:
        verb, rest = _entry(words, at, lexicon)
    rest, order = _stack_order(rest)
    rest, height_m, hold_s = _amounts(rest)
    roles = _roles(rest)
    arms, approach, filler = _instrument(roles, rest)
    exclude: set[str] = set()
    acted: list[ObservedObject] = []
    universal = False
    for segment in roles.objects:
        for phrase in read_phrases(segment, lexicon, names):
            group = resolve(phrase, objects, lexicon, discourse, exclude)
            universal = universal or phrase.universal
            acted += [o for o in group if o not in acted]
            exclude |= {o.name for o in group}
            discourse.add(group)
    target, reciprocal = _role(roles.target, lexicon, objects, discourse, exclude)
    source, _ = _role(roles.source or filler, lexicon, objects, discourse, exclude)
    return Action(
        verb.intent,
        verb,
        " ".join(words),
        tuple(acted),
        universal,
        target,
        reciprocal,
        source,
        arms,
        approach,
        height_m,
        hold_s,
        order,
    )


def _known(word: str, lexicon: Lexicon, names: Sequence[str]) -> bool:
    """Whether ``word`` is a word of the lexicon (a verb's, a noun phrase's or a role's)."""
    tables = (
        ARTICLES,
        UNIVERSAL,
        PARTITIVE,
        NUMBERS,
        PRONOUNS_ONE,
        PRONOUNS_MANY,
        RECIPROCALS,
        CONTENTS_NOUNS,
        GENERIC_NOUNS,
        ONE_NOUNS,
        SUPERLATIVES,
        COLOURS,
        SIZE_WORDS,
        STATE_WORDS,
        POSITIONS,
        FILLERS,
        OPENERS,
        SEQUENCERS,
        CONJUNCTIONS,
        TARGET_PREPOSITIONS,
        SOURCE_PREPOSITIONS,
        INSTRUMENT_PREPOSITIONS,
        PLACE_PREPOSITIONS,
        HAND_WORDS,
        BIMANUAL_WORDS,
        UNITS_M,
        UNITS_S,
    )
    return (
        word in names
        or word.replace(".", "", 1).isdigit()
        or any(word in t for t in tables)
        or lexicon.noun(word) is not None
        or any(word in e.words for e in lexicon.verbs)
    )


def _verb_at(words: Sequence[str], lexicon: Lexicon, names: Sequence[str]) -> int | None:
    """Where the clause's verb is; ``None`` if it has none.

    Raises:
        PlanRefused: its first word is no word of the lexicon (an unknown verb).
    """
    for i, word in enumerate(words):
        if lexicon.verb_head(word) is not None and word not in names:
            return i
        if i == 0 and not _known(word, lexicon, names):
            raise _unknown_verb(word, lexicon)
    return None


def _first_content(words: Sequence[str]) -> str:
    return next((w for w in words if w not in ARTICLES), words[0] if words else "")


def _unknown_verb(word: str, lexicon: Lexicon) -> PlanRefused:
    """The refusal of an unknown verb, with the closest known ones (difflib)."""
    verbs = lexicon.verb_texts
    close = difflib.get_close_matches(word, verbs, n=CLOSEST_VERBS, cutoff=0.5)
    hint = f"the closest known: {', '.join(close)}" if close else f"known verbs: {', '.join(verbs)}"
    return PlanRefused(f"unknown verb '{word}' ({hint})", kind=Refusal.UNKNOWN_VERB)


def _entry(words: Sequence[str], at: int, lexicon: Lexicon) -> tuple[VerbEntry, list[str]]:
    """The verb entry at ``words[at]`` with the most particles in the clause, and the clause's
    other words (the verb and its particles taken out).

    Raises:
        PlanRefused: no entry of the head fits (``pick`` without ``up``; ``put`` without a place).
    """
    head = lexicon.verb_head(words[at])
    after = list(words[at + 1 :])
    has_target = any(w in TARGET_PREPOSITIONS for w in after)
    best: tuple[VerbEntry, list[str]] | None = None
    for entry in lexicon.verbs:
        if entry.head != head or (entry.needs_target and not has_target):
            continue
        left = list(after)
        if not all(_take(left, particle) for particle in entry.words[1:]):
            continue
        if best is None or len(entry.words) > len(best[0].words):
            best = (entry, left)
    if best is None:
        known = sorted(e.text for e in lexicon.verbs if e.head == head)
        raise PlanRefused(
            f"cannot read '{words[at]}' here: its verbs are {', '.join(known)}, and put, place, set, lay "
            "and move need a place ('into the large bowl')",
            kind=Refusal.UNKNOWN_VERB,
        )
    entry, left = best
    return entry, [w for w in words[:at] if w not in OPENERS] + left


def _take(words: list[str], word: str) -> bool:
    """Remove the first ``word`` from ``words``; whether there was one."""
    if word in words:
        words.remove(word)
        return True
    return False


def _stack_order(words: list[str]) -> tuple[list[str], int]:
    """The stack order a superlative with an anchor gives (``biggest at the bottom``: +1,
    ``smallest at the bottom``: -1), and the words without that phrase (and the ``with`` or
    comma before it)."""
    for i, word in enumerate(words):
        if word not in SUPERLATIVES:
            continue
        for j in range(i + 1, min(len(words), i + 1 + ORDER_REACH)):
            if words[j] in ORDER_ANCHORS:
                start = i
                while start > 0 and words[start - 1] in {"the", "with", ",", "and"}:
                    start -= 1
                order = SUPERLATIVES[word] * ORDER_ANCHORS[words[j]]
                return words[:start] + words[j + 1 :], order
    return words, +1


def _amounts(words: list[str]) -> tuple[list[str], float | None, float | None]:
    """A height (``by 5 cm``) [m] and a hold time (``for 3 seconds``) [s], and the words without
    them."""
    height = hold = None
    out: list[str] = []
    i = 0
    while i < len(words):
        word = words[i]
        unit = words[i + 1] if i + 1 < len(words) else None
        if word.replace(".", "", 1).isdigit() and unit in UNITS_M:
            height = float(word) * UNITS_M[unit]
        elif word.replace(".", "", 1).isdigit() and unit in UNITS_S:
            hold = float(word) * UNITS_S[unit]
        else:
            out.append(word)
            i += 1
            continue
        if out and out[-1] in {"by", "for"}:
            out.pop()
        i += 2
    return out, height, hold


def _roles(words: list[str]) -> _Roles:
    """The clause's words cut at its prepositions into roles. A place (``in the middle``) is moved
    before the noun of the phrase it follows (``the middle bowl``)."""
    objects: list[list[str]] = [[]]
    target: list[str] | None = None
    source: list[str] | None = None
    instrument: list[list[str]] = []
    current = objects[-1]
    i = 0
    while i < len(words):
        word = words[i]
        ahead = _until_preposition(words[i + 1 :])
        if word in PLACE_PREPOSITIONS and is_place(ahead):
            start = max((k + 1 for k, w in enumerate(current) if w in CONJUNCTIONS), default=0)
            while start < len(current) and current[start] in ARTICLES | UNIVERSAL:
                start += 1
            current[start:start] = [w for w in ahead if w in POSITIONS]
            i += 1 + len(ahead)
            continue
        if word in SOURCE_PREPOSITIONS and _approach(ahead) is not None:
            instrument.append(current := ["from"])
        elif word in TARGET_PREPOSITIONS:
            target = current = []
        elif word in SOURCE_PREPOSITIONS:
            source = current = []
        elif word in INSTRUMENT_PREPOSITIONS:
            instrument.append(current := [])
        else:
            current.append(word)
        i += 1
    return _Roles(objects, target, source, instrument)


def _until_preposition(words: Sequence[str]) -> list[str]:
    out: list[str] = []
    for w in words:
        if w in TARGET_PREPOSITIONS | SOURCE_PREPOSITIONS | INSTRUMENT_PREPOSITIONS | CONJUNCTIONS:
            break
        out.append(w)
    return out


def _approach(words: Sequence[str]) -> str | None:
    """``down`` or ``side`` for ``from above`` / ``from the side``."""
    content = [w for w in words if w not in ARTICLES]
    return APPROACHES.get(content[0]) if len(content) == 1 else None


def _instrument(roles: _Roles, words: Sequence[str]) -> tuple[str | None, str | None, list[str] | None]:
    """The hands (``with both hands``, ``bimanually``), the approach (``from the side``) and the
    words of a ``with`` phrase that names no hands (``with water``: what a container is filled
    with)."""
    arms = "both" if any(w in BIMANUAL_WORDS for w in words) else None
    approach = None
    filler: list[str] | None = None
    for segment in roles.instrument:
        if segment[:1] == ["from"]:
            approach = _approach(segment[1:])
        elif any(w in HAND_WORDS for w in segment):
            sides = [w for w in segment if w in {"left", "right"}]
            arms = sides[0] if sides else "both" if any(w in {"both", "two"} for w in segment) else arms
        else:
            filler = segment
    return arms, approach, filler


def _role(
    words: list[str] | None,
    lexicon: Lexicon,
    objects: Sequence[ObservedObject],
    discourse: Discourse,
    exclude: set[str],
) -> tuple[tuple[ObservedObject, ...], bool]:
    """The objects a role's words name, and whether they are ``each other``."""
    if not words:
        return (), False
    found: list[ObservedObject] = []
    for phrase in read_phrases(words, lexicon, [o.name for o in objects]):
        if phrase.reciprocal:
            return (), True
        group = resolve(phrase, objects, lexicon, discourse, exclude)
        found += [o for o in group if o not in found]
        discourse.add(group)
    return tuple(found), False
