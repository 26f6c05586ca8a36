"""What a run starts from, kept on disk across processes, so a fresh ``drillrig simulate`` starts at once.

The static equilibrium (thesis §3.5: a damped Newton solve, some seventy model evaluations; twice a
run, at the reference conditions that set the sidewall laws and at the run's own) and the opener's
force table (McKyes–Ali over 150 depths, each a scipy minimisation) depend only on the machine and
the code, yet took about 0.7 s, and the scipy.optimize import 0.2–0.5 s more, of every process.
:func:`memo` keeps each result as an ``.npz`` in :func:`cache_dir`, named by a hash of its inputs'
bytes and of the simulation package's source (so a changed model never reads an old result).
Files are written atomically (:func:`drillrig.utils.outputs.write_file`); a cache that cannot be
written or read is passed over, never an error: the result is computed as before.
"""
from __future__ import annotations

import functools
import hashlib
import io
import os
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

CACHE_ENV = "DRILLRIG_CACHE_DIR"
_PACKAGE = Path(__file__).resolve().parent


def cache_dir() -> Path:
    """``$DRILLRIG_CACHE_DIR``, else the user's cache folder (``%LOCALAPPDATA%\\drillrig\\Cache`` on
    Windows, ``$XDG_CACHE_HOME/drillrig`` or ``~/.cache/drillrig`` elsewhere), ``/rest`` below it."""
    given = os.environ.get(CACHE_ENV)
    if given:
        base = Path(given)
    elif os.name == "nt" and os.environ.get("LOCALAPPDATA"):
        base = Path(os.environ["LOCALAPPDATA"]) / "drillrig" / "Cache"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "drillrig"
    return base / "rest"


@functools.lru_cache(maxsize=1)
def code_stamp() -> str:
    """A hash of every module of the simulation package (none changes while a process runs)."""
    h = hashlib.sha256()
    for path in sorted(_PACKAGE.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def key_of(kind: str, *parts: bytes | str | float) -> str:
    """The file name of ``kind``'s result for these inputs (arrays given as their ``tobytes()``)."""
    h = hashlib.sha256(code_stamp().encode())
    for part in (kind, *parts):
        h.update(part if isinstance(part, bytes) else repr(part).encode())
        h.update(b"\0")
    return f"{kind}-{h.hexdigest()[:32]}.npz"


def load(name: str) -> dict[str, np.ndarray] | None:
    try:
        with np.load(cache_dir() / name, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError):      # absent, unreadable or cut short: compute it again
        return None


def store(name: str, arrays: Mapping[str, np.ndarray]) -> None:
    from drillrig.utils.errors import DrillrigError
    from drillrig.utils.outputs import write_file

    buf = io.BytesIO()
    np.savez(buf, **arrays)
    try:
        folder = cache_dir()
        folder.mkdir(parents=True, exist_ok=True)
        write_file(folder / name, buf.getvalue(), "the simulator's rest cache")
    except (OSError, DrillrigError):             # read-only or full: the next process computes it again
        pass


def memo(name: str, compute: Callable[[], Mapping[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """``compute()``'s arrays, read from the cache file ``name`` (:func:`key_of`) when it is there."""
    found = load(name)
    if found is None:
        found = {k: np.asarray(v) for k, v in compute().items()}
        store(name, found)
    return found
