"""A measured reference as a calibration target: ``calibrate(ReferenceTarget(ref), …)``.

:class:`ReferenceTarget` gives :func:`drillrig.comparison.calibrate.calibrate` (and diagnose)
what its ``CalibrationTarget`` protocol asks for:

* ``conditions()`` — every condition the statements need, each as long as the measured run
  (the reference's ``runs``; at most ``max_duration_s``), at the ground speed its
  ``measurement`` says, over the same distance (:mod:`drillrig.reference.measurement`);
* ``summarise`` — a :class:`~drillrig.reference.runs.Summariser` (variance, mean, PSD and
  coherence of the signals the statements measure), run in the worker that simulated the run;
* ``residuals(summaries)`` — per statement the standardised error ``z`` of
  :mod:`drillrig.reference.evaluate` times its combined standard uncertainty ``σ`` (the reading
  and the field's spread of the measurement, the standard error of the model's mean over seeds;
  with ``spread``, a :class:`~drillrig.reference.evaluate.RunSpread` estimated once from a larger
  ensemble, that standard error is a fixed weight instead of a per-evaluation estimate from a few
  seeds), with ``σ``: for a value, change or ratio the model's value minus the measured one; for a
  bound how far the model lies outside it (0 inside); for a pattern how far its margin falls short
  of k σ — so a fit is pushed to what the statement says and no further;
* ``priors()``, ``at(values)`` and ``start(summaries)`` — the measurement's own unknowns (a
  ground-speed factor per set speed, an instrument's gain:
  :meth:`~drillrig.reference.schema.Reference.parameter_priors`), which ``calibrate`` fits with the
  model's parameters, the target with given values of them, and their first estimates from the
  model's runs, where the fit starts (a line's frequency moves with the ground speed in steps of
  the peak search, so a fit from the prior's centre can stall).

A statement the model cannot evaluate (no peak in the search window, a failed run) gives a
residual of :data:`MISSING_SIGMAS` standard uncertainties, so a fit moves away from where it
happens instead of stopping on a NaN.
"""
from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence

import numpy as np

from drillrig.reference.evaluate import K_COVERAGE, Z_CAP, Ensemble, RunSpread, duration_scale, evaluate_all
from drillrig.reference.measurement import MeasurementParameters
from drillrig.reference.measures import feature_lengths_m
from drillrig.reference.runs import Summariser, needed_signals, run_durations
from drillrig.reference.schema import GAIN, GROUND_SPEED, Reference, is_speed_line, load_reference

MISSING_SIGMAS = Z_CAP


