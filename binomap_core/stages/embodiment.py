"""Cross-embodiment: a learned primitive fitted to another robot's fingers.

Eq. 4 (stage 2) puts each working arm's finger surface d_k from o_base, with the fingers of the robot
the primitive was verified on (stored in the primitive's provenance). Another robot's closed fingers reach a different distance from its TCP
(the xArm's 15 mm, the Panda's 10 mm), so the same TCP path would press one robot's fingers 5 mm
deeper into the object. :func:`fit_to_fingers` translates each arm that the contact rule moved
along its measuring direction by the difference, so that the new fingers' surfaces are where the
old ones were; the primitive is otherwise unchanged (the task-frame mapping does the rest).
"""

from __future__ import annotations

import numpy as np

from binomap_core import plugins
from binomap_core.models import BimanualPrimitive, PoseTrajectory
from binomap_core.stages.contact import ContactSettings, Rule, measuring_directions


def fit_to_fingers(primitive: BimanualPrimitive, robot: str) -> BimanualPrimitive:
    """``primitive`` with its contact-adjusted arms moved so that ``robot``'s finger surfaces are
    where the learning robot's were (see the module). A primitive verified on ``robot`` itself, or
    without a recorded contact adjustment (no ``contact`` stage settings naming the robot, or no
    o_base), is returned unchanged.

    Raises:
        UnknownPluginError: no robot or skill of those names.
    """
    contact = primitive.provenance.stage_settings.get("contact", {})
    learned_on = contact.get("robot")
    if learned_on is None or learned_on == robot or primitive.base_cloud is None:
        return primitive
    skill = plugins.get("skill", primitive.skill)
    rule = skill.contact_rule(primitive.hyperparameters)
    settings = skill.contact_settings(primitive.hyperparameters)
    cloud = np.asarray(primitive.base_cloud)
    shift = surface_offset(primitive, rule, str(learned_on), cloud, settings) - surface_offset(
        primitive, rule, robot, cloud, settings
    )
    update: dict[str, PoseTrajectory] = {
        arm: primitive.arm(arm).with_positions(primitive.arm(arm).positions + shift * direction)
        for arm, direction in measuring_directions(primitive, cloud, rule, settings).items()
    }
    return primitive.model_copy(update=update)


def surface_offset(
    primitive: BimanualPrimitive, rule: Rule, robot: str, cloud: np.ndarray, settings: ContactSettings
) -> float:
    """The distance from the TCP to the robot's finger surface that faces the object at t_s [m].

    Eq. 4's target distance d_k is measured from that surface, so the robot's fingers (not the
    human's contact point) end up d_k from o_base. The directions are the rule's measuring
    directions (:func:`~binomap_core.stages.contact.measuring_directions`, with the skill's contact
    ``settings``): the inter-arm line, or the way to the object when it lies in front of the hands.
    """
    adapter = plugins.get("robot", robot)
    directions = measuring_directions(primitive, cloud, rule, settings)
    offsets = [
        adapter.contact_surface_offset(arm, primitive.arm(arm).rotations()[0].as_matrix(), toward)
        for arm, toward in directions.items()
    ]
    return float(np.mean(offsets))
