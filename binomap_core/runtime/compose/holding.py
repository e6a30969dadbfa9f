"""The grasping steps' order, checked before anything moves: a ``lift``, ``place``, ``release`` or
``pour`` acts on an object that a ``grasp`` before it holds, a ``grasp`` does not take an object
already held, and a ``place`` does not put an object where another one already stands.

The check follows the steps in file order (a ``for_each`` body once, a step's ``fallback`` and
``on_failure`` steps from the state before it). Objects are compared as the steps name them, so a
bound ``{bowl}`` is one object throughout the body that binds it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from binomap_core.errors import InputError
from binomap_core.objects import get_category
from binomap_core.runtime.compose.steps.handling import Grasp, Lift, Place, Pour, Release
from binomap_core.runtime.compose.task import ObjectRef, Step, Task
from binomap_core.scenes.model import SceneFile


@dataclass
class _Holding:
    """Which objects are held (as named) and which object each placed one stands on."""

    held: set[str] = field(default_factory=set)
    moved: set[str] = field(default_factory=set)
    placed_on: dict[str, str] = field(default_factory=dict)

    def copy(self) -> _Holding:
        return _Holding(set(self.held), set(self.moved), dict(self.placed_on))


def located_error(step: Step, message: str) -> InputError:
    """An input error naming ``step`` and where it is written."""
    return InputError(
        f"step '{step.id}': {message}",
        path=step.location.path,
        line=step.location.line,
        column=step.location.column,
    )


def _occupied_at(scene: SceneFile, xy: np.ndarray, holding: _Holding) -> str | None:
    """The scene object (not moved by a grasp before) whose footprint holds the point ``xy``."""
    for obj in scene.objects:
        if obj.name in holding.moved:
            continue
        size = get_category(obj.category).resolve_size(obj.size).size
        radius = get_category(obj.category).footprint_radius(dict(size), obj.state)
        if float(np.linalg.norm(np.asarray(obj.position_xy_m) - xy)) < radius:
            return obj.name
    return None


def _check(step: Step, scene: SceneFile, holding: _Holding) -> None:
    args = step.args
    if isinstance(args, Grasp):
        if args.object.text in holding.held:
            raise located_error(step, f"'{args.object.text}' is held already (release it first)")
        holding.held.add(args.object.text)
        holding.moved.add(args.object.text)
        holding.placed_on.pop(args.object.text, None)
        return
    acted = _held_object(args)
    if acted is None:
        return
    if acted.text not in holding.held:
        what = "container" if isinstance(args, Pour) else "object"
        raise located_error(
            step, f"'{step.type}' needs a held {what}: no grasp step before it holds '{acted.text}'"
        )
    if isinstance(args, Release):
        holding.held.discard(acted.text)
    if isinstance(args, Place):
        if args.on is not None:
            below = [o for o, on in holding.placed_on.items() if on == args.on.text and o != acted.text]
            if below:
                raise located_error(
                    step, f"the place target '{args.on.text}' is occupied: '{below[0]}' was placed on it"
                )
            holding.placed_on[acted.text] = args.on.text
        elif args.at_xy is not None:
            xy = args.at_xy + scene.placement_region.centre_xy
            taken = _occupied_at(scene, xy, holding)
            if taken is not None and taken != acted.text:
                x, y = xy
                raise located_error(step, f"the place target ({x:.3f}, {y:.3f}) m is occupied by '{taken}'")


def _held_object(args: object) -> ObjectRef | None:
    if isinstance(args, Lift | Release | Place):
        return args.object
    if isinstance(args, Pour):
        return args.container
    return None


def _walk(steps: Iterable[Step], scene: SceneFile, holding: _Holding) -> None:
    for step in steps:
        before = holding.copy()
        _check(step, scene, holding)
        _walk(step.children, scene, holding)
        for alternative in (*step.fallback, *step.on_failure):
            _walk((alternative,), scene, before.copy())


def check_holding(task: Task) -> None:
    """Check the grasping steps of ``task`` in order (module docstring).

    Raises:
        InputError: the first step that acts on an object no grasp holds, grasps a held one, or
            places onto an occupied target; the message names the step and its file and line.
    """
    _walk(task.steps, task.scene, _Holding())
