"""From the flat form's steps to the composer's task file, deterministically: the task's name from
the instruction, its scene relative to the folder the task is written to, and each skill step's
primitive file (``PRIMITIVES/{robot}/PAIR.json``, the layout ``binomap learn`` and the examples
use)."""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from binomap_core.runtime.compose.keys import TaskFile
from binomap_core.runtime.compose.resolve import ROBOT_NAME
from binomap_core.runtime.instruct.base import PlanRequest

NAME_WORDS = 6
"""The most words of the instruction the task's name keeps [-]."""


def expand(steps: Sequence[dict[str, Any]], request: PlanRequest, primitives: Path) -> TaskFile:
    """The task file of ``steps`` (the flat form's) for ``request``; ``primitives`` is the folder of
    learned primitives (relative: to the working directory)."""
    return TaskFile(
        name=task_name(request.instruction),
        scene=_relative(request.observation.scene_path, request.task_dir),
        steps=tuple(_step(dict(step), request, primitives) for step in steps),
    )


def task_name(instruction: str) -> str:
    """The instruction's first :data:`NAME_WORDS` words, lower case, joined by ``-``."""
    words = re.findall(r"[a-z0-9]+", instruction.lower())[:NAME_WORDS]
    return "-".join(words) or "task"


def _step(step: dict[str, Any], request: PlanRequest, primitives: Path) -> dict[str, Any]:
    """A flat step with the keys the expansion fills in: a skill step's primitive file, named for
    the task pair of the skill and the object's category (``SKILL-CATEGORY`` when no pair serves
    them, which the semantic check then reports). The flat form names perceived objects only."""
    if next(iter(step)) == "skill":
        category = next(o.category for o in request.observation.objects if o.name == step["object"])
        pair = request.catalog.task_pair(step["skill"], category)
        file = f"{pair.name if pair else step['skill'] + '-' + category}.json"
        step["primitive"] = _relative(primitives.absolute() / f"{{{ROBOT_NAME}}}" / file, request.task_dir)
    return step


def _relative(path: Path, folder: Path) -> str:
    """``path`` relative to ``folder``, with ``/`` separators (the form a task file holds)."""
    return Path(os.path.relpath(path.absolute(), folder.absolute())).as_posix()
