"""The flattened task form a language model writes: ``{"steps": [STEP, ...]}``, each step one flat
JSON object in the task file's own notation, its first key naming its type (``{"grasp":
"bowl_a", "arms": "both"}``, ``{"skill": "pivoting", "object": "bowl_a"}``).

The task file's schema nests (a ``fallback`` or a ``for_each`` body holds steps, which may hold
steps), and constrained decoders limit how deeply a schema may nest; the flat form has one level:
the list of steps. It is built from the catalogue and the observation, so that every name in it is
registered and every object perceived:

- a step type's key values come from :func:`vocabularies` (an object key: the perceived objects'
  names; ``skill``: the skills that serve a perceived object's category; ``check``: the predicates;
  ...), from a ``Literal`` or an enum of its model, ``true``/``false``, or a number in the model's
  bounds;
- a step keeps its type's own keys and ``retry``; the other keys every step shares (``pre``,
  ``post``, ``fallback``, ``on_failure``, ``recovery``, ``id``) keep their defaults, and a skill
  step's ``primitive`` is filled in by :mod:`.expansion`;
- a step type that holds steps or binds names (``sequence``, ``for_each``, ``perceive``), or has a
  required key of free text (``include``), is left out: the flat form names perceived objects
  directly.
"""

from __future__ import annotations

import json
import types
from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum
from typing import Any, Literal, Union, get_args, get_origin

import annotated_types
from pydantic.fields import FieldInfo

from binomap_core.runtime.compose.catalog import Catalog
from binomap_core.runtime.compose.keys import COMMON_KEYS
from binomap_core.runtime.compose.steps.world import NAMED_POSES
from binomap_core.runtime.instruct.base import PlanRefused, SceneObservation
from binomap_core.runtime.instruct.language_model.containers import Array, Key, Object, Sequence
from binomap_core.runtime.instruct.language_model.grammar import Grammar, Node
from binomap_core.runtime.instruct.language_model.scalars import Choice, Number

STEPS_KEY = "steps"
"""The flat form's one top-level key."""
OBJECT_KEYS = frozenset({"object", "other", "onto", "into", "facing", "grasp", "lift", "place", "release", "pour", "disturb"})  # fmt: skip
"""The keys of the built-in step types whose value is an object's name (a type key such as
``grasp`` holds the object it acts on)."""
FILLED_KEYS = frozenset({"primitive"})
"""Keys the expansion fills in, which the model does not write."""
KEPT_COMMON_KEYS = ("retry",)
"""The keys every step shares that the flat form keeps."""
FLOAT_DECIMALS = 3
"""Digits after the point of a decimal number in the flat form (a millimetre in metres)."""
UNBOUNDED_LIMIT = 10.0
"""The bound on the magnitude of a number whose key has no bounds of its own (a table position
[m]), so that the decoder can always end it."""


@dataclass(frozen=True)
class FlatForm:
    """The flat form for one request.

    Fields:
        grammar: the whole document, for the decoder.
        step: the step object; its variants are the step types offered, in the catalogue's order.
        descriptions: one line for people per step type offered.
        vocabularies: the named value sets the keys use (``OBJECT``, ``SKILL``, ...), by label.
    """

    grammar: Grammar
    step: Object
    descriptions: Mapping[str, str]
    vocabularies: Mapping[str, tuple[str, ...]]

    @classmethod
    def build(cls, catalog: Catalog, observation: SceneObservation, max_steps: int) -> FlatForm:
        """The flat form of the step types in ``catalog`` over the objects of ``observation``.

        Raises:
            PlanRefused: nothing was perceived, so no step could name an object.
        """
        if not observation.objects:
            raise PlanRefused(
                f"perception ({observation.backend}) found no objects in {observation.scene_path}"
            )
        values = vocabularies(catalog, observation)
        variants: dict[str, tuple[Key, ...]] = {}
        descriptions: dict[str, str] = {}
        for entry in catalog.steps:
            keys = step_keys(entry.name, entry.obj.model.model_fields, values)
            if keys is not None:
                variants[entry.name] = keys
                descriptions[entry.name] = _summary(type(entry.obj).__doc__ or "", entry.name)
        step = Object(variants)
        root = Object({STEPS_KEY: (Key(STEPS_KEY, Array(step, 1, max_steps), required=True),)})
        labelled = {c.label: tuple(str(v) for v in c.values) for c in values.values() if c.label}
        return cls(Grammar(root), step, descriptions, labelled)

    def parse(self, text: str) -> list[dict[str, Any]]:
        """The steps of a whole document of the flat form.

        Raises:
            PlanRefused: ``text`` is not one (an output that was not generated under the
                constraint, or was cut off).
        """
        if not self.grammar.accepts(text):
            raise PlanRefused(f"the model's output is not a whole task of the flat form: {text[:120]!r}")
        steps: list[dict[str, Any]] = json.loads(text)[STEPS_KEY]
        return steps


