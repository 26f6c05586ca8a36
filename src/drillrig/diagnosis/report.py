"""Figures and the HTML page of a :class:`~drillrig.diagnosis.runs.Diagnosis`.

Per run and summary signal: the measured PSD, the calibrated baseline (before) and the model with
the winning effect (after), dB; the candidates' held-out gains against the null threshold; the
calibration; every failed model run with its message, per candidate and parameter value.
"""
from __future__ import annotations

import html
import os
from pathlib import Path

import numpy as np

from drillrig.utils.outputs import save_figure, write_file


def write_figures(d, directory: str | os.PathLike) -> list[Path]:
    from matplotlib.figure import Figure  # not pyplot: no backend chosen here
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    f = d.frequency_hz
    winner = d.winner_db.get("effect")
    paths = []
    for sig in d.settings.signals:
        fig = Figure(figsize=(3.6 * len(d.runs), 3.4))
        axes = fig.subplots(1, len(d.runs), sharey=True, squeeze=False)
        for i, (ax, run) in enumerate(zip(axes[0], d.runs)):
            ax.plot(f, d.measured_db[sig][i], "k", lw=1.2, label="measured")
            ax.plot(f, d.baseline_db[sig][i], "C0", lw=1, label="calibrated model")
            if winner and sig in d.winner_db:
                ax.plot(f, d.winner_db[sig][i], "C3", lw=1, label=f"with {winner}")
            ax.set_title(f"{run['run_id']} ({run['speed_mps']:g} m/s)", fontsize=9)
            ax.set_xlabel("frequency, Hz")
            ax.grid(alpha=0.3)
        axes[0][0].set_ylabel(f"{sig} PSD, dB")
        axes[0][0].legend(fontsize=7)
        fig.tight_layout()
        p = out / f"diagnose_{sig}.png"
        save_figure(fig, p, dpi=90)
        paths.append(p)
    r0 = d.rounds[0]
    fig = Figure(figsize=(7, 0.45 * max(len(r0.ranking), 2) + 1.2))
    ax = fig.subplots()
    names = [c.effect for c in r0.ranking][::-1]
    gains = [c.gain if np.isfinite(c.gain) else 0.0 for c in r0.ranking][::-1]
    ax.barh(names, gains, color=["C3" if c.significant else "0.6" for c in r0.ranking][::-1])
    ax.axvline(r0.threshold, color="k", ls="--", lw=1, label=f"threshold ({100 * r0.alpha:g} % false positives)")
    ax.set_xlabel("held-out gain, 2 × log-likelihood")
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = out / "diagnose_ranking.png"
    save_figure(fig, p, dpi=90)
    return [p] + paths


def _calibration_rows(cal) -> str:
    unc = cal.uncertainty
    return "".join(
        f"<tr><td>{html.escape(k)}</td><td>{cal.priors[k].lo:.4g} .. {cal.priors[k].hi:.4g} "
        f"{html.escape(cal.priors[k].units)}</td><td>{cal.priors[k].from_z(z0):.4g}</td><td>{v:.4g}</td>"
        f"<td>{unc[k]:.3g}</td></tr>"
        for (k, v), z0 in zip(cal.params.items(), cal.start_z))


