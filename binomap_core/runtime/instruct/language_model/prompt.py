"""The prompt a language model planner is given: a template filled with the catalogue (the step
types offered with their keys, the skills with the categories they serve, the predicates), the
objects perceived, the instruction and, for a repair, the earlier proposals with their errors."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from string import Template

import numpy as np

from binomap_core.runtime.instruct.base import Critique, ObservedObject, PlanRequest
from binomap_core.runtime.instruct.language_model.flat_form import STEPS_KEY, FlatForm

TEMPLATE = Template(
    """You turn a person's instruction into a task for binomap, a two-armed robot at a table.
Answer with one JSON object and nothing else: {"$steps_key": [STEP, ...]}, the steps in the order they run. \
A step is one object whose first key names its type; keys in brackets may be left out.

Step types (OBJECT is the name of an object perceived, SKILL a skill's, PREDICATE a predicate's):
$step_types

Skills (learned primitives; a skill step runs one on an object of a category it serves):
$skills

Predicates (a check step judges one of an object; a relation also names the other object):
$predicates

Objects perceived ($backend perception; positions on the table in metres):
$objects

Instruction: $instruction
$critiques"""
)
"""The prompt's text; ``$critiques`` is empty on a first proposal."""

REPAIR = Template(
    """
Earlier proposals for this instruction were turned down. Write one that avoids their errors.
$proposals
"""
)
"""The part of the prompt that a repair adds."""


@dataclass(frozen=True)
class Prompt:
    """What the model is given: the ``text`` and the scene camera's RGB ``image`` (H, W, 3) uint8,
    for a model that takes images (``None``: none)."""

    text: str
    image: np.ndarray | None = field(default=None, compare=False)


def build_prompt(request: PlanRequest, form: FlatForm, critiques: Sequence[Critique] = ()) -> Prompt:
    """The prompt for ``request`` in the flat form ``form``, with ``critiques`` for a repair."""
    catalog = request.catalog
    categories = dict.fromkeys(o.category for o in request.observation.objects)
    skills = []
    for name in form.vocabularies.get("SKILL", ()):
        pairs = [p for c in categories if (p := catalog.task_pair(name, c)) is not None]
        served = "; ".join(f"{p.category}: {p.description}" for p in pairs)
        skills.append(f"- {name}: {catalog.skills.get(name).description} (serves {served})")
    predicates = [
        f"- {e.name}{' (relation)' if e.obj.relation else ''}: {e.obj.description}"
        for e in catalog.predicates
    ]
    step_types = [
        f"- {name}: {text} {form.step.describe_variant(name)}" for name, text in form.descriptions.items()
    ]
    text = TEMPLATE.substitute(
        steps_key=STEPS_KEY,
        step_types="\n".join(step_types),
        skills="\n".join(skills) or "- none serves the objects perceived",
        predicates="\n".join(predicates),
        backend=request.observation.backend,
        objects="\n".join(f"- {describe_object(o)}" for o in request.observation.objects),
        instruction=request.instruction.strip(),
        critiques=_repair(critiques),
    )
    return Prompt(text, request.observation.image)


def describe_object(obj: ObservedObject) -> str:
    """One perceived object in words: ``bowl_a: red bowl (size small), inverted, at x 0.55, y 0.00,
    0.19 x 0.19 x 0.06 m``."""
    what = " ".join(w for w in (obj.colour, obj.category) if w) + (f" (size {obj.size})" if obj.size else "")
    x, y = obj.position_xy_m
    dx, dy, dz = obj.extent_m
    return f"{obj.task_name}: {what}, {obj.state}, at x {x:.2f}, y {y:.2f}, {dx:.2f} x {dy:.2f} x {dz:.2f} m"


def _repair(critiques: Sequence[Critique]) -> str:
    """The repair part for ``critiques`` (empty when there are none)."""
    if not critiques:
        return ""
    parts = []
    for i, critique in enumerate(critiques, start=1):
        steps = json.dumps(critique.task.get(STEPS_KEY, critique.task), separators=(",", ":"))
        errors = "\n".join(f"- {e}" for e in critique.errors)
        parts.append(f"Proposal {i}: {steps}\nIts errors:\n{errors}")
    return REPAIR.substitute(proposals="\n".join(parts))
