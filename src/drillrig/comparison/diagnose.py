"""Which physics does the model lack?  ``diagnose(runs) -> Diagnosis`` (DESIGN.md §7, issue 5 §3).

Over measured runs at several speeds:

1. **Peaks across speeds** (:mod:`.peaks_tracking`): the measured PSD peaks of the key
   signals are followed from run to run; a peak whose wavelength ``λ = v/f`` stays put is a
   spatial input, matched against the machine's and the field's lengths (furrow spacing
   along travel ``s / sin θ``, opener-to-packer distance, wheel circumferences); one whose
   frequency stays put is a resonance, whose natural frequency and damping ratio are fitted
   on the measured PSD and on the baseline model's near the same frequency.
2. **Broadband excess growing with speed**: the median over 1 Hz bands of measured − model
   (dB) per run, regressed on speed; a significant positive slope points to impulsive inputs.
3. **Candidate effects**: for each effect not in the current model, its main parameter (the
   first of its table) is fitted on a bounded grid (log-spaced when the range is one-sided and
   wide) refined by ``scipy.optimize.minimize_scalar``, its other parameters at their
   defaults.  Every evaluation simulates every run's conditions over the *same* terrain seeds
   (common random numbers: the candidates differ only by the effect).  The summary error of a
   run is the mean log-spectral distance (:func:`metrics.log_spectral_distance`, model
   ensemble median vs measured, 0.5–15 Hz) over :data:`SUMMARY_SIGNALS`.
   **Held-out scoring**: a run's error "after" is taken at the parameter fitted on the *other*
   runs only (leave-one-out over the evaluated parameter values), so a flexible effect cannot
   win by fitting each run's noise.  Candidates are ranked by the mean held-out error.
   **Significance**: one-sided paired t-test over runs of error before − after
   (``scipy.stats.ttest_rel``), at ``alpha``, and a mean reduction larger than the run-to-run
   variability: ``max(run_to_run_db, σ_seed)``, the thesis' ±0.58 dB between repeated
   baseline runs (§4.2.5) or the spread of one seed's summary error to the next in the
   baseline ensemble, whichever is larger.
   **Suspect**: a fit that ends at a bound of the parameter's range.  (The baseline's own
   parameters are not refitted here, so an effect cannot pull them.)

Simulations last as long as each run's steady window, capped at ``max_duration_s``, and
are processed in memory (``SimulationResult.processed()``) with the measured spectrum's
Welch settings, so both sides see the same estimator.
"""
from __future__ import annotations

import json
import logging
import os
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Sequence

import numpy as np
from scipy import optimize, stats

from drillrig.comparison import metrics, peaks_tracking
from drillrig.comparison.settings import SUMMARY_SIGNALS
from drillrig.comparison.targets import MeasuredRun, load_run  # noqa: F401 (load_run is part of the API)
from drillrig.errors import DrillrigError

log = logging.getLogger(__name__)

JSON_SCHEMA = "drillrig.diagnosis"
JSON_VERSION = 1
PEAK_SIGNALS = ("ru_accel_z", "sf_accel_z", "boom_accel_z", "pw_force")
BROADBAND_SIGNALS = ("ru_accel_z", "pw_force")


@dataclass(frozen=True)
class Settings:
    """The knobs of a diagnosis (all recorded in its JSON)."""

    signals: tuple[str, ...] = SUMMARY_SIGNALS
    band_hz: tuple[float, float] = (0.5, 15.0)
    seeds: tuple[int, ...] = (0, 1)
    max_duration_s: float = 20.0
    grid_points: int = 5
    refine_evaluations: int = 2
    alpha: float = 0.05
    run_to_run_db: float = 0.58
    n_jobs: int = 2
    peak_prominence_db: float = 6.0
    wavelength_tolerance: float = 0.1
    length_tolerance: float = 0.12
    broadband_min_db: float = 3.0


