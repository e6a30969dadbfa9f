"""The built-in grasping steps: ``grasp`` an object with one arm or both, ``lift`` it, ``place`` it
on the table or on (or into) another object, ``release`` it, and ``pour`` a held container over
another one.

Each is a real friction grasp in the physics: the jaws close by motor force until they stop on the
object, and only friction at the pads holds it. Which arms hold what is known from the steps that
ran before (a ``lift``, ``place``, ``release`` or ``pour`` needs a ``grasp`` of its object before it,
which the dry-run checks).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field

from binomap_core.grasping import DEFAULT_GENERATOR, Approach
from binomap_core.models import ARMS, Arm
from binomap_core.runtime.compose.keys import StepKeys
from binomap_core.runtime.compose.resolve import StepContext
from binomap_core.runtime.compose.step_type import StepType
from binomap_core.runtime.compose.task import ObjectRef, Resolved


class GraspKeys(StepKeys):
    """``grasp: OBJECT``: close ``arms`` on the object at grasps from ``generator``. ``auto`` takes
    the arm whose best grasp can be planned first (right before left); ``both`` grasps with a pair,
    each arm on an opposite wall or rim. ``approach`` is ``down`` (from above, a rim pinched) or
    ``side`` (horizontal, round the body: the grasp to pour from; wall pinches come last); ``facing`` names the object a
    side grasp should pour towards, so that the hand holds the container with its approach across
    the way to it. The jaws squeeze with ``force_n`` each."""

    grasp: str = Field(min_length=1)
    arms: Literal["auto", "left", "right", "both"] = "auto"
    approach: Approach = "down"
    facing: str | None = Field(default=None, min_length=1)
    generator: str = DEFAULT_GENERATOR
    force_n: float = Field(default=30.0, gt=0.0, le=100.0)


@dataclass(frozen=True)
class Grasp:
    """A resolved ``grasp``: the ``object``, the arms asked for (``arms`` empty: either, whichever
    plans first; both: a bimanual pair), the generator's name, the jaw force [N], the approach and
    the object the hand should face across (``None``: any)."""

    object: ObjectRef
    arms: tuple[Arm, ...]
    generator: str
    force_n: float
    approach: Approach = "down"
    facing: ObjectRef | None = None

    @property
    def bimanual(self) -> bool:
        """Both arms grasp, each at one grasp of a pair."""
        return len(self.arms) == 2


class GraspStep(StepType[GraspKeys]):
    """``grasp``: a friction grasp of an object by one arm or both."""

    name = "grasp"
    model = GraspKeys

    def resolve(self, keys: GraspKeys, ctx: StepContext) -> Resolved[Grasp]:
        """The object must be known and the generator registered."""
        target = ctx.object("grasp", keys.grasp)
        ctx.lookup(ctx.catalog.grasp_generators, keys.generator, "generator", "grasp generator")
        arms: tuple[Arm, ...] = {"auto": (), "both": ARMS}.get(keys.arms, (keys.arms,))  # type: ignore[arg-type]
        facing = None if keys.facing is None else ctx.object("facing", keys.facing)
        return Resolved(Grasp(target, arms, keys.generator, keys.force_n, keys.approach, facing))


class LiftKeys(StepKeys):
    """``lift: OBJECT``: raise the arms that hold the object by ``height_m`` straight up, then keep
    still for ``hold_s``."""

    lift: str = Field(min_length=1)
    height_m: float = Field(default=0.10, gt=0.0, le=0.4)
    hold_s: float = Field(default=0.0, ge=0.0, le=30.0)


@dataclass(frozen=True)
class Lift:
    """A resolved ``lift``: the held ``object``, how far up [m] and how long to hold it there [s]."""

    object: ObjectRef
    height_m: float
    hold_s: float


class LiftStep(StepType[LiftKeys]):
    """``lift``: a held object raised straight up."""

    name = "lift"
    model = LiftKeys

    def resolve(self, keys: LiftKeys, ctx: StepContext) -> Resolved[Lift]:
        """The object must be known."""
        return Resolved(Lift(ctx.object("lift", keys.lift), keys.height_m, keys.hold_s))


class PlaceKeys(StepKeys):
    """``place: OBJECT``: carry the held object over ``onto`` (another object, to rest on or in it)
    or over the table point ``at_xy_m`` (scene coordinates, as the scene's ``position_xy_m``) and
    lower it until it rests there; the grasp is kept (a ``release`` step lets go)."""

    place: str = Field(min_length=1)
    onto: str | None = Field(default=None, min_length=1)
    at_xy_m: tuple[float, float] | None = None
    clearance_m: float = Field(default=0.03, ge=0.0, le=0.3)


@dataclass(frozen=True)
class Place:
    """A resolved ``place``: the held ``object``, the object it goes on (``None``: the table at
    ``at_xy`` (2,), task frame [m]) and the height it is carried over obstacles [m]."""

    object: ObjectRef
    on: ObjectRef | None
    at_xy: np.ndarray | None
    clearance_m: float


class PlaceStep(StepType[PlaceKeys]):
    """``place``: a held object set down on the table or on another object."""

    name = "place"
    model = PlaceKeys

    def resolve(self, keys: PlaceKeys, ctx: StepContext) -> Resolved[Place]:
        """Exactly one of ``onto`` and ``at_xy_m``; the objects must be known and differ."""
        target = ctx.object("place", keys.place)
        if (keys.onto is None) == (keys.at_xy_m is None):
            raise ctx.error("place", "a place step needs exactly one of 'onto' (an object) and 'at_xy_m'")
        on = None if keys.onto is None else ctx.object("onto", keys.onto)
        if on is not None and on.text == target.text:
            raise ctx.error("onto", f"'{target.text}' cannot be placed on itself")
        at = None
        if keys.at_xy_m is not None:
            if not np.all(np.isfinite(keys.at_xy_m)):
                raise ctx.error("at_xy_m", "at_xy_m must be finite")
            at = np.array(keys.at_xy_m, dtype=np.float64) - ctx.scene.placement_region.centre_xy
        return Resolved(Place(target, on, at, keys.clearance_m))


class ReleaseKeys(StepKeys):
    """``release: OBJECT``: open the jaws holding the object and draw the hands back along their
    approach by ``retreat_m``."""

    release: str = Field(min_length=1)
    retreat_m: float = Field(default=0.08, ge=0.0, le=0.3)


@dataclass(frozen=True)
class Release:
    """A resolved ``release``: the held ``object`` and how far the hands back off [m]."""

    object: ObjectRef
    retreat_m: float


class ReleaseStep(StepType[ReleaseKeys]):
    """``release``: let go of a held object."""

    name = "release"
    model = ReleaseKeys

    def resolve(self, keys: ReleaseKeys, ctx: StepContext) -> Resolved[Release]:
        """The object must be known."""
        return Resolved(Release(ctx.object("release", keys.release), keys.retreat_m))


class PourKeys(StepKeys):
    """``pour: CONTAINER``: carry the held container's rim over ``into``'s opening, tilt it by
    ``angle_deg`` about the rim, keep it there ``hold_s`` and tilt it back."""

    pour: str = Field(min_length=1)
    into: str = Field(min_length=1)
    angle_deg: float = Field(default=115.0, gt=0.0, le=170.0)
    hold_s: float = Field(default=2.0, ge=0.0, le=30.0)
    clearance_m: float = Field(default=0.025, ge=0.0, le=0.2)


@dataclass(frozen=True)
class Pour:
    """A resolved ``pour``: the held ``container``, the object poured ``into``, the tilt [rad], how
    long it is held tilted [s] and the height of the rim over ``into``'s rim [m]."""

    container: ObjectRef
    into: ObjectRef
    angle_rad: float
    hold_s: float
    clearance_m: float


class PourStep(StepType[PourKeys]):
    """``pour``: tilt a held container over another one."""

    name = "pour"
    model = PourKeys

    def resolve(self, keys: PourKeys, ctx: StepContext) -> Resolved[Pour]:
        """Both objects must be known and differ."""
        container = ctx.object("pour", keys.pour)
        into = ctx.object("into", keys.into)
        if into.text == container.text:
            raise ctx.error("into", f"'{container.text}' cannot be poured into itself")
        return Resolved(
            Pour(container, into, float(np.radians(keys.angle_deg)), keys.hold_s, keys.clearance_m)
        )
