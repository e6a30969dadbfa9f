"""The runtime, the top layer: execution in physics, the sim verifier, learning, demo synthesis,
the benchmark and the ``binomap`` command line. It may import every layer below it; nothing below
imports it."""