# ------------------------------------------------------------------------------------------
# Model evaluations
# ------------------------------------------------------------------------------------------
@dataclass
class Evaluation:
    """The model with one set of effects, over every run and seed."""

    effects: list[tuple[str, dict]]
    error_db: np.ndarray            # (n_runs,) summary error of the ensemble median
    member_error_db: np.ndarray     # (n_runs, n_seeds) summary error of each seed alone
    signal_error_db: np.ndarray     # (n_runs, n_signals) LSD per signal (ensemble median)
    model_db: dict[str, np.ndarray]  # signal -> (n_runs, n_bins) ensemble median level, dB
    failed: str = ""


class Evaluator:
    """Simulates every run's conditions over the common seeds for a set of effects; caches."""

    def __init__(self, runs: Sequence[MeasuredRun], settings: Settings, model_effects=()):
        self.runs, self.settings = list(runs), settings
        self.model_effects = [(n, dict(p)) for n, p in model_effects]
        self.cache: dict[str, Evaluation] = {}
        self.n_simulations = 0
        self.simulation_wall_s = 0.0
        self.spectra_wall_s = 0.0
        s0 = runs[0].spectrum
        self.f = s0.frequency_hz
        self.band_mask = metrics.band_masks(self.f, [settings.band_hz])[0]
        self.measured_db = {sig: np.array([metrics.to_db(r.spectrum.psd[sig][: self.f.size]) for r in runs])
                            for sig in settings.signals}

    def __call__(self, effects: list[tuple[str, dict]]) -> Evaluation:
        key = json.dumps(effects, sort_keys=True)
        if key not in self.cache:
            self.cache[key] = self._evaluate(effects)
        return self.cache[key]

    def _evaluate(self, effects) -> Evaluation:
        from drillrig.processing import spectra
        from drillrig.simulation import Conditions, SimulationError, simulate_many

        s = self.settings
        conds = [Conditions(r.speed_mps, r.pressure_kpa, r.depth_mm, min(r.duration_s, s.max_duration_s), seed,
                            run_id=f"{r.run_id}_diag_s{seed}") for r in self.runs for seed in s.seeds]
        t0 = time.perf_counter()
        try:
            results = simulate_many(conds, n_jobs=s.n_jobs, effects=self.model_effects + list(effects))
        except SimulationError as e:
            n = len(self.runs)
            return Evaluation(list(effects), np.full(n, np.inf), np.full((n, len(s.seeds)), np.inf),
                              np.full((n, len(s.signals)), np.inf), {}, failed=str(e))
        t1 = time.perf_counter()
        self.n_simulations += len(conds)
        self.simulation_wall_s += t1 - t0
        spec = self.runs[0].spectrum
        levels = {sig: [] for sig in s.signals}
        for res in results:
            proc = res.processed()
            for sig in s.signals:
                _, p = spectra.welch_psd(proc[sig], 100.0, resolution_hz=spec.resolution_hz, overlap=spec.overlap,
                                         window=spec.window)
                levels[sig].append(metrics.to_db(p[: self.f.size]))
        n_runs, n_seeds = len(self.runs), len(s.seeds)
        model_db, sig_err, member_err = {}, np.empty((n_runs, len(s.signals))), np.zeros((n_runs, n_seeds))
        m = self.band_mask
        for j, sig in enumerate(s.signals):
            lv = np.array(levels[sig]).reshape(n_runs, n_seeds, -1)
            med = np.array([metrics.ensemble_stats_db(lv[i])[0] for i in range(n_runs)])
            model_db[sig] = med
            meas = self.measured_db[sig]
            sig_err[:, j] = [metrics.log_spectral_distance(self.f, metrics.from_db(med[i]), metrics.from_db(meas[i]),
                                                           s.band_hz) for i in range(n_runs)]
            # each seed alone: how far one model realisation sits from the measurement
            member_err += np.sqrt(np.mean((lv[:, :, m] - meas[:, None, m]) ** 2, axis=-1)) / len(s.signals)
        self.spectra_wall_s += time.perf_counter() - t1
        return Evaluation(list(effects), sig_err.mean(axis=1), member_err, sig_err, model_db)


