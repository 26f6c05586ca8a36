"""Figures (PNG, matplotlib Agg) and an HTML report of a :class:`~drillrig.comparison.compare.Comparison`.

``write_figures(c, dir)`` draws, per signal, the PSD overlay (measured with its χ²
confidence band, model median with its ensemble band, dB/Hz) above the per-band error
bars, plus one heat map of the per-band error of every signal.  ``write_report(c, dir)``
writes those PNGs, ``comparison.json`` and an ``index.html`` that links them.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure  # not pyplot: no backend chosen here (the CLI or the user chooses it)

from drillrig.comparison import words
from drillrig.utils.htmlpage import esc, figure, write_page
from drillrig.utils.outputs import save_figure

HEATMAP = "band_errors.png"


def _figure_name(signal: str) -> str:
    return f"psd_{re.sub(r'[^A-Za-z0-9_.-]', '_', signal)}.png"


def _plot_signal(c, sig: str, path: Path) -> None:
    cur, s, f = c.curves[sig], c.settings, c.frequency_hz
    lo, hi = s.band_of_interest_hz
    fmax = min(float(f[-1]), 1.33 * hi)
    keep = f <= fmax
    fig = Figure(figsize=(8, 6.5), layout="constrained")
    ax, axb = fig.subplots(2, 1, height_ratios=[2.2, 1])
    ax.axvspan(lo, hi, color="0.95", zorder=0)
    ax.fill_between(f[keep], cur.measured_ci_low_db[keep], cur.measured_ci_high_db[keep], color="C0", alpha=0.25,
                    lw=0, label=f"measured {s.confidence:.0%} CI (χ²)")
    ax.plot(f[keep], cur.measured_db[keep], color="C0", lw=1.2, label=f"measured {c.measured['run_id']}")
    pl, ph = s.ensemble_percentiles
    ax.fill_between(f[keep], cur.model_low_db[keep], cur.model_high_db[keep], color="C3", alpha=0.2, lw=0,
                    label=f"model {pl:g}–{ph:g} % over {len(c.model)} member(s)")
    ax.plot(f[keep], cur.model_median_db[keep], color="C3", lw=1.2, label="model median")
    p = c.peaks[c.peaks["signal"] == sig]
    for kind, col, fcol, dcol, mk in (("measured_only", "C0", "f_measured_hz", "measured_db", "v"),
                                      ("model_only", "C3", "f_model_hz", "model_db", "v")):
        q = p[p["kind"] == kind]
        if len(q):
            ax.plot(q[fcol], q[dcol] + 2.0, mk, color=col, ms=8, ls="none",
                    label=f"{kind.replace('_', ' ')} peak")
    q = p[p["kind"] == "matched"]
    ax.plot(q["f_measured_hz"], q["measured_db"], "o", mfc="none", color="k", ms=6, ls="none",
            label="matched peaks" if len(q) else None)
    ax.plot(q["f_model_hz"], q["model_db"], "o", mfc="none", color="k", ms=6, ls="none")
    for _, m in q.iterrows():  # join each matched pair
        ax.plot([m["f_measured_hz"], m["f_model_hz"]], [m["measured_db"], m["model_db"]], color="k", lw=0.6)
    ax.set_xlim(0, fmax)
    ax.set_ylabel(f"PSD, dB re 1 ({cur.units or 'unit'})²/Hz")
    row = c.per_signal.loc[sig]
    ax.set_title(f"{sig}: LSD {row['lsd_db']:.1f} ± {row['lsd_uncertainty_db']:.1f} dB "
                 f"(floor {row['lsd_noise_floor_db']:.1f}), variance ratio {row['variance_ratio_db']:+.1f} dB")
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)

    bands = np.asarray(s.bands_hz)
    centres, widths = bands.mean(axis=1), np.diff(bands, axis=1)[:, 0]
    err, unc = c.per_band.loc[sig].to_numpy(), c.per_band_uncertainty.loc[sig].to_numpy()
    axb.bar(centres, err, widths * 0.9, yerr=s.z * unc, color=np.where(err > 0, "C3", "C0"), alpha=0.7,
            error_kw={"lw": 0.8}, label=f"±{s.z:g}σ")
    for t in (-s.threshold_db, s.threshold_db):
        axb.axhline(t, color="0.4", ls="--", lw=0.8)
    axb.axhline(0, color="k", lw=0.8)
    axb.set_xlim(0, fmax)
    axb.set_xlabel("frequency, Hz")
    axb.set_ylabel("model − measured, dB")
    axb.grid(alpha=0.3)
    save_figure(fig, path, dpi=110)


def _plot_heatmap(c, path: Path) -> None:
    E = c.per_band.to_numpy(dtype=float)
    lim = max(c.settings.threshold_db * 2, float(np.nanmax(np.abs(E))) if E.size else 1.0)
    fig = Figure(figsize=(1.0 + 0.55 * E.shape[1], 1.2 + 0.35 * E.shape[0]), layout="constrained")
    ax = fig.subplots()
    im = ax.imshow(E, cmap="RdBu_r", vmin=-lim, vmax=lim, aspect="auto")
    for (i, j), v in np.ndenumerate(E):
        if np.isfinite(v):
            ax.text(j, i, f"{v:+.0f}" if abs(v) >= 0.5 else "0", ha="center", va="center", fontsize=7,
                    color="w" if abs(v) > 0.6 * lim else "k")
    ax.set_xticks(range(E.shape[1]), c.per_band.columns, rotation=60, fontsize=7)
    ax.set_yticks(range(E.shape[0]), c.per_band.index, fontsize=8)
    ax.set_xlabel("band, Hz")
    fig.colorbar(im, ax=ax, label="model − measured, dB")
    save_figure(fig, path, dpi=110)


def write_figures(c, directory: str | os.PathLike) -> list[Path]:
    """One PSD overlay per signal and the per-band heat map; returns the PNG paths."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    paths = []
    for sig in c.signals:
        _plot_signal(c, sig, d / _figure_name(sig))
        paths.append(d / _figure_name(sig))
    _plot_heatmap(c, d / HEATMAP)
    return paths + [d / HEATMAP]


