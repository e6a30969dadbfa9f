"""The grammar planner's vocabulary: verbs and the steps or skills they ask for, the words of noun
phrases (determiners, numbers, nouns of object categories, sizes, states, colours, places), the
words that order clauses, and the tokenizer and lemmatizer that bring an instruction to these words.

Skill verbs come from the skills' registrations (:attr:`binomap_core.skill.base.Skill.verbs`);
the verbs of the composer's grasping steps (grasp, lift, place, stack, pour, release, go home) are
the grammar's own (:data:`STEP_VERBS`).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from enum import StrEnum

from binomap_core.runtime.compose.catalog import Catalog
from binomap_core.runtime.instruct.colours import COLOUR_WORDS


class Intent(StrEnum):
    """What a verb asks for: a skill, or a pattern of the composer's grasping steps."""

    SKILL = "skill"
    GRASP = "grasp"
    PICK_UP = "pick_up"
    PLACE = "place"
    PLACE_BACK = "place_back"
    STACK = "stack"
    POUR = "pour"
    FILL = "fill"
    RELEASE = "release"
    HOME = "home"


@dataclass(frozen=True)
class VerbEntry:
    """A verb: its head word and particles (``("turn", "over")``), what it asks for, the skills
    that claim it (for :attr:`Intent.SKILL`), and whether it needs a place to put something
    (``put`` does; ``put upright`` does not)."""

    words: tuple[str, ...]
    intent: Intent
    skills: tuple[str, ...] = ()
    needs_target: bool = False

    @property
    def head(self) -> str:
        """The verb's first word."""
        return self.words[0]

    @property
    def text(self) -> str:
        """The verb as written in the lexicon."""
        return " ".join(self.words)


STEP_VERBS: tuple[tuple[str, Intent], ...] = (
    ("grasp", Intent.GRASP),
    ("grab", Intent.GRASP),
    ("grip", Intent.GRASP),
    ("seize", Intent.GRASP),
    ("take hold of", Intent.GRASP),
    ("pick up", Intent.PICK_UP),
    ("lift", Intent.PICK_UP),
    ("lift up", Intent.PICK_UP),
    ("raise", Intent.PICK_UP),
    ("hold", Intent.PICK_UP),
    ("hold up", Intent.PICK_UP),
    ("put", Intent.PLACE),
    ("place", Intent.PLACE),
    ("set", Intent.PLACE),
    ("lay", Intent.PLACE),
    ("move", Intent.PLACE),
    ("put down", Intent.PLACE_BACK),
    ("put back", Intent.PLACE_BACK),
    ("place back", Intent.PLACE_BACK),
    ("place down", Intent.PLACE_BACK),
    ("set down", Intent.PLACE_BACK),
    ("set back", Intent.PLACE_BACK),
    ("stack", Intent.STACK),
    ("stack up", Intent.STACK),
    ("nest", Intent.STACK),
    ("pile", Intent.STACK),
    ("pile up", Intent.STACK),
    ("pour", Intent.POUR),
    ("pour out", Intent.POUR),
    ("empty", Intent.POUR),
    ("fill", Intent.FILL),
    ("fill up", Intent.FILL),
    ("release", Intent.RELEASE),
    ("let go", Intent.RELEASE),
    ("let go of", Intent.RELEASE),
    ("drop", Intent.RELEASE),
    ("go home", Intent.HOME),
    ("go back home", Intent.HOME),
    ("move home", Intent.HOME),
    ("return home", Intent.HOME),
)
"""The verbs of the composer's grasping steps and of ``move: home``. ``put``, ``place``, ``set``,
``lay`` and ``move`` need a place (``into the large bowl``); with ``down`` or ``back`` the object
goes back where it stood."""

TARGET_INTENTS = frozenset({Intent.PLACE})
"""Intents whose verb needs a place to put the object."""

POLITE: tuple[str, ...] = (
    "could you",
    "can you",
    "would you",
    "will you",
    "i want you to",
    "i would like you to",
    "i'd like you to",
    "go ahead and",
    "try to",
)
"""Polite openings of a request (``could you``), which say nothing about what to do."""

