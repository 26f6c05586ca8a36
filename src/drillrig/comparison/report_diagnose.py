"""Figures and the HTML page of a :class:`~drillrig.comparison.diagnose.Diagnosis`.

Per run and summary signal: the measured PSD, the baseline model's ensemble median (before)
and the model with the winning effect (after), dB; and the candidates' error before → after.
"""
from __future__ import annotations

import html
import os
from pathlib import Path

import numpy as np


def write_figures(d, directory: str | os.PathLike) -> list[Path]:
    from matplotlib.figure import Figure   # not pyplot: no backend chosen here

    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    f = d.frequency_hz
    lo, hi = d.settings.band_hz
    m = (f >= lo) & (f <= hi)
    winner = d.winner_db.get("effect")
    paths = []
    for sig in d.settings.signals:
        fig = Figure(figsize=(3.6 * len(d.runs), 3.4))
        axes = fig.subplots(1, len(d.runs), sharey=True, squeeze=False)
        for i, (ax, run) in enumerate(zip(axes[0], d.runs)):
            ax.plot(f[m], d.measured_db[sig][i][m], "k", lw=1.2, label="measured")
            ax.plot(f[m], d.baseline_db[sig][i][m], "C0", lw=1, label="model before")
            if winner and sig in d.winner_db:
                ax.plot(f[m], d.winner_db[sig][i][m], "C3", lw=1, label=f"with {winner}")
            ax.set_title(f"{run['run_id']} ({run['speed_mps']:g} m/s)", fontsize=9)
            ax.set_xlabel("frequency, Hz")
            ax.grid(alpha=0.3)
        axes[0][0].set_ylabel(f"{sig} PSD, dB")
        axes[0][0].legend(fontsize=7)
        fig.tight_layout()
        p = out / f"diagnose_{sig}.png"
        fig.savefig(p, dpi=90)
        paths.append(p)
    fig = Figure(figsize=(7, 0.45 * max(len(d.ranking), 2) + 1.2))
    ax = fig.subplots()
    names = [c.effect for c in d.ranking][::-1]
    ax.barh(names, [c.error_before_db for c in d.ranking][::-1], color="0.8", label="before")
    ax.barh(names, [c.error_after_db if np.isfinite(c.error_after_db) else 0 for c in d.ranking][::-1],
            color=["C3" if c.significant else "C0" for c in d.ranking][::-1], height=0.5, label="after (held out)")
    ax.set_xlabel("summary error, dB")
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = out / "diagnose_ranking.png"
    fig.savefig(p, dpi=90)
    return [p] + paths


def write_report(d, directory: str | os.PathLike) -> Path:
    out = Path(directory)
    figs = write_figures(d, out)
    rows = "".join(
        f"<tr><td>{k}</td><td>{html.escape(c.effect)}</td><td>{html.escape(_fmt_params(c))}</td>"
        f"<td>{c.error_before_db:.2f} → {c.error_after_db:.2f}</td><td>{c.p_value:.3g}</td>"
        f"<td>{'yes' if c.significant else 'no'}</td><td>{html.escape(c.suspect_reason) or 'no'}</td></tr>"
        for k, c in enumerate(d.ranking, 1))
    words = "".join(f"<li>{html.escape(s)}</li>" for s in d.sentences())
    imgs = "".join(f'<p><img src="{p.name}" alt="{p.stem}"></p>' for p in figs)
    page = f"""<!doctype html><html><head><meta charset="utf-8"><title>drillrig diagnosis</title>
<style>body{{font-family:sans-serif;max-width:1400px;margin:2em}}td,th{{padding:2px 8px;border-bottom:1px solid #ddd}}
img{{max-width:100%}}</style></head><body>
<h1>What the model lacks</h1>
<p>{len(d.runs)} runs: {html.escape(", ".join(f"{r['run_id']} ({r['speed_mps']:g} m/s)" for r in d.runs))}.
Summary error: mean log-spectral distance over {d.settings.band_hz[0]:g}–{d.settings.band_hz[1]:g} Hz of
{html.escape(", ".join(d.settings.signals))}; baseline {d.baseline['error_db']:.2f} dB; run-to-run variability
{d.baseline['run_to_run_db']:.2f} dB.  "After" errors are held out (each run at the parameter fitted on the others).</p>
<h2>Diagnosis</h2><ul>{words}</ul>
<h2>Candidates</h2><table><tr><th>rank</th><th>effect</th><th>fitted</th><th>error before → after, dB</th>
<th>p (paired, one-sided)</th><th>significant</th><th>suspect</th></tr>{rows}</table>
<h2>Spectra before and after</h2>{imgs}
</body></html>"""
    path = out / "index.html"
    path.write_text(page, encoding="utf-8")
    return path


def _fmt_params(c) -> str:
    return ", ".join(f"{k} = {v:.3g}" for k, v in c.params.items()) or "-"
