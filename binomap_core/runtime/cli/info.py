"""Subcommands about the install and files: ``plugins``, ``schema``, ``validate``, ``doctor``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from binomap_core import files, plugins
from binomap_core.models import BimanualPrimitive
from binomap_core.runtime import doctor
from binomap_core.runtime.cli.common import CommandResult, add_output_options, primitive_skill
from binomap_core.runtime.compose import Task
from binomap_core.skill import Skill


def skill_rules(skill: Skill) -> dict[str, Any]:
    """A skill's rules (``contact_rule``, ``size_rule``, ``height_rule``, ``depth_rule``) and its
    task pairs, each with its object category and the rules it gets: the skill's, unless the pair's
    hyperparameters name others (a pair that is not registered has ``None`` for both)."""
    pairs = plugins.registry("task_pair")
    served: list[dict[str, Any]] = []
    for name in skill.task_pairs:
        pair = pairs.get(name) if name in pairs else None
        served.append(
            {
                "name": name,
                "object": None if pair is None else pair.category,
                "rules": None if pair is None else skill.rule_names(pair.hyperparameter_overrides()),
            }
        )
    return {"rules": skill.rule_names(), "task_pairs": served}


def _plugins(args: argparse.Namespace) -> CommandResult:
    rows: list[dict[str, Any]] = []
    for kind in plugins.KINDS:
        for reg in plugins.registry(kind):
            row = {"kind": kind, "name": reg.name, "plugin": reg.plugin, "distribution": reg.distribution}
            rows.append({**row, **skill_rules(reg.obj)} if kind == "skill" else row)
    width = max((len(r["kind"]) for r in rows), default=4)
    text = (
        "\n".join(f"{r['kind']:<{width}}  {r['name']:<24} {r['distribution']}" for r in rows) or "no plugins"
    )
    return CommandResult({"plugins": rows}, text)


def _schema(args: argparse.Namespace) -> CommandResult:
    schema = files.json_schema(args.kind)
    return CommandResult(schema, json.dumps(schema, indent=2))


def _validate(args: argparse.Namespace) -> CommandResult:
    result = files.validate_path(args.path)
    if isinstance(result.obj, BimanualPrimitive):
        primitive_skill(result.obj, Path(result.path))
    data: dict[str, Any] = {"path": result.path, "kind": result.kind, "valid": True}
    text = f"{result.path}: valid {result.kind}"
    if isinstance(result.obj, Task):
        missing = [str(p) for p in result.obj.missing_primitives]
        data["missing_primitives"] = missing
        if missing:
            text += f" (primitives not learned yet: {', '.join(missing)})"
    return CommandResult(data, text)


def _doctor(args: argparse.Namespace) -> CommandResult:
    checks = doctor.run_checks()
    lines = []
    for c in checks:
        mark = "ok  " if c.ok else ("FAIL" if c.required else "miss")
        lines.append(
            f"[{mark}] {c.name}: {c.detail}" + (f"\n       fix: {c.fix}" if not c.ok and c.fix else "")
        )
    healthy = all(c.ok for c in checks if c.required)
    lines.append(
        "everything required is in place"
        if healthy
        else "some required parts are missing: see the fixes above"
    )
    return CommandResult(
        {"ok": healthy, "checks": doctor.as_dicts(checks)}, "\n".join(lines), exit_code=0 if healthy else 1
    )


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``plugins``, ``schema``, ``validate`` and ``doctor``."""
    p = sub.add_parser(
        "plugins",
        help="list every registered plugin by kind, name and distribution (--json: each skill's rules and pairs)",
    )
    add_output_options(p)
    p.set_defaults(handler=_plugins)

    p = sub.add_parser("schema", help="print the JSON Schema of a file type")
    p.add_argument("kind", help=f"one of: {', '.join(sorted(files.FILE_KINDS))}")
    add_output_options(p)
    p.set_defaults(handler=_schema)

    p = sub.add_parser(
        "validate",
        help="validate any binomap file or demo folder (a primitive's hyperparameters against its skill; "
        "a task's scene, names and includes, listing primitives not learned yet)",
    )
    p.add_argument("path")
    add_output_options(p)
    p.set_defaults(handler=_validate)

    p = sub.add_parser("doctor", help="check the install and say what to fix")
    add_output_options(p)
    p.set_defaults(handler=_doctor)
