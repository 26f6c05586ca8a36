"""The next run: the conditions that most raise the power to tell the leading candidates apart, or to
show a candidate these runs cannot (issue 28 §3).  ``diagnose(..., plan_runs=2)``, ``diagnose --plan``.

A diagnosis leaves two kinds of open question (:func:`open_questions`): candidates it does not tell
apart (the one a round took, or its first-ranked significant one, and those whose gain falls short
of it by less than the threshold, significant or not: :func:`leading_candidates`), and candidates
these runs cannot show at any strength of their range (found less than half the time at its end,
the power statement's "cannot show").

A planned run is one unit more.  Its model is simulated at the planned conditions as the measured
runs' was (the round's calibrated baseline and its Jacobian, each candidate in question on its grid,
the diagnosis' terrain seeds), and its null data sets at fresh seeds, each as long as the planned
steady window.  Its data under a hypothesis are those null data with the candidate's signature at
the strength the measured runs fitted added — the power statement's construction
(:func:`drillrig.comparison.effect_test.detection_rates`) — beside the measured runs as they are.  So
a plan's power is the power statement's machinery, conditional on what is already measured:

- *tell apart*: each of the two leading candidates taken in turn as the truth, the share of data
  sets on which it passes the threshold and beats every other candidate — the one the diagnosis
  would take (:func:`~drillrig.comparison.effect_test.separation_rates`; beating them by the threshold
  too, so that the diagnosis no longer says they are not told apart, is said beside it); the
  plan's power is the least of the two: whichever is true, it is taken;
- *show*: the detection rate at the strongest value of the range, with the planned run and without.

The threshold is the diagnosis' own rule, the (1 − alpha) quantile of the largest statistic over
every candidate of the round, on the null data of the measured and the planned runs together, and
the truth must beat every other candidate by it.  Every candidate's grid at every planned condition
would cost a diagnosis again, so the conditions are first screened on the candidates in question
alone (a smaller family: a lower threshold, so an upper bound of the power), and the best
:data:`VERIFY_AT_MOST` are judged on the whole family; the proposals are among those.

The planned conditions are the corners of the thesis' test matrix (its lowest and highest speed, both
pressures, both depths: :func:`drillrig.simulation.test_matrix`), each as long as the longest measured
steady window.  The best run is proposed, then the best second beside it (the same conditions again
is a run twice as long, or a repeat; two at a condition the runs lack are what an effect seen only
there needs, since the statistic holds out one run at a time); the second costs no simulation more.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from drillrig.comparison import effect_test
from drillrig.comparison.model_pool import Failure
from drillrig.comparison.targets import MeasuredRun, SpectralTarget
from drillrig.utils.errors import DrillrigError

SHOW_AT_MOST = 3            # "cannot show" questions planned for (the first-ranked), each costs its grid per condition
VERIFY_AT_MOST = 3          # planned conditions judged on the whole family, after the screen on the question's
PLAN_SEED_OFFSET = 700_000  # the planned runs' null data seeds, past the diagnosis' own


@dataclass(frozen=True)
class Question:
    """What the runs leave open: ``tell_apart`` the ``candidates`` (the first the one the round took), or
    ``show`` the one candidate; asked on the model of round ``round_index``."""

    kind: str
    candidates: tuple[str, ...]
    round_index: int

    def text(self) -> str:
        if self.kind == "tell_apart":
            return f"tell {self.candidates[0]} from {', '.join(self.candidates[1:])}"
        return f"show {self.candidates[0]}"


@dataclass(frozen=True)
class PlannedConditions:
    speed_mps: float
    pressure_kpa: float
    depth_mm: float
    duration_s: float

    def text(self) -> str:
        return f"{self.speed_mps:g} m/s, {self.pressure_kpa:g} kPa, {self.depth_mm:g} mm, {self.duration_s:g} s steady"


@dataclass
class Proposal:
    """One or two planned runs and the power they give each question (``powers``: per question, its
    ``power``, and per hypothesis the rates; ``without`` for a ``show`` question)."""

    runs: list[PlannedConditions]
    powers: list[dict]
    score: float                    # the mean power over the questions
    told_apart: float = float("nan")  # over tell-apart questions, the mean least share told apart by the threshold
    screened: bool = False          # judged on the question's candidates only (an upper bound of the power)
    commands: list[str] = field(default_factory=list)

    def to_json(self) -> dict:
        return {"runs": [vars(r) for r in self.runs], "powers": self.powers, "score": self.score,
                "told_apart": self.told_apart, "screened": self.screened, "commands": self.commands}


@dataclass
class Plan:
    """The next run(s) (:attr:`proposals`: the best run, then it with the best second), every planned
    condition's own power (:attr:`singles`), the questions and how many null data sets made each power."""

    questions: list[Question]
    proposals: list[Proposal]
    singles: list[Proposal]
    replicates: int
    failed: dict = field(default_factory=dict)     # planned conditions the model could not run, and why

    def sentences(self) -> list[str]:
        if not self.questions:
            return ["Nothing open to plan for: no candidate taken is left untold apart from another, and these runs "
                    "can show every candidate somewhere in its range."]
        out = []
        for k, p in enumerate(self.proposals):
            said = "; ".join(_power_text(w) for w in p.powers)
            if k == 0:
                out.append(f"The next run: {p.runs[0].text()}: {said} (from {self.replicates} null data sets of "
                           f"each planned run, beside the runs as measured).")
            else:
                again = " again (as good as one run twice as long)" if p.runs[1] == p.runs[0] else ""
                out.append(f"With a second run at {p.runs[1].text()}{again}: {said}.")
        if self.proposals and self.proposals[0].commands:
            out.append(f"Simulate it with the model found: {self.proposals[0].commands[0]}")
        if len(self.proposals) > 1 and len(self.proposals[1].commands) > 1:
            out.append(f"and the second: {self.proposals[1].commands[1]}")
        out += [f"Not planned at {c}: the model fails there ({why})." for c, why in self.failed.items()]
        return out

    def to_json(self) -> dict:
        return {"questions": [{"kind": q.kind, "candidates": list(q.candidates), "round": q.round_index,
                               "text": q.text()} for q in self.questions],
                "proposals": [p.to_json() for p in self.proposals], "singles": [p.to_json() for p in self.singles],
                "replicates": self.replicates, "failed": self.failed, "sentences": self.sentences()}


