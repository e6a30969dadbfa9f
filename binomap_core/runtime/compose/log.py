"""The JSONL event log of a task run (``binomap run --record run.jsonl``) and its summary table.

The first line is the header: ``kind: task_record``, ``schema_version``, the task, robot, seed,
whether recovery was on, and every object's initial pose. Then one line per event as it happens
(``step_start``, ``step_end`` with the step's attempts, outcome, evidence, recovery, timings and
every object's pose after it, ``replan``), each flushed at once so that a killed run keeps what it
did, and last an ``end`` line with the task's success and wall time. ``binomap report`` reads it
back (:func:`read_log`) and prints :func:`summary_table` again.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import TracebackType
from typing import IO, Any, Literal

from pydantic import ValidationError

from binomap_core.errors import InputError, OutputExistsError
from binomap_core.models.base import FrozenModel
from binomap_core.runtime.compose.closed_loop import Event
from binomap_core.runtime.compose.record import Record, in_event_order
from binomap_core.runtime.compose.text import text_table
from binomap_core.runtime.evaluate.store import record_line

LOG_KIND = "task_record"
LOG_SCHEMA_VERSION = 1


class LogHeader(FrozenModel):
    """The first line of a task record."""

    kind: Literal["task_record"]
    schema_version: Literal[1]
    task: str
    robot: str
    seed: int | None
    recovery: bool
    initial_poses: dict[str, dict[str, list[float]]]


class LogEvent(FrozenModel):
    """A line after the header: the ``event`` and its ``data``."""

    event: Literal["step_start", "step_end", "replan", "end"]
    data: dict[str, Any]


class StepSummary(FrozenModel):
    """What the summary table shows of a ``step_end`` event (its other keys are kept in the log)."""

    model_config = FrozenModel.model_config | {"extra": "ignore"}

    step: str
    type: str
    success: bool
    outcome: str
    reason: str
    recovery: str | None
    attempts: list[dict[str, Any]]
    wall_s: float


class LogWriter:
    """Writes the task record of a run of ``task`` on ``robot`` to ``path`` as the run goes: a run's
    listener (its ``start`` event writes the header), then :meth:`end` with the record.

    Raises:
        OutputExistsError: ``path`` exists and ``force`` is not set.
    """

    def __init__(
        self, path: Path, task: str, robot: str, seed: int | None, recovery: bool, *, force: bool = False
    ) -> None:
        if path.exists() and not force:
            raise OutputExistsError(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._meta = {"task": task, "robot": robot, "seed": seed, "recovery": recovery}
        self._file: IO[str] = path.open("w", encoding="utf-8")

    def __call__(self, event: Event) -> None:
        """Write ``event``: the header for ``start``, else an event line."""
        if event.kind == "start":
            header = LogHeader.model_validate(
                {"kind": LOG_KIND, "schema_version": LOG_SCHEMA_VERSION, **self._meta, **event.data}
            )
            self._write(header.model_dump())
        else:
            self._write({"event": event.kind, "data": event.data})

    def end(self, record: Record) -> None:
        """Append the ``end`` line."""
        self._write({"event": "end", "data": {"success": record.success, "wall_s": record.wall_s}})

    def _write(self, data: dict[str, Any]) -> None:
        self._file.write(record_line(data))
        self._file.flush()

    def close(self) -> None:
        """Close the file (what was written stays)."""
        self._file.close()

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


class TaskLog(FrozenModel):
    """A task record read back: its header, its steps' summaries (``step_end`` events, in order)
    and its success (``None`` if the run did not reach its ``end`` line)."""

    header: LogHeader
    steps: list[StepSummary]
    success: bool | None
    wall_s: float | None


def _parse(path: Path, number: int, line: str) -> Any:
    try:
        return json.loads(line)
    except ValueError as exc:
        raise InputError(f"not a JSON line ({exc.args[0]})", path=path, line=number) from None


def _model(model: type[FrozenModel], data: Any, path: Path, number: int) -> Any:
    if not isinstance(data, dict):
        raise InputError(f"expected a JSON object, got {type(data).__name__}", path=path, line=number)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or None
        raise InputError(first["msg"], path=path, line=number, field=where) from None


def read_log(path: Path) -> TaskLog:
    """Read the task record at ``path``.

    Raises:
        InputError: the file is missing, not a task record of this schema version, or a line is
            not a valid event (named by its line number).
    """
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the task record: {exc}", path=path) from None
    lines = text.splitlines()
    if not lines:
        raise InputError("empty file: not a task record", path=path)
    first = _parse(path, 1, lines[0])
    if isinstance(first, dict) and first.get("kind") != LOG_KIND:
        raise InputError(f"kind must be '{LOG_KIND}', got {first.get('kind')!r}", path=path, line=1)
    header: LogHeader = _model(LogHeader, first, path, 1)
    steps: list[StepSummary] = []
    success: bool | None = None
    wall_s: float | None = None
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        event: LogEvent = _model(LogEvent, _parse(path, number, line), path, number)
        if success is not None:
            raise InputError("an event after the 'end' line", path=path, line=number)
        if event.event == "step_end":
            steps.append(_model(StepSummary, event.data, path, number))
        elif event.event == "end":
            ok, wall = event.data.get("success"), event.data.get("wall_s")
            if not isinstance(ok, bool) or not isinstance(wall, int | float) or isinstance(wall, bool):
                raise InputError(
                    "the 'end' line needs 'success' (bool) and 'wall_s' (s)", path=path, line=number
                )
            success, wall_s = ok, float(wall)
    return TaskLog(header=header, steps=steps, success=success, wall_s=wall_s)


def summary_table(log: TaskLog) -> str:
    """The run as a text table: step, type, outcome, attempts (rungs), recovery, wall time; then the
    task's verdict."""
    rows = [("step", "type", "outcome", "attempts", "recovery", "wall [s]")]
    for s in log.steps:
        rungs = "+".join(str(a.get("rung", "?")) for a in s.attempts)
        rows.append(
            (s.step, s.type, s.outcome, f"{len(s.attempts)} ({rungs})", s.recovery or "-", f"{s.wall_s:.1f}")
        )
    lines = text_table(rows)
    h = log.header
    verdict = {None: "did not finish", True: "succeeded", False: "FAILED"}[log.success]
    wall = "" if log.wall_s is None else f" in {log.wall_s:.1f} s"
    recovery = "recovery on" if h.recovery else "recovery off"
    lines.append(f"{h.task} on {h.robot} ({recovery}): {verdict}{wall}")
    failed = [s for s in log.steps if not s.success]
    lines.extend(f"step '{s.step}': {s.reason}" for s in failed)
    return "\n".join(lines)


def record_log(record: Record, seed: int | None) -> TaskLog:
    """The :class:`TaskLog` a run's record gives, as :func:`read_log` would read it back."""
    header = LogHeader(
        kind=LOG_KIND,
        schema_version=LOG_SCHEMA_VERSION,
        task=record.task,
        robot=record.robot,
        seed=seed,
        recovery=record.recovery,
        initial_poses={n: p.to_dict() for n, p in record.initial_poses.items()},
    )
    steps = [StepSummary.model_validate(s.to_dict()) for s in in_event_order(record.steps)]
    return TaskLog(header=header, steps=steps, success=record.success, wall_s=record.wall_s)
