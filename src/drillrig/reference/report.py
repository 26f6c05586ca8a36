"""The page a researcher reads: one or more models against a measured reference.

``write_report(dir, {"baseline": cmp0, "calibrated": cmp1, "calibrated + effect": cmp2})``
writes ``index.html`` with, per statement group, the measured value and each model's value
± its uncertainty and verdict side by side — and the naive models' (built from the first
model's runs, :mod:`drillrig.reference.skill`) — so the gain from each step, and what no model
is needed for, are visible; and the figures it shows (matplotlib, PNG):

* ``summary.png`` — statements that agree, per model, for the calibration and validation sets;
* ``skill.png`` — per group, each model's skill against the best naive model, beside the naive
  models' own and the reference's values;
* ``group_<name>.png`` — per statement, each model's standardised error (0: what the statement
  says; the band: agreement; a pattern's is its margin's shortfall);
* ``calibration_set.png`` — the calibration statements' numbers: measured ± tolerance and
  each model ± k sigma;
* ``levels.png`` — the model's row-unit variance and mean packer force at every condition
  beside the thesis' axis ranges (Figs. 4.5 and 4.9), when the reference has them;

plus ``comparison_<model>.json`` per model.
"""
from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from drillrig.reference.skill import NAIVE
from drillrig.utils.errors import DrillrigError
from drillrig.utils.htmlpage import esc, number, write_page
from drillrig.utils.outputs import save_figure

CLIP_SIGMAS = 8.0
_COLOURS = ("C3", "C0", "C2", "C1", "C4", "C5")


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "model"


def shown_path(path) -> str:
    """A file as a reader should see it: a packaged one by its packaged name (``sim/plotdrill.yaml``,
    not this machine's install path), any other normalised."""
    from drillrig.utils.resources import data_dir

    if path is None:
        return "—"
    p = Path(os.path.normpath(str(path)))
    try:
        return p.resolve().relative_to(data_dir().resolve()).as_posix()
    except (ValueError, OSError):
        return str(p)


def _check_same_reference(comparisons: Mapping) -> list[str]:
    ids = None
    for label, c in comparisons.items():
        these = [r.statement.id for r in c.results]
        if ids is None:
            ids = these
        elif these != ids:
            raise DrillrigError(f"report: model {label!r} was judged on other statements than the first; "
                                f"compare every model against the same reference")
    return ids or []


def _summary_figure(comparisons, path: Path) -> None:
    labels = list(comparisons)
    sets = ("calibration", "validation")
    fig = Figure(figsize=(7.5, 3.6), layout="constrained")
    ax = fig.add_subplot()
    width = 0.8 / len(labels)
    for i, label in enumerate(labels):
        s = comparisons[label].summary()
        frac = [s[k]["agree"] / s[k]["total"] if s[k]["total"] else 0.0 for k in sets]
        xs = np.arange(len(sets)) + (i - (len(labels) - 1) / 2) * width
        bars = ax.bar(xs, frac, width * 0.95, color=_COLOURS[i % len(_COLOURS)], label=label)
        for b, k in zip(bars, sets):
            ax.annotate(f"{s[k]['agree']}/{s[k]['total']}", (b.get_x() + b.get_width() / 2, b.get_height()),
                        ha="center", va="bottom", fontsize=8)
    ax.set_xticks(range(len(sets)), [f"{k} set" for k in sets])
    ax.set_ylim(0, 1.12)
    ax.set_ylabel("statements that agree (fraction)")
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title("Agreement with the measured reference")
    save_figure(fig, path, dpi=110)


