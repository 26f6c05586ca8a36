"""Package attributes that load on first use (PEP 562).

The ``drillrig`` command imports every stage's CLI module to build its parser; lazy
package attributes keep that from importing numba, scipy.signal and matplotlib before a
command actually runs.
"""
import importlib
import sys
import types


def lazy_exports(package: str, exports: dict[str, str]):
    """``__getattr__`` for ``package`` that imports ``package.<exports[name]>`` on first use of ``name``.

    An exported name that is also the name of the submodule it lives in (``comparison.compare``, the
    function, in ``comparison/compare.py``) stays the exported object: importing a submodule sets the
    package's attribute of that name to the module, which this refuses for such names, so
    ``from drillrig.comparison import compare`` is the function whichever was imported first (as when
    the package imported it eagerly).
    """
    def __getattr__(name):
        if name in exports:
            value = getattr(importlib.import_module(f"{package}.{exports[name]}"), name)
            if name == exports[name]:
                _ExportsOverSubmodules.bind(sys.modules[package], name, value)
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    shadowed = frozenset(k for k, v in exports.items() if k == v)
    if shadowed:
        module = sys.modules[package]
        module.__class__ = _ExportsOverSubmodules
        module._shadowed_submodules = shadowed
    return __getattr__


class _ExportsOverSubmodules(types.ModuleType):
    """A package whose exported ``name`` is never replaced by its submodule ``name``."""

    def __setattr__(self, name, value):
        if isinstance(value, types.ModuleType) and name in self.__dict__.get("_shadowed_submodules", ()):
            value = getattr(value, name)       # the submodule's own export of that name
        super().__setattr__(name, value)

    @staticmethod
    def bind(module, name, value):
        types.ModuleType.__setattr__(module, name, value)
