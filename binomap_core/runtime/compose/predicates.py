"""The composer's predicates: named conditions on a world's state that a task's ``check`` steps and
its steps' ``pre`` and ``post`` conditions name.

Each predicate judges a :class:`~binomap_core.scenes.state.WorldState` (the state of the last
physics step; judging steps nothing) for one object, or for an object and another one, and returns
a :class:`~binomap_core.verifiers.Verdict` whose outcome and evidence say what was measured. The
built-ins are registered through the ``binomap_composer_predicates`` hook like a plugin's.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from binomap_core.errors import ConfigError
from binomap_core.models.outcome import Evidence, Outcome
from binomap_core.scenes.containment import containment
from binomap_core.scenes.predicates import REST_ANGULAR_RAD_S, REST_LINEAR_M_S, tilt_deg
from binomap_core.scenes.state import LIFT_CLEARANCE_M, WorldState
from binomap_core.tasks.predicates import ORIENTATION_TOLERANCE_DEG
from binomap_core.verifiers import Verdict

OBJECT = "object"
"""The argument every predicate takes: the object judged."""
OTHER = "other"
"""The argument of a relation: the other object (``on_top``: the one below; ``contains``: the one
whose contents are judged)."""
ARGUMENT_SETS: tuple[tuple[str, ...], ...] = ((OBJECT,), (OBJECT, OTHER))
"""The argument lists a predicate may take."""
CONTAINS_FRACTION = 0.7
"""Least share of the other object's contents (a pitcher's water spheres) that ``contains`` wants
inside the object [-]: the error-recovery application's success (70 % of the water in the mug)."""


@dataclass(frozen=True)
class PredicateArgs:
    """The objects a predicate judges: ``object``, and ``other`` for a relation (world labels)."""

    object: str
    other: str | None = None


Judge = Callable[[WorldState, PredicateArgs], Verdict]
"""A predicate's judgement of a world state for its arguments."""


@dataclass(frozen=True)
class Predicate:
    """A named condition on a world's state.

    Fields:
        name: the name a task file gives (``upright``, ``on_top``, ...).
        judge: ``(state, args) -> Verdict``; a failure names its outcome and evidence.
        description: one line for people.
        arguments: ``("object",)`` or, for a relation, ``("object", "other")``.
        override: replace a registration of the same name on purpose.

    Raises:
        ConfigError: an argument list other than those two.
    """

    name: str
    judge: Judge
    description: str
    arguments: tuple[str, ...] = (OBJECT,)
    override: bool = False

    def __post_init__(self) -> None:
        if self.arguments not in ARGUMENT_SETS:
            raise ConfigError(
                f"predicate '{self.name}': arguments must be ('object',) or ('object', 'other'), "
                f"got {self.arguments}",
                field="arguments",
            )

    @property
    def relation(self) -> bool:
        """Whether it takes the ``other`` object too."""
        return OTHER in self.arguments


def _upright(state: WorldState, args: PredicateArgs) -> Verdict:
    tilt = tilt_deg(state.body(args.object).pose)
    evidence = Evidence(angle_deg=tilt)
    if tilt > ORIENTATION_TOLERANCE_DEG:
        return Verdict.failed(Outcome.NOT_UPRIGHT, f"not upright ({tilt:.0f} deg)", evidence)
    return Verdict(True, f"upright ({tilt:.0f} deg)", evidence=evidence)


def _supports(names: frozenset[str]) -> str:
    return "supported by " + (", ".join(sorted(names)) or "nothing")


def _on_table(state: WorldState, args: PredicateArgs) -> Verdict:
    status = state.status(args.object)
    evidence = Evidence(message=_supports(status.supported_by))
    if not status.on_table:
        return Verdict.failed(Outcome.NOT_ON_TABLE, f"not on the table ({evidence.message})", evidence)
    return Verdict(True, "on the table", evidence=evidence)


