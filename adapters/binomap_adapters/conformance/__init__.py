"""The adapter conformance suite, shipped as a pytest plugin (``pytest --binomap-robot NAME``)."""
