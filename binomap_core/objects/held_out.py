"""Held-out sizes: sizes of a category drawn by seed from its size ranges, away from every named
instance.

Every named instance of a category has been screened while the skills' rules and values were
chosen, so the named instances are the tuning set; a category-level figure counts only sizes none
of that tuning saw. Distances are measured in the normalised parameter space, where each parameter
is divided by the width of its range, so that a millimetre of wall and a millimetre of height
weigh by how much they vary over the category.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from binomap_core.errors import ConfigError
from binomap_core.objects.category import ObjectCategory, ResolvedSize, Size

HELD_OUT_MIN_DISTANCE = 0.15
"""Default least normalised distance of a held-out size from every named instance [-].

Neighbouring named instances lie 0.21-0.39 apart (the median nearest-instance distance of each
category; the ball's three radii 0.21). At 0.15, over half that spacing, a held-out size is nearer
to no screened instance than halfway to that instance's neighbour, so it is no near-copy of one,
while 87-99 % of each category's valid sizes stay available. The ball's three radii, 1.5 cm apart
on its one parameter, leave only balls under 6.45 cm and over 11.55 cm in radius (27 %): between
its instances no ball is farther than 0.11 from one."""
MAX_DRAWS = 10_000
"""Draws per held-out size before giving up on a category whose ranges leave no valid, distant
size [-]."""
SIZE_DECIMALS = 4
"""Drawn parameters are rounded to this many decimals of a metre (0.1 mm), so that they print and
store in few digits [-]."""


@dataclass(frozen=True)
class NearestInstance:
    """The named instance nearest a size and its normalised distance [-]."""

    name: str
    distance: float


def normalised_distance(category: ObjectCategory, a: Mapping[str, float], b: Mapping[str, float]) -> float:
    """Euclidean distance between sizes ``a`` and ``b`` with each parameter divided by the width of
    its range [-]."""
    return math.hypot(*((a[k] - b[k]) / r.width for k, r in category.size_ranges.items()))


def nearest_instance(category: ObjectCategory, size: Mapping[str, float]) -> NearestInstance:
    """The named instance of ``category`` nearest ``size`` in the normalised parameter space."""
    distances = {name: normalised_distance(category, size, s) for name, s in category.instances.items()}
    name = min(distances, key=lambda k: distances[k])
    return NearestInstance(name, distances[name])


def _category(category: ObjectCategory | str) -> ObjectCategory:
    if isinstance(category, ObjectCategory):
        return category
    from binomap_core.objects import get_category

    return get_category(category)


def held_out_size(
    category: ObjectCategory | str, index: int, seed: int, min_distance: float = HELD_OUT_MIN_DISTANCE
) -> ResolvedSize:
    """The ``index``-th held-out size of ``category`` for ``seed``, named ``held-out-<index>``.

    Each parameter is drawn uniformly from its range (rounded to :data:`SIZE_DECIMALS`); a draw
    that the category rejects (:meth:`ObjectCategory.validate_size`: a wall too thick for its radius,
    a bowl deeper than a hemisphere) or that lies within ``min_distance`` of a named instance is
    drawn again. The generator is seeded from ``seed``, the category's name and ``index`` alone
    (:class:`numpy.random.SeedSequence`), so a size does not depend on how many others are drawn,
    and categories drawn with one seed are independent.

    Raises:
        ConfigError: a negative ``index`` or ``seed``, a ``min_distance`` that is negative or not
            finite, or no acceptable size within :data:`MAX_DRAWS` draws.
    """
    cat = _category(category)
    if index < 0 or seed < 0:
        raise ConfigError("held-out sizes need a non-negative index and seed", field="seed")
    if not (math.isfinite(min_distance) and min_distance >= 0.0):
        raise ConfigError("min_distance must be finite and non-negative", field="min_distance")
    entropy = [seed, zlib.crc32(cat.name.encode())]
    rng = np.random.default_rng(np.random.SeedSequence(entropy, spawn_key=(index,)))
    for _ in range(MAX_DRAWS):
        fractions = rng.random(len(cat.parameters))
        size: Size = {
            k: round(cat.size_ranges[k].at(float(f)), SIZE_DECIMALS)
            for k, f in zip(cat.parameters, fractions, strict=True)
        }
        try:
            size = cat.validate_size(size)
        except ConfigError:
            continue
        if nearest_instance(cat, size).distance >= min_distance:
            return ResolvedSize(f"held-out-{index}", size)
    raise ConfigError(
        f"{cat.name}: no valid size at least {min_distance:g} (normalised) from every named instance "
        f"in {MAX_DRAWS} draws; lower min_distance",
        field="min_distance",
    )


def held_out_sizes(
    category: ObjectCategory | str, n: int, seed: int, min_distance: float = HELD_OUT_MIN_DISTANCE
) -> list[ResolvedSize]:
    """``n`` held-out sizes of ``category`` for ``seed`` (:func:`held_out_size` for index 0 to n - 1):
    the first k of them are the same whatever ``n`` is.

    Args:
        category: an object category or its registered name.
        n: how many sizes to draw.
        seed: the draw's seed.
        min_distance: least normalised distance from every named instance [-].

    Raises:
        ConfigError: a negative ``n``, or what :func:`held_out_size` raises.
        UnknownPluginError: ``category`` names no registered category.
    """
    if n < 0:
        raise ConfigError("the number of held-out sizes must be non-negative", field="n")
    cat = _category(category)
    return [held_out_size(cat, k, seed, min_distance) for k in range(n)]