def _band_table_html(c) -> str:
    s = c.settings
    rows = ["<tr><th>signal</th>" + "".join(f"<th>{esc(b)}</th>" for b in c.per_band.columns) + "</tr>"]
    for sig in c.signals:
        cells = []
        for e, u in zip(c.per_band.loc[sig], c.per_band_uncertainty.loc[sig]):
            flagged = abs(e) > s.threshold_db and abs(e) > s.z * np.hypot(np.nan_to_num(u), s.run_to_run_db)
            style = f' style="background:{"#f4b6b6" if e > 0 else "#b6cff4"}"' if flagged else ""
            cells.append(f'<td{style} title="± {u:.1f} dB">{e:+.1f}</td>')
        rows.append(f"<tr><th>{esc(sig)}</th>{''.join(cells)}</tr>")
    return "<table>" + "".join(rows) + "</table>"


def write_report(c, directory: str | os.PathLike) -> Path:
    """``index.html`` with the findings, tables and figures (PNGs beside it) and ``comparison.json``."""
    d = Path(directory)
    figures = write_figures(c, d)
    c.write_json(d / "comparison.json")
    s = c.settings
    lo, hi = s.band_of_interest_hz
    meta = c.measured.get("meta", {})
    cond = ", ".join(f"{k} = {meta[k]}" for k in ("speed_mps", "hydraulic_pressure_kpa", "depth_mm") if k in meta)
    findings = "".join(f"<li>{esc(f)}</li>" for f in c.findings) or \
        "<li>No band, peak or variance differs by more than the threshold and the uncertainty.</li>"
    models = ", ".join(esc(m["run_id"] or m["path"] or "?") for m in c.model)
    notes = "".join(f'<p class="warning">Warning: {esc(w)}</p>' for w in c.warnings)
    if c.signals_left_out:
        notes += (f'<p class="note">Not compared, the model does not produce them (<code>--signals all</code> '
                  f'compares them): {esc(", ".join(c.signals_left_out))}.</p>')
    peaks = (c.peaks.to_html(index=False, na_rep="", float_format=lambda v: f"{v:.2f}") if len(c.peaks)
             else "<p>No prominent peaks in the band of interest.</p>")
    sections = "".join(f'<h3 id="{esc(sig)}">{esc(sig)}</h3>' + figure(p, f"PSD overlay of {sig}")
                       for sig, p in zip(c.signals, figures))
    body = f"""<h1>Model vs measurement: {esc(c.measured['run_id'])}</h1>
<p>Measured run <b>{esc(c.measured['run_id'])}</b> {esc(cond)};
model ensemble of {len(c.model)} ({models}). Errors are model − measured, in dB,
over the band of interest {words.hz(lo)}–{words.hz(hi)} Hz.</p>
{notes}
<h2>Where the model fails</h2><ul>{findings}</ul>
<p class="note">A band is reported when its error exceeds {s.threshold_db:g} dB and {s.z:g}× its uncertainty
(χ² of the measured Welch estimate and standard error of the model median, with ±{s.run_to_run_db:g} dB
run-to-run variability added in quadrature); adjacent bands of the same sign are merged.</p>
<h2>Summary per signal</h2>{c.summary_frame().to_html()}
<p class="note">LSD: RMS over the bins of the band of interest of the dB difference between the model median and
the measured PSD, ± its standard uncertainty; floor: the LSD estimation noise alone would give. Band err: power
ratio over the band of interest. Var ratio: ratio of variances (total PSD power). Peaks: matched / measured
only / model only.</p>
<h2>Per-band error (dB)</h2><img src="{HEATMAP}" alt="per-band error heat map">{_band_table_html(c)}
<h2>Peaks</h2>{peaks}
<h2>Spectra</h2>
<p class="note">Measured PSD with its {s.confidence:.0%} χ² confidence band; model median with its
{s.ensemble_percentiles[0]:g}–{s.ensemble_percentiles[1]:g} percentile band over the ensemble; shaded: band of
interest. Lower panels: per-band error with ±{s.z:g}σ bars and the ±{s.threshold_db:g} dB threshold.</p>
{sections}
<p class="note">Numbers: <a href="comparison.json">comparison.json</a>.</p>
"""
    return write_page(d, f"drillrig compare: {c.measured['run_id']}", body,
                      style="body{max-width:1100px}td,th{text-align:right}")