def _power_text(w: dict) -> str:
    if w["kind"] == "tell_apart":
        return (f"{w['question']}: the true one taken in {100 * w['power']:.0f} % of data sets whichever it is, "
                f"and ahead of the other by the threshold in {100 * w['told_apart']:.0f} %")
    return f"{w['question']} in {100 * w['power']:.0f} % at its range's end (now {100 * w['without']:.0f} %)"


# ------------------------------------------------------------------------------------------
def leading_candidates(r) -> list[str]:
    """A round's two leading candidates: the one it took, else its first-ranked significant one, and the
    best other (not suspect, with a positive gain) short of it by less than the threshold — what chance
    alone gives one candidate, so these runs do not order the two, significant or not.  Empty when
    there is no such pair."""
    lead = r.winner or next((c for c in r.ranking if c.significant), None)
    if lead is None:
        return []
    near = [c.effect for c in r.ranking if c is not lead and not c.suspect and c.gain > 0
            and lead.gain - c.gain < r.threshold]
    return [lead.effect, near[0]] if near else []


def open_questions(rounds, selected: Sequence[str] = ()) -> list[Question]:
    """The questions a diagnosis leaves open (module docstring): each forward round's leading candidates
    (:func:`leading_candidates`); the candidates of the first round these runs cannot show at any
    strength (at most :data:`SHOW_AT_MOST`, the first-ranked), none of them selected."""
    out = [Question("tell_apart", tuple(leading_candidates(r)), i) for i, r in enumerate(rounds)
           if r.kind == "forward" and leading_candidates(r)]
    never = [c.effect for c in rounds[0].ranking
             if c.power is not None and not c.detectable and c.main_parameter and c.effect not in selected]
    return out + [Question("show", (name,), 0) for name in never[:SHOW_AT_MOST]]