MULTIWORD: tuple[str, ...] = (
    # order words
    "and then",
    "and after that",
    "after that",
    "after this",
    "once that is done",
    "when that is done",
    "followed by",
    "first of all",
    "to begin with",
    *POLITE,
    # verbs whose head is several words
    "take hold of",
    "let go of",
    "let go",
    # states, results and places
    "upside down",
    "face down",
    "face up",
    "right side up",
    "the right way up",
    "the right way round",
    "on its side",
    "on their sides",
    "tipped over",
    "knocked over",
    "fallen over",
    "lying down",
    "middle sized",
    "mid sized",
    "medium sized",
    "far end",
    "near end",
    # prepositions and phrases
    "on top of",
    "in to",
    "out of",
    "each other",
    "one another",
    "each of",
    "all of",
    "both of",
    "one of",
)
"""Phrases read as one word (``upside down``), longest first when they overlap."""

SEQUENCERS = frozenset(
    {
        "then",
        "and then",
        "and after that",
        "after that",
        "after this",
        "afterwards",
        "afterward",
        "next",
        "finally",
        "lastly",
        "subsequently",
        "once that is done",
        "when that is done",
        "followed by",
    }
)
"""Words that end a clause and start the next one, which runs after it."""
OPENERS = frozenset(
    {
        "first",
        "firstly",
        "first of all",
        "to begin with",
        "now",
        "also",
        "please",
        "kindly",
        "just",
        *POLITE,
    }
)
"""Words at a clause's start that say nothing about what to do (``first``, ``please``)."""
SUBORDINATORS = frozenset({"after", "before"})
"""``after X`` runs X first; ``before X`` runs X after the clause it is attached to."""
FILLERS = frozenset(
    {
        "please",
        "carefully",
        "gently",
        "slowly",
        "again",
        "too",
        "also",
        "now",
        "just",
        "over",
        "upright",
        "up",
        "down",
        "back",
        "around",
        "face up",
        "right side up",
        "the right way up",
        "the right way round",
        "they",
        "are",
        "is",
        "should",
        "be",
    }
)
"""Words a noun phrase may hold after its noun that say nothing about which objects it names (the
result of a verb: ``turn the bowl over``, ``poke the cup upright``)."""

ARTICLES = frozenset({"the", "a", "an", "this", "that", "these", "those", "my", "your"})
UNIVERSAL = frozenset({"all", "every", "each", "all of", "each of", "both of", "any"})
PARTITIVE = frozenset({"one of"})
NUMBERS: dict[str, int] = {
    "one": 1,
    "two": 2,
    "three": 3,
    "four": 4,
    "five": 5,
    "six": 6,
    "seven": 7,
    "eight": 8,
    "nine": 9,
    "ten": 10,
    "both": 2,
    "pair": 2,
}
PRONOUNS_ONE = frozenset({"it", "itself"})
PRONOUNS_MANY = frozenset({"them", "they", "these", "those", "themselves"})
RECIPROCALS = frozenset({"each other", "one another"})
GENERIC_NOUNS = frozenset({"object", "thing", "item", "everything", "all"})
ONE_NOUNS = frozenset({"one", "ones"})
CONTENTS_NOUNS = frozenset({"water", "liquid", "contents", "content"})
"""Words for what a container holds (``pour the water``): the object holding it is meant."""

CATEGORY_NOUNS: dict[str, tuple[str, ...]] = {
    "bowl": ("bowl", "dish"),
    "cup": ("cup", "tumbler", "glass", "beaker"),
    "mug": ("mug", "coffee mug", "coffee cup", "teacup"),
    "pitcher": ("pitcher", "jug", "carafe", "pourer"),
    "basket": ("basket", "crate", "tray"),
    "heavy_basket": ("heavy basket", "loaded basket"),
    "ball": ("ball", "sphere"),
    "box": ("box", "carton", "package", "packet"),
    "bottle": ("bottle", "flask"),
}
"""The nouns of the built-in object categories; a category also answers to its own name with
``_`` read as a space."""
RELATED_NOUNS: dict[str, tuple[str, ...]] = {
    "mug": ("cup",),
    "cup": ("mug", "glass"),
    "heavy_basket": ("basket",),
    "pitcher": ("jar", "bottle"),
}
"""Nouns that name a category when the scene holds nothing their own category does (``the cup``
for a mug)."""

SIZE_WORDS: dict[str, tuple[str, int]] = {
    "large": ("large", +1),
    "big": ("large", +1),
    "huge": ("large", +1),
    "small": ("small", -1),
    "little": ("small", -1),
    "tiny": ("small", -1),
    "medium": ("base", 0),
    "middle sized": ("base", 0),
    "mid sized": ("base", 0),
    "medium sized": ("base", 0),
    "base": ("base", 0),
    "regular": ("base", 0),
    "normal": ("base", 0),
    "standard": ("base", 0),
}
"""Size adjective -> the instance name it means and, where no object is of that instance, which end
of the size order it asks for (+1 the largest, -1 the smallest, 0 the middle one)."""
SUPERLATIVES: dict[str, int] = {
    "largest": +1,
    "biggest": +1,
    "larger": +1,
    "bigger": +1,
    "smallest": -1,
    "smaller": -1,
    "littlest": -1,
    "tiniest": -1,
}
"""Superlatives and comparatives: the one object at that end of the size order."""

