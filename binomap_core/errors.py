"""The exception tree: every error binomap raises on purpose is a :class:`BinomapError`.

Subclasses carry the evidence (file, field, index, arm, residual) so that the CLI can print one
clear line and a program can react to the details.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from difflib import get_close_matches
from pathlib import Path
from typing import Any


class BinomapError(Exception):
    """Root of every binomap error. The CLI prints ``str(err)`` and exits with code 2."""


class InputError(BinomapError):
    """A file, folder or value given by the user is malformed.

    Args:
        message: what is wrong, in words.
        path: the file or folder concerned, if any.
        field: a dotted field path inside the file, e.g. ``left.quaternions``.
        index: the row / waypoint / frame index, if the fault is at one element.
        line: the 1-based line in a text file (YAML), if known.
        column: the 1-based column on that line, if known (rendered ``path:line:column``).
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | Path | None = None,
        field: str | None = None,
        index: int | None = None,
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.message = message
        self.path = None if path is None else str(path)
        self.field = field
        self.index = index
        self.line = line
        self.column = None if line is None else column
        super().__init__(self._render())

    def _render(self) -> str:
        where: list[str] = []
        if self.path is not None:
            mark = "" if self.line is None else f":{self.line}" + (f":{self.column}" if self.column else "")
            where.append(self.path + mark)
        if self.field is not None:
            where.append(f"field '{self.field}'" + (f" index {self.index}" if self.index is not None else ""))
        elif self.index is not None:
            where.append(f"index {self.index}")
        return (", ".join(where) + ": " if where else "") + self.message


class ConfigError(InputError, ValueError):
    """A configuration value is wrong: a misspelt hyperparameter key, an unknown rule name, a
    setting out of range. It is an :class:`InputError` (the CLI prints it in one line and exits
    with code 2) and a :class:`ValueError`, so that ``except ValueError`` code keeps working.

    Args:
        message: what is wrong, in words.
        field: the key or setting concerned.
        choices: the valid names, if the value had to be one of them; the message then names the
            closest one.
        value: the offending name, for the closest-match hint.
    """

    def __init__(
        self,
        message: str,
        *,
        field: str | None = None,
        choices: Iterable[str] = (),
        value: str | None = None,
        path: str | Path | None = None,
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.choices = sorted(choices)
        if self.choices:
            close = get_close_matches(value or field or "", self.choices, n=1)
            message += f" (valid: {', '.join(self.choices)})" + (
                f"; did you mean '{close[0]}'?" if close else ""
            )
        super().__init__(message, path=path, field=field, line=line, column=column)


class OutputExistsError(BinomapError):
    """An output file exists already and ``force`` was not given."""

    def __init__(self, path: str | Path) -> None:
        self.path = str(path)
        super().__init__(f"{self.path}: exists already; pass --force to overwrite it")


class UnknownPluginError(BinomapError):
    """A plugin name is not registered. The message lists what is available."""

    def __init__(self, kind: str, name: str, available: Iterable[str]) -> None:
        self.kind = kind
        self.name = name
        self.available = sorted(available)
        close = get_close_matches(name, self.available, n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        listing = ", ".join(self.available) if self.available else "none"
        super().__init__(f"unknown {kind} '{name}' (available: {listing}){hint}")


class DuplicatePluginError(BinomapError):
    """Two plugins registered the same name without ``override=True``."""

    def __init__(self, kind: str, name: str, sources: Sequence[str]) -> None:
        self.kind = kind
        self.name = name
        self.sources = list(sources)
        super().__init__(
            f"{kind} '{name}' is registered twice (by {' and '.join(self.sources)}); "
            "set override=True on the one that should win"
        )


class PluginError(BinomapError):
    """A plugin is malformed: a misspelt hook, a wrong return type."""


class UnreachablePose(BinomapError):
    """Inverse kinematics could not reach a waypoint.

    Args:
        arm: ``"left"`` or ``"right"``.
        index: the waypoint index.
        target: the 4x4 target pose in the robot world frame [m].
        position_residual_m: remaining position error [m].
        orientation_residual_rad: remaining orientation error [rad].
    """

    def __init__(
        self,
        arm: str,
        index: int,
        target: Any,
        position_residual_m: float,
        orientation_residual_rad: float,
        reason: str = "",
    ) -> None:
        self.arm = arm
        self.index = index
        self.target = target
        self.position_residual_m = position_residual_m
        self.orientation_residual_rad = orientation_residual_rad
        extra = f" ({reason})" if reason else ""
        super().__init__(
            f"{arm} arm cannot reach waypoint {index}: residual {position_residual_m * 1000:.1f} mm, "
            f"{orientation_residual_rad * 57.29577951308232:.1f} deg{extra}"
        )


class UnsafeTrajectory(BinomapError):
    """A joint trajectory failed a safety check before execution.

    Args:
        check: the name of the check, e.g. ``velocity_limit``.
        arm: the arm concerned (``left``, ``right`` or ``both``).
        time_s: the time of the first violation [s].
        value: the offending value, in the check's unit.
        limit: the bound that was exceeded, in the same unit.
    """

    def __init__(
        self, check: str, arm: str, time_s: float, value: float, limit: float, detail: str = ""
    ) -> None:
        self.check = check
        self.arm = arm
        self.time_s = time_s
        self.value = value
        self.limit = limit
        extra = f" ({detail})" if detail else ""
        super().__init__(
            f"unsafe trajectory: {check} violated by {arm} arm at t={time_s:.3f} s: "
            f"value {value:.4g} vs limit {limit:.4g}{extra}"
        )


class PerceptionError(BinomapError):
    """Perception could not produce an object: empty mask, empty cloud, no match for a query."""


class ModelMissingError(BinomapError):
    """A local model directory that a backend needs is absent."""


class SimulationError(BinomapError):
    """The physics backend could not do what was asked (a body failed to load, and so on)."""
