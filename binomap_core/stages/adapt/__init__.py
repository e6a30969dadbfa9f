"""Stage 3, adaptation (paper Sec. III-C end and III-D, Eq. 5): the maths that makes a learned
primitive fit a new placement and a new instance of its object category.

- :mod:`.settings`: :class:`~.settings.AdaptSettings`, stage 3's bounds and rule names.
- :mod:`.placement`: instance level. o_new is compared with o_base (the primitive's
  ``base_cloud``) by ICP, and every waypoint of both arms is moved by (dx, dy) and, where the object's
  yaw matters (box, bottle, basket, mug), rotated by the yaw about o_base's centroid.
- :mod:`.measure`: Eq. 5. The horizontal slice of o_new at the initial contact height gives the
  characteristic dimension along the measuring direction; δ_size is its difference from o_base's.
  Both objects' heights, lengths and depths are measured too.
- :mod:`.size_rules`: how δ_size modulates the verified primitive, applied once, non-iteratively
  (the named :class:`~.size_rules.SizeRule` objects: ``primary_scale``, ``symmetric``,
  ``proportional``, ``approach_shift``, ``pivot_frame``).
- :mod:`.following`: beyond the paper, how the contact height follows the height ratio
  H_new / H_base (``shift``, ``scale``, ``turned``) and the motion follows the depth ratio across
  the measuring direction (``offset``, ``scale``), as named :class:`~.following.FollowingRule`
  objects.
- :mod:`.plugin`: registers the built-in rules through the hooks ``binomap_size_rules``,
  ``binomap_height_rules`` and ``binomap_depth_rules``.

Every function works in the primitive's task frame (table top at z = 0). The orchestration that
asks a skill which rules apply (``adapt``, ``adapt_instance``, ``adapt_category``) is
:mod:`binomap_core.skill.adapt`.
"""
