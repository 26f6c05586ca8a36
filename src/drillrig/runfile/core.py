"""The run file's HDF5 layout: writer, reader and the result transaction (schema v1, docs/schema.md).

Every stage reads and writes runs through :mod:`drillrig.runfile`; nothing else spells an HDF5
path.  This module owns the paths, h5py and the root, ``/meta``, ``/raw``, ``/events`` and
``/processed`` groups; what ``/analysis/<kind>`` and ``/truth`` hold is given by their typed
objects (:mod:`drillrig.runfile.analysis`, :mod:`drillrig.runfile.truth`) as plain
``({dataset: (array, attrs)}, attrs)`` forms, which this module writes and reads.

Layout::

    /                 attrs schema, schema_version, source, software_version, created_utc
    /meta             attrs run_id, speed_mps, hydraulic_pressure_kpa, depth_mm, free-form ones
    /meta/daq_config  the DAQ config YAML, verbatim (attr filename)
    /meta/calibrations/<table>   each calibration table used, verbatim
    /raw/<channel>    raw samples, attrs units, sample_rate_hz, physical_channel, sensor, t0_s (dead, dead_reason)
    /events           parallel datasets t_s, sample_index, kind, message (appendable)
    /processed        attrs sample_rate_hz=100, t_start, t_end, provenance; one dataset per signal
    /analysis/<kind>  psd, variance, coherence, band_power, peak_contribution (analysis.py)
    /truth            simulated runs only: what the simulation knows (truth.py)

Writers: :class:`RunWriter` creates a run (acquisition streams into it, the simulator
fills it); :func:`write_results` replaces ``/processed`` and ``/analysis`` of an
existing run so that a crash part-way leaves the raw data and earlier results intact.
Reader: :func:`open_run` returns a :class:`Run`.
"""
from __future__ import annotations

import json
import logging
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from drillrig.runfile import guardian
from drillrig.runfile.safeio import (
    GuardedFile,
    RunBusyError,
    WriterLock,
    describe_holder,
    journal_path,
    lock_path,
    replay_journal,
)
from drillrig.runfile.superblock import SuperblockError, clear_status_flags, read_superblock
from drillrig.utils.constants import PROCESSED_RATE_HZ
from drillrig.utils.errors import RunFileError
from drillrig.utils.outputs import refuse_link
from drillrig.utils.shell import shell_command
from drillrig.utils.validate import check_number, check_run_conditions, parse_yaml

log = logging.getLogger(__name__)

SCHEMA = "drillrig.run"
SCHEMA_VERSION = 1
SOURCES = ("acquired", "simulated", "imported")
# what compare and process say of a run simulate wrote without /analysis (Run.simulated_without_analysis)
NO_ANALYSIS_ADVICE = ("it was simulated with --no-analysis, so it has no /analysis, and a simulated run has no /raw "
                      "channels to process; simulate it again without --no-analysis")
REQUIRED_META = ("run_id", "speed_mps", "hydraulic_pressure_kpa", "depth_mm")

_META, _RAW, _EVENTS, _PROCESSED, _ANALYSIS, _TRUTH = "meta", "raw", "events", "processed", "analysis", "truth"
TIME = "time_s"   # /processed's time axis (s): a dimension scale of every signal
_DAQ_CONFIG, _CALIBRATIONS = "daq_config", "calibrations"
_STAGING = "_staging"
_EVENT_FIELDS = ("t_s", "sample_index", "kind", "message")
EVENT_IO_ERROR, EVENT_RECOVERED = "io_error", "recovered"
EVENT_DEAD_CHANNEL = "dead_channel"     # a raw channel that holds no measurement (RunWriter.flag_dead_channel)
WRITE_RESERVE_BYTES = 1 << 20      # a writer stops this far from a full disk, so the file can still be closed
PENDING_LIMIT_BYTES = 16 << 20     # a stream writes its appends at least this often, flush or not
LOCK_WAIT_S = 2.0                  # how long a new writer waits for another's lock (a reader probing it)
RESULTS_LOCK_WAIT_S = 60.0         # how long writing results waits for another writer of the same file
# Fixed-length strings: appendable under SWMR, where variable-length data is not.
_EVENT_KIND_DTYPE, _EVENT_MESSAGE_DTYPE = "S32", "S240"


def _software_version() -> str:
    from drillrig import __version__

    return __version__


def _utc_now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _attr_value(v: Any) -> Any:
    """Convert a Python value to something h5py stores as an attribute (dicts and lists as JSON)."""
    if isinstance(v, (dict, list, tuple)) and not (isinstance(v, (list, tuple)) and v and
                                                   all(isinstance(x, (int, float)) for x in v)):
        return json.dumps(v)
    if v is None:
        return "null"
    return v


def _read_attr(v: Any) -> Any:
    if isinstance(v, bytes):
        v = v.decode()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return v


# attributes HDF5 dimension scales keep on datasets (h5py's Dataset.dims manages them, drillrig does not read them)
DIMENSION_SCALE_ATTRS = frozenset({"CLASS", "NAME", "DIMENSION_LIST", "DIMENSION_LABELS", "REFERENCE_LIST",
                                   "_Netcdf4Dimid", "_Netcdf4Coordinates"})


def _attrs_dict(obj) -> dict[str, Any]:
    return {k: _read_attr(v) for k, v in obj.attrs.items() if k not in DIMENSION_SCALE_ATTRS}


def _set_attrs(obj, attrs: Mapping[str, Any]) -> None:
    for k, v in attrs.items():
        v = _attr_value(v)
        if k in obj.attrs and _same_value(_read_attr(obj.attrs[k]), v):
            continue   # rewriting an unchanged string leaves its old copy in the global heap: the file grows
        obj.attrs[k] = v


def _same_value(old: Any, new: Any) -> bool:
    try:
        return bool(np.array_equal(np.asarray(old), np.asarray(new))) and type(old) is type(_read_attr(new))
    except (TypeError, ValueError):
        return False


def _string_dataset(group, name: str, text: str, **attrs):
    if name in group:
        del group[name]
    ds = group.create_dataset(name, data=text, dtype=h5py.string_dtype())
    _set_attrs(ds, attrs)
    return ds


def _append_event(ev, t_s: float, kind: str, message: str = "", sample_index: int = -1) -> None:
    n = ev["t_s"].shape[0]
    values = (float(t_s), int(sample_index), kind.encode()[:32], message.encode()[:240])
    for f, v in zip(_EVENT_FIELDS, values):
        ev[f].resize((n + 1,))
        ev[f][n] = v


def _check_meta(path, meta: Mapping[str, Any]) -> None:
    missing = [k for k in REQUIRED_META if k not in meta]
    if missing:
        raise RunFileError(f"{path}: run metadata lacks {missing} (required: {list(REQUIRED_META)})")
    check_run_conditions(meta, str(path), exc=RunFileError)


def check_new_run_path(path: str | os.PathLike, *, overwrite: bool = False,
                       reads: Mapping[str, str | os.PathLike | None] | None = None) -> Path:
    """Check that a run file can be created at ``path`` before anything is recorded.

    The directory must exist; ``path`` must not be a symbolic link (drillrig never writes
    through one, dangling or not) nor a directory, and may exist only with ``overwrite``, and
    never be one of the files the command reads (``reads``) nor one another process is writing.

    Parameters
    ----------
    path : str or os.PathLike
        Where the run file is to be created.
    overwrite : bool
        An existing file may be replaced.
    reads : mapping of str to path-like, optional
        What the command reads (its option, e.g. ``"--like"``) -> the file, None where not given.

    Returns
    -------
    pathlib.Path
        ``path`` as a Path.

    Raises
    ------
    drillrig.utils.errors.RunFileError
        Naming the path and what to do.
    """
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if path.is_symlink():
        raise RunFileError(f"{path}: is a symbolic link (to {os.readlink(path)}); drillrig does not write run "
                           f"files through links. Give the real path, or remove the link.")
    if not parent.is_dir():
        raise RunFileError(f"{path}: directory {parent} does not exist; create it first "
                           f"({shell_command(['mkdir', '-p', str(parent)])})")
    if path.is_dir():
        raise RunFileError(f"{path}: is a directory; give a file name such as {path / 'run.h5'}")
    for option, source in (reads or {}).items():
        if source is not None and path.exists() and Path(source).is_file() and os.path.samefile(path, source):
            raise RunFileError(f"{path}: is the run {option} reads: writing the new run there would destroy it, "
                               f"--overwrite or not. Give another --out.")
    if path.exists() and not overwrite:
        raise RunFileError(f"{path}: exists already; choose another name or pass overwrite (--overwrite)")
    holder = WriterLock.holder(path) if path.exists() else None
    if holder is not None:     # said now, before a recording starts (or a simulation runs) for nothing
        raise RunBusyError(f"{path}: is being written by {describe_holder(holder)}; --overwrite cannot replace "
                           f"it while that goes on. Give another --out, or wait until it has finished.")
    if not os.access(parent, os.W_OK):
        raise RunFileError(f"{path}: directory {parent} is not writable; record elsewhere")
    return path


