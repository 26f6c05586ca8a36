"""``compare_reference(reference, …) -> ReferenceComparison``: the model against a measured reference.

    >>> from drillrig.reference import compare_reference
    >>> cmp = compare_reference("thesis", seeds=4)   # doctest: +SKIP
    >>> print(cmp.table())                            # doctest: +SKIP
    >>> cmp.summary()["validation"]                   # doctest: +SKIP
    >>> cmp.write_json("thesis.json"); cmp.write_report("thesis_report/")   # doctest: +SKIP

(the 16-condition matrix over 4 seeds takes minutes, so the test suite does not run it; ``table()``
is statement by statement, ``summary()["validation"]`` is ``{"agree", "total", "score", "floor",
"skill"}``)

The same as ``drillrig compare --reference thesis``.  See :mod:`drillrig.reference.evaluate`
for the verdict and the score, :mod:`drillrig.reference.skill` for the naive models the skill is
measured against.
"""
from __future__ import annotations

import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from drillrig.comparison.result import Result, plain
from drillrig.reference.evaluate import K_COVERAGE, Ensemble, StatementResult, evaluate_all, format_model
from drillrig.reference.measurement import MeasurementParameters
from drillrig.reference.runs import ModelSpec, run_durations, simulate_reference
from drillrig.reference.schema import Reference, load_reference
from drillrig.reference.skill import CEILING, ceiling_results, naive_results, skill_table

JSON_SCHEMA = "drillrig.reference_comparison"
JSON_VERSION = 2


