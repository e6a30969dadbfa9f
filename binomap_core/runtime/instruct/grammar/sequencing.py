"""Sequencing: an instruction's words cut into clauses, one verb each, and the order they run in.

A clause ends at ``.`` or ``;``, at an order word (``then``, ``after that``, ``finally``, ...), and
at ``and`` or a comma that a verb follows (``flip the bowls and stack them``; ``the small and the
large bowl`` stays one clause). Clauses run in the order written, except that ``after X`` runs X
before the clause it is attached to (``stack the bowls after flipping them``) and ``before X``
runs X after it (``before stacking the bowls, flip them``); a subordinate clause that opens its
sentence is attached to the clause after it, any other to the clause before it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

from binomap_core.runtime.instruct.grammar.lexicon import OPENERS, SEQUENCERS, SUBORDINATORS, Lexicon

ADJECTIVE_HEADS = frozenset({"right", "upright"})
"""Verb heads that are also adjectives: after ``and`` they start a clause only when no noun follows
them at once (``and right the mug``, not ``the left and right bowls``)."""


class Relation(StrEnum):
    """How a clause is attached: ``none`` (in the order written), ``after`` or ``before``."""

    NONE = "none"
    AFTER = "after"
    BEFORE = "before"


@dataclass(frozen=True)
class Clause:
    """One clause: its words (openers such as ``first`` or ``please`` removed), how it is attached,
    and whether it opens its sentence."""

    words: tuple[str, ...]
    relation: Relation = Relation.NONE
    opens: bool = False

    @property
    def text(self) -> str:
        """The clause's words as one string."""
        return " ".join(self.words)


def split_clauses(words: Sequence[str], lexicon: Lexicon) -> list[Clause]:
    """The clauses of the tokenized instruction ``words``, in the order written."""
    clauses: list[Clause] = []
    current: list[str] = []
    relation = Relation.NONE
    opens = True

    def flush(next_relation: Relation = Relation.NONE, sentence_ends: bool = False) -> None:
        nonlocal current, relation, opens
        kept = _without_openers(current)
        if kept:
            clauses.append(Clause(tuple(kept), relation, opens))
            opens = False
        current, relation = [], next_relation
        if sentence_ends:
            opens = True

    for i, word in enumerate(words):
        if word in {".", ";"}:
            flush(sentence_ends=True)
        elif word in SEQUENCERS:
            flush()
        elif word in SUBORDINATORS and _starts_verb(words, i + 1, lexicon):
            flush(Relation.AFTER if word == "after" else Relation.BEFORE)
        elif word in {"and", ","} and (
            _starts_verb(words, i + 1, lexicon)
            or (i + 1 < len(words) and words[i + 1] in SEQUENCERS | OPENERS | SUBORDINATORS)
        ):
            flush()
        else:
            current.append(word)
    flush()
    return clauses


def execution_order(clauses: Sequence[Clause]) -> list[int]:
    """The indices of ``clauses`` in the order they run (module docstring)."""
    order = list(range(len(clauses)))
    for k, clause in enumerate(clauses):
        at = order.index(k)
        if clause.relation is Relation.AFTER and not clause.opens and at > 0:
            order[at - 1], order[at] = order[at], order[at - 1]
        elif clause.relation is Relation.BEFORE and clause.opens and at + 1 < len(order):
            order[at], order[at + 1] = order[at + 1], order[at]
    return order


def _without_openers(words: list[str]) -> list[str]:
    out = list(words)
    while out and out[0] in OPENERS:
        out.pop(0)
    return out


def _starts_verb(words: Sequence[str], i: int, lexicon: Lexicon) -> bool:
    """Whether a verb starts at ``words[i]``, openers skipped."""
    while i < len(words) and words[i] in OPENERS:
        i += 1
    if i >= len(words):
        return False
    head = lexicon.verb_head(words[i])
    if head is None:
        return False
    return head not in ADJECTIVE_HEADS or i + 1 >= len(words) or lexicon.noun(words[i + 1]) is None
