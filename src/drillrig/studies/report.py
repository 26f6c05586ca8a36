"""``drillrig report RUN.h5 …``: the thesis' figures for a set of processed runs, measured or
simulated, as PNG files and one HTML page.

* Figs. 4.5 / 4.10: variance of ru_accel_z / sf_accel_z with its 95 % CI, grouped by geometric
  depth (left/right half), hydraulic pressure (column) and speed (colour, offset in the column);
* Fig. 4.6: ru_accel_z PSD, one panel per speed, one curve per pressure–depth setting;
* Fig. 4.7: furrow-peak minus opener-to-packer-peak power contribution, grouped as Fig. 4.5;
* Fig. 4.8: sinkage of two pressure–sinkage relations (Eq. 2.8) at the static contact pressures of
  the two hydraulic pressures — the thesis' illustration of how more load amplifies soil variation;
* Fig. 4.9: mean packer-wheel force, grouped as Fig. 4.5, in the load cell's sign convention
  (compression negative, :data:`FORCE_SIGNS`);
* Fig. 4.11: simulated row-unit PSD with terrain input at one place at a time (walking axle, tail
  wheel, row unit) and everywhere, at the lowest speed of the runs, beside the measured runs there;
* Fig. 4.12: boom–row-unit coherence per speed with each run's 95 % spurious threshold.

In every figure measured runs (acquired or imported) and simulated runs are drawn apart:
filled circles and solid lines are measured, open squares and dashed lines simulated.  Runs
repeated at one condition are drawn side by side.  The inputs are read from each run's
``/processed`` and ``/analysis`` (``drillrig process`` or ``simulate`` wrote them; a raw run is
processed in memory, its file left as it was); Fig. 4.11
simulates its four single-input runs (``single_inputs=False`` leaves it out).
"""
from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.figure import Figure  # not pyplot: no backend chosen here (the CLI or the user chooses it)

from drillrig.processing.plots import plot_psd
from drillrig.processing.provenance import left_out
from drillrig.processing.results import Analysis, Coherence, Spectrum, VarianceTable
from drillrig.runfile import NO_ANALYSIS_ADVICE, open_run
from drillrig.utils.constants import PROCESSED_RATE_HZ
from drillrig.utils.errors import DrillrigError, RunFileError
from drillrig.utils.htmlpage import esc, figure, write_page
from drillrig.utils.outputs import atomic_write, save_figure

COHERENCE_PAIR = ("boom_accel_z", "ru_accel_z")
# sign of each force the report shows, as the sensor measures it
FORCE_SIGNS = {"pw_force": "negative = the load cell in compression: the cylinder presses the packer wheel "
                           "into the soil (thesis Fig. 4.9)"}
# how a run is drawn, by its source: measured filled circles / solid lines, simulated open squares / dashed
MEASURED, SIMULATED = "measured", "simulated"
STYLE = {MEASURED: {"marker": "o", "filled": True, "ls": "-"}, SIMULATED: {"marker": "s", "filled": False, "ls": "--"}}
# Fig. 4.8 (§4.3.1): two hypothetical Bekker soils p = k u^n (Eq. 2.8), firmer near an old furrow (P1),
# and the static packer contact pressures the thesis associates with P_hyd = 5500 and 8275 kPa
SINKAGE_SOILS_KPA_M = {"P1 (firm, near a furrow)": (2500.0, 0.6), "P2 (less firm)": (2600.0, 0.65)}
SINKAGE_STATIC_PRESSURES_KPA = {5500.0: 125.0, 8275.0: 150.0}
# Fig. 4.11: which terrain inputs each single-input simulation keeps (the others flat)
SINGLE_INPUTS = {"all wheels": {}, "walking axle only": {"terrain_tail_wheel": False, "terrain_row_units": False},
                 "tail wheel only": {"terrain_walking_axle": False, "terrain_row_units": False},
                 "row unit only": {"terrain_walking_axle": False, "terrain_tail_wheel": False}}


def kind_of(source: str) -> str:
    """``"measured"`` for acquired and imported runs, ``"simulated"`` for simulated ones."""
    return SIMULATED if source == "simulated" else MEASURED


