"""Which effect explains what the calibrated baseline still misses in a measured reference?

``diagnose_reference(reference, parameter_set=<calibrated>, …) -> ReferenceDiagnosis``: the
diagnosis engine of ``diagnose RUN…`` (:mod:`drillrig.diagnosis.selection`) with the reference's
calibration statements as its units (:class:`~drillrig.reference.target.ReferenceTarget`: each
statement's standardised error, normalised by a fixed
:class:`~drillrig.reference.evaluate.RunSpread` so the weights do not move with the model; a
Gaussian likelihood; null references drawn from the calibrated baseline with the statements' joint
error, :meth:`~drillrig.reference.target.ReferenceTarget.replicate_covariance`).  So, as for runs:

1. each candidate's main parameter on a grid with "off", the baseline refitted jointly through its
   Jacobian at every grid coordinate (for a Gaussian the refit is the regularised least squares
   ``min |r + J δ|² + |z + δ|²``);
2. its statistic the held-out (leave-one-statement-out) gain ÷ the dispersion the fit leaves, against
   the family-wise threshold from the null references;
3. the winner confirmed by the model recalibrated with it (its simulated gain over the threshold),
   then stepwise selection with backward rounds.

Then each round's candidates are **judged on the validation statements**, which no step fitted:
the fitted model (baseline refit and effect at its fit) simulated on their conditions, agreeing
statements and χ² before and after.  The calibrated set is used as it is when its record is of these
model runs (:func:`~drillrig.comparison.calibrate.given_calibration`), else refitted from its values.
"""
from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from drillrig.comparison.result import Result, plain
from drillrig.reference.evaluate import RunSpread
from drillrig.reference.schema import Reference, load_reference
from drillrig.reference.target import ReferenceTarget

JSON_SCHEMA = "drillrig.reference_diagnosis"
JSON_VERSION = 2       # 2: the unified engine (held-out statistic ÷ dispersion, confirmation, backward rounds)


@dataclass
class Candidate:
    """One effect fitted to the calibration statements in one round (the module docstring)."""

    effect: str
    parameter: str
    units: str
    grid: list[float]                        # main-parameter values of the grid, "off" included
    value: float                             # fitted main parameter (nan: stays off)
    baseline_values: dict[str, float]        # the baseline refitted with it, in the parameters' units
    baseline_shift_z: list[float]            # the refit δ in prior standard deviations
    chi2_before: float                       # the round's baseline: deviance + prior on the calibration set
    chi2_after: float                        # with it at its fit (in sample)
    gain: float                              # the test statistic (held out, ÷ dispersion)
    p_value: float = math.nan
    significant: bool = False
    suspect: bool = False
    suspect_reason: str = ""
    failed: list[str] = field(default_factory=list)
    validation_agree_before: int = 0
    validation_agree_after: int = 0
    validation_total: int = 0
    validation_chi2_before: float = math.nan
    validation_chi2_after: float = math.nan
    on_top_of: list = field(default_factory=list)
    confirmed: bool | None = None            # its recalibrated model gains what the threshold asks (None: not tried)
    chi2_simulated_before: float = math.nan  # the round's calibrated baseline, simulated
    chi2_simulated_after: float = math.nan   # the model recalibrated with it
    gain_simulated: float = math.nan
    dispersion: float = 1.0

    @property
    def effect_spec(self) -> tuple[str, dict]:
        return (self.effect, {self.parameter: self.value})


