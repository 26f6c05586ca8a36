"""The processing chain of ``drillrig process`` (DESIGN.md section 5, thesis section 4.2.4, Appendix B).

calibrate → FIR low-pass and decimate to 100 Hz → linkage geometry (true angles, opener
trips) → steady-state window → gravity correction → trim → analysis (Welch PSD,
variance with CI, coherence, band power).  Each step is a kernel in its own module;
this module only chains them, reads the run, and records every step with its
parameters in the run's provenance.  Raw data are read, never written.
"""
from __future__ import annotations

import logging
import os
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from drillrig.calibration import CalibrationSet
from drillrig.constants import PROCESSED_RATE_HZ
from drillrig.daqconfig import DaqConfig
from drillrig.errors import DrillrigError, RunFileError
from drillrig.processing import filters, gravity, linkage, spectra, steady
from drillrig.processing.results import Coherence, ProcessingResult, Spectrum, VarianceTable
from drillrig.runfile import open_run, write_results
from drillrig.signals import CANONICAL_SIGNALS
from drillrig.simulation.parameters import machine_lengths_m
from drillrig.validate import check_equal_lengths

log = logging.getLogger(__name__)

DEFAULT_COHERENCE_PAIRS = (("boom_accel_z", "ru_accel_z"), ("sf_accel_z", "ru_accel_z"),
                           ("pw_force", "ru_accel_z"))
# 1 Hz bands over 0.5-15.5 Hz, the band of interest for row-unit vibration (thesis Figs. 4.6, 4.7)
DEFAULT_BANDS_HZ = tuple((0.5 + k, 1.5 + k) for k in range(15))
BOOM_ACCEL = ("boom_accel_x", "boom_accel_y", "boom_accel_z")
BOOM_GYRO = ("boom_gyro_x", "boom_gyro_y", "boom_gyro_z")
FRAME_ATTR = {
    "boom_accel": "earth-fixed (x forward, y left, z up), gravity removed",
    "axis": "sensor axis (body z of its frame), gravity projection removed",
}


@dataclass(frozen=True)
class ProcessingOptions:
    """Parameters of the processing chain; every field is recorded in the run's provenance."""

    filter_design: str = "default"            # or "thesis30": the thesis' 30th-order FIR
    window_s: tuple[float, float] | None = None      # manual steady window override (s)
    stationary_s: tuple[float, float] | None = None  # stationary period for the initial attitude (s)
    resolution_hz: float = 0.25
    overlap: float = 0.5
    psd_window: str = "hann"
    confidence: float = 0.95
    coherence_pairs: tuple[tuple[str, str], ...] = DEFAULT_COHERENCE_PAIRS
    bands_hz: tuple[tuple[float, float], ...] = DEFAULT_BANDS_HZ
    on_out_of_range: str = "error"            # calibration: "error" | "warn"
    # spatial periods of the two row-unit inputs (thesis section 4.3.1), from the parameter set
    # (residual furrows crossed at an angle; opener to packer wheel); a measured run may override them
    furrow_spacing_along_travel_m: float = field(
        default_factory=lambda: machine_lengths_m()["furrow_spacing_along_travel"])
    opener_packer_distance_m: float = field(default_factory=lambda: machine_lengths_m()["opener_packer_distance"])
    stationary_margin_s: float = 1.0          # stationary period ends this long before the lowering

    def analysis_params(self) -> dict:
        return {k: v for k, v in asdict(self).items()
                if k in ("resolution_hz", "overlap", "psd_window", "confidence", "coherence_pairs", "bands_hz",
                         "furrow_spacing_along_travel_m", "opener_packer_distance_m")}


@dataclass
class _Chain:
    """Signals at 100 Hz on a common time base, and what each step recorded."""

    signals: dict[str, np.ndarray] = field(default_factory=dict)
    attrs: dict[str, dict] = field(default_factory=dict)
    provenance: list[dict] = field(default_factory=list)
    events: list[tuple[float, str, str]] = field(default_factory=list)

    def record(self, step: str, **params):
        self.provenance.append({"step": step, "params": params})