def _at_rest(state: WorldState, args: PredicateArgs) -> Verdict:
    body = state.body(args.object)
    speed = float(np.linalg.norm(body.linear_velocity_m_s))
    spin = float(np.linalg.norm(body.angular_velocity_rad_s))
    evidence = Evidence(value=speed, limit=REST_LINEAR_M_S, message=f"{spin:.3f} rad/s")
    if body.moving:
        return Verdict.failed(
            Outcome.NOT_AT_REST, f"not at rest ({speed:.3f} m/s, {spin:.3f} rad/s)", evidence
        )
    return Verdict(True, "at rest", evidence=evidence)


def _held(state: WorldState, args: PredicateArgs) -> Verdict:
    status = state.status(args.object)
    evidence = Evidence(arms=status.touching_arms, message=_supports(status.supported_by))
    if not status.held:
        return Verdict.failed(Outcome.NOT_HELD, f"not held ({evidence.message})", evidence)
    return Verdict(True, f"held by {'+'.join(status.touching_arms)}", evidence=evidence)


def _lifted(state: WorldState, args: PredicateArgs) -> Verdict:
    status = state.status(args.object)
    evidence = Evidence(value=status.height_m, limit=LIFT_CLEARANCE_M, arms=status.touching_arms)
    if not status.lifted:
        why = "not held" if not status.held else f"{100 * status.height_m:.1f} cm up"
        return Verdict.failed(Outcome.NOT_LIFTED, f"not lifted ({why})", evidence)
    return Verdict(True, f"lifted {100 * status.height_m:.1f} cm", evidence=evidence)


def _on_top(state: WorldState, args: PredicateArgs) -> Verdict:
    if args.other is None:
        raise ConfigError("predicate 'on_top' needs the other object", field=OTHER)
    state.body(args.other)
    status = state.status(args.object)
    evidence = Evidence(message=_supports(status.supported_by))
    if args.other not in status.supported_by:
        return Verdict.failed(Outcome.NOT_ON_TOP, f"not on {args.other} ({evidence.message})", evidence)
    return Verdict(True, f"on {args.other}", evidence=evidence)


def _contains(state: WorldState, args: PredicateArgs) -> Verdict:
    if args.other is None:
        raise ConfigError("predicate 'contains' needs the other object", field=OTHER)
    share = containment(state, args.object, args.other)
    tilt = tilt_deg(state.body(args.object).pose)
    counts = f"{share.inside} of {args.other}'s {share.total} inside {args.object}"
    evidence = Evidence(value=share.fraction, limit=CONTAINS_FRACTION, angle_deg=tilt, message=counts)
    if tilt > ORIENTATION_TOLERANCE_DEG:
        return Verdict.failed(
            Outcome.NOT_UPRIGHT, f"{args.object} not upright ({tilt:.0f} deg; {counts})", evidence
        )
    if share.fraction < CONTAINS_FRACTION:
        return Verdict.failed(Outcome.NOT_CONTAINED, f"not contained ({counts})", evidence)
    return Verdict(True, f"contains {counts}", evidence=evidence)


BUILTIN_PREDICATES: tuple[Predicate, ...] = (
    Predicate(
        "upright",
        _upright,
        f"the object's up axis within {ORIENTATION_TOLERANCE_DEG:g} deg of world up "
        "(the tolerance of the task pairs' upright goal)",
    ),
    Predicate("on_table", _on_table, "held up by the table and by nothing else (an arm may touch it)"),
    Predicate(
        "at_rest",
        _at_rest,
        f"slower than {REST_LINEAR_M_S:g} m/s and {REST_ANGULAR_RAD_S:g} rad/s in the last physics step",
    ),
    Predicate("held", _held, "an arm touches it and nothing but the arms holds it up"),
    Predicate(
        "lifted",
        _lifted,
        f"held, with its bottom at least {100 * LIFT_CLEARANCE_M:g} cm above the table top",
    ),
    Predicate(
        "on_top",
        _on_top,
        "resting on the other object (the other object supports it from below)",
        arguments=(OBJECT, OTHER),
    ),
    Predicate(
        "contains",
        _contains,
        f"upright, with at least {CONTAINS_FRACTION:.0%} of the other object's contents (its companion "
        "bodies: a pitcher's water) inside its cavity, below its rim",
        arguments=(OBJECT, OTHER),
    ),
)
"""The built-in predicates (registered by :mod:`binomap_core.runtime.builtin`)."""
