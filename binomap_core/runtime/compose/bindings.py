"""What a task's bound names stand for while it is planned or run: each ``{name}`` is one scene
object or a list of them, fixed by the ``perceive`` (or ``for_each``) step that binds it."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from binomap_core.runtime.compose.task import Binding, ObjectRef

Names = Mapping[str, tuple[str, ...]]
"""Bound name -> the scene objects it stands for now (one for a single binding)."""

NO_NAMES: Names = MappingProxyType({})
"""No name bound yet."""


def bind(names: Names, binding: Binding, objects: tuple[str, ...]) -> Names:
    """``names`` with ``binding`` standing for ``objects`` (one object unless it binds a list)."""
    return MappingProxyType({**names, binding.name: objects})


def object_of(ref: ObjectRef, names: Names) -> str | None:
    """The scene object ``ref`` stands for now, or ``None`` when its name stands for none (its
    ``perceive`` step found nothing)."""
    if ref.variable is None:
        return ref.text
    found = names.get(ref.variable, ())
    return found[0] if len(found) == 1 else None