@dataclass
class ReferenceComparison(Result):
    """Statement-by-statement judgement of one model against a reference, with its skill.

    What :func:`compare_reference` returns.

    Parameters
    ----------
    reference : Reference
        The reference judged against.
    results : list of StatementResult
        One per statement, in the reference's order.
    model : dict
        The model: ``label``, ``parameter_set`` (where it came from), ``parameter_set_name``,
        ``effects`` (``(name, params)`` pairs), ``effects_text`` and ``fingerprint``.
    settings : dict
        How it was judged: ``seeds``, ``k`` and ``durations_s`` (condition label -> simulated
        duration, s).
    conditions : list of dict, default []
        Per condition the model's diagnostics, means over seeds: ``speed_mps``, ``pressure_kpa``,
        ``depth_mm``, ``runs``, ``duration_s`` and, where a run succeeded, ``ru_var_m2s4``
        (m²/s⁴), ``pw_force_n`` (N), ``opener_depth_mm`` and ``packer_sinkage_mm`` (mm).
    wall_time_s : float, default nan
        Time the simulations and the judgement took (s).
    naive : dict of str to list of StatementResult, default {}
        The statements judged on the naive models built from this model's runs
        (:data:`~drillrig.reference.skill.NAIVE`).
    ceiling : list of StatementResult, default []
        The statements answered with the reference's own values.
    measurement : MeasurementParameters, optional
        The ground-speed factors and instrument gains the model was judged with.
    """

    reference: Reference
    results: list[StatementResult]
    model: dict                                   # label, parameter set, effects
    settings: dict                                # seeds, durations, k
    conditions: list[dict] = field(default_factory=list)   # per condition: the model's diagnostics
    wall_time_s: float = float("nan")
    naive: dict = field(default_factory=dict)
    ceiling: list = field(default_factory=list)
    measurement: MeasurementParameters | None = None

    # ------------------------------------------------------------------ numbers
    def summary(self) -> dict:
        """Per set (calibration, validation, all) and per group: agreeing statements, total, score,
        the naive floor and the skill against it; and agreeing statements per basis."""
        t = self.skill()
        out: dict = {name: dict(t["sets"][name]) for name in ("calibration", "validation", "all")}
        out["groups"] = {g: dict(v) for g, v in t["groups"].items()}
        out["by_basis"] = {}
        for r in self.results:
            g = out["by_basis"].setdefault(r.statement.basis, {"agree": 0, "total": 0})
            g["agree"] += r.agree
            g["total"] += 1
        return out

    def skill(self) -> dict:
        """:func:`~drillrig.reference.skill.skill_table` of this model against its naive models."""
        return skill_table(self.results, self.naive)

    def naive_skill(self) -> dict:
        """``{naive model or the ceiling: skill table}``: each naive model against the best of the
        others, the reference's own values against all of them."""
        out = {label: skill_table(rs, self.naive, exclude=label) for label, rs in self.naive.items()}
        if self.ceiling:
            out[CEILING] = skill_table(self.ceiling, self.naive)
        return out

    def result(self, statement_id: str) -> StatementResult:
        for r in self.results:
            if r.statement.id == statement_id:
                return r
        self.reference[statement_id]        # raises with the known ids
        raise KeyError(statement_id)

    def frame(self) -> pd.DataFrame:
        """One row per statement: id, group, set, measured, model ± sigma, z, score, agree."""
        rows = []
        for r in self.results:
            s = r.statement
            rows.append({"id": s.id, "group": s.group, "set": s.set, "basis": s.basis, "kind": s.kind,
                         "measured": s.measured_text(), "model": format_model(r), "sigma": r.sigma, "z": r.z,
                         "score": r.score, "agree": r.agree, "verdict": r.verdict, "reason": r.reason})
        return pd.DataFrame(rows).set_index("id")

    def table(self, *, width: int = 100) -> str:
        """Terminal text: the summary with skill, then per group the statements with measured, model,
        verdict and score."""
        s = self.summary()
        eff = ", ".join(self.model.get("effects_text", [])) or "no effects"
        lines = [f"reference {self.reference.name!r} ({len(self.results)} statements) vs model "
                 f"{self.model.get('label', '')!r}: {self.model.get('parameter_set', '')} with {eff}; "
                 f"{len(self.settings.get('seeds', []))} seeds, k = {self.settings.get('k', K_COVERAGE):g}",
                 *([f"measurement: {self.measurement.describe()}"] if self.measurement and
                   self.measurement.values else []),
                 "agree: " + ", ".join(f"{name} {s[name]['agree']}/{s[name]['total']}"
                                       for name in ("calibration", "validation", "all")),
                 "skill against the best naive model per group: " + ", ".join(
                     f"{name} {_fmt_skill(s[name]['skill'])}" for name in ("calibration", "validation", "all")),
                 "(agree: inside what the statement says; agree~: within k combined standard uncertainties; "
                 "[cal]: calibration set; score: z², capped at 100)", "", skill_text({"model": self},
                                                                                     naive_of="model")]
        for group in self.reference.groups:
            rs = [r for r in self.results if r.statement.group == group]
            g = s["groups"][group]
            lines += ["", f"{group} ({g['agree']}/{g['total']} agree, score {g['score']:.1f}, skill "
                          f"{_fmt_skill(g['skill'])})"]
            for r in rs:
                st = r.statement
                mark = {"agree": "agree   ", "agree within uncertainty": "agree~  ", "disagree": "DISAGREE"}[r.verdict]
                tag = {"calibration": "[cal]", "validation": "     "}[st.set]
                basis = {"text": "", "axis": " (axis)", "axis_inferred": " (axis, inferred)"}[st.basis]
                line = (f"  {mark} {tag} {st.id:<44} measured {st.measured_text():<24} model {format_model(r)}"
                        f"  z² {r.score:.1f}{basis}")
                if r.reason:
                    line += f"  — {r.reason}"
                lines.append(line)
        if self.conditions:
            lines += ["", "the model at each condition (means over seeds):",
                      pd.DataFrame(self.conditions).to_string(index=False, float_format=lambda v: f"{v:.4g}")]
        if np.isfinite(self.wall_time_s):
            lines += ["", f"wall time {self.wall_time_s:.1f} s"]
        return "\n".join(lines)

    # ------------------------------------------------------------------ JSON
    def to_json(self) -> dict:
        return {"schema": JSON_SCHEMA, "version": JSON_VERSION,
                "reference": {"name": self.reference.name, "title": self.reference.title,
                              "path": self.reference.path, "source": self.reference.source,
                              "warnings": list(self.reference.warnings)},
                "model": self.model, "settings": plain(self.settings), "summary": plain(self.summary()),
                "measurement": self.measurement.to_json() if self.measurement else None,
                "naive": plain(self.naive_skill()),
                "statements": [r.to_json() for r in self.results], "conditions": plain(self.conditions),
                "wall_time_s": plain(self.wall_time_s)}

    def write_report(self, directory: str | os.PathLike, **others: ReferenceComparison) -> Path:
        """HTML report with figures; ``others`` (label -> comparison) appear beside this one,
        e.g. ``baseline.write_report(d, calibrated=cal, effect=best)``."""
        from drillrig.reference.report import write_report

        return write_report(directory, {self.model.get("label", "model"): self, **others})


def _fmt_skill(v) -> str:
    return f"{v:+.2f}" if v is not None and math.isfinite(v) else "—"


