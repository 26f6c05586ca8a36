"""Calibrate the baseline model: fit its uncertain parameters to a target, with their uncertainty.

``calibrate(target, params=None, *, parameter_set=None, seeds=(0, 1), …) -> Calibration``.

**Target.** Measured runs (paths or :class:`~.targets.MeasuredRun`, made a
:class:`~.targets.SpectralTarget`: their Welch PSDs in the band of interest), or any object with
the small :class:`CalibrationTarget` protocol — the conditions it needs simulated, a summary of
one simulation (computed where the simulation ran), and normalised residuals from the summaries
(e.g. a reference of summary measurements: variance changes in %, mean-force changes in N).

**Parameters and priors.** The parameters fitted are those marked ``prior: {lo, hi, scale,
reason}`` in the parameter set (:mod:`drillrig.simulation.priors`; ``params`` picks some by
name or pattern), and a target's own unknowns where it has some: a target with ``priors()``
(name -> :class:`~drillrig.simulation.priors.Prior`) and ``at(values)`` (the target with those
values) has them fitted jointly, keyed ``target:<name>`` (a measured reference's ground-speed
factors and instrument gains, :class:`drillrig.reference.target.ReferenceTarget`); they start at
their prior's centre, or where the target's optional ``start(summaries)`` puts them, and the
conditions simulated are the target's at the point's values (a run another point already made is
not made again).  Each is fitted in its standardised coordinate
``z`` (prior mean 0, sd 1, on its log or linear scale), bounded to the prior range ``[lo, hi]``
(``z ∈ [−2, 2]``), and the prior adds ``z`` to the residuals: a Gaussian penalty that keeps a
parameter the data cannot see at its prior instead of letting it wander.

**Objective.** ``Σ r_k² + Σ z_j²`` with ``r`` the target's normalised residuals (for spectra, the
deviance residuals of :mod:`.likelihood`: ``Σ r² = −2 ln L``).  Every evaluation simulates every
condition over the *same* terrain seeds (common random numbers), so the objective is a smooth
function of the parameters and finite differences measure the parameters, not the terrain.

**Optimiser.** ``scipy.optimize.least_squares`` (trust-region reflective, bounds = the prior
range), with a Jacobian supplied by this module: forward differences of step ``step`` (in z)
for all parameters at once, simulated in parallel (where the cores go), then rank-one Broyden
updates between accepted steps; when the optimiser stops, the Jacobian is recomputed by
differences at the optimum and, if its Gauss–Newton step still promises a gain, the fit goes
on from there.  A Bayesian sampler (emcee, dynesty, PyMC) would need 10⁴–10⁶ model evaluations
of ~8 simulations each; one least-squares fit needs a few dozen, which fits a 2-core machine.

**Uncertainty.** From the Jacobian ``J`` at the optimum: ``A = JᵀJ + I`` (data + prior), covariance
``A⁻¹ (JᵀCJ + I) A⁻¹`` (a sandwich: ``C`` the residuals' correlation, e.g. neighbouring Welch bins),
scaled by the reduced χ² when it exceeds 1 (a misfit the model cannot remove widens the
uncertainty instead of hiding).  Warnings: a posterior sd above ``unidentified_ratio`` of the
prior's ("the data cannot pin down X"), ``|correlation| > trade_off_correlation`` ("X and Y trade
off"), a fit at a bound of the prior range, failed simulations.
"""
from __future__ import annotations

import datetime as _dt
import logging
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import optimize

from drillrig.comparison.model_pool import Failure, ModelPoint, ModelPool, Task
from drillrig.comparison.protocol import CalibrationTarget, Residuals  # noqa: F401 (the protocol; re-exported)
from drillrig.comparison.result import Result, plain
from drillrig.comparison.settings import MODEL_DURATION_CAP_S
from drillrig.simulation.parameters import CALIBRATION_RECORD
from drillrig.simulation.priors import Prior
from drillrig.utils.errors import DrillrigError
from drillrig.utils.validate import as_names, as_seeds

log = logging.getLogger(__name__)

JSON_SCHEMA = "drillrig.calibration"
JSON_VERSION = 1
Z_BOUND = 2.0            # the prior range [lo, hi] is ±2 prior sd
AT_BOUND_Z = 1.98
EFFECT_KEY = "effect:"   # a fitted parameter of an effect in the model: "effect:<name>.<parameter>"
TARGET_KEY = "target:"   # an unknown the target applies itself (e.g. a reference's ground speed): "target:<name>"