@dataclass
class ReferenceDiagnosis(Result):
    """The rounds (best first in each; ``round_kinds`` forward or backward), their thresholds and the
    effects of the final model (fitted jointly with the baseline); ``table()``, ``to_json()``, ``write_report()``."""

    reference: str
    parameter_set: str
    rounds: list[list[Candidate]]
    thresholds: list[float]
    selected: list[tuple[str, dict]]
    alpha: float
    n_replicates: int
    seeds: tuple[int, ...]
    max_duration_s: float | None
    n_simulations: int = 0
    wall_s: float = 0.0
    round_kinds: list[str] = field(default_factory=list)
    calibration_warnings: list[str] = field(default_factory=list)

    @property
    def ranking(self) -> list[Candidate]:
        return self.rounds[0] if self.rounds else []

    def table(self) -> str:
        lines = [f"diagnosis of {self.parameter_set} against {self.reference} (calibration statements fitted, "
                 f"validation statements held out); seeds {list(self.seeds)}, family-wise alpha {self.alpha:g} "
                 f"over {self.n_replicates} null references"] + [f"  ! {w}" for w in self.calibration_warnings]
        kinds = self.round_kinds or ["forward"] * len(self.rounds)
        for k, (rnd, thr, kind) in enumerate(zip(self.rounds, self.thresholds, kinds)):
            on = ", ".join(f"{n}:{','.join(f'{a}={b:.3g}' for a, b in p.items())}" for n, p in
                           (rnd[0].on_top_of if rnd else []))
            lines += ["", f"round {k + 1}" + (" (backward: an effect taken earlier tested again)"
                                              if kind == "backward" else "")
                      + (f" (on top of {on})" if on else "") + f": threshold {thr:.2f}",
                      f"  {'effect':<28} {'fitted':>22} {'objective cal':>17} {'gain':>7} {'p':>6} "
                      f"{'validation agree':>17} {'chi2 val':>17}  notes"]
            for c in rnd:
                fitted = "off" if not math.isfinite(c.value) else f"{c.parameter}={c.value:.3g}"
                notes = ("SIGNIFICANT " if c.significant else "") + (f"suspect ({c.suspect_reason}) " if c.suspect
                                                                     else "")
                if c.confirmed is not None:
                    notes += ("confirmed" if c.confirmed else "NOT CONFIRMED") + \
                        f" by simulation (objective {c.chi2_simulated_before:.1f}→{c.chi2_simulated_after:.1f}) "
                notes += ("; failed: " + "; ".join(c.failed)) if c.failed else ""
                lines.append(f"  {c.effect:<28} {fitted:>22} {c.chi2_before:8.1f}→{c.chi2_after:<8.1f} "
                             f"{c.gain:7.2f} {c.p_value:6.3f} {c.validation_agree_before:>7}→"
                             f"{c.validation_agree_after:<3}/{c.validation_total:<4} "
                             f"{c.validation_chi2_before:8.1f}→{c.validation_chi2_after:<8.1f} {notes}")
        lines += ["", "selected: " + (", ".join(f"{n} {p}" for n, p in self.selected) or
                                      "none (no candidate beats the threshold, confirmed by simulation)")]
        return "\n".join(lines)

    def to_json(self) -> dict:
        return plain({"schema": JSON_SCHEMA, "version": JSON_VERSION, "reference": self.reference,
                      "parameter_set": self.parameter_set, "alpha": self.alpha, "n_replicates": self.n_replicates,
                      "seeds": list(self.seeds), "max_duration_s": self.max_duration_s,
                      "thresholds": self.thresholds, "selected": [list(s) for s in self.selected],
                      "ranking": [asdict(c) for c in self.ranking],
                      "rounds": [[asdict(c) for c in rnd] for rnd in self.rounds], "round_kinds": self.round_kinds,
                      "calibration_warnings": self.calibration_warnings,
                      "n_simulations": self.n_simulations, "wall_s": self.wall_s})

    def write_report(self, directory: str | os.PathLike) -> Path:
        """``index.html`` of the rounds and the validation judgement (:mod:`.report`)."""
        from drillrig.diagnosis.report import write_reference_report

        return write_reference_report(self.to_json(), directory)


