"""The ``grammar`` task planner: a deterministic semantic parser over the catalogue, no model.

An instruction is tokenized (:mod:`.lexicon`), cut into clauses and ordered (:mod:`.sequencing`),
each clause read into an action whose noun phrases are resolved against the perceived objects
(:mod:`.clauses`, :mod:`.phrases`), and the actions expanded into the composer's steps with the
preconditions they need (:mod:`.expansion`).
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from binomap_core.errors import ConfigError
from binomap_core.runtime.compose.keys import TaskFile
from binomap_core.runtime.instruct.base import Critique, PlanRefused, PlanRequest, Refusal, TaskPlanner
from binomap_core.runtime.instruct.grammar.clauses import Action, read_clause
from binomap_core.runtime.instruct.grammar.expansion import Expansion
from binomap_core.runtime.instruct.grammar.lexicon import Lexicon, VerbEntry, tokenize
from binomap_core.runtime.instruct.grammar.phrases import Discourse
from binomap_core.runtime.instruct.grammar.sequencing import execution_order, split_clauses
from binomap_core.scenes.model import load_scene

NAME_CHARS = 48
"""The longest task name made from an instruction [characters]."""
NO_GRASP = re.compile(r"\(grasp (\S+)\): no grasp")
"""A dry-run error of a grasp no candidate of which could be planned (``TaskPlan.check_graspable``)."""


def task_name(instruction: str) -> str:
    """A task name from the instruction's words: ``flip-all-the-bowls-and-stack-them``."""
    words = re.findall(r"[a-z0-9]+", instruction.lower()) or ["task"]
    name = words[0][:NAME_CHARS]
    for word in words[1:]:
        if len(name) + 1 + len(word) > NAME_CHARS:
            break
        name += "-" + word
    return name


def read_actions(request: PlanRequest, lexicon: Lexicon) -> list[Action]:
    """The instruction's actions in the order they run.

    Raises:
        PlanRefused: an unknown verb, a phrase naming nothing perceived or several objects where
            it means one.
    """
    objects = request.observation.objects
    words = tokenize(request.instruction, [o.name for o in objects])
    clauses = split_clauses(words, lexicon)
    if not clauses:
        raise PlanRefused("the instruction says nothing to do", kind=Refusal.UNKNOWN_VERB)
    discourse = Discourse()
    written: list[Action] = []
    previous: VerbEntry | None = None
    for clause in clauses:
        action = read_clause(clause.words, lexicon, objects, discourse, previous)
        written.append(action)
        previous = action.verb
    return [written[i] for i in execution_order(clauses)]


def bimanual_repairs(critiques: Sequence[Critique]) -> frozenset[str]:
    """The objects whose grasp no candidate could reach in an earlier proposal: the repair grasps
    them with both arms, each on an opposite wall or rim."""
    return frozenset(m.group(1) for c in critiques for e in c.errors for m in NO_GRASP.finditer(e))


class GrammarPlanner(TaskPlanner):
    """The default planner: the instruction parsed over the catalogue (module docstring). It takes
    no options. On a critique that names a grasp no candidate could reach, it grasps that object
    with both arms; other critiques it cannot act on, and it proposes the same task again (the
    repairs then end)."""

    name = "grammar"
    description = "a deterministic semantic parser over the catalogue (no model)"

    def propose(self, request: PlanRequest, critiques: Sequence[Critique] = ()) -> TaskFile:
        """The task of ``request.instruction`` (module docstring).

        Raises:
            ConfigError: a planner option (the grammar takes none).
            PlanRefused: the instruction cannot become a task, with the reason.
        """
        if request.options:
            key = next(iter(request.options))
            raise ConfigError(f"the grammar planner takes no option '{key}'", field="--planner-option")
        lexicon = Lexicon.build(request.catalog)
        try:
            actions = read_actions(request, lexicon)
            steps = Expansion(request, lexicon, bimanual_repairs(critiques)).run(actions)
        except PlanRefused as exc:
            raise PlanRefused(f"cannot plan '{request.instruction}': {exc.message}", kind=exc.kind) from None
        observed = request.observation
        robot = None if load_scene(observed.scene_path).robot == observed.robot else observed.robot
        return TaskFile(
            name=task_name(request.instruction), scene=request.scene, robot=robot, steps=tuple(steps)
        )