def target_priors(target) -> dict[str, Prior]:
    """The target's own unknowns (its optional ``priors()``), keyed ``target:<name>``."""
    own = getattr(target, "priors", None)
    return {f"{TARGET_KEY}{k}": p for k, p in (own() if own else {}).items()}


def target_start(problem: FitProblem, z0: np.ndarray) -> np.ndarray:
    """``z0`` with the target's own unknowns where its optional ``start(summaries)`` (name -> value,
    from the model's runs at ``z0``) puts them: a closed-form first estimate, such as the ground speed
    a line's measured and modelled frequencies give, so the fit does not start where a peak's
    place responds to them in steps."""
    start = getattr(problem.target, "start", None)
    keys = [k for k in problem.keys if k.startswith(TARGET_KEY)]
    if start is None or not keys:
        return z0
    (summaries,) = problem.summaries([problem.point(z0)], desc="model")
    if isinstance(summaries, Failure):
        return z0
    z = np.array(z0, dtype=float)
    for name, value in start(summaries).items():
        key = f"{TARGET_KEY}{name}"
        if key in keys:
            z[problem.keys.index(key)] = np.clip(problem.priors[key].to_z(value), -Z_BOUND, Z_BOUND)
    return z


def as_target(target, **options) -> CalibrationTarget:
    """``target`` itself if it is a :class:`CalibrationTarget`, else runs made a :class:`~.targets.SpectralTarget`
    (its model runs capped at :data:`~.settings.MODEL_DURATION_CAP_S` unless ``max_duration_s`` says, as
    diagnose's are: a calibration given to diagnose is then used as it is)."""
    if isinstance(target, CalibrationTarget):
        if options:
            raise DrillrigError(f"options {sorted(options)} apply to measured runs, not to a {type(target).__name__}")
        return target
    from drillrig.comparison.targets import SpectralTarget

    runs = [target] if isinstance(target, (str, os.PathLike)) else list(target)
    return SpectralTarget(runs, **{"max_duration_s": MODEL_DURATION_CAP_S} | options)


def effect_prior(effect: str, parameter: str, value: float) -> Prior:
    """A flat prior over an effect parameter's range, for fitting it with the baseline (forward
    selection refits the effects it has added): log scale for a positive range (from ``hi/100``, or
    below ``value``), linear for a signed one."""
    from drillrig.simulation import get_effect

    _, lo, hi, units = get_effect(effect).parameters[parameter]
    lo, hi = float(lo), float(hi)
    if lo >= 0.0 and hi > 0.0:
        floor = max(lo, hi / 100.0)
        lo_eff = min(floor, value / 2.0) if value > 0 else floor
        return Prior(f"{EFFECT_KEY}{effect}.{parameter}", lo_eff, hi, "log",
                     "a parameter of an effect in the model, fitted freely within its range", units, weight=0.0)
    return Prior(f"{EFFECT_KEY}{effect}.{parameter}", lo, hi, "linear",
                 "a parameter of an effect in the model, fitted freely within its range", units, weight=0.0)


