"""``binomap objects``: list the object categories, their instance sets and size ranges; draw held-out
sizes; measure an instance."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from binomap_core import plugins
from binomap_core.errors import InputError
from binomap_core.runtime.cli.common import CommandResult, add_output_options

if TYPE_CHECKING:
    from binomap_core.objects import ObjectCategory


def _mm(value_m: float) -> str:
    return f"{1000 * value_m:.1f}".rstrip("0").rstrip(".")


def _ranges_text(cat: ObjectCategory) -> str:
    return ", ".join(f"{k} {_mm(r.lo)}-{_mm(r.hi)}" for k, r in cat.size_ranges.items()) + " mm"


def _size_text(size: dict[str, float]) -> str:
    return ", ".join(f"{k} {_mm(v)}" for k, v in size.items()) + " mm"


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
                "size_ranges": {k: {"lo_m": r.lo, "hi_m": r.hi} for k, r in cat.size_ranges.items()},
            }
        )
        lines.append(
            f"{cat.name:<13} {len(cat.instances):>2} instances ({', '.join(cat.instances)})  {cat.description}"
        )
        lines.append(f"{'':<13}    ranges: {_ranges_text(cat)}")
    return CommandResult({"categories": rows}, "\n".join(lines))


def _held_out(args: argparse.Namespace) -> CommandResult:
    from binomap_core.objects import get_category, held_out_sizes, nearest_instance

    cat = get_category(args.category)
    sizes = held_out_sizes(cat, args.n, args.seed, args.min_distance)
    rows = []
    lines = [f"{cat.name} held-out sizes (seed {args.seed}, ranges: {_ranges_text(cat)})"]
    for resolved in sizes:
        nearest = nearest_instance(cat, resolved.size)
        rows.append(
            {
                "name": resolved.name,
                "size": resolved.size,
                "nearest_instance": nearest.name,
                "distance": nearest.distance,
            }
        )
        lines.append(
            f"  {resolved.name}: {_size_text(resolved.size)}  "
            f"(nearest instance {nearest.name}, distance {nearest.distance:.2f})"
        )
    data = {"category": cat.name, "seed": args.seed, "min_distance": args.min_distance, "sizes": rows}
    return CommandResult(data, "\n".join(lines))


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
    """Add ``objects``, ``objects held-out`` and ``objects measure``."""
    from binomap_core.objects.held_out import HELD_OUT_MIN_DISTANCE

    p = sub.add_parser("objects", help="list the object categories, their instance sets and size ranges")
    add_output_options(p)
    p.set_defaults(handler=_list)
    osub = p.add_subparsers(dest="objects_command", metavar="SUBCOMMAND", parser_class=type(p))
    h = osub.add_parser("held-out", help="draw sizes from a category's ranges, away from its named instances")
    h.add_argument("category")
    h.add_argument("--n", type=int, default=3, help="how many sizes (default 3)")
    h.add_argument("--seed", type=int, default=0, help="seed of the draw (default 0)")
    h.add_argument(
        "--min-distance",
        type=float,
        default=HELD_OUT_MIN_DISTANCE,
        help="least distance from every named instance, each parameter in widths of its range "
        f"(default {HELD_OUT_MIN_DISTANCE:g})",
    )
    add_output_options(h)
    h.set_defaults(handler=_held_out)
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