class RunWriter:
    """Create a run file and fill it.  Use as a context manager.

    A run file is built beside its name (``NAME.partial``) and renamed into place when it is
    complete, so a crash never leaves a half-made file under the real name and ``overwrite``
    keeps the old file until the new one exists.  ``streaming=True`` suits acquisition:
    define the channels, call :meth:`start_streaming` (SWMR mode, only appends from then on);
    appends are kept in memory and written together at each :meth:`flush`, so the channels on
    disk always hold equal counts, and the file is in place from the first flush that holds
    data.  After a crash at any moment it holds every sample up to the last flush (see
    :func:`recover_run`).  Raw channels carry Fletcher-32 checksums; a write that fails
    (a full disk) stops the writer cleanly with :class:`RunFileError` and keeps what was
    flushed, with an ``io_error`` event.

    Parameters
    ----------
    path : str or os.PathLike
        The run file to create.
    source : {"acquired", "simulated", "imported"}
        Where the data come from.
    meta : mapping
        ``/meta``: at least ``run_id``, ``speed_mps`` (m/s), ``hydraulic_pressure_kpa`` (kPa) and
        ``depth_mm`` (mm).
    daq_config_text : str, optional
        The DAQ config, stored verbatim.
    daq_config_name : str
        Where the config came from.
    calibrations : mapping of str to str, optional
        Calibration table name → its YAML text, stored verbatim.
    overwrite : bool
        Replace an existing file (once the new one is complete).
    streaming : bool
        Acquisition: SWMR appends flushed together (above).
    reserve_bytes : int
        A write that would leave less free disk space (bytes) stops the writer cleanly first.
    """

    def __init__(self, path: str | os.PathLike, *, source: str, meta: Mapping[str, Any],
                 daq_config_text: str | None = None, daq_config_name: str = "",
                 calibrations: Mapping[str, str] | None = None, overwrite: bool = False,
                 streaming: bool = False, reserve_bytes: int = WRITE_RESERVE_BYTES):
        self.path = Path(path)
        if source not in SOURCES:
            raise RunFileError(f"{self.path}: source {source!r} is not one of {list(SOURCES)}")
        _check_meta(self.path, meta)
        check_new_run_path(self.path, overwrite=overwrite)
        self.streaming = streaming
        self._lock = WriterLock(self.path).acquire(timeout_s=LOCK_WAIT_S)
        self._h = None
        # a stream goes straight to its name unless an old file is to be kept until it holds data
        self._work = self.path if streaming and not self.path.exists() else partial_path(self.path)
        try:
            _drop_leftover_partial(self._work if self._work != self.path else None)
        except BaseException:
            self._lock.release()
            raise
        try:
            guardian.watch(self._work)
            self._gf = GuardedFile(self._work, "w+b", reserve_bytes=reserve_bytes, fsync_on_flush=streaming)
            self._h = _create_h5(self._gf)
        except BaseException:
            self._discard()
            raise
        self.failure: str | None = None
        self.recovery: Recovery | None = None     # what closing repaired after a failed write
        self._pending: dict[str, list[np.ndarray]] = {}
        self._pending_events: list[tuple] = []
        self._ds: dict[str, h5py.Dataset] = {}
        self._raw_len: dict[str, int] = {}
        self._after_stream: dict[str, dict] = {}     # raw channel -> attributes SWMR holds back until close
        try:
            self._guarded(self._write_skeleton, source, meta, daq_config_text, daq_config_name, calibrations)
        except BaseException:
            self._discard()
            raise

    def _write_skeleton(self, source, meta, daq_config_text, daq_config_name, calibrations) -> None:
        h = self._h
        _set_attrs(h, {"schema": SCHEMA, "schema_version": SCHEMA_VERSION, "source": source,
                       "software_version": _software_version(), "created_utc": _utc_now()})
        m = h.create_group(_META)
        _set_attrs(m, meta)
        if daq_config_text is not None:
            _string_dataset(m, _DAQ_CONFIG, daq_config_text, filename=str(daq_config_name))
        cg = m.create_group(_CALIBRATIONS)
        for name, text in (calibrations or {}).items():
            _string_dataset(cg, name, text)
        ev = h.create_group(_EVENTS)
        for f, dt in zip(_EVENT_FIELDS, ("f8", "i8", _EVENT_KIND_DTYPE, _EVENT_MESSAGE_DTYPE)):
            ev.create_dataset(f, shape=(0,), maxshape=(None,), dtype=dt, chunks=(256,))
        h.create_group(_RAW)

    # -- raw channels -------------------------------------------------------------------
    def add_raw_channel(self, name: str, *, units: str, sample_rate_hz: float, physical_channel: str = "",
                        sensor: str = "", dtype: str = "f8", chunk_samples: int = 8192,
                        compression: str | None = None, shuffle: bool = False, **attrs) -> None:
        raw = self._h[_RAW]
        if name in raw:
            raise RunFileError(f"{self.path}: raw channel {name!r} defined twice")
        # Fletcher-32: a damaged chunk is reported, never read as data; NaN fill: a sample that
        # was never written cannot pass for a measured 0.0
        fill = np.nan if np.dtype(dtype).kind == "f" else None
        # shuffle (byte-transposing each chunk before compression) shrinks noisy float data a further ~20 %
        ds = self._guarded(raw.create_dataset, name, shape=(0,), maxshape=(None,), dtype=dtype,
                           chunks=(chunk_samples,), compression=compression, shuffle=shuffle, fletcher32=True,
                           fillvalue=fill)
        _set_attrs(ds, {"units": units, "sample_rate_hz": float(sample_rate_hz),
                        "physical_channel": physical_channel, "sensor": sensor, "t0_s": 0.0, **attrs})
        self._ds[name] = ds
        self._raw_len[name] = 0

    def append_raw(self, name: str, samples: np.ndarray) -> None:
        if name not in self._ds:
            raise RunFileError(f"{self.path}: no raw channel {name!r}; defined: {sorted(self._raw_len)}")
        self._pending.setdefault(name, []).append(np.asarray(samples).ravel())
        self._raw_len[name] += np.asarray(samples).size
        if not self.streaming or sum(a.nbytes for v in self._pending.values() for a in v) > PENDING_LIMIT_BYTES:
            self._write_pending()

    def append_raw_block(self, block: Mapping[str, np.ndarray]) -> None:
        for name, samples in block.items():
            self.append_raw(name, samples)

    def write_raw(self, name: str, samples: np.ndarray, **channel_attrs) -> None:
        """Define a raw channel and write all its samples at once."""
        self.add_raw_channel(name, **channel_attrs)
        self.append_raw(name, samples)

    def raw_samples_written(self, name: str) -> int:
        return self._raw_len[name]

    def flag_dead_channel(self, name: str, reason: str) -> None:
        """Mark ``/raw/<name>`` as holding no measurement (``dead = 1``, ``dead_reason``) and record a
        ``dead_channel`` event, not tied to a sample.

        Parameters
        ----------
        name : str
            A raw channel already written.
        reason : str
            Why, in words (e.g. ``"the recording declares it with no samples"``).
        """
        if name not in self._ds:
            raise RunFileError(f"{self.path}: no raw channel {name!r}; defined: {sorted(self._raw_len)}")
        attrs = {"dead": 1, "dead_reason": reason}
        if self._h.swmr_mode:    # a SWMR writer may only append: written once the stream is closed (close)
            self._after_stream[name] = attrs
        else:
            self._guarded(_set_attrs, self._ds[name], attrs)
        self.add_event(0.0, EVENT_DEAD_CHANNEL, f"{name}: {reason}")

    # -- events, meta, truth ------------------------------------------------------------
    def add_event(self, t_s: float, kind: str, message: str = "", sample_index: int = -1) -> None:
        self._pending_events.append((t_s, kind, message, sample_index))
        if not self.streaming:
            self._write_pending()

    def set_meta(self, **attrs) -> None:
        self._guarded(_set_attrs, self._h[_META], attrs)

    def set_root_attrs(self, **attrs) -> None:
        self._guarded(_set_attrs, self._h, attrs)

    def write_truth(self, truth) -> None:
        """Write ``/truth`` from a :class:`~drillrig.runfile.truth.SimulationTruth` (its ``to_hdf5()``
        form; dataset names with ``/`` make sub-groups, e.g. ``terrain/opener_1``)."""
        datasets, attrs = truth.to_hdf5()

        def write():
            if _TRUTH in self._h:
                raise RunFileError(f"{self.path}: /truth written twice")
            t = self._h.create_group(_TRUTH)
            _set_attrs(t, attrs)
            # uncompressed: the model's states are noise-like floats, which gzip shrank by 6 % for 20x the
            # time (0.8 s of a loaded 40-s simulate)
            for name, (data, a) in datasets.items():
                ds = t.create_dataset(name, data=np.asarray(data))
                _set_attrs(ds, a)
        self._guarded(write)

    # -- streaming ------------------------------------------------------------------------
    def start_streaming(self) -> None:
        """Switch to SWMR mode: after this only appends to existing datasets are allowed."""
        if not self.streaming:
            raise RunFileError(f"{self.path}: start_streaming needs RunWriter(..., streaming=True)")
        self._guarded(setattr, self._h, "swmr_mode", True)

    def flush(self) -> None:
        """Write what was appended since the last flush, all channels and events together, and make it durable."""
        self._write_pending()
        self._guarded(self._h.flush)
        if self._work != self.path and any(self._raw_len.values()):
            self._move_into_place()

    def _write_pending(self) -> None:
        def write():
            for name, parts in self._pending.items():
                ds, x = self._ds[name], np.concatenate(parts)
                n0 = ds.shape[0]
                ds.resize((n0 + x.size,))
                ds[n0:] = x
            self._pending.clear()
            for t_s, kind, message, sample_index in self._pending_events:
                _append_event(self._h[_EVENTS], t_s, kind, message, sample_index)
            self._pending_events.clear()
        if self._pending or self._pending_events:
            self._guarded(write)

    def _move_into_place(self) -> None:
        """The stream holds data: replace the old file (close, rename, reopen: Windows renames closed files only)."""
        self._h.close()
        self._gf.close()
        os.replace(self._work, self.path)
        guardian.watch(self.path)
        guardian.unwatch(self._work)
        self._work = self.path
        self._gf = GuardedFile(self.path, "r+b", reserve_bytes=self._gf.reserve_bytes, fsync_on_flush=True)
        self._h = _open_h5_rw(self._gf)
        self._h.swmr_mode = True
        self._ds = {name: self._h[_RAW][name] for name in self._ds}

    def _guarded(self, fn, *args, **kw):
        """Run an HDF5 write; once the disk refused one, stop cleanly (no further writes) with one error."""
        if self.failure is not None:
            raise RunFileError(self.failure)
        try:
            out = fn(*args, **kw)
        except (OSError, RuntimeError) as e:
            if self._gf.failure is None:
                raise RunFileError(f"{self.path}: writing failed: {e}") from None
            out = None
        if self._gf.failure is not None:
            self.failure = (f"{self.path}: writing failed: {self._gf.failure.strerror or self._gf.failure}; "
                            f"the file keeps what was flushed before")
            raise RunFileError(self.failure)
        return out

    # -- closing ------------------------------------------------------------------------------
    def close(self) -> None:
        """Flush and close; after a failed write, close without writing and repair the file as after a crash."""
        if self._h is None:
            return
        if self.failure is None:
            try:
                self.flush()
            except RunFileError:
                pass
        failed = self.failure is not None or self._gf.failure is not None
        try:
            self._h.close()           # after a failure HDF5 writes only to memory (GuardedFile)
        except (OSError, RuntimeError):
            failed = True
        self._gf.close()
        self._h = None
        if self._gf.failure is not None and self.failure is None:    # refused while closing
            why = self._gf.failure.strerror or self._gf.failure
            failed, self.failure = True, f"{self.path}: closing failed: {why}; the file keeps what was flushed before"
        if not failed and self._after_stream:
            failed = not self._write_after_stream()
        if failed and self._work != self.path:    # the first data never reached the disk: keep the old file
            self._release(remove=True)
            return
        if failed:
            self.recovery = recover_run(self._work, holding_lock=True, quiet=True,
                                        event=(EVENT_IO_ERROR, self.failure or "writing failed"))
        elif self._work != self.path:
            os.replace(self._work, self.path)
        self._release(remove=False)

    def _discard(self) -> None:
        """Close and remove what was made (a failed start, or an exception before a built file was complete)."""
        if self._h is not None:
            try:
                self._h.close()
            except (OSError, RuntimeError):
                pass
            self._h = None
        if getattr(self, "_gf", None) is not None:
            self._gf.close()
        self._release(remove=True)

    def _write_after_stream(self) -> bool:
        """Write the attributes a SWMR stream held back into the closed file; False (``failure`` set) when the disk
        refused them, the file then repaired as after a failed write."""
        gf = GuardedFile(self._work, "r+b", reserve_bytes=self._gf.reserve_bytes, fsync_on_flush=True)
        try:
            h = _open_h5_rw(gf)
            try:
                for name, attrs in self._after_stream.items():
                    _set_attrs(h[_RAW][name], attrs)
            finally:
                h.close()
        except (OSError, RuntimeError) as e:
            self.failure = f"{self.path}: closing failed: {gf.failure or e}; the file keeps what was flushed before"
        finally:
            gf.close()
        if gf.failure is not None and self.failure is None:
            self.failure = (f"{self.path}: closing failed: {gf.failure.strerror or gf.failure}; the file keeps what "
                            f"was flushed before")
        return self.failure is None

    def _release(self, *, remove: bool) -> None:
        """Let go of the work file (the run itself, or its ``.partial`` twin): delete it if ``remove``,
        stop the guardian watching it, free the writer's lock."""
        if remove:
            try:
                os.unlink(self._work)
            except OSError:
                pass
        guardian.unwatch(self._work)
        self._lock.release()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc):
        if exc_type is not None and self._work != self.path:
            self._discard()       # an exception inside the with block: a half-made file replaces nothing
        else:
            self.close()