# ------------------------------------------------------------------------------------------
# The fitting problem: model points, cached evaluations, Jacobians
# ------------------------------------------------------------------------------------------
class FitProblem:
    """The model at standardised baseline coordinates ``z`` (plus effects) against one target."""

    def __init__(self, target: CalibrationTarget, base, priors: dict, seeds: Sequence[int], pool: ModelPool,
                 effects: Sequence[tuple[str, dict]] = ()):
        self.target, self.base, self.priors = target, base, dict(priors)
        self.keys = list(self.priors)
        self.seeds = tuple(int(s) for s in seeds)
        if not self.seeds:
            raise DrillrigError("calibrate needs at least one terrain seed")
        self.pool = pool
        self.effects = [(n, dict(p)) for n, p in effects]
        self.conditions = list(target.conditions())
        self._summaries: dict[ModelPoint, list] = {}
        self._runs: dict[tuple, Any] = {}          # (conditions, model point) -> summary: shared between points

    def target_at(self, p: ModelPoint):
        """The target at ``p``'s values of its own unknowns (a reference at fitted ground speeds runs and
        reads every condition at that speed)."""
        return self._split(p)[0]

    def _split(self, p: ModelPoint):
        """The target at ``p``'s values of its own unknowns, and ``p`` without them."""
        own = {k[len(TARGET_KEY):]: v for k, v in p.overrides if k.startswith(TARGET_KEY)}
        if not own:
            return self.target, p
        return self.target.at(own), ModelPoint(tuple(kv for kv in p.overrides if not kv[0].startswith(TARGET_KEY)),
                                               p.effects)

    @property
    def weights(self) -> np.ndarray:
        """Each parameter's prior weight (1: Gaussian prior; 0: flat within its range)."""
        return np.array([self.priors[k].weight for k in self.keys], dtype=float)

    def point(self, z, effects: Sequence[tuple[str, dict]] = ()) -> ModelPoint:
        """The model at ``z``: parameter-set overrides, and the values of the model effects' fitted
        parameters (keys ``effect:<name>.<parameter>``), plus ``effects``."""
        z = np.asarray(z, dtype=float)
        overrides, fitted = {}, {}
        for k, zk in zip(self.keys, z):
            v = self.priors[k].from_z(float(zk))
            if k.startswith(EFFECT_KEY):
                name, param = k[len(EFFECT_KEY):].rsplit(".", 1)
                fitted.setdefault(name, {})[param] = v
            else:
                overrides[k] = v
        model = [(n, {**p, **fitted.get(n, {})}) for n, p in self.effects]
        return ModelPoint.make(overrides, model + [(n, dict(p)) for n, p in effects])

    def summaries(self, points: Sequence[ModelPoint], desc: str = "simulations") -> list:
        """``summaries[point][condition][seed]`` (cached); a point with a failed simulation gets its
        :class:`Failure`."""
        from drillrig.comparison.targets import with_seed

        todo = list(dict.fromkeys(p for p in points if p not in self._summaries))
        keys = {}
        for p in todo:
            target, model = self._split(p)
            keys[p] = [(with_seed(c, s), model) for c in target.conditions() for s in self.seeds]
        new = list(dict.fromkeys(key for p in todo for key in keys[p] if key not in self._runs))
        tasks = [Task(c, model, self.target.summarise, self.base) for c, model in new]
        self._runs.update(zip(new, self.pool.map(tasks, desc=desc) if tasks else []))
        n_s = len(self.seeds)
        for p in todo:
            block = [self._runs[key] for key in keys[p]]
            n_c = len(block) // n_s
            fail = next((b for b in block if isinstance(b, Failure)), None)
            self._summaries[p] = fail if fail is not None else [block[j * n_s:(j + 1) * n_s] for j in range(n_c)]
        return [self._summaries[p] for p in points]

    def residuals(self, points: Sequence[ModelPoint], desc: str = "simulations") -> list:
        """:class:`Residuals` (or :class:`Failure`) per point."""
        return [s if isinstance(s, Failure) else self.target_at(p).residuals(s)
                for p, s in zip(points, self.summaries(points, desc))]

    def jacobian(self, z, r0: np.ndarray, step: float, effects=(), desc: str = "Jacobian"):
        """Forward differences ``∂r/∂z`` (``n_residuals × n_keys``) at ``z`` (residuals ``r0``), one
        batch; a step that would leave the prior range, or whose simulation fails, goes the other way.
        Returns ``(J, failures)``."""
        z = np.asarray(z, dtype=float)
        J = np.zeros((r0.size, len(self.keys)))
        failures: list[str] = []
        signs = np.where(z + step > Z_BOUND, -1.0, 1.0)
        todo = list(range(len(self.keys)))
        for _ in range(2):
            pts = []
            for j in todo:
                zj = z.copy()
                zj[j] += signs[j] * step
                pts.append(self.point(zj, effects))
            retry = []
            for j, r in zip(todo, self.residuals(pts, desc=desc)):
                if isinstance(r, Failure):
                    failures.append(f"{self.keys[j]} {signs[j] * step:+g} sd: {r}")
                    signs[j] = -signs[j]
                    retry.append(j)
                else:
                    J[:, j] = (r.normalised - r0) / (signs[j] * step)
            todo = retry
            if not todo:
                break
        return J, failures