# ------------------------------------------------------------------------------------------
# Fitting one candidate
# ------------------------------------------------------------------------------------------
@dataclass
class CandidateResult:
    effect: str
    params: dict
    main_parameter: str
    error_before_db: float
    error_after_db: float
    before_per_run_db: list[float]
    after_per_run_db: list[float]
    held_out_params: list[float]
    p_value: float
    significant: bool
    suspect: bool
    suspect_reason: str
    units: str
    bounds: tuple[float, float]
    evaluations: list[dict] = field(default_factory=list)
    failed: str = ""

    @property
    def improvement_db(self) -> float:
        return self.error_before_db - self.error_after_db

    def to_json(self) -> dict:
        d = asdict(self)
        d["improvement_db"] = self.improvement_db
        return d


def parameter_grid(lo: float, hi: float, n: int) -> tuple[np.ndarray, bool]:
    """Grid over a parameter's range and whether it is logarithmic.

    One-sided wide ranges (``lo >= 0`` and ``hi/max(lo, hi/100) >= 10``) get a log grid from
    ``max(lo, hi/100)`` to ``hi`` (an effect's size usually matters in ratios); signed or narrow
    ranges a linear one."""
    if lo >= 0 and hi > 0:
        start = max(lo, hi / 100.0)
        if hi / start >= 10:
            return np.geomspace(start, hi, n), True
    return np.linspace(lo, hi, n), False


def fit_candidate(evaluate: Evaluator, name: str, baseline: Evaluation, sigma_rr_db: float) -> CandidateResult:
    from drillrig.simulation import get_effect

    s = evaluate.settings
    eff = get_effect(name)
    table = eff.parameters
    before = baseline.error_db
    if not table:
        ev = evaluate([(name, {})])
        values, errs, main, units, bounds, log_grid = [np.nan], ev.error_db[None, :], "", "", (np.nan, np.nan), False
    else:
        main = next(iter(table))
        default, lo, hi, units = table[main]
        bounds = (float(lo), float(hi))
        grid, log_grid = parameter_grid(lo, hi, s.grid_points)
        evals = {}

        def run_at(v):
            v = float(np.clip(v, lo, hi))
            if v not in evals:
                evals[v] = evaluate([(name, {main: v})])
            return evals[v]

        for v in grid:
            run_at(v)
        # refine the all-run optimum between the neighbours of the best grid point
        vs = sorted(evals)
        i = int(np.argmin([np.mean(evals[v].error_db) for v in vs]))
        a, b = vs[max(i - 1, 0)], vs[min(i + 1, len(vs) - 1)]
        if s.refine_evaluations > 0 and b > a:
            to_x = (lambda v: np.log(v)) if log_grid else (lambda v: v)
            from_x = (lambda x: float(np.exp(x))) if log_grid else (lambda x: float(x))
            optimize.minimize_scalar(lambda x: float(np.mean(run_at(from_x(x)).error_db)),
                                     bounds=(to_x(a), to_x(b)), method="bounded",
                                     options={"maxiter": s.refine_evaluations, "xatol": 1e-3})
        values = np.array(sorted(evals))
        errs = np.array([evals[v].error_db for v in values])   # (n_values, n_runs)
    n = len(before)
    # leave-one-out: each run scored at the value fitted on the other runs
    after, held = np.empty(n), []
    for k in range(n):
        others = [j for j in range(n) if j != k] or [k]
        best = int(np.argmin(errs[:, others].mean(axis=1)))
        after[k] = errs[best, k]
        held.append(float(values[best]))
    best_all = int(np.argmin(errs.mean(axis=1)))
    v_best = float(values[best_all])
    params = eff.resolve({main: v_best} if main else {})
    diff = before - after
    finite = np.all(np.isfinite(diff))
    if n >= 2 and finite and np.ptp(diff) > 0:
        p = float(stats.ttest_rel(before, after, alternative="greater").pvalue)
    else:
        p = 0.0 if finite and n >= 2 and np.all(diff > 0) else 1.0
    significant = bool(finite and p < s.alpha and diff.mean() > sigma_rr_db)
    reason = ""
    if main and np.isfinite(v_best) and (np.isclose(v_best, bounds[0]) or np.isclose(v_best, bounds[1])):
        u = f" {units}" if units else ""
        reason = f"{main} fitted at the bound of its range ({v_best:g}{u}; range {bounds[0]:g} .. {bounds[1]:g}{u})"
    failed = "; ".join(sorted({e.failed for e in evaluate.cache.values()
                               if e.failed and e.effects and e.effects[0][0] == name}))
    return CandidateResult(
        effect=name, params=params, main_parameter=main, error_before_db=float(before.mean()),
        error_after_db=float(after.mean()), before_per_run_db=before.tolist(), after_per_run_db=after.tolist(),
        held_out_params=held, p_value=p, significant=significant, suspect=bool(reason), suspect_reason=reason,
        units=units, bounds=bounds, failed=failed,
        evaluations=[{"value": float(v), "error_db": float(np.mean(e)), "error_per_run_db": np.asarray(e).tolist()}
                     for v, e in zip(values, errs)])