def _group_figure(comparisons, group: str, k: float, path: Path) -> None:
    first = next(iter(comparisons.values()))
    rows = [r for r in first.results if r.statement.group == group]
    ids = [r.statement.id for r in rows]
    n = len(ids)
    fig = Figure(figsize=(8.5, 1.6 + 0.24 * n), layout="constrained")
    ax = fig.add_subplot()
    ax.axvspan(-k, k, color="0.9", zorder=0, label=f"agrees (within k = {k:g} σ)")
    ax.axvline(0, color="0.5", lw=0.8)
    for i, (label, c) in enumerate(comparisons.items()):
        res = {r.statement.id: r for r in c.results}
        d = np.array([res[s].z for s in ids])
        y = np.arange(n) + (i - (len(comparisons) - 1) / 2) * 0.18
        shown = np.clip(d, -CLIP_SIGMAS, CLIP_SIGMAS)
        col = _COLOURS[i % len(_COLOURS)]
        ax.plot(shown, y, "o", color=col, ms=4, label=label, ls="none")
        missing = ~np.isfinite(d)
        if missing.any():
            ax.plot(np.full(missing.sum(), CLIP_SIGMAS), y[missing], "x", color=col, ms=6, ls="none")
    ax.set_yticks(range(n), [f"{s}{' [cal]' if r.statement.set == 'calibration' else ''}" for s, r in zip(ids, rows)],
                  fontsize=7)
    ax.invert_yaxis()
    ax.set_xlim(-CLIP_SIGMAS - 0.5, CLIP_SIGMAS + 0.5)
    ax.set_xlabel(f"standardised error z = (model − measured) / σ; a pattern's: its margin's shortfall, "
                  f"agreeing at 0 only\n(clipped at ±{CLIP_SIGMAS:g}; x: no model value)", fontsize=8)
    ax.set_title(f"{group}", fontsize=10)
    fig.legend(*ax.get_legend_handles_labels(), fontsize=7, loc="outside upper center", ncols=2, frameon=False)
    save_figure(fig, path, dpi=110)


def _skill_columns(comparisons) -> dict:
    """Label -> skill table: the models, then the naive models of the first model's runs and the ceiling."""
    first_label = next(iter(comparisons))
    cols = {label: c.skill() for label, c in comparisons.items()}
    naive = comparisons[first_label].naive_skill()
    cols.update({(f"{lab} (of {first_label})" if lab in NAIVE and len(comparisons) > 1 else lab): t
                 for lab, t in naive.items()})
    return cols