# ------------------------------------------------------------------------------------------
# The result
# ------------------------------------------------------------------------------------------
@dataclass
class Calibration(Result):
    """A fitted baseline: values, uncertainty, correlation and warnings (see the module docstring)."""

    keys: list[str]
    priors: dict
    z: np.ndarray
    z_covariance: np.ndarray
    start_z: np.ndarray
    base: Any                        # the Parameters it started from
    target_description: str
    seeds: tuple[int, ...]
    effects: list
    chi2: float                      # Σ r² at the optimum (data only)
    chi2_start: float
    n_residuals: int
    warnings: list[str]
    jacobian: np.ndarray = field(repr=False)     # ∂r/∂z at the optimum (data rows)
    residuals: Residuals = field(repr=False)
    n_simulations: int = 0
    n_iterations: int = 0
    wall_s: float = 0.0
    failures: list[str] = field(default_factory=list)
    created: str = field(default_factory=lambda: _dt.datetime.now().isoformat(timespec="seconds"))
    model_runs: list = field(default_factory=list)   # what the fitted model runs (its target unknowns applied)

    @property
    def record(self) -> dict:
        """How this calibration was made, as the calibrated parameter set keeps it (its ``calibration``
        section): the model runs and seeds of every evaluation, the effects on, each fitted value's
        standardised coordinate and uncertainty.  :func:`given_calibration` reads it back."""
        return {"created": self.created, "fitted_to": self.target_description, "seeds": [int(s) for s in self.seeds],
                "model_runs": [dict(m) for m in self.model_runs],
                "effects": [[n, {k: float(v) for k, v in p.items()}] for n, p in self.effects],
                "fitted": {k: {"z": float(z), "sd_z": float(s)} for k, z, s in zip(self.keys, self.z, self.sd_z)
                           if not k.startswith(TARGET_KEY)}}     # the measurement's unknowns: its JSON, not the set

    # -- numbers ---------------------------------------------------------------------------
    @property
    def reduced_chi2(self) -> float:
        return self.chi2 / max(self.n_residuals - len(self.keys), 1)

    @property
    def params(self) -> dict[str, float]:
        """Fitted values in the parameters' units."""
        return {k: self.priors[k].from_z(float(z)) for k, z in zip(self.keys, self.z)}

    @property
    def sd_z(self) -> np.ndarray:
        return np.sqrt(np.clip(np.diag(self.z_covariance), 0.0, None))

    @property
    def uncertainty(self) -> dict[str, float]:
        """Standard uncertainty of each fitted value, in its units (first order on a log scale)."""
        return {k: self.priors[k].sd_in_units(v, s) for (k, v), s in zip(self.params.items(), self.sd_z)}

    @property
    def correlation(self) -> pd.DataFrame:
        sd = self.sd_z
        with np.errstate(invalid="ignore", divide="ignore"):
            c = self.z_covariance / np.outer(sd, sd)
        return pd.DataFrame(np.nan_to_num(c), index=self.keys, columns=self.keys)

    # -- outputs ---------------------------------------------------------------------------
    def parameter_set(self):
        """The base parameter set with the fitted values (each leaf's ``source`` says so)."""
        from drillrig.simulation.parameters import Parameters

        new = Parameters(self.base.tree, self.base.origin)
        unc = self.uncertainty
        for k, v in self.params.items():
            if k.startswith((EFFECT_KEY, TARGET_KEY)):
                continue          # an effect's or the target's parameter is not a parameter-set leaf
            leaf = new.leaf(k)
            u = f" {leaf.get('units')}" if leaf.get("units") else ""
            leaf["source"] = (f"calibrated {self.created}: {_num(v)} ± {_num(unc[k])}{u} (prior "
                              f"{_num(self.priors[k].lo)} .. {_num(self.priors[k].hi)}{u}) fitted to "
                              f"{self.target_description}. Was {_num(leaf['value'])}: {leaf.get('source', '')}")
            leaf["value"] = float(f"{v:.6g}")
        new.tree["description"] = f"{self.base.tree.get('description', '')} — calibrated {self.created}".strip(" —")
        new.tree[CALIBRATION_RECORD] = self.record
        new.validate()
        return new

    def write(self, path: str | os.PathLike) -> Path:
        """A parameter-set YAML with the fitted values and, as a comment header, the whole record."""
        from drillrig.runfile.safeio import write_text_output

        header = ["drillrig calibrated parameter set (drillrig calibrate)", ""] + self.table().splitlines()
        text = "".join(f"# {line}".rstrip() + "\n" for line in header) + "\n" + self.parameter_set().to_yaml()
        return write_text_output(path, text, "--out", ".yaml")

    def table(self) -> str:
        unc = self.uncertainty
        lines = [f"calibrated {self.created} from {self.base.origin}",
                 f"fitted to {self.target_description}",
                 f"terrain seeds {list(self.seeds)}" + (f"; effects on: {self.effects}" if self.effects else ""),
                 f"χ² {self.chi2_start:.1f} → {self.chi2:.1f} over {self.n_residuals} residuals "
                 f"(reduced χ² {self.reduced_chi2:.2f}); {self.n_iterations} evaluations, "
                 f"{self.n_simulations} simulations, {self.wall_s:.0f} s", "",
                 f"{'parameter':<38} {'prior range':>24} {'start':>11} {'fitted':>11} {'± sd':>10} {'sd/prior':>8}"]
        for (k, v), z0, s in zip(self.params.items(), self.start_z, self.sd_z):
            pr = self.priors[k]
            rng = f"{_num(pr.lo)} .. {_num(pr.hi)}"
            lines.append(f"{k:<38} {rng:>24} {_num(pr.from_z(z0)):>11} {_num(v):>11} {_num(unc[k]):>10} "
                         f"{s:8.2f}")
        lines += ["", "warnings:"] + ([f"  - {w}" for w in self.warnings] or ["  none"])
        return "\n".join(lines)

    def to_json(self) -> dict:
        return plain({"schema": JSON_SCHEMA, "version": JSON_VERSION, "created": self.created,
                      "parameter_set": self.base.origin, "target": self.target_description,
                      "seeds": list(self.seeds), "effects": [list(e) for e in self.effects],
                      "params": self.params, "uncertainty": self.uncertainty,
                      "start": {k: self.priors[k].from_z(z) for k, z in zip(self.keys, self.start_z)},
                      "prior": {k: {"lo": p.lo, "hi": p.hi, "scale": p.scale, "reason": p.reason}
                                for k, p in self.priors.items()},
                      "correlation": self.correlation.to_numpy(), "warnings": self.warnings,
                      "chi2": self.chi2, "chi2_start": self.chi2_start, "n_residuals": self.n_residuals,
                      "reduced_chi2": self.reduced_chi2, "n_simulations": self.n_simulations,
                      "n_iterations": self.n_iterations, "wall_s": self.wall_s, "failures": self.failures})


