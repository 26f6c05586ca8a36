"""The pages of a diagnosis, over runs (:class:`~drillrig.diagnosis.runs.Diagnosis`) and over a
reference (:class:`~drillrig.diagnosis.reference.ReferenceDiagnosis`, or its JSON, as
``compare --reference --report`` shows the packaged one beside the models).

Both show the engine's rounds one way (:func:`round_section`: the round, what it is on top of, its
threshold, a row per candidate); each target supplies its rows — the runs' summary error in dB
before and after, the reference's validation statements — and what else it has: per run and
summary signal the measured PSD, the calibrated baseline (before) and the model with the winning
effect (after), dB; the candidates' held-out gains against the null threshold; the calibration;
every failed model run with its message.
"""
from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from drillrig.utils.htmlpage import cell, esc, figure, number, table, write_page
from drillrig.utils.outputs import save_figure


def round_section(k: int, kind: str, on_top_of: Sequence[str], threshold: float, header: Sequence[str],
                  rows: Sequence[Sequence[str]], tested: str = "", note: str = "") -> str:
    """Round ``k`` (from 0) of the engine as a heading and a table: ``kind`` forward or backward (which
    tests ``tested``, an effect taken earlier, again), the effects it is ``on_top_of``, its
    ``threshold``; the target's ``rows``."""
    if kind == "backward":
        title = f"Round {k + 1}: is {tested} still needed?" if tested else \
            f"Round {k + 1} (backward: an effect taken earlier tested again)"
    else:
        title = f"Round {k + 1}: candidates on the calibrated baseline" if not on_top_of else f"Round {k + 1}"
    on = f" (on top of {', '.join(on_top_of)})" if on_top_of else ""
    return (f"<h3>{esc(title + on)}: threshold {threshold:.2f}</h3>" + (f"<p>{note}</p>" if note else "")
            + table(header, rows))


# ------------------------------------------------------------------------------------------
# over runs
# ------------------------------------------------------------------------------------------
def write_figures(d, directory: str | os.PathLike) -> list[Path]:
    """The ranking's gains against the threshold, and per summary signal the spectra before and after."""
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


def _run_rows(r) -> list[list[str]]:
    """The rows of a round over runs: the engine's candidates with the runs' summary error."""
    return [[str(i), esc(c.effect), esc(_fitted(c)), f"{c.gain:.1f}", f"{c.p_value:.3g}",
             f"{c.error_before_db:.2f} → {c.error_after_db:.2f}", "yes" if c.significant else "no",
             esc(c.suspect_reason) or "no",
             "<br>".join(esc(f["value_text"] + ": " + f["message"]) for f in c.failures) or "-"]
            for i, c in enumerate(r.ranking, 1)]


def _fitted(c) -> str:
    return ", ".join(f"{k} = {v:.3g}" for k, v in c.params.items()) or "-"


def _selected_effect(e: dict) -> str:
    text = esc(e["effect"]) + ": " + esc(", ".join(f"{k} = {v:.4g}" for k, v in e["params"].items()))
    if e.get("uncertainty") is not None:
        text += f" (± {e['uncertainty']:.2g} on {esc(e['main_parameter'])})"
    if e.get("bias_corrected"):
        text += (f"; corrected for the fit's bias, {esc(e['main_parameter'])} ≈ {e['bias_corrected']['value']:.3g} ± "
                 f"{e['bias_corrected']['uncertainty']:.2g}")
    iv = e.get("interval")
    if iv and np.isfinite(iv["low"]):
        text += f"; {100 * iv['level']:.0f} % interval {iv['low']:.3g} .. {iv['high']:.3g}"
    return text


