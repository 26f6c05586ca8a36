"""Judge a model statement by statement: its value, its uncertainty, a verdict and a score.

Every statement is reduced to one number ``x`` the model gives (its ensemble mean over seeds):

=========================  =======================================  ==========================
kind                       x                                         measured side
=========================  =======================================  ==========================
value / change / ratio     the term (aggregated over ``over``)       value (± tolerance)
bound, aggregated          the aggregate                             [lower, upper]
bound at each combination  the worst excess max_i(lower − t_i,       (−∞, 0]
                           t_i − upper)
pattern                    the margin of the relation (> 0: holds)   a margin of k σ or more
=========================  =======================================  ==========================

Pattern margins, per ``over`` combination: ``positive`` t, ``negative`` −t; ``increasing``
min_j(t_{j+1} − t_j) along the axis, ``decreasing`` min_j(t_j − t_{j+1}); ``largest_at``
t_where − max(others), ``smallest_at`` min(others) − t_where; ``largest_step`` the named
step minus the largest other step; ``less_than`` t_than − t, ``greater_than`` t − t_than.
``require: all`` takes the smallest margin over the combinations, ``majority`` the one that
more than half of them exceed.

**Uncertainty.**  Two parts, in the statement's units, combined in quadrature into ``sigma``:

* ``sigma_measured`` — of the measured number: its reading (the ``tolerance``, the half-width its
  stated precision or the figure's resolution allows, read as a uniform error: tolerance / √3)
  and the field's run-to-run spread where the source quantifies it (``measurement_sigma``; the
  thesis' ±0.58 dB about a PSD level, §4.2.5);
* ``sigma_mean`` — the standard error of the model's mean over its seeds: the jackknife over
  seeds (x recomputed with each seed left out of every condition's ensemble, so pairing between
  conditions and any non-linearity are propagated), or, with a fixed
  :class:`RunSpread`, the spread of one run over √(runs per condition).

The model's own run-to-run spread is never a tolerance: a noisier model does not earn a wider
acceptance, only a larger standard error, which more seeds shrink.

**Standardised error** ``z`` (every kind on one scale, whatever its units): ``(x − value) / σ``
for a value, change or ratio; the signed distance outside the bounds / σ for a bound (0
inside); for a pattern the shortfall of its margin below k σ, ``max(0, k − margin / σ)``.

**Verdict.**  A value, change, ratio or bound **agrees** when ``|z| ≤ k`` (k = 2 by default,
about 95 % for a Gaussian).  A stated change is judged as a change: a change or ratio whose
measured value is not zero, and a bound on a change that excludes zero, also need the model to
change in the stated direction by more than k of its own standard errors (``direction``), so a
model that does not change fails it however wide the measurement's uncertainty.  A pattern
agrees when its margin is at least k σ (``z = 0``): the model shows the relation beyond its own
noise and the field's, so a margin of exactly 0 fails.  A statement whose x is undefined (no
peak where the statement has one, a failed model run) disagrees, with the reason said.

**Score.**  ``score = min(z², Z_CAP²)``: the normalised squared error, the quadratic score of the
point forecast on the statement's standardised scale (for a Gaussian it is the log score up to
constants); a missing value scores ``Z_CAP²``, as does any miss beyond ``Z_CAP`` standard
uncertainties, so one gross miss weighs no more than a statement the model cannot answer.
Scores add per group of statements; :mod:`drillrig.reference.skill` turns them into skill
against naive models.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from drillrig.comparison.result import plain
from drillrig.reference.measures import RunSummary, mean_summary, measure, spread_over_runs
from drillrig.reference.schema import Condition, Statement, Term

K_COVERAGE = 2.0
Z_CAP = 10.0          # a miss beyond 10 σ, or no value at all, scores as a 10 σ miss

Getter = Callable[[Condition], RunSummary]
Where = Callable[[Condition], Condition]


@dataclass(frozen=True)
class StatementResult:
    """The model's side of one statement and the verdict.

    Built by :func:`judge_value` (via :meth:`Ensemble.evaluate`); see the module docstring for
    ``x``, the uncertainties, ``z`` and the verdict.  Values are in the statement's units (a
    pattern's: its margin's).

    Parameters
    ----------
    statement : Statement
        The statement judged.
    model : float
        The ``x`` compared (NaN: the model has no value here).
    shown : float
        The value a reader compares with the measurement (``model``, or a bound's worst term).
    sigma_mean : float
        Standard error of ``model``: the model ensemble's over seeds.
    sigma_measured : float
        Standard uncertainty of the measured side (reading and field spread).
    sigma : float
        The two combined in quadrature.
    region : (float, float)
        What the measurement states: value ± tolerance, the bounds, or ``(0, inf)`` for a margin.
    z : float
        The standardised error (NaN without a value).
    agree : bool
        The verdict (module docstring).
    direction : bool or None, default None
        For a stated change: the model changes in the stated direction by more than k of its
        standard errors (None where no direction is stated).
    detail : dict, default {}
        The terms behind ``model``: ``values`` per ``over`` combination (and ``along`` entry),
        ``than``, ``margins``, ``worst`` or ``subsets``, where they apply.
    reason : str, default ""
        Why the model has no value or did not run, or why a change was not taken as one.
    """

    statement: Statement
    model: float
    shown: float
    sigma_mean: float
    sigma_measured: float
    sigma: float
    region: tuple[float, float]
    z: float
    agree: bool
    direction: bool | None = None
    detail: dict = field(default_factory=dict)
    reason: str = ""

    @property
    def score(self) -> float:
        """``min(z², Z_CAP²)``; ``Z_CAP²`` without a value."""
        return min(self.z ** 2, Z_CAP ** 2) if math.isfinite(self.z) else Z_CAP ** 2

    @property
    def inside(self) -> bool:
        """The model's value itself is what the statement says (within its tolerance, inside its
        bounds, a pattern with its margin), not only within the uncertainty."""
        if not math.isfinite(self.model):
            return False
        st = self.statement
        if st.kind == "pattern":
            return self.agree
        lo, hi = self.region
        return bool(lo <= (self.shown if st.kind == "bound" else self.model) <= hi)

    @property
    def verdict(self) -> str:
        """``agree`` (inside), ``agree within uncertainty`` or ``disagree``."""
        if not self.agree:
            return "disagree"
        return "agree" if self.inside else "agree within uncertainty"

    def to_json(self) -> dict:
        s = self.statement
        return {"id": s.id, "group": s.group, "set": s.set, "basis": s.basis, "kind": s.kind, "section": s.section,
                "figure": s.figure, "quote": s.quote, "quantity": s.quantity.describe(), "units": s.units,
                "measured": s.measured_text(), "value": s.value, "lower": s.lower, "upper": s.upper,
                "tolerance": s.tolerance, "relation": s.relation, "measurement_sigma": s.measurement_sigma,
                "model": _num(self.model), "shown": _num(self.shown), "sigma_mean": _num(self.sigma_mean),
                "sigma_measured": _num(self.sigma_measured), "sigma": _num(self.sigma),
                "region": [_num(self.region[0]), _num(self.region[1])], "z": _num(self.z), "score": self.score,
                "agree": self.agree, "direction": self.direction, "verdict": self.verdict,
                "detail": plain(self.detail), "reason": self.reason, "note": s.note}


def format_model(r: StatementResult) -> str:
    """The model's side as a reader compares it: value ± uncertainty (a pattern's margin)."""
    if not np.isfinite(r.shown):
        return "—"
    st = r.statement
    u = "" if st.units in ("1", "") else f" {st.units}"
    sig = f" ± {r.sigma:.3g}" if np.isfinite(r.sigma) and r.sigma > 0 else ""
    if st.kind == "pattern":
        return f"margin {r.shown:+.3g}{sig}{u}"
    return f"{r.shown:.4g}{sig}{u}"


def _num(x):
    return float(x) if x is not None and np.isfinite(x) else None


# ------------------------------------------------------------------------------------------
# the number a statement reduces to
# ------------------------------------------------------------------------------------------
def _same(c: Condition) -> Condition:
    return c


def term_value(st: Statement, t: Term, get: Getter, lengths: Mapping[str, float], where: Where = _same) -> float:
    """A term's value on the summaries ``get`` returns; ``where`` maps a condition to the one whose
    speed places the speed-proportional search windows (the simulated ground speed)."""
    q = st.quantity
    if t.kind == "level":
        v = measure(q, get(t.at), where(t.at), lengths)
    else:
        a = measure(q, get(t.frm), where(t.frm), lengths)
        b = measure(q, get(t.to), where(t.to), lengths)
        v = b - a if t.kind == "change" else (100.0 * (b / a - 1.0) if a > 0 else math.nan)
    return abs(v) if st.absolute else v


def _aggregate(values: Sequence[float], how: str) -> float:
    v = np.asarray(values, dtype=float)
    if np.any(~np.isfinite(v)):
        return math.nan
    return float({"mean": np.mean, "max": np.max, "min": np.min}[how](v))


def _margin(st: Statement, row: Sequence[float], than: Sequence[float] | None) -> float:
    t = np.asarray(row, dtype=float)
    if np.any(~np.isfinite(t)):
        return math.nan
    rel = st.relation
    if rel == "positive":
        return float(t[0])
    if rel == "negative":
        return float(-t[0])
    if rel == "increasing":
        return float(np.min(np.diff(t)))
    if rel == "decreasing":
        return float(np.min(-np.diff(t)))
    if rel in ("largest_at", "smallest_at"):
        others = np.delete(t, st.where_index)
        w = t[st.where_index]
        return float(w - others.max()) if rel == "largest_at" else float(others.min() - w)
    if rel == "largest_step":
        steps = np.diff(t)
        return float(steps[st.step_index] - np.delete(steps, st.step_index).max())
    u = np.asarray(than, dtype=float)
    if np.any(~np.isfinite(u)):
        return math.nan
    return float(u[0] - t[0]) if rel == "less_than" else float(t[0] - u[0])


def _combine(margins: Sequence[float], require: str) -> float:
    m = np.sort(np.asarray(margins, dtype=float))
    if np.any(~np.isfinite(m)):
        return math.nan
    if require == "all":
        return float(m[0])
    n = len(m)
    return float(m[n - (n // 2 + 1)])       # more than half of the combinations exceed it


def statement_x(st: Statement, get: Getter, lengths: Mapping[str, float], where: Where = _same
                ) -> tuple[float, float, dict]:
    """(x, shown, detail) of a statement on the summaries ``get`` returns (one per condition)."""
    rows = [[term_value(st, t, get, lengths, where) for t in row] for row in st.terms]
    detail: dict = {}
    labels = st.over_labels or ("",)
    if st.kind in ("value", "change", "ratio"):
        vals = [r[0] for r in rows]
        if st.over_labels:
            detail["values"] = dict(zip(labels, vals))
        x = vals[0] if st.aggregate is None else _aggregate(vals, st.aggregate)
        return x, x, detail
    if st.kind == "bound":
        vals = [r[0] for r in rows]
        if st.over_labels:
            detail["values"] = dict(zip(labels, vals))
        if st.aggregate is not None or len(vals) == 1:
            x = vals[0] if st.aggregate is None else _aggregate(vals, st.aggregate)
            return x, x, detail
        excess = [max(st.lower - v if st.lower is not None else -math.inf,
                      v - st.upper if st.upper is not None else -math.inf) for v in vals]
        if not np.all(np.isfinite(excess)):
            return math.nan, math.nan, detail
        worst = int(np.argmax(excess))
        detail["worst"] = labels[worst]
        return float(excess[worst]), float(vals[worst]), detail
    thans = [[term_value(st, t, get, lengths, where) for t in row] for row in st.than_terms] or [None] * len(rows)
    margins = [_margin(st, r, u) for r, u in zip(rows, thans)]
    if st.along_labels:
        detail["values"] = {lab or "-": dict(zip(st.along_labels, r)) for lab, r in zip(labels, rows)}
    else:
        detail["values"] = dict(zip(labels, [r[0] for r in rows]))
        if st.than_terms:
            detail["than"] = dict(zip(labels, [u[0] for u in thans]))
    if st.over_labels:
        detail["margins"] = dict(zip(labels, margins))
    x = _combine(margins, st.require)
    return x, x, detail


def _each_bound(st: Statement) -> bool:
    """A bound that holds at each ``over`` combination (x is the worst excess), not on an aggregate."""
    return st.kind == "bound" and st.aggregate is None and len(st.terms) > 1


def region(st: Statement) -> tuple[float, float]:
    """What the measurement states, in the units of x: value ± tolerance, the bounds (the worst
    excess ≤ 0 for a bound at each combination), a positive margin for a pattern."""
    if st.kind in ("value", "change", "ratio"):
        return st.value - st.tolerance, st.value + st.tolerance
    if st.kind == "bound":
        if _each_bound(st):
            return -math.inf, 0.0
        return (st.lower if st.lower is not None else -math.inf, st.upper if st.upper is not None else math.inf)
    return 0.0, math.inf


def measurement_uncertainty(st: Statement) -> float:
    """Standard uncertainty of the measured side: the reading (tolerance / √3, uniform) and the
    field's run-to-run spread (``measurement_sigma``) in quadrature."""
    return math.hypot(st.tolerance / math.sqrt(3.0), st.measurement_sigma or 0.0)