POSITIONS: dict[str, tuple[int, int]] = {
    "far": (0, +1),
    "farthest": (0, +1),
    "furthest": (0, +1),
    "far end": (0, +1),
    "back": (0, +1),
    "rear": (0, +1),
    "near": (0, -1),
    "nearest": (0, -1),
    "closest": (0, -1),
    "near end": (0, -1),
    "front": (0, -1),
    "left": (1, +1),
    "leftmost": (1, +1),
    "right": (1, -1),
    "rightmost": (1, -1),
    "middle": (0, 0),
    "centre": (0, 0),
    "center": (0, 0),
    "central": (0, 0),
}
"""Place words -> (axis, end): along the table's x (0: away from the demonstrator, the far end at +x)
or y (1: the left arm's side at +y), the object at the high end (+1), the low end (-1) or in the
middle (0)."""

STATE_WORDS: dict[str, str] = {
    "inverted": "inverted",
    "upside down": "inverted",
    "face down": "inverted",
    "overturned": "inverted",
    "toppled": "toppled",
    "fallen": "toppled",
    "fallen over": "toppled",
    "tipped over": "toppled",
    "knocked over": "toppled",
    "lying": "toppled",
    "lying down": "toppled",
    "on its side": "toppled",
    "on their sides": "toppled",
    "upright": "upright",
    "standing": "upright",
}
"""State adjectives before a noun -> the state they select (``toppled`` also stands for ``lying``)."""
LYING_ALIKE = frozenset({"toppled", "lying", "face_down"})
"""States that ``toppled`` and its synonyms select."""

COLOURS: dict[str, str] = {**{w: w for w in COLOUR_WORDS}, "gray": "grey", "violet": "purple"}
"""Colour adjectives -> the colour word perception gives."""

TARGET_PREPOSITIONS = frozenset({"onto", "on", "on top of", "into", "in", "in to", "inside", "to"})
SOURCE_PREPOSITIONS = frozenset({"from", "out of"})
INSTRUMENT_PREPOSITIONS = frozenset({"with", "using"})
PLACE_PREPOSITIONS = frozenset({"in", "on", "at"})
"""Prepositions of a place that picks an object out (``the bowl in the middle``)."""
HAND_WORDS = frozenset({"hand", "hands", "arm", "arms", "gripper", "grippers"})
BIMANUAL_WORDS = frozenset({"bimanually", "two-handed"})
UNITS_M: dict[str, float] = {
    "m": 1.0,
    "metre": 1.0,
    "metres": 1.0,
    "meter": 1.0,
    "meters": 1.0,
    "cm": 0.01,
    "centimetre": 0.01,
    "centimetres": 0.01,
    "centimeter": 0.01,
    "centimeters": 0.01,
    "mm": 0.001,
    "millimetre": 0.001,
    "millimetres": 0.001,
    "millimeter": 0.001,
    "millimeters": 0.001,
}
UNITS_S: dict[str, float] = {"s": 1.0, "sec": 1.0, "secs": 1.0, "second": 1.0, "seconds": 1.0}
CONJUNCTIONS = frozenset({"and", ",", "as well as", "plus"})
IRREGULAR: dict[str, str] = {
    "stood": "stand",
    "took": "take",
    "taken": "take",
    "held": "hold",
    "made": "make",
    "laid": "lay",
    "threw": "throw",
    "thrown": "throw",
    "went": "go",
    "gone": "go",
    "put": "put",
    "set": "set",
    "let": "let",
}
"""Irregular verb forms -> their base form."""

_PHRASES = sorted((p.split() for p in MULTIWORD), key=len, reverse=True)
"""The multi-word phrases as word lists, longest first."""
_TOKEN = re.compile(r"\d+(?:\.\d+)?|[a-z_][a-z0-9_]*(?:'[a-z]+)?|[,;.!?]")


