"""What every proposal of a task planner goes through before it is written
(:func:`plan_instruction`): a planner only proposes, binomap checks.

1. The proposal is written as the task file a person would edit (:mod:`.render`) to a temporary
   file in the task's folder and loaded with :func:`~binomap_core.runtime.compose.load_task`: the
   task schema, every step type's keys, and every name registered (skills, task pairs, predicates,
   categories, backends, generators, the scene's objects), the grasping steps' order.
2. Every object the task names must be one that perception found.
3. It is dry-run as ``binomap run --dry-run`` does (:class:`DryRunner`): every motion planned
   from the predicted state, an object no grasp reaches refused.

A proposal that fails a check goes back to the planner as a
:class:`~binomap_core.runtime.instruct.base.Critique` (the proposal and its errors), at most
``max_repairs`` times; a planner that proposes a task it proposed before ends the repairs. After
that :class:`PlanFailed` names the last errors.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields, is_dataclass
from pathlib import Path
from typing import Any

from binomap_core import plugins
from binomap_core.errors import InputError
from binomap_core.runtime.compose.keys import TaskFile
from binomap_core.runtime.compose.learning import learn_missing
from binomap_core.runtime.compose.load import load_task
from binomap_core.runtime.compose.planning import TaskPlan, plan
from binomap_core.runtime.compose.task import Condition, ObjectRef, Step, Task
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.instruct.base import Critique, PlanRequest, SceneObservation, TaskPlanner
from binomap_core.runtime.instruct.render import task_mapping, task_yaml
from binomap_core.runtime.instruct.sequence import step_sequence
from binomap_core.runtime.world import WorldLayout

DEFAULT_MAX_REPAIRS = 2
"""How many times a failed proposal goes back to the planner (``--max-repairs``)."""
PROPOSED = "the proposed task"
"""How errors name the temporary file a proposal is checked in."""

DryRun = Callable[[Task], TaskPlan]
"""A dry-run of a loaded task: its motions planned (and an object no grasp reaches refused by
raising :class:`~binomap_core.errors.InputError`)."""


@dataclass(frozen=True)
class Attempt:
    """One proposal and what its checks found.

    Fields:
        task: the proposal as the mapping a person edits.
        errors: what its checks found, one line each (empty: it passed).
        stage: the check it failed (``schema``, ``perceived``, ``dry_run``), or ``passed``.
        propose_ms: the planner's time [ms].
        check_ms: the schema, name and perception checks' time [ms].
        dry_run_s: the dry-run's time [s]; ``None`` if it was not dry-run.
    """

    task: dict[str, Any]
    errors: tuple[str, ...]
    stage: str
    propose_ms: float
    check_ms: float
    dry_run_s: float | None = None

    @property
    def passed(self) -> bool:
        """Every check passed."""
        return not self.errors

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "errors": list(self.errors),
            "stage": self.stage,
            "propose_ms": self.propose_ms,
            "check_ms": self.check_ms,
            "dry_run_s": self.dry_run_s,
        }


@dataclass(frozen=True)
class PlanResult:
    """A task that passed every check.

    Fields:
        task_file: the planner's task.
        mapping: the task as the mapping a person edits.
        text: its YAML, header comment included, as it is written.
        task: the task loaded (its path is the temporary file it was checked in, since removed).
        dry_run: the dry-run's plan, ``None`` if it was not dry-run.
        attempts: every proposal, the last one the task's.
    """

    task_file: TaskFile
    mapping: dict[str, Any]
    text: str
    task: Task
    dry_run: TaskPlan | None
    attempts: tuple[Attempt, ...]

    @property
    def sequence(self) -> tuple[str, ...]:
        """The task's motions in words (:func:`~binomap_core.runtime.instruct.sequence.step_sequence`)."""
        return step_sequence(self.task)

    @property
    def repairs(self) -> int:
        """How many repairs it took."""
        return len(self.attempts) - 1


class PlanFailed(InputError):
    """No proposal passed its checks within the repairs allowed; the message holds the last
    proposal's errors. ``attempts`` holds every proposal."""

    def __init__(self, message: str, attempts: Sequence[Attempt]) -> None:
        self.attempts = tuple(attempts)
        super().__init__(message)


class DryRunner:
    """The dry-run as ``binomap run --dry-run`` does it: the World of the task's scene built on its
    robot, every motion planned from the predicted state
    (:func:`~binomap_core.runtime.compose.planning.plan`) and an object no grasp reaches refused
    (:meth:`~binomap_core.runtime.compose.planning.TaskPlan.check_graspable`). One rollout runner
    per robot is kept until :meth:`close`."""

    def __init__(self) -> None:
        self._runners: dict[str, RolloutRunner] = {}

    def runner(self, robot: str) -> RolloutRunner:
        """The rollout runner of ``robot`` (built once)."""
        if robot not in self._runners:
            self._runners[robot] = RolloutRunner(plugins.get("robot", robot))
        return self._runners[robot]

    def __call__(self, task: Task) -> TaskPlan:
        """The plan of ``task``.

        Raises:
            InputError: a step cannot be planned, or an object no grasp reaches.
        """
        runner = self.runner(task.robot)
        world = runner.world(WorldLayout.from_scene(task.scene))
        task_plan = plan(task, world, runner)
        task_plan.check_graspable()
        return task_plan

    def close(self) -> None:
        """Close every runner."""
        for runner in self._runners.values():
            runner.close()
        self._runners.clear()

    def __enter__(self) -> DryRunner:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