def stated_direction(st: Statement) -> float:
    """+1 / −1 where the statement states a change of that sign (a change or ratio with a non-zero
    value, a bound on a change that excludes zero), else 0."""
    if st.term_kind == "level" or st.kind == "pattern":
        return 0.0
    if st.kind in ("change", "ratio"):
        return float(np.sign(st.value))
    if st.lower is not None and st.lower > 0:
        return 1.0
    if st.upper is not None and st.upper < 0 and not st.absolute:
        return -1.0
    return 0.0


def judge_value(st: Statement, x: float, shown: float, sigma_mean: float, detail: dict | None = None,
                k: float = K_COVERAGE, reason: str = "") -> StatementResult:
    """The verdict on a model value ``x`` (``shown`` to the reader) with standard error ``sigma_mean``
    (see the module docstring)."""
    detail = dict(detail or {})
    lo, hi = region(st)
    u = measurement_uncertainty(st)
    sm = sigma_mean if math.isfinite(sigma_mean) else 0.0
    sigma = math.hypot(u, sm)
    if not math.isfinite(x):
        why = reason or ("the model has no value here" + (" (no peak in the search window)"
                                                          if "peak" in st.quantity.measure else ""))
        return StatementResult(st, x, shown, sigma_mean, u, sigma, (lo, hi), math.nan, False, None, detail, why)
    if st.kind == "pattern":
        if sigma > 0:
            z = max(0.0, k - x / sigma)
        else:
            z = 0.0 if x > 0 else Z_CAP
        return StatementResult(st, x, shown, sigma_mean, u, sigma, (lo, hi), z, bool(z == 0.0), None, detail,
                               reason)
    if st.kind in ("value", "change", "ratio"):
        error = x - st.value
    else:
        error = x - hi if x > hi else (x - lo if x < lo else 0.0)
    z = error / sigma if sigma > 0 else (0.0 if error == 0 else math.copysign(math.inf, error))
    agree = bool(abs(z) <= k + 1e-12)
    direction = None
    sign = stated_direction(st)
    if sign:
        direction = bool(sign * shown > k * sm)
        if not direction:
            reason = reason or (f"the model's change ({shown:+.3g} {st.units}) is not beyond k = {k:g} of its "
                                f"standard errors ({sm:.2g}) in the stated direction")
        agree = agree and direction
    return StatementResult(st, x, shown, sigma_mean, u, sigma, (lo, hi), z, agree, direction, detail, reason)