@dataclass
class ReportRun:
    """What the report needs from one processed run."""

    path: str
    run_id: str
    source: str
    speed_mps: float
    pressure_kpa: float
    depth_mm: float
    spectrum: Spectrum
    variance: VarianceTable
    coherence: Coherence | None
    peak_difference_pct: float
    pw_force_mean_n: float
    daq_simulated: bool = False      # recorded from devices DAQmx simulates (Device.is_simulated)
    left_out: dict[str, str] = field(default_factory=dict)    # signal -> why processing left it out (a dead channel)

    @classmethod
    def load(cls, path: str | os.PathLike) -> ReportRun:
        """A processed run's ``/analysis`` and ``/processed``; a raw run is processed in memory (as
        ``compare`` does), leaving the file as it was."""
        run = open_run(path)
        m = run.meta
        if run.processed is not None and Spectrum.KIND in run.analysis_kinds:
            a = Analysis.from_run(run)
            pw = run.processed.signals.get("pw_force")
            spectrum, variance, coherence, pc = a.spectrum, a.variance, a.coherence, a.peak_contribution
            pw_mean = float(np.mean(pw)) if pw is not None else np.nan
            provenance = run.provenance
        elif run.raw_channels:
            from drillrig.processing.pipeline import process_in_memory

            res = process_in_memory(run.path, "report")
            spectrum, variance, coherence, pc = res.spectrum, res.variance, res.coherence, res.peak_contribution
            pw_mean = res.mean.get("pw_force", np.nan)
            provenance = res.provenance
        elif run.simulated_without_analysis:
            raise RunFileError(f"{run.path}: nothing to report: {NO_ANALYSIS_ADVICE}")
        else:
            raise RunFileError(f"{run.path}: neither /processed with /analysis/psd nor /raw channels: "
                               f"nothing to report")
        diff = pc.difference_pct("ru_accel_z") if pc is not None and "ru_accel_z" in pc.shares_pct else np.nan
        return cls(str(path), run.run_id, run.source, float(m["speed_mps"]), float(m["hydraulic_pressure_kpa"]),
                   float(m["depth_mm"]), spectrum, variance, coherence, diff, pw_mean,
                   daq_simulated=bool(int(m.get("daq_is_simulated", 0))), left_out=left_out(provenance)[0])


def runs_table(runs: list[ReportRun]) -> pd.DataFrame:
    """One row per run: conditions, row-unit and subframe variance with CI, Fig. 4.7 and 4.9 values."""
    rows = []
    for r in runs:
        row = {"run_id": r.run_id, "source": r.source, "daq_simulated": r.daq_simulated, "speed_mps": r.speed_mps,
               "pressure_kpa": r.pressure_kpa, "depth_mm": r.depth_mm,
               "peak_contribution_difference_pct": r.peak_difference_pct,
               "pw_force_mean_n": r.pw_force_mean_n, "left_out": ", ".join(r.left_out), "path": r.path}
        for sig in ("ru_accel_z", "sf_accel_z"):
            if sig in r.variance.rows.index:
                v = r.variance[sig]
                row.update({f"{sig}_var": v["variance"], f"{sig}_ci_low": v["ci_low"], f"{sig}_ci_high": v["ci_high"]})
        rows.append(row)
    return pd.DataFrame(rows)


def _speed_colours(speeds):
    cmap = matplotlib.colormaps["viridis"]
    s = sorted(set(speeds))
    return {v: cmap(i / max(len(s) - 1, 1) * 0.9) for i, v in enumerate(s)}