def is_netcdf4_export(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a netCDF-4 file (HDF5 with netCDF's ``_NCProperties``) and not a run file: an
    earlier ``drillrig export --to netcdf`` that a new export may replace (a run file never is).

    Parameters
    ----------
    path : str or os.PathLike
        The file to look at (it is only read).

    Returns
    -------
    bool
        True for a netCDF-4 file that is not a run file; False otherwise, or when it cannot be read.
    """
    from drillrig.utils.validate import starts_as_hdf5

    path = Path(path)
    if not (path.is_file() and starts_as_hdf5(path)):
        return False
    try:
        with h5py.File(path, "r") as h:
            return "_NCProperties" in h.attrs and "schema" not in h.attrs
    except OSError:
        return False


def _drop_leftover_partial(work: Path | None) -> None:
    """A ``NAME.partial`` a killed writer left (the caller holds the run's lock, so nobody builds it now) is
    removed; a link there is refused, named, never written through."""
    if work is None:
        return
    refuse_link(work)
    try:
        os.unlink(work)
    except FileNotFoundError:
        pass


def partial_path(path: Path) -> Path:
    """Where a run file is built before it is renamed into place.

    Parameters
    ----------
    path : pathlib.Path
        The run file's final path.

    Returns
    -------
    pathlib.Path
        ``path`` with ``.partial`` appended.
    """
    return path.with_name(path.name + ".partial")


def _open_h5_rw(fileobj) -> h5py.File:
    return h5py.File(fileobj, "r+", libver=("v110", "v110"))


def _create_h5(fileobj) -> h5py.File:
    # HDF5 1.10 formats (SWMR, the superblock's open-for-write mark, persistent free space) and no
    # newer ones, so MATLAB and HDFView built on HDF5 1.10+ read every run file; freed space is
    # remembered across sessions so that re-processing reuses the space of earlier results
    return h5py.File(fileobj, "w", libver=("v110", "v110"), fs_strategy="fsm", fs_persist=True)


# ---------------------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ChannelStats:
    """Metadata that travels with a raw channel (as ObsPy's ``Trace.stats``).

    Parameters
    ----------
    channel : str
        The channel's name in ``/raw``.
    units : str
        Raw units (``V``, ``A``, ``V/V``).
    sample_rate_hz : float
        Sample rate (Hz).
    n_samples : int
        Samples recorded.
    physical_channel : str
        DAQmx physical channel (``cDAQ1Mod1/ai0``).
    sensor : str
        The sensor's calibration table name.
    t0_s : float
        Time of the first sample (s).
    extra : dict
        Any other attributes of the channel.
    """

    channel: str
    units: str
    sample_rate_hz: float
    n_samples: int
    physical_channel: str = ""
    sensor: str = ""
    t0_s: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        return self.n_samples / self.sample_rate_hz

    @property
    def dead_reason(self) -> str | None:
        """Why the channel holds no measurement, when it was flagged dead (:meth:`RunWriter.flag_dead_channel`);
        None for a live channel."""
        if not int(self.extra.get("dead", 0) or 0):
            return None
        return str(self.extra.get("dead_reason", "")) or "flagged dead"


@dataclass(frozen=True)
class RawChannel:
    """A raw channel's samples and metadata.

    Parameters
    ----------
    data : ndarray
        The samples (read-only), in ``stats.units``.
    stats : ChannelStats
        Its metadata.
    """

    data: np.ndarray
    stats: ChannelStats

    def times(self) -> np.ndarray:
        return self.stats.t0_s + np.arange(self.data.size) / self.stats.sample_rate_hz


@dataclass(frozen=True)
class ProcessedSignals:
    """The ``/processed`` group: 100 Hz signals in SI units on a common time base.

    Parameters
    ----------
    signals : dict of str to ndarray
        Canonical signal → samples over the steady window (SI units).
    signal_attrs : dict of str to dict
        Signal → its attributes (``units``, ``frame``, ``raw_channel`` …).
    attrs : dict
        The group's attributes: ``t_start``, ``t_end``, ``t0_s`` (s), ``sample_rate_hz`` (Hz) …
    """

    signals: dict[str, np.ndarray]
    signal_attrs: dict[str, dict]
    attrs: dict

    @property
    def sample_rate_hz(self) -> float:
        return float(self.attrs["sample_rate_hz"])

    @property
    def t_start(self) -> float:
        return float(self.attrs["t_start"])

    @property
    def t_end(self) -> float:
        return float(self.attrs["t_end"])

    def units(self, name: str) -> str:
        return self.signal_attrs[name].get("units", "")

    def times(self) -> np.ndarray:
        n = len(next(iter(self.signals.values()))) if self.signals else 0
        return self.attrs.get("t0_s", self.t_start) + np.arange(n) / self.sample_rate_hz

    def to_dataframe(self):
        import pandas as pd

        df = pd.DataFrame(self.signals, index=pd.Index(self.times(), name="t_s"))
        df.attrs["units"] = {n: self.units(n) for n in self.signals}
        return df

    @classmethod
    def from_datasets(cls, datasets: Datasets, attrs: Mapping[str, Any]) -> ProcessedSignals:
        """From ``{signal: (samples, attrs)}`` and the group attrs."""
        return cls({k: d for k, (d, _) in datasets.items()}, {k: dict(a) for k, (_, a) in datasets.items()},
                   dict(attrs))

    def to_hdf5(self) -> tuple[dict[str, tuple[np.ndarray, dict]], dict]:
        """``({signal: (float64 samples, attrs)}, group attrs)``, the form :func:`write_results` writes."""
        return ({k: (np.asarray(v, dtype=np.float64), dict(self.signal_attrs.get(k, {})))
                 for k, v in self.signals.items()}, {"sample_rate_hz": PROCESSED_RATE_HZ, **self.attrs})


def _open_h5(path: Path) -> h5py.File:
    """Open a run file for reading, whatever state its last writer left it in.

    A file marked open-for-write is read in SWMR mode while its writer lives (a recording in
    progress); if the writer is gone (killed, crashed, power lost) the file is repaired first
    (:func:`recover_run`).  Every other file is opened plainly, never in SWMR mode: HDF5 retries
    SWMR reads of damaged metadata in a loop of growing sleeps, so a truncated file would hang
    the reader instead of failing at once.
    """
    if not path.exists():
        raise RunFileError(f"{path}: no such file")
    try:
        sb = read_superblock(path)
    except SuperblockError as e:
        raise RunFileError(f"{path}: cannot be read as HDF5 (truncated or corrupt?): {e}") from None
    except OSError as e:
        raise RunFileError(f"{path}: cannot be read: {e.strerror or e}") from None
    swmr = False
    if sb.marked_open or lock_path(path).exists() or journal_path(path).exists():   # being written, or its writer died
        holder = WriterLock.holder(path)
        if holder is not None and sb.marked_open:
            swmr = True              # a recording in progress: read what its writer has flushed
        elif holder is not None:     # results being written (a short transaction): wait for them
            WriterLock(path).acquire(timeout_s=RESULTS_LOCK_WAIT_S).release()
        elif os.access(path, os.W_OK):
            recover_run(path)
        elif sb.marked_open:
            raise RunFileError(f"{path}: was left open by a writer that stopped (crash or kill) and needs "
                               f"repairing, but is read-only here; make it writable, or open a writable copy")
    try:
        return h5py.File(path, "r", swmr=swmr)
    except (OSError, RuntimeError) as e:  # h5py raises either for a damaged superblock
        raise RunFileError(f"{path}: cannot be read as HDF5 (truncated or corrupt?): {e}") from None


def _damage(ds: h5py.Dataset, error: Exception) -> str:
    """Which samples of ``ds`` cannot be read: chunk by chunk, so the message names the sample ranges."""
    if not ds.chunks:
        return f"cannot be read ({error})"
    step, n = ds.chunks[0], ds.shape[0]
    bad = []
    for c0 in range(0, n, step):
        try:
            ds[c0:min(c0 + step, n)]
        except (OSError, RuntimeError):
            bad.append(f"{c0}..{min(c0 + step, n) - 1}")
    why = "fail their Fletcher-32 checksum" if ds.fletcher32 else "cannot be decoded"
    where = ", ".join(bad[:5]) + (f" and {len(bad) - 5} more chunks" if len(bad) > 5 else "")
    return f"samples {where} (of {n}) {why}" if bad else f"cannot be read ({error})"


_NOT_COMPRESSING_FILTERS = {h5py.h5z.FILTER_SHUFFLE, h5py.h5z.FILTER_FLETCHER32}
_MAX_COMPRESSION_RATIO = 1100       # deflate's limit is about 1032:1


def _check_structure(path: Path, h: h5py.File) -> None:
    """Refuse what makes a run file read other files or loop: external links, soft links (drillrig
    writes none; a loop of them hangs or crashes readers), virtual datasets and external storage (their
    samples are another file's bytes, or zeros when it is missing).  Links are listed, never followed."""
    why = "a run file holds its own data"
    todo = "The file was not written by drillrig or was edited; use the original run file."

    # h5py's visitors stop at the first callback that returns something (an exception raised there is mangled)
    def link(name, info):
        if isinstance(info, h5py.ExternalLink):
            return (f"{path}: /{name} is an external link (to {info.filename}:{info.path}); {why}, and drillrig "
                    f"never follows links out of it. {todo}")
        if isinstance(info, h5py.SoftLink):
            return (f"{path}: /{name} is a soft link (to {info.path}); drillrig writes none and does not follow "
                    f"them (a loop of them never ends). {todo}")
        return None

    def storage(name, obj):
        if isinstance(obj, h5py.Dataset):
            dcpl = obj.id.get_create_plist()
            if dcpl.get_layout() == h5py.h5d.VIRTUAL:
                return f"{path}: /{name} is a virtual dataset (its samples come from other files); {why}. {todo}"
            if dcpl.get_external_count() > 0:
                return (f"{path}: /{name} keeps its samples in an external file "
                        f"({dcpl.get_external(0)[0].decode(errors='replace')}); {why}. {todo}")
        return None
    try:
        problem = h.visititems_links(link) or h.visititems(storage)
    except (OSError, RuntimeError, KeyError, ValueError) as e:
        raise RunFileError(f"{path}: its structure cannot be read (damaged?): {e}") from None
    if problem:
        raise RunFileError(problem)


def _read_dataset(ds: h5py.Dataset, where: str, ndim: tuple[int, ...] = (0, 1, 2)):
    """``ds[()]``, bounded: the dimensions the schema expects, and no more values than the bytes the file
    stores for it can hold (an absurd declared shape would allocate terabytes of fill)."""
    if ds.ndim not in ndim:
        raise RunFileError(f"{where}: expected a dataset of {' or '.join(map(str, ndim))} dimension(s), found "
                           f"shape {ds.shape}. The file is damaged or was not written by drillrig.")
    declared = ds.size * ds.dtype.itemsize
    if declared > (1 << 20):        # small ones (attributes-sized) cannot hurt
        dcpl = ds.id.get_create_plist()
        filters = {dcpl.get_filter(i)[0] for i in range(dcpl.get_nfilters())}
        ratio = 1 if filters <= _NOT_COMPRESSING_FILTERS else _MAX_COMPRESSION_RATIO
        chunk = int(np.prod(ds.chunks)) * ds.dtype.itemsize if ds.chunks else 0
        # slack: a recording's last flush (shape grown, chunks still being written)
        if declared > ratio * ds.id.get_storage_size() + chunk + PENDING_LIMIT_BYTES:
            raise RunFileError(f"{where}: declares shape {ds.shape} ({declared / 1e9:.3g} GB) but the file holds "
                               f"{ds.id.get_storage_size() / 1e6:.3g} MB for it; the file is damaged or was not "
                               f"written by drillrig, and is not read")
    try:
        return ds[()]
    except (OSError, RuntimeError) as e:
        raise RunFileError(f"{where}: {_damage(ds, e)}; the data are damaged there (disk or copy error) and are "
                           f"not read. Restore the file from a copy.") from None


def _read_text_record(ds, where: str) -> str:
    """A text stored verbatim (the DAQ config, a calibration table): a scalar string dataset."""
    if not isinstance(ds, h5py.Dataset):
        raise RunFileError(f"{where}: expected a text (a string dataset), found a group. The file is damaged or "
                           f"was not written by drillrig.")
    value = _read_dataset(ds, where, ndim=(0,))
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, str):
        return value
    raise RunFileError(f"{where}: expected a text (a string dataset), found {ds.dtype} values. The file is "
                       f"damaged or was not written by drillrig.")


def _check_schema(path: Path, h: h5py.File) -> None:
    _check_structure(path, h)
    schema = _read_attr(h.attrs.get("schema"))
    if schema != SCHEMA:
        raise RunFileError(f"{path}: not a drillrig run (root attr 'schema' is {schema!r}, expected {SCHEMA!r})")
    version = _read_attr(h.attrs.get("schema_version"))
    if not isinstance(version, int):
        raise RunFileError(f"{path}: root attr 'schema_version' missing or not an integer ({version!r})")
    if version > SCHEMA_VERSION:
        raise RunFileError(f"{path}: schema_version {version} is newer than this drillrig understands "
                           f"({SCHEMA_VERSION}); upgrade drillrig to read it")
    source = _read_attr(h.attrs.get("source"))
    if source not in SOURCES:
        raise RunFileError(f"{path}: root attr 'source' is {source!r}, expected one of {list(SOURCES)}")
    if _META not in h:
        raise RunFileError(f"{path}: no /meta group")
    missing = [a for a in REQUIRED_META if a not in h[_META].attrs]
    if missing:
        raise RunFileError(f"{path}: /meta lacks required attr(s) {missing}")


class Run:
    """A run file opened for reading: metadata eagerly, data on demand.

    ``run.meta`` (dict), ``run.source``, ``run.raw_channels``, ``run.raw(name)``,
    ``run.events`` (DataFrame), ``run.processed`` (:class:`ProcessedSignals` or None),
    ``run.read_analysis(Spectrum)`` (or ``Spectrum.from_run(run)``, …), ``run.truth()``
    (:class:`~drillrig.runfile.truth.SimulationTruth`), ``run.provenance``, ``run.daq_config``.

    Parameters
    ----------
    path : str or os.PathLike
        The run file (see :func:`open_run`).
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self.writer: dict | None = None      # who is writing the file now ({pid, host, what, since}), if anyone
        self._stats_cache: dict[str, ChannelStats] = {}
        with self._h5() as h:
            _check_schema(self.path, h)
            self.attrs = _attrs_dict(h)
            self.meta = _attrs_dict(h[_META])
            check_run_conditions(self.meta, str(self.path), exc=RunFileError)
            m = h[_META]
            self.daq_config_text = (_read_text_record(m[_DAQ_CONFIG], f"{self.path}: /meta/daq_config")
                                    if _DAQ_CONFIG in m else None)
            self.calibration_texts = ({k: _read_text_record(v, f"{self.path}: /meta/calibrations/{k}")
                                       for k, v in m[_CALIBRATIONS].items()} if _CALIBRATIONS in m else {})
            self.raw_channels = list(h[_RAW].keys()) if _RAW in h else []
            self.has_processed = _PROCESSED in h
            self.analysis_kinds = list(h[_ANALYSIS].keys()) if _ANALYSIS in h else []
            self.has_truth = _TRUTH in h
        self.writer = WriterLock.holder(self.path)

    def require_not_being_written(self) -> None:
        """Raise :class:`RunBusyError` if a live process is writing the file (a recording in progress)."""
        if self.writer is not None:
            raise RunBusyError(f"{self.path}: is being written by {describe_holder(self.writer)}; "
                               f"use it when that has finished")

    def _h5(self) -> h5py.File:
        return _open_h5(self.path)

    @property
    def source(self) -> str:
        return self.attrs["source"]

    @property
    def run_id(self) -> str:
        return str(self.meta["run_id"])

    @property
    def daq_config(self) -> dict | None:
        return None if self.daq_config_text is None else parse_yaml(
            self.daq_config_text, f"{self.path}: /meta/daq_config", RunFileError, what="DAQ config")

    def raw_stats(self, name: str) -> ChannelStats:
        """The metadata of ``/raw/<name>``.  A finished recording's raw data never change, so its
        stats are read once; a recording in progress is read anew each time (it grows)."""
        if name in self._stats_cache:
            return self._stats_cache[name]
        with self._h5() as h:
            stats = self._stats(h, name)
        if self.writer is None:
            self._stats_cache[name] = stats
        return stats

    def _stats(self, h, name: str) -> ChannelStats:
        if _RAW not in h or name not in h[_RAW]:
            raise RunFileError(f"{self.path}: raw channel {name!r} missing; present: {self.raw_channels}")
        ds = h[_RAW][name]
        where = f"{self.path}: /raw/{name}"
        if not isinstance(ds, h5py.Dataset) or ds.ndim != 1 or not np.issubdtype(ds.dtype, np.number):
            what = (f"a {ds.ndim}-D dataset of {ds.dtype}" if isinstance(ds, h5py.Dataset) else "a group")
            raise RunFileError(f"{where}: expected a 1-D dataset of numbers (raw samples), found {what}. "
                               f"The file is damaged or was not written by drillrig; re-import the recording.")
        a = _attrs_dict(ds)
        for req in ("units", "sample_rate_hz"):
            if req not in a:
                raise RunFileError(f"{where} lacks required attr {req!r}")
        if not isinstance(a["units"], str):
            raise RunFileError(f"{where}: attr units: expected a unit string, got {a['units']!r}")
        rate = check_number(a["sample_rate_hz"], f"{where}: attr sample_rate_hz", lo=1e-3, units="Hz",
                            exc=RunFileError)
        known = ("units", "sample_rate_hz", "physical_channel", "sensor", "t0_s")
        return ChannelStats(channel=name, units=a["units"], sample_rate_hz=rate,
                            n_samples=int(ds.shape[0]), physical_channel=str(a.get("physical_channel", "")),
                            sensor=str(a.get("sensor", "")),
                            t0_s=check_number(a.get("t0_s", 0.0), f"{where}: attr t0_s", units="s", exc=RunFileError),
                            extra={k: v for k, v in a.items() if k not in known})

    def raw(self, name: str, dtype=np.float64) -> RawChannel:
        """``/raw/<name>`` read-only, as ``dtype`` (``None``: as stored, e.g. float32), with its stats."""
        with self._h5() as h:
            stats = self._stats_cache.get(name) or self._stats(h, name)   # as raw_stats: read once when finished
            ds = h[_RAW][name]
            data = _read_dataset(ds, f"{self.path}: /raw/{name}", ndim=(1,))
            data = data if dtype is None else data.astype(dtype, copy=False)
        data.flags.writeable = False  # raw data are read-only to processing
        return RawChannel(data, stats)

    @property
    def dead_channels(self) -> dict[str, str]:
        """Raw channel → why it holds no measurement, for every channel flagged dead (``/raw/<channel>@dead``)."""
        reasons = {name: self.raw_stats(name).dead_reason for name in self.raw_channels}
        return {name: why for name, why in reasons.items() if why is not None}

    def require_raw(self, names: Iterable[str]) -> None:
        missing = [n for n in names if n not in self.raw_channels]
        if missing:
            raise RunFileError(f"{self.path}: required raw channel(s) {missing} missing; "
                               f"present: {self.raw_channels}")

    @property
    def events(self):
        import pandas as pd

        with self._h5() as h:
            if _EVENTS not in h:
                return pd.DataFrame({f: [] for f in _EVENT_FIELDS})
            ev = h[_EVENTS]
            cols = {f: _read_dataset(ev[f], f"{self.path}: /events/{f}", ndim=(1,)) for f in _EVENT_FIELDS}
        n = min(len(c) for c in cols.values())      # a writer cut short may leave the fields uneven
        cols = {f: c[:n] for f, c in cols.items()}
        for f in ("kind", "message"):
            cols[f] = [x.decode() for x in cols[f]]
        return pd.DataFrame(cols)

    @property
    def processed(self) -> ProcessedSignals | None:
        if not self.has_processed:
            return None
        with self._h5() as h:
            g = h[_PROCESSED]
            signals = {k: v for k, v in g.items() if k != TIME}
            return ProcessedSignals(signals={k: _read_dataset(v, f"{self.path}: /processed/{k}", ndim=(1,))
                                             for k, v in signals.items()},
                                    signal_attrs={k: _attrs_dict(v) for k, v in signals.items()},
                                    attrs=_attrs_dict(g))

    def to_dataframe(self):
        """Pandas view of the processed signals (index: time in s)."""
        p = self.processed
        if p is None:
            command = shell_command(["drillrig", "process", str(self.path)])
            raise RunFileError(f"{self.path}: has no /processed group; run `{command}` first")
        return p.to_dataframe()

    def _read_group(self, path: str, what: str) -> tuple[dict[str, np.ndarray], dict[str, dict], dict]:
        """``(datasets, dataset_attrs, group_attrs)`` of a group; dataset keys are paths below it."""
        with self._h5() as h:
            if path not in h:
                raise RunFileError(f"{self.path}: no /{path} group ({what})")
            g = h[path]
            data: dict[str, np.ndarray] = {}
            attrs: dict[str, dict] = {}

            def take(name, obj):
                if isinstance(obj, h5py.Dataset):
                    data[name], attrs[name] = _read_dataset(obj, f"{self.path}: /{path}/{name}"), _attrs_dict(obj)
            g.visititems(take)
            return data, attrs, _attrs_dict(g)

    def read_analysis(self, result_type):
        """The ``/analysis/<result_type.KIND>`` group as ``result_type`` (e.g. :class:`Spectrum`)."""
        kind = result_type.KIND
        data, dattrs, gattrs = self._read_group(f"{_ANALYSIS}/{kind}", f"present: {self.analysis_kinds}")
        try:
            return result_type.from_hdf5(data, dattrs, gattrs, run_id=self.run_id)
        except KeyError as e:
            raise RunFileError(f"{self.path}: /analysis/{kind} is incomplete: {e} missing") from None

    def analysis(self, kind: str) -> tuple[dict[str, np.ndarray], dict[str, dict], dict]:
        """Deprecated raw view ``(datasets, dataset_attrs, group_attrs)`` of ``/analysis/<kind>``;
        read the typed objects instead (``Spectrum.from_run(run)``, ``run.read_analysis(...)``)."""
        import warnings

        warnings.warn("Run.analysis(kind) is deprecated: read the typed result, e.g. Spectrum.from_run(run)",
                      DeprecationWarning, stacklevel=2)
        return self._read_group(f"{_ANALYSIS}/{kind}", f"present: {self.analysis_kinds}")

    def truth(self):
        """``/truth`` as a :class:`~drillrig.runfile.truth.SimulationTruth` (simulated runs)."""
        from drillrig.runfile.truth import SimulationTruth

        data, dattrs, gattrs = self._read_group(_TRUTH, f"source is {self.source!r}")
        try:
            return SimulationTruth.from_hdf5(data, dattrs, gattrs)
        except KeyError as e:
            raise RunFileError(f"{self.path}: /truth is incomplete: {e} missing") from None

    @property
    def provenance(self) -> list[dict]:
        """Processing steps that made the current results, in order, with their parameters."""
        steps: list[dict] = []
        with self._h5() as h:
            for grp in (_PROCESSED, _ANALYSIS):
                if grp in h and "provenance" in h[grp].attrs:
                    # results written together share one provenance list: keep each step once
                    steps.extend(s for s in json.loads(_read_attr(h[grp].attrs["provenance"])) if s not in steps)
        return steps

    @property
    def simulated_without_analysis(self) -> bool:
        """A simulated run written without /analysis (``drillrig simulate --no-analysis``,
        ``SimulationResult.write(path, analyse=False)``), as its ``simulate`` step records."""
        return self.source == "simulated" and any(
            s.get("step") == "simulate" and s.get("params", {}).get("analysis") is False for s in self.provenance)

    def __repr__(self):
        return (f"<Run {self.run_id!r} {self.source} {self.path.name}: {len(self.raw_channels)} raw channels, "
                f"processed={self.has_processed}, analysis={self.analysis_kinds}>")


def open_run(path: str | os.PathLike) -> Run:
    """Open a run file for reading: metadata eagerly, data on demand.

    Parameters
    ----------
    path : str or os.PathLike
        The run file (HDF5, schema ``drillrig.run``).  A file a killed writer left open is repaired
        first (:func:`recover_run`); one being recorded is read as far as its writer has flushed.

    Returns
    -------
    Run
        ``meta``, ``source``, ``raw_channels``, ``raw(name)``, ``events``, ``processed``,
        ``read_analysis(...)``, ``truth()``, ``provenance``.

    Raises
    ------
    drillrig.utils.errors.RunFileError
        Naming the file, when it is missing or not a valid run.
    """
    return Run(path)


# ---------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------
Datasets = Mapping[str, tuple[np.ndarray, Mapping[str, Any]]]


def require_writable(path: str | os.PathLike) -> None:
    """Results go into the run file: a read-only one is refused before any work, naming the way out."""
    path = Path(path)
    if path.is_file() and not os.access(path, os.W_OK):
        raise RunFileError(f"{path}: is read-only, and processing writes /processed and /analysis into it (beside "
                           f"/raw, which it leaves as it is). Make the file writable, or process a copy of it.")


def write_results(path: str | os.PathLike, *, processed: ProcessedSignals | Datasets | None = None,
                  processed_attrs: Mapping[str, Any] | None = None, analysis=None,
                  provenance: list[dict] | None = None, events: Iterable[tuple[float, str, str]] = ()) -> None:
    """Replace ``/processed`` and/or ``/analysis`` of an existing run, all or nothing.

    ``processed`` is a :class:`ProcessedSignals` or ``{signal: (samples, attrs)}`` with the group's
    ``processed_attrs``; ``analysis`` is an :class:`~drillrig.runfile.analysis.Analysis` or an
    iterable of result objects, each stored as ``/analysis/<KIND>`` in its ``to_hdf5()`` form.

    The caller has computed everything; this writes it in one transaction under the file's
    :class:`WriterLock` (a second writer waits): HDF5's writes are held in memory, written to
    a journal beside the file and made durable, and only then applied (:class:`GuardedFile`).
    A crash before the journal is complete leaves the file as it was; after, the next open
    (or the guardian at once) finishes the transaction — so a crash at any moment leaves the
    earlier results or the new ones, and raw data are never touched.  Because nothing reaches
    the file before the commit, the new results reuse the space of the ones they replace: the
    file does not grow when a run is processed again.  ``processed_attrs`` must hold
    ``t_start`` and ``t_end``; ``provenance`` (a list of ``{"step", "params", ...}``) is
    recorded with them.  ``events`` (t_s, kind, message) found by processing replace those
    the previous results added to ``/events``.

    Parameters
    ----------
    path : str or os.PathLike
        An existing run file.
    processed : ProcessedSignals or mapping, optional
        ``/processed``: the 100 Hz signals (SI units) and their attrs; None leaves it as it is.
    processed_attrs : mapping, optional
        The group attrs (``t_start``, ``t_end``, ``t0_s`` in s) with a datasets mapping.
    analysis : Analysis or iterable of result objects, optional
        ``/analysis``; None leaves it as it is.
    provenance : list of dict, optional
        The processing steps that made the results, each ``{"step", "params", ...}``.
    events : iterable of (float, str, str)
        ``(t_s, kind, message)`` found by processing.

    Raises
    ------
    drillrig.utils.errors.RunFileError
        The file is missing or not a run, an attr is missing, or the write failed (the file is
        then unchanged).
    """
    path = Path(path)
    if isinstance(processed, ProcessedSignals):
        if processed_attrs:
            raise RunFileError(f"{path}: give processed_attrs with a datasets mapping, not with ProcessedSignals")
        processed, processed_attrs = processed.to_hdf5()
    if processed is not None:
        for req in ("t_start", "t_end"):
            if req not in (processed_attrs or {}):
                raise RunFileError(f"{path}: processed results lack attr {req!r}")
    if analysis is not None:
        results = analysis.results() if hasattr(analysis, "results") else list(analysis)
        wrong = [type(r).__name__ for r in results if not (hasattr(r, "KIND") and hasattr(r, "to_hdf5"))]
        if wrong:
            raise RunFileError(f"{path}: write_results(analysis=...) takes result objects (Spectrum, VarianceTable, "
                               f"Coherence, BandPower, PeakContribution) or an Analysis; got {wrong}")
        analysis = {r.KIND: (*r.to_hdf5(), getattr(r, "AXIS", None)) for r in results}
    if not path.exists():
        raise RunFileError(f"{path}: no such file")
    require_writable(path)
    events = list(events)
    with WriterLock(path).acquire(timeout_s=RESULTS_LOCK_WAIT_S) as lock:
        if lock.found_stale or journal_path(path).exists() or read_superblock(path).marked_open:
            recover_run(path, holding_lock=True)          # an earlier writer died mid-write
        try:
            gf = GuardedFile(path, "r+b", reserve_bytes=WRITE_RESERVE_BYTES, journal=journal_path(path))
        except PermissionError:        # Windows: open in another program; elsewhere: no write permission
            raise RunFileError(f"{path}: cannot be opened for writing the results: it is open in another program "
                               f"(HDFView, MATLAB?) or not writable for you; close it and process again, or "
                               f"process a copy") from None
        guardian.watch(path)
        try:
            with _open_h5_rw(gf) as h:
                _check_schema(path, h)
                _write_results(h, processed, processed_attrs, analysis, provenance, events)
            gf.commit()
        except (OSError, RuntimeError) as e:
            raise RunFileError(f"{path}: writing results failed: {getattr(e, 'strerror', None) or e}; the file "
                               f"is unchanged (earlier results kept). Free some space and process again.") from None
        finally:
            gf.close()
            guardian.unwatch(path)


def _write_results(h, processed, processed_attrs, analysis, provenance, events) -> None:
    if _STAGING in h:          # left by an interrupted write of an older drillrig
        _remove_leftovers(h)
    prov = json.dumps(provenance or [])
    stamp = {"provenance": prov, "software_version": _software_version(), "created_utc": _utc_now()}
    if processed is not None:
        attrs = {"sample_rate_hz": PROCESSED_RATE_HZ, **dict(processed_attrs), **stamp}
        datasets = {n: (np.asarray(d, dtype=np.float64), a) for n, (d, a) in processed.items()}
        if datasets:
            n = len(next(iter(datasets.values()))[0])
            t_s = float(attrs.get("t0_s", attrs["t_start"])) + np.arange(n) / float(attrs["sample_rate_hz"])
            datasets[TIME] = (t_s, {"units": "s"})
        _put_group(h, _PROCESSED, datasets, attrs, axis=TIME if datasets else None)
    if analysis is not None:
        if _ANALYSIS in h and set(h[_ANALYSIS]) != set(analysis):
            del h[_ANALYSIS]
        ga = h.require_group(_ANALYSIS)
        _put_attrs(ga, stamp)
        for kind, (datasets, gattrs, axis) in analysis.items():
            _put_group(ga, kind, {n: (np.asarray(d), a) for n, (d, a) in datasets.items()}, gattrs, axis=axis)
    if processed is not None or events:
        _replace_results_events(h[_EVENTS], events)


def _put_group(parent, name: str, datasets: Mapping[str, tuple[np.ndarray, Mapping]], attrs: Mapping,
               axis: str | None = None) -> None:
    """Make ``parent/name`` hold exactly ``datasets`` and ``attrs``, overwriting in place when the layout
    is unchanged (a run processed again): the file's space is reused, not freed and allocated anew.

    ``axis`` names the dataset that is the others' axis (``time_s``, ``frequency_hz``): it becomes an
    HDF5 dimension scale attached to every 1-D dataset of its length, so netCDF-4 readers (xarray
    through h5netcdf) see a labelled axis with its units instead of ``phony_dim_*``.
    """
    g = parent.get(name)
    old = {k: g[k] for k in g} if g is not None and set(g) == set(datasets) else None
    same = old is not None and all(isinstance(old[k], h5py.Dataset) and old[k].shape == d.shape and
                                   old[k].dtype == d.dtype for k, (d, _) in datasets.items())
    if not same:
        if g is not None:
            del parent[name]
        g = parent.create_group(name)
    for k, (d, a) in datasets.items():
        if same:
            ds = old[k]
            ds[...] = d
        else:
            ds = g.create_dataset(k, data=d)
        _put_attrs(ds, a)
    _put_attrs(g, attrs)
    if axis is not None:
        _attach_axis(g, axis)


def _attach_axis(g, axis: str) -> None:
    scale = g[axis]
    if not scale.is_scale:
        scale.make_scale(axis)
    for key, ds in g.items():
        if key != axis and ds.ndim == 1 and ds.shape == scale.shape and not ds.dims[0].keys():
            ds.dims[0].attach_scale(scale)
            ds.dims[0].label = axis


def _put_attrs(obj, attrs: Mapping) -> None:
    for k in set(obj.attrs) - set(attrs) - DIMENSION_SCALE_ATTRS:
        del obj.attrs[k]
    _set_attrs(obj, attrs)


def _replace_results_events(ev, events) -> None:
    """Events are a log; those a processing run adds (opener trips) belong to its results and go with them."""
    start, count = (int(x) for x in ev.attrs.get("results_events", (ev["t_s"].shape[0], 0)))
    cols = {f: ev[f][()] for f in _EVENT_FIELDS}
    n = min(len(c) for c in cols.values())
    keep = np.r_[0:min(start, n), min(start + count, n):n]
    for f in _EVENT_FIELDS:
        ev[f].resize((keep.size,))
        if keep.size:
            ev[f][:] = cols[f][keep]
    ev.attrs["results_events"] = np.array([keep.size, len(events)], dtype=np.int64)
    for t_s, kind, message in events:
        _append_event(ev, t_s, kind, message)


def _remove_leftovers(h) -> list[str]:
    """Delete ``/_staging`` left by an interrupted results write, unless it still links an object a
    current group links too (deleting it would free that object; it is then left alone)."""
    removed = []
    for name in (_STAGING,):
        if name in h:
            if _shares_objects(h, name):
                log.warning("%s: /%s shares objects with the current results; left in place", h.filename, name)
                continue
            del h[name]
            removed.append(f"/{name}")
    return removed


def _shares_objects(h, name: str) -> bool:
    def addrs(g):
        out = set()
        g.visititems(lambda n, o: out.add(h5py.h5o.get_info(o.id).addr))
        out.add(h5py.h5o.get_info(g.id).addr)
        return out
    try:
        mine = addrs(h[name])
        others = set()
        for grp in (_PROCESSED, _ANALYSIS):
            if grp in h:
                others |= addrs(h[grp])
        return bool(mine & others)
    except (OSError, RuntimeError, KeyError):
        return True         # unreadable: do not risk freeing anything


# ---------------------------------------------------------------------------------------
# Recovery
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Recovery:
    """What :func:`recover_run` found and did.

    Parameters
    ----------
    path : pathlib.Path
        The run file.
    flags : int
        The superblock's open-for-write flags as found.
    samples_found : (int, int)
        Shortest and longest raw channel as found (samples).
    samples_kept : int
        Samples every raw channel has now.
    events_found : (int, int)
        Shortest and longest event field as found.
    events_kept : int
        Events kept.
    results : tuple of str
        What was done to results an interrupted write left.
    message : str
        The whole story, as recorded in the ``recovered`` event.
    """

    path: Path
    flags: int                               # the superblock's open-for-write flags as found
    samples_found: tuple[int, int]           # shortest and longest raw channel as found
    samples_kept: int                        # every raw channel now
    events_found: tuple[int, int]
    events_kept: int
    results: tuple[str, ...]                 # what was done to results an interrupted write left
    message: str


def recover_run(path: str | os.PathLike, *, wait_s: float = 0.0, holding_lock: bool = False,
                event: tuple[str, str] | None = None, quiet: bool = False) -> Recovery | None:
    """Repair a run file whose writer stopped without closing it; None if it needed nothing.

    After ``kill -9``, a crash, power loss or a full disk the file is as its writer last
    flushed it but still marked open-for-write, which HDF5 readers refuse.  This

    1. clears the mark (:func:`drillrig.runfile.superblock.clear_status_flags`: one byte, the
       end-of-file address and the checksum of the superblock);
    2. cuts every raw channel to the count all of them hold (a flush cut short leaves some
       channels ahead; samples never written read NaN or fail their checksum and are cut
       too) and the event fields likewise — extents shrink, no sample is rewritten;
    3. finishes or undoes an interrupted results write (``/_staging``): the earlier results
       or the new ones, never a mix of half-written ones;
    4. records a ``recovered`` event saying what it did (and ``event``, e.g. the
       ``io_error`` that stopped the writer).

    The writer must be gone: the file's :class:`WriterLock` is taken first (waiting up to
    ``wait_s``), unless the caller holds it.

    Parameters
    ----------
    path : str or os.PathLike
        The run file.
    wait_s : float
        How long to wait for a writer that still holds the file (s).
    holding_lock : bool
        The caller holds the file's writer lock already.
    event : (str, str), optional
        ``(kind, message)`` of what stopped the writer, recorded too.
    quiet : bool
        Do not log the repair.

    Returns
    -------
    Recovery or None
        What was found and done (samples and events kept, results repaired), or None if the file
        needed nothing.
    """
    path = Path(path)
    if not path.exists():
        return None
    refuse_link(path)       # a repair writes into the file: never through a link drillrig did not make
    lock = None if holding_lock else WriterLock(path).acquire(timeout_s=wait_s)
    try:
        journal = replay_journal(path)       # a results transaction a killed writer left: finish or drop it
        sb = read_superblock(path)
        if not sb.marked_open and event is None and journal is None and (lock is None or not lock.found_stale):
            return None
        if sb.marked_open and not os.access(path, os.W_OK):
            raise RunFileError(f"{path}: was left open by a writer that stopped (crash or kill) and needs "
                               f"repairing, but is read-only here; make it writable, or repair a writable copy")
        if not sb.marked_open and event is None:      # a results writer died: the journal settled it
            note = ("results write interrupted: " + ("its journal was complete and is applied (new results)"
                    if journal else "before it touched the file (earlier results kept)" if journal is False
                    else "nothing to finish"))
            log.log(logging.INFO if quiet else logging.WARNING, "%s: %s", path, note)
            if journal is not None:     # said in the file, so that a later `drillrig recover` can tell what was done
                _record_event(path, EVENT_RECOVERED, note)
            return Recovery(path, 0, (0, 0), 0, (0, 0), 0, (note,), f"{path}: {note}")
        clear_status_flags(path)
        try:
            rec = _repair(path, sb.flags, event)
        except (OSError, RuntimeError, KeyError, ValueError) as e:
            raise RunFileError(f"{path}: was left open by its writer, and repairing it failed: {e}") from None
        finally:
            clear_status_flags(path)   # a repair cut short (a full disk) must not leave its own mark
    finally:
        if lock is not None:
            lock.release()
    log.log(logging.INFO if quiet else logging.WARNING, "%s", rec.message)
    return rec


def _record_event(path: Path, kind: str, message: str) -> None:
    """Append one event to a closed run file (the caller holds its lock); a file that cannot take it is left as
    it is (the event is a note, the repair it reports is done)."""
    gf = GuardedFile(path, "r+b", reserve_bytes=WRITE_RESERVE_BYTES)
    try:
        with _open_h5_rw(gf) as h:
            ev = h.get(_EVENTS)
            if isinstance(ev, h5py.Group) and all(f in ev for f in _EVENT_FIELDS):
                _append_event(ev, 0.0, kind, message)
    except (OSError, RuntimeError, KeyError, ValueError) as e:
        log.warning("%s: the %s event could not be recorded: %s", path, kind, e)
    finally:
        gf.close()


def last_recovery_note(path: str | os.PathLike) -> str | None:
    """The message of the last ``recovered`` event of a run file (what the last repair did), or None.

    Parameters
    ----------
    path : str or os.PathLike
        The run file.

    Returns
    -------
    str or None
        The message, None when the file records no repair or cannot be read.
    """
    try:
        events = open_run(path).events
    except (RunFileError, OSError):
        return None
    found = events[events["kind"] == EVENT_RECOVERED]
    return None if found.empty else str(found["message"].iloc[-1])


def _repair(path: Path, flags: int, event) -> Recovery:
    gf = GuardedFile(path, "r+b")
    try:
        with _open_h5_rw(gf) as h:
            _check_structure(path, h)
            found, kept, rate = (0, 0), 0, None
            raw = h.get(_RAW)
            chans = {k: v for k, v in raw.items() if isinstance(v, h5py.Dataset) and v.ndim == 1} if raw else {}
            if chans:
                lengths = {k: v.shape[0] for k, v in chans.items()}
                kept = min(_valid_length(v) for v in chans.values())
                found = (min(lengths.values()), max(lengths.values()))
                for v in chans.values():
                    if v.shape[0] != kept:
                        v.resize((kept,))
                rate = float(next(iter(chans.values())).attrs.get("sample_rate_hz", 0.0)) or None
            ev = h.require_group(_EVENTS)
            lens = [ev[f].shape[0] for f in _EVENT_FIELDS if f in ev]
            ev_found = (min(lens), max(lens)) if lens else (0, 0)
            for f in _EVENT_FIELDS:
                if f in ev and ev[f].shape[0] != ev_found[0]:
                    ev[f].resize((ev_found[0],))
            results = _repair_results(h)
            parts = [f"{path}: its writer stopped without closing it (flags {flags:#04x}); recovered"]
            if chans:
                parts.append(f"raw {found[0]}..{found[1]} -> {kept} samples/channel" if found != (kept, kept)
                             else f"{kept} samples/channel")
            if ev_found[0] != ev_found[1]:
                parts.append(f"events {ev_found[1]} -> {ev_found[0]}")
            parts += list(results)
            message = "; ".join(parts)
            t_s = kept / rate if rate else 0.0
            if all(f in ev for f in _EVENT_FIELDS):
                if event is not None:
                    _append_event(ev, t_s, event[0], event[1], sample_index=kept)
                _append_event(ev, t_s, EVENT_RECOVERED, message.split(": ", 1)[1], sample_index=kept)
    finally:
        gf.close()
    return Recovery(path, flags, found, kept, ev_found, ev_found[0], tuple(results), message)


def _valid_length(ds: h5py.Dataset) -> int:
    """Samples at the start of ``ds`` that were really written: a chunk failing its checksum, or the
    NaN fill of samples never written, ends them (scanned from the end, chunk by chunk)."""
    n = ds.shape[0]
    step = ds.chunks[0] if ds.chunks else max(n, 1)
    end, c0 = n, ((n - 1) // step) * step if n else -1
    while c0 >= 0:
        try:
            x = ds[c0:end]
        except (OSError, RuntimeError):
            end, c0 = c0, c0 - step
            continue
        bad = np.isnan(x) if ds.dtype.kind == "f" else np.zeros(x.shape, bool)
        if not bad.any():
            break
        end, c0 = c0 + int(np.argmax(bad)), c0 - step
    return end


def _repair_results(h) -> list[str]:
    """After an interrupted results write: every current results group readable, the staging removed."""
    done = []
    staging = h.get(_STAGING)
    for grp in (_PROCESSED, _ANALYSIS):
        ok = grp in h and _readable(h[grp])
        if not ok and grp in h:
            try:
                del h[grp]
                done.append(f"/{grp} was half-written and is removed")
            except (OSError, RuntimeError, KeyError):
                done.append(f"/{grp} is damaged")
                continue
        if not ok and staging is not None and grp in staging and _readable(staging[grp]):
            h.move(f"{_STAGING}/{grp}", grp)
            done.append(f"/{grp} from the interrupted write is complete and now current")
    if _STAGING in h:
        gone = _remove_leftovers(h)
        if gone:
            done.append("the unfinished new results were dropped; the earlier results are kept")
    return done


def _readable(g) -> bool:
    try:
        g.visititems(lambda n, o: o[()] if isinstance(o, h5py.Dataset) else dict(o.attrs))
        dict(g.attrs)
        return True
    except (OSError, RuntimeError, KeyError, ValueError):
        return False
