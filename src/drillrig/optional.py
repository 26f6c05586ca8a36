"""Optional dependencies ("extras"): what each one adds, and a clear error naming it when missing.

The core install (``pip install drillrig``) processes, simulates, compares and diagnoses.
The extras add:

===========  ==========================================  =====================================
extra        packages                                    for
===========  ==========================================  =====================================
``daq``      nidaqmx (with its gRPC support), grpcio     ``drillrig acquire``, ``drillrig simdaq``
``studies``  dask.distributed, pyarrow                   ``drillrig sweep``, ``process --workers N``
``tdms``     npTDMS                                      ``drillrig import``, ``export --to tdms``
``all``      all of the above
===========  ==========================================  =====================================
"""
from __future__ import annotations

import importlib
from types import ModuleType

from drillrig.errors import DrillrigError

__all__ = ["EXTRAS", "MissingDependencyError", "missing_extra", "optional_import", "require"]

# extra -> the top-level modules it provides
EXTRAS: dict[str, tuple[str, ...]] = {
    "daq": ("nidaqmx", "grpc"),
    "studies": ("dask", "distributed", "pyarrow"),
    "tdms": ("nptdms",),
}


class MissingDependencyError(DrillrigError, ImportError):
    """An optional dependency is not installed; the message names the extra that installs it."""


def optional_import(module: str, extra: str, purpose: str) -> ModuleType:
    """Import ``module`` from the optional ``extra``, or raise :class:`MissingDependencyError`.

    Parameters
    ----------
    module : str
        Dotted module name, e.g. ``"dask.distributed"``.
    extra : str
        The extra that installs it (a key of :data:`EXTRAS`).
    purpose : str
        What needs it, for the message (``"drillrig sweep"``).

    Returns
    -------
    module
        The imported module.
    """
    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise missing_extra(extra, purpose, e) from None


def missing_extra(extra: str, purpose: str, error: ImportError) -> MissingDependencyError:
    """The error to raise when an import of the optional ``extra`` failed with ``error``."""
    if extra not in EXTRAS:
        raise ValueError(f"unknown extra {extra!r}; known: {sorted(EXTRAS)}")
    return MissingDependencyError(f"{purpose} needs the optional dependencies of drillrig[{extra}] "
                                  f"({', '.join(EXTRAS[extra])}); {error}. Install them with: "
                                  f'pip install "drillrig[{extra}]"')


def require(extra: str, purpose: str) -> None:
    """Import every module of ``extra`` now, so a command fails before it starts work, not halfway."""
    for module in EXTRAS[extra]:
        optional_import(module, extra, purpose)
