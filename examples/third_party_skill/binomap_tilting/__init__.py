"""A third-party binomap skill: tilt a standing thin box onto its large face."""
