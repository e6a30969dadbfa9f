"""Keeping Python's cyclic garbage collector off the objects that live for the whole process.

A binomap process that has loaded its plugins, robot models and libraries (placo, open3d, scipy,
PyBullet) holds about 100 000 objects the collector tracks. Each full collection walks all of them
and takes 40-80 ms on a 2-core AMD EPYC, and it starts whenever enough new objects have
survived, in the middle of whatever runs then. :func:`freeze_long_lived` moves the objects alive
at that moment into the collector's permanent generation (:func:`gc.freeze`), so that later
collections walk only what was made after it. Nothing frozen is freed until the process ends;
call it once, after the start-up work, before the work whose latency matters.
"""

from __future__ import annotations

import gc


def freeze_long_lived() -> None:
    """Collect the garbage made so far, then freeze every object still alive (module docstring)."""
    gc.collect()
    gc.freeze()