def _skill_figure(comparisons, path: Path) -> None:
    cols = _skill_columns(comparisons)
    first = next(iter(cols.values()))
    rows = list(first["groups"]) + ["validation", "all"]
    fig = Figure(figsize=(9.0, 1.6 + 0.32 * len(rows) * len(cols) / 3), layout="constrained")
    ax = fig.add_subplot()
    height = 0.8 / len(cols)
    for i, (label, t) in enumerate(cols.items()):
        vals = [t["groups"][g]["skill"] if g in t["groups"] else t["sets"][g]["skill"] for g in rows]
        y = np.arange(len(rows)) + (i - (len(cols) - 1) / 2) * height
        grey = f"{min(0.35 + 0.15 * (i - len(comparisons)), 0.85):.2f}"      # the naive models and the ceiling
        ax.barh(y, np.clip(np.nan_to_num(np.asarray(vals, float), nan=0.0), -2.0, 1.0), height * 0.9,
                color=_COLOURS[i % len(_COLOURS)] if i < len(comparisons) else grey, label=label)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_yticks(range(len(rows)), rows, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlim(-2.05, 1.05)
    ax.set_xlabel("skill = 1 − score / the best naive model's score (clipped at −2; 1: perfect, 0: no better than "
                  "the best naive model)", fontsize=8)
    fig.legend(*ax.get_legend_handles_labels(), fontsize=7, loc="outside upper center", ncols=3, frameon=False)
    save_figure(fig, path, dpi=110)


def _skill_html(comparisons, rows=None) -> str:
    """A table: per group (or the sets), each column's agreeing statements, score and skill."""
    cols = _skill_columns(comparisons)
    first = next(iter(cols.values()))
    rows = rows or [*first["groups"], "calibration", "validation", "all"]
    h = ["<table><tr><th></th>" + "".join(f"<th>{esc(c)}</th>" for c in cols) + "</tr>"]
    for name in rows:
        cells = []
        for t in cols.values():
            v = t["groups"][name] if name in t["groups"] else t["sets"][name]
            sk = v["skill"]
            cls = "" if not math.isfinite(sk) else ("ok" if sk > 0 else "bad")
            cells.append(f"<td class='{cls}'>{v['agree']}/{v['total']}<br><small>score {v['score']:.0f} (floor "
                         f"{v['floor']:.0f}), skill {number(sk) if math.isfinite(sk) else '—'}</small></td>")
        label = f"<b>{esc(name)}</b>" if name in ("calibration", "validation", "all") else esc(name)
        h.append(f"<tr><td>{label}</td>{''.join(cells)}</tr>")
    h.append("</table>")
    return "".join(h)


def _calibration_figure(comparisons, k: float, path: Path) -> bool:
    first = next(iter(comparisons.values()))
    rows = [r for r in first.results if r.statement.set == "calibration" and r.statement.value is not None]
    if not rows:
        return False
    ncol = min(4, len(rows))
    nrow = -(-len(rows) // ncol)
    fig = Figure(figsize=(3.0 * ncol, 2.6 * nrow), layout="constrained")
    for j, r0 in enumerate(rows):
        ax = fig.add_subplot(nrow, ncol, j + 1)
        st = r0.statement
        ax.axhspan(st.value - st.tolerance, st.value + st.tolerance, color="0.8")
        ax.axhline(st.value, color="k", lw=1.5, label="measured")
        for i, (label, c) in enumerate(comparisons.items()):
            r = c.result(st.id)
            if math.isfinite(r.shown):
                err = k * r.sigma if math.isfinite(r.sigma) else 0.0
                ax.errorbar([i], [r.shown], yerr=[err], fmt="o", color=_COLOURS[i % len(_COLOURS)], capsize=3,
                            label=label)
        ax.set_xticks(range(len(comparisons)), [])
        ax.set_xlim(-0.7, len(comparisons) - 0.3)
        where = f"§{st.section}" + (f", Fig. {st.figure}" if st.figure else "")
        ax.set_title(f"{st.id}\n{where} ({st.kind}, {st.quantity.signal})", fontsize=7)
        ax.set_ylabel(st.units, fontsize=8)
        ax.tick_params(labelsize=7)
        if j == 0:
            handles = ax.get_legend_handles_labels()
    fig.legend(*handles, fontsize=7, loc="outside lower center", ncols=len(comparisons) + 1, frameon=False)
    fig.suptitle(f"Calibration set: measured ± tolerance (grey), models ± {k:g} σ", fontsize=9)
    save_figure(fig, path, dpi=110)
    return True


def _levels_figure(comparisons, path: Path) -> bool:
    """Model row-unit variance and mean packer force per condition, beside the figures' axis ranges."""
    first = next(iter(comparisons.values()))
    have = {r.statement.id: r.statement for r in first.results}
    ru = [s for s in have.values() if s.quantity.measure == "variance" and s.quantity.signal == "ru_accel_z"
          and s.basis in ("axis", "axis_inferred")]
    pw = [s for s in have.values() if s.quantity.measure == "mean" and s.quantity.signal == "pw_force"
          and s.basis in ("axis", "axis_inferred")]
    if not ru and not pw:
        return False
    fig = Figure(figsize=(10, 4.4), layout="constrained")
    for j, (key, bounds, ylabel, title) in enumerate((
            ("ru_var_m2s4", ru, "row-unit acceleration variance, (m/s²)²", "Fig. 4.5"),
            ("pw_force_n", pw, "mean packer-wheel force, N", "Fig. 4.9"))):
        ax = fig.add_subplot(1, 2, j + 1)
        drawn = set()
        for s in bounds:
            for edge, side in ((s.lower, "≥"), (s.upper, "≤")):
                if edge is None or edge in drawn:
                    continue
                drawn.add(edge)
                inferred = s.basis == "axis_inferred"
                ax.axhline(edge, color="k", ls=":" if inferred else "-", lw=1)
                words = {(False, "≤"): "axis top", (False, "≥"): "axis bottom",
                         (True, "≤"): "smallest value plotted ≤", (True, "≥"): "largest value plotted ≥"}
                ax.annotate(f"{title} {words[inferred, side]} {edge:g}", (0.01, edge),
                            xycoords=("axes fraction", "data"), fontsize=7, va="bottom" if side == "≤" else "top")
        for i, (label, c) in enumerate(comparisons.items()):
            rows = [r for r in c.conditions if key in r]
            col = _COLOURS[i % len(_COLOURS)]
            for (p, d), mk in zip(((5500, 25), (8275, 25), (5500, 50), (8275, 50)), "osD^"):
                pts = sorted((r["speed_mps"], r[key]) for r in rows
                             if abs(r["pressure_kpa"] - p) < 10 and r["depth_mm"] == d)
                if pts:
                    v, y = zip(*pts)
                    ax.plot(v, y, marker=mk, color=col, lw=0.8, ms=4,
                            label=f"{label}" if (p, d) == (5500, 25) else None)
        ax.set_xlabel("speed, m/s")
        ax.set_ylabel(ylabel)
        ax.set_title(f"the models against what {title}'s axes allow the measurements", fontsize=8)
        if key == "ru_var_m2s4":
            ax.set_yscale("log")
    shapes = [Line2D([], [], color="0.4", marker=mk, ls="none", ms=4, label=f"{p} kPa, {d} mm")
              for (p, d), mk in zip(((5500, 25), (8275, 25), (5500, 50), (8275, 50)), "osD^")]
    fig.legend(*fig.axes[0].get_legend_handles_labels(), fontsize=7, loc="outside upper center",
               ncols=len(comparisons), frameon=False)
    fig.legend(handles=shapes, fontsize=7, loc="outside lower center", ncols=4, frameon=False)
    save_figure(fig, path, dpi=110)
    return True


def _cell(r, k) -> str:
    from drillrig.reference.evaluate import format_model

    cls = {"agree": "ok", "agree within uncertainty": "near", "disagree": "bad"}[r.verdict]
    reason = f"<br><small>{esc(r.reason)}</small>" if r.reason else ""
    return f'<td class="{cls}">{esc(format_model(r))}<br><small>{r.verdict}</small>{reason}</td>'


def _steps_html(comparisons: Mapping) -> list[str]:
    """What each model gains and loses against the one before it: the statements that come to
    agree and those that stop agreeing, per set."""
    labels = list(comparisons)
    if len(labels) < 2:
        return []
    h = ["<h2>The gain from each step</h2><table><tr><th>step</th><th>set</th><th>agree</th>"
         "<th>now agree</th><th>no longer agree</th></tr>"]
    for before, after in zip(labels, labels[1:]):
        a = {r.statement.id: r for r in comparisons[before].results}
        b = {r.statement.id: r for r in comparisons[after].results}
        for name in ("calibration", "validation"):
            ids = [i for i, r in a.items() if r.statement.set == name]
            gained = [i for i in ids if b[i].agree and not a[i].agree]
            lost = [i for i in ids if a[i].agree and not b[i].agree]
            n_a, n_b = sum(a[i].agree for i in ids), sum(b[i].agree for i in ids)
            h.append(f"<tr><td>{esc(before)} → {esc(after)}</td><td>{name}</td>"
                     f"<td>{n_a} → {n_b} / {len(ids)}</td><td><small>{esc(', '.join(gained)) or '—'}</small>"
                     f"</td><td><small>{esc(', '.join(lost)) or '—'}</small></td></tr>")
    h.append("</table>")
    return h


def write_report(directory: str | os.PathLike, comparisons: Mapping, sections: Sequence[str] = (),
                 description: str = "") -> Path:
    """``index.html`` + PNGs + JSON for ``comparisons`` (model label -> ReferenceComparison), further
    ``sections`` of HTML (the reference diagnosis, :func:`drillrig.diagnosis.report.reference_sections`)
    and what the models show (a models file's ``description``) when given."""
    if not comparisons:
        raise DrillrigError("report: no comparison to report")
    _check_same_reference(comparisons)
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    first = next(iter(comparisons.values()))
    k = float(first.settings.get("k", 2.0))
    labels = list(comparisons)
    _summary_figure(comparisons, out / "summary.png")
    _skill_figure(comparisons, out / "skill.png")
    figures = {g: f"group_{_slug(g)}.png" for g in first.reference.groups}
    for g, name in figures.items():
        _group_figure(comparisons, g, k, out / name)
    has_cal = _calibration_figure(comparisons, k, out / "calibration_set.png")
    has_levels = _levels_figure(comparisons, out / "levels.png")
    for label, c in comparisons.items():
        c.write_json(out / f"comparison_{_slug(label)}.json")

    ref = first.reference
    h = [f"<h1>{esc(ref.title or ref.name)}</h1>",
         f"<p>Reference <code>{esc(shown_path(ref.path))}</code>: {len(ref)} statements; "
         f"source: {esc(ref.source)}.</p>",
         *([f"<h2>What the models show</h2><p>{esc(description)}</p>"] if description else []),
         *([f"<p><b>The reference's own warnings:</b> {esc(' '.join(ref.warnings))}</p>"]
           if ref.warnings else []),
         "<h2>Summary</h2><table><tr><th>model</th><th>parameter set</th><th>effects</th>"
         "<th>measurement</th><th>calibration set</th><th>validation set</th><th>all</th><th>wall time</th></tr>"]
    for label, c in comparisons.items():
        s = c.summary()
        note = f"<br><small>{esc(c.model['note'])}</small>" if c.model.get("note") else ""
        over = c.model.get("overrides") or {}
        over_txt = f"<br><small>with {esc(', '.join(f'{k} = {v:.4g}' for k, v in over.items()))}</small>" \
            if over else ""
        meas = c.measurement.describe() if c.measurement and c.measurement.values else "—"
        h.append(f"<tr><td>{esc(label)}{note}</td><td><code>{esc(shown_path(c.model.get('parameter_set')))}"
                 f"</code>{over_txt}</td><td>{esc(', '.join(c.model.get('effects_text', [])) or 'none')}</td>"
                 f"<td><small>{esc(meas)}</small></td>"
                 + "".join(f"<td>{s[x]['agree']}/{s[x]['total']}<br><small>skill {number(s[x]['skill'])}</small></td>"
                           for x in ("calibration", "validation", "all"))
                 + f"<td>{c.wall_time_s:.0f} s</td></tr>")
    h.append("</table>")
    h.append(f"<p>Each statement's uncertainty is the measurement's — its reading (the tolerance its stated "
             f"precision or the figure's resolution allows) and the field's run-to-run spread where the thesis "
             f"gives it — and the standard error of the model's mean over its seeds; the model's own run-to-run "
             f"spread is never a tolerance.  On that scale every statement has a standardised error z.  A value, "
             f"change, ratio or bound <b>agrees</b> when |z| ≤ k = {k:g} (<i>agree within uncertainty</i>: outside "
             f"the tolerance or bounds but within that); a stated change also needs the model to change in its "
             f"direction by more than k of its standard errors; a pattern needs a margin of at least k combined "
             f"uncertainties.  Its <b>score</b> is z² (capped at 100; no model value scores 100), summed per group. "
             f"<b>Skill</b> = 1 − score / the score of the best naive model in the group — a flat spectrum at the "
             f"model's mean level, the base condition's runs everywhere, or pressure and depth ignored, each built "
             f"from the model's own runs — as forecast verification measures skill against climatology and "
             f"persistence: 1 is perfect, 0 no better than needing no model, below 0 worse.  [cal]: calibration "
             f"set.</p>")
    h.append("<img src='summary.png'>")
    h.append("<h2>Skill against naive models</h2><p>Per group and per set: statements that agree, the summed "
             "score, the floor (the best naive model's score, the naive models built from each model's own runs) "
             f"and the skill.  The naive columns are those built from the runs of <i>{esc(labels[0])}</i>, "
             "each against the best of the others; the reference's own values (each statement answered with its "
             "measured number) are the ceiling.</p>" + _skill_html(comparisons) + "<img src='skill.png'>")
    h += _steps_html(comparisons)
    if has_cal:
        h.append("<h2>Calibration set</h2><img src='calibration_set.png'>")
    h += sections
    if has_levels:
        h.append("<h2>Levels against the figures' axis ranges</h2><img src='levels.png'>")
    naive = first.naive
    for g in ref.groups:
        rows = [r for r in first.results if r.statement.group == g]
        h.append(f"<h2>{esc(g)}</h2>" + _skill_html(comparisons, [g]) + f"<img src='{figures[g]}'>")
        h.append("<table><tr><th>statement</th><th>words</th><th>measured</th>"
                 + "".join(f"<th>{esc(lab)}</th>" for lab in labels)
                 + "".join(f"<th><small>{esc(lab)}</small></th>" for lab in naive) + "</tr>")
        for r0 in rows:
            st = r0.statement
            where = f"§{st.section}" + (f", Fig. {st.figure}" if st.figure else "")
            tag = " <b>[cal]</b>" if st.set == "calibration" else ""
            basis = {"text": "", "axis": " (axis range)", "axis_inferred": " (axis range, inferred)"}[st.basis]
            note = f"<br><small>{esc(st.note)}</small>" if st.note else ""
            h.append(f"<tr><td><code>{esc(st.id)}</code>{tag}<br><small>{where}{basis}</small></td>"
                     f"<td class='q'>“{esc(st.quote)}”{note}</td>"
                     f"<td>{esc(st.measured_text())}<br><small>{esc(st.quantity.describe())}</small></td>"
                     + "".join(_cell(comparisons[lab].result(st.id), k) for lab in labels)
                     + "".join(_cell(next(r for r in naive[lab] if r.statement.id == st.id), k) for lab in naive)
                     + "</tr>")
        h.append("</table>")
    h.append("<h2>The models at each condition</h2>")
    for label, c in comparisons.items():
        if c.conditions:
            cols = list(c.conditions[0])
            h.append(f"<h3>{esc(label)}</h3><table><tr>" + "".join(f"<th>{esc(x)}</th>" for x in cols)
                     + "</tr>" + "".join("<tr>" + "".join(f"<td>{number(row.get(x))}</td>" for x in cols) + "</tr>"
                                         for row in c.conditions) + "</table>")
    return write_page(out, f"{ref.name}: model vs measured reference", h, style="td.q{max-width:420px;color:#333}")
