"""The plugin object named by the ``binomap`` entry point (``binomap_tilting.plugin:PLUGIN``): the
skill, its size rule, its task pair and its nominal motion, registered exactly as the built-in
skills register theirs."""

from binomap_core.nominal import NominalMotion
from binomap_core.skill.package import SkillPackage
from binomap_tilting.nominal import build
from binomap_tilting.pair import TILTING_BOX
from binomap_tilting.rules import STROKE_SCALE
from binomap_tilting.skill import TiltingSkill

PLUGIN = SkillPackage(
    TiltingSkill,
    task_pairs=[TILTING_BOX],
    nominal_motions=[
        NominalMotion("tilting-box", build, "push the top edge along +x past the tipping point")
    ],
    size_rules=[STROKE_SCALE],
)
"""The tilting skill's hooks."""