def write_report(d, directory: str | os.PathLike) -> Path:
    from drillrig.comparison.words import ground_speed_text

    out = Path(directory)
    figs = write_figures(d, out)
    rounds = []
    for k, r in enumerate(d.rounds):
        rows = "".join(
            f"<tr><td>{i}</td><td>{html.escape(c.effect)}</td><td>{html.escape(_fmt_params(c))}</td>"
            f"<td>{c.gain:.1f}</td><td>{c.p_value:.3g}</td><td>{c.error_before_db:.2f} → {c.error_after_db:.2f}</td>"
            f"<td>{'yes' if c.significant else 'no'}</td><td>{html.escape(c.suspect_reason) or 'no'}</td>"
            f"<td>{'<br>'.join(html.escape(f['value_text'] + ': ' + f['message']) for f in c.failures) or '-'}</td>"
            f"</tr>"
            for i, c in enumerate(r.ranking, 1))
        on = ", ".join(e[0] for e in r.model_effects) or "nothing"
        title = ("Candidates on the calibrated baseline" if k == 0 else
                 f"Round {k + 1}: is {r.ranking[0].effect} still needed?" if r.kind == "backward" else f"Round {k + 1}")
        rounds.append(f"<h3>{html.escape(title)} (model effects: {html.escape(on)})</h3>"
                      f"<p>Threshold {r.threshold:.1f}: the {100 * (1 - r.alpha):g} % quantile of the largest "
                      f"held-out gain over these candidates on {r.n_null} data sets simulated from the calibrated "
                      f"baseline (false-positive rate {100 * r.alpha:g} % ± "
                      f"{100 * np.sqrt(r.alpha * (1 - r.alpha) / max(r.n_null, 1)):.1f} %).</p>"
                      f"<table><tr><th>rank</th><th>effect</th><th>fitted</th><th>held-out gain</th><th>p</th>"
                      f"<th>error before → after, dB</th><th>significant</th><th>suspect</th>"
                      f"<th>failed model runs</th></tr>{rows}</table>")
    cal = d.calibration
    warn = "".join(f"<li>{html.escape(w)}</li>" for w in cal.warnings) or "<li>none</li>"
    words = "".join(f"<li>{html.escape(s)}</li>" for s in d.sentences())
    unexpl = "".join(f"<li>{html.escape(str(u.get('text', u)))}</li>" for u in d.unexplained)
    gsf = d.ground_speed_factor
    gs = f"<p>{html.escape(ground_speed_text(gsf)[0].upper() + ground_speed_text(gsf)[1:])}.</p>" if gsf else ""
    sel = "".join(f"<li>{html.escape(e['effect'])}: "
                  + html.escape(", ".join(f"{k} = {v:.4g}" for k, v in e["params"].items()))
                  + (f" (± {e['uncertainty']:.2g} on {html.escape(e['main_parameter'])})"
                     if e.get("uncertainty") is not None else "")
                  + (f"; corrected for the fit's bias, {html.escape(e['main_parameter'])} ≈ "
                     f"{e['bias_corrected']['value']:.3g} ± {e['bias_corrected']['uncertainty']:.2g}"
                     if e.get("bias_corrected") else "") + "</li>"
                  for e in d.selected_effects)
    imgs = "".join(f'<p><img src="{p.name}" alt="{p.stem}"></p>' for p in figs)
    lo, hi = d.settings.band_of_interest_hz
    page = f"""<!doctype html><html><head><meta charset="utf-8"><title>drillrig diagnosis</title>
<style>body{{font-family:sans-serif;max-width:1400px;margin:2em}}td,th{{padding:2px 8px;border-bottom:1px solid #ddd;
vertical-align:top}}img{{max-width:100%}}</style></head><body>
<h1>What the model lacks</h1>
<p>{len(d.runs)} runs: {html.escape(", ".join(f"{r['run_id']} ({r['speed_mps']:g} m/s)" for r in d.runs))}.
Summary error: mean log-spectral distance over {lo:g}–{hi:g} Hz of {html.escape(", ".join(d.settings.signals))}
against the calibrated baseline; "after" errors are held out (each run at the fit made without it).</p>
{gs}
<h2>Diagnosis</h2><ul>{words}</ul>
{f"<h2>The model with the effects found</h2><p>Fitted jointly with the baseline:</p><ul>{sel}</ul>" if sel else ""}
{f"<h2>Unexplained</h2><ul>{unexpl}</ul>" if unexpl else ""}
<h2>Candidates</h2>{"".join(rounds)}
<h2>Calibrated baseline</h2>
<p>χ² {cal.chi2_start:.0f} → {cal.chi2:.0f} over {cal.n_residuals} bins (reduced {cal.reduced_chi2:.2f}).</p>
<table><tr><th>parameter</th><th>prior range</th><th>start</th><th>fitted</th><th>± sd</th></tr>
{_calibration_rows(cal)}</table><p>Warnings:</p><ul>{warn}</ul>
<h2>Spectra before and after</h2>{imgs}
</body></html>"""
    return write_file(out / "index.html", page)


def _fmt_params(c) -> str:
    return ", ".join(f"{k} = {v:.3g}" for k, v in c.params.items()) or "-"