def planned_conditions(target: SpectralTarget) -> list[PlannedConditions]:
    """The corners of the thesis' test matrix, as long as the longest measured steady window."""
    from drillrig.simulation import test_matrix

    matrix = test_matrix()
    speeds = sorted({c.speed_mps for c in matrix})
    duration = float(np.ceil(max(r.duration_s for r in target.runs)))
    return [PlannedConditions(v, p, d, duration) for v in (speeds[0], speeds[-1])
            for p in sorted({c.pressure_kpa for c in matrix}) for d in sorted({c.depth_mm for c in matrix})]


def planned_run(like: MeasuredRun, c: PlannedConditions, run_id: str) -> MeasuredRun:
    """A run not yet recorded, as a target's unit: its conditions and window, and a spectrum on ``like``'s
    axis and settings with its own Welch segment count (so its dof) — and unit PSDs, since it has no data:
    a plan reads only its model and null data.  Its path is ``like``'s: it will be recorded by the same
    instrument, so its null data go the route ``like``'s do (a raw run's through its instrument)."""
    from drillrig.processing import spectra

    s0 = like.spectrum
    n = spectra.n_welch_segments(int(round(c.duration_s * 100.0)), 100.0, s0.resolution_hz, s0.overlap)
    spectrum = replace(s0, psd={k: np.ones_like(v) for k, v in s0.psd.items()}, n_segments=n, run_id=run_id)
    return MeasuredRun(like.path, run_id, c.speed_mps, c.pressure_kpa, c.depth_mm, (0.0, c.duration_s), spectrum)


@dataclass
class PlannedUnit:
    """A planned run's model on one round: its linearised baseline, the candidates' grids, its null data,
    and each hypothesis simulated at the strength the measured runs fitted (``at_fit``: its signature
    is the model's there, not the emulator's — between grid points 3× apart a linear interpolation of
    ln PSD misreads an effect that adds power, and the power with it).  ``problem``: the planned run's
    own fitting problem (its simulations cached), for the grids :meth:`add` simulates later."""

    base: effect_test.Baseline
    log_x0: np.ndarray
    grids: dict
    replicates: np.ndarray
    at_fit: dict = field(default_factory=dict)
    problem: object = field(default=None, repr=False)
    z: np.ndarray = field(default=None, repr=False)

    def add(self, detail: dict, names: Sequence[str] = (), hypotheses: Sequence[str] = ()) -> dict[str, str]:
        """Simulate the grids of ``names`` (the round's values, from its ``detail``) and the ``hypotheses``
        at their fits, in one batch; returns the names the model failed at, with why (left out)."""
        from drillrig.simulation import get_effect

        p, z = self.problem, self.z

        def at(name, value):
            main = next(iter(get_effect(name).parameters), "")
            return p.problem.point(z, [(name, {main: float(value)} if main else {})])

        def grid_points(n):
            g = detail["grids"][n]
            return [p.problem.point(z) if i == g.off else at(n, v) for i, v in enumerate(g.values)]

        todo = [(self.grids, n, grid_points(n)) for n in names if n not in self.grids]
        todo += [(self.at_fit, n, [at(n, detail["fits"][n].value[0])]) for n in hypotheses if n not in self.at_fit]
        flat = p.curves([q for _, _, points in todo for q in points], "candidates at the planned run")
        k, failed = 0, {}
        for into, n, points in todo:
            got, k = flat[k:k + len(points)], k + len(points)
            bad = next((x for x in got if isinstance(x, Failure)), None)
            if bad is not None:
                failed[n] = str(bad)
                continue
            g = detail["grids"][n]
            into[n] = effect_test.Grid(n, g.values, np.array(got), g.off) if into is self.grids else np.array(got)
        return failed