# ------------------------------------------------------------------------------------------
# Peaks and broadband trend
# ------------------------------------------------------------------------------------------
def known_lengths_m(params=None) -> dict[str, float]:
    """Machine and field lengths a spatial input could have (m), from the simulator's parameter set."""
    from drillrig.simulation.parameters import MACHINE_LENGTH_LABELS, machine_lengths_m

    return {MACHINE_LENGTH_LABELS[k]: v for k, v in machine_lengths_m(params).items()}


def _peaks(runs, baseline: Evaluation, s: Settings) -> list[dict]:
    f = runs[0].spectrum.frequency_hz
    speeds = [r.speed_mps for r in runs]
    lengths = known_lengths_m()
    out = []
    for sig in PEAK_SIGNALS:
        if not all(sig in r.spectrum.psd for r in runs):
            continue
        per_run = []
        for r in runs:
            db = metrics.to_db(r.spectrum.psd[sig][: f.size])
            per_run.append(peaks_tracking.refine_peak_frequencies(
                f, db, metrics.find_psd_peaks(f, db, s.peak_prominence_db, s.band_hz)))
        for tr in peaks_tracking.track_peaks(speeds, per_run, s.wavelength_tolerance):
            row = {"signal": sig, "kind": tr.kind,
                   "runs": [{"run_id": runs[i].run_id, "speed_mps": speeds[i], "f_hz": fr} for i, fr in tr.members]}
            if tr.kind == "speed_proportional":
                lam = float(np.median(tr.wavelengths_m(speeds)))
                row["wavelength_m"] = lam
                hit = peaks_tracking.match_length(lam, lengths, s.length_tolerance)
                row["matches"] = None if hit is None else {"length": hit[0], "harmonic": hit[1], "length_m": hit[2]}
            elif tr.kind == "fixed":
                meas, model = [], []
                for i, fr in tr.members:
                    spec = runs[i].spectrum
                    meas.append(peaks_tracking.fit_resonance(f, spec.psd[sig][: f.size], fr, spec.resolution_hz,
                                                             spec.window))
                    if sig in baseline.model_db:
                        mdb = baseline.model_db[sig][i]
                        near = np.flatnonzero(np.abs(f - fr) <= max(0.5, 0.1 * fr))
                        fm = float(f[near[np.argmax(mdb[near])]])
                        model.append(peaks_tracking.fit_resonance(f, metrics.from_db(mdb), fm, spec.resolution_hz,
                                                                  spec.window))
                row["measured"] = _resonance_summary(meas)
                row["model"] = _resonance_summary(model) if model else None
            out.append(row)
    return out


def _resonance_summary(res: list) -> dict:
    ok = [r for r in res if r.fit_ok] or res
    return {"fn_hz": float(np.median([r.fn_hz for r in ok])), "zeta": float(np.median([r.zeta for r in ok])),
            "zeta_half_power": float(np.median([r.zeta_half_power for r in res])), "n_fits_ok": sum(r.fit_ok for r in res)}


