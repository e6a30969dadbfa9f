"""The registered stage-3 rules a skill's hyperparameters name, looked up by name.

The hyperparameter that names a rule and the plugin kind of its registry are the same word:
``size_rule`` (hook ``binomap_size_rules``), ``height_rule`` (``binomap_height_rules``) and
``depth_rule`` (``binomap_depth_rules``). Stage 2's ``contact_rule`` is one of a fixed set
(:data:`binomap_core.stages.contact.RULES`).
"""

from __future__ import annotations

from typing import Any

from binomap_core import plugins
from binomap_core.errors import ConfigError
from binomap_core.stages.adapt.following import FollowingRule
from binomap_core.stages.adapt.size_rules import SizeRule

RULE_KEYS: tuple[str, ...] = ("contact_rule", "size_rule", "height_rule", "depth_rule")
"""The hyperparameters that name a skill's rules: stage 2's contact rule, stage 3's size, height and
depth rules."""


def _registered(kind: str, name: str) -> Any:
    registry = plugins.registry(kind)
    if name not in registry:
        raise ConfigError(
            f"unknown {kind.replace('_', ' ')} '{name}'", field=kind, choices=registry.names(), value=name
        )
    return registry.get(name)


def size_rule(name: str) -> SizeRule:
    """The size rule registered as ``name``.

    Raises:
        ConfigError: no such rule; the message lists the registered ones.
    """
    found: SizeRule = _registered("size_rule", name)
    return found


def height_rule(name: str) -> FollowingRule:
    """The contact-height rule registered as ``name``.

    Raises:
        ConfigError: no such rule; the message lists the registered ones.
    """
    found: FollowingRule = _registered("height_rule", name)
    return found


def depth_rule(name: str) -> FollowingRule:
    """The contact-depth rule registered as ``name``.

    Raises:
        ConfigError: no such rule; the message lists the registered ones.
    """
    found: FollowingRule = _registered("depth_rule", name)
    return found
