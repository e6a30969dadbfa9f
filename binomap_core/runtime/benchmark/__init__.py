"""The success-rate benchmark: learned primitives adapted to seeded placements and unseen instances,
run in physics (``binomap bench``), and the single run of ``binomap execute``."""
