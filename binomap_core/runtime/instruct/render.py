"""A task file as a person writes it: a header comment, the file's keys in their usual order, each
step's type key first (after its ``id``), conditions and table points on one line each, as the
hand-written examples in ``examples/tasks/`` are."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import yaml

from binomap_core.runtime.compose.keys import TaskFile

NESTED_STEPS = ("steps", "sequence", "fallback", "on_failure")
"""Keys whose value is a list of steps."""
FLOW_LISTS = ("pre", "post")
"""Keys whose value is a list of conditions, each written on one line."""


class _Dumper(yaml.SafeDumper):
    """PyYAML's safe dumper, with list items indented under their key."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:
        super().increase_indent(flow, False)


class _Flow(dict[str, Any]):
    """A mapping written on one line."""


class _FlowList(list[Any]):
    """A list written on one line."""


def _represent_str(dumper: yaml.SafeDumper, value: str) -> yaml.Node:
    style = '"' if value.startswith("{") else None
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=style)


_Dumper.add_representer(_Flow, lambda d, v: d.represent_mapping("tag:yaml.org,2002:map", v, flow_style=True))
_Dumper.add_representer(
    _FlowList, lambda d, v: d.represent_sequence("tag:yaml.org,2002:seq", v, flow_style=True)
)
_Dumper.add_representer(str, _represent_str)


def task_mapping(task: TaskFile, step_types: Iterable[str]) -> dict[str, Any]:
    """The task as the mapping a person edits: ``kind``, ``schema_version``, ``name``, ``scene``,
    ``robot`` (if set), ``steps``; each step with its ``id`` and type key (one of ``step_types``)
    first."""
    types = frozenset(step_types)
    data = task.model_dump(mode="json", exclude_none=True)
    return {k: [_ordered(s, types) for s in v] if k == "steps" else v for k, v in data.items()}


def _ordered(step: Mapping[str, Any], types: frozenset[str]) -> dict[str, Any]:
    first = [k for k in ("id", *(k for k in step if k in types)) if k in step]
    out: dict[str, Any] = {}
    for key in [*first, *(k for k in step if k not in first)]:
        value = step[key]
        if key in NESTED_STEPS and isinstance(value, list):
            value = [_ordered(s, types) if isinstance(s, Mapping) else s for s in value]
        out[key] = value
    return out


def _styled(value: Any, key: str | None = None) -> Any:
    """``value`` with conditions and numeric pairs marked to be written on one line."""
    if isinstance(value, Mapping):
        return {k: _styled(v, k) for k, v in value.items()}
    if isinstance(value, list):
        if key in FLOW_LISTS:
            return [_Flow(c) if isinstance(c, Mapping) else c for c in value]
        if value and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
            return _FlowList(value)
        return [_styled(v) for v in value]
    return value


def task_yaml(mapping: Mapping[str, Any], header: Sequence[str] = ()) -> str:
    """The YAML text of a task mapping (:func:`task_mapping`), after ``header`` lines as
    comments."""
    comments = "".join(f"# {line}\n" if line else "#\n" for line in header)
    body = yaml.dump(_styled(mapping), Dumper=_Dumper, sort_keys=False, allow_unicode=True, width=100)
    return comments + body