def diagnose_reference(reference: str | Reference = "thesis", *, parameter_set=None,
                       params: Sequence[str] | None = None,
                       candidates: Sequence[str] | None = None, seeds: Sequence[int] = (0, 1),
                       max_duration_s: float | None = 60.0, spread: RunSpread | None = None, spread_seeds: int = 8,
                       alpha: float = 0.05, n_replicates: int = 2000, max_effects: int = 2, grid_points: int = 4,
                       step: float = 0.2, workers: int | None = None, scheduler=None, progress: bool | None = None,
                       held_out: bool = True, measurement=None) -> ReferenceDiagnosis:
    """Rank candidate effects by the held-out gain they bring on the calibration statements beyond a
    joint refit of the calibrated baseline, with a measured family-wise threshold, select them
    stepwise as ``diagnose RUN…`` does, and judge each on the validation statements (module docstring).

    Parameters
    ----------
    reference : str or Reference
        A packaged reference's name ("thesis"), a reference YAML, or a loaded :class:`Reference`.
    parameter_set : str, os.PathLike or Parameters, optional
        The calibrated set (default: the packaged baseline).
    params : sequence of str, optional
        The baseline parameters refitted with each effect: names or patterns of parameters with a
        prior (default: all).
    candidates : sequence of str, optional
        Effect names (default: every library candidate).
    seeds : sequence of int
        The model's terrain seeds.
    max_duration_s : float or None
        Every model run's cap, s.
    spread : RunSpread, optional
        The reference statements' run-to-run spread (estimated from ``spread_seeds`` runs per
        condition of the model when not given).
    spread_seeds : int
        Model runs per condition for that estimate.
    alpha : float
        The family-wise false-positive rate.
    n_replicates : int
        Null references drawn from the calibrated baseline.
    max_effects : int
        The stepwise selection stops here.
    grid_points : int
        Grid points per candidate besides "off".
    step : float
        The Jacobian's step, in prior standard deviations.
    workers : int, optional
        Local worker processes.
    scheduler : str or distributed.Client, optional
        Run the simulations on a Dask cluster.
    progress : bool, optional
        Progress bars (None: on a terminal).
    held_out : bool
        Judge each round's candidates on the validation statements.
    measurement : MeasurementParameters, optional
        The ground-speed factors and instrument gains the calibration fitted with ``parameter_set``
        (default nominal), held fixed.

    Returns
    -------
    ReferenceDiagnosis
        The rounds, their thresholds and the effects of the final model.
    """
    from drillrig.comparison.calibrate import FitOptions, given_calibration
    from drillrig.comparison.model_pool import ModelPool
    from drillrig.diagnosis.selection import DiagnosisProblem, SelectionSettings, select_effects, selected_candidates
    from drillrig.effects import CANDIDATES
    from drillrig.simulation.parameters import Parameters
    from drillrig.simulation.priors import select_priors
    from drillrig.utils.errors import DrillrigError

    t0 = time.perf_counter()
    ref = reference if isinstance(reference, Reference) else load_reference(reference)
    base = parameter_set if isinstance(parameter_set, Parameters) else Parameters.load(parameter_set)
    priors = select_priors(base.priors(), params)
    cands = list(candidates) if candidates is not None else list(CANDIDATES)
    cal, val = ref.subset(set="calibration"), ref.subset(set="validation")
    if not len(cal):
        raise DrillrigError(f"{ref.path}: no calibration statements to fit an effect to")
    settings = SelectionSettings(seeds=tuple(int(s) for s in seeds), grid_points=grid_points, alpha=alpha,
                                 bootstrap=n_replicates, power_replicates=0, strength_replicates=0,
                                 max_effects=max_effects, jacobian_step=step)
    with ModelPool(workers=workers, scheduler=scheduler, progress=progress) as pool:
        if spread is None:
            from drillrig.reference.runs import ModelSpec, simulate_reference

            ens = simulate_reference(ref, ModelSpec.make(base, label="spread"),
                                     seeds=list(range(100, 100 + spread_seeds)), max_duration_s=max_duration_s,
                                     pool=pool, measurement=measurement)
            spread = RunSpread.estimate(ens, ref.statements)

        def target(subset):
            return ReferenceTarget(subset, max_duration_s=max_duration_s, parameter_set=base, spread=spread,
                                   measurement=measurement)

        problem = DiagnosisProblem(target(cal), base, priors, settings, pool)
        calibration = given_calibration(problem.problem, FitOptions(step=step), progress)
        sel = select_effects(problem, calibration, cands, progress)
        rounds = [[_candidate(c, r) for c in r.ranking] for r in sel.rounds]
        if held_out and len(val):
            for r, rnd in zip(sel.rounds, rounds):
                _judge_validation(rnd, r, target(val), settings.seeds, pool)
        final = sel.final.params
        selected = [(c.effect, {c.main_parameter: float(final.get(f"effect:{c.effect}.{c.main_parameter}",
                                                                  c.params[c.main_parameter]))}
                     if c.main_parameter else {}) for c in selected_candidates(sel.rounds)]
        n_sim = pool.n_simulations
    return ReferenceDiagnosis(ref.name, base.origin, rounds, [r.threshold for r in sel.rounds], selected, alpha,
                              n_replicates, settings.seeds, max_duration_s, n_sim, time.perf_counter() - t0,
                              round_kinds=[r.kind for r in sel.rounds], calibration_warnings=list(calibration.warnings))


