"""Motion planning: placo IK, ruckig timing, approach/retreat, grasp planning and safety checks."""
