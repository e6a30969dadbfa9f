"""What the grammar planner knows about an object from its category: whether it is a container
and how wide its opening is, whether it holds something to pour, whether its walls are soft, and
which registered skill sets it upright from its state.
"""

from __future__ import annotations

from binomap_core.objects import get_category
from binomap_core.objects.materials import get_material
from binomap_core.runtime.compose.catalog import Catalog
from binomap_core.runtime.instruct.base import ObservedObject
from binomap_core.tasks.model import TaskPair
from binomap_core.tasks.predicates import UprightGoal

POURABLE = frozenset({"water"})
"""Materials of companion bodies that pour (a pitcher's water; not a heavy basket's load)."""
SOFT_WALL_N_M = 1000.0
"""Contact stiffness at or below which an object's walls are soft [N/m]: the basket's thin
perforated walls, which give about 1 mm per N."""
SOFT_GRASP_FORCE_N = 8.0
"""The jaw force a soft-walled object is grasped with [N]: a 30 N squeeze (the grasp step's
default) sinks through the basket's walls (examples/tasks/pre_grasping.yaml)."""
FIT_TOLERANCE_M = 0.001
"""How much wider than another of its category an object may be and still nest in it [m]."""


def _size(obj: ObservedObject) -> dict[str, float]:
    """The object's size parameters: its instance's, the base instance's when perception gave
    none [m]."""
    return dict(get_category(obj.category).resolve_size(obj.size or "base").size)


def opening_m(obj: ObservedObject) -> float | None:
    """The width of the object's opening (its cavity's narrower side) [m]; ``None`` if it is not an
    open container."""
    cavity = get_category(obj.category).cavity(_size(obj))
    return None if cavity is None else 2.0 * min(cavity.half_x_m, cavity.half_y_m)


def holds_liquid(obj: ObservedObject) -> bool:
    """Whether the object holds something that pours (its companion bodies are water)."""
    category = get_category(obj.category)
    return bool(category.companion_pieces(_size(obj))) and category.companion_material().name in POURABLE


def fits_into(upper: ObservedObject, lower: ObservedObject) -> bool:
    """Whether ``upper`` can be set into ``lower``: ``lower`` is an open container and ``upper`` is
    narrower than its opening, or both are of one category and ``upper`` is no wider (a bowl nests
    in a bowl of its size by its sloping wall)."""
    opening = opening_m(lower)
    if opening is None:
        return False
    if upper.width_m <= opening:
        return True
    return upper.category == lower.category and upper.width_m <= lower.width_m + FIT_TOLERANCE_M


def grasp_force_n(obj: ObservedObject, catalog: Catalog) -> float | None:
    """The jaw force for a grasp of the object [N], ``None`` for the grasp step's default: soft
    walls (:data:`SOFT_WALL_N_M`) get :data:`SOFT_GRASP_FORCE_N`."""
    stiffness = get_material(catalog.categories.get(obj.category).material).contact_stiffness_n_m
    return SOFT_GRASP_FORCE_N if stiffness is not None and stiffness <= SOFT_WALL_N_M else None


def upright_pairs(catalog: Catalog, category: str, state: str) -> list[TaskPair]:
    """The registered task pairs that set an object of ``category`` in ``state`` upright, in
    registration order."""
    return [
        e.obj
        for e in catalog.task_pairs
        if e.obj.category == category and e.obj.initial_state == state and isinstance(e.obj.goal, UprightGoal)
    ]


def sets_upright(pair: TaskPair) -> bool:
    """Whether the pair's goal is to stand its object upright."""
    return isinstance(pair.goal, UprightGoal)