def _candidate(c, rnd) -> Candidate:
    """The engine's :class:`~drillrig.diagnosis.selection.CandidateResult` in the reference's terms."""
    cal = rnd.calibration
    shift = [c.baseline_shift[k] for k in cal.keys]
    return Candidate(
        effect=c.effect, parameter=c.main_parameter, units=c.units, grid=list(c.grid),
        value=math.nan if c.off or not c.main_parameter else float(c.params[c.main_parameter]),
        baseline_values={k: float(cal.priors[k].from_z(float(np.clip(z + d, -2.0, 2.0))))
                         for k, z, d in zip(cal.keys, cal.z, shift)},
        baseline_shift_z=[float(d) for d in shift], chi2_before=rnd.objective,
        chi2_after=rnd.objective - c.in_sample_gain, gain=c.gain, p_value=c.p_value, significant=c.significant,
        suspect=c.suspect, suspect_reason=c.suspect_reason, failed=[f"{f['value_text']}: {f['message']}"
                                                                    for f in c.failures],
        on_top_of=[list(e) for e in rnd.model_effects], confirmed=c.confirmed,
        chi2_simulated_before=c.objective_simulated_before, chi2_simulated_after=c.objective_simulated_after,
        gain_simulated=c.gain_simulated, dispersion=c.dispersion)


def _judge_validation(rnd: list[Candidate], r, val_target: ReferenceTarget, seeds, pool) -> None:
    """Every candidate's fitted model of round ``r`` (its calibration, the candidate at its fit with the
    baseline refit) simulated on the validation statements' conditions and judged there."""
    from drillrig.comparison.calibrate import FitProblem
    from drillrig.comparison.model_pool import Failure

    cal = r.calibration
    problem = FitProblem(val_target, cal.base, cal.priors, seeds, pool, r.model_effects)
    z = np.asarray(cal.z, dtype=float)
    points = [problem.point(z)] + [
        problem.point(np.clip(z + np.asarray(c.baseline_shift_z), -2.0, 2.0),
                      [c.effect_spec] if math.isfinite(c.value) else []) for c in rnd]
    sums = problem.summaries(points, desc="validation statements")
    if isinstance(sums[0], Failure):
        for c in rnd:
            c.failed.append(f"validation, baseline: {sums[0]}")
        return
    before = val_target.judge(sums[0])
    chi2_before = val_target.residuals_of(before).chi2
    for c, s in zip(rnd, sums[1:]):
        if isinstance(s, Failure):
            c.failed.append(f"validation: {s}")
            continue
        after = val_target.judge(s)
        c.validation_total = len(after)
        c.validation_agree_before, c.validation_agree_after = sum(x.agree for x in before), sum(x.agree for x in after)
        c.validation_chi2_before, c.validation_chi2_after = chi2_before, val_target.residuals_of(after).chi2
