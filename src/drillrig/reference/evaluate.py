"""Judge a model statement by statement: its value, its uncertainty, agree or disagree.

Every statement is reduced to one number ``x`` the model gives, compared with an
acceptance region ``[lo, hi]`` the measurement allows:

=========================  =======================================  ==========================
kind                       x                                         region
=========================  =======================================  ==========================
value / change / ratio     the term (aggregated over ``over``)       value ± tolerance
bound, aggregated          the aggregate                             [lower − tol, upper + tol]
bound at each combination  the worst excess max_i(lower − t_i,       (−∞, tol]
                           t_i − upper)
pattern                    the margin of the relation (> 0: holds)   [−tol, ∞)
=========================  =======================================  ==========================

Pattern margins, per ``over`` combination: ``positive`` t, ``negative`` −t; ``increasing``
min_j(t_{j+1} − t_j) along the axis, ``decreasing`` min_j(t_j − t_{j+1}); ``largest_at``
t_where − max(others), ``smallest_at`` min(others) − t_where; ``largest_step`` the named
step minus the largest other step; ``less_than`` t_than − t, ``greater_than`` t − t_than.
``require: all`` takes the smallest margin over the combinations, ``majority`` the one that
more than half of them exceed.

Uncertainty (model units of x):

* ``sigma_mean`` — of the model's value, the ensemble over seeds: the jackknife over seeds
  (x recomputed with each seed left out of every condition's ensemble), so pairing between
  conditions (common terrain seeds) and any non-linearity (ratios, peaks of a mean PSD,
  minima over combinations) are propagated as they are;
* ``sigma_run`` — of one measurement: a measured value comes from one field run per
  condition, so it scatters about its expectation as much as a single model run of the
  same length does.  Estimated by drawing one seed per condition (distinct seeds for runs
  that would share their terrain) and recomputing x; when the model runs are shorter than
  the measured ones, scaled by sqrt(T_model / T_measured) (the variance of a time average
  falls as 1/T);
* the statement's ``measurement_sigma``, where the thesis quantifies its own run-to-run
  spread, replaces ``sigma_run`` when it is larger.

``sigma = sqrt(sigma_mean² + max(sigma_run, measurement_sigma)²)``, and the statement
**agrees** when the distance of x outside the region is at most ``k sigma`` (k = 2 by
default, about 95 % for a Gaussian).  A statement whose x is undefined (no peak where the
statement has one, a failed model run) disagrees, with the reason said.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from drillrig.reference.measures import RunSummary, mean_summary, measure, spread_over_runs
from drillrig.reference.schema import Condition, Statement, Term

K_COVERAGE = 2.0
MC_DRAWS = 200

Getter = Callable[[Condition], RunSummary]


@dataclass(frozen=True)
class StatementResult:
    """The model's side of one statement and the verdict.

    Built by :meth:`Ensemble.evaluate`; see the module docstring for ``x``, the region and the
    uncertainties.  Values are in the statement's units (a pattern's: its margin's).

    Parameters
    ----------
    statement : Statement
        The statement judged.
    model : float
        The ``x`` compared with the region (NaN: the model has no value here).
    shown : float
        The value a reader compares with the measurement (``model``, or a bound's worst term).
    sigma_mean : float
        Standard uncertainty of ``model`` from the ensemble over seeds.
    sigma_run : float
        Standard deviation of ``x`` from one run per condition (the spread of one measurement).
    sigma : float
        The combined standard uncertainty.
    region : (float, float)
        The acceptance region ``(lo, hi)`` the measurement allows.
    distance : float
        Of ``model`` outside the region (0 inside).
    agree : bool
        ``distance`` is at most ``k sigma``.
    detail : dict, default {}
        The terms behind ``model``: ``values`` per ``over`` combination (and ``along`` entry),
        ``than``, ``margins``, ``worst`` or ``subsets``, where they apply.
    reason : str, default ""
        Why the model has no value or did not run, if so.
    """

    statement: Statement
    model: float                       # the x compared (see the module docstring)
    shown: float                       # the value a reader compares with the measurement (= model, or the worst t)
    sigma_mean: float
    sigma_run: float
    sigma: float
    region: tuple[float, float]
    distance: float                    # of x outside the region, in the statement's units
    agree: bool
    detail: dict = field(default_factory=dict)
    reason: str = ""

    @property
    def inside(self) -> bool:
        """The model's value itself lies in the region (not only within its uncertainty)."""
        return bool(self.distance == 0.0)

    @property
    def verdict(self) -> str:
        """``agree`` (inside the region), ``agree within uncertainty`` or ``disagree``."""
        if not self.agree:
            return "disagree"
        return "agree" if self.inside else "agree within uncertainty"

    @property
    def z(self) -> float:
        """Distance outside the region in combined standard uncertainties."""
        return self.distance / self.sigma if self.sigma > 0 else (0.0 if self.distance == 0 else math.inf)

    def to_json(self) -> dict:
        s = self.statement
        return {"id": s.id, "group": s.group, "set": s.set, "basis": s.basis, "kind": s.kind, "section": s.section,
                "figure": s.figure, "quote": s.quote, "quantity": s.quantity.describe(), "units": s.units,
                "measured": s.measured_text(), "value": s.value, "lower": s.lower, "upper": s.upper,
                "tolerance": s.tolerance, "relation": s.relation, "measurement_sigma": s.measurement_sigma,
                "model": _num(self.model), "shown": _num(self.shown), "sigma_mean": _num(self.sigma_mean),
                "sigma_run": _num(self.sigma_run), "sigma": _num(self.sigma),
                "region": [_num(self.region[0]), _num(self.region[1])], "distance": _num(self.distance),
                "z": _num(self.z), "agree": self.agree, "verdict": self.verdict, "detail": _plain(self.detail),
                "reason": self.reason,
                "note": s.note}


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


def _plain(x):
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_plain(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return _num(x)
    return x


# ------------------------------------------------------------------------------------------
# the number a statement reduces to
# ------------------------------------------------------------------------------------------
def term_value(st: Statement, t: Term, get: Getter, lengths: Mapping[str, float]) -> float:
    q = st.quantity
    if t.kind == "level":
        v = measure(q, get(t.at), t.at, lengths)
    else:
        a, b = measure(q, get(t.frm), t.frm, lengths), measure(q, get(t.to), t.to, lengths)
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


def statement_x(st: Statement, get: Getter, lengths: Mapping[str, float]) -> tuple[float, float, dict]:
    """(x, shown, detail) of a statement on the summaries ``get`` returns (one per condition)."""
    rows = [[term_value(st, t, get, lengths) for t in row] for row in st.terms]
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
    thans = [[term_value(st, t, get, lengths) for t in row] for row in st.than_terms] or [None] * len(rows)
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


def region(st: Statement) -> tuple[float, float]:
    tol = st.tolerance
    if st.kind in ("value", "change", "ratio"):
        return st.value - tol, st.value + tol
    if st.kind == "bound":
        if st.aggregate is not None or len(st.terms) == 1:
            return (st.lower - tol if st.lower is not None else -math.inf,
                    st.upper + tol if st.upper is not None else math.inf)
        return -math.inf, tol
    return -tol, math.inf


# ------------------------------------------------------------------------------------------
# evaluation over an ensemble of seeds
# ------------------------------------------------------------------------------------------
class Ensemble:
    """The model's runs: ``runs[condition]`` is a list over seeds (``None`` where a run failed).

    ``failures[condition]`` holds the messages of failed runs; ``durations_s`` the simulated
    length and ``measured_s`` the measured one (for scaling the spread of one run).

    Parameters
    ----------
    runs : Mapping of Condition to sequence of RunSummary or None
        Per condition the summary of each seed's run, ``None`` where it failed; a position holds
        the same seed at every condition.
    lengths : Mapping of str to float
        Wavelengths (m) of the speed-proportional features (:func:`~.measures.feature_lengths_m`).
    failures : Mapping of Condition to sequence of str, optional
        Per condition the messages of its failed runs.
    durations_s : Mapping of Condition to float, optional
        Simulated duration per condition (s).
    measured_s : Mapping of Condition to float or None, optional
        Measured run duration per condition (s), where the reference says.
    terrain_groups : Mapping of Condition to object, optional
        Conditions with the same key share their terrain for a seed, so one-run draws pick
        distinct seeds for them (default: every condition its own).
    """

    def __init__(self, runs: Mapping[Condition, Sequence[RunSummary | None]], lengths: Mapping[str, float],
                 *, failures: Mapping[Condition, Sequence[str]] | None = None,
                 durations_s: Mapping[Condition, float] | None = None,
                 measured_s: Mapping[Condition, float | None] | None = None,
                 terrain_groups: Mapping[Condition, object] | None = None):
        self.runs = {c: list(v) for c, v in runs.items()}
        self.lengths = dict(lengths)
        self.failures = {c: list(v) for c, v in (failures or {}).items()}
        self.durations_s = dict(durations_s or {})
        self.measured_s = dict(measured_s or {})
        self.terrain_groups = dict(terrain_groups or {})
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

    def evaluate(self, st: Statement, *, k: float = K_COVERAGE, draws: int = MC_DRAWS, seed: int = 0,
                 spread: RunSpread | None = None) -> StatementResult:
        lo, hi = region(st)
        missing = [c for c in st.conditions if not self.ok(c)]
        if missing:
            why = "; ".join(f"{c.label()}: " + ("; ".join(self.failures.get(c, [])) or "not simulated")
                            for c in missing)
            return StatementResult(st, math.nan, math.nan, math.nan, math.nan, math.nan, (lo, hi), math.nan, False,
                                   reason=f"no model run: {why}")
        if st.quantity.across_seeds:
            return self._evaluate_spread(st, k, lo, hi)
        x, shown, detail = statement_x(st, self.mean, self.lengths)
        if spread is not None and st.id in spread:
            n_runs = min(len(self.ok(c)) for c in st.conditions)
            one_run = spread.sigma_single(st.id)
            return self._verdict(st, x, shown, one_run / math.sqrt(n_runs), one_run * self._scale(st), detail, k,
                                 lo, hi)
        n = self.n_seeds
        jack = [statement_x(st, lambda c, i=i: self.mean(c, leave_out=i), self.lengths)[0] for i in range(n)
                if all(len(self.ok(c)) > 1 for c in st.conditions)]
        sigma_mean = _jackknife(jack)
        sigma_run = self._run_spread(st, draws, seed)
        return self._verdict(st, x, shown, sigma_mean, sigma_run, detail, k, lo, hi)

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
            out[d] = [statement_x(st, pick.__getitem__, self.lengths)[0] if not st.quantity.across_seeds
                      else math.nan for st in statements]
        return out

    def _evaluate_spread(self, st: Statement, k, lo, hi) -> StatementResult:
        c = st.terms[0][0].at
        runs = self.ok(c)
        value, spread, n_sets = spread_over_runs(st.quantity, runs)
        if not math.isfinite(value):
            return StatementResult(st, math.nan, math.nan, math.nan, math.nan, math.nan, (lo, hi), math.nan, False,
                                   reason=f"needs at least {st.quantity.n_runs} model runs (seeds) at {c.label()}, "
                                          f"has {len(runs)}")
        n_independent = max(len(runs) / st.quantity.n_runs, 1.0)
        sigma_run = spread * self._scale(st) if math.isfinite(spread) else 0.0
        sigma_mean = spread / math.sqrt(n_independent) if math.isfinite(spread) else math.nan
        return self._verdict(st, value, value, sigma_mean, sigma_run, {"subsets": n_sets}, k, lo, hi)

    def _verdict(self, st, x, shown, sigma_mean, sigma_run, detail, k, lo, hi) -> StatementResult:
        if not math.isfinite(x):
            reason = "the model has no value here" + (" (no local peak in the search window)"
                                                      if "peak" in st.quantity.measure else "")
            return StatementResult(st, x, shown, sigma_mean, sigma_run, math.nan, (lo, hi), math.nan, False, detail,
                                   reason)
        spread = max(sigma_run if math.isfinite(sigma_run) else 0.0, st.measurement_sigma or 0.0)
        sm = sigma_mean if math.isfinite(sigma_mean) else 0.0
        sigma = math.hypot(sm, spread)
        distance = max(lo - x, x - hi, 0.0)
        return StatementResult(st, x, shown, sigma_mean, sigma_run, sigma, (lo, hi), distance,
                               bool(distance <= k * sigma + 1e-12), detail)

    def _scale(self, st: Statement) -> float:
        return duration_scale(st, self.durations_s, self.measured_s)

    def _run_spread(self, st: Statement, draws: int, seed: int) -> float:
        conds = st.conditions
        if any(len(self.ok(c)) < 2 for c in conds):
            return math.nan
        rng = np.random.default_rng(seed)
        groups: dict = {}
        for c in conds:
            groups.setdefault(self.terrain_groups.get(c, c), []).append(c)
        xs = []
        for _ in range(draws):
            pick = {}
            for members in groups.values():
                for c, i in zip(members, _distinct(rng, [len(self.ok(m)) for m in members])):
                    pick[c] = self.ok(c)[i]
            xs.append(statement_x(st, pick.__getitem__, self.lengths)[0])
        xs = np.asarray(xs, dtype=float)
        xs = xs[np.isfinite(xs)]
        return float(np.std(xs, ddof=1)) * self._scale(st) if xs.size > 2 else math.nan


@dataclass(frozen=True)
class RunSpread:
    """The spread of one model run, per statement, estimated once from a larger ensemble.

    ``sigma_one_run[i]`` is the standard deviation of statement ``ids[i]``'s x over single runs of
    the simulated length (not yet scaled to the measured length), ``correlation`` between the
    statements (joint draws), from ``n_seeds`` seeds.  Given to :meth:`Ensemble.evaluate` (or a
    :class:`~drillrig.reference.target.ReferenceTarget`) it replaces the per-evaluation estimates:
    the spread of one measured run is ``sigma_one_run`` scaled to the measured length, the model
    ensemble's is ``sigma_one_run / sqrt(n)`` for n runs per condition.  Fixed weights make a
    calibration's objective smooth and do not let two seeds that happen to agree weigh a statement up."""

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
    shorter than the measured ones: the spread of one measured run from that of one model run."""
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
                 draws: int = MC_DRAWS, spread: RunSpread | None = None) -> list[StatementResult]:
    """Every statement judged on ``ensemble`` (statement i's draws are seeded by i, so reruns match)."""
    return [ensemble.evaluate(st, k=k, draws=draws, seed=i, spread=spread) for i, st in enumerate(statements)]
