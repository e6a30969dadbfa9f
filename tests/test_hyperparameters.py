"""Typed hyperparameters: one closed model per skill, misspelt keys named with the closest valid one,
in a task pair, a primitive and on the command line (exit 2, one line)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import ClassVar

import pytest

from binomap_core import plugins
from binomap_core.errors import ConfigError
from binomap_core.io import save_model
from binomap_core.models import BimanualPrimitive, SkillCategory
from binomap_core.runtime.cli.main import main
from binomap_core.skill import Hyperparameters, Skill
from binomap_core.stages.adapt.settings import AdaptSettings
from binomap_core.stages.contact import ContactSettings
from binomap_core.stages.refine import RefineSettings
from binomap_core.tasks import check_task_pair, get_task_pair
from tests.conftest import make_trajectory
from tests.test_stage2_refine import _coarse

ROBOT_KEYS = {"surface_offset_m"}
"""Settings fields that are the robot's, not hyperparameters (set by learning from the adapter)."""
RUN_KEYS = {"schedule"}
"""Settings fields that a learning run chooses (``LearnSettings.contact_schedule``), not a skill or a
task pair: they are not stored among a primitive's hyperparameters."""


def test_the_model_holds_every_setting_the_stages_read_with_their_defaults() -> None:
    model = Hyperparameters()
    for settings in (RefineSettings(), ContactSettings(), AdaptSettings()):
        for f in dataclasses.fields(settings):
            if f.name not in ROBOT_KEYS | RUN_KEYS:
                assert getattr(model, f.name) == getattr(settings, f.name), f.name
    assert model.refine_settings() == RefineSettings()
    assert model.contact_settings() == ContactSettings()
    assert model.adapt_settings() == AdaptSettings()


def test_every_registered_pair_fits_its_skill() -> None:
    for entry in plugins.registry("task_pair"):
        assert check_task_pair(entry.obj) is entry.obj


def test_a_misspelt_key_in_a_pair_names_it_and_the_closest_key() -> None:
    bowl = dataclasses.replace(get_task_pair("pivoting-bowl"), hyperparameters={"squeze_m": 0.004})
    with pytest.raises(ConfigError, match="did you mean 'squeeze_m'") as err:
        check_task_pair(bowl)
    assert err.value.field == "squeze_m"
    assert str(err.value).startswith("field 'squeze_m': task pair 'pivoting-bowl': unknown hyperparameter")


def test_a_skill_s_own_keys_belong_to_it_alone() -> None:
    poking, pivoting = plugins.get("skill", "poking"), plugins.get("skill", "pivoting")
    assert poking.hyperparameter_values({"idle_travel_m": 0.05})["idle_travel_m"] == 0.05
    assert poking.adapt_settings().tip_carry is True and pivoting.adapt_settings().tip_carry is False
    with pytest.raises(ConfigError, match="unknown hyperparameter of skill 'pivoting'"):
        pivoting.hyperparameter_values({"idle_travel_m": 0.05})


class _Pushy(Skill):
    name = "pushy"
    category = SkillCategory.COOPERATIVE
    size_rule = "symmetric"

    def motion_constraints(self, primitive: BimanualPrimitive) -> list[str]:
        return []


def test_a_skill_declares_a_model_whose_defaults_are_checked() -> None:
    class Stringy(Hyperparameters):
        min_push_m: float = "0.02"  # type: ignore[assignment]

    class Dicty(_Pushy):  # the defaults as a dict, before the typed model
        hyperparameters: ClassVar[dict[str, float]] = {"min_push_m": 0.02}  # type: ignore[assignment]

    class Typo(_Pushy):
        hyperparameters = Stringy

    with pytest.raises(ConfigError, match=r"hyperparameters must be binomap_core\.skill\.Hyperparameters"):
        Dicty()
    with pytest.raises(ConfigError, match=r"min_push_m.*valid number"):
        Typo()
    assert _Pushy().contact_rule() == "symmetric"


def test_wrong_types_and_ranges_are_config_errors() -> None:
    pivoting = plugins.get("skill", "pivoting")
    with pytest.raises(ConfigError, match=r"n_anchors.*valid integer, got '8'"):
        pivoting.refine_settings({"n_anchors": "8"})
    with pytest.raises(ConfigError, match="gamma"):
        pivoting.contact_settings({"gamma": 1.5})


def test_a_misspelt_key_in_a_primitive_is_refused_when_used(primitive: BimanualPrimitive) -> None:
    bad = primitive.model_copy(update={"hyperparameters": {"squeze_m": 0.004}})
    with pytest.raises(ConfigError, match="did you mean 'squeeze_m'"):
        plugins.get("skill", "pivoting").adapt_settings(bad.hyperparameters)


def _one_line_error(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    code = main(list(argv))
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    return err


def test_the_cli_names_a_primitive_s_misspelt_key_in_one_line(
    tmp_path: Path, primitive: BimanualPrimitive, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "prim.json"
    save_model(primitive.model_copy(update={"hyperparameters": {"squeze_m": 0.004}}), path)
    for argv in (("validate", str(path)), ("adapt", str(path), "--object-cloud", "c.npy", "--out", "o.json")):
        err = _one_line_error(capsys, *argv)
        assert f"{path}, field 'hyperparameters.squeze_m'" in err and "did you mean 'squeeze_m'?" in err


def test_a_cli_value_out_of_range_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    coarse = tmp_path / "coarse.json"
    save_model(_coarse(make_trajectory(40)), coarse)
    err = _one_line_error(capsys, "refine", str(coarse), "--anchors", "-1", "--out", str(tmp_path / "r.json"))
    assert "n_anchors and anchor_half_window must be non-negative" in err


def test_an_unknown_stage_3_rule_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="unknown height rule 'bogus'"):
        plugins.get("skill", "wrapping").adapt_settings({"height_rule": "bogus"})