def tokenize(text: str, names: Iterable[str] = ()) -> list[str]:
    """The instruction's words, lower case, with :data:`MULTIWORD` phrases joined into one word
    and ``!`` and ``?`` read as ``.``; object ``names`` (``bowl_a``) stay one word."""
    words = _TOKEN.findall(text.lower().replace("\u2019", "'").replace("-", " "))
    words = ["." if w in "!?" else w for w in words]
    phrases = _PHRASES
    known = {n.lower() for n in names}
    out: list[str] = []
    i = 0
    while i < len(words):
        if words[i] in known:
            out.append(words[i])
            i += 1
            continue
        for phrase in phrases:
            if words[i : i + len(phrase)] == phrase:
                out.append(" ".join(phrase))
                i += len(phrase)
                break
        else:
            out.append(words[i])
            i += 1
    return out


def lemma(word: str, known: Iterable[str] | Mapping[str, object]) -> str | None:
    """The base form of ``word`` among ``known`` words: ``flipping`` -> ``flip``, ``poking`` ->
    ``poke``, ``stacked`` -> ``stack``, ``bowls`` -> ``bowl``, ``stood`` -> ``stand``; ``None`` if
    no form of it is known."""
    base = IRREGULAR.get(word, word)
    candidates = [base]
    for suffix, extra in (
        ("ing", ("", "e")),
        ("ied", ("y",)),
        ("ed", ("", "e")),
        ("es", ("",)),
        ("s", ("",)),
    ):
        if not word.endswith(suffix) or len(word) <= len(suffix) + 1:
            continue
        stem = word[: -len(suffix)]
        candidates += [stem + e for e in extra]
        if len(stem) > 2 and stem[-1] == stem[-2]:
            candidates.append(stem[:-1])
    return next((c for c in candidates if c in known), None)


@dataclass(frozen=True)
class Lexicon:
    """The verbs and nouns an instruction may use in one catalogue.

    Fields:
        verbs: every verb entry, step verbs first, then the skills' in registration order (one
            entry per wording, claimed by every skill that lists it).
        nouns: noun -> the categories it names first.
        related: noun -> the categories it names when the scene holds none of its own.
        own: skill -> the verb of its own name (``pivoting`` -> ``pivot``), which names that skill
            alone.
    """

    verbs: tuple[VerbEntry, ...]
    nouns: Mapping[str, tuple[str, ...]]
    related: Mapping[str, tuple[str, ...]]
    own: Mapping[str, str]

    @classmethod
    def build(cls, catalog: Catalog) -> Lexicon:
        """The lexicon of ``catalog``'s skills and object categories."""
        entries: dict[tuple[str, ...], VerbEntry] = {}
        for text, intent in STEP_VERBS:
            words = _joined(tuple(text.split()))
            entries[words] = VerbEntry(words, intent, needs_target=intent in TARGET_INTENTS)
        own: dict[str, str] = {}
        for entry in catalog.skills:
            for text in getattr(entry.obj, "verbs", ()):
                words = _joined(tuple(text.split()))
                found = entries.get(words)
                skills = (*(found.skills if found else ()), entry.name)
                entries[words] = VerbEntry(words, Intent.SKILL, skills)
            heads = {e.words[0] for e in entries.values() if entry.name in e.skills and len(e.words) == 1}
            stem = lemma(entry.name, heads)
            if stem is not None:
                own[entry.name] = stem
        nouns: dict[str, tuple[str, ...]] = {}
        related: dict[str, tuple[str, ...]] = {}
        for name in catalog.categories.names():
            for noun in {name.replace("_", " "), *CATEGORY_NOUNS.get(name, ())}:
                nouns[noun] = (*nouns.get(noun, ()), name)
            for noun in RELATED_NOUNS.get(name, ()):
                related[noun] = (*related.get(noun, ()), name)
        return cls(tuple(entries.values()), nouns, related, own)

    @property
    def heads(self) -> frozenset[str]:
        """Every verb's first word."""
        return frozenset(e.head for e in self.verbs)

    @property
    def verb_texts(self) -> tuple[str, ...]:
        """Every verb as written, sorted."""
        return tuple(sorted({e.text for e in self.verbs}))

    def noun(self, word: str) -> str | None:
        """The noun ``word`` stands for (``bowls`` -> ``bowl``), if it is one."""
        return lemma(word, {**self.nouns, **self.related})

    def verb_head(self, word: str) -> str | None:
        """The verb head ``word`` is a form of (``flipping`` -> ``flip``), if any."""
        return lemma(word, self.heads)


def _joined(words: tuple[str, ...]) -> tuple[str, ...]:
    """``words`` with :data:`MULTIWORD` phrases joined, as :func:`tokenize` gives them."""
    return tuple(tokenize(" ".join(words)))