def vocabularies(catalog: Catalog, observation: SceneObservation) -> dict[str, Choice]:
    """The value sets of the keys whose values are names, by key; a set that would be empty (no
    skill serves a perceived object) is left out, and with it any step type that requires it."""
    categories = tuple(dict.fromkeys(o.category for o in observation.objects))
    skills = tuple(s for s in catalog.skills.names() if any(catalog.task_pair(s, c) for c in categories))
    objects = Choice(tuple(o.task_name for o in observation.objects), "OBJECT")
    named: dict[str, Choice] = dict.fromkeys(OBJECT_KEYS, objects)
    sets: dict[str, tuple[tuple[str, ...], str | None]] = {
        "skill": (skills, "SKILL"),
        "check": (tuple(catalog.predicates.names()), "PREDICATE"),
        "move": (NAMED_POSES, None),
        "generator": (tuple(catalog.grasp_generators.names()), None),
        "backend": (tuple(catalog.perception.names()), None),
        "category": (categories, None),
    }
    for key, (names, label) in sets.items():
        if names:
            named[key] = Choice(tuple(names), label)
    return named


def step_keys(
    name: str, fields: Mapping[str, FieldInfo], values: Mapping[str, Choice]
) -> tuple[Key, ...] | None:
    """The flat keys of step type ``name`` (its type key first, then its own keys in the model's
    order, then :data:`KEPT_COMMON_KEYS`), or ``None`` when a required key has no flat form."""
    by_key = {field.alias or attr: field for attr, field in fields.items()}
    order = [name] + [k for k in by_key if k != name and k not in COMMON_KEYS] + list(KEPT_COMMON_KEYS)
    keys: list[Key] = []
    for key in order:
        if key in FILLED_KEYS:
            continue
        field = by_key[key]
        node = value_node(key, field, values)
        if node is None:
            if field.is_required():
                return None
            continue
        keys.append(Key(key, node, required=key == name or field.is_required()))
    return tuple(keys)


def value_node(key: str, field: FieldInfo, values: Mapping[str, Choice]) -> Node | None:
    """The grammar of one key's value, or ``None`` when it has no flat form (nested steps,
    conditions, free text)."""
    annotation = _optional_of(field.annotation)
    if annotation is str:
        return values.get(key)
    if get_origin(annotation) is Literal:
        return Choice(get_args(annotation))
    if isinstance(annotation, type) and issubclass(annotation, Enum):
        return Choice(tuple(str(m.value) for m in annotation))
    if annotation is bool:
        return Choice((True, False))
    if annotation in (int, float):
        return _number(field, integer=annotation is int)
    if get_origin(annotation) is tuple:
        items = get_args(annotation)
        if items and Ellipsis not in items and all(i in (int, float) for i in items):
            return Sequence(tuple(_bounded(i is int) for i in items))
    return None


def _optional_of(annotation: Any) -> Any:
    """``X`` for ``X | None`` (the flat form leaves an optional key out instead of writing null)."""
    if get_origin(annotation) in (Union, types.UnionType):
        rest = [a for a in get_args(annotation) if a is not type(None)]
        if len(rest) == 1:
            return rest[0]
    return annotation


def _number(field: FieldInfo, integer: bool) -> Number:
    """A number within the field's ``ge``/``gt``/``le``/``lt`` bounds (else :data:`UNBOUNDED_LIMIT`)."""
    lo, hi, strict_lo, strict_hi = -UNBOUNDED_LIMIT, UNBOUNDED_LIMIT, False, False
    for bound in field.metadata:
        if isinstance(bound, annotated_types.Ge):
            lo, strict_lo = float(bound.ge), False  # type: ignore[arg-type]
        elif isinstance(bound, annotated_types.Gt):
            lo, strict_lo = float(bound.gt), True  # type: ignore[arg-type]
        elif isinstance(bound, annotated_types.Le):
            hi, strict_hi = float(bound.le), False  # type: ignore[arg-type]
        elif isinstance(bound, annotated_types.Lt):
            hi, strict_hi = float(bound.lt), True  # type: ignore[arg-type]
    return Number(lo, hi, 0 if integer else FLOAT_DECIMALS, strict_min=strict_lo, strict_max=strict_hi)


def _bounded(integer: bool) -> Number:
    """An item of a numeric tuple, which has no bounds of its own."""
    return Number(-UNBOUNDED_LIMIT, UNBOUNDED_LIMIT, 0 if integer else FLOAT_DECIMALS)


def _summary(doc: str, name: str) -> str:
    """The first line of a step type's docstring without its ````name``: ```` lead."""
    line = doc.strip().splitlines()[0] if doc.strip() else name
    return line.removeprefix(f"``{name}``: ").replace("``", "")
