"""pytest plugin: ``pytest --binomap-robot NAME`` runs the conformance suite against robot NAME.

Registered under the ``pytest11`` entry point; without ``--binomap-robot`` it does nothing.
"""

from __future__ import annotations

from pathlib import Path

import pytest

SUITE = Path(__file__).with_name("suite.py")
"""The conformance test module (inside the package, so any adapter package can run it)."""

OPTION = "--binomap-robot"


def pytest_addoption(parser: pytest.Parser) -> None:
    """Add ``--binomap-robot NAME`` (repeatable)."""
    group = parser.getgroup("binomap", "binomap robot-adapter conformance")
    group.addoption(
        OPTION,
        action="append",
        default=[],
        metavar="NAME",
        help="run the binomap conformance suite against this registered robot (repeatable)",
    )


def pytest_configure(config: pytest.Config) -> None:
    """Add the suite to the collected paths when a robot is named."""
    if config.getoption("binomap_robot") and str(SUITE) not in config.args:
        config.args.append(str(SUITE))


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """Parametrise the suite's ``robot_name`` over every ``--binomap-robot``."""
    if "robot_name" in metafunc.fixturenames:
        names = metafunc.config.getoption("binomap_robot")
        metafunc.parametrize("robot_name", names, scope="session")