def plot_grouped(table: pd.DataFrame, value: str, ax, *, low: str | None = None, high: str | None = None,
                 ylabel: str = "", title: str = ""):
    """Thesis Fig. 4.5 layout: one column per (depth, pressure), speeds side by side within it."""
    groups = sorted({(d, p) for d, p in zip(table["depth_mm"], table["pressure_kpa"])})
    colours = _speed_colours(table["speed_mps"])
    speeds = sorted(colours)
    width = 0.8
    for gi, (d, p) in enumerate(groups):
        sub = table[(table["depth_mm"] == d) & (table["pressure_kpa"] == p)]
        for si, v in enumerate(speeds):
            pts = sub[sub["speed_mps"] == v]
            for ri, (_, r) in enumerate(pts.iterrows()):
                slot = (si + (ri + 1) / (len(pts) + 1)) / len(speeds)
                x = gi - width / 2 + width * slot
                yerr = None
                if low is not None and np.isfinite(r[low]):
                    yerr = [[r[value] - r[low]], [r[high] - r[value]]]
                st = STYLE[kind_of(r["source"])]
                ax.errorbar(x, r[value], yerr=yerr, fmt=st["marker"], color=colours[v], capsize=3, ms=5,
                            mfc=colours[v] if st["filled"] else "none", label=f"{v:g} m/s")
    ax.set_xticks(range(len(groups)), [f"{d:g} mm\n$P_{{hyd}}$ {p:g} kPa" for d, p in groups], fontsize=8)
    for gi in range(1, len(groups)):
        ax.axvline(gi - 0.5, color="0.8", lw=0.8)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, axis="y", alpha=0.3)
    unique = {f"{v:g} m/s": ax.plot([], [], color=colours[v], lw=6)[0] for v in speeds}   # colour: speed
    for kind in sorted({kind_of(s) for s in table["source"]}):                              # marker: source
        st = STYLE[kind]
        unique[kind] = ax.plot([], [], st["marker"], color="k", mfc="k" if st["filled"] else "none", ls="")[0]
    ax.legend(unique.values(), unique.keys(), fontsize=8, title="speed; source")
    return ax


def plot_psd_grid(runs: list[ReportRun], signal: str = "ru_accel_z", fmax_hz: float = 15.0):
    """Thesis Fig. 4.6: one panel per speed, a curve per pressure–depth setting (and repeat)."""
    speeds = sorted({r.speed_mps for r in runs})
    fig = Figure(figsize=(8, 3.2 * len(speeds)))
    axes = fig.subplots(len(speeds), 1, squeeze=False)
    for ax, v in zip(axes[:, 0], speeds):
        for r in sorted((r for r in runs if r.speed_mps == v), key=lambda r: (r.pressure_kpa, r.depth_mm)):
            if signal in r.spectrum.psd:
                kind = kind_of(r.source)
                plot_psd(r.spectrum, [signal], ax=ax, fmax_hz=fmax_hz,
                         label_prefix=f"{kind} P {r.pressure_kpa:g} kPa, {r.depth_mm:g} mm ({r.run_id}): ")
                ax.lines[-1].set_linestyle(STYLE[kind]["ls"])
        ax.set_title(f"{signal} PSD, {v:g} m/s")
    return fig


