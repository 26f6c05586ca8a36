"""Run Python in a fresh interpreter with some modules made unimportable (a meta-path blocker).

Used to check that drillrig imports without POSIX-only modules (as on Windows) and that the
core install works without the optional extras.  Kept out of conftest.py so test modules
import it by a unique name.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

# The blocker, prepended to the code run in the child.  argv[1]: comma-separated top-level
# module names; argv[2]: "drillrig" to block only imports made by drillrig's own modules (a
# third-party or stdlib module may branch on the platform itself), "any" to block every import.
BLOCKER = r'''
import importlib.abc, sys

_BLOCKED = set(sys.argv[1].split(",")) - {""}
_ONLY_DRILLRIG = sys.argv[2] == "drillrig"


class _Blocker(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] not in _BLOCKED:
            return None
        if _ONLY_DRILLRIG:
            frame = sys._getframe(1)
            while frame is not None and frame.f_globals.get("__name__", "").startswith(("importlib", "_frozen")):
                frame = frame.f_back
            importer = frame.f_globals.get("__name__", "") if frame is not None else ""
            if not importer.startswith("drillrig"):
                return None
        raise ModuleNotFoundError(f"No module named {name!r} (blocked by the test)", name=name)


for _m in list(sys.modules):
    if _m.split(".")[0] in _BLOCKED and not _ONLY_DRILLRIG:
        del sys.modules[_m]
sys.meta_path.insert(0, _Blocker())
'''

# Names in drillrig's modules bound to a blocked module or to what one defines: a module-level import the
# blocker cannot see, because the module was in sys.modules already (``subprocess`` loads ``fcntl``, and a
# later ``import fcntl`` is then served from the cache).  ``posix``'s functions are also ``os``'s: only
# the module itself counts for it.
BOUND_SCAN = r'''
import types


def blocked_names():
    bound = {}
    for module_name, module in list(sys.modules.items()):
        if not module_name.startswith("drillrig") or module is None:
            continue
        for key, value in vars(module).items():
            is_module = isinstance(value, types.ModuleType)
            try:
                origin = value.__name__ if is_module else getattr(value, "__module__", None)
            except Exception:  # noqa: BLE001 -- an object that does not say where it comes from
                origin = None
            top = origin.split(".")[0] if isinstance(origin, str) else ""
            if top in _BLOCKED and (is_module or top != "posix"):
                bound.setdefault(module_name, []).append(key)
    return bound
'''

# Imports every module of the drillrig package; prints {"ok": [...], "failed": {module: error},
# "bound": {module: [names]}} (BOUND_SCAN).
IMPORT_ALL = BOUND_SCAN + r'''
import importlib, json, pkgutil
import drillrig

ok, failed = [], {}
for info in pkgutil.walk_packages(drillrig.__path__, "drillrig."):
    try:
        importlib.import_module(info.name)
        ok.append(info.name)
    except BaseException as e:  # noqa: BLE001 -- reported to the test
        failed[info.name] = f"{type(e).__name__}: {e}"
print(json.dumps({"ok": ok, "failed": failed, "bound": blocked_names()}))
'''


def run_blocked(code: str, blocked, *, only_drillrig: bool = False, cwd=None, timeout: float = 300.0,
                env: dict | None = None) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh ``python -c`` with ``blocked`` top-level modules unimportable."""
    return subprocess.run([sys.executable, "-c", BLOCKER + code, ",".join(blocked),
                           "drillrig" if only_drillrig else "any"],
                          capture_output=True, text=True, cwd=cwd, timeout=timeout,
                          env={**os.environ, **(env or {})})


def import_all_blocked(blocked, *, only_drillrig: bool = False) -> dict:
    """Import every drillrig module with ``blocked`` unimportable: ``{"ok": [...], "failed": {...}}``."""
    proc = run_blocked(IMPORT_ALL, blocked, only_drillrig=only_drillrig)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])