def _calibrate_and_decimate(run, cfg: DaqConfig, cal: CalibrationSet, opts: ProcessingOptions, chain: _Chain):
    """Channel by channel, so that memory holds one full-rate channel at a time."""
    run.require_raw([c.name for c in cfg.channels])
    check_equal_lengths({c.name: run.raw_stats(c.name).n_samples for c in cfg.channels}, str(run.path),
                        exc=RunFileError)
    design = None
    for c in cfg.channels:
        stats = run.raw_stats(c.name)
        table = cal[c.sensor]
        if stats.units.replace(" ", "") != table.raw_units.replace(" ", ""):
            raise RunFileError(f"{run.path}: /raw/{c.name} is in {stats.units!r} but calibration "
                               f"{c.sensor!r} expects {table.raw_units!r}")
        if design is None:
            fs_in = stats.sample_rate_hz
            design = filters.design_decimation(fs_in, PROCESSED_RATE_HZ, design=opts.filter_design)
        elif stats.sample_rate_hz != fs_in:
            raise RunFileError(f"{run.path}: /raw/{c.name} is sampled at {stats.sample_rate_hz} Hz, "
                               f"other channels at {fs_in} Hz; one task clock is expected")
        eng = table.apply(run.raw(c.name).data, channel=c.name, on_out_of_range=opts.on_out_of_range)
        y, _ = filters.decimate(eng, fs_in, PROCESSED_RATE_HZ, design=design)
        chain.signals[c.signal] = y
        chain.attrs[c.signal] = {"units": table.units, "raw_channel": c.name, "sensor": c.sensor,
                                 "calibration_status": table.status}
    n = min(len(v) for v in chain.signals.values())
    for k in chain.signals:
        chain.signals[k] = chain.signals[k][:n]
    chain.record("calibrate", tables={c.name: c.sensor for c in cfg.channels},
                 on_out_of_range=opts.on_out_of_range)
    chain.record("decimate", fs_in_hz=fs_in, fs_out_hz=PROCESSED_RATE_HZ, design=opts.filter_design,
                 description=design.description)


def _linkage(cfg: DaqConfig, chain: _Chain):
    geom = linkage.load_geometry(cfg.section("geometry", {}), where=f"{cfg.source}: geometry")
    used = {}
    for c in cfg.channels:
        name = c.options.get("linkage")
        if name:
            fourbar = geom.linkage(name)
            chain.signals[c.signal] = linkage.true_angle_from_pot(chain.signals[c.signal], fourbar)
            chain.attrs[c.signal]["units"] = CANONICAL_SIGNALS[c.signal].units
            used[c.signal] = name
    s = chain.signals
    if "ru_cyl_length" in s:  # the string pot reads extension from its zero; the signal is pin-to-pin
        s["ru_cyl_length"] = linkage.cylinder_length_from_string_pot(s["ru_cyl_length"], geom.row_unit)
    chain.record("linkage", linkages=used, stringpot_zero_length_m=geom.row_unit.stringpot_zero_length_m)
    if "ru_cyl_length" in s and "angle_ru_link" in s:
        trips = linkage.detect_opener_trips(s["ru_cyl_length"], s["angle_ru_link"], PROCESSED_RATE_HZ,
                                            geom.row_unit)
        for t0, t1, departure in trips:
            how = "shorter" if departure < 0 else "longer"
            chain.events.append((t0, "opener_trip",
                                 f"cylinder {1000 * abs(departure):.1f} mm {how} than the link angle implies, "
                                 f"{t0:.2f}-{t1:.2f} s"))
        chain.record("opener_trip_detection", n_trips=len(trips))


def _steady_window(opts: ProcessingOptions, duration_s: float, chain: _Chain):
    s = chain.signals
    detected = None
    if "p_ru" in s and "angle_ru_link" in s:
        try:
            detected = steady.detect_steady_window(s["p_ru"], s["angle_ru_link"], PROCESSED_RATE_HZ)
        except DrillrigError:
            if opts.window_s is None:
                raise
    if opts.window_s is not None:
        t0, t1 = opts.window_s
        if not 0 <= t0 < t1 <= duration_s:
            raise DrillrigError(f"window {t0}:{t1} s lies outside the record (0 to {duration_s:.2f} s)")
        method = "manual"
    elif detected is not None:
        t0, t1, method = detected.t_start_s, detected.t_end_s, detected.method
    else:
        raise DrillrigError("cannot detect the steady window without p_ru and angle_ru_link; "
                            "give it with --window T0:T1")
    chain.record("steady_window", t_start_s=t0, t_end_s=t1, method=method)
    return t0, t1, detected