def _broadband(runs, baseline: Evaluation, s: Settings) -> list[dict]:
    f = runs[0].spectrum.frequency_hz
    bands = metrics.band_edges(s.band_hz, 1.0)
    speeds = np.array([r.speed_mps for r in runs])
    out = []
    for sig in BROADBAND_SIGNALS:
        if sig not in baseline.model_db:
            continue
        excess = []
        for i, r in enumerate(runs):
            meas = metrics.band_power(f, r.spectrum.psd[sig][: f.size], bands)
            model = metrics.band_power(f, metrics.from_db(baseline.model_db[sig][i]), bands)
            excess.append(float(np.median(metrics.signed_error_db(meas, model))))
        row = {"signal": sig, "excess_db": excess, "speeds_mps": speeds.tolist(), "slope_db_per_mps": None,
               "p_value": None, "grows_with_speed": False}
        if len(set(speeds)) >= 3:
            lr = stats.linregress(speeds, excess)
            p_one = lr.pvalue / 2 if lr.slope > 0 else 1 - lr.pvalue / 2
            row.update(slope_db_per_mps=float(lr.slope), p_value=float(p_one),
                       grows_with_speed=bool(p_one < 0.1 and max(excess) > s.broadband_min_db))
        out.append(row)
    return out


# ------------------------------------------------------------------------------------------
# The diagnosis
# ------------------------------------------------------------------------------------------
@dataclass
class Diagnosis:
    runs: list[dict]
    settings: Settings
    baseline: dict
    ranking: list[CandidateResult]
    peaks: list[dict]
    broadband: list[dict]
    timing: dict
    frequency_hz: np.ndarray = field(repr=False, default=None)
    measured_db: dict = field(repr=False, default_factory=dict)
    baseline_db: dict = field(repr=False, default_factory=dict)
    winner_db: dict = field(repr=False, default_factory=dict)

    @property
    def best(self) -> CandidateResult | None:
        sig = [c for c in self.ranking if c.significant and not c.suspect]
        return sig[0] if sig else None

    # ---------------------------------------------------------------- words
    def sentences(self) -> list[str]:
        out = []
        for p in self.peaks:
            fs = ", ".join(f"{m['f_hz']:.2f} Hz at {m['speed_mps']:g} m/s" for m in p["runs"])
            if p["kind"] == "speed_proportional":
                hit = p.get("matches")
                what = ("no known length" if hit is None else
                        f"the {hit['length']} ({hit['length_m']:.2f} m" + (f", harmonic {hit['harmonic']})"
                                                                         if hit["harmonic"] > 1 else ")"))
                out.append(f"{p['signal']}: peak moving with speed ({fs}): wavelength {p['wavelength_m']:.2f} m, "
                           f"{what}")
            elif p["kind"] == "fixed":
                m, mo = p["measured"], p.get("model")
                model = (f"model {mo['fn_hz']:.2f} Hz, ζ = {mo['zeta']:.2f}" if mo else "no model peak")
                out.append(f"{p['signal']}: resonance ({fs}): measured {m['fn_hz']:.2f} Hz, ζ = {m['zeta']:.2f} "
                           f"(half-power {m['zeta_half_power']:.2f}); {model}")
        for b in self.broadband:
            if b["grows_with_speed"]:
                out.append(f"{b['signal']}: broadband excess over the model grows with speed "
                           f"({b['slope_db_per_mps']:+.1f} dB per m/s, {b['excess_db'][0]:+.1f} dB at "
                           f"{b['speeds_mps'][0]:g} m/s to {b['excess_db'][-1]:+.1f} dB at {b['speeds_mps'][-1]:g} m/s): "
                           f"impulsive inputs are likely")
        rr = self.baseline["run_to_run_db"]
        best = self.best
        if best is None:
            out.append(f"No candidate lowers the error significantly beyond the run-to-run variability "
                       f"({rr:.2f} dB): the missing physics is not among the candidates tried, or there is none.")
        else:
            out.append(f"The model most likely lacks {best.effect} ({_params_text(best)}): it lowers the summary "
                       f"error from {best.error_before_db:.2f} to {best.error_after_db:.2f} dB (held-out runs), "
                       f"on {sum(a < b for a, b in zip(best.after_per_run_db, best.before_per_run_db))} of "
                       f"{len(self.runs)} runs, p = {best.p_value:.3g}, beyond the run-to-run variability of "
                       f"{rr:.2f} dB.")
            others = [c.effect for c in self.ranking if c.significant and c is not best and not c.suspect]
            if others:
                out.append("Also significant, but less: " + ", ".join(others) + ".")
        sus = [c for c in self.ranking if c.suspect and c.significant]
        for c in sus:
            out.append(f"{c.effect} lowers the error too but is suspect: {c.suspect_reason}.")
        return out

    def table(self) -> str:
        lines = [f"diagnosis over {len(self.runs)} runs ("
                 + ", ".join(f"{r['run_id']} {r['speed_mps']:g} m/s" for r in self.runs) + ")",
                 f"summary error: mean log-spectral distance over {self.settings.band_hz[0]:g}–"
                 f"{self.settings.band_hz[1]:g} Hz of {', '.join(self.settings.signals)}; baseline "
                 f"{self.baseline['error_db']:.2f} dB; run-to-run variability {self.baseline['run_to_run_db']:.2f} dB",
                 "", f"{'rank':>4}  {'effect':<28} {'fitted':<36} {'before → after dB':>18} {'p':>7}  verdict"]
        for k, c in enumerate(self.ranking, 1):
            verdict = ("significant" if c.significant else "not significant") + (", SUSPECT" if c.suspect else "") + \
                      (", failed runs" if c.failed else "")
            lines.append(f"{k:>4}  {c.effect:<28} {_params_text(c):<36} "
                         f"{c.error_before_db:7.2f} → {c.error_after_db:6.2f}   {c.p_value:7.3g}  {verdict}")
        lines += ["", "diagnosis:"] + [f"  {s}" for s in self.sentences()]
        t = self.timing
        lines += ["", f"time: {t['total_s']:.1f} s ({t['n_simulations']} simulations, {t['simulation_s']:.1f} s; "
                      f"spectra {t['spectra_s']:.1f} s; processing {t['processing_s']:.1f} s)"]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()

    # ---------------------------------------------------------------- JSON
    def to_json(self) -> dict:
        from drillrig.comparison.compare import _plain

        return _plain({
            "schema": JSON_SCHEMA, "version": JSON_VERSION, "runs": self.runs, "settings": asdict(self.settings),
            "baseline": self.baseline,
            "ranking": [c.to_json() for c in self.ranking],
            "best": None if self.best is None else self.best.effect,
            "peaks": self.peaks, "broadband": self.broadband, "diagnosis": self.sentences(), "timing": self.timing,
            "spectra": {"frequency_hz": self.frequency_hz, "measured_db": self.measured_db,
                        "baseline_db": self.baseline_db, "winner_db": self.winner_db},
        })

    def write_json(self, path: str | os.PathLike) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_json(), indent=1, allow_nan=False, ensure_ascii=False))
        return path

    def write_report(self, directory: str | os.PathLike) -> Path:
        from drillrig.comparison.report_diagnose import write_report

        return write_report(self, directory)


