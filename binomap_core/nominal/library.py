"""The built-in nominal motions, one per task pair."""

from __future__ import annotations

from binomap_core.nominal import pivoting, poking, pushing, wrapping
from binomap_core.nominal.model import NominalMotion


def nominal_motions() -> list[NominalMotion]:
    """The nominal motion of each built-in task pair."""
    return [
        NominalMotion(
            "pivoting-bowl",
            pivoting.bowl,
            "squeeze the dome low at +-y, lift, turn 75 deg about the grasp axis, set it down past tipping",
            pivoting.bowl_for_hand,
        ),
        NominalMotion(
            "pivoting-box",
            pivoting.box,
            "hold the top +y edge (support), push the -y side face round the +y bottom edge by 90 deg",
        ),
        NominalMotion(
            "pivoting-bottle",
            pivoting.bottle,
            "hold the base's top edge (support), push the cap end round the base's lower edge by 80 deg",
        ),
        NominalMotion("pushing-heavy_basket", pushing.heavy_basket, "both hands on the -x wall, push +x"),
        NominalMotion(
            "poking-cup",
            poking.cup,
            "fingertip into the mouth, hook the inner wall, turn about the bottom edge",
        ),
        NominalMotion("poking-mug", poking.mug, "as the cup; the handle stays clear of the hand"),
        NominalMotion(
            "wrapping-basket",
            wrapping.basket,
            "squeeze the side walls, turn 80 deg, let it fall onto its end; again",
            wrapping.basket_for_hand,
        ),
        NominalMotion(
            "wrapping-ball",
            wrapping.ball,
            "squeeze below the equator with the finger side faces, lift, carry, set down",
        ),
    ]
