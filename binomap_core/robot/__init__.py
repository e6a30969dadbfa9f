"""The robot description: what a dual-arm embodiment declares (:class:`ArmSpec`, the
:class:`RobotAdapter` ABC) and the task frame its primitives are written in.

This is ground-layer data: planners, adapters, skills and the runtime all read it, and it imports
nothing above the data models.
"""
