"""Entry point of the ``binomap`` console script.

Each subcommand lives in a module listed in :data:`COMMAND_MODULES`; the module's
``add_parsers(subparsers)`` adds its parsers and sets ``handler`` on each.

:mod:`binomap_core.sensing.bullet` is imported before anything else, so that PyBullet's import
banner never reaches the terminal: in this process, and in the worker processes of ``--workers``
(multiprocessing's spawn re-imports the main module, and so this one, before a worker's task).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import traceback
from collections.abc import Sequence

import binomap_core.sensing.bullet  # noqa: F401  (first: imports PyBullet silently)
from binomap_core import __version__
from binomap_core.errors import BinomapError
from binomap_core.runtime.cli.common import emit
from binomap_core.runtime.cli.streams import native_stdout_to_stderr

COMMAND_MODULES: dict[str, tuple[str, ...]] = {
    "binomap_core.runtime.cli.info": ("plugins", "schema", "validate", "doctor"),
    "binomap_core.runtime.cli.robot_cmds": ("robots", "conformance", "export-trajectory"),
    "binomap_core.runtime.cli.learn_cmds": ("extract", "import-trajectory", "refine", "learn"),
    "binomap_core.runtime.cli.demo_cmd": ("demo",),
    "binomap_core.runtime.cli.objects_cmd": ("objects",),
    "binomap_core.runtime.cli.adapt_cmd": ("adapt", "show"),
    "binomap_core.runtime.cli.nominal_cmd": ("nominal",),
    "binomap_core.runtime.cli.execute_cmd": ("execute",),
    "binomap_core.runtime.cli.run_cmd": ("run", "report"),
    "binomap_core.runtime.cli.plan_cmd": ("plan",),
    "binomap_core.runtime.cli.bench_cmd": ("bench",),
    "binomap_core.runtime.cli.workspace_cmd": ("workspace",),
    "binomap_core.runtime.cli.evaluate_cmd": ("evaluate",),
}
"""Modules that contribute subcommands, in help order, with the top-level commands each adds (a
test keeps the two in step): a command line naming one imports only its module, so that ``binomap
run`` does not pay for the imports of ``learn`` or ``evaluate``."""

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """argparse with exit code 2 and one line for usage errors (its default is the same code)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"binomap: error: {message} (see '{self.prog} --help')\n")


def _modules_for(argv: Sequence[str] | None) -> list[str]:
    """The modules whose parsers ``argv`` needs: the one adding its command, or all of them (for
    ``--help``, no command or an unknown one, so that argparse lists or suggests them all)."""
    command = next((a for a in (sys.argv[1:] if argv is None else argv) if not a.startswith("-")), None)
    owners = [m for m, commands in COMMAND_MODULES.items() if command in commands]
    return owners or list(COMMAND_MODULES)


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The ``binomap`` parser: with ``argv``'s subcommand only when it names one (its other
    commands' modules are not imported), else with every subcommand."""
    parser = _Parser(prog="binomap", description="Bimanual non-prehensile manipulation primitives (BiNoMaP).")
    parser.add_argument("--version", action="version", version=f"binomap {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the full traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for modname in _modules_for(argv):
        importlib.import_module(modname).add_parsers(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 1 a check failed, 2 an error)."""
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if getattr(args, "handler", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        with native_stdout_to_stderr():
            result = args.handler(args)
        return emit(result, args)
    except BinomapError as exc:
        if args.debug:
            traceback.print_exc()
        sys.stderr.write(f"binomap: error: {exc}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:
        sys.stderr.write("binomap: interrupted\n")
        return 130


if __name__ == "__main__":
    sys.exit(main())
