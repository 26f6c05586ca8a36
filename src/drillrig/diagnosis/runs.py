"""Which physics does the model lack?  ``diagnose(runs) -> Diagnosis`` (issue 9).

Over measured runs (any mix of speeds, pressures and depths), with the runs as the units of
:class:`~drillrig.comparison.targets.SpectralTarget` (Fisher's z of the measured over the model's log-PSDs, null data
simulated at fresh seeds, the summary error a log-spectral distance in dB):

1. **Calibrate the baseline** (:mod:`drillrig.comparison.calibrate`): the uncertain parameters marked with a prior are
   fitted to all runs jointly (or a calibration is given), so a baseline misfit is not mistaken for
   a missing effect.  The ground-speed factor the known-length lines give is used first when the
   model at that speed fits the runs better.
2. **The candidates, their significance and the stepwise selection**: the diagnosis engine,
   :mod:`.selection` (the same for ``diagnose --reference``): each candidate on a grid with the
   baseline refitted through its Jacobian, a held-out statistic whose family-wise false-positive
   rate is measured on null data, the winner confirmed by the model recalibrated with it, and
   backward rounds that drop an effect a later one explains.
3. **Peaks across speeds and broadband excess** (:mod:`drillrig.comparison.peaks_tracking`): measured peaks followed
   from run to run (wavelength ``v/f`` or a fixed resonance, matched against machine lengths as
   hints) and the broadband excess over the calibrated model regressed on speed; what the final
   model leaves unexplained (:mod:`drillrig.comparison.residual`), with the input size that would make
   its largest lines, and the lines the residual against the baseline *before* calibration shows that
   the calibration took in by moving a resonance onto them (:mod:`drillrig.comparison.lines`).

Model runs last as long as each run's steady window, capped at ``max_duration_s``, in every step
alike: the calibration, the candidates' grids and the recalibrations are one fitting problem on one
set of model runs, so a candidate is always tested against a baseline fitted on the model runs it is
tested on (a given calibration made on other model runs is refitted from its values,
:func:`drillrig.comparison.calibrate.given_calibration`).  The null data last as long as the measured window, so they
have its Welch dof.  Each simulation is reduced in the worker to the Welch PSDs of the summary
signals with the measured spectrum's settings.
"""
from __future__ import annotations

import logging
import os
import time
import warnings
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

import numpy as np
from scipy import stats

from drillrig.comparison import metrics, peaks_tracking
from drillrig.comparison.calibrate import Calibration, FitOptions, fit, given_calibration
from drillrig.comparison.model_pool import Failure, ModelPool
from drillrig.comparison.result import Result, plain
from drillrig.comparison.settings import MODEL_DURATION_CAP_S, SUMMARY_SIGNALS, AnalysisSettings
from drillrig.comparison.targets import MeasuredRun, SpectralTarget
from drillrig.comparison.words import ground_speed_text
from drillrig.diagnosis.plan import Plan, open_questions, plan_next_runs
from drillrig.diagnosis.selection import (
    CandidateResult,
    DiagnosisProblem,
    Round,
    SelectionSettings,
    calibration_json,
    default_candidates,
    dropped_effects,
    mc_error,
    select_effects,
    selected_candidates,
    value_text,
)
from drillrig.utils.errors import DrillrigError
from drillrig.utils.validate import as_names, as_seeds

log = logging.getLogger(__name__)

JSON_SCHEMA = "drillrig.diagnosis"
JSON_VERSION = 2
PEAK_SIGNALS = ("ru_accel_z", "sf_accel_z", "boom_accel_z", "pw_force")
BROADBAND_SIGNALS = ("ru_accel_z", "pw_force")
DB = 10.0 / np.log(10.0)
_DEPRECATED = {"n_jobs": "workers", "band_hz": "band_of_interest_hz"}


@dataclass(frozen=True)
class Settings(AnalysisSettings, SelectionSettings):
    """The knobs of a diagnosis (all recorded in its JSON): the engine's (:class:`.selection.SelectionSettings`)
    and the runs'."""

    signals: tuple[str, ...] = SUMMARY_SIGNALS
    max_duration_s: float = MODEL_DURATION_CAP_S           # every model run's cap (settings: why)
    calibrate_params: tuple[str, ...] | None = None   # None: every parameter with a prior
    ground_speed: bool = True             # estimate each run's ground-speed factor and use those that differ from 1
    ground_speed_prior_sd: float = 0.075  # the set speed believed within about ±15 % (2 sd) of the true one
    estimate_inputs: int = 4              # size the largest unexplained lines through the model (0: none)
    workers: int | None = None
    peak_prominence_db: float = 6.0
    wavelength_tolerance: float = 0.1
    length_tolerance: float = 0.12
    broadband_min_db: float = 3.0
    null_route: str = "measurement"       # a raw run's null data through its instrument, or "model" (cheaper, narrower)
    plan_runs: int = 0                    # propose the next run (1) and a second beside it (2): diagnosis.plan; 0: none


