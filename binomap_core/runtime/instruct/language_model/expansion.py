"""From the flat form's steps to the composer's task file, deterministically: the task's name from
the instruction, its scene and each skill step's primitive file as the request writes them
(:meth:`~binomap_core.runtime.instruct.base.PlanRequest.primitive`: ``PRIMITIVES/{robot}/PAIR.json``
relative to the task's folder, the layout ``binomap learn`` and the examples use)."""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

from binomap_core.runtime.compose.keys import TaskFile
from binomap_core.runtime.instruct.base import PlanRequest

NAME_WORDS = 6
"""The most words of the instruction the task's name keeps [-]."""


def expand(steps: Sequence[dict[str, Any]], request: PlanRequest) -> TaskFile:
    """The task file of ``steps`` (the flat form's) for ``request``."""
    return TaskFile(
        name=task_name(request.instruction),
        scene=request.scene,
        steps=tuple(_step(dict(step), request) for step in steps),
    )


def task_name(instruction: str) -> str:
    """The instruction's first :data:`NAME_WORDS` words, lower case, joined by ``-``."""
    words = re.findall(r"[a-z0-9]+", instruction.lower())[:NAME_WORDS]
    return "-".join(words) or "task"


def _step(step: dict[str, Any], request: PlanRequest) -> dict[str, Any]:
    """A flat step with the keys the expansion fills in: a skill step's primitive file, named for
    the task pair of the skill and the object's category (``SKILL-CATEGORY`` when no pair serves
    them, which the semantic check then reports). The flat form names perceived objects only."""
    if next(iter(step)) == "skill":
        category = next(o.category for o in request.observation.objects if o.task_name == step["object"])
        pair = request.catalog.task_pair(step["skill"], category)
        step["primitive"] = request.primitive(pair.name if pair else f"{step['skill']}-{category}")
    return step
