"""The run file: the one module that knows the HDF5 layout (DESIGN.md section 3, schema v1).

Every stage reads and writes runs through this module; nothing else spells an HDF5 path.

Layout::

    /                 attrs schema, schema_version, source, software_version, created_utc
    /meta             attrs run_id, speed_mps, hydraulic_pressure_kpa, depth_mm, free-form ones
    /meta/daq_config  the DAQ config YAML, verbatim (attr filename)
    /meta/calibrations/<table>   each calibration table used, verbatim
    /raw/<channel>    raw samples, attrs units, sample_rate_hz, physical_channel, sensor, t0_s
    /events           parallel datasets t_s, sample_index, kind, message (appendable)
    /processed        attrs sample_rate_hz=100, t_start, t_end, provenance; one dataset per signal
    /analysis/<kind>  psd, variance, coherence, band_power, ...: datasets with attrs
    /truth            simulated runs only: what the simulation knows

Writers: :class:`RunWriter` creates a run (acquisition streams into it, the simulator
fills it); :func:`write_results` replaces ``/processed`` and ``/analysis`` of an
existing run so that a crash part-way leaves the raw data and earlier results intact.
Reader: :func:`open_run` returns a :class:`Run`.
"""
from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from drillrig.constants import PROCESSED_RATE_HZ  # noqa: F401  (re-exported: drillrig.runfile.PROCESSED_RATE_HZ)
from drillrig.errors import RunFileError

SCHEMA = "drillrig.run"
SCHEMA_VERSION = 1
SOURCES = ("acquired", "simulated", "imported")
REQUIRED_META = ("run_id", "speed_mps", "hydraulic_pressure_kpa", "depth_mm")

_META, _RAW, _EVENTS, _PROCESSED, _ANALYSIS, _TRUTH = "meta", "raw", "events", "processed", "analysis", "truth"
_DAQ_CONFIG, _CALIBRATIONS = "daq_config", "calibrations"
_STAGING = "_staging"
_EVENT_FIELDS = ("t_s", "sample_index", "kind", "message")
# Fixed-length strings: appendable under SWMR, where variable-length data is not.
_EVENT_KIND_DTYPE, _EVENT_MESSAGE_DTYPE = "S32", "S240"


def _software_version() -> str:
    from drillrig import __version__

    return __version__


def _utc_now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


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


def _attrs_dict(obj) -> dict[str, Any]:
    return {k: _read_attr(v) for k, v in obj.attrs.items()}


def _set_attrs(obj, attrs: Mapping[str, Any]) -> None:
    for k, v in attrs.items():
        obj.attrs[k] = _attr_value(v)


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