# ------------------------------------------------------------------------------------------
# evaluation over an ensemble of seeds
# ------------------------------------------------------------------------------------------
class Ensemble:
    """The model's runs: ``runs[condition]`` is a list over seeds (``None`` where a run failed).

    Parameters
    ----------
    runs : Mapping of Condition to sequence of RunSummary or None
        Per condition the summary of each seed's run, ``None`` where it failed; a position holds
        the same seed at every condition.
    lengths : Mapping of str to float
        Wavelengths (m) of the speed-proportional features (:func:`~.measures.feature_lengths_m`).
    failures : Mapping of Condition to sequence of str, optional
        Per condition the messages of its failed runs.
    terrain_groups : Mapping of Condition to object, optional
        Conditions with the same key share their terrain for a seed, so one-run draws pick
        distinct seeds for them (default: every condition its own).
    speed_factors : Mapping of float to float, optional
        Ground-speed factor (true / set speed) per set speed the runs were simulated at: the
        speed-proportional search windows sit at the simulated speed (default 1).
    """

    def __init__(self, runs: Mapping[Condition, Sequence[RunSummary | None]], lengths: Mapping[str, float],
                 *, failures: Mapping[Condition, Sequence[str]] | None = None,
                 terrain_groups: Mapping[Condition, object] | None = None,
                 speed_factors: Mapping[float, float] | None = None):
        self.runs = {c: list(v) for c, v in runs.items()}
        self.lengths = dict(lengths)
        self.failures = {c: list(v) for c, v in (failures or {}).items()}
        self.terrain_groups = dict(terrain_groups or {})
        self.speed_factors = {float(v): float(f) for v, f in (speed_factors or {}).items()}
        self._cache: dict = {}

    @property
    def n_seeds(self) -> int:
        return max((len(v) for v in self.runs.values()), default=0)

    def ok(self, c: Condition) -> list[RunSummary]:
        return [r for r in self.runs.get(c, []) if r is not None]

    def mean(self, c: Condition, leave_out: int | None = None) -> RunSummary:
        key = (c, leave_out)
        if key not in self._cache:
            runs = [r for i, r in enumerate(self.runs[c]) if r is not None and i != leave_out]
            if not runs:
                raise _NoRun(c)
            self._cache[key] = mean_summary(runs)
        return self._cache[key]

    def simulated(self, c: Condition) -> Condition:
        """The condition as simulated: its speed times the ground-speed factor at that set speed."""
        k = self.speed_factors.get(float(c.speed_mps), 1.0)
        return c if k == 1.0 else replace(c, speed_mps=c.speed_mps * k)

    def evaluate(self, st: Statement, *, k: float = K_COVERAGE, spread: RunSpread | None = None) -> StatementResult:
        """One statement judged on these runs (``spread``: fixed standard errors, see :class:`RunSpread`)."""
        missing = [c for c in st.conditions if not self.ok(c)]
        if missing:
            why = "; ".join(f"{c.label()}: " + ("; ".join(self.failures.get(c, [])) or "not simulated")
                            for c in missing)
            return judge_value(st, math.nan, math.nan, math.nan, k=k, reason=f"no model run: {why}")
        if st.quantity.across_seeds:
            return self._evaluate_spread(st, k)
        x, shown, detail = statement_x(st, self.mean, self.lengths, self.simulated)
        if spread is not None and st.id in spread:
            n_runs = min(len(self.ok(c)) for c in st.conditions)
            return judge_value(st, x, shown, spread.sigma_single(st.id) / math.sqrt(n_runs), detail, k)
        jack = [statement_x(st, lambda c, i=i: self.mean(c, leave_out=i), self.lengths, self.simulated)[0]
                for i in range(self.n_seeds) if all(len(self.ok(c)) > 1 for c in st.conditions)]
        return judge_value(st, x, shown, _jackknife(jack), detail, k)

    def joint_draws(self, statements: Sequence[Statement], draws: int = 400, seed: int = 0) -> np.ndarray:
        """``(draws, statements)``: each statement's x with one run per condition, the same runs for
        every statement of a draw (so statements that share a condition are correlated as measured
        ones would be), distinct seeds for runs that share their terrain."""
        conds = sorted({c for st in statements for c in st.conditions})
        if any(len(self.ok(c)) < 2 for c in conds):
            return np.full((draws, len(statements)), math.nan)
        rng = np.random.default_rng(seed)
        groups: dict = {}
        for c in conds:
            groups.setdefault(self.terrain_groups.get(c, c), []).append(c)
        out = np.empty((draws, len(statements)))
        for d in range(draws):
            pick = {}
            for members in groups.values():
                for c, i in zip(members, _distinct(rng, [len(self.ok(m)) for m in members])):
                    pick[c] = self.ok(c)[i]
            out[d] = [statement_x(st, pick.__getitem__, self.lengths, self.simulated)[0]
                      if not st.quantity.across_seeds else math.nan for st in statements]
        return out

    def _evaluate_spread(self, st: Statement, k: float) -> StatementResult:
        c = st.terms[0][0].at
        runs = self.ok(c)
        value, spread, n_sets = spread_over_runs(st.quantity, runs)
        if not math.isfinite(value):
            return judge_value(st, math.nan, math.nan, math.nan, k=k,
                               reason=f"needs at least {st.quantity.n_runs} model runs (seeds) at {c.label()}, "
                                      f"has {len(runs)}")
        n_independent = max(len(runs) / st.quantity.n_runs, 1.0)
        sigma_mean = spread / math.sqrt(n_independent) if math.isfinite(spread) else math.nan
        return judge_value(st, value, value, sigma_mean, {"subsets": n_sets}, k)