def _gravity(opts: ProcessingOptions, detected, chain: _Chain):
    s = chain.signals
    if not all(k in s for k in BOOM_ACCEL + BOOM_GYRO):
        return
    if opts.stationary_s is not None:
        st0, st1 = opts.stationary_s
    elif detected is not None:
        st0, st1 = 0.0, detected.t_lowered_s - opts.stationary_margin_s
    else:
        raise DrillrigError("no stationary period known for the initial attitude; give --stationary T0:T1")
    i0, i1 = int(st0 * PROCESSED_RATE_HZ), int(st1 * PROCESSED_RATE_HZ)
    if i1 - i0 < PROCESSED_RATE_HZ:
        raise DrillrigError(f"stationary period {st0:.2f}-{st1:.2f} s is shorter than 1 s; "
                            "give a longer one with --stationary T0:T1")
    accel = np.vstack([s[k] for k in BOOM_ACCEL])
    gyro = np.vstack([s[k] for k in BOOM_GYRO])
    roll0, pitch0 = gravity.stationary_attitude(accel[:, i0:i1])
    bias = gravity.gyro_bias(gyro[:, i0:i1])
    rot = gravity.propagate_orientation(gyro, PROCESSED_RATE_HZ, roll0, pitch0, bias)
    # local gravity as the IMU saw it at rest: removes the scale error a nominal g would leave
    g_mps2 = float(np.linalg.norm(accel[:, i0:i1].mean(axis=1)))
    lin = gravity.boom_linear_acceleration(accel, rot, g_mps2=g_mps2)
    for k, row in zip(BOOM_ACCEL, lin):
        s[k] = row
        chain.attrs[k]["frame"] = FRAME_ATTR["boom_accel"]
    for k, b in zip(BOOM_GYRO, bias):
        s[k] = s[k] - b
        chain.attrs[k]["bias_removed"] = float(b)
    if "angle_boom_sf" in s:
        sf_rot = gravity.subframe_rotation(rot, s["angle_boom_sf"])
        for k in ("sf_accel_z", "ru_accel_z"):  # the row unit rides on parallel links: subframe attitude
            if k in s:
                s[k] = gravity.axis_linear_acceleration(s[k], sf_rot, g_mps2=g_mps2)
                chain.attrs[k]["frame"] = FRAME_ATTR["axis"]
    chain.record("gravity_correction", stationary_s=[st0, st1], roll0_rad=float(roll0), pitch0_rad=float(pitch0),
                 g_mps2=g_mps2,
                 gyro_bias_rad_s=[float(b) for b in bias])


def process_run(path: str | os.PathLike, options: ProcessingOptions | None = None, *, write: bool = True,
                **overrides) -> ProcessingResult:
    """Process a raw run in place: write ``/processed`` and ``/analysis`` beside ``/raw``.

    ``write=False`` processes in memory only and leaves the file as it was (the result carries the
    spectrum and the steady window).  ``overrides`` replace fields of ``options`` (e.g. ``window_s=(10, 50)``).
    """
    opts = replace(options or ProcessingOptions(), **overrides)
    run = open_run(path)
    run.require_not_being_written()
    if not run.raw_channels:
        raise RunFileError(f"{run.path}: has no /raw channels to process (source {run.source!r})")
    cfg = DaqConfig.from_run(run)
    cal = CalibrationSet.from_run(run)
    chain = _Chain()
    _calibrate_and_decimate(run, cfg, cal, opts, chain)
    duration_s = len(next(iter(chain.signals.values()))) / PROCESSED_RATE_HZ
    _linkage(cfg, chain)
    t0, t1, detected = _steady_window(opts, duration_s, chain)
    _gravity(opts, detected, chain)
    i0, i1 = int(round(t0 * PROCESSED_RATE_HZ)), int(round(t1 * PROCESSED_RATE_HZ))
    processed = {k: (v[i0:i1], chain.attrs[k]) for k, v in chain.signals.items()}
    analysis, result_parts = analyse_signals({k: v[0] for k, v in processed.items()},
                                             {k: v[1]["units"] for k, v in processed.items()}, opts,
                                             speed_mps=float(run.meta["speed_mps"]), run_id=run.run_id)
    chain.record("analysis", **opts.analysis_params())
    if write:
        write_results(run.path, processed=processed,
                      processed_attrs={"t_start": i0 / PROCESSED_RATE_HZ, "t_end": i1 / PROCESSED_RATE_HZ,
                                       "t0_s": i0 / PROCESSED_RATE_HZ, "sample_rate_hz": PROCESSED_RATE_HZ},
                      analysis=analysis, provenance=chain.provenance, events=chain.events)
    return ProcessingResult(path=str(run.path), run_id=run.run_id, window_s=(t0, t1), events=chain.events,
                            provenance=chain.provenance, **result_parts)