def make_settings(settings: Settings | None = None, **overrides) -> Settings:
    """``settings`` with ``overrides``; the old names ``n_jobs`` and ``band_hz`` still work (with a warning)."""
    for old, new in _DEPRECATED.items():
        if old in overrides:
            warnings.warn(f"diagnose: {old!r} is deprecated, use {new!r}", DeprecationWarning, stacklevel=3)
            overrides[new] = overrides.pop(old)
    known = {f.name for f in fields(Settings)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise DrillrigError(f"diagnose: unknown setting(s) {unknown}; known: {sorted(known)}")
    s = replace(settings or Settings(), **overrides)
    cp = as_names(s.calibrate_params, "diagnose: calibrate_params", DrillrigError)
    return replace(s, seeds=as_seeds(s.seeds, "diagnose: seeds", DrillrigError),
                   signals=tuple(as_names(s.signals, "diagnose: signals", DrillrigError)),
                   calibrate_params=None if cp is None else tuple(cp),
                   band_of_interest_hz=tuple(map(float, s.band_of_interest_hz)))


def _power_sentences(r0: Round, selected: list[CandidateResult]) -> list[str]:
    """What "not significant" means on these runs: the strength each candidate is found from half the
    time, and the candidates these runs cannot show at any strength of their range."""
    measured = [c for c in r0.ranking if c.power is not None and all(c is not x for x in selected)]
    if not measured:
        return []
    n = measured[0].power["replicates"]
    found = [f"{c.effect} from {' or '.join(value_text(c.main_parameter, v, c.units) for v in c.power['half'])}"
             for c in measured if c.detectable and c.main_parameter]
    never = [c.effect for c in measured if not c.detectable]
    out = []
    if found:
        out.append(f"On these runs the test finds, half of the time (power from {n} null data sets with the "
                   f"effect added): {'; '.join(found)}.")
    if never:
        one = len(never) == 1
        out.append(f"These runs cannot show {', '.join(never)} at any strength of {'its' if one else 'their'} range "
                   f"(found less than half the time even at its end): the baseline refit absorbs "
                   f"{'it' if one else 'them'} or the signature is too weak here; runs at other depths, pressures "
                   f"or speeds, or longer runs, would.")
    return out


def bias_corrected(spread: dict | None) -> dict | None:
    """The bootstrap's bias-corrected strength when the refits of data re-simulated at the fit û read it
    off: their median m differs from û by more than 10 % and by more than twice its own standard
    error (1.25 sd/√n).  For a bias proportional to the strength (Efron & Tibshirani 1993, ch. 10),
    the data's strength is û²/m; its sd is the refits' relative spread at that strength, sd·û²/m²,
    with the median's error carried through.  ``None``: no bias to speak of (or no spread)."""
    if not spread:
        return None
    u, m, sd, n = spread.get("simulated_at", np.nan), spread["median"], spread["sd"], spread["replicates"]
    if not (np.isfinite(u) and u != 0 and m != 0 and n > 1):
        return None
    se_median = 1.2533 * sd / np.sqrt(n)
    if abs(m / u - 1) <= 0.1 or abs(m - u) <= 2 * se_median:
        return None
    value = u * u / m
    return {"value": float(value), "uncertainty": float(np.hypot(sd * value / m, value * se_median / m)),
            "fitted": float(u), "refit_median": float(m), "reads_off_pct": float(100 * (m / u - 1))}


def _interval_text(c: CandidateResult) -> str:
    """``; the round's own fit 0.5, 90 % interval 0.21 .. 0.94 clumps/m …`` (effect_test.strength_interval)."""
    iv = c.strength_interval
    if not iv or not np.isfinite(iv["low"]):
        return ""
    low = f"{iv['low']:.3g}" + (" or less" if iv["low_open"] else "")
    high = f"{iv['high']:.3g}" + (" or more" if iv["high_open"] else "")
    # the interval is of the round's linearised fit, which can differ from the jointly fitted value stated
    return (f"; the round's own fit {iv['fitted']:.3g}, {100 * iv['level']:.0f} % interval {low} .. {high} "
            f"{c.units}".rstrip() + f" (that fit inverted over {iv['replicates']} data sets the model made at "
            f"each strength near it, reduced as the runs were, so its bias is included)")


def _strength_sentence(c: CandidateResult) -> str:
    """What re-simulating the runs at the winner's fit says of its strength: the spread the stated
    uncertainty takes when larger, and a bias of the fit when the refits' median is off."""
    sp, main = c.strength_spread, c.main_parameter or "its strength"
    at = sp.get("simulated_at", float("nan"))
    text = (f"Re-simulated {sp['replicates']} times at the final model ({main} = {at:.3g}; fresh terrain and a fresh "
            f"realisation of {c.effect}), the first-round fit spreads by ± {sp['sd']:.2g} (sd)")
    bc = bias_corrected(sp)
    if bc is not None:
        text += (f" around a median of {sp['median']:.3g}: on runs like these the fit reads {c.effect} about "
                 f"{bc['reads_off_pct']:+.0f} % off, so the strength stated is the fit corrected for that "
                 f"({bc['value']:.3g} ± {bc['uncertainty']:.2g}); the model simulates the fit itself, which its "
                 f"own seeds need")
    return text + "."


def _push_check_sentence(c: CandidateResult) -> str:
    """What the joint calibration said of a candidate whose linear refit reached a prior bound."""
    where = ", ".join(f"{k} at z = {z:+.2f}" for k, z in c.push_check["calibrated_z"].items())
    if c.push_check["inside"]:
        return (f"{c.effect}'s linear baseline refit reached the bound of a prior range; recalibrated jointly "
                f"with {c.effect}, the model keeps it inside ({where}; the bound is ±2), so the push was the "
                f"refit's first-order approximation and {c.effect} is taken.")
    return (f"{c.effect} was recalibrated jointly with the baseline to check its push: {where} (the bound is ±2), "
            f"so it stays suspect.")


def _relief_sentences(r0: Round, selected: list[CandidateResult]) -> list[str]:
    """For each baseline parameter the calibration left at a bound of its prior range, the candidates
    whose fit takes it back inside (best first): the effect it may stand in for.  A lead to test, not
    a finding — the baseline can make much of such an effect itself, which is why it is not found."""
    out = []
    chosen = {x.effect for x in selected}
    shown = [c for c in r0.ranking if c.relieves and c.effect not in chosen]
    taken = [c for c in r0.ranking if c.relieves and c.effect in chosen]
    for key in dict.fromkeys(k for c in taken + shown for k in c.relieves):
        who = [f"{c.effect} ({_params_text(c)}; statistic {c.gain:.1f}, p = {c.p_value:.2g})"
               for c in shown if key in c.relieves]
        by_selected = [c.effect for c in taken if key in c.relieves]
        if by_selected:    # the effect found explains the parameter at its bound: not a lead to another
            out.append(f"The calibration put {key} at the bound of its prior range; with {', '.join(by_selected)} "
                       f"in the model it comes back inside" + (f" ({'; '.join(who)} would take it back too)"
                                                              if who else "") + ".")
            continue
        out.append(f"The calibration put {key} at the bound of its prior range, and {'; '.join(who)} "
                   f"{'takes' if len(who) == 1 else 'take'} it back inside: {key} may be standing in for "
                   f"{'that effect' if len(who) == 1 else 'one of them'}. Runs that move the two apart (other "
                   f"depths, pressures or speeds) would tell.")
    return out


# ------------------------------------------------------------------------------------------
# The diagnosis
# ------------------------------------------------------------------------------------------
@dataclass
class Diagnosis(Result):
    """What :func:`diagnose` found: the candidates ranked round by round (``ranking``,
    ``selected``), what remains unexplained, the ground-speed factor; ``table()``, ``to_json()``, ``write_report()``."""

    runs: list[dict]
    settings: Settings
    rounds: list[Round]
    peaks: list[dict]
    broadband: list[dict]
    timing: dict
    frequency_hz: np.ndarray = field(repr=False, default=None)
    measured_db: dict = field(repr=False, default_factory=dict)
    baseline_db: dict = field(repr=False, default_factory=dict)
    winner_db: dict = field(repr=False, default_factory=dict)
    ground_speed_factor: dict | None = None
    unexplained: list[dict] = field(default_factory=list)
    final: Calibration | None = None        # the last calibration: baseline and every selected effect fitted
    plan: Plan | None = None                # the next run(s), with plan_runs (diagnosis.plan)

    # ---------------------------------------------------------------- shortcuts
    @property
    def ranking(self) -> list[CandidateResult]:
        """The candidates on the calibrated baseline (the first round), best first."""
        return self.rounds[0].ranking

    @property
    def calibration(self) -> Calibration:
        return self.rounds[0].calibration

    @property
    def dropped(self) -> list[str]:
        """The effects a backward round took out again: not significant once a later one was in."""
        return dropped_effects(self.rounds)

    @property
    def selected(self) -> list[CandidateResult]:
        """The effects of the final model, in the order forward selection added them (as fitted in their round)."""
        return selected_candidates(self.rounds)

    @property
    def selected_effects(self) -> list[dict]:
        """The selected effects as in the final model: parameters fitted jointly with the baseline and
        with each other (the main parameter's uncertainty from the final calibration)."""
        from drillrig.simulation import get_effect

        if self.final is None:
            return []
        on = {n: get_effect(n).resolve(p) for n, p in self.final.effects}
        unc = self.final.uncertainty
        out = []
        for c in self.selected:
            key = f"effect:{c.effect}.{c.main_parameter}"
            spread = (c.strength_spread or {}).get("sd")
            stated = [u for u in (unc.get(key), spread) if u is not None and np.isfinite(u)]
            out.append({"effect": c.effect, "params": on.get(c.effect, c.params),
                        "main_parameter": c.main_parameter, "uncertainty": max(stated) if stated else None,
                        "uncertainty_calibration": unc.get(key), "uncertainty_resimulated": spread,
                        "bias_corrected": bias_corrected(c.strength_spread), "interval": c.strength_interval})
        return out

    def speed_factor_of(self, run: str | os.PathLike) -> float | None:
        """The ground-speed factor the model ran ``run`` (its path or run id) at, when diagnose used one
        for it (None: its set speed)."""
        g = self.ground_speed_factor or {}
        if not g.get("used"):
            return None
        for r, k in zip(self.runs, g.get("factors") or [g["value"]] * len(self.runs)):
            same = r.get("run_id") == str(run) or (r.get("path") and Path(r["path"]).resolve() == Path(run).resolve())
            if same:
                return float(k) if k != 1.0 else None
        return None

    @property
    def best(self) -> CandidateResult | None:
        """The effect the first round took (None: none)."""
        return self.rounds[0].winner

    @property
    def baseline(self) -> dict:
        r = self.rounds[0]
        before = r.ranking[0].before_per_run_db if r.ranking else []
        return {"effects": [list(e) for e in r.model_effects], "error_db": float(np.mean(before)) if before else None,
                "error_per_run_db": before, "run_to_run_db": self.settings.run_to_run_db,
                "threshold": r.threshold}

    # ---------------------------------------------------------------- words
    def sentences(self) -> list[str]:
        out = []
        speeds = sorted({r["speed_mps"] for r in self.runs})
        if len(self.runs) == 1:
            out.append("One run: the gain is in-sample (there is no other run to hold out); the threshold comes from "
                       "the same statistic on the null data, so its false-positive rate holds, but a flexible effect "
                       "is not discounted for fitting this run's noise. Diagnose runs at several speeds.")
        if len(speeds) == 1:
            out.append(f"Every run is at {speeds[0]:g} m/s: a line that moves with speed cannot be told from one at a "
                       f"fixed frequency; runs at other speeds would tell.")
        for p in self.peaks:
            fs = ", ".join(f"{m['f_hz']:.2f} Hz at {m['speed_mps']:g} m/s" for m in p["runs"])
            if p["kind"] == "speed_proportional":
                hit = p.get("matches")
                what = ("no known length" if hit is None else
                        f"as long as the {hit['length']} ({hit['length_m']:.2f} m" +
                        (f", harmonic {hit['harmonic']})" if hit["harmonic"] > 1 else ")")
                        + " — a hint, not an explanation")
                moving = "peak moving with speed" if len(speeds) > 1 else "peak (fixed or moving with speed)"
                out.append(f"{p['signal']}: {moving} ({fs}): wavelength {p['wavelength_m']:.2f} m, {what}")
            elif p["kind"] == "fixed":
                m, mo = p["measured"], p.get("model")
                model = (f"model {mo['fn_hz']:.2f} Hz, ζ = {mo['zeta']:.2f}" if mo else "no model peak")
                out.append(f"{p['signal']}: resonance ({fs}): measured {m['fn_hz']:.2f} Hz, ζ = {m['zeta']:.2f} "
                           f"(half-power {m['zeta_half_power']:.2f}); {model}")
        for b in self.broadband:
            if b["grows_with_speed"]:
                out.append(f"{b['signal']}: broadband excess over the calibrated model grows with speed "
                           f"({b['slope_db_per_mps']:+.1f} dB per m/s, {b['excess_db'][0]:+.1f} dB at "
                           f"{b['speeds_mps'][0]:g} m/s to {b['excess_db'][-1]:+.1f} dB at "
                           f"{b['speeds_mps'][-1]:g} m/s)")
        r0 = self.rounds[0]
        level = f"{100 * self.settings.alpha:g} % false-positive rate, {r0.n_null} null replicates"
        if not self.selected:
            out.append(f"No candidate improves the held-out likelihood beyond what chance gives ({level}): the "
                       f"missing physics is not among the candidates tried, or there is none.")
        final = {e["effect"]: e for e in self.selected_effects}
        for r in self.rounds:
            if r.kind != "backward":
                continue
            c = next(c for c in r.ranking if c.effect == r.tested)
            others = ", ".join(n for n, _ in r.model_effects) or "the baseline"
            if r.keeps:
                out.append(f"{c.effect} is still needed with {others} in the model: held-out gain {c.gain:.1f} "
                           f"(threshold {r.threshold:.1f}).")
            else:
                why = (f"its held-out gain there, {c.gain:.1f}, is short of the threshold {r.threshold:.1f}"
                       if not c.significant else f"it is suspect there ({c.suspect_reason})")
                out.append(f"With {others} in the model, {c.effect} is no longer needed: {why}. It was taken first "
                           f"because these runs did not tell it from {others}; it is dropped.")
        chosen = {c.effect for c in self.selected}
        forward = [(r, r.winner) for r in self.rounds if r.kind == "forward" and r.winner is not None]
        for k, (r, c) in enumerate((r, c) for r, c in forward if c.effect in chosen):
            lead = "The model most likely lacks" if k == 0 else "On top of that, it lacks"
            e = final.get(c.effect)
            bc = (e or {}).get("bias_corrected")
            if e is None or not c.main_parameter:
                fitted = _params_text(c)
            elif bc is not None:    # the strength the runs have, not the one the model's seeds need
                fitted = (f"{c.main_parameter} ≈ {bc['value']:.3g} ± {bc['uncertainty']:.2g} {c.units}".rstrip()
                          + f", the fit with the baseline ({bc['fitted']:.3g}) corrected for its bias")
            else:
                fitted = (value_text(c.main_parameter, e["params"][c.main_parameter], c.units)
                          + (f" ± {e['uncertainty']:.2g}" if e.get("uncertainty") is not None else "")
                          + ", fitted with the baseline")
            fitted += _interval_text(c)
            v = c.verified or {}
            simulated = "" if "error_per_run_db" not in v else (
                f"; simulated at the fit (the model, not the linear refit) {v['error_db']:.2f} dB, lower on "
                f"{sum(a < b for a, b in zip(v['error_per_run_db'], c.before_per_run_db))} of {len(self.runs)}")
            confirmed = "" if not c.confirmed else (
                f" The model recalibrated with it confirms the gain: its deviance and prior fall by "
                f"{c.gain_simulated:.1f} ({c.gain_simulated / max(c.dispersion, 1.0):.1f} after φ).")
            out.append(f"{lead} {c.effect} ({fitted}): held-out gain {c.gain:.1f} (threshold "
                       f"{r.threshold:.1f}, p = {c.p_value:.3g}); summary error {c.error_before_db:.2f} → "
                       f"{c.error_after_db:.2f} dB (held out), lower on "
                       f"{sum(a < b for a, b in zip(c.after_per_run_db, c.before_per_run_db))} of "
                       f"{len(self.runs)} runs{simulated}.{confirmed}")
            if r.not_told_apart:
                out.append(f"These runs do not tell {c.effect} apart from {', '.join(r.not_told_apart)}: "
                           f"{'its gain falls' if len(r.not_told_apart) == 1 else 'their gains fall'} short of "
                           f"{c.effect}'s by less than the threshold, which chance alone reaches; runs at "
                           f"other depths, pressures or speeds, or other signals, would separate them.")
        for r in self.rounds:
            for c in r.ranking:
                if c.confirmed is False:
                    out.append(f"{c.effect} was significant on the emulated fit (gain {c.gain:.1f}), but the model "
                               f"recalibrated with it gains only {c.gain_simulated / max(c.dispersion, 1.0):.1f} after "
                               f"φ against the threshold {r.threshold:.1f}: the interpolated gain was not the model's, "
                               f"so it was not taken.")
        for c in r0.ranking:
            if c.significant and c.suspect:
                out.append(f"{c.effect} improves the fit too but is suspect: {c.suspect_reason}.")
        out += [_push_check_sentence(c) for r in self.rounds for c in r.ranking if c.push_check]
        out += [_strength_sentence(c) for c in self.selected if c.strength_spread]
        out += _relief_sentences(r0, self.selected)
        out += _power_sentences(r0, self.selected)
        # a line the calibration took in is a finding about the calibration, not only a residual
        out += [u["text"] for u in self.unexplained if u.get("swallowed_by_calibration")]
        return out

    def table(self) -> str:
        cal = self.calibration
        lines = [f"diagnosis over {len(self.runs)} runs (" + ", ".join(
                     f"{r['run_id']} {r['speed_mps']:g} m/s" for r in self.runs) + ")",
                 f"calibrated baseline: {len(cal.keys)} parameters, χ² {cal.chi2_start:.0f} → {cal.chi2:.0f} over "
                 f"{cal.n_residuals} bins (reduced {cal.reduced_chi2:.2f})"
                 + "".join(f"\n  ! {w}" for w in cal.warnings)]
        if self.ground_speed_factor:
            lines.append(ground_speed_text(self.ground_speed_factor))
        for k, r in enumerate(self.rounds):
            added = r.model_effects[len(self.rounds[0].model_effects):]
            head = "candidates on the calibrated baseline" if k == 0 else \
                f"round {k + 1}: on top of {', '.join(e[0] for e in added)}"
            held = "leave-one-run-out" if len(self.runs) > 1 else "in-sample: one run, nothing to hold out"
            lines += ["", f"{head}: held-out gain (2 × log-likelihood, {held}, ÷ the dispersion φ the "
                          f"fit leaves) against the threshold "
                          f"{r.threshold:.1f} ({100 * r.alpha:g} % false-positive rate over the family, from "
                          f"{r.n_null} null replicates ± {100 * mc_error(r.alpha, r.n_null):.1f} %)",
                      f"baseline deviance {r.objective:.0f}; a right model leaves about {r.null_objective:.0f}",
                      f"{'rank':>4}  {'effect':<28} {'fitted':<36} {'gain':>8} {'φ':>5} {'p':>7} {'explains':>8} "
                      f"{'before → after dB (held out)':>28}  verdict"]
            for i, c in enumerate(r.ranking, 1):
                verdict = ("significant" if c.significant else "not significant") + (", SUSPECT" if c.suspect else "") \
                    + {True: ", confirmed", False: ", NOT CONFIRMED by the model", None: ""}[c.confirmed]
                gain = f"{c.gain:8.1f}" if np.isfinite(c.gain) else f"{'-':>8}"
                lines.append(f"{i:>4}  {c.effect:<28} {_params_text(c):<36} {gain} {c.dispersion:5.2f} "
                             f"{c.p_value:7.3g} {_share_text(c.explained)} {c.error_before_db:7.2f} → "
                             f"{c.error_after_db:6.2f}   {verdict}")
            fails = [(c, f) for c in r.ranking for f in c.failures]
            if fails:
                lines += ["", "failed model runs:"] + [f"  {c.effect} at {f['value_text']}: {f['message']}"
                                                       for c, f in fails]
        lines += ["", "diagnosis:"] + [f"  {x}" for x in self.sentences()]
        if self.unexplained:
            lines += ["", "unexplained by the model:"] + [f"  {u.get('text', u)}" for u in self.unexplained]
        if self.plan_sentences:
            lines += ["", "next run:"] + [f"  {x}" for x in self.plan_sentences]
        t = self.timing
        lines += ["", f"time: {t['total_s']:.1f} s ({t['n_simulations']} simulations on {t['workers']} workers; "
                      f"calibration {t['calibration_s']:.1f} s, recalibration with the effects taken "
                      f"{t.get('recalibration_s', 0.0):.1f} s, candidates {t['candidates_s']:.1f} s, "
                      f"null {t['null_s']:.1f} s, the winners' strengths {t.get('strength_s', 0.0):.1f} s, "
                      f"plan {t.get('plan_s', 0.0):.1f} s, unexplained and input sizes "
                      f"{t.get('unexplained_s', 0.0):.1f} s)"]
        return "\n".join(lines)

    @property
    def plan_sentences(self) -> list[str]:
        """The plan's words; without one, what ``--plan`` would answer (nothing when nothing is open)."""
        if self.plan is not None:
            return self.plan.sentences()
        open_ = open_questions(self.rounds, [c.effect for c in self.selected])
        if not open_:
            return []
        return [f"To {'; to '.join(q.text() for q in open_)}: `diagnose … --plan` (plan_runs=2 in Python) proposes "
                f"the run that would, with its expected power."]

    # ---------------------------------------------------------------- JSON
    def to_json(self) -> dict:
        return plain({
            "schema": JSON_SCHEMA, "version": JSON_VERSION, "runs": self.runs, "settings": asdict(self.settings),
            "calibration": calibration_json(self.calibration),
            "ground_speed_factor": self.ground_speed_factor,
            "baseline": self.baseline,
            "ranking": [c.to_json() for c in self.ranking],
            "best": None if self.best is None else self.best.effect,
            "not_told_apart": self.rounds[0].not_told_apart if self.rounds else [],
            "selected": self.selected_effects,
            "final_calibration": None if self.final is None else calibration_json(self.final),
            "rounds": [r.to_json() for r in self.rounds],
            "unexplained": self.unexplained,
            "plan": None if self.plan is None else self.plan.to_json(), "next_run": self.plan_sentences,
            "peaks": self.peaks, "broadband": self.broadband, "diagnosis": self.sentences(), "timing": self.timing,
            "spectra": {"frequency_hz": self.frequency_hz, "measured_db": self.measured_db,
                        "baseline_db": self.baseline_db, "winner_db": self.winner_db},
        })

    def write_report(self, directory: str | os.PathLike) -> Path:
        from drillrig.diagnosis.report import write_report

        return write_report(self, directory)


def _share_text(share: float) -> str:
    """``explains`` as the table shows it: a percentage, or "—" when there was no excess to explain."""
    return f"{100 * share:7.0f}%" if np.isfinite(share) else f"{'—':>8}"


def _params_text(c: CandidateResult) -> str:
    if not c.main_parameter:
        return "(no parameters)"
    return value_text(c.main_parameter, c.params[c.main_parameter], c.units)


# ------------------------------------------------------------------------------------------
# Peaks and broadband trend (on the calibrated model)
# ------------------------------------------------------------------------------------------
def known_lengths_m(params=None) -> dict[str, float]:
    """Machine and field lengths a spatial input could have (m), from the simulator's parameter set."""
    from drillrig.simulation.parameters import MACHINE_LENGTH_LABELS, machine_lengths_m

    return {MACHINE_LENGTH_LABELS[k]: v for k, v in machine_lengths_m(params).items()}


def _peaks(runs, f, model_db: dict, s: Settings, lengths) -> list[dict]:
    speeds = [r.speed_mps for r in runs]
    out = []
    for sig in PEAK_SIGNALS:
        if not all(sig in r.spectrum.psd for r in runs):
            continue
        per_run = []
        ff = runs[0].spectrum.frequency_hz
        for r in runs:
            db = metrics.to_db(r.spectrum.psd[sig][: ff.size])
            per_run.append(peaks_tracking.refine_peak_frequencies(
                ff, db, metrics.find_psd_peaks(ff, db, s.peak_prominence_db, s.band_of_interest_hz)))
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
                    meas.append(peaks_tracking.fit_resonance(ff, spec.psd[sig][: ff.size], fr, spec.resolution_hz,
                                                             spec.window))
                    if sig in model_db:
                        mdb = model_db[sig][i]
                        near = np.flatnonzero(np.abs(f - fr) <= max(0.5, 0.1 * fr))
                        if near.size:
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
            "zeta_half_power": float(np.median([r.zeta_half_power for r in res])),
            "n_fits_ok": sum(r.fit_ok for r in res)}


