"""A task file as read: its YAML node tree, which gives every key and value its line and column,
and the errors located in it.

Every error names ``file:line:column``, the key (as a path, ``steps[2].retry``), what was expected
and, for an unknown name, the closest registered one. The YAML is read with PyYAML's safe loader
(no object construction from tags; ``SECURITY.md``).
"""

from __future__ import annotations

import types
import typing
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from binomap_core.errors import ConfigError, InputError
from binomap_core.io import read_yaml, yaml_mark
from binomap_core.runtime.compose.keys import TaskFile
from binomap_core.runtime.compose.task import Location

M = TypeVar("M", bound=BaseModel)

Loc = tuple[str | int, ...]
"""A path to a key or item in a file: ``("steps", 2, "retry")``."""

SHOWN_CHARS = 40
"""How much of an offending value an error shows [characters]."""


def key_path(loc: Sequence[str | int]) -> str:
    """``("steps", 2, "retry")`` -> ``steps[2].retry``."""
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


@dataclass(frozen=True)
class SourceFile:
    """A YAML file's node tree, for locating errors in it.

    Fields:
        path: the file.
        node: its document's root node (``None`` for a file that is not YAML, whose errors name
            no line).
        included_from: the ``include`` that brought it into the task, if any (errors say so).
    """

    path: Path
    node: yaml.Node | None
    included_from: Location | None = None

    def location(self, loc: Loc, *, key: bool = False) -> Location:
        """Where the node at ``loc`` starts (its deepest existing ancestor's start if it is missing;
        with ``key``, its key's start)."""
        line, column = yaml_mark(self.node, loc, key=key) or (1, 1)
        return Location(str(self.path), line, column)

    def error(
        self,
        loc: Loc,
        message: str,
        *,
        at: Loc | None = None,
        key: bool = False,
        choices: Iterable[str] = (),
        value: str | None = None,
    ) -> ConfigError:
        """An error about the key or item at ``loc``, marked at ``at`` (default ``loc``; with
        ``key``, at the key rather than its value); ``choices`` and ``value`` give "did you mean"."""
        where = None if self.node is None else self.location(loc if at is None else at, key=key)
        return self.error_at(where, message, field=key_path(loc) or None, choices=choices, value=value)

    def error_at(
        self,
        where: Location | None,
        message: str,
        *,
        field: str | None = None,
        choices: Iterable[str] = (),
        value: str | None = None,
    ) -> ConfigError:
        """An error marked at ``where`` (no line if ``None``) about ``field``."""
        if self.included_from is not None:
            message += f" (in a task included from {self.included_from})"
        return ConfigError(
            message,
            field=field,
            choices=choices,
            value=value,
            path=self.path,
            line=None if where is None else where.line,
            column=None if where is None else where.column,
        )

    def validate(self, model: type[M], data: Any, loc: Loc = ()) -> M:
        """``data`` (the mapping at ``loc``) validated as ``model``; the first failure becomes one
        located error.

        Raises:
            ConfigError: an unknown or missing key, or a value of the wrong type or range.
        """
        try:
            return model.model_validate(data)
        except ValidationError as exc:
            raise self._validation_error(exc, model, loc) from None
        except RecursionError:
            raise self.error(loc, "nested too deeply") from None

    def _validation_error(self, exc: ValidationError, model: type[BaseModel], loc: Loc) -> ConfigError:
        err = exc.errors()[0]
        sub: Loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and _internal(p)))
        full = (*loc, *sub)
        if err["type"] == "extra_forbidden" and sub:
            name = str(sub[-1])
            return self.error(
                full, f"unknown key '{name}'", key=True, choices=model_keys(model, sub[:-1]), value=name
            )
        if err["type"] == "missing" and sub:
            return self.error(full, f"missing key '{sub[-1]}'", at=full[:-1])
        if err["type"] == "value_error":
            return self.error(full, str(err["msg"]).removeprefix("Value error, "))
        if err["type"] in ("too_short", "too_long"):
            bound = (err.get("ctx") or {}).get("min_length" if err["type"] == "too_short" else "max_length")
            most = "least" if err["type"] == "too_short" else "most"
            return self.error(full, f"expected at {most} {bound} item(s), got {len(err.get('input') or ())}")
        message = str(err["msg"]).replace("Input should be ", "expected ", 1)
        return self.error(full, f"{message} (got {shown(err.get('input'))}){_quote_hint(err)}")