def analyse_signals(signals: dict[str, np.ndarray], units: dict[str, str], opts: ProcessingOptions,
                    speed_mps: float | None = None, run_id: str = ""):
    """Welch PSD, variance with CI, coherence, band power of 100 Hz signals, and (when the
    towing speed is known) the Fig. 4.7 power contribution of the furrow and opener-to-packer
    pass frequencies.

    Returns ``(analysis, parts)``: the ``/analysis`` groups for :func:`write_results`, and
    the result objects (``spectrum``, ``variance``, ``coherence``, ``rms``).
    """
    fs = PROCESSED_RATE_HZ
    names = list(signals)
    X = np.vstack([signals[k] for k in names])
    f, P = spectra.welch_psd(X, fs, resolution_hz=opts.resolution_hz, overlap=opts.overlap, window=opts.psd_window)
    n_seg = spectra.n_welch_segments(X.shape[1], fs, opts.resolution_hz, opts.overlap)
    psd = dict(zip(names, P))
    spectrum = Spectrum(f, psd, dict(units), opts.resolution_hz, opts.overlap, opts.psd_window, n_seg, run_id)
    psd_group = ({"frequency_hz": (f, {"units": "Hz"}),
                  **{k: (p, {"units": f"({units[k]})^2/Hz", "signal_units": units[k]}) for k, p in psd.items()}},
                 {"resolution_hz": opts.resolution_hz, "overlap": opts.overlap, "window": opts.psd_window,
                  "n_segments": n_seg, "detrend": "mean removed", "scaling": "one-sided density"})
    rows, var_ds = [], {}
    for k in names:
        v = spectra.variance_ci(signals[k], fs, confidence=opts.confidence)
        rows.append({"signal": k, "units": f"({units[k]})^2", "variance": v.variance, "ci_low": v.ci_low,
                     "ci_high": v.ci_high, "effective_dof": v.effective_dof})
        var_ds[k] = (np.float64(v.variance), {"units": f"({units[k]})^2", "ci_low": v.ci_low,
                                              "ci_high": v.ci_high, "effective_dof": v.effective_dof})
    import pandas as pd

    variance = VarianceTable(pd.DataFrame(rows).set_index("signal"), opts.confidence, run_id)
    analysis = {"psd": psd_group,
                "variance": (var_ds, {"confidence": opts.confidence, "method": spectra.variance_ci.__doc__.split("\n")[0]})}
    pairs = [(a, b) for a, b in opts.coherence_pairs if a in signals and b in signals]
    coherence = None
    if pairs:
        coh_ds, coh = {}, {}
        for a, b in pairs:
            fc, cxy, thr = spectra.coherence(signals[a], signals[b], fs, resolution_hz=opts.resolution_hz,
                                             overlap=opts.overlap, window=opts.psd_window)
            coh[(a, b)] = cxy
            coh_ds[Coherence.dataset_name(a, b)] = (cxy, {"signal_a": a, "signal_b": b})
        coh_ds["frequency_hz"] = (fc, {"units": "Hz"})
        coherence = Coherence(fc, coh, float(thr), run_id)
        analysis["coherence"] = (coh_ds, {"threshold_95": float(thr), "resolution_hz": opts.resolution_hz,
                                          "overlap": opts.overlap})
    bands = np.asarray(opts.bands_hz, dtype=float)
    analysis["band_power"] = ({"bands_hz": (bands, {"units": "Hz"}),
                               **{k: (spectra.band_power(f, p, bands), {"units": f"({units[k]})^2"})
                                  for k, p in psd.items()}}, {})
    if speed_mps:
        centres = np.array([speed_mps / opts.furrow_spacing_along_travel_m, speed_mps / opts.opener_packer_distance_m])
        analysis["peak_contribution"] = (
            {"centres_hz": (centres, {"units": "Hz", "names": "furrow_pass, opener_packer_pass"}),
             **{k: (spectra.peak_contribution(f, p, centres), {"units": "%"}) for k, p in psd.items()}},
            {"bandwidth_hz": 0.5, "speed_mps": float(speed_mps),
             "definition": "percent of total power in 0.5 Hz bands at v/furrow spacing and v/opener-packer "
                           "distance (thesis Fig. 4.7); their difference is the figure's measure"})
    rms = {k: float(np.sqrt(np.mean(np.square(v)))) for k, v in signals.items()}
    return analysis, {"spectrum": spectrum, "variance": variance, "coherence": coherence, "rms": rms}


def analyse_run(path: str | os.PathLike, options: ProcessingOptions | None = None) -> ProcessingResult:
    """(Re)compute ``/analysis`` from a run's ``/processed`` (used for simulated runs, which have no raw data)."""
    opts = options or ProcessingOptions()
    run = open_run(path)
    p = run.processed
    if p is None:
        raise RunFileError(f"{run.path}: has no /processed group to analyse")
    analysis, parts = analyse_signals(p.signals, {k: p.units(k) for k in p.signals}, opts,
                                      speed_mps=float(run.meta["speed_mps"]), run_id=run.run_id)
    prov = [{"step": "analysis", "params": opts.analysis_params()}]
    write_results(run.path, analysis=analysis, provenance=prov)
    return ProcessingResult(path=str(run.path), run_id=run.run_id, window_s=(p.t_start, p.t_end),
                            provenance=run.provenance, **parts)
