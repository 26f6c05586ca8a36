"""drillrig: record, process and simulate towed hoe-drill test runs in one file format.

Two tiers, as in ObsPy and MNE-Python: pure array kernels (``drillrig.processing``
functions take arrays and a sample rate) and thin objects that carry metadata with the
data (:class:`drillrig.runfile.Run`).  The run-file schema is owned by
:mod:`drillrig.runfile`; nothing else writes HDF5 paths.
"""
from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("drillrig")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0.0.0+unknown"

from drillrig.errors import DrillrigError  # noqa: E402

__all__ = ["__version__", "DrillrigError"]