@dataclass(frozen=True)
class RunSpread:
    """The spread of one model run, per statement, estimated once from a larger ensemble.

    ``sigma_one_run[i]`` is the standard deviation of statement ``ids[i]``'s x over single runs of
    the simulated length, ``correlation`` between the statements (joint draws), from ``n_seeds``
    seeds.  Given to :meth:`Ensemble.evaluate` (or a
    :class:`~drillrig.reference.target.ReferenceTarget`) it replaces the jackknife: the standard
    error of a model ensemble of n runs per condition is ``sigma_one_run / sqrt(n)``.  Fixed
    weights make a calibration's objective smooth and do not let two seeds that happen to agree
    weigh a statement up.  (:mod:`drillrig.diagnosis.reference` draws replicate measurements
    from it.)"""

    ids: tuple[str, ...]
    sigma_one_run: np.ndarray
    correlation: np.ndarray
    n_seeds: int

    def __contains__(self, sid: str) -> bool:
        return sid in self.ids and math.isfinite(self.sigma_single(sid))

    def sigma_single(self, sid: str) -> float:
        return float(self.sigma_one_run[self.ids.index(sid)])

    @classmethod
    def estimate(cls, ensemble: Ensemble, statements: Sequence[Statement], draws: int = 400,
                 seed: int = 0) -> RunSpread:
        x = ensemble.joint_draws(statements, draws, seed)
        ok = np.isfinite(x)
        sd = np.array([np.std(x[ok[:, j], j], ddof=1) if ok[:, j].sum() > 2 else math.nan
                       for j in range(x.shape[1])])
        mean = np.array([np.mean(x[ok[:, j], j]) if ok[:, j].any() else 0.0 for j in range(x.shape[1])])
        z = np.where(ok, (x - mean) / np.where(sd > 0, sd, 1.0), 0.0)
        corr = (z.T @ z) / max(x.shape[0] - 1, 1)
        np.fill_diagonal(corr, 1.0)
        return cls(tuple(st.id for st in statements), sd, np.clip(corr, -1.0, 1.0), ensemble.n_seeds)

    def to_json(self) -> dict:
        return {"ids": list(self.ids), "sigma_one_run": [_num(v) for v in self.sigma_one_run],
                "correlation": [[_num(v) for v in row] for row in self.correlation], "n_seeds": self.n_seeds}

    @classmethod
    def from_json(cls, d: Mapping) -> RunSpread:
        return cls(tuple(d["ids"]), np.array([math.nan if v is None else v for v in d["sigma_one_run"]], float),
                   np.array([[math.nan if v is None else v for v in row] for row in d["correlation"]], float),
                   int(d["n_seeds"]))


