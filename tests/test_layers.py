"""The layers contract (pyproject's ``[tool.importlinter]``, run by ``make lint``) covers every module,
and the old import paths of moved public names still work, with a warning."""

from __future__ import annotations

import importlib
import pkgutil
import sys
import tomllib
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _layers() -> list[str]:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    (contract,) = [c for c in config["contracts"] if c["type"] == "layers"]
    return [m.strip() for layer in contract["layers"] for m in layer.replace("|", ":").split(":")]


def _modules() -> list[str]:
    out = []
    for root in ("binomap_core", "binomap_skills", "binomap_planners", "binomap_adapters"):
        package = importlib.import_module(root)
        out.append(root)
        out += [m.name for m in pkgutil.walk_packages(package.__path__, prefix=root + ".")]
    return out


def test_every_module_is_in_a_layer() -> None:
    layers = _layers()
    orphans = [
        m
        for m in _modules()
        if m != "binomap_core" and not any(m == layer or m.startswith(layer + ".") for layer in layers)
    ]
    assert not orphans, f"modules outside every layer of the contract: {orphans}"


def test_no_planner_imports_an_adapter() -> None:
    for path in (ROOT / "planners" / "binomap_planners").rglob("*.py"):
        assert "binomap_adapters" not in path.read_text(), path


@pytest.mark.parametrize(
    ("old", "new", "names"),
    [
        ("binomap_adapters.base", "binomap_core.robot.description", ("ArmSpec", "RobotAdapter")),
        ("binomap_adapters.frames", "binomap_core.robot.frames", ("TaskFrameMapping", "invert")),
        ("binomap_skills.base", "binomap_core.skill.base", ("Skill",)),
    ],
)
def test_moved_public_names_keep_their_old_path_with_a_warning(
    old: str, new: str, names: tuple[str, ...]
) -> None:
    sys.modules.pop(old, None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        shim = importlib.import_module(old)
    assert any(issubclass(w.category, DeprecationWarning) and new in str(w.message) for w in caught)
    target = importlib.import_module(new)
    for name in names:
        assert getattr(shim, name) is getattr(target, name)