class RunWriter:
    """Create a run file and fill it.  Use as a context manager.

    ``streaming=True`` suits acquisition: define the channels, then call :meth:`start_streaming`
    (SWMR mode); after that only appends are allowed, and the file stays readable after a
    crash at any moment up to the last :meth:`flush`.
    """

    def __init__(self, path: str | os.PathLike, *, source: str, meta: Mapping[str, Any],
                 daq_config_text: str | None = None, daq_config_name: str = "",
                 calibrations: Mapping[str, str] | None = None, overwrite: bool = False,
                 streaming: bool = False):
        self.path = Path(path)
        if source not in SOURCES:
            raise RunFileError(f"{self.path}: source {source!r} is not one of {list(SOURCES)}")
        _check_meta(self.path, meta)
        if self.path.exists() and not overwrite:
            raise RunFileError(f"{self.path}: exists already; choose another name or pass overwrite")
        self.streaming = streaming
        kw = {"libver": "latest"} if streaming else {}  # SWMR needs the latest file format
        self._h = h5py.File(self.path, "w", **kw)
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
        self._raw_len: dict[str, int] = {}

    # -- raw channels -------------------------------------------------------------------
    def add_raw_channel(self, name: str, *, units: str, sample_rate_hz: float, physical_channel: str = "",
                        sensor: str = "", dtype: str = "f8", chunk_samples: int = 8192,
                        compression: str | None = None, shuffle: bool = False, **attrs) -> None:
        raw = self._h[_RAW]
        if name in raw:
            raise RunFileError(f"{self.path}: raw channel {name!r} defined twice")
        # shuffle (byte-transposing each chunk before compression) shrinks noisy float data a further ~20 %
        ds = raw.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=(chunk_samples,),
                                compression=compression, shuffle=shuffle)
        _set_attrs(ds, {"units": units, "sample_rate_hz": float(sample_rate_hz),
                        "physical_channel": physical_channel, "sensor": sensor, "t0_s": 0.0, **attrs})
        self._raw_len[name] = 0

    def append_raw(self, name: str, samples: np.ndarray) -> None:
        try:
            ds = self._h[_RAW][name]
        except KeyError:
            raise RunFileError(f"{self.path}: no raw channel {name!r}; defined: {sorted(self._raw_len)}") from None
        samples = np.asarray(samples).ravel()
        n0 = self._raw_len[name]
        ds.resize((n0 + samples.size,))
        ds[n0:] = samples
        self._raw_len[name] = n0 + samples.size

    def append_raw_block(self, block: Mapping[str, np.ndarray]) -> None:
        for name, samples in block.items():
            self.append_raw(name, samples)

    def write_raw(self, name: str, samples: np.ndarray, **channel_attrs) -> None:
        """Define a raw channel and write all its samples at once."""
        self.add_raw_channel(name, **channel_attrs)
        self.append_raw(name, samples)

    def raw_samples_written(self, name: str) -> int:
        return self._raw_len[name]

    # -- events, meta, truth ------------------------------------------------------------
    def add_event(self, t_s: float, kind: str, message: str = "", sample_index: int = -1) -> None:
        _append_event(self._h[_EVENTS], t_s, kind, message, sample_index)

    def set_meta(self, **attrs) -> None:
        _set_attrs(self._h[_META], attrs)

    def set_root_attrs(self, **attrs) -> None:
        _set_attrs(self._h, attrs)

    def write_truth(self, datasets: Mapping[str, np.ndarray], attrs: Mapping[str, Any] | None = None,
                    dataset_attrs: Mapping[str, Mapping[str, Any]] | None = None) -> None:
        """Write ``/truth``.  Dataset names may contain ``/`` for sub-groups (e.g. ``terrain/opener``)."""
        t = self._h.require_group(_TRUTH)
        _set_attrs(t, attrs or {})
        for name, data in datasets.items():
            ds = t.create_dataset(name, data=np.asarray(data), compression="gzip", compression_opts=1)
            _set_attrs(ds, (dataset_attrs or {}).get(name, {}))

    # -- streaming ------------------------------------------------------------------------
    def start_streaming(self) -> None:
        """Switch to SWMR mode: after this only appends to existing datasets are allowed."""
        if not self.streaming:
            raise RunFileError(f"{self.path}: start_streaming needs RunWriter(..., streaming=True)")
        self._h.swmr_mode = True

    def flush(self) -> None:
        self._h.flush()

    def close(self) -> None:
        if self._h.id.valid:
            self._h.flush()
            self._h.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


# ---------------------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ChannelStats:
    """Metadata that travels with a raw channel (as ObsPy's ``Trace.stats``)."""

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


@dataclass(frozen=True)
class RawChannel:
    data: np.ndarray
    stats: ChannelStats

    def times(self) -> np.ndarray:
        return self.stats.t0_s + np.arange(self.data.size) / self.stats.sample_rate_hz


@dataclass(frozen=True)
class ProcessedSignals:
    """The ``/processed`` group: 100 Hz signals in SI units on a common time base."""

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


def _open_h5(path: Path, mode: str = "r", swmr: bool = False) -> h5py.File:
    if not path.exists():
        raise RunFileError(f"{path}: no such file")
    try:
        return h5py.File(path, mode, swmr=swmr) if mode == "r" else h5py.File(path, mode)
    except (OSError, RuntimeError) as e:  # h5py raises either for a damaged superblock
        raise RunFileError(f"{path}: cannot be read as HDF5 (truncated or corrupt?): {e}") from None


