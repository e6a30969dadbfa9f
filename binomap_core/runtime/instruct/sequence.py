"""A loaded task's motions in words, in the order they run: ``pivoting bowl_large``, ``move
home``, ``grasp bowl_base``, ``place bowl_base onto bowl_large``, ``pour pitcher into mug``. A
``for_each`` counts once per object it goes over (the scene objects its list may stand for, in the
scene's order); ``perceive`` and ``check`` steps move nothing and are left out, and so are
``fallback`` and ``on_failure`` steps, which run only when a step fails. The planner benchmark and
tests compare a planned task with the one expected this way."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from binomap_core.runtime.compose.steps.disturb import Disturbance
from binomap_core.runtime.compose.steps.flow import ForEach
from binomap_core.runtime.compose.steps.handling import Grasp, Lift, Place, Pour, Release
from binomap_core.runtime.compose.steps.skill import SkillRun
from binomap_core.runtime.compose.steps.world import Move
from binomap_core.runtime.compose.task import ObjectRef, Step, Task


def step_sequence(task: Task) -> tuple[str, ...]:
    """The motions of ``task`` in words (module docstring)."""
    return tuple(_steps(task.steps, {}))


def _steps(steps: Iterable[Step], bound: Mapping[str, str]) -> Iterable[str]:
    for step in steps:
        args = step.args
        if isinstance(args, ForEach):
            for name in args.over.candidates:
                yield from _steps(step.children, {**bound, args.item.name: name})
        elif step.children:
            yield from _steps(step.children, bound)
        else:
            said = _said(args, bound)
            if said is not None:
                yield said


def _said(args: object, bound: Mapping[str, str]) -> str | None:
    def name(ref: ObjectRef) -> str:
        if ref.variable is None:
            return ref.text
        return bound.get(ref.variable, ref.candidates[0] if ref.candidates else ref.text)

    if isinstance(args, SkillRun):
        return f"{args.skill} {name(args.object)}"
    if isinstance(args, Grasp | Lift | Release | Disturbance):
        return f"{type(args).__name__.lower().replace('disturbance', 'disturb')} {name(args.object)}"
    if isinstance(args, Place):
        return f"place {name(args.object)} " + ("on table" if args.on is None else f"onto {name(args.on)}")
    if isinstance(args, Pour):
        return f"pour {name(args.container)} into {name(args.into)}"
    if isinstance(args, Move):
        return f"move {args.pose}"
    return None