def duration_scale(st: Statement, durations_s: Mapping, measured_s: Mapping) -> float:
    """sqrt(T_model / T_measured) over the statement's conditions where the model's runs are
    shorter than the measured ones: the spread of one measured run from that of one model run
    (the variance of a time average falls as 1/T)."""
    ratios = [min(durations_s[c] / measured_s[c], 1.0) for c in st.conditions
              if durations_s.get(c) and measured_s.get(c)]
    return math.sqrt(float(np.mean(ratios))) if ratios else 1.0


def _distinct(rng: np.random.Generator, sizes: Sequence[int]) -> list[int]:
    """One index per member, distinct across members where their sizes allow."""
    n = min(sizes)
    order = list(rng.permutation(n))
    return [order[j % n] if j < n else int(rng.integers(s)) for j, s in enumerate(sizes)]


def _jackknife(values: Sequence[float]) -> float:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    n = v.size
    if n < 2:
        return math.nan
    return float(math.sqrt((n - 1) / n * np.sum((v - v.mean()) ** 2)))


class _NoRun(LookupError):
    pass


def evaluate_all(statements: Sequence[Statement], ensemble: Ensemble, *, k: float = K_COVERAGE,
                 spread: RunSpread | None = None) -> list[StatementResult]:
    """Every statement judged on ``ensemble``."""
    return [ensemble.evaluate(st, k=k, spread=spread) for st in statements]
