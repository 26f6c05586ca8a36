"""Package attributes that load on first use (PEP 562).

The ``drillrig`` command imports every stage's CLI module to build its parser; lazy
package attributes keep that from importing numba, scipy.signal and matplotlib before a
command actually runs.
"""
import importlib


def lazy_exports(package: str, exports: dict[str, str]):
    """``__getattr__`` for ``package`` that imports ``package.<exports[name]>`` on first use of ``name``."""
    def __getattr__(name):
        if name in exports:
            return getattr(importlib.import_module(f"{package}.{exports[name]}"), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")
    return __getattr__
