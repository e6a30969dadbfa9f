"""Primitives learned on a task's first run: each primitive file a task names that does not exist
yet is learned, from the seed-0 synthetic demonstration of its task pair on the task's robot, into
that file (``out/primitives/ROBOT/PAIR.json`` in the examples)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from binomap_core import plugins
from binomap_core.io import save_model
from binomap_core.runtime.benchmark.learning import learn_for_bench
from binomap_core.runtime.compose.steps.skill import SkillRun
from binomap_core.runtime.compose.task import Task
from binomap_core.tasks.model import TaskPair

LEARN_SEED = 0
"""Seed of the synthetic demonstration (and of its verification) a missing primitive is learned from."""


def learn_missing(task: Task, note: Callable[[str], None]) -> tuple[Path, ...]:
    """Learn every primitive of ``task`` not learned yet (:attr:`Task.missing_primitives`, from a
    task loaded with ``require_primitives=False``) and write each to its file; ``note`` is told
    before each one. Learning one takes minutes: the contact adjustment runs in simulation.

    Returns:
        The files written, in the order the task first names them.
    """
    runs = {s.args.primitive: s.args for s in task.walk() if isinstance(s.args, SkillRun)}
    for path in task.missing_primitives:
        run = runs[path]
        pair: TaskPair = plugins.get("task_pair", run.pair)
        note(
            f"learning the {pair.name} primitive on {task.robot} from the seed-{LEARN_SEED} synthetic "
            f"demonstration into {path} (first use; this takes minutes)"
        )
        path.parent.mkdir(parents=True, exist_ok=True)
        save_model(learn_for_bench(pair.skill, pair.category, task.robot, LEARN_SEED), path)
    return task.missing_primitives