def _num(v: float) -> str:
    return f"{v:.4g}"


# ------------------------------------------------------------------------------------------
# The fit
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FitOptions:
    """Knobs of the least-squares fit (in standardised units ``z``)."""

    step: float = 0.2                  # finite-difference step, prior sd
    max_evaluations: int = 25          # model evaluations per least-squares round
    max_rounds: int = 3                # restarts from a fresh Jacobian
    ftol: float = 1e-3
    xtol: float = 1e-2
    unidentified_ratio: float = 0.7    # posterior sd / prior sd above which "cannot pin down"
    trade_off_correlation: float = 0.9


def solve(problem: FitProblem, z0, options: FitOptions = FitOptions(), effects=(), bar=None):
    """Least squares of ``[r(z), z]`` from ``z0``; returns ``(z, r, J, n_evaluations, failures)``."""
    p = len(problem.keys)
    w = problem.weights if p else np.zeros(0)
    z0 = np.clip(np.asarray(z0, dtype=float), -Z_BOUND, Z_BOUND)
    cache: dict[tuple, np.ndarray | Failure] = {}
    failures: list[str] = []
    state = {"J": None, "zJ": None, "fJ": None, "fresh": False, "best": None, "n": 0}

    def data(z) -> np.ndarray | Failure:
        key = tuple(np.round(z, 10))
        if key not in cache:
            (r,) = problem.residuals([problem.point(z, effects)], desc="model")
            state["n"] += 1
            if bar is not None:
                bar.update(1)
            if isinstance(r, Failure):
                failures.append(f"at {dict(zip(problem.keys, np.round(z, 2)))} sd: {r}")
                cache[key] = r
            else:
                cache[key] = r.normalised
                if state["best"] is None or r.chi2 < np.sum(state["best"] ** 2):
                    state["best"] = r.normalised
        return cache[key]

    def fun(z):
        r = data(z)
        if isinstance(r, Failure):
            if state["best"] is None:
                raise DrillrigError(f"the model fails at the start of the calibration: {r}")
            r = 3.0 * state["best"]      # a failed point costs 9x the best: the trust region shrinks
        return np.concatenate([r, w * z])

    def full_jacobian(z, r):
        J, fl = problem.jacobian(z, r, options.step, effects)
        failures.extend(fl)
        if bar is not None:
            bar.update(p)
        state.update(J=J, zJ=np.array(z), fJ=r, fresh=True)
        return J

    def jac(z):
        r = data(z)
        if isinstance(r, Failure):
            r = 3.0 * state["best"]
        if state["J"] is None:
            full_jacobian(z, r)
        elif not np.array_equal(z, state["zJ"]):
            dz, df = z - state["zJ"], r - state["fJ"]
            J = state["J"]
            state["J"] = J + np.outer(df - J @ dz, dz) / float(dz @ dz)   # Broyden's rank-one update
            state.update(zJ=np.array(z), fJ=r, fresh=False)
        return np.vstack([state["J"], np.diag(w)])

    z = z0
    r = fun(z)[:-p] if p else fun(z)
    if p == 0:
        return z, r, np.zeros((r.size, 0)), state["n"], failures
    for _ in range(options.max_rounds):
        # least_squares starts with a trust radius of |x0|: shift the variables so that it is one prior sd
        shift = z - np.ones(p) / np.sqrt(p)
        res = optimize.least_squares(lambda u, s=shift: fun(u + s), z - shift, jac=lambda u, s=shift: jac(u + s),
                                     bounds=(-Z_BOUND - shift, Z_BOUND - shift), method="trf", x_scale=1.0,
                                     ftol=options.ftol, xtol=options.xtol, gtol=1e-8,
                                     max_nfev=options.max_evaluations)
        z = np.clip(res.x + shift, -Z_BOUND, Z_BOUND)
        r = data(z)
        if isinstance(r, Failure):   # cannot happen for an accepted step, but be safe
            raise DrillrigError(f"the model fails at the fitted point: {r}")
        if state["fresh"] and np.array_equal(z, state["zJ"]):
            break
        J = full_jacobian(z, r)
        # what would a Gauss-Newton step from here, with the fresh Jacobian, still gain?
        lin = optimize.lsq_linear(np.vstack([J, np.diag(w)]), -np.concatenate([r, w * z]),
                                  bounds=(-Z_BOUND - z, Z_BOUND - z))
        now = float(r @ r + (w * z) @ (w * z))
        if now - 2.0 * lin.cost < max(1.0, options.ftol * now):
            break
    return z, r, state["J"], state["n"], failures