def _params_text(c: CandidateResult) -> str:
    if not c.main_parameter:
        return "(no parameters)"
    v = c.params[c.main_parameter]
    return f"{c.main_parameter} = {v:.3g} {c.units}".strip()


def default_candidates(model_effects=()) -> list[str]:
    """Every registered effect that is not a baseline switch nor already in the model: the
    built-in candidates and any installed plug-in."""
    from drillrig.simulation import EFFECTS
    from drillrig.simulation.effects import SWITCHES

    have = {n for n, _ in model_effects}
    return [n for n in EFFECTS.names() if n not in SWITCHES and n not in have]


def diagnose(runs: Sequence[str | os.PathLike | MeasuredRun], candidates: Sequence[str] | None = None, *,
             model_effects: Sequence[tuple[str, dict]] = (), settings: Settings | None = None,
             **overrides) -> Diagnosis:
    """Diagnose what the model lacks from measured ``runs`` (paths or :class:`MeasuredRun`).

    ``candidates``: effect names (registered, or ``module:Class``); default
    :func:`default_candidates`.  ``model_effects``: ``(name, params)`` already in the model
    (kept on in every simulation, never a candidate).  ``overrides`` set :class:`Settings` fields.
    """
    t_start = time.perf_counter()
    s = replace(settings or Settings(), **overrides)
    s = replace(s, seeds=tuple(int(x) for x in s.seeds), signals=tuple(s.signals))
    loaded = [r if isinstance(r, MeasuredRun) else load_run(r) for r in runs]
    if not loaded:
        raise DrillrigError("diagnose needs at least one run")
    loaded.sort(key=lambda r: r.speed_mps)
    missing = [(r.run_id, sig) for r in loaded for sig in s.signals if sig not in r.spectrum.psd]
    if missing:
        raise DrillrigError(f"diagnose: signals missing from the measured spectra: {missing}")
    t_loaded = time.perf_counter()
    cands = list(candidates) if candidates is not None else default_candidates(model_effects)
    in_model = {n for n, _ in model_effects}
    cands = [c for c in cands if c not in in_model]
    ev = Evaluator(loaded, s, model_effects)
    base = ev([])
    if base.failed:
        raise DrillrigError(f"the baseline model fails on these conditions: {base.failed}")
    seed_sd = (float(np.sqrt(np.mean(np.var(base.member_error_db, axis=1, ddof=1))))
               if len(s.seeds) > 1 else 0.0)
    sigma_rr = max(s.run_to_run_db, seed_sd)
    results, per_candidate = [], {}
    for name in cands:
        t0, n0 = time.perf_counter(), ev.n_simulations
        r = fit_candidate(ev, name, base, sigma_rr)
        per_candidate[name] = {"wall_s": time.perf_counter() - t0, "n_simulations": ev.n_simulations - n0,
                               "n_evaluations": len(r.evaluations)}
        log.info("%s: %.2f -> %.2f dB (%.1f s)", name, r.error_before_db, r.error_after_db, per_candidate[name]["wall_s"])
        results.append(r)
    results.sort(key=lambda c: (not np.isfinite(c.error_after_db), c.error_after_db))
    f = ev.f
    winner = next((c for c in results if c.significant and not c.suspect), results[0] if results else None)
    winner_db = {}
    if winner is not None:
        w = ev([(winner.effect, {winner.main_parameter: winner.params[winner.main_parameter]})]
               if winner.main_parameter else [(winner.effect, {})])
        winner_db = {"effect": winner.effect, **{sig: v for sig, v in w.model_db.items()}}
    diag = Diagnosis(
        runs=[{"run_id": r.run_id, "path": r.path, "speed_mps": r.speed_mps, "pressure_kpa": r.pressure_kpa,
               "depth_mm": r.depth_mm, "window_s": list(r.window_s)} for r in loaded],
        settings=s,
        baseline={"effects": [list(e) for e in model_effects], "error_db": float(base.error_db.mean()),
                  "error_per_run_db": base.error_db.tolist(),
                  "signal_error_db": {sig: base.signal_error_db[:, j].tolist() for j, sig in enumerate(s.signals)},
                  "seed_spread_db": seed_sd, "run_to_run_db": sigma_rr},
        ranking=results, peaks=_peaks(loaded, base, s), broadband=_broadband(loaded, base, s),
        timing={}, frequency_hz=f, measured_db=ev.measured_db, baseline_db=base.model_db, winner_db=winner_db)
    total = time.perf_counter() - t_start
    diag.timing = {"total_s": total, "processing_s": t_loaded - t_start, "n_simulations": ev.n_simulations,
                   "n_evaluations": len(ev.cache), "simulation_s": ev.simulation_wall_s, "spectra_s": ev.spectra_wall_s,
                   "n_jobs": s.n_jobs, "per_candidate": per_candidate}
    return diag