def simulate_planned(problem, rnd, round_index: int, detail: dict, names: Sequence[str], c: PlannedConditions,
                     index: int, target: SpectralTarget, n_replicates: int) -> PlannedUnit:
    """The planned run ``c`` (the ``index``-th planned condition) on the model of round ``rnd`` (its
    calibration and effects; the grids of ``names`` from its ``detail``, each also at its fit): raises
    :class:`DrillrigError` when the model fails there."""
    from drillrig.diagnosis.selection import DiagnosisProblem

    cal = rnd.calibration
    run = planned_run(target.runs[-1], c, f"planned_{index + 1}")
    planned = SpectralTarget([run], signals=target.signals, band_of_interest_hz=target.band_of_interest_hz,
                             max_duration_s=target.max_duration_s, speed_factor=float(np.mean(target.speed_factors)),
                             null_route=target.null_route)
    p = DiagnosisProblem(planned, cal.base, cal.priors, problem.settings, problem.pool, rnd.model_effects)
    z = np.asarray(cal.z, dtype=float)
    (x0,) = p.curves([p.problem.point(z)], "planned run")
    if isinstance(x0, Failure):
        raise DrillrigError(str(x0))
    base = p.baseline(z)
    first_seed = problem.settings.null_first_seed + PLAN_SEED_OFFSET + 10_000 * index + 1_000 * round_index
    unit = PlannedUnit(base, x0, {}, p.null_data(p.problem.point(z), n_replicates, first_seed), problem=p, z=z)
    failed = unit.add(detail, names, names)
    if failed:
        raise DrillrigError("; ".join(f"{n}: {why}" for n, why in failed.items()))
    return unit


def question_power(q: Question, detail: dict, y: np.ndarray, units: Sequence[tuple[PlannedUnit, int]],
                   alpha: float, n: int, family: Sequence[str] | None = None) -> dict:
    """The power of question ``q`` with the planned ``units`` (each with the shift of its null data sets,
    so a repeat draws other ones) beside the measured runs ``y`` (module docstring).  ``family``: the
    candidates whose largest statistic sets the threshold and any of which the truth must beat
    (default the question's own; those without a grid at every planned run are left out)."""
    names = [f for f in (family or q.candidates) if all(f in u.grids for u, _ in units)]
    names = list(q.candidates) + [f for f in names if f not in q.candidates]
    base, x0 = detail["base"], detail["x0"]
    grids = [detail["grids"][name] for name in names]
    measured_reps = detail["replicates"][:n]
    new_reps = [np.roll(u.replicates, shift, axis=0)[:n] for u, shift in units]
    m = min([measured_reps.shape[0]] + [r.shape[0] for r in new_reps])
    measured_reps, new_reps = measured_reps[:m], [r[:m] for r in new_reps]
    for u, _ in units:
        base, x0 = base.joined(u.base), np.concatenate([x0, u.log_x0])
        grids = [g.joined(u.grids[g.name]) for g in grids]
    null = np.concatenate([measured_reps, *new_reps], axis=1)
    thr = effect_test.threshold(effect_test.null_gains(null, base, grids, x0), alpha)
    out = {"kind": q.kind, "question": q.text(), "replicates": int(m), "threshold": thr.value, "family": names}
    if q.kind == "tell_apart":
        rates = {}
        for t, name in enumerate(q.candidates):
            u_fit = detail["fits"][name].u[:1]
            made = [r + effect_test.effect_signature(u.base, u.grids[name], u_fit, log_x=u.at_fit.get(name))[0]
                    for (u, _), r in zip(units, new_reps)]
            ys = np.concatenate([np.broadcast_to(y, (m,) + y.shape), *made], axis=1)
            rates[name] = effect_test.separation_rates(ys, base, grids, thr, t, x0)
        return {**out, "power": min(r["wins"] for r in rates.values()),
                "told_apart": min(r["told_apart"] for r in rates.values()), "rates": rates}
    g = grids[0]
    end = np.array([float(g.values.size - 1 if g.off == 0 else 0)])
    measured_grids = [detail["grids"][name] for name in names]
    thr_now = effect_test.threshold(effect_test.null_gains(measured_reps, detail["base"], measured_grids,
                                                           detail["x0"]), alpha)
    return {**out, "power": float(effect_test.detection_rates(null, base, g, thr, end)[0]),
            "without": float(effect_test.detection_rates(measured_reps, detail["base"], measured_grids[0], thr_now,
                                                         end)[0])}