def _broadband(runs, f, measured_db: dict, model_db: dict, s: Settings) -> list[dict]:
    bands = metrics.band_edges(s.band_of_interest_hz, 1.0)
    speeds = np.array([r.speed_mps for r in runs])
    out = []
    for sig in BROADBAND_SIGNALS:
        if sig not in model_db:
            continue
        excess = []
        for i in range(len(runs)):
            meas = metrics.band_power(f, metrics.from_db(measured_db[sig][i]), bands)
            model = metrics.band_power(f, metrics.from_db(model_db[sig][i]), bands)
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
# The machinery
# ------------------------------------------------------------------------------------------
def _to_db_dict(log_x: np.ndarray, signals) -> dict:
    return {sig: DB * log_x[:, j, :] for j, sig in enumerate(signals)}


def _trimmed_spectra(target: SpectralTarget) -> list:
    """The measured spectra from 0 Hz to the band's top (what the evidence functions read)."""
    n = target.frequency_hz_full.size
    return [replace(r.spectrum, frequency_hz=r.spectrum.frequency_hz[:n],
                    psd={sig: r.spectrum.psd[sig][:n] for sig in target.signals}) for r in target.runs]


def estimate_ground_speed(target: SpectralTarget, model_psd_full: np.ndarray, mu: np.ndarray, lengths_m: dict,
                          s: Settings) -> dict | None:
    """Each run's ground-speed factor (true / set speed) from its own known-length lines
    (:func:`drillrig.comparison.ground_speed.estimate_ground_speed_factors`), with the model at the
    set speeds as the lines' references and a Gaussian prior about 1 of sd
    ``s.ground_speed_prior_sd`` (a run whose lines are weak keeps a factor near 1): a tractor's slip
    and its display's error change with speed and load, so one factor for all runs is not assumed. A
    run's factor is used when it differs from 1 by more than twice its uncertainty (the others run
    at their set speed: ``factors``); ``value`` and ``uncertainty`` are the inverse-variance mean
    over the runs, ``used`` whether any run's is."""
    from drillrig.comparison import ground_speed

    sigs = [x for x in ground_speed.DEFAULT_SIGNALS if x in target.signals]
    if not sigs:
        return None
    model_db = _to_db_dict(np.log(np.maximum(model_psd_full, 1e-300)), target.signals)
    try:
        per_run = ground_speed.estimate_ground_speed_factors(
            [r.speed_mps for r in target.runs], _trimmed_spectra(target), lengths_m, model_spectra=model_db,
            model_sigma_db=metrics.db_std(mu), prior_sd=s.ground_speed_prior_sd, signals=sigs,
            band_hz=s.band_of_interest_hz)
    except DrillrigError as e:
        log.info("no ground-speed factor: %s", e)
        return None
    if not any(g.n_used for g in per_run):
        return None
    runs = [{"run_id": r.run_id, "value": float(g.value), "uncertainty": float(g.uncertainty),
             "n_lines": int(g.n_used), "used": bool(g.n_used and g.differs(2.0))} for r, g in zip(target.runs, per_run)]
    w = np.array([g.uncertainty ** -2 for g in per_run])
    value = float(np.sum(w * [g.value for g in per_run]) / np.sum(w))
    return {"value": value, "uncertainty": float(np.sum(w) ** -0.5), "used": any(r["used"] for r in runs),
            "n_lines": sum(r["n_lines"] for r in runs), "prior_sd": s.ground_speed_prior_sd,
            "factors": [r["value"] if r["used"] else 1.0 for r in runs], "per_run": runs}