def plan_instruction(
    planner: TaskPlanner,
    request: PlanRequest,
    *,
    max_repairs: int = DEFAULT_MAX_REPAIRS,
    dry_run: DryRun | None = None,
    robot: str | None = None,
    note: Callable[[str], None] | None = None,
    header: Sequence[str] = (),
    clock: Callable[[], float] = time.perf_counter,
) -> PlanResult:
    """Propose, check and repair (module docstring).

    Args:
        planner: the task planner.
        request: what it is asked.
        max_repairs: how many times a failed proposal goes back to the planner.
        dry_run: the dry-run (a :class:`DryRunner`); ``None`` checks without planning motions.
        robot: a robot overriding the task's and the scene's when it is loaded.
        note: told before a primitive the dry-run needs is learned (``binomap run`` learns
            missing primitives on first use; that takes minutes). ``None`` learns none: a missing
            primitive is then an error of the proposal.
        header: comment lines written above the task.
        clock: the wall clock [s].

    Raises:
        PlanRefused: the planner refused the instruction.
        PlanFailed: no proposal passed within ``max_repairs`` repairs.
        ConfigError: ``max_repairs`` is negative, or a planner option is wrong.
    """
    if max_repairs < 0:
        raise InputError(f"max_repairs must be 0 or more, got {max_repairs}", field="--max-repairs")
    step_types = request.catalog.steps.names()
    attempts: list[Attempt] = []
    critiques: list[Critique] = []
    for _ in range(max_repairs + 1):
        tic = clock()
        task_file = planner.propose(request, tuple(critiques))
        propose_ms = 1e3 * (clock() - tic)
        mapping = task_mapping(task_file, step_types)
        text = task_yaml(mapping, header)
        if any(a.task == mapping for a in attempts):
            last = attempts[-1].errors
            raise PlanFailed(
                f"{_failed(attempts)} (the planner proposed the same task again): {'; '.join(last)}", attempts
            )
        checked = _checked(request, text, robot, dry_run, note, clock)
        attempt = Attempt(
            mapping, checked.errors, checked.stage, propose_ms, checked.check_ms, checked.dry_run_s
        )
        attempts.append(attempt)
        if attempt.passed:
            assert checked.task is not None
            return PlanResult(task_file, mapping, text, checked.task, checked.plan, tuple(attempts))
        critiques.append(Critique(mapping, attempt.errors))
    raise PlanFailed(f"{_failed(attempts)}: {'; '.join(attempts[-1].errors)}", attempts)


def _failed(attempts: Sequence[Attempt]) -> str:
    n = len(attempts)
    return f"no task passed its checks after {n} proposal{'s' if n != 1 else ''}"


@dataclass(frozen=True)
class _Checked:
    errors: tuple[str, ...]
    stage: str
    check_ms: float
    dry_run_s: float | None = None
    task: Task | None = None
    plan: TaskPlan | None = None


def _checked(
    request: PlanRequest,
    text: str,
    robot: str | None,
    dry_run: DryRun | None,
    note: Callable[[str], None] | None,
    clock: Callable[[], float],
) -> _Checked:
    """The checks of one proposal's text, in a temporary file in the task's folder."""
    request.task_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile(
        "w", dir=request.task_dir, prefix=".plan-", suffix=".yaml", encoding="utf-8", delete=False
    ) as handle:
        handle.write(text)
    path = Path(handle.name)
    try:
        tic = clock()
        try:
            task = load_task(path, robot=robot, require_primitives=False)
        except InputError as exc:
            return _Checked((_said(exc, path),), "schema", 1e3 * (clock() - tic))
        missing = unperceived(task, request.observation)
        check_ms = 1e3 * (clock() - tic)
        if missing:
            return _Checked(tuple(missing), "perceived", check_ms)
        if dry_run is None:
            return _Checked((), "passed", check_ms, task=task)
        tic = clock()
        try:
            if task.missing_primitives and note is not None:
                learn_missing(task, note)
                task = load_task(path, robot=robot)
            elif task.missing_primitives:
                first = task.missing_primitives[0]
                return _Checked((f"primitive {first} is not learned yet",), "dry_run", check_ms)
            task_plan = dry_run(task)
        except InputError as exc:
            return _Checked((_said(exc, path),), "dry_run", check_ms, clock() - tic)
        dry_run_s = clock() - tic
        problems = tuple(p.replace(str(path), PROPOSED) for p in task_plan.problems())
        if problems:
            return _Checked(problems, "dry_run", check_ms, dry_run_s, task, task_plan)
        return _Checked((), "passed", check_ms, dry_run_s, task, task_plan)
    finally:
        path.unlink(missing_ok=True)


def _said(exc: InputError, path: Path) -> str:
    """An error of the temporary file, naming the proposed task instead of the file."""
    return " ".join(str(exc).replace(str(path), PROPOSED).split())


def _refs(step: Step) -> list[ObjectRef]:
    """Every object reference of a step: its arguments' and its conditions'."""
    args = step.args
    refs: list[ObjectRef] = []
    if is_dataclass(args) and not isinstance(args, type):
        refs += [v for f in fields(args) if isinstance(v := getattr(args, f.name), ObjectRef)]
    for condition in (*step.pre, *step.post, *([args] if isinstance(args, Condition) else [])):
        refs += [condition.object, *([condition.other] if condition.other is not None else [])]
    return refs


def unperceived(task: Task, observation: SceneObservation) -> list[str]:
    """One line for each scene object a step of ``task`` names that perception did not find."""
    seen = {o.task_name for o in observation.objects}
    out: list[str] = []
    for step in task.walk():
        for ref in _refs(step):
            if ref.variable is None and ref.text not in seen:
                listed = ", ".join(sorted(seen)) or "nothing"
                out.append(
                    f"step '{step.id}' names '{ref.text}', which perception ({observation.backend}) did not "
                    f"find (found: {listed})"
                )
    return list(dict.fromkeys(out))