def skill_text(comparisons: Mapping[str, ReferenceComparison], naive_of: str | None = None) -> str:
    """Per group and set, each model's agreeing statements, score and skill, beside the naive models
    (built from the runs of model ``naive_of``, default the first) and the reference's own values."""
    labels = list(comparisons)
    source = comparisons[naive_of or labels[0]]
    columns = {lab: c.skill() for lab, c in comparisons.items()}
    columns.update(source.naive_skill())
    width = 22
    rows = [*(("group", g) for g in source.skill()["groups"]), *(("set", s) for s in ("calibration", "validation",
                                                                                      "all"))]
    names = [f"[{i + 1}]" if len(c) > width else c for i, c in enumerate(columns)]
    lines = [f"[{i + 1}] {c}" for i, c in enumerate(columns) if len(c) > width]
    lines.append(f"{'agree, score/floor, skill':<28}" + "".join(f" {c:>{width}}" for c in names))
    for kind, name in rows:
        cells = []
        for t in columns.values():
            v = t["groups" if kind == "group" else "sets"][name]
            cells.append(f"{v['agree']}/{v['total']} {v['score']:.0f}/{v['floor']:.0f} {_fmt_skill(v['skill'])}")
        lines.append(f"{('  ' if kind == 'group' else '') + name:<28}" + "".join(f" {x:>{width}}" for x in cells))
    lines.append(f"(skill = 1 − score / floor, the floor the best naive model's score in each group, each model's "
                 f"naive models built from its own runs; the naive models shown are {naive_of or labels[0]!r}'s, "
                 f"each against the best of the others)")
    return "\n".join(lines)


def judge(reference: Reference, ensemble: Ensemble, model: ModelSpec, *, seeds: Sequence[int],
          durations: Mapping, k: float = K_COVERAGE, measurement: MeasurementParameters | None = None,
          wall_time_s: float = float("nan")) -> ReferenceComparison:
    """A :class:`ReferenceComparison` of ``model``'s runs (``ensemble``) against ``reference``,
    with the naive models built from the same runs and the reference's own values."""
    results = evaluate_all(reference.statements, ensemble, k=k)
    conds = []
    for c in reference.conditions:
        ok = ensemble.ok(c)
        row = {"speed_mps": c.speed_mps, "pressure_kpa": c.pressure_kpa, "depth_mm": c.depth_mm,
               "runs": len(ok), "duration_s": durations.get(c, float("nan"))}
        if ok:
            row["ru_var_m2s4"] = float(np.mean([r.variance["ru_accel_z"] for r in ok]))
            row["pw_force_n"] = float(np.mean([r.mean["pw_force"] for r in ok]))
            for key in ("opener_depth_mm", "packer_sinkage_mm"):
                if key in ok[0].diagnostics:
                    row[key] = float(np.mean([r.diagnostics[key] for r in ok]))
        conds.append(row)
    effects_text = [n + (":" + ",".join(f"{a}={b:g}" for a, b in p) if p else "") for n, p in model.effects]
    return ReferenceComparison(
        reference, results,
        model={"label": model.label, "parameter_set": model.params_origin,
               "parameter_set_name": str(model.params_tree.get("name", "")), "effects": model.effect_list,
               "effects_text": effects_text, "fingerprint": model.key()},
        settings={"seeds": [int(s) for s in seeds], "k": k,
                  "durations_s": {c.label(): d for c, d in durations.items()}},
        conditions=conds, wall_time_s=wall_time_s, naive=naive_results(ensemble, reference, k),
        ceiling=ceiling_results(reference, k), measurement=measurement)