def write_report(d, directory: str | os.PathLike) -> Path:
    """``index.html`` of a diagnosis over runs, beside its figures (:func:`write_figures`)."""
    from drillrig.comparison.words import ground_speed_text

    figs = write_figures(d, directory)
    base = len(d.rounds[0].model_effects)
    rounds = [round_section(
        k, r.kind, [e[0] for e in r.model_effects[base:]], r.threshold,
        ["rank", "effect", "fitted", "held-out gain", "p", "error before → after, dB", "significant", "suspect",
         "failed model runs"], _run_rows(r), tested=r.tested or "",
        note=f"The {100 * (1 - r.alpha):g} % quantile of the largest held-out gain over these candidates on "
             f"{r.n_null} data sets simulated from the calibrated baseline (false-positive rate {100 * r.alpha:g} % ± "
             f"{100 * np.sqrt(r.alpha * (1 - r.alpha) / max(r.n_null, 1)):.1f} %).")
        for k, r in enumerate(d.rounds)]
    cal = d.calibration
    gsf = d.ground_speed_factor
    gs = ground_speed_text(gsf) if gsf else ""
    sel = [_selected_effect(e) for e in d.selected_effects]
    lo, hi = d.settings.band_of_interest_hz
    runs = ", ".join(f"{r['run_id']} ({r['speed_mps']:g} m/s)" for r in d.runs)
    body = [
        "<h1>What the model lacks</h1>",
        f"<p>{len(d.runs)} runs: {esc(runs)}. "
        f"Summary error: mean log-spectral distance over {lo:g}–{hi:g} Hz of {esc(', '.join(d.settings.signals))} "
        "against the calibrated baseline; \"after\" errors are held out (each run at the fit made without it).</p>",
        f"<p>{esc(gs[:1].upper() + gs[1:])}.</p>" if gs else "",
        "<h2>Diagnosis</h2><ul>" + "".join(f"<li>{esc(s)}</li>" for s in d.sentences()) + "</ul>",
        ("<h2>The model with the effects found</h2><p>Fitted jointly with the baseline:</p><ul>"
         + "".join(f"<li>{s}</li>" for s in sel) + "</ul>") if sel else "",
        ("<h2>Unexplained</h2><ul>" + "".join(f"<li>{esc(u.get('text', u))}</li>" for u in d.unexplained)
         + "</ul>") if d.unexplained else "",
        ("<h2>The next run</h2><ul>" + "".join(f"<li>{esc(x)}</li>" for x in d.plan_sentences) + "</ul>"
         + _plan_table(d.plan)) if d.plan_sentences else "",
        "<h2>Candidates</h2>", *rounds,
        "<h2>Calibrated baseline</h2>",
        f"<p>χ² {cal.chi2_start:.0f} → {cal.chi2:.0f} over {cal.n_residuals} bins "
        f"(reduced {cal.reduced_chi2:.2f}).</p>",
        table(["parameter", "prior range", "start", "fitted", "± sd"],
              [[esc(k), f"{cal.priors[k].lo:.4g} .. {cal.priors[k].hi:.4g} {esc(cal.priors[k].units)}",
                f"{cal.priors[k].from_z(z0):.4g}", f"{v:.4g}", f"{cal.uncertainty[k]:.3g}"]
               for (k, v), z0 in zip(cal.params.items(), cal.start_z)]),
        "<p>Warnings:</p><ul>" + ("".join(f"<li>{esc(w)}</li>" for w in cal.warnings) or "<li>none</li>") + "</ul>",
        "<h2>Spectra before and after</h2>", *(figure(p) for p in figs)]
    return write_page(directory, "drillrig diagnosis", body)


