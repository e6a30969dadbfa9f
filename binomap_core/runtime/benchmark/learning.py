"""The benchmark's learning step: a synthetic human demonstration on the base instance, stages 1-2
and the contact adjustment (Eq. 4) with the ``sim`` verifier, giving the primitive every trial of a
series starts from.

Ablations switch one component off: ``map_points`` (stage 1 takes the tracker's 3D instead of
lifting pixels with depth), ``smooth_points`` (no plane fit / B-spline), ``smooth_pose`` (no
anchors / SLERP) and ``adjust_contact`` (no Eq. 4 at all: the smoothed primitive of stage 2 is
executed as it is; learning runs with :class:`UnverifiedContact` so that no physics is spent).
"""

from __future__ import annotations

import tempfile
from collections.abc import Mapping
from pathlib import Path

from binomap_core.errors import InputError
from binomap_core.models import BimanualPrimitive
from binomap_core.models.primitive import HyperValue
from binomap_core.stages.contact import Schedule
from binomap_core.verifiers import ContactVerifier, Verdict, VerificationContext

ABLATIONS: tuple[str, ...] = ("adjust_contact", "map_points", "smooth_points", "smooth_pose")
"""Pipeline components ``--ablate`` can switch off."""


def ablations_of(primitive: BimanualPrimitive) -> tuple[str, ...] | None:
    """The components of :data:`ABLATIONS` that were off when ``primitive`` was learned, read from
    its provenance: stage 1's ``map_points`` and stage 2's ``smooth_points`` and ``smooth_pose``
    settings, and ``adjust_contact`` when it went through stage 2 but never through Eq. 4 (no
    ``contact`` stage settings). ``None`` when it records no stage 2 at all (a designed motion, not
    learned from a demonstration)."""
    settings = primitive.provenance.stage_settings
    if "refine" not in settings:
        return None
    off = {
        "adjust_contact": "contact" not in settings,
        "map_points": settings.get("extract", {}).get("map_points") is False,
        "smooth_points": settings["refine"].get("smooth_points") is False,
        "smooth_pose": settings["refine"].get("smooth_pose") is False,
    }
    return tuple(name for name in ABLATIONS if off[name])


class UnverifiedContact(ContactVerifier):
    """Accepts every candidate without running it (the ``adjust_contact`` ablation): Eq. 4 stops
    at k = 1 with the geometric d_1, and no physics feedback refines the contact."""

    name = "unverified"

    def verify(self, candidate: BimanualPrimitive, context: VerificationContext) -> Verdict:
        """Accept."""
        return Verdict(True, "ablation: not verified")


def synth_command(skill: str, category: str, seed: int, robot: str) -> str:
    """The command that synthesises the demonstration :func:`learn_for_bench` learns from."""
    return f"binomap demo synth {skill} --object {category} --seed {seed} --robot {robot}"


def _named_demo(primitive: BimanualPrimitive, demo: str) -> BimanualPrimitive:
    """``primitive`` with ``demo`` as its provenance's demonstration: the temporary folder it was
    learned from is gone, and its random name would change the primitive's hash on every learn."""
    return primitive.model_copy(update={"provenance": primitive.provenance.model_copy(update={"demo": demo})})


def learn_for_bench(
    skill: str,
    category: str,
    robot: str,
    seed: int,
    ablate: str | None = None,
    workers: int = 1,
    hyperparameters: Mapping[str, HyperValue] | None = None,
    schedule: Schedule = "monotone",
) -> BimanualPrimitive:
    """Synthesise a demonstration of ``skill`` on ``category``'s base instance (seeded) and learn its
    primitive, the contact adjustment verified in simulation on ``robot``.

    Whether the adjustment found a verified candidate is in the primitive's
    ``provenance.contact_adjustment`` (the last candidate is returned either way).

    Args:
        skill: the skill name.
        category: the object category of the task pair.
        robot: the robot the ``sim`` verifier runs on.
        seed: seed of the synthetic demonstration and of the verification.
        ablate: one of :data:`ABLATIONS` to switch off, or None.
        workers: processes the verifier runs a candidate's rollouts in (the result is the same).
        hyperparameters: overrides of the skill's and the pair's hyperparameters (applied after
            the ablation's own).
        schedule: the contact adjustment's schedule (``monotone``: Eq. 4; or ``bracket``).

    Raises:
        InputError: an unknown ablation.
        UnknownPluginError: no task pair of ``skill`` on ``category``, or no nominal motion to
            demonstrate it with.
    """
    if ablate is not None and ablate not in ABLATIONS:
        raise InputError(
            f"unknown ablation '{ablate}' (components: {', '.join(ABLATIONS)})", field="--ablate"
        )
    from binomap_core.runtime.demo_synth import synthesize
    from binomap_core.runtime.learn import LearnSettings, learn
    from binomap_core.runtime.sim_verifier import SimVerifier
    from binomap_core.stages.extract import ExtractSettings
    from binomap_core.tasks.model import find_task_pair

    pair = find_task_pair(skill, category)
    settings = LearnSettings(
        extract=ExtractSettings(map_points=ablate != "map_points"),
        hyperparameters={
            "smooth_points": ablate != "smooth_points",
            "smooth_pose": ablate != "smooth_pose",
            **(hyperparameters or {}),
        },
        seed=seed,
        contact_schedule=schedule,
    )
    verifier: ContactVerifier = (
        UnverifiedContact() if ablate == "adjust_contact" else SimVerifier(workers=workers)
    )
    try:
        with tempfile.TemporaryDirectory(prefix="binomap-bench-demo-") as tmp:
            demo = Path(tmp) / "demo"
            synthesize(pair.name, demo, seed=seed, robot=robot)
            result = learn(demo, verifier, robot=robot, settings=settings)
            learned = result.smoothed if ablate == "adjust_contact" else result.primitive
            return _named_demo(learned, synth_command(skill, category, seed, robot))
    finally:
        if isinstance(verifier, SimVerifier):
            verifier.close()
