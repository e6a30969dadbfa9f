"""The ``binomap`` command line."""