def posterior_covariance(J: np.ndarray, correlation=None, chi2: float | None = None, n_residuals: int = 0,
                         weights: np.ndarray | None = None):
    """``A⁻¹ (JᵀCJ + W) A⁻¹`` with ``A = JᵀJ + W`` (``W`` the prior weights, identity by default),
    scaled by the reduced χ² when it exceeds 1."""
    p = J.shape[1]
    W = np.eye(p) if weights is None else np.diag(np.asarray(weights, dtype=float) ** 2)
    A = J.T @ J + W
    CJ = J if correlation is None else correlation @ J
    B = J.T @ np.asarray(CJ) + W
    Ainv = np.linalg.pinv(A)
    cov = Ainv @ B @ Ainv
    if chi2 is not None and n_residuals > p:
        cov *= max(1.0, chi2 / (n_residuals - p))
    return 0.5 * (cov + cov.T)


def identifiability_warnings(keys, z, cov, options: FitOptions = FitOptions()) -> list[str]:
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    out = []
    for k, zk, s in zip(keys, z, sd):
        if abs(zk) >= AT_BOUND_Z:
            out.append(f"{k} is at the {'upper' if zk > 0 else 'lower'} bound of its prior range: the data want "
                       f"it beyond the range, or the model misses something it stands in for")
        if s > options.unidentified_ratio:
            held = "the bound holds it, not the data" if abs(zk) >= AT_BOUND_Z else "it stays near its prior"
            out.append(f"the data cannot pin down {k}: its posterior sd is {100 * s:.0f} % of the prior's ({held})")
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    for i in range(len(keys)):
        for j in range(i + 1, len(keys)):
            if abs(corr[i, j]) > options.trade_off_correlation:
                out.append(f"{keys[i]} and {keys[j]} trade off (correlation {corr[i, j]:+.2f}): the data fix a "
                           f"combination of them, not each")
    return out


