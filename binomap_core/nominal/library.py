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
            "press the dome (support) and the rim (primary fingertip), tip both about the far rim point",
        ),
        NominalMotion(
            "pivoting-box", pivoting.box, "stop the +y long edge, lift the -y side face and turn 90 deg"
        ),
        NominalMotion(
            "pivoting-bottle",
            pivoting.bottle,
            "stop the base, lift the cap end and turn 90 deg about the base edge",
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
        ),
        NominalMotion(
            "wrapping-ball",
            wrapping.ball,
            "squeeze below the equator with the finger side faces, lift, carry, set down",
        ),
    ]
