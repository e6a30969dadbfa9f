"""``binomap objects``: list the object categories and their instance sets, and measure an instance."""

from __future__ import annotations

import argparse
from typing import Any

from binomap_core import plugins
from binomap_core.errors import InputError
from binomap_core.runtime.cli.common import CommandResult, add_output_options


def _list(args: argparse.Namespace) -> CommandResult:
    rows: list[dict[str, Any]] = []
    lines = []
    for reg in plugins.registry("object_category"):
        cat = reg.obj
        rows.append(
            {
                "name": cat.name,
                "description": cat.description,
                "material": cat.material,
                "parameters": list(cat.parameters),
                "yaw_defined": cat.yaw_defined,
                "yaw_symmetry": cat.yaw_symmetry,
                "instances": {k: dict(v) for k, v in cat.instances.items()},
            }
        )
        lines.append(
            f"{cat.name:<13} {len(cat.instances):>2} instances ({', '.join(cat.instances)})  {cat.description}"
        )
    return CommandResult({"categories": rows}, "\n".join(lines))


def parse_size(text: str) -> str | dict[str, float]:
    """An instance name, or ``k=v,k=v`` size parameters [m].

    Raises:
        InputError: a malformed ``k=v`` list.
    """
    if "=" not in text:
        return text
    out: dict[str, float] = {}
    for part in text.split(","):
        key, sep, value = part.partition("=")
        try:
            if not sep or not key.strip():
                raise ValueError
            out[key.strip()] = float(value)
        except ValueError:
            raise InputError(
                f"expected NAME or k=v,... size parameters, got '{part}'", field="--size"
            ) from None
    return out


def _measure(args: argparse.Namespace) -> CommandResult:
    from binomap_core.perception.measure import measure_instance

    report = measure_instance(args.category, parse_size(args.size), args.noise, args.seed, args.backend)
    data = report.as_dict()
    text = (
        f"{report.category} {report.size_name}: characteristic dimension true "
        f"{report.true.characteristic_dimension_m * 1000:.2f} mm, measured "
        f"{report.measured.characteristic_dimension_m * 1000:.2f} mm "
        f"(error {report.characteristic_dimension_error_m * 1000:+.2f} mm); centroid error "
        f"{report.centroid_error_m * 1000:.2f} mm"
    )
    return CommandResult(data, text)


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``objects`` and ``objects measure``."""
    p = sub.add_parser("objects", help="list the object categories and their instance sets")
    add_output_options(p)
    p.set_defaults(handler=_list)
    osub = p.add_subparsers(dest="objects_command", metavar="SUBCOMMAND", parser_class=type(p))
    m = osub.add_parser("measure", help="spawn an instance, render, segment and measure it")
    m.add_argument("category")
    m.add_argument(
        "--size", default="base", help="an instance name or k=v,... parameters [m] (default: base)"
    )
    m.add_argument("--noise", action="store_true", help="add realistic depth noise")
    m.add_argument("--seed", type=int, default=0, help="seed of the depth noise")
    m.add_argument("--backend", default="sim", help="perception backend (default: sim)")
    add_output_options(m)
    m.set_defaults(handler=_measure)