def check_ground_speed(set_fit, scaled_fit) -> dict:
    """Whether the model run at the ground-speed factor fits the runs better than at the set speeds
    (χ² of the baseline's residuals, :class:`Residuals` or :class:`Failure` each): the factor from the
    known-length lines is used only then, so a line pulled by a resonance the model places
    differently does not move every model run."""
    if isinstance(set_fit, Failure) or isinstance(scaled_fit, Failure):
        return {"used": False, "chi2_set_speeds": None, "chi2_ground_speed": None,
                "rejected": "the model failed at one of the two speeds"}
    a, b = float(set_fit.chi2), float(scaled_fit.chi2)
    out = {"chi2_set_speeds": a, "chi2_ground_speed": b, "used": b < a}
    if b >= a:
        out["rejected"] = (f"the model at that speed fits the runs worse (χ² {b:.0f} against {a:.0f} at the set "
                           f"speeds), so the set speeds are kept")
    return out


def describe_unexplained(target: SpectralTarget, model_psd_full: np.ndarray, mu: np.ndarray, lengths_m: dict,
                         s: Settings, gsf: dict | None, params, effects, workers, before=None) -> list[dict]:
    """What the final model (calibrated, selected effects on) leaves unexplained
    (:mod:`drillrig.comparison.residual`), and the size of the input that would make the largest
    lines (``s.estimate_inputs`` of them: a fixed line's force at the body whose signal shows it,
    :func:`drillrig.comparison.lines.force_point`).  ``before``: ``(model_psd_full, params, effects)`` of
    the baseline before calibration, whose residual gives the lines the calibration took in
    (:func:`drillrig.comparison.lines.swallowed_by_calibration`; sized against it)."""
    from drillrig.comparison import lines, residual

    f = target.frequency_hz_full
    measured_db = _to_db_dict(np.log(np.maximum(target.measured_psd_full, 1e-300)), target.signals)
    s0 = target.runs[0].spectrum

    def describe(psd_full):
        model_db = _to_db_dict(np.log(np.maximum(psd_full, 1e-300)), target.signals)
        return model_db, residual.describe_residual(
            f, measured_db, model_db, None, [r.speed_mps for r in target.runs], lengths_m,
            dof=(target.dof_measured, mu),   # both sides are Welch estimates: Fisher's z, not Gaussian
            signals=target.signals, band_hz=s.band_of_interest_hz, resolution_hz=s0.resolution_hz, window=s0.window,
            ground_speed_factor=gsf["value"] if gsf and gsf["used"] else None)   # the runs' mean factor

    model_db, items = describe(model_psd_full)
    if before is not None:
        before_db, before_items = describe(before[0])
        items = lines.swallowed_by_calibration(f, before_db, model_db, before_items, items)
    found = [u for u in items if u.kind != "broadband"]
    for n, item in enumerate(sorted(found, key=lambda u: -u.excess_db)):
        if n >= s.estimate_inputs:
            item.input_estimate = {"skipped": f"the {s.estimate_inputs} largest lines are sized (estimate_inputs)"
                                   if s.estimate_inputs else "no line is sized (estimate_inputs = 0)"}
            continue
        against_before = item.swallowed_by_calibration and not item.swallowed_by_calibration["seen_after"]
        p, e = (before[1], before[2]) if against_before else (params, effects)
        try:
            residual.estimate_input_size(item, target.conditions(), f, measured_db, params=p, effects=e,
                                         seeds=s.seeds[:1], force_point=lines.force_point(item.signals),
                                         resolution_hz=s0.resolution_hz, overlap=s0.overlap, window=s0.window,
                                         workers=workers)
        except DrillrigError as err:
            item.input_estimate = {"failed": str(err)}
    return [{**item.to_json(), "text": item.sentence()} for item in items]