class ReferenceTarget:
    """A reference of summary measurements as a ``CalibrationTarget`` (see the module docstring).

    Parameters
    ----------
    reference : str or Reference, default "thesis"
        A packaged reference's name, a reference file or a loaded reference.
    set : str, optional
        Fit only the ``calibration`` or ``validation`` statements (default: all).
    max_duration_s : float, optional
        Longest simulated run (s).
    parameter_set : str, os.PathLike or Parameters, optional
        The model's parameter set, for the lengths of the speed-proportional lines.
    spread : RunSpread, optional
        Fixed standard errors of the model's mean (see the module docstring).
    measurement : MeasurementParameters, optional
        The measurement's unknowns (default: their nominal values).
    """

    def __init__(self, reference: str | Reference = "thesis", *, set: str | None = None,
                 max_duration_s: float | None = None, parameter_set=None, spread: RunSpread | None = None,
                 measurement: MeasurementParameters | None = None):
        ref = reference if isinstance(reference, Reference) else load_reference(reference)
        self.reference = ref.subset(set=set) if set else ref
        self.durations = run_durations(self.reference, max_duration_s)
        self._conditions = self.reference.conditions
        names, pairs = needed_signals(self.reference)
        self.summarise = Summariser(tuple(names), tuple(pairs))
        from drillrig.simulation.parameters import Parameters

        params = parameter_set if isinstance(parameter_set, Parameters) else Parameters.load(parameter_set)
        self.lengths = feature_lengths_m(params)
        self.settle_s = float(params["numerics.settle_s"])
        self.spread = spread
        self.measurement = measurement or MeasurementParameters.make(self.reference)

    def describe(self) -> str:
        ids = ", ".join(s.id for s in self.reference)
        return f"reference {self.reference.name!r} ({self.reference.path}): {len(self.reference)} statements: {ids}"

    def priors(self) -> dict:
        """The measurement's unknowns these statements can inform, by name, with their priors."""
        return self.reference.parameter_priors()

    def at(self, values: Mapping[str, float]) -> ReferenceTarget:
        """This target with the measurement's unknowns at ``values`` (name -> value)."""
        new = copy.copy(self)
        known = self.reference.nominal_parameters()
        kept = {k: v for k, v in self.measurement.values.items() if k in known}
        new.measurement = MeasurementParameters.make(self.reference, {**kept, **values}, source="calibration")
        return new

    def start(self, summaries: Sequence[Sequence]) -> dict[str, float]:
        """First estimates of the measurement's unknowns from the model's runs at the current ones
        (where ``calibrate`` starts its fit): each set speed's ground-speed factor the current one times
        the inverse-variance mean over its lines of measured / modelled frequency (a line of known
        length moves with the ground speed, to first order); each gain the least-squares scale of the
        model's means and mean changes of its signal to the measured ones; both within their priors."""
        results = self.judge(summaries)
        gains = self.measurement.gains
        out = {}
        for name, prior in self.priors().items():
            num = den = 0.0
            if name.startswith(GROUND_SPEED):
                v = float(name[len(GROUND_SPEED):])
                for r in results:
                    st = r.statement
                    y = st.value if st.kind == "value" else 0.5 * ((st.lower or math.nan) + (st.upper or math.nan))
                    if is_speed_line(st) and st.terms[0][0].at.speed_mps == v and r.model > 0 and math.isfinite(y):
                        w = (r.model / r.sigma) ** 2 if r.sigma > 0 else 1.0
                        num, den = num + w * y / r.model, den + w
                value = self.measurement.speed_factors.get(v, 1.0) * num / den if den else math.nan
            else:
                signal = name[len(GAIN):]
                for r in results:
                    st = r.statement
                    if (st.quantity.signal == signal and st.kind in ("value", "change")
                            and st.quantity.measure in ("mean", "mean_magnitude") and math.isfinite(r.model)):
                        x, w = r.model / gains.get(signal, 1.0), 1.0 / max(r.sigma, 1e-12) ** 2
                        num, den = num + w * x * st.value, den + w * x * x
                value = num / den if den else math.nan
            if math.isfinite(value):
                out[name] = float(np.clip(value, prior.lo, prior.hi))
        return out

    def conditions(self) -> list:
        from drillrig.simulation import Conditions

        out = []
        for c in self._conditions:
            speed, duration = self.measurement.simulated(c, self.durations[c], self.settle_s)
            out.append(Conditions(speed, c.pressure_kpa, c.depth_mm, duration, 0,
                                  run_id=f"ref_v{c.speed_mps:g}_p{c.pressure_kpa:g}_d{c.depth_mm:g}"))
        return out

    def ensemble(self, summaries: Sequence[Sequence]) -> Ensemble:
        """The model's runs as an :class:`Ensemble`: ``summaries[i][j]`` for condition i, seed j."""
        if len(summaries) != len(self._conditions):
            from drillrig.utils.errors import DrillrigError

            raise DrillrigError(f"reference target: {len(summaries)} conditions of summaries, expected "
                                f"{len(self._conditions)}")
        gains = self.measurement.gains
        runs = {c: [r if r is None else r.scaled(gains) for r in s] for c, s in zip(self._conditions, summaries)}
        groups = {c: (c.speed_mps, self.durations[c]) for c in self._conditions}
        return Ensemble(runs, self.lengths, terrain_groups=groups, speed_factors=self.measurement.speed_factors)

    def run_scale(self, st) -> float:
        """sqrt(T_model / T_measured) of a statement (see :func:`~drillrig.reference.evaluate.duration_scale`)."""
        return duration_scale(st, self.durations, {c: self.reference.measured_duration_s(c) for c in st.conditions})

    def judge(self, summaries: Sequence[Sequence], k: float = K_COVERAGE):
        """The statement results (:class:`~drillrig.reference.evaluate.StatementResult`) for these runs."""
        return evaluate_all(self.reference.statements, self.ensemble(summaries), k=k, spread=self.spread)

    def residuals(self, summaries: Sequence[Sequence]):
        return self.residuals_of(self.judge(summaries))

    @staticmethod
    def residuals_of(results):
        """:class:`~drillrig.comparison.calibrate.Residuals` of judged statements (see the module docstring)."""
        from drillrig.comparison.calibrate import Residuals

        values, sigma, labels = [], [], []
        for r in results:
            st = r.statement
            exact = not (math.isfinite(r.sigma) and r.sigma > 0)
            s = 1e-9 * (1.0 + abs(st.value or 0.0)) if exact else r.sigma
            if not math.isfinite(r.model):
                v = MISSING_SIGMAS * s
            elif not exact:
                v = r.z * s
            elif st.kind == "pattern":         # no uncertainty: the margin itself, a floor's worth short at 0
                v = 0.0 if r.model > 0 else s - r.model
            else:                             # no uncertainty: the error in the statement's units
                lo, hi = r.region
                x = r.model
                v = x - st.value if st.kind != "bound" else (x - hi if x > hi else (x - lo if x < lo else 0.0))
            values.append(v)
            sigma.append(s)
            labels.append(st.id)
        return Residuals(np.asarray(values), np.asarray(sigma), labels)

    # -- DiagnosisTarget: statements are the units, their standardised errors the data ---------
    @property
    def unit_labels(self) -> list[str]:
        return [st.id for st in self.reference]

    def observed(self) -> np.ndarray:
        """The data in the residuals' own scale: every statement's measured value is 0 standard
        uncertainties from itself."""
        return np.zeros(len(self.reference))

    def model_curve(self, summaries: Sequence[Sequence]) -> np.ndarray:
        """The model's standardised distance from each statement, signed so that data − model is the
        normalised residual."""
        return -self.residuals(summaries).normalised

    def likelihood(self, n_seeds: int):
        """Gaussian: the residuals are standardised errors."""
        from drillrig.comparison.likelihood import Gaussian

        return Gaussian()

    def null_data(self, problem, point, n: int, first_seed: int) -> np.ndarray:
        """``n`` references the model at ``point`` could have given: its standardised curve plus draws of
        the statements' joint error (:meth:`replicate_covariance`), in the residuals' scale."""
        from drillrig.comparison.model_pool import Failure
        from drillrig.utils.errors import DrillrigError

        (r,) = problem.problem.residuals([point], desc="model")
        if isinstance(r, Failure):
            raise DrillrigError(f"reference diagnosis: the model fails where its null data are made: {r}")
        cov = self.replicate_covariance(len(problem.problem.seeds))
        eps = np.random.default_rng(first_seed).multivariate_normal(np.zeros(len(cov)), cov, size=n, method="eigh")
        return -r.normalised + eps / r.sigma

    def replicate_covariance(self, n_seeds: int) -> np.ndarray:
        """The joint error of one measured reference against a model mean over ``n_seeds`` seeds, in the
        statements' units: one run per condition (the spread's covariance — statements that share runs
        are correlated — scaled to the measured runs' length, at least the statement's own measurement
        uncertainty), plus the model mean's and the reading's error."""
        from drillrig.utils.errors import DrillrigError

        if self.spread is None:
            raise DrillrigError("reference diagnosis: null data need the statements' spread (ReferenceTarget spread=)")
        sts = list(self.reference)
        single = np.array([self.spread.sigma_single(st.id) for st in sts])
        sd_run = np.maximum(single * np.array([self.run_scale(st) for st in sts]),
                            [st.measurement_sigma or 0.0 for st in sts])
        reading = np.array([st.tolerance / math.sqrt(3.0) for st in sts])
        idx = [self.spread.ids.index(st.id) for st in sts]
        corr = self.spread.correlation[np.ix_(idx, idx)]
        return np.outer(sd_run, sd_run) * corr + np.diag(single ** 2 / n_seeds + reading ** 2)

    @staticmethod
    def unit_error(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Summary error per statement: its absolute standardised error."""
        return np.abs(np.asarray(y) - np.asarray(x))


def estimate_spread(reference: str | Reference = "thesis", *, set: str | None = None, parameter_set=None,
                    effects=(), seeds: int = 8, max_duration_s: float | None = None, workers: int | None = None,
                    scheduler=None, progress: bool = True, cache_dir=None, draws: int = 400,
                    measurement: MeasurementParameters | None = None) -> RunSpread:
    """The spread of one run of every statement, from ``seeds`` runs per condition of the model
    (default: the packaged parameter set), for :class:`ReferenceTarget` ``spread=``."""
    from drillrig.reference.runs import ModelSpec, simulate_reference

    ref = reference if isinstance(reference, Reference) else load_reference(reference)
    ref = ref.subset(set=set) if set else ref
    model = ModelSpec.make(parameter_set, effects, label="spread")
    ens = simulate_reference(ref, model, seeds=list(range(100, 100 + seeds)), max_duration_s=max_duration_s,
                             workers=workers, scheduler=scheduler, progress=progress, cache_dir=cache_dir,
                             measurement=measurement)
    return RunSpread.estimate(ens, ref.statements, draws=draws)
