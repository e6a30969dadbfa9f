"""binomap: bimanual non-prehensile manipulation primitives learned from one human demonstration.

The public data models live in :mod:`binomap_core.models`, the errors in
:mod:`binomap_core.errors`, and the plugin machinery in :mod:`binomap_core.plugins`.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("binomap")
except PackageNotFoundError:  # running from a source tree without an install
    __version__ = "0.0.0+source"