def simulate_command(problem, final_z, c: PlannedConditions, out: str) -> str:
    """The ``drillrig simulate`` of a planned run with the model a diagnosis found (its calibrated values
    and its effects at their fits)."""
    from drillrig.simulation.effects import effect_spec_text
    from drillrig.utils.shell import shell_command

    point = problem.problem.point(np.asarray(final_z, dtype=float))
    argv = ["drillrig", "simulate", "--speed", f"{c.speed_mps:g}", "--pressure", f"{c.pressure_kpa:g}",
            "--depth", f"{c.depth_mm:g}", "--duration", f"{c.duration_s:g}"]
    origin = str(problem.problem.base.origin or "")
    if origin and not origin.endswith("plotdrill.yaml"):
        argv += ["--params", origin]
    for k, v in point.overrides:
        argv += ["--set", f"{k}={v:.6g}"]
    for name, params in point.effect_list():
        argv += ["--effect", effect_spec_text(name, params)]
    return shell_command(argv + ["--out", out])


def plan_next_runs(selection, target: SpectralTarget, n_runs: int = 2) -> Plan:
    """The next run (and, with ``n_runs=2``, the second beside it) for the open questions of a
    :class:`~.selection.Selection` on ``target``'s runs (module docstring)."""
    rounds, details, problem = selection.rounds, selection.details, selection.problem
    s = problem.settings
    from drillrig.diagnosis.selection import selected_candidates

    questions = open_questions(rounds, [c.effect for c in selected_candidates(rounds)])
    n = max(s.power_replicates, 19)
    if not questions:
        return Plan([], [], [], n)
    conditions = planned_conditions(target)
    by_round: dict[int, list[str]] = {}
    for q in questions:
        by_round.setdefault(q.round_index, [])
        by_round[q.round_index] += [c for c in q.candidates if c not in by_round[q.round_index]]
    units: dict[tuple[int, int], PlannedUnit] = {}
    failed = {}
    for k, c in enumerate(conditions):
        for r, names in by_round.items():
            try:
                units[k, r] = simulate_planned(problem, rounds[r], r, details[r], names, c, k, target, n)
            except DrillrigError as e:
                failed[c.text()] = str(e)
    ok = [k for k in range(len(conditions)) if all((k, r) in units for r in by_round)]
    if not ok:
        return Plan(questions, [], [], n, failed)
    y = problem.y

    def evaluate(ks: Sequence[int], family: bool) -> Proposal:
        powers = []
        for q in questions:
            planned = [(units[k, q.round_index], i) for i, k in enumerate(ks)]     # a repeat: other null data
            every = list(details[q.round_index]["grids"]) if family else None
            powers.append(question_power(q, details[q.round_index], y, planned, s.alpha, n, every))
        apart = [w["told_apart"] for w in powers if w["kind"] == "tell_apart"]
        return Proposal([conditions[k] for k in ks], powers, float(np.mean([w["power"] for w in powers])),
                        float(np.mean(apart)) if apart else float("nan"), screened=not family)

    def rank(p: Proposal):
        """Best first: the power, then how often the truth is ahead by the threshold too."""
        return -p.score, -np.nan_to_num(p.told_apart)

    # screen every condition on the candidates in question (alone, then twice: an effect seen at one
    # condition only needs two runs there, the statistic holding out one run at a time), then judge the
    # best few on the whole family
    alone = {k: evaluate([k], False) for k in ok}
    twice = {k: evaluate([k, k], False) for k in ok}
    order = sorted(ok, key=lambda k: (rank(alone[k]), rank(twice[k])))
    screened = [alone[k] for k in order]
    verify = order[:VERIFY_AT_MOST]
    for k in verify:
        for r in by_round:
            units[k, r].add(details[r], list(details[r]["grids"]))
    judged = sorted((evaluate([k], True) for k in verify), key=rank)
    singles = judged + screened[len(verify):]
    best = judged[0]
    proposals = [best]
    if n_runs > 1:
        k0 = conditions.index(best.runs[0])
        pairs = [(k0, k) for k in verify] + [(k, k) for k in verify if k != k0]
        proposals.append(min((evaluate(list(ks), True) for ks in pairs), key=rank))
    final_z = selection.final.z
    for p in proposals:
        p.commands = [simulate_command(problem, final_z, r, f"planned_{i + 1}.h5") for i, r in enumerate(p.runs)]
    used = min(w["replicates"] for p in singles for w in p.powers)     # the measured runs' null may hold fewer
    return Plan(questions, proposals, singles, used, failed)