def _check_schema(path: Path, h: h5py.File) -> None:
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
    ``run.analysis(kind)``, ``run.truth()``, ``run.provenance``, ``run.daq_config``.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        with self._h5() as h:
            _check_schema(self.path, h)
            self.attrs = _attrs_dict(h)
            self.meta = _attrs_dict(h[_META])
            m = h[_META]
            self.daq_config_text = m[_DAQ_CONFIG][()].decode() if _DAQ_CONFIG in m else None
            self.calibration_texts = ({k: v[()].decode() for k, v in m[_CALIBRATIONS].items()}
                                      if _CALIBRATIONS in m else {})
            self.raw_channels = list(h[_RAW].keys()) if _RAW in h else []
            self.has_processed = _PROCESSED in h
            self.analysis_kinds = list(h[_ANALYSIS].keys()) if _ANALYSIS in h else []
            self.has_truth = _TRUTH in h

    def _h5(self) -> h5py.File:
        return _open_h5(self.path, "r", swmr=True)

    @property
    def source(self) -> str:
        return self.attrs["source"]

    @property
    def run_id(self) -> str:
        return str(self.meta["run_id"])

    @property
    def daq_config(self) -> dict | None:
        import yaml

        return None if self.daq_config_text is None else yaml.safe_load(self.daq_config_text)

    def raw_stats(self, name: str) -> ChannelStats:
        with self._h5() as h:
            return self._stats(h, name)

    def _stats(self, h, name: str) -> ChannelStats:
        if _RAW not in h or name not in h[_RAW]:
            raise RunFileError(f"{self.path}: raw channel {name!r} missing; present: {self.raw_channels}")
        ds = h[_RAW][name]
        a = _attrs_dict(ds)
        for req in ("units", "sample_rate_hz"):
            if req not in a:
                raise RunFileError(f"{self.path}: /raw/{name} lacks required attr {req!r}")
        known = ("units", "sample_rate_hz", "physical_channel", "sensor", "t0_s")
        return ChannelStats(channel=name, units=a["units"], sample_rate_hz=float(a["sample_rate_hz"]),
                            n_samples=int(ds.shape[0]), physical_channel=a.get("physical_channel", ""),
                            sensor=a.get("sensor", ""), t0_s=float(a.get("t0_s", 0.0)),
                            extra={k: v for k, v in a.items() if k not in known})

    def raw(self, name: str, dtype=np.float64) -> RawChannel:
        with self._h5() as h:
            stats = self._stats(h, name)
            try:
                data = h[_RAW][name][()].astype(dtype, copy=False)
            except OSError as e:
                raise RunFileError(f"{self.path}: /raw/{name} cannot be read (corrupt?): {e}") from None
        data.flags.writeable = False  # raw data are read-only to processing
        return RawChannel(data, stats)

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
            cols = {f: ev[f][()] for f in _EVENT_FIELDS}
        for f in ("kind", "message"):
            cols[f] = [x.decode() for x in cols[f]]
        return pd.DataFrame(cols)

    @property
    def processed(self) -> ProcessedSignals | None:
        if not self.has_processed:
            return None
        with self._h5() as h:
            g = h[_PROCESSED]
            return ProcessedSignals(signals={k: v[()] for k, v in g.items()},
                                    signal_attrs={k: _attrs_dict(v) for k, v in g.items()},
                                    attrs=_attrs_dict(g))

    def to_dataframe(self):
        """Pandas view of the processed signals (index: time in s)."""
        p = self.processed
        if p is None:
            raise RunFileError(f"{self.path}: has no /processed group; run `drillrig process {self.path}` first")
        return p.to_dataframe()

    def analysis(self, kind: str) -> tuple[dict[str, np.ndarray], dict[str, dict], dict]:
        """``(datasets, dataset_attrs, group_attrs)`` of ``/analysis/<kind>``."""
        with self._h5() as h:
            if _ANALYSIS not in h or kind not in h[_ANALYSIS]:
                raise RunFileError(f"{self.path}: no /analysis/{kind}; present: {self.analysis_kinds}")
            g = h[_ANALYSIS][kind]
            return ({k: v[()] for k, v in g.items()}, {k: _attrs_dict(v) for k, v in g.items()}, _attrs_dict(g))

    def truth(self) -> tuple[dict[str, np.ndarray], dict]:
        """``(datasets, attrs)`` of ``/truth``; dataset keys are paths relative to /truth."""
        with self._h5() as h:
            if _TRUTH not in h:
                raise RunFileError(f"{self.path}: no /truth group (source is {self.source!r})")
            out: dict[str, np.ndarray] = {}
            h[_TRUTH].visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
            return out, _attrs_dict(h[_TRUTH])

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

    def __repr__(self):
        return (f"<Run {self.run_id!r} {self.source} {self.path.name}: {len(self.raw_channels)} raw channels, "
                f"processed={self.has_processed}, analysis={self.analysis_kinds}>")


