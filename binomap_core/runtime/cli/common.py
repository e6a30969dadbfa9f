"""What every subcommand shares: the result type, --json / --out handling and progress."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from binomap_core.errors import ConfigError
from binomap_core.io import load_model, write_json
from binomap_core.models import BimanualPrimitive
from binomap_core.models.primitive import HyperValue

if TYPE_CHECKING:
    from binomap_core.skill.base import Skill

T = TypeVar("T")


@dataclass
class CommandResult:
    """What a subcommand returns.

    Fields:
        data: the machine-readable result (printed by ``--json``, written by ``--out``).
        text: the human-readable summary printed otherwise.
        write_out: writes the result file for ``--out`` (default: ``data`` as JSON).
        exit_code: 0 on success; 1 when the command ran but its check failed.
    """

    data: dict[str, Any]
    text: str = ""
    write_out: Callable[[Path, bool], None] | None = None
    exit_code: int = 0
    files: list[str] = field(default_factory=list)


Handler = Callable[[argparse.Namespace], CommandResult]


def key_values(pairs: list[str], flag: str) -> dict[str, str]:
    """``KEY=VALUE`` pairs given with ``flag`` (``--planner-option``, ``--hyper``) as a mapping.

    Raises:
        ConfigError: a pair without ``=`` or with an empty key, or a key given twice.
    """
    options: dict[str, str] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"expected KEY=VALUE, got '{pair}'", field=flag)
        if key.strip() in options:
            raise ConfigError(f"'{key.strip()}' is given twice", field=flag)
        options[key.strip()] = value
    return options


def hyper_values(pairs: list[str], flag: str = "--hyper") -> dict[str, HyperValue]:
    """``KEY=VALUE`` hyperparameter overrides (:func:`key_values`), each VALUE read as JSON
    (``true``, ``0.004``, ``8``) and kept as text when it is not a JSON scalar (a rule's name).

    Raises:
        ConfigError: what :func:`key_values` raises.
    """
    out: dict[str, HyperValue] = {}
    for key, text in key_values(pairs, flag).items():
        try:
            value = json.loads(text)
        except ValueError:
            value = text
        out[key] = value if isinstance(value, bool | int | float | str) else text
    return out


def add_output_options(
    parser: argparse.ArgumentParser, out_help: str = "write the result to this file"
) -> None:
    """Add the shared ``--json``, ``--out`` and ``--force`` options."""
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON on stdout")
    parser.add_argument("--out", type=Path, help=out_help)
    parser.add_argument("--force", action="store_true", help="overwrite an existing output file")


def add_pair_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--skill``, ``--object`` (together they name a task pair) and ``--robot``."""
    parser.add_argument("--skill", required=True, help="skill name (poking, pivoting, pushing, wrapping)")
    parser.add_argument("--object", required=True, help="object category of the task pair")
    parser.add_argument("--robot", default="dual_panda", help="robot embodiment (default: dual_panda)")


def emit(result: CommandResult, args: argparse.Namespace) -> int:
    """Write ``--out``, then print JSON or text; return the exit code."""
    out: Path | None = getattr(args, "out", None)
    if out is not None:
        force = bool(getattr(args, "force", False))
        if result.write_out is not None:
            result.write_out(out, force)
        else:
            write_json(out, result.data, force=force)
    if getattr(args, "json", False):
        sys.stdout.write(json.dumps(result.data, indent=2, allow_nan=False, default=str) + "\n")
    elif result.text:
        sys.stdout.write(result.text.rstrip("\n") + "\n")
    return result.exit_code


def progress(
    items: Iterable[T],
    total: int | None = None,
    desc: str = "",
    postfix: Callable[[T], str] | None = None,
) -> Iterator[T]:
    """Iterate with a progress bar on stderr (hidden when stderr is not a terminal): the count, the
    rate and the ETA, and after each item the text ``postfix(item)`` gives (a running figure)."""
    from tqdm import tqdm

    bar = tqdm(items, total=total, desc=desc, file=sys.stderr, disable=not sys.stderr.isatty(), leave=False)
    for item in bar:
        if postfix is not None:
            bar.set_postfix_str(postfix(item), refresh=False)
        yield item


def primitive_skill(primitive: BimanualPrimitive, path: Path, skill: str | None = None) -> Skill:
    """The registered skill whose rules apply to the primitive read from ``path`` (``skill``, by
    default the primitive's own), once it has checked the primitive's hyperparameters.

    Raises:
        UnknownPluginError: no such skill.
        ConfigError: a hyperparameter of the primitive is not one of the skill's (the message names
            the file, the key and the closest valid one) or has the wrong type.
    """
    from binomap_core import plugins

    found: Skill = plugins.get("skill", skill or primitive.skill)
    try:
        found.hyperparameter_values(primitive.hyperparameters)
    except ConfigError as err:
        raise ConfigError(err.message, path=path, field=f"hyperparameters.{err.field}") from None
    return found


def load_primitive(path: Path, skill: str | None = None) -> tuple[BimanualPrimitive, Skill]:
    """The primitive file at ``path`` and the skill whose rules apply (:func:`primitive_skill`).

    Raises:
        InputError: the file is missing or malformed.
        UnknownPluginError, ConfigError: see :func:`primitive_skill`.
    """
    primitive = load_model(BimanualPrimitive, path)
    return primitive, primitive_skill(primitive, path, skill)
