"""The run directory of an evaluation: its arguments, every finished trial and their wall times.

``DIR/run.json`` records the arguments that decide the results (a rerun with other ones is refused
unless forced) and the machine. ``DIR/trials.jsonl`` gets one JSON line per finished trial, written
and fsynced at once, so that a kill loses only the trials in flight; ``DIR/timings.csv`` gets its
wall time, kept apart so that the trial records, and the tables built from them, are the same on
every rerun. A torn last line (a kill mid-write) is detected, dropped and reported on reopening.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from binomap_core.errors import InputError
from binomap_core.io import write_json

RUN_FILE = "run.json"
TRIALS_FILE = "trials.jsonl"
TIMINGS_FILE = "timings.csv"
RUN_KIND = "evaluation_run"
RUN_SCHEMA_VERSION = 1


def record_line(record: Mapping[str, Any]) -> str:
    """The JSONL line of a record: sorted keys, no NaN, so that equal records give equal bytes."""
    return json.dumps(record, sort_keys=True, allow_nan=False, separators=(",", ":")) + "\n"


def _append(path: Path, line: str) -> None:
    with path.open("a", encoding="utf-8") as handle:
        handle.write(line)
        handle.flush()
        os.fsync(handle.fileno())


class RunStore:
    """The run directory ``folder`` of one evaluation with the result-deciding ``arguments``.

    Opening it creates the folder and ``run.json``, or checks that an existing ``run.json`` holds
    the same arguments; ``force`` starts over instead (the trials and timings are removed; learned
    primitives and workspaces, which depend on neither the trial count nor the suite, are kept).

    Raises:
        InputError: the folder holds a run with other arguments (and ``force`` is false), or its
            trials file is corrupt before its last line.
    """

    def __init__(
        self,
        folder: Path,
        arguments: Mapping[str, Any],
        environment: Mapping[str, Any],
        force: bool = False,
    ) -> None:
        self.folder = folder
        self.arguments = dict(arguments)
        run = folder / RUN_FILE
        if run.is_file() and not force:
            stored = json.loads(run.read_text(encoding="utf-8")).get("arguments")
            if stored != self.arguments:
                diff = ", ".join(
                    f"{k}: {stored.get(k) if isinstance(stored, dict) else None!r} here, {v!r} now"
                    for k, v in self.arguments.items()
                    if not isinstance(stored, dict) or stored.get(k) != v
                )
                raise InputError(
                    f"{folder} holds a run with other arguments ({diff}): rerun with the same "
                    "arguments to resume, or give --force to start over",
                    path=run,
                )
        else:
            folder.mkdir(parents=True, exist_ok=True)
            for name in (TRIALS_FILE, TIMINGS_FILE):
                (folder / name).unlink(missing_ok=True)
            write_json(
                run,
                {
                    "kind": RUN_KIND,
                    "schema_version": RUN_SCHEMA_VERSION,
                    "arguments": self.arguments,
                    "environment": dict(environment),
                },
                force=True,
            )
        self.trials_path = folder / TRIALS_FILE
        self.timings_path = folder / TIMINGS_FILE
        self.dropped_torn_line = False
        self.records: dict[str, dict[str, Any]] = self._load()

    def _load(self) -> dict[str, dict[str, Any]]:
        if not self.trials_path.is_file():
            return {}
        raw = self.trials_path.read_bytes()
        lines = raw.split(b"\n")
        records: dict[str, dict[str, Any]] = {}
        good = 0
        for number, line in enumerate(lines, start=1):
            if not line:
                continue
            last = number == len(lines)
            try:
                record = json.loads(line)
                key = record["key"]
            except (ValueError, KeyError, TypeError):
                if last:
                    self._drop_torn(good, number)
                    break
                raise InputError(
                    "a trial record is not valid JSON", path=self.trials_path, line=number
                ) from None
            if last:
                # a complete record without its newline: the kill came between the two writes
                self._drop_torn(good, number)
                break
            records[key] = record
            good += len(line) + 1
        return records

    def _drop_torn(self, good_bytes: int, line: int) -> None:
        with self.trials_path.open("r+b") as handle:
            handle.truncate(good_bytes)
        self.dropped_torn_line = True
        sys.stderr.write(f"{self.trials_path}:{line}: dropped a torn last line (its trial runs again)\n")

    def add(self, key: str, record: Mapping[str, Any], wall_s: float) -> None:
        """Append one finished trial and its wall time [s]."""
        _append(self.trials_path, record_line(record))
        if not self.timings_path.exists():
            _append(self.timings_path, "key,wall_s\n")
        _append(self.timings_path, f"{key},{wall_s:.3f}\n")
        self.records[key] = dict(record)
