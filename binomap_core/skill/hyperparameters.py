"""A skill's hyperparameters as one typed, closed model: every key the stages read, with its default.

:class:`Hyperparameters` holds stage 2's smoothing settings (:class:`RefineSettings`), its contact
rule and contact-adjustment settings (:class:`ContactSettings`, less the robot's
``surface_offset_m``), stage 3's size rule and settings (:class:`AdaptSettings`) and the motion
pattern's ``coplanar_tolerance_m``. Each field's meaning and unit is documented on the settings
class it feeds; ``min_gap_m`` and ``max_scale_change`` feed both stage 2 and stage 3. A skill with
keys of its own, or other defaults, subclasses it::

    class TiltingHyperparameters(Hyperparameters):
        min_stroke_m: float = 0.02

The model forbids unknown keys and checks every value's type strictly (no "8" for 8), its defaults
too, so that a misspelt key in a task pair's overrides, a primitive file or a command line is a
:class:`~binomap_core.errors.ConfigError` that names it and the closest valid key, instead of a
silent default. Ranges are checked where the settings are built (the settings classes' own checks).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

from binomap_core.errors import ConfigError
from binomap_core.models.primitive import HyperValue
from binomap_core.stages.adapt.settings import AdaptSettings
from binomap_core.stages.contact import ContactSettings
from binomap_core.stages.refine import RefineSettings

_REFINE = RefineSettings()
_CONTACT = ContactSettings()
_ADAPT = AdaptSettings()

COPLANAR_TOLERANCE_M = 0.01
"""Default largest distance of an arm's waypoint from that arm's best-fit plane [m]."""

H = TypeVar("H", bound="Hyperparameters")
S = TypeVar("S")


class Hyperparameters(BaseModel):
    """The hyperparameters every skill has, with the stages' defaults (see the module).

    ``contact_rule`` and ``size_rule`` default to ``None``: the skill's own, i.e. its category's
    Eq. 4 rule and its ``size_rule`` declaration (:meth:`binomap_core.skill.base.Skill.hyperparameter_values`
    fills them in).
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, validate_default=True)

    # stage 2, smoothing (RefineSettings)
    smooth_points: bool = _REFINE.smooth_points
    smooth_pose: bool = _REFINE.smooth_pose
    coplanar: bool = _REFINE.coplanar
    planar_noise_ratio: float = _REFINE.planar_noise_ratio
    n_anchors: int = _REFINE.n_anchors
    anchor_half_window: int = _REFINE.anchor_half_window
    end_window: int = _REFINE.end_window
    end_weight: float = _REFINE.end_weight
    noise_floor_m: float = _REFINE.noise_floor_m
    reject_spikes: bool = _REFINE.reject_spikes
    rate_hz: float = _REFINE.rate_hz
    level_grip: bool = _REFINE.level_grip
    face_grip: bool = _REFINE.face_grip
    # the rules
    contact_rule: str | None = None
    size_rule: str | None = None
    # the motion pattern
    coplanar_tolerance_m: float = COPLANAR_TOLERANCE_M
    # stage 2, contact adjustment (ContactSettings)
    d1_m: float = _CONTACT.d1_m
    gamma: float = _CONTACT.gamma
    max_iterations: int = _CONTACT.max_iterations
    ray_radius_m: float = _CONTACT.ray_radius_m
    min_gap_m: float = _CONTACT.min_gap_m
    max_scale_change: float = _CONTACT.max_scale_change
    correct_support: bool = _CONTACT.correct_support
    press_m: float = _CONTACT.press_m
    table_clearance_m: float = _CONTACT.table_clearance_m
    max_table_lift_m: float = _CONTACT.max_table_lift_m
    two_sided: bool = _CONTACT.two_sided
    # stage 3 (AdaptSettings)
    slice_thickness_m: float = _ADAPT.slice_thickness_m
    icp_yaw_candidates: int = _ADAPT.icp_yaw_candidates
    icp_max_distance_m: float = _ADAPT.icp_max_distance_m
    arc_scale: bool = _ADAPT.arc_scale
    tip_carry: bool = _ADAPT.tip_carry
    max_height_ratio_change: float = _ADAPT.max_height_ratio_change
    height_rule: str = _ADAPT.height_rule
    depth_rule: str = _ADAPT.depth_rule
    min_height_m: float = _ADAPT.min_height_m
    squeeze_m: float = _ADAPT.squeeze_m

    def refine_settings(self) -> RefineSettings:
        """Stage 2's smoothing settings.

        Raises:
            ConfigError: a value is out of its range.
        """
        return _settings(RefineSettings, self)

    def contact_settings(self) -> ContactSettings:
        """Stage 2's contact-adjustment settings (``surface_offset_m`` is the robot's: zero here).

        Raises:
            ConfigError: a value is out of its range.
        """
        return _settings(ContactSettings, self)

    def adapt_settings(self) -> AdaptSettings:
        """Stage 3's settings.

        Raises:
            ConfigError: a value is out of its range.
        """
        return _settings(AdaptSettings, self)


def _settings(cls: type[S], hyper: Hyperparameters) -> S:
    """``cls`` built from the hyperparameters it has fields for (its own checks raise ConfigError
    for a value out of range)."""
    known = type(hyper).model_fields
    return cls(**{f.name: getattr(hyper, f.name) for f in fields(cls) if f.name in known})  # type: ignore[arg-type]


def parse_hyperparameters(model: type[H], values: Mapping[str, HyperValue], owner: str) -> H:
    """``values`` validated by ``model``; the keys missing take the model's defaults.

    Args:
        model: the skill's hyperparameter model.
        values: the keys given (a skill's defaults, a task pair's or a primitive's overrides).
        owner: who reads them, for the message, e.g. ``skill 'pivoting'``.

    Raises:
        ConfigError: an unknown key (the message names the closest valid one) or a value of the
            wrong type.
    """
    try:
        return model.model_validate(dict(values))
    except ValidationError as exc:
        raise _config_error(exc, model, owner) from None


def _config_error(exc: ValidationError, model: type[Hyperparameters], owner: str) -> ConfigError:
    errors: list[Any] = exc.errors()
    first = errors[0]
    key = ".".join(str(part) for part in first["loc"])
    more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
    if first["type"] == "extra_forbidden":
        return ConfigError(
            f"unknown hyperparameter of {owner}{more}", field=key, choices=model.model_fields, value=key
        )
    return ConfigError(
        f"wrong type for a hyperparameter of {owner}: {first['msg'].lower()}, got {first['input']!r}{more}",
        field=key,
    )