def calibrate(target, params: Sequence[str] | None = None, *, parameter_set=None, seeds: Sequence[int] = (0, 1),
              workers: int | None = None, scheduler=None, progress: bool | None = None,
              effects: Sequence[tuple[str, dict]] = (), options: FitOptions | None = None,
              pool: ModelPool | None = None, **target_options) -> Calibration:
    """Fit the baseline's uncertain parameters to ``target`` (see the module docstring).

    ``target``: run files / :class:`~.targets.MeasuredRun` (``target_options`` go to
    :class:`~.targets.SpectralTarget`: ``signals``, ``band_of_interest_hz``, ``max_duration_s``
    (default :data:`~.settings.MODEL_DURATION_CAP_S`), ``speed_factor``), or a
    :class:`CalibrationTarget`.  ``params``: names or patterns of the
    parameters to fit (default: every parameter with a prior).  ``parameter_set``: a path or
    :class:`~drillrig.simulation.Parameters` (default: the packaged set).  ``effects``: effects kept on
    in every simulation.  ``workers``/``scheduler``/``progress``: as :class:`~.engine.ModelPool`
    (or pass a ``pool`` to share its workers).

    Parameters
    ----------
    target : sequence of run files or MeasuredRun, or CalibrationTarget
        What the fit matches.
    params : sequence of str, optional
        Parameter names or patterns (``"masses.*"``) to fit.
    parameter_set : str, os.PathLike or Parameters, optional
        The starting parameter set.
    seeds : int or sequence of int
        Terrain seeds each model evaluation averages over (a count ``n``: seeds 0 … n − 1, as ``--seeds``).
    workers : int, optional
        Local worker processes.
    scheduler : str or distributed.Client, optional
        A Dask cluster instead.
    progress : bool, optional
        A progress bar with an ETA (None: on a terminal).
    effects : sequence of (str, dict)
        Effects kept on in every simulation.
    options : FitOptions, optional
        The least-squares fit's options.
    pool : ModelPool, optional
        Share the workers of an existing pool.
    **target_options
        Passed to :class:`~.targets.SpectralTarget` when ``target`` is a list of runs.

    Returns
    -------
    Calibration
        ``params`` (fitted values in their units), ``uncertainty``, ``correlation``, ``warnings``;
        ``parameter_set()`` and ``write(path)`` give a parameter set with the fitted values.
    """
    from drillrig.simulation.parameters import Parameters
    from drillrig.simulation.priors import select_priors

    base = parameter_set if isinstance(parameter_set, Parameters) else Parameters.load(parameter_set)
    priors = select_priors(base.priors(), as_names(params, "calibrate: params", DrillrigError),
                           "calibrate: params (--params)")
    seeds = as_seeds(seeds, "calibrate: seeds", DrillrigError)
    tgt = as_target(target, **target_options)
    priors.update(target_priors(tgt))
    own = pool is None
    pool = pool or ModelPool(workers=workers, scheduler=scheduler, progress=progress)
    try:
        return fit(FitProblem(tgt, base, priors, seeds, pool, effects), options, progress)
    finally:
        if own:
            pool.close()


def fit(problem: FitProblem, options: FitOptions | None = None, progress: bool | None = None,
        z0: np.ndarray | None = None) -> Calibration:
    """Calibrate ``problem`` from ``z0`` (default: the parameter set's values); see :func:`calibrate`."""
    from drillrig.utils.progress import progress as progress_bar

    t0 = time.perf_counter()
    opts = options or FitOptions()
    base, priors, pool = problem.base, problem.priors, problem.pool
    n0 = pool.n_simulations
    if z0 is None:   # the parameter set's values; a target's own unknowns where the target says they start
        z0 = np.array([0.0 if k.startswith(TARGET_KEY) else priors[k].to_z(base[k]) for k in problem.keys])
        z0 = target_start(problem, z0)
    z_start = np.asarray(z0, dtype=float)
    outside = [k for k, z in zip(problem.keys, z_start) if abs(z) > Z_BOUND]
    z0 = np.clip(z_start, -Z_BOUND, Z_BOUND)
    p = len(problem.keys)
    budget = opts.max_rounds * (opts.max_evaluations + p) + 1
    with progress_bar(total=budget, desc="calibrate", unit="model", quiet=progress is False) as bar:
        (r_start,) = problem.residuals([problem.point(z0)], desc="model")
        if isinstance(r_start, Failure):
            raise DrillrigError(f"the model fails at the parameter set's values: {r_start}")
        z, r, J, n_eval, failures = solve(problem, z0, opts, bar=bar)
        bar.total = bar.n
        bar.refresh()
    (res,) = problem.residuals([problem.point(z)])
    cov = posterior_covariance(J, res.correlation, res.chi2, res.values.size, problem.weights) if p else \
        np.zeros((0, 0))
    warnings = [f"{k} = {priors[k].from_z(z_k):g} lies outside its prior range [{priors[k].lo:g}, "
                f"{priors[k].hi:g}]: the fit started at the nearest bound"
                for k, z_k in zip(problem.keys, z_start) if k in outside]
    warnings += identifiability_warnings(problem.keys, z, cov, opts)
    red = res.chi2 / max(res.values.size - p, 1)
    if red > 1.5:
        warnings.append(f"the calibrated model still misfits the target (reduced χ² {red:.2f}): uncertainties are "
                        f"scaled by √{red:.2f}; something the model lacks may be standing in for a parameter")
    if failures:
        warnings.append(f"{len(failures)} simulation(s) failed during the fit, e.g. {failures[0]}")
    return Calibration(keys=problem.keys, priors=priors, z=z, z_covariance=cov, start_z=z0, base=base,
                       target_description=problem.target.describe(), seeds=problem.seeds,
                       effects=problem.point(z).effect_list(), chi2=res.chi2, chi2_start=r_start.chi2,
                       n_residuals=res.values.size, warnings=warnings,
                       jacobian=J, residuals=res, n_simulations=pool.n_simulations - n0, n_iterations=n_eval,
                       wall_s=time.perf_counter() - t0, failures=failures,
                       model_runs=model_runs_of(problem.target_at(problem.point(z)).conditions()))