def open_run(path: str | os.PathLike) -> Run:
    """Open a run file for reading; raises :class:`RunFileError` naming the file if it is not a valid run."""
    return Run(path)


# ---------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------
Datasets = Mapping[str, tuple[np.ndarray, Mapping[str, Any]]]


def write_results(path: str | os.PathLike, *, processed: Datasets | None = None,
                  processed_attrs: Mapping[str, Any] | None = None,
                  analysis: Mapping[str, tuple[Datasets, Mapping[str, Any]]] | None = None,
                  provenance: list[dict] | None = None, events: Iterable[tuple[float, str, str]] = ()) -> None:
    """Replace ``/processed`` and/or ``/analysis`` of an existing run.

    New results are written to a staging group first and swapped in only once complete,
    so a crash part-way leaves raw data and any earlier results as they were.  Raw data
    are never touched.  ``processed_attrs`` must hold ``t_start`` and ``t_end``;
    ``provenance`` (a list of ``{"step", "params", ...}``) is recorded with them.
    ``events`` (t_s, kind, message) found by processing are appended to ``/events``.
    """
    path = Path(path)
    h = _open_h5(path, "r+")
    with h:
        _check_schema(path, h)
        if _STAGING in h:  # left over from an interrupted earlier attempt
            del h[_STAGING]
        st = h.create_group(_STAGING)
        prov = json.dumps(provenance or [])
        if processed is not None:
            attrs = dict(processed_attrs or {})
            for req in ("t_start", "t_end"):
                if req not in attrs:
                    raise RunFileError(f"{path}: processed results lack attr {req!r}")
            attrs.setdefault("sample_rate_hz", PROCESSED_RATE_HZ)
            g = st.create_group(_PROCESSED)
            _set_attrs(g, {**attrs, "provenance": prov, "software_version": _software_version(),
                           "created_utc": _utc_now()})
            for name, (data, a) in processed.items():
                ds = g.create_dataset(name, data=np.asarray(data, dtype=np.float64))
                _set_attrs(ds, a)
        if analysis is not None:
            ga = st.create_group(_ANALYSIS)
            _set_attrs(ga, {"provenance": prov, "software_version": _software_version(), "created_utc": _utc_now()})
            for kind, (datasets, gattrs) in analysis.items():
                gk = ga.create_group(kind)
                _set_attrs(gk, gattrs)
                for name, (data, a) in datasets.items():
                    ds = gk.create_dataset(name, data=np.asarray(data))
                    _set_attrs(ds, a)
        h.flush()
        for grp in (_PROCESSED, _ANALYSIS):
            if grp in st:
                if grp in h:
                    del h[grp]
                h.move(f"{_STAGING}/{grp}", grp)
        del h[_STAGING]
        for t_s, kind, message in events:
            _append_event(h[_EVENTS], t_s, kind, message)