# ------------------------------------------------------------------------------------------
# over a reference (its JSON: the packaged diagnosis is one)
# ------------------------------------------------------------------------------------------
def _reference_rows(rnd: Sequence[Mapping]) -> list[list[str]]:
    """The rows of a round over a reference: the engine's candidates with the validation statements."""
    rows = []
    for c in rnd:
        val = c.get("value")
        fitted = "off" if val is None else f"{c['parameter']} = {val:.3g} {c.get('units', '')}"
        confirmed = c.get("confirmed")
        notes = ("significant; " if c.get("significant") else "") + ("suspect (at its bound); " if c.get(
            "suspect") else "") + {True: "confirmed by simulation; ", False: "NOT confirmed by simulation; ",
                                   None: ""}[confirmed] + "; ".join(c.get("failed") or [])
        cls = "ok" if c.get("significant") and confirmed is not False else ("bad" if confirmed is False else "")
        simulated = (f"{number(c.get('chi2_simulated_before'))} → {number(c.get('chi2_simulated_after'))}"
                     if confirmed is not None else "—")
        rows.append([cell(esc(c["effect"]), cls), esc(fitted),
                     f"{number(c.get('chi2_before'))} → {number(c.get('chi2_after'))}", number(c.get("gain")),
                     number(c.get("p_value")), simulated,
                     f"{c.get('validation_agree_before')} → {c.get('validation_agree_after')} / "
                     f"{c.get('validation_total')}",
                     f"{number(c.get('validation_chi2_before'))} → {number(c.get('validation_chi2_after'))}",
                     esc(notes)])
    return rows


def reference_sections(d: Mapping) -> list[str]:
    """A diagnosis over a reference (``ReferenceDiagnosis.to_json()``) as the sections of a page."""
    from drillrig.reference.report import shown_path

    h = [f"<h2>Which effect explains what the calibrated baseline misses</h2><p>Diagnosis of "
         f"<code>{esc(shown_path(d.get('parameter_set')))}</code> with the engine of <code>diagnose</code> "
         f"(the calibration statements its units): each candidate's main parameter fitted to the calibration "
         f"statements jointly with a refit of the calibrated parameters; its statistic (the leave-one-statement-out "
         f"gain, divided by the dispersion the fit leaves) against the family-wise threshold measured on "
         f"{d.get('n_replicates')} null references drawn from the calibrated baseline (alpha {d.get('alpha')}); the "
         f"first significant candidate recalibrated with the baseline and taken only if that simulated model gains "
         f"what the threshold asks (confirmed by simulation); each round's fitted models judged on the held-out "
         f"validation statements.</p>"]
    kinds = d.get("round_kinds") or []
    header = ["effect", "fitted", "objective, calibration set (linearised)", "statistic", "p",
              "objective, calibration set (simulated)", "validation agree", "χ² validation", "notes"]
    for k, (rnd, thr) in enumerate(zip(d.get("rounds", []), d.get("thresholds", []))):
        on = [str(e[0]) for e in (rnd[0].get("on_top_of") or [])] if rnd else []
        kind = kinds[k] if k < len(kinds) else "forward"
        h.append(round_section(k, kind, on, thr, header, _reference_rows(rnd)))   # the JSON does not say which
    sel = d.get("selected") or []
    h.append("<p>Selected: " + (esc(", ".join(f"{n} {p}" for n, p in sel)) or
                                "none — no candidate beats the threshold and is confirmed by simulation") + ".</p>")
    if d.get("note"):
        h.append(f"<p>{esc(d['note'])}</p>")
    return h


def write_reference_report(d: Mapping, directory: str | os.PathLike) -> Path:
    """``index.html`` of a diagnosis over a reference (``ReferenceDiagnosis.to_json()``) alone, for
    ``drillrig diagnose --reference … --report DIR``; ``compare --reference --report`` shows it beside
    the models (:func:`reference_sections`)."""
    name = esc(d.get("reference"))
    return write_page(directory, f"{d.get('reference')}: reference diagnosis",
                      [f"<h1>Reference {name}: which effect the model lacks</h1>", *reference_sections(d)])


def _plan_table(plan) -> str:
    """Every planned condition's power for each question, best first (the proposals' runs are among them)."""
    if plan is None or not plan.singles:
        return ""
    heads = [q.text() for q in plan.questions]
    screened = " (screened: the candidates in question only, an upper bound)"
    rows = [[esc(p.runs[0].text()) + (screened if p.screened else ""), *(f"{100 * w['power']:.0f} %" for w in p.powers)]
            for p in plan.singles]
    return "<p>Each planned run alone:</p>" + table(["planned run", *map(esc, heads)], rows)

