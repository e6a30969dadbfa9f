"""The hook specifications of the ``binomap`` plugin project.

Every extension point is a registration hook that takes no arguments and returns a list of
objects, each with a unique ``name`` (str) and optionally ``override`` (bool, default False) to
replace a registration of the same name on purpose. Built-in features are registered through
these same hooks. A plugin implements any subset::

    from binomap_core.plugins import hookimpl

    @hookimpl
    def binomap_skills():
        return [MySkill()]

and is found through the entry-point group ``binomap`` of its distribution::

    [project.entry-points.binomap]
    my_plugin = "my_package.plugin"

See ``docs/hooks.md`` for the contract of each hook.
"""

from __future__ import annotations

from typing import Any

import pluggy

PROJECT = "binomap"
hookspec = pluggy.HookspecMarker(PROJECT)


@hookspec
def binomap_skills() -> list[Any]:
    """Register skills (poking, pivoting, ...).

    Returns:
        Skill objects: their ``name``, skill category, primary arm, parameterisation and
        adaptation rules, the task pairs they serve and their default hyperparameters.
    """


@hookspec
def binomap_size_rules() -> list[Any]:
    """Register stage 3's size rules: how δ_size of Eq. 5 [m] modulates a verified primitive.

    Returns:
        :class:`~binomap_core.stages.adapt.size_rules.SizeRule` objects: a ``name`` (what a skill's
        ``size_rule`` and a pair's ``size_rule`` hyperparameter give) and a function of (primitive,
        δ_size [m], measuring direction [-], AdaptSettings, both objects' SizeMeasure or None)
        returning a ``Resized``.
    """


@hookspec
def binomap_height_rules() -> list[Any]:
    """Register stage 3's contact-height rules: how the motion follows H_new / H_base [-].

    Returns:
        :class:`~binomap_core.stages.adapt.following.FollowingRule` objects: a ``name`` (what the
        ``height_rule`` hyperparameter gives) and a function of (resized primitive, SizeMeasure [m],
        measuring direction [-], AdaptSettings) returning the primitive with its heights followed.
    """


@hookspec
def binomap_depth_rules() -> list[Any]:
    """Register stage 3's contact-depth rules: how the motion follows E_new / E_base [-], the
    objects' extents across the measuring direction.

    Returns:
        :class:`~binomap_core.stages.adapt.following.FollowingRule` objects: a ``name`` (what the
        ``depth_rule`` hyperparameter gives) and a function of (primitive, SizeMeasure [m],
        measuring direction [-], AdaptSettings) returning the primitive with its depths followed.
    """


@hookspec
def binomap_robots() -> list[Any]:
    """Register dual-arm robot embodiments.

    Returns:
        Robot adapter factories with a ``name``: URDFs and base poses [m, xyzw], per-arm joint
        limits [rad, rad/s, rad/s^2, rad/s^3], TCP offsets [m] and the task-frame mapping.
    """


@hookspec
def binomap_object_categories() -> list[Any]:
    """Register object categories (cup, bowl, box, ...).

    Returns:
        Categories with a ``name``, a base instance and an instance set of size parameters [m],
        each generating a PyBullet body from its sizes and a named material.
    """


@hookspec
def binomap_perception_backends() -> list[Any]:
    """Register perception backends: (RGB-D, camera, text query) -> object mask -> point cloud [m].

    Returns:
        Backends with a ``name`` (e.g. ``sim``, ``geometric``, ``vlm``).
    """


@hookspec
def binomap_grasp_generators() -> list[Any]:
    """Register grasp generators: (object cloud, gripper geometry, obstacle cloud) -> ranked grasps.

    Returns:
        :class:`~binomap_core.grasping.GraspGenerator` objects with a ``name`` (e.g. ``antipodal``)
        whose ``generate(request)`` returns TCP poses [m] with their widths [m], contact points [m]
        and scores in [0, 1], best first, and whose ``generate_pairs(request, limit)`` returns
        bimanual pairs (left arm on the object's +y side).
    """


@hookspec
def binomap_task_planners() -> list[Any]:
    """Register task planners: (instruction, scene observation, catalogue) -> a task file.

    Returns:
        :class:`~binomap_core.runtime.instruct.base.TaskPlanner` objects with a ``name`` (e.g.
        ``grammar``) whose ``propose(request, critiques)`` returns the composer's ``TaskFile``,
        which ``binomap plan`` validates, checks and dry-runs before writing it.
    """


@hookspec
def binomap_hand_trackers() -> list[Any]:
    """Register hand trackers that yield per-frame 21-joint hands (OpenPose/MediaPipe order).

    Returns:
        Trackers with a ``name`` (e.g. ``keypoints``); joints as pixels and camera-frame 3D [m or
        non-metric], with handedness and confidence.
    """


@hookspec
def binomap_contact_verifiers() -> list[Any]:
    """Register contact verifiers that judge one candidate of the contact adjustment (Eq. 4).

    Returns:
        Verifiers with a ``name`` (e.g. ``sim``, ``manual``) returning success and a reason.
    """


@hookspec
def binomap_composer_steps() -> list[Any]:
    """Register step types of the YAML task composer (perceive, skill, check, sequence, ...).

    Returns:
        :class:`~binomap_core.runtime.compose.step_type.StepType` objects: a ``name`` (the YAML key
        that names the step type), a pydantic ``model`` of the step's YAML keys and a ``resolve``
        that checks them against the task (names, paths, bound variables) before anything moves.
    """


@hookspec
def binomap_composer_predicates() -> list[Any]:
    """Register predicates of the task composer: conditions on the world's state that a task's
    ``check`` steps and its steps' ``pre`` and ``post`` conditions name.

    Returns:
        :class:`~binomap_core.runtime.compose.predicates.Predicate` objects: a ``name``, the object
        arguments it takes (``object``, and ``other`` for a relation) and a judgement of a
        :class:`~binomap_core.scenes.state.WorldState` that returns a ``Verdict`` with evidence.
    """


@hookspec
def binomap_task_pairs() -> list[Any]:
    """Register object-task pairs: skill, object category, initial state and success predicate.

    Returns:
        Task pairs with a ``name``; predicates are judged on the settled physics state.
    """


@hookspec
def binomap_nominal_motions() -> list[Any]:
    """Register nominal motions: a bimanual task-space template per task pair, used only by the
    synthetic demonstrator and ``binomap nominal``, never by a skill at run time.

    Returns:
        Nominal motions with a ``name`` equal to the task pair they serve.
    """
