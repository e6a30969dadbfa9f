"""The range of each size parameter of an object category, and the check that a category's ranges
cover its parameters and its named instances."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from binomap_core.errors import ConfigError


@dataclass(frozen=True)
class SizeRange:
    """The values a size parameter takes on real objects of a category: ``lo`` to ``hi`` [m]."""

    lo: float
    hi: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lo) and math.isfinite(self.hi) and 0.0 < self.lo < self.hi):
            raise ConfigError(f"a size range needs 0 < lo < hi, finite, got [{self.lo}, {self.hi}]")

    @property
    def width(self) -> float:
        """``hi - lo`` [m]: the unit of the normalised parameter space held-out sizes are spaced in."""
        return self.hi - self.lo

    def contains(self, value: float) -> bool:
        """Whether ``lo <= value <= hi``."""
        return self.lo <= value <= self.hi

    def at(self, fraction: float) -> float:
        """The value a ``fraction`` (0 at ``lo``, 1 at ``hi``) of the way along the range [m]."""
        return self.lo + fraction * self.width

    def normalise(self, value: float) -> float:
        """``value`` in range widths from ``lo`` [-]."""
        return (value - self.lo) / self.width


def check_parameter_keys(message: str, parameters: Sequence[str], keys: Iterable[str], field: str) -> None:
    """Check that ``keys`` are exactly ``parameters``.

    Raises:
        ConfigError: ``message``, then the missing and the unknown keys (field ``field``).
    """
    given = list(keys)
    missing = [k for k in parameters if k not in given]
    unknown = [k for k in given if k not in parameters]
    if missing or unknown:
        raise ConfigError(
            message
            + (f"; missing {', '.join(missing)}" if missing else "")
            + (f"; unknown {', '.join(unknown)}" if unknown else ""),
            field=field,
        )


def check_size_ranges(
    category: str,
    parameters: tuple[str, ...],
    ranges: Mapping[str, SizeRange],
    instances: Mapping[str, Mapping[str, float]],
) -> None:
    """Check that ``ranges`` has exactly one range per parameter and that every named instance lies
    inside them.

    Raises:
        ConfigError: a parameter without a range, a range of no parameter, or an instance outside
            a range (the message names the category, the instance and the parameter).
    """
    check_parameter_keys(
        f"{category}: size_ranges must hold one range per size parameter ({', '.join(parameters)})",
        parameters,
        ranges,
        "size_ranges",
    )
    for instance, size in instances.items():
        for key, value in size.items():
            r = ranges.get(key)
            if r is not None and not r.contains(value):
                raise ConfigError(
                    f"{category}: instance '{instance}' has {key} = {value} m, outside its range "
                    f"[{r.lo}, {r.hi}] m",
                    field="size_ranges",
                )
