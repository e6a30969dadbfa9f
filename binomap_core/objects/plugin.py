"""The built-in object categories, registered through the ``binomap`` plugin manager."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_object_categories() -> list[Any]:
    """Cup, mug, bowl, box, bottle, basket, heavy basket, ball and pitcher."""
    from binomap_core.objects.containers import Basket, Bowl, Cup, HeavyBasket, Mug
    from binomap_core.objects.pouring import Pitcher
    from binomap_core.objects.solids import Ball, Bottle, Box

    return [Cup(), Mug(), Bowl(), Box(), Bottle(), Basket(), HeavyBasket(), Ball(), Pitcher()]
