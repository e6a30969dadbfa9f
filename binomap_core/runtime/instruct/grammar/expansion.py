"""Expansion: actions into the composer's steps, with the preconditions they need inserted.

The expansion follows each object's predicted state (as perceived, then as each step leaves it)
and inserts what an action needs first:

- a skill acts on the object's category and state through a registered task pair; a verb's own
  skills are tried first (``flip``: pivoting), then, for a verb that sets objects upright, any skill
  that sets this category upright from this state (``flip the basket``: wrapping). An object that
  is upright already is skipped; an instruction with nothing left to do is refused;
- a grasp, and so a lift, a place, a stack or a pour, needs its object upright: the skill that
  sets it upright from its state is inserted (``grasp the basket`` of an inverted basket becomes
  wrap, then grasp), and the arms go home first when they last acted on another object;
- a place needs an open container the object fits into; a stack sets each object into the next
  larger one, largest at the bottom (each grasped, lifted, placed onto and released, as
  ``examples/tasks/rearrangement.yaml`` does), every one upright first;
- a pour needs a container holding water and an upright open container to pour into: the
  container is grasped from the side facing the other, lifted, poured, put back where it stood and
  released (``examples/tasks/error_recovery.yaml``).

Every step carries the settings of the hand-written examples: a skill is retried twice and must
leave an object upright, a grasp is retried once, a stack's lift is 12 cm, a pour's 5 cm, a pick-up
lifts 10 cm and holds 2 s.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any

from binomap_core.runtime.instruct.base import ObservedObject, PlanRefused, PlanRequest, Refusal
from binomap_core.runtime.instruct.grammar import facts
from binomap_core.runtime.instruct.grammar.clauses import Action
from binomap_core.runtime.instruct.grammar.lexicon import Intent, Lexicon
from binomap_core.tasks.model import TaskPair

SKILL_RETRY = 2
"""Retries of a skill step (the examples')."""
GRASP_RETRY = 1
"""Retries of a grasp step (the examples')."""
STACK_LIFT_M = 0.12
"""How far a stacked object is lifted before it is carried [m] (rearrangement.yaml)."""
POUR_LIFT_M = 0.05
"""How far a container is lifted before it pours [m] (error_recovery.yaml)."""
PICK_LIFT_M = 0.10
"""How far a picked-up object is lifted [m] (pre_grasping.yaml)."""
PICK_HOLD_S = 2.0
"""How long a picked-up object is held up [s] (pre_grasping.yaml)."""
XY_DECIMALS = 3
"""Decimals of a place's table point [m]: millimetres."""


def plural(word: str) -> str:
    """The plural of a category name (``bowl`` -> ``bowls``, ``box`` -> ``boxes``)."""
    return word + ("es" if word.endswith(("s", "x", "ch", "sh")) else "s")


@dataclass
class _Object:
    """An object's predicted state."""

    seen: ObservedObject
    state: str
    held: bool = False
    lifted: bool = False

    @property
    def name(self) -> str:
        return self.seen.task_name

    @property
    def label(self) -> str:
        category = self.seen.category.replace("_", " ")
        return f"the {category}" if self.name == self.seen.category else self.name


@dataclass
class Expansion:
    """The steps of a task, built action by action (module docstring).

    Args:
        request: what the planner was asked.
        lexicon: the catalogue's lexicon.
        bimanual: objects to grasp with both arms whatever the instruction says (a repair).
    """

    request: PlanRequest
    lexicon: Lexicon
    bimanual: frozenset[str] = frozenset()
    steps: list[dict[str, Any]] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    _objects: dict[str, _Object] = field(default_factory=dict)
    _last: tuple[str, str] | None = None
    _bound: set[str] = field(default_factory=set)

    def __post_init__(self) -> None:
        self._objects = {o.name: _Object(o, o.state) for o in self.request.observation.objects}

    def run(self, actions: Sequence[Action]) -> list[dict[str, Any]]:
        """The steps of ``actions`` in order.

        Raises:
            PlanRefused: an action no skill or step can do, or nothing left to do.
        """
        handlers = {
            Intent.SKILL: self.skill,
            Intent.GRASP: self.grasp,
            Intent.PICK_UP: self.pick_up,
            Intent.PLACE: self.place,
            Intent.PLACE_BACK: self.place_back,
            Intent.STACK: self.stack,
            Intent.POUR: self.pour,
            Intent.FILL: self.fill,
            Intent.RELEASE: self.release,
            Intent.HOME: self.home,
        }
        for action in actions:
            if not action.objects and action.intent not in {Intent.HOME, Intent.FILL, Intent.POUR}:
                raise PlanRefused(
                    f"'{action.text}' names no object to {action.verb.text}", kind=Refusal.AMBIGUOUS
                )
            handlers[action.intent](action)
        if not self.steps:
            raise PlanRefused(f"nothing to do: {'; '.join(self.skipped) or 'no step'}")
        return self.steps

    # ------------------------------------------------------------------ skills
    def skill(self, action: Action) -> None:
        """A skill on each object, by its category and state; ``perceive`` and ``for_each`` for all
        of a category given the same pair."""
        chosen = [(self._objects[o.name], self._pair(action, self._objects[o.name])) for o in action.objects]
        todo: list[tuple[_Object, TaskPair]] = [(obj, pair) for obj, pair in chosen if pair is not None]
        for obj, _ in todo:
            if obj.held:
                raise PlanRefused(f"{obj.label} is held: release it before '{action.text}'")
        names = {obj.name for obj, _ in todo}
        pairs = {pair.name for _, pair in todo}
        same_kind = [o for o in self.request.observation.objects if o.category == action.objects[0].category]
        if (
            action.universal
            and len(todo) > 1
            and len(todo) == len(chosen)
            and len(pairs) == 1
            and names == {o.task_name for o in same_kind}
        ):
            self._for_each(todo[0][1], [obj for obj, _ in todo])
            return
        for obj, pair in todo:
            self._run_skill(obj, pair)

    def _pair(self, action: Action, obj: _Object) -> TaskPair | None:
        """The task pair ``action``'s verb runs on ``obj``; ``None`` (noted in :attr:`skipped`) for
        an object that is upright already.

        Raises:
            PlanRefused: no registered skill does what the verb says to an object of its category
                and state.
        """
        skills = action.verb.skills
        pairs = [e.obj for e in self.request.catalog.task_pairs]
        category = obj.seen.category
        exact = [
            p for p in pairs if p.skill in skills and p.category == category and p.initial_state == obj.state
        ]
        if exact:
            return exact[0]
        served = [p for p in pairs if p.skill in skills and p.category == category]
        own = any(self.lexicon.own.get(s) == action.verb.head for s in skills)
        uprights = any(facts.sets_upright(p) for p in pairs if p.skill in skills) and not own
        if obj.state == "upright" and (all(facts.sets_upright(p) for p in served) and (served or uprights)):
            self.skipped.append(f"{obj.label} is upright already")
            return None
        if served:
            states = ", ".join(sorted({p.initial_state for p in served}))
            raise PlanRefused(
                f"'{action.verb.text}' ({', '.join(skills)}) acts on a {category} that is {states}, but "
                f"{obj.label} is {obj.state}"
            )
        if uprights:
            found = facts.upright_pairs(self.request.catalog, category, obj.state)
            if found:
                return found[0]
            raise PlanRefused(f"no registered skill sets a {obj.state} {category} upright ({obj.label})")
        served_by = sorted({p.category for p in pairs if p.skill in skills})
        raise PlanRefused(
            f"'{action.verb.text}' ({', '.join(skills)}) has no task pair for a {category} ({obj.label}; "
            f"it serves: {', '.join(served_by) or 'nothing'})"
        )

    def _skill_step(self, pair: TaskPair, target: str) -> dict[str, Any]:
        step: dict[str, Any] = {
            "skill": pair.skill,
            "object": target,
            "primitive": self.request.primitive(pair.name),
            "retry": SKILL_RETRY,
        }
        if facts.sets_upright(pair):
            step["post"] = [{"predicate": "upright", "object": target}]
        return step

    def _run_skill(self, obj: _Object, pair: TaskPair) -> None:
        self.steps.append(self._skill_step(pair, obj.name))
        self._after_skill(obj, pair)

    def _after_skill(self, obj: _Object, pair: TaskPair) -> None:
        if facts.sets_upright(pair):
            obj.state = "upright"
        self._last = ("skill", obj.name)

    def _for_each(self, pair: TaskPair, objects: Sequence[_Object]) -> None:
        """``perceive`` every object of the category as a list, then the skill ``for_each``."""
        category = objects[0].seen.category
        many = self._binding(plural(category))
        one = self._binding(category)
        perceive: dict[str, Any] = {
            "perceive": f"the {objects[0].state} {plural(category.replace('_', ' '))}"
        }
        if self.request.observation.backend != "sim":
            perceive["backend"] = self.request.observation.backend
        perceive |= {"category": category, "as": many, "all": True}
        self.steps.append(perceive)
        self.steps.append({"for_each": many, "as": one, "steps": [self._skill_step(pair, f"{{{one}}}")]})
        for obj in objects:
            self._after_skill(obj, pair)

    def _binding(self, word: str) -> str:
        name, k = word, 2
        while name in self._bound or name in self._objects:
            name, k = f"{word}_{k}", k + 1
        self._bound.add(name)
        return name

    def upright(self, obj: _Object, why: str) -> None:
        """Insert the skill that sets ``obj`` upright, if it is not.

        Raises:
            PlanRefused: no registered skill does, or it is held.
        """
        if obj.state == "upright":
            return
        if obj.held:
            raise PlanRefused(f"{obj.label} is {obj.state} and held: {why}")
        found = facts.upright_pairs(self.request.catalog, obj.seen.category, obj.state)
        if not found:
            raise PlanRefused(
                f"{obj.label} is {obj.state}; {why}, and no registered skill sets a {obj.state} "
                f"{obj.seen.category} upright"
            )
        self._run_skill(obj, found[0])

    # ------------------------------------------------------------------ grasping
    def _one(self, action: Action, what: str) -> _Object:
        if len(action.objects) != 1:
            names = ", ".join(o.name for o in action.objects)
            raise PlanRefused(f"'{action.text}': {what} one object at a time, not {names}")
        return self._objects[action.objects[0].name]

    def _home_if_elsewhere(self, obj: _Object) -> None:
        """``move: home`` before a grasp when the arms last acted on another object or let one go."""
        if self._last is not None and (self._last[0] == "release" or self._last[1] != obj.name):
            self.home()

    def home(self, action: Action | None = None) -> None:
        """``move: home``."""
        self.steps.append({"move": "home"})
        self._last = None

    def _grasp(
        self, obj: _Object, arms: str | None, approach: str | None = None, facing: _Object | None = None
    ) -> None:
        """A grasp of ``obj`` (upright first), unless it is held."""
        if obj.held:
            return
        self.upright(obj, "a grasp needs it upright")
        self._home_if_elsewhere(obj)
        step: dict[str, Any] = {"grasp": obj.name}
        if obj.name in self.bimanual:
            arms = "both"
        if arms is not None:
            step["arms"] = arms
        if approach == "side":
            step["approach"] = approach
        if facing is not None:
            step["facing"] = facing.name
        force = facts.grasp_force_n(obj.seen, self.request.catalog)
        if force is not None:
            step["force_n"] = force
        step["retry"] = GRASP_RETRY
        self.steps.append(step)
        obj.held, obj.lifted = True, False
        self._last = ("hold", obj.name)

    def _lift(self, obj: _Object, height_m: float, hold_s: float = 0.0, judged: bool = False) -> None:
        if obj.lifted:
            return
        step: dict[str, Any] = {"lift": obj.name, "height_m": height_m}
        if hold_s > 0.0:
            step["hold_s"] = hold_s
        if judged:
            step["post"] = [{"predicate": "lifted", "object": obj.name}]
        self.steps.append(step)
        obj.lifted = True

    def _release(self, obj: _Object, post: dict[str, Any] | None = None) -> None:
        step: dict[str, Any] = {"release": obj.name}
        if post is not None:
            step["post"] = [post]
        self.steps.append(step)
        obj.held = obj.lifted = False
        self._last = ("release", obj.name)

    def grasp(self, action: Action) -> None:
        """A grasp, the object set upright first."""
        self._grasp(self._one(action, "a grasp takes"), action.arms, action.approach)

    def pick_up(self, action: Action) -> None:
        """A grasp and a lift, judged by ``lifted``."""
        obj = self._one(action, "a pick-up takes")
        self._grasp(obj, action.arms, action.approach)
        self._lift(
            obj, action.height_m or PICK_LIFT_M, PICK_HOLD_S if action.hold_s is None else action.hold_s, True
        )

    def place(self, action: Action) -> None:
        """An object set into another (grasped, lifted, placed onto, released); several, or into
        each other, are stacked."""
        if action.reciprocal or len(action.objects) > 1:
            self.stack(action)
            return
        if len(action.target) != 1:
            raise PlanRefused(f"'{action.text}' names no one place to put {action.objects[0].name}")
        obj, below = self._objects[action.objects[0].name], self._objects[action.target[0].name]
        self._check_fits(obj, below)
        if not obj.held:
            self.upright(obj, "a grasp needs it upright")
        self.upright(below, "it must stand to be put into")
        self._carry_onto(obj, below, action.arms)

    def _check_fits(self, upper: _Object, lower: _Object) -> None:
        if upper.name == lower.name:
            raise PlanRefused(f"{upper.label} cannot be put into itself")
        if lower.held:
            raise PlanRefused(f"{lower.label} is held: nothing can be put into it")
        if facts.opening_m(lower.seen) is None:
            raise PlanRefused(f"{lower.label} is not an open container: nothing can be set into it")
        if not facts.fits_into(upper.seen, lower.seen):
            opening = facts.opening_m(lower.seen) or 0.0
            raise PlanRefused(
                f"{upper.label} ({100 * upper.seen.width_m:.1f} cm across) does not fit into {lower.label} "
                f"(its opening is {100 * opening:.1f} cm across)"
            )

    def _carry_onto(self, obj: _Object, below: _Object, arms: str | None) -> None:
        self._grasp(obj, arms)
        self._lift(obj, STACK_LIFT_M)
        self.steps.append({"place": obj.name, "onto": below.name})
        self._release(obj, {"predicate": "on_top", "object": obj.name, "other": below.name})

    def place_back(self, action: Action) -> None:
        """A held object set down where it stood, and released."""
        obj = self._one(action, "a place takes")
        if not obj.held:
            raise PlanRefused(f"{obj.label} is not held: there is nothing to put down")
        self._put_back(obj)

    def _put_back(self, obj: _Object) -> None:
        x, y = (round(v, XY_DECIMALS) for v in obj.seen.position_xy_m)
        self.steps.append({"place": obj.name, "at_xy_m": [x, y]})
        self._release(obj)

    def release(self, action: Action) -> None:
        """Let go of a held object."""
        obj = self._one(action, "a release lets go of")
        if not obj.held:
            raise PlanRefused(f"{obj.label} is not held: there is nothing to let go of")
        self._release(obj)

    def stack(self, action: Action) -> None:
        """Each object set into the next larger one, largest at the bottom (or onto the target
        first), every one upright first; then the arms go home and the bottom one is checked."""
        objects = [self._objects[o.name] for o in action.objects]
        base = [self._objects[o.name] for o in action.target]
        if len(base) > 1:
            raise PlanRefused(f"'{action.text}' names more than one object to stack onto")
        objects = [o for o in objects if o not in base]
        ranked = sorted(objects, key=lambda o: o.seen.width_m, reverse=action.order > 0)
        tower = base + ranked
        if len(tower) < 2:
            raise PlanRefused(f"'{action.text}': a stack needs two objects or more")
        for lower, upper in pairwise(tower):
            self._check_fits(upper, lower)
        for obj in [*objects, *base]:
            self.upright(obj, "a stack needs it upright")
        for lower, upper in pairwise(tower):
            self._carry_onto(upper, lower, action.arms)
        self.home()
        self.steps.append({"check": "upright", "object": tower[0].name})

    # ------------------------------------------------------------------ pouring
    def pour(self, action: Action) -> None:
        """A container of water poured into another one: grasped from the side facing it, lifted,
        poured, put back where it stood and released."""
        sources = action.source or action.objects
        if len(sources) != 1:
            raise PlanRefused(f"'{action.text}' names no one container to pour from")
        if len(action.target) != 1:
            raise PlanRefused(f"'{action.text}' names no one container to pour into ('into the mug')")
        self._pour(self._objects[sources[0].name], self._objects[action.target[0].name], action.arms)

    def fill(self, action: Action) -> None:
        """``fill X (from Y | with water)``: a pour into X from Y, or from the one container that
        holds water."""
        if len(action.objects) != 1:
            raise PlanRefused(f"'{action.text}' names no one container to fill")
        into = self._objects[action.objects[0].name]
        sources = [o for o in action.source if o.name != into.name] or [
            o for o in self.request.observation.objects if facts.holds_liquid(o) and o.name != into.seen.name
        ]
        if len(sources) != 1:
            held = ", ".join(o.name for o in sources) or "nothing"
            raise PlanRefused(f"'{action.text}': say what to fill {into.name} from (water is in: {held})")
        self._pour(self._objects[sources[0].name], into, action.arms)

    def _pour(self, source: _Object, into: _Object, arms: str | None) -> None:
        if source.name == into.name:
            raise PlanRefused(f"{source.label} cannot be poured into itself")
        if not facts.holds_liquid(source.seen):
            raise PlanRefused(f"{source.label} holds nothing to pour")
        if source.state != "upright":
            raise PlanRefused(f"{source.label} is {source.state}: what it held has spilled")
        if facts.opening_m(into.seen) is None:
            raise PlanRefused(f"{into.label} is not an open container: nothing can be poured into it")
        if into.held:
            raise PlanRefused(f"{into.label} is held: nothing can be poured into it")
        self.upright(into, "it must stand to be poured into")
        self._grasp(source, arms, "side", into)
        self._lift(source, POUR_LIFT_M)
        self.steps.append(
            {
                "pour": source.name,
                "into": into.name,
                "post": [{"predicate": "contains", "object": into.name, "other": source.name}],
            }
        )
        self._put_back(source)