def diagnose(runs: Sequence[str | os.PathLike | MeasuredRun], candidates: Sequence[str] | None = None, *,
             model_effects: Sequence[tuple[str, dict]] = (), settings: Settings | None = None,
             calibration: Calibration | str | os.PathLike | bool | None = None, parameter_set=None,
             scheduler=None, progress: bool | None = None, pool: ModelPool | None = None,
             **overrides) -> Diagnosis:
    """Diagnose what the model lacks from measured ``runs`` (paths or :class:`MeasuredRun`).

    ``candidates``: effect names (registered, or ``module:Class``); default :func:`default_candidates`.
    ``model_effects``: ``(name, params)`` already in the model (kept on, never a candidate).
    ``calibration``: ``None`` calibrates the baseline here; a :class:`Calibration` or a calibrated
    parameter-set path is used as given; ``False`` keeps the parameter set's values (no baseline refit).
    ``parameter_set``: the base parameter set (path or Parameters) to calibrate.
    ``scheduler``: a Dask scheduler address or client; ``progress``: bars (``None``: on a terminal).
    ``overrides`` set :class:`Settings` fields (``workers``, ``seeds``, ``bootstrap``, ``alpha`` …).

    Parameters
    ----------
    runs : sequence of str, os.PathLike or MeasuredRun
        Measured runs, best at several speeds (what moves with speed is told from what does not).
    candidates : sequence of str, optional
        Effects to test: registered names or ``module:Class``.
    model_effects : sequence of (str, dict)
        Effects already in the model, with their parameters.
    settings : Settings, optional
        The diagnosis' knobs (default ``Settings()``; ``overrides`` replace fields).
    calibration : Calibration, str, os.PathLike, bool or None
        How the baseline is calibrated first (above).
    parameter_set : str, os.PathLike or Parameters, optional
        The base parameter set (default the packaged one).
    scheduler : str or distributed.Client, optional
        Run the simulations on a Dask cluster.
    progress : bool, optional
        Progress bars with an ETA (None: on a terminal).
    pool : ModelPool, optional
        Share the workers of an existing pool.
    **overrides
        Fields of :class:`Settings`.

    Returns
    -------
    Diagnosis
        The candidates ranked by their deviance drop with significance against the calibrated
        baseline's null, the effects selected, what remains unexplained and the ground-speed
        factor; ``to_json()`` and ``write_report()``.
    """
    from drillrig.comparison import lines
    from drillrig.simulation.parameters import Parameters
    from drillrig.simulation.priors import select_priors

    t_start = time.perf_counter()
    s = make_settings(settings, **overrides)
    # the default signals: the target leaves out those a run's processing left out (dead channels), and says so
    target = SpectralTarget(runs, signals=None if s.signals == SUMMARY_SIGNALS else s.signals,
                            band_of_interest_hz=s.band_of_interest_hz, max_duration_s=s.max_duration_s,
                            null_route=s.null_route)
    s = replace(s, signals=target.signals)
    t_loaded = time.perf_counter()
    model_effects = [(n, dict(p)) for n, p in model_effects]
    in_model = {n for n, _ in model_effects}
    candidates = as_names(candidates, "diagnose: candidates", DrillrigError)
    cands = [c for c in (candidates if candidates is not None else default_candidates(model_effects))
             if c not in in_model]
    if isinstance(calibration, Calibration):
        base = calibration.parameter_set()
    elif isinstance(calibration, (str, os.PathLike)):
        base = Parameters.load(calibration)
    else:
        base = parameter_set if isinstance(parameter_set, Parameters) else Parameters.load(parameter_set)
    priors = {} if calibration is False else select_priors(base.priors(), s.calibrate_params,
                                                                "diagnose: calibrate_params (--params)")
    if isinstance(calibration, Calibration):
        priors = {k: priors[k] for k in calibration.keys if k in priors}
    own = pool is None
    pool = pool or ModelPool(workers=s.workers, scheduler=scheduler, progress=progress)
    from drillrig.simulation.parameters import machine_lengths_m

    lengths = machine_lengths_m(base)
    try:
        problem = DiagnosisProblem(target, base, priors, s, pool, model_effects)
        mu = target.model_dof(len(s.seeds))
        gsf = None
        if s.ground_speed:
            fp = problem.problem
            z_set = np.clip([priors[k].to_z(base[k]) for k in fp.keys], -2.0, 2.0)
            (start,) = fp.summaries([fp.point(z_set)], desc="model")
            if not isinstance(start, Failure):
                gsf = estimate_ground_speed(target, target.ensemble_mean(start, band=False), mu, lengths, s)
            if gsf is not None and gsf["used"]:
                scaled = target.with_model_runs(speed_factor=gsf["factors"])
                problem_scaled = DiagnosisProblem(scaled, base, priors, s, pool, model_effects)
                # the lines say the runs went at another speed; the model at that speed must also fit them better
                set_fit = target.residuals(start)     # the model at the set speeds, run above
                (scaled_fit,) = problem_scaled.problem.residuals([problem_scaled.problem.point(z_set)],
                                                                 desc="model at the ground speed")
                gsf.update(check_ground_speed(set_fit, scaled_fit))
                if gsf["used"]:
                    target, problem = scaled, problem_scaled
        t0 = time.perf_counter()
        options = FitOptions(step=s.jacobian_step)
        cal = fit(problem.problem, options, progress) if calibration is None else \
            given_calibration(problem.problem, options, progress)
        t_cal = time.perf_counter() - t0
        # the baseline before calibration, for the lines the calibration took in
        before = lines.baseline_before(problem.problem, cal, target) if calibration is None else None
        sel = select_effects(problem, cal, cands, progress)
        t_plan = time.perf_counter()
        plan = plan_next_runs(sel, target, s.plan_runs) if s.plan_runs else None
        t_plan = time.perf_counter() - t_plan
        # the final model: the last calibration, every selected effect on at its jointly fitted value
        final_point = sel.problem.problem.point(np.asarray(sel.final.z))
        (final,) = sel.problem.problem.summaries([final_point], desc="model")
        n_sim = pool.n_simulations
        workers = pool.n_workers
    finally:
        if own:
            pool.close()
    rounds, details = sel.rounds, sel.details
    timing = {"calibration_s": t_cal, **sel.timing, "plan_s": t_plan}
    t_unexplained = time.perf_counter()
    final_base = sel.problem.problem.base
    final_params = final_base.with_overrides(dict(final_point.overrides)) if final_point.overrides else final_base
    unexplained = describe_unexplained(target, target.ensemble_mean(final, band=False), mu, lengths, s, gsf,
                                       final_params, final_point.effect_list(), s.workers, before)
    timing["unexplained_s"] = time.perf_counter() - t_unexplained
    det0 = details[0]
    f = target.frequency_hz
    baseline_db = _to_db_dict(det0["x0"], s.signals)
    measured_db = _to_db_dict(problem.y, s.signals)
    winner_db = {}
    show = rounds[0].winner or (rounds[0].ranking[0] if rounds[0].ranking else None)
    if show is not None:
        g, fit0 = det0["grids"][show.effect], det0["fits"][show.effect]
        _, lx = g.interpolate(fit0.u[:1])
        winner_db = {"effect": show.effect, **_to_db_dict(lx[0] + det0["base"].shift(fit0.delta[0]), s.signals)}
    diag = Diagnosis(
        runs=[{"run_id": r.run_id, "path": r.path, "speed_mps": r.speed_mps, "pressure_kpa": r.pressure_kpa,
               "depth_mm": r.depth_mm, "window_s": list(r.window_s)} for r in target.runs],
        settings=s, rounds=rounds,
        peaks=_peaks(target.runs, f, baseline_db, s, known_lengths_m(base)),
        broadband=_broadband(target.runs, f, measured_db, baseline_db, s),
        timing={}, frequency_hz=f, measured_db=measured_db, baseline_db=baseline_db, winner_db=winner_db,
        ground_speed_factor=gsf, unexplained=unexplained, final=sel.final, plan=plan)
    diag.timing = {"total_s": time.perf_counter() - t_start, "processing_s": t_loaded - t_start,
                   "n_simulations": n_sim, "workers": workers, **timing}
    return diag