def model_runs_of(conditions) -> list[dict]:
    """What a model evaluation simulates, condition by condition (speed, pressure, depth, duration),
    rounded so that a record written to YAML and read back compares equal."""
    return [{"speed_mps": round(float(c.speed_mps), 9), "pressure_kpa": round(float(c.pressure_kpa), 9),
             "depth_mm": round(float(c.depth_mm), 9), "duration_s": round(float(c.duration_s), 6)}
            for c in conditions]


def given_calibration(problem: FitProblem, options: FitOptions | None = None, progress: bool | None = None
                      ) -> Calibration:
    """The calibration a parameter set carries (``problem.base``), for ``problem``'s model runs.

    A set written by :meth:`Calibration.write` records the model runs, seeds and effects it was
    fitted with.  When they are ``problem``'s, its values and uncertainties are taken as they are; when
    they are not (other run lengths, seeds or runs: other terrain realisations) or the set records
    none, the baseline is refitted from its values on ``problem``'s model runs, and a warning says why:
    a candidate effect must be tested against a baseline fitted on the very model runs it is tested on
    (a 20-s calibration under 24-s tests took two effects the data did not have and missed the one they
    had, docs/validation.md)."""
    base, keys = problem.base, problem.keys
    record = base.tree.get(CALIBRATION_RECORD) or {}
    fitted = record.get("fitted", {})
    # a target's own unknowns (not parameter-set values, not in the record) start at their prior's centre
    z0 = np.clip(np.array([0.0 if k.startswith(TARGET_KEY) else problem.priors[k].to_z(base[k]) for k in keys]),
                 -Z_BOUND, Z_BOUND)
    why = _record_mismatch(record, problem) if keys else ""
    if why:
        cal = fit(problem, options, progress, z0=z0)
        cal.warnings.insert(0, f"calibration given ({base.origin}) refitted from its values: {why}")
        return cal
    sd = np.array([fitted[k]["sd_z"] for k in keys])
    said = (f"calibration given ({base.origin}, made {record.get('created', '?')} on these model runs and seeds): "
            f"used as it is, not refitted" if keys else f"the parameter set's values ({base.origin}), nothing fitted")
    (res,) = problem.residuals([problem.point(z0)], desc="model")
    if isinstance(res, Failure):
        raise DrillrigError(f"the model fails at the given calibration's values: {res}")
    return Calibration(keys=keys, priors=problem.priors, z=z0, z_covariance=np.diag(sd ** 2), start_z=z0, base=base,
                       target_description=str(record.get("fitted_to", problem.target.describe())),
                       seeds=problem.seeds, effects=problem.effects, chi2=res.chi2, chi2_start=res.chi2,
                       n_residuals=res.values.size, jacobian=np.zeros((res.values.size, len(keys))), residuals=res,
                       warnings=[said], created=str(record.get("created", "")),
                       model_runs=model_runs_of(problem.conditions))


def _record_mismatch(record, problem: FitProblem) -> str:
    """Why a parameter set's calibration record is not one of ``problem`` ('' when it is)."""
    if not record:
        return "it records no calibration (made by hand or by another tool), so not on these model runs"
    runs = model_runs_of(problem.conditions)
    if record.get("model_runs") != runs:
        made = ", ".join(f"{m['duration_s']:g} s at {m['speed_mps']:g} m/s" for m in record.get("model_runs") or [])
        now = ", ".join(f"{m['duration_s']:g} s at {m['speed_mps']:g} m/s" for m in runs)
        return f"it was fitted on model runs of {made or 'unknown length'}; these tests run {now}"
    if [int(s) for s in record.get("seeds") or []] != list(problem.seeds):
        return f"it was fitted over terrain seeds {record.get('seeds')}; these tests use {list(problem.seeds)}"
    effects = sorted(str(e[0]) for e in record.get("effects") or [])
    if effects != sorted(n for n, _ in problem.effects):
        now = sorted(n for n, _ in problem.effects)
        return f"it was fitted with effects {effects or 'none'} on; these tests have {now or 'none'}"
    missing = [k for k in problem.keys if k not in (record.get("fitted") or {})]
    if missing:
        return f"it did not fit {missing}"
    return ""