def _internal(part: str) -> bool:
    """A part of pydantic's error location that names a validator or a dict's key, not a key."""
    return part.startswith("function-") or part == "[key]"


def shown(value: Any) -> str:
    """A short rendering of an offending value."""
    text = repr(value)
    return text if len(text) <= SHOWN_CHARS else text[: SHOWN_CHARS - 3] + "..."


def _quote_hint(err: Any) -> str:
    value = err.get("input")
    if err["type"] == "string_type" and isinstance(value, dict) and len(value) == 1:
        (name, inner), *_ = value.items()
        if inner is None:
            return f'; a bound name must be quoted: "{{{name}}}"'
    return ""


def model_keys(model: type[BaseModel], loc: Loc = ()) -> list[str]:
    """The keys the mapping at ``loc`` inside ``model`` accepts (``[]`` if ``loc`` leads to no model)."""
    current: type[BaseModel] | None = model
    for part in loc:
        if isinstance(part, int) or current is None:
            continue
        field = next((f for n, f in current.model_fields.items() if (f.alias or n) == part), None)
        current = None if field is None else _model_in(field.annotation)
    return [] if current is None else [f.alias or n for n, f in current.model_fields.items()]


def _model_in(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and not isinstance(annotation, types.GenericAlias):
        return annotation if issubclass(annotation, BaseModel) else None
    for arg in typing.get_args(annotation):
        found = _model_in(arg)
        if found is not None:
            return found
    return None


def read_task_file(path: Path, included_from: Location | None = None) -> tuple[SourceFile, TaskFile]:
    """Read and validate the task file at ``path`` (its keys, not yet its steps' keys).

    Raises:
        InputError: the file is missing, unreadable, not YAML, or not a task file; the message names
            the file, the line and column, and the key.
    """
    try:
        data, node = read_yaml(path)
    except InputError as exc:
        if included_from is None:
            raise
        raise InputError(
            f"{exc.message} (in a task included from {included_from})",
            path=exc.path,
            line=exc.line,
            column=exc.column,
        ) from None
    source = SourceFile(path, node, included_from)
    if not isinstance(node, yaml.MappingNode) or not isinstance(data, dict):
        raise source.error((), f"expected a mapping of task keys (kind: task, ...), got {shown(data)}")
    _check_unique_keys(source, node)
    for name in ("kind", "schema_version"):
        if name not in data:
            expected = getattr(TaskFile, name.upper())
            raise source.error((name,), f"missing key '{name}' (expected {expected!r})", at=())
    return source, source.validate(TaskFile, data)


def _check_unique_keys(source: SourceFile, root: yaml.Node) -> None:
    """A key written twice in one mapping is an error (PyYAML keeps the last silently)."""
    seen: set[int] = set()
    stack: list[tuple[yaml.Node, Loc]] = [(root, ())]
    while stack:
        node, loc = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, yaml.MappingNode):
            first: dict[str, yaml.Node] = {}
            for k, v in node.value:
                name = k.value if isinstance(k, yaml.ScalarNode) else None
                if isinstance(name, str):
                    if name in first:
                        where = Location(str(source.path), k.start_mark.line + 1, k.start_mark.column + 1)
                        raise source.error_at(
                            where,
                            f"key '{name}' is written twice in one mapping (first on line "
                            f"{first[name].start_mark.line + 1})",
                            field=key_path((*loc, name)),
                        )
                    first[name] = k
                stack.append((v, (*loc, name if isinstance(name, str) else "?")))
        elif isinstance(node, yaml.SequenceNode):
            stack += [(item, (*loc, i)) for i, item in enumerate(node.value)]
