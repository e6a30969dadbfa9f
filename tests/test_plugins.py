"""The plugin mechanism: registration, duplicates, overrides, unknown names, malformed plugins."""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import pytest

from binomap_core import plugins
from binomap_core.errors import DuplicatePluginError, PluginError, UnknownPluginError
from binomap_core.plugins import hookimpl


@dataclass(frozen=True)
class Thing:
    name: str
    override: bool = False


def _plugin(hook: str, *things: Thing) -> SimpleNamespace:
    def impl() -> list[Thing]:
        return list(things)

    impl.__name__ = hook
    return SimpleNamespace(**{hook: hookimpl(impl)})


def _registry(kind: str, *extra: object) -> plugins.Registry:
    pm = plugins.build_plugin_manager(extra_plugins=tuple(extra), load_entry_points=False)
    return plugins.collect(kind, pm)


def test_builtins_register_through_the_manager() -> None:
    pm = plugins.build_plugin_manager(load_entry_points=False)
    assert [pm.get_name(p) for p in pm.get_plugins()] and set(plugins.BUILTIN_PLUGINS) <= {
        pm.get_name(p) for p in pm.get_plugins()
    }
    verifiers = plugins.collect("contact_verifier", pm)
    assert "manual" in verifiers
    assert verifiers.registration("manual").distribution == "binomap"


def test_unknown_name_lists_available_and_suggests() -> None:
    reg = _registry("skill", _plugin("binomap_skills", Thing("flipping"), Thing("folding")))
    with pytest.raises(UnknownPluginError) as info:
        reg.get("flippin")
    message = str(info.value)
    assert "flipping, folding" in message and "did you mean 'flipping'" in message


def test_duplicate_name_is_an_error() -> None:
    with pytest.raises(DuplicatePluginError, match="registered twice"):
        _registry("skill", _plugin("binomap_skills", Thing("a")), _plugin("binomap_skills", Thing("a")))


def test_explicit_override_wins_in_either_order() -> None:
    winner = Thing("a", override=True)
    for order in [(Thing("a"), winner), (winner, Thing("a"))]:
        reg = _registry("skill", *(_plugin("binomap_skills", t) for t in order))
        assert reg.get("a") is winner


def test_misspelt_hookimpl_fails_at_start_up() -> None:
    bad = SimpleNamespace(binomap_skils=hookimpl(lambda: []))
    with pytest.raises(PluginError, match="malformed"):
        plugins.build_plugin_manager(extra_plugins=(bad,), load_entry_points=False)


def test_hook_must_return_named_objects() -> None:
    bad = SimpleNamespace(binomap_skills=hookimpl(lambda: [object()]))
    with pytest.raises(PluginError, match="without a 'name'"):
        _registry("skill", bad)
    not_list = SimpleNamespace(binomap_skills=hookimpl(lambda: "x"))
    with pytest.raises(PluginError, match="must return a list"):
        _registry("skill", not_list)


def test_unknown_kind() -> None:
    with pytest.raises(UnknownPluginError, match="plugin kind"):
        plugins.collect("gadget")


def test_allow_list_env(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(plugins.ALLOW_ENV, "none")
    pm = plugins.build_plugin_manager()
    names = {pm.get_name(p) for p in pm.get_plugins()}
    assert names == set(plugins.BUILTIN_PLUGINS)