def plot_coherence_by_speed(runs: list[ReportRun], pair=COHERENCE_PAIR, fmax_hz: float = 12.0):
    """Thesis Fig. 4.12: coherence of the pair per run, each with its 95 % spurious threshold."""
    fig = Figure(figsize=(8, 4.5))
    ax = fig.subplots()
    colours = _speed_colours([r.speed_mps for r in runs])
    for r in sorted(runs, key=lambda r: r.speed_mps):
        if r.coherence is None or tuple(pair) not in r.coherence.pairs:
            continue
        f = r.coherence.frequency_hz
        keep = f <= fmax_hz
        c, kind = colours[r.speed_mps], kind_of(r.source)
        ax.plot(f[keep], r.coherence[pair][keep], color=c, ls=STYLE[kind]["ls"],
                label=f"{kind} {r.speed_mps:g} m/s ({r.run_id})")
        ax.axhline(r.coherence.threshold, color=c, ls=":", lw=1)
    ax.set_ylim(0, 1)
    ax.set_xlabel("Frequency (Hz)")
    ax.set_ylabel("Magnitude-squared coherence γ² (–)")
    ax.set_title(f"{pair[0]} – {pair[1]} coherence (solid measured, dashed simulated); "
                 f"dotted: 95 % spurious threshold", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def sinkage_m(pressure_kpa, k_kpa_per_mn: float, n: float):
    """Static sinkage (m) under ``pressure_kpa`` of a soil ``p = k u^n`` (thesis Eq. 2.8, inverted)."""
    return (np.asarray(pressure_kpa, dtype=float) / k_kpa_per_mn) ** (1.0 / n)


def plot_sinkage_illustration(hydraulic_kpa=tuple(SINKAGE_STATIC_PRESSURES_KPA)):
    """Thesis Fig. 4.8: the two soils' pressure–sinkage curves and the sinkage difference Δu at the static
    contact pressure of each hydraulic pressure (a model illustration: no run's data in it)."""
    fig = Figure(figsize=(8, 4.5))
    ax = fig.subplots()
    u = np.linspace(0.0, 0.02, 400)
    for (label, (k, n)), colour in zip(SINKAGE_SOILS_KPA_M.items(), ("C0", "C1")):
        ax.plot(1000 * u, k * u ** n, color=colour, label=f"{label}: k = {k:g} kPa/mⁿ, n = {n:g}")
    for p_hyd in hydraulic_kpa:
        p = SINKAGE_STATIC_PRESSURES_KPA[p_hyd]
        u1, u2 = (float(sinkage_m(p, k, n)) for k, n in SINKAGE_SOILS_KPA_M.values())
        ax.hlines(p, 1000 * u1, 1000 * u2, color="k", lw=1.5)
        ax.annotate(f"$P_{{hyd}}$ {p_hyd:g} kPa: p = {p:g} kPa, Δu = {1000 * (u2 - u1):.2f} mm",
                    (1000 * u2, p), xytext=(6, -4), textcoords="offset points", fontsize=8)
    ax.set_xlabel("Sinkage u (mm)")
    ax.set_ylabel("Contact pressure p (kPa)")
    ax.set_title("Pressure–sinkage (Eq. 2.8): more static load, more sinkage difference\n"
                 "(an illustration of the soil model: no measured or simulated points)", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def single_input_spectra(speed_mps: float, pressure_kpa: float, depth_mm: float, *, duration_s: float = 20.0,
                         seed: int = 0, resolution_hz: float = 0.25, signal: str = "ru_accel_z",
                         progress: bool = True) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Thesis Fig. 4.11's simulations: ``{label: (frequency_hz, psd)}`` of ``signal`` with terrain input at
    one place at a time (:data:`SINGLE_INPUTS`), the same terrain seed for all."""
    from drillrig.processing.spectra import welch_psd
    from drillrig.simulation import Conditions, simulate
    from drillrig.utils.progress import progress as progress_bar

    out = {}
    for label, switches in progress_bar(SINGLE_INPUTS.items(), desc="Fig. 4.11 simulations", unit="run",
                                        quiet=not progress):
        res = simulate(Conditions(speed_mps, pressure_kpa, depth_mm, duration_s, seed), switches=switches)
        out[label] = welch_psd(res.processed()[signal], PROCESSED_RATE_HZ, resolution_hz)
    return out


def plot_single_inputs(spectra: dict, measured: list[ReportRun], speed_mps: float, signal: str = "ru_accel_z",
                       fmax_hz: float = 15.0):
    """Thesis Fig. 4.11: the single-input simulations (dashed) and the measured runs at that speed (solid)."""
    fig = Figure(figsize=(8, 4.5))
    ax = fig.subplots()
    for (label, (f, p)), colour in zip(spectra.items(), ("k", "C0", "C1", "C3")):
        keep = (f > 0) & (f <= fmax_hz)
        ax.semilogy(f[keep], p[keep], color=colour, ls=STYLE[SIMULATED]["ls"], label=f"{SIMULATED}: {label}")
    for r in measured:
        f = r.spectrum.frequency_hz
        keep = (f > 0) & (f <= fmax_hz)
        ax.semilogy(f[keep], r.spectrum.psd[signal][keep], color="0.4", ls=STYLE[MEASURED]["ls"], lw=1.5,
                    label=f"{MEASURED}: {r.run_id}")
    ax.set_xlabel("Frequency (Hz)")
    ax.set_ylabel(f"{signal} PSD ((m/s²)²/Hz)")
    ax.set_title(f"Row-unit response to terrain at one place at a time, {speed_mps:g} m/s", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return fig


FIGURES = {
    "fig4_5_ru_accel_variance": "Fig. 4.5 — row-unit vertical acceleration variance with 95 % CI",
    "fig4_6_ru_accel_psd": "Fig. 4.6 — row-unit vertical acceleration PSD by condition",
    "fig4_7_peak_contribution": "Fig. 4.7 — furrow minus opener-to-packer peak power contribution",
    "fig4_8_sinkage": "Fig. 4.8 — sinkage difference of two soils at the two static loads (Eq. 2.8)",
    "fig4_9_pw_force_mean": "Fig. 4.9 — mean packer-wheel force (load cell compression negative)",
    "fig4_10_sf_accel_variance": "Fig. 4.10 — subframe vertical acceleration variance with 95 % CI",
    "fig4_11_single_inputs": "Fig. 4.11 — simulated row-unit PSD with single terrain inputs",
    "fig4_12_coherence": "Fig. 4.12 — boom–row-unit coherence with the spurious threshold",
}
NOTES = {
    "fig4_8_sinkage": "An illustration of the soil model (thesis §4.3.1): it holds no run's data.",
    "fig4_9_pw_force_mean": "Sign convention: " + FORCE_SIGNS["pw_force"] + ".",
    "fig4_11_single_inputs": "Simulated here (dashed), at the lowest speed of the runs and the first run's "
                             "pressure and depth; the measured runs at that speed are solid.",
}
LEGEND = ("Measured runs (acquired or imported): filled circles, solid lines. "
          "Simulated runs: open squares, dashed lines.")


def write_report(paths: list[str | os.PathLike], out_dir: str | os.PathLike, title: str = "drillrig report", *,
                 single_inputs: bool = True, single_input_duration_s: float = 20.0, progress: bool = True) -> Path:
    """Render every figure of :data:`FIGURES` for the runs to ``out_dir``; returns the HTML page.

    ``single_inputs=False`` leaves out Fig. 4.11 (it simulates four runs of ``single_input_duration_s``).

    Parameters
    ----------
    paths : list of str or os.PathLike
        The run files, processed or raw (a raw run is processed in memory); one given twice is reported once.
    out_dir : str or os.PathLike
        The report's folder (created), for ``index.html``, the PNG figures and ``runs.csv``.
    title : str, default "drillrig report"
        The page's title.
    single_inputs : bool, default True
        Simulate and draw Fig. 4.11.
    single_input_duration_s : float, default 20.0
        Simulated time of each of Fig. 4.11's runs (s).
    progress : bool, default True
        Show a progress bar for Fig. 4.11's simulations.

    Returns
    -------
    pathlib.Path
        The HTML page, ``out_dir/index.html``.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise DrillrigError(f"--out {out}: is a file, and a report is a folder (index.html beside its PNG figures); "
                            f"choose a folder, new or existing")
    unique = {}
    for p in paths:          # a run given twice would be drawn twice, as if two runs agreed
        key = os.path.normcase(os.path.realpath(p))
        if key in unique:
            warnings.warn(f"{p}: given more than once; reported once", stacklevel=2)
        unique.setdefault(key, p)
    runs = [ReportRun.load(p) for p in unique.values()]
    if not runs:
        raise RunFileError("report: no run files given")
    for line in left_out_lines(runs):      # said on the command line as on the page: a figure lacks the run
        warnings.warn(line, stacklevel=2)
    out.mkdir(parents=True, exist_ok=True)
    table = runs_table(runs)
    figs = {}

    def grouped(value, low=None, high=None, ylabel="", title=""):
        fig = Figure(figsize=(8, 4.5))
        ax = fig.subplots()
        plot_grouped(table, value, ax, low=low, high=high, ylabel=ylabel, title=title)
        return fig

    for sig, name, label in (("ru_accel_z", "fig4_5_ru_accel_variance", "Row unit"),
                             ("sf_accel_z", "fig4_10_sf_accel_variance", "Subframe")):
        figs[name] = grouped(f"{sig}_var", f"{sig}_ci_low", f"{sig}_ci_high", "Acceleration variance ((m/s²)²)",
                             f"{label} accel z variance (95 % CI)")
    figs["fig4_6_ru_accel_psd"] = plot_psd_grid(runs)
    fig = grouped("peak_contribution_difference_pct", ylabel="Difference in relative power contribution (%)",
                  title="Peak contribution difference (+: larger furrow peak)")
    fig.axes[0].axhline(0.0, color="k", lw=0.8)
    figs["fig4_7_peak_contribution"] = fig
    figs["fig4_8_sinkage"] = plot_sinkage_illustration()
    figs["fig4_9_pw_force_mean"] = grouped("pw_force_mean_n", ylabel="Force (N); load cell compression < 0",
                                           title="Mean packer wheel resultant force (negative: the load cell "
                                                 "in compression)")
    if single_inputs:
        v = min(r.speed_mps for r in runs)
        first = min(runs, key=lambda r: r.speed_mps)
        spectra = single_input_spectra(v, first.pressure_kpa, first.depth_mm, duration_s=single_input_duration_s,
                                       resolution_hz=first.spectrum.resolution_hz, progress=progress)
        figs["fig4_11_single_inputs"] = plot_single_inputs(
            spectra, [r for r in runs if r.speed_mps == v and kind_of(r.source) == MEASURED
                      and "ru_accel_z" in r.spectrum.psd], v)
    figs["fig4_12_coherence"] = plot_coherence_by_speed(runs)
    files = {}
    figs = {n: figs[n] for n in FIGURES if n in figs}    # in the thesis' order
    for name, fig in figs.items():
        fig.tight_layout()
        files[name] = out / f"{name}.png"
        save_figure(fig, files[name], dpi=110)
    with atomic_write(out / "runs.csv", newline="") as f:
        table.to_csv(f, index=False)
    return write_page(out, title, _body(title, table, files, _left_out_note(runs)))


def left_out_lines(runs: list[ReportRun]) -> list[str]:
    """One line per run whose processing left signals out (dead channels): the run, the signals and why; a
    figure of such a signal lacks the run."""
    lines = []
    for r in runs:
        by_reason: dict[str, list[str]] = {}
        for signal, why in r.left_out.items():
            by_reason.setdefault(why, []).append(signal)
        if by_reason:
            lines.append(f"{r.run_id}: left out by processing, so missing from the figures of them: "
                         + "; ".join(f"{', '.join(signals)} ({why})" for why, signals in by_reason.items()))
    return lines


def _left_out_note(runs: list[ReportRun]) -> str:
    """A paragraph naming the signals processing left out of each run, and why ('' when none)."""
    lines = left_out_lines(runs)
    if not lines:
        return ""
    return ("<p><b>Signals left out</b> (dead channels):</p>\n<ul>\n"
            + "".join(f"<li>{esc(line)}</li>\n" for line in lines) + "</ul>\n")


def _simulated_devices_note(table: pd.DataFrame) -> str:
    """A warning paragraph naming the runs recorded from DAQ devices that DAQmx simulates ('' when none)."""
    ids = table.loc[table["daq_simulated"].astype(bool), "run_id"].tolist()
    if not ids:
        return ""
    return (f"<p><b>Recorded from DAQ devices that DAQmx simulates</b> (Device.is_simulated), not measurements "
            f"of a machine: {esc(', '.join(map(str, ids)))}.</p>\n")


def _body(title: str, table: pd.DataFrame, files: dict[str, Path], left_out_note: str = "") -> list[str]:
    return [f"<h1>{esc(title)}</h1>",
            f"<p>{len(table)} runs (thesis §4.3 figures). {esc(LEGEND)}</p>",
            _simulated_devices_note(table) + left_out_note,
            table.drop(columns=["path"]).to_html(index=False, float_format=lambda x: f"{x:.4g}"),
            *(f"<h2>{esc(FIGURES[n])}</h2>\n" + (f"<p>{esc(NOTES[n])}</p>\n" if n in NOTES else "") + figure(p, n)
              for n, p in files.items())]
