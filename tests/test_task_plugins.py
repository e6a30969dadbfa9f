"""Step types and predicates are plugins: a third-party plugin adds a step type and a predicate
through the composer's hooks, and a task that uses them loads (and fails without the plugin)."""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
from pydantic import Field

from binomap_core import plugins
from binomap_core.errors import InputError, PluginError
from binomap_core.plugins import hookimpl
from binomap_core.runtime.compose import (
    Predicate,
    Resolved,
    StepContext,
    StepKeys,
    StepType,
    load_task,
    task_json_schema,
)
from binomap_core.scenes.predicates import tilt_deg
from binomap_core.verifiers import Verdict
from tests.conftest import REPO

TASK = """kind: task
schema_version: 1
name: settle-then-check
scene: two_bowls.yaml
steps:
  - wait: 1.5
    until: bowl_b
  - check: lying
    object: bowl_a
"""


class WaitKeys(StepKeys):
    """``wait: SECONDS``, optionally ``until`` an object is at rest."""

    wait: float = Field(gt=0.0)
    until: str | None = None


@dataclass(frozen=True)
class Wait:
    seconds: float
    until: str | None


class WaitStep(StepType[WaitKeys]):
    name = "wait"
    model = WaitKeys

    def resolve(self, keys: WaitKeys, ctx: StepContext) -> Resolved[Wait]:
        until = None if keys.until is None else ctx.object("until", keys.until).text
        return Resolved(Wait(keys.wait, until))


def _lying(state: Any, args: Any) -> Verdict:
    return Verdict(abs(tilt_deg(state.body(args.object).pose) - 90.0) < 20.0)


PLUGIN = SimpleNamespace(
    binomap_composer_steps=hookimpl(lambda: [WaitStep()]),
    binomap_composer_predicates=hookimpl(lambda: [Predicate("lying", _lying, "on its side")]),
)
for _name in ("binomap_composer_steps", "binomap_composer_predicates"):
    getattr(PLUGIN, _name).__name__ = _name


@pytest.fixture
def task(tmp_path: Path) -> Path:
    shutil.copy(REPO / "examples" / "tasks" / "two_bowls.yaml", tmp_path)
    path = tmp_path / "t.yaml"
    path.write_text(TASK)
    return path


def test_a_third_party_step_type_and_predicate_load_a_task(task: Path) -> None:
    pm = plugins.build_plugin_manager((PLUGIN,), load_entry_points=False)
    loaded = load_task(task, plugins=pm)
    wait, check = loaded.steps
    assert wait.type == "wait" and wait.args == Wait(1.5, "bowl_b") and wait.id == "steps[0]"
    assert check.args.predicate == "lying"
    schema = task_json_schema(pm)
    assert {"$ref": "#/$defs/WaitKeys"} in schema["$defs"]["TaskStep"]["anyOf"]


def test_without_the_plugin_the_step_type_is_unknown(task: Path) -> None:
    with pytest.raises(InputError, match="unknown step type 'wait'") as info:
        load_task(task, plugins=plugins.build_plugin_manager(load_entry_points=False))
    assert f"{task}:6:5" in str(info.value)


def test_a_plugin_step_type_is_checked_like_a_builtin(task: Path) -> None:
    pm = plugins.build_plugin_manager((PLUGIN,), load_entry_points=False)
    task.write_text(TASK.replace("until: bowl_b", "until: bowl_z"))
    with pytest.raises(InputError, match=r"unknown object 'bowl_z'.*did you mean") as info:
        load_task(task, plugins=pm)
    assert f"{task}:7:12" in str(info.value)
    task.write_text(TASK.replace("wait: 1.5", "wait: -1"))
    with pytest.raises(InputError, match="expected greater than 0") as info:
        load_task(task, plugins=pm)
    assert f"{task}:6:11" in str(info.value)


def test_a_step_type_whose_model_lacks_its_key_is_refused(task: Path) -> None:
    class Broken(WaitStep):
        name = "pause"

    broken = SimpleNamespace(binomap_composer_steps=hookimpl(lambda: [Broken()]))
    broken.binomap_composer_steps.__name__ = "binomap_composer_steps"
    pm = plugins.build_plugin_manager((broken,), load_entry_points=False)
    with pytest.raises(PluginError, match=r"step type 'pause'.*no key 'pause'"):
        load_task(task, plugins=pm)