def compare_reference(reference: str | os.PathLike | Reference = "thesis", *, parameter_set=None, effects=(),
                      overrides: Mapping | None = None, seeds: int | Sequence[int] = 4, first_seed: int = 0,
                      max_duration_s: float | None = None, workers: int | None = None, scheduler=None,
                      progress: bool = True, cache_dir: str | os.PathLike | None = None, k: float = K_COVERAGE,
                      measurement: Mapping | MeasurementParameters | None = None,
                      label: str = "model") -> ReferenceComparison:
    """Run the model at every condition ``reference`` needs, judge each statement and its skill.

    ``reference``: a packaged name (``"thesis"``), a path or a loaded :class:`Reference`;
    ``parameter_set``: a path, a :class:`~drillrig.simulation.parameters.Parameters` or None
    (the packaged plot drill); ``effects``: names or ``(name, {param: value})``; ``overrides``:
    ``{dotted key: value}``.  ``seeds``: how many (from ``first_seed``) or which terrain seeds.
    Runs last as long as the measured ones (the reference's ``runs``), at most
    ``max_duration_s``; ``workers``/``scheduler``: local processes (0 = serial) or a Dask
    cluster address; ``cache_dir`` keeps finished runs for the next comparison of the same model.
    ``measurement``: the ground-speed factors and instrument gains to judge with (a calibration's,
    :mod:`drillrig.reference.measurement`; default nominal: set speeds, nominal gains).

    Parameters
    ----------
    reference : str, os.PathLike or Reference, default "thesis"
        A packaged reference's name, a reference file or a loaded reference.
    parameter_set : str, os.PathLike or Parameters, optional
        The model's parameter set (default: the packaged plot drill).
    effects : sequence of str or (str, dict)
        Effects switched on, by name or as ``(name, {param: value})``.
    overrides : Mapping, optional
        ``{dotted key: value}`` changes to the parameter set.
    seeds : int or sequence of int, default 4
        How many terrain seeds (``first_seed``, ``first_seed + 1``, …) or which.
    first_seed : int, default 0
        The first seed when ``seeds`` is a count.
    max_duration_s : float, optional
        Longest simulated run (s); runs are otherwise as long as the measured ones.
    workers : int, optional
        Local worker processes (default: all cores; 0 or 1: in this process).
    scheduler : str or distributed.Client, optional
        Run the simulations on a Dask cluster instead.
    progress : bool, default True
        A progress bar on a terminal (False: never).
    cache_dir : str or os.PathLike, optional
        Directory whose journal keeps finished runs for the next comparison of the same model.
    k : float, default 2.0
        Coverage factor: a statement agrees when the model is within ``k`` combined standard
        uncertainties of what it says (a pattern: its margin at least ``k`` of them).
    measurement : Mapping or MeasurementParameters, optional
        Values of the reference's measurement unknowns (``ground_speed.<v>``, ``gain.<signal>``).
    label : str, default "model"
        The model's name in tables and reports.

    Returns
    -------
    ReferenceComparison
        Every statement's result, the naive models' and the skill.
    """
    ref = reference if isinstance(reference, Reference) else load_reference(reference)
    seed_list = list(range(first_seed, first_seed + int(seeds))) if np.isscalar(seeds) else [int(s) for s in seeds]
    if not seed_list:
        from drillrig.utils.errors import ConfigError

        raise ConfigError("compare_reference: seeds: expected at least one seed, got none")
    meas = measurement if isinstance(measurement, MeasurementParameters) else MeasurementParameters.make(
        ref, measurement)
    model = ModelSpec.make(parameter_set, effects, overrides, label)
    t0 = time.perf_counter()
    ens = simulate_reference(ref, model, seeds=seed_list, max_duration_s=max_duration_s, workers=workers,
                             scheduler=scheduler, progress=progress, cache_dir=cache_dir, measurement=meas)
    return judge(ref, ens, model, seeds=seed_list, durations=run_durations(ref, max_duration_s), k=k,
                 measurement=meas, wall_time_s=time.perf_counter() - t0)


def side_by_side(comparisons: Mapping[str, ReferenceComparison]) -> str:
    """Terminal text for several models judged on one reference: their skill per group beside the
    naive models', then per group every statement's measured value and each model's value ±
    uncertainty with its verdict (``~``: within its uncertainty, ``✗``: disagrees)."""
    labels = list(comparisons)
    first = comparisons[labels[0]]
    mark = {"agree": " ", "agree within uncertainty": "~", "disagree": "✗"}
    lines = [f"reference {first.reference.name!r} ({len(first.results)} statements), "
             f"{len(first.settings.get('seeds', []))} seeds, k = {first.settings.get('k', K_COVERAGE):g}"]
    for label, c in comparisons.items():
        s = c.summary()
        lines.append(f"  {label:<40} agree: calibration {s['calibration']['agree']}/{s['calibration']['total']}, "
                     f"validation {s['validation']['agree']}/{s['validation']['total']}; skill: calibration "
                     f"{_fmt_skill(s['calibration']['skill'])}, validation {_fmt_skill(s['validation']['skill'])} "
                     f"({c.model.get('parameter_set_name') or c.model.get('parameter_set')}"
                     + (f"; {', '.join(c.model['effects_text'])}" if c.model.get("effects_text") else "") + ")")
        if c.measurement and c.measurement.source != "nominal":
            lines.append(f"  {'':<40} measurement: {c.measurement.describe()}")
    lines += ["", skill_text(comparisons)]
    width = 30
    head = f"  {'statement':<46} {'measured':<24}" + "".join(f" {lab[:width]:<{width}}" for lab in labels)
    res = {lab: {r.statement.id: r for r in c.results} for lab, c in comparisons.items()}
    for group in first.reference.groups:
        lines += ["", group, head]
        for r0 in first.results:
            st = r0.statement
            if st.group != group:
                continue
            tag = "[cal] " if st.set == "calibration" else ""
            row = f"  {tag + st.id:<46} {st.measured_text():<24}"
            for lab in labels:
                r = res[lab][st.id]
                row += f" {(mark[r.verdict] + ' ' + format_model(r))[:width]:<{width}}"
            lines.append(row.rstrip())
    lines += ["", "(~: agrees within its uncertainty, ✗: disagrees; [cal]: calibration set)"]
    return "\n".join(lines)
