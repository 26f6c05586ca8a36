"""Power of ``diagnose`` on data the model did not make (issue 9, "Performance").

Datasets of four runs (1.1, 2.2, 3.3, 4.4 m/s, 5500 kPa, 25 mm), made by this benchmark's own
generator (:mod:`drillrig.datasets.hidden` with its own seeds, 7000 and up), on a **nuisance
baseline** (11 masses, tire stiffness and damping, soil kφ/n and link damping, each drawn
uniformly within ±10 % or ±25 % of the parameter set), written as field-like raw runs and
**recorded through the simulated cDAQ** (``drillrig acquire --simulate --scenario``: nidaqmx over
gRPC), then calibrated and diagnosed with diagnose's public API:

* every library effect at three strengths (weak, middle, strong; see "Strengths" below) at ±10 %,
  at its middle strength at ±25 % (``--all-strengths``: all three there too);
* controls: no effect, only the nuisance;
* inputs outside the library (``benchmarks/power_plugins.py``, registered nowhere): a 1.5 m field
  undulation, packer-wheel run-out (1.5 mm, at the edge of what four runs show, and 4 mm), an
  engine shaking the boom at 9.5 Hz, soil stripes at 2.4 m.

It prints, per effect and strength, the detection rate (the hidden effect is the one diagnose
takes: the best-ranked candidate that is significant and not suspect, diagnose's ``Round.best``),
the false-positive rate on the controls (an effect taken; beside it, how many controls had a
significant likelihood gain at all, suspect or not), and for the outside inputs how often no library effect was
taken *and* an unexplained line of the right kind lay within 5 % of the input's wavelength (or
frequency).  ``--table`` re-scores cached results by that rule.

**Strengths.** For each effect its main parameter (the first of its table) is scanned over its
declared range (log-spaced from hi/100 when one-sided): the model with the effect is compared
with the model without it on common terrain seeds (so only the effect differs), and its
*visibility* is the mean log-spectral distance between the two over the four speeds and the
summary signals.  The weak, middle and strong strengths are where the visibility reaches 1, 2
and 4 dB (against a run-to-run floor of about 1.3 dB of the summary error), interpolated in the
scan (an effect invisible at one depth, ``loose_soil_depth``, is scanned and run with the depths
alternating 25 and 50 mm); an effect whose visibility stays below 4 dB over its whole range takes the
fractions :data:`FRACTIONS_OF_MOST` (¼, ½, 0.8) of the most it shows.  Its strong strength is so kept
inside the range: a truth at the end of its range is one diagnose must call suspect (a fit at a bound
is, by the rule), and a miss there would count the rule, not the test.  A signed parameter is scanned
from 0 towards the bound on its default's side; one whose effect grows as it falls (a hydraulic
stiffness) from its upper bound down.  The scan is cached (``strengths.json``).

**Cost.**  Every dataset is calibrated and diagnosed on its own, with its own null distribution
(the threshold is never shared between datasets).  ``--bootstrap 19`` (instead of diagnose's 100)
is the smallest exact Monte-Carlo test at 5 %: a candidate is significant only when its gain
exceeds all 19 null gains, so the false-positive rate stays at its nominal level — what the
controls measure — at some loss of power near the threshold.  One dataset then takes 2–10 min on
two cores, depending on the load and on whether a second round of forward selection runs.

Resumable and parallel: each dataset's result is cached on disk (``CACHE/results/<name>.json``)
and skipped when present; the simulations of calibrate and diagnose run on ``--workers`` local
processes or a Dask cluster (``--scheduler ADDR``).  The full set takes hours; ``--subset``
picks a few datasets to try the chain.

    .venv/bin/python benchmarks/bench_diagnose_power.py [--cache DIR] [--levels 0.1 0.25] [--subset N]
        [--only NAME … | --reduced] [--workers N] [--bootstrap N] [--scheduler ADDR] [--table]
"""
from __future__ import annotations

import argparse
import itertools
import json
import os
import shutil
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
# the out-of-library plug-ins are imported by path in the simulation workers too (spawned processes)
os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(HERE), os.environ.get("PYTHONPATH")]))
sys.path.insert(0, str(HERE))

SPEEDS_MPS = (1.1, 2.2, 3.3, 4.4)
STEADY_S = 24.0
LEVELS_DB = {"weak": 1.0, "middle": 2.0, "strong": 4.0}
# of an effect that never shows 4 dB: each strength's share of the most it shows; the strong one below 1,
# so the planted value lies inside the declared range (a fit at its end is suspect by diagnose's rule)
FRACTIONS_OF_MOST = {"weak": 0.25, "middle": 0.5, "strong": 0.8}
OUTSIDE = {
    "undulation": ("power_plugins:FieldUndulation", {"wavelength_m": 1.5, "amplitude_m": 0.003},
                   {"kind": "speed_proportional", "wavelength_m": 1.5}),
    "packer_runout": ("power_plugins:PackerRunout", {"runout_m": 0.0015, "radius_m": 0.23},
                      {"kind": "speed_proportional", "wavelength_m": 2 * np.pi * 0.23}),
    "boom_vibration": ("power_plugins:BoomVibration", {"frequency_hz": 9.5, "force_n": 600.0},
                       {"kind": "fixed_frequency", "frequency_hz": 9.5}),
    "soil_stripes": ("power_plugins:SoilStripes", {"spacing_m": 2.4, "amplitude": 0.4},
                     {"kind": "speed_proportional", "wavelength_m": 2.4}),
    # 1.5 mm raises its line only 2-4 dB in ru_accel_z, under the residual's 3-sd line floor; 4 mm: 8-11 dB
    "packer_runout_4mm": ("power_plugins:PackerRunout", {"runout_m": 0.004, "radius_m": 0.23},
                          {"kind": "speed_proportional", "wavelength_m": 2 * np.pi * 0.23}),
}
N_CONTROLS = 6
MIXED_DEPTHS_MM = (25.0, 50.0, 25.0, 50.0)


@dataclass(frozen=True)
class Case:
    """One dataset of the benchmark."""

    name: str
    group: str                        # "effect" | "control" | "outside"
    effect: str | None
    params: dict
    level: float                      # nuisance: ± relative
    seed: int
    strength: str = ""
    expect: dict = field(default_factory=dict)
    depths_mm: tuple | None = None

    def spec(self):
        from drillrig.datasets.hidden import HiddenDataset, draw_nuisance

        nuisance = draw_nuisance(np.random.default_rng([self.seed, 1]), self.level)
        return HiddenDataset(self.name, self.effect, dict(self.params), first_seed=self.seed, nuisance=nuisance,
                             depths_mm=self.depths_mm)


# ------------------------------------------------------------------------------------------
# strengths
# ------------------------------------------------------------------------------------------
def visibility_scan(effect: str, workers, n_points: int = 6, seed: int = 0, depths_mm=None) -> dict:
    """Visibility (dB) of ``effect`` over its main parameter's range (see the module docstring)."""
    from drillrig.comparison import metrics
    from drillrig.diagnosis.selection import parameter_grid
    from drillrig.processing import spectra
    from drillrig.simulation import Conditions, get_effect, simulate_many

    main_name = next(iter(get_effect(effect).parameters))
    default, lo, hi, units = get_effect(effect).parameters[main_name]
    if lo < 0 < hi:   # signed: from off (0) towards the bound on the default's side
        grid = (hi if default >= 0 else lo) * np.geomspace(0.01, 1.0, n_points)
    else:
        grid, _ = parameter_grid(lo, hi, n_points)
    conds = [Conditions(v, 5500.0, d, 20.0, seed) for v, d in zip(SPEEDS_MPS, depths_mm or (25.0,) * 4)]
    signals = ("ru_accel_z", "sf_accel_z", "boom_accel_z", "pw_force")

    def levels(effects):
        out = []
        for res in simulate_many(conds, workers=workers, effects=effects):
            proc = res.processed()
            out.append({s: spectra.welch_psd(proc[s], 100.0) for s in signals})
        return out

    base = levels([])
    vis = []
    for x in grid:
        try:
            on = levels([(effect, {main_name: float(x)})])
        except Exception as e:    # an unstable value is not a strength to use
            vis.append(float("nan"))
            print(f"  {effect} {main_name}={x:g}: {e}", flush=True)
            continue
        vis.append(float(np.mean([metrics.log_spectral_distance(a[s][0], a[s][1], b[s][1], (0.5, 15.0))
                                  for a, b in zip(on, base) for s in signals])))
    return {"parameter": main_name, "units": units, "lo": lo, "hi": hi, "grid": [float(x) for x in grid],
            "visibility_db": vis, "depths_mm": list(depths_mm) if depths_mm else None}


def strengths_from_scan(scan: dict) -> dict[str, float]:
    """The parameter values where the visibility first reaches each of :data:`LEVELS_DB` (log-interpolated)."""
    x = np.asarray(scan["grid"], float)
    v = np.asarray(scan["visibility_db"], float)
    ok = np.isfinite(v)
    x, v = x[ok], v[ok]
    if v[0] > v[-1]:                                # the effect grows as the parameter falls (a compliance)
        x, v = x[::-1], v[::-1]
    v = np.maximum.accumulate(v)                    # the first crossing of a rising envelope
    sign = np.sign(x[-1]) or 1.0
    x = sign * x                                    # a signed parameter scanned towards its negative bound
    log = x.min() > 0 and x.max() / x.min() >= 10
    out = {}
    for name, level in LEVELS_DB.items():
        if v[-1] < max(LEVELS_DB.values()):      # never shows 4 dB within its range
            level = v[-1] * FRACTIONS_OF_MOST[name]
        if v[0] >= level:                          # level <= v[-1] now: it is reached within the scan
            out[name] = float(x[0])
        else:
            i = int(np.argmax(v >= level))
            t = (level - v[i - 1]) / (v[i] - v[i - 1])
            a, b = (np.log(x[i - 1]), np.log(x[i])) if log else (x[i - 1], x[i])
            out[name] = float(np.exp(a + t * (b - a)) if log else a + t * (b - a))
    return {k: sign * v for k, v in out.items()}


def strengths(cache: Path, workers) -> dict:
    from drillrig.diagnosis.selection import default_candidates

    path = cache / "strengths.json"
    known = json.loads(path.read_text()) if path.exists() else {}
    for effect in default_candidates():
        if effect not in known:
            t = time.perf_counter()
            known[effect] = visibility_scan(effect, workers)
            if np.nanmax(known[effect]["visibility_db"]) < 0.1:
                # invisible at one depth (an effect of the depth itself): the runs alternate 25 and 50 mm
                known[effect] = visibility_scan(effect, workers, depths_mm=MIXED_DEPTHS_MM)
            path.write_text(json.dumps(known, indent=1) + "\n")
            print(f"  scanned {effect} in {time.perf_counter() - t:.0f} s", flush=True)
    for scan in known.values():
        scan["strengths"] = strengths_from_scan(scan)
    return known


# ------------------------------------------------------------------------------------------
# cases
# ------------------------------------------------------------------------------------------
def _effect_cases(scans: dict, tag: str, level: float, all_strengths_above: float, replicate_numbers,
                  seeds) -> list[Case]:
    """Each effect at its strengths (above ``all_strengths_above`` the middle one only), one case per
    replicate number, seeds drawn from the iterator ``seeds``."""
    out = []
    for effect, scan in sorted(scans.items()):
        for strength, value in scan["strengths"].items():
            if level > all_strengths_above and strength != "middle":
                continue
            depths = tuple(scan["depths_mm"]) if scan.get("depths_mm") else None
            for r in replicate_numbers:
                out.append(Case(f"{tag}_{effect}_{strength}" + (f"_r{r}" if r else ""), "effect", effect,
                                {scan["parameter"]: value}, level, next(seeds), strength, depths_mm=depths))
    return out


def cases(scans: dict, levels=(0.1, 0.25), replicates: int = 1, all_strengths_above: float = 0.1,
          n_controls: int = N_CONTROLS) -> list[Case]:
    """Every effect at every strength, the controls and the outside inputs at each nuisance level;
    above ``all_strengths_above`` only the middle strength (what ±25 % does to it is the question).
    Controls beyond the first :data:`N_CONTROLS` and effect replicates beyond the first come last,
    on seeds of their own, so asking for more of them leaves the other cases (and their cached
    results) as they were."""
    out = []
    for li, level in enumerate(levels):
        tag = f"n{round(level * 100):02d}"
        seeds = itertools.count(7010 + 1000 * li, 10)
        out += _effect_cases(scans, tag, level, all_strengths_above, [0], seeds)
        out += [Case(f"{tag}_control_{k}", "control", None, {}, level, next(seeds)) for k in range(N_CONTROLS)]
        out += [Case(f"{tag}_outside_{name}", "outside", plugin, params, level, next(seeds), expect=expect)
                for name, (plugin, params, expect) in OUTSIDE.items()]
        out += [Case(f"{tag}_control_{k}", "control", None, {}, level, next(seeds))
                for k in range(N_CONTROLS, n_controls)]
        out += _effect_cases(scans, tag, level, all_strengths_above, range(1, replicates),
                             itertools.count(50_010 + 10_000 * li, 10))
    return out


# ------------------------------------------------------------------------------------------
# one dataset: generate, play back, calibrate + diagnose, score
# ------------------------------------------------------------------------------------------
def acquire(case: Case, work: Path, workers, steady_s: float = STEADY_S) -> list[Path]:
    """The dataset's field-like runs (``steady_s`` of steady state each), recorded through the simulated
    cDAQ into ``work/acquired`` (reused when a complete recording of the same case and length is there:
    ``--acquire-only`` made it)."""
    from drillrig.acquisition.cli import play_back
    from drillrig.datasets.hidden import write_hidden_dataset

    done = work / "acquired" / "complete.json"
    this = json.loads(json.dumps(asdict(case) | {"steady_s": steady_s}, default=str))
    made = json.loads(done.read_text()) if done.exists() else {}
    if made.get("case") == this:
        return [work / "acquired" / name for name in made["runs"]]
    field_runs = write_hidden_dataset(work / "field", case.spec(), steady_s=steady_s, workers=workers)
    (work / "acquired").mkdir(parents=True, exist_ok=True)
    acquired = [play_back(f, work / "acquired" / f.name) for f in field_runs]
    shutil.rmtree(work / "field")
    done.write_text(json.dumps({"case": this, "runs": [a.name for a in acquired]}))
    return acquired


def diagnose_runs(runs: list[Path], args) -> dict:
    """Calibrate and diagnose through diagnose's public API; the JSON a user would get."""
    from drillrig.diagnosis import diagnose

    # one round: the benchmark scores the first round's choice (forward selection has its own test)
    d = diagnose([str(r) for r in runs], workers=args.workers, scheduler=args.scheduler, progress=False,
                 bootstrap=args.bootstrap, max_effects=1)
    return d.to_json()


def taken(ranking: list[dict]) -> str | None:
    """The effect diagnose takes as the missing one in its first round: the best-ranked candidate that
    is significant and not suspect (diagnose's ``Round.best``), recomputed from the ranking.  (A
    leader whose push diagnose's joint calibration cleared is in the ranking as not suspect.)

    A rule that also asked for a lower held-out summary error was tried and dropped: the error
    before is in-sample and the one after held out, so it rejected real effects too."""
    ok = [c["effect"] for c in ranking if c.get("significant") and not c.get("suspect")]
    return ok[0] if ok else None


def score(case: Case, diagnosis: dict) -> dict:
    """What the case asks of the diagnosis: detection (the hidden effect is the one diagnose takes),
    a false positive (a control where it takes one), an outside input for which it takes none and
    reports an unexplained line within 5 %; ``significant`` lists every significant, not suspect
    candidate."""
    ranking = diagnosis.get("ranking") or []
    significant = [c["effect"] for c in ranking if c.get("significant") and not c.get("suspect")]
    winner = taken(ranking)
    out = {"taken": winner, "first": ranking[0]["effect"] if ranking else None, "significant": significant,
           "selected": diagnosis.get("selected")}
    if case.group == "effect":
        out["detected"] = winner == case.effect
        # diagnose's own caveat: candidates the runs do not tell apart from the winner (recorded since 020bd7d)
        out["detected_or_not_told_apart"] = out["detected"] or case.effect in (diagnosis.get("not_told_apart") or [])
    elif case.group == "control":
        out["false_positive"] = winner is not None
        out["any_significant"] = bool(significant)
    else:
        e = case.expect
        hits = []
        for u in diagnosis.get("unexplained") or []:
            if u.get("kind") != e["kind"]:
                continue
            got = u.get("wavelength_m") if e["kind"] == "speed_proportional" else u.get("frequency_hz")
            want = e.get("wavelength_m") or e.get("frequency_hz")
            if got is not None and abs(got / want - 1) <= 0.05:
                hits.append(got)
        out["unexplained_match"] = hits
        out["outside_ok"] = bool(winner is None and hits)
    return out


def code_version() -> str:
    """The drillrig version and, in a git checkout, the commit the dataset was made and diagnosed with."""
    import subprocess

    import drillrig

    try:
        commit = subprocess.run(["git", "-C", str(HERE), "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, timeout=10).stdout.strip()
    except OSError:
        commit = ""
    return f"{drillrig.__version__}" + (f" ({commit})" if commit else "")


def run_case(case: Case, cache: Path, args) -> dict:
    from drillrig.comparison.settings import MODEL_DURATION_CAP_S

    path = cache / "results" / f"{case.name}.json"
    if path.exists():
        done = json.loads(path.read_text())
        # a result of other run lengths (measured, or the model's: both capped at 20 s once, then the
        # calibration at 20 s and the candidates at 60 s) is made again
        model_cap = done.get("model_cap_s", 20.0)
        made = (done.get("steady_s", STEADY_S), model_cap, done.get("calibration_cap_s", model_cap))
        if made == (args.steady_s, MODEL_DURATION_CAP_S, MODEL_DURATION_CAP_S):
            return done
    work = cache / "work" / case.name
    t0 = time.perf_counter()
    runs = acquire(case, work, args.workers, args.steady_s)
    t1 = time.perf_counter()
    diagnosis = diagnose_runs(runs, args)
    t2 = time.perf_counter()
    rec = {"case": asdict(case), "nuisance": case.spec().nuisance, "score": score(case, diagnosis),
           "bootstrap": args.bootstrap, "steady_s": args.steady_s, "model_cap_s": MODEL_DURATION_CAP_S,
           "calibration_cap_s": MODEL_DURATION_CAP_S,
           "load": os.getloadavg()[0], "code": code_version(),
           "timing_s": {"make_and_acquire": t1 - t0, "calibrate_and_diagnose": t2 - t1},
           "diagnosis": {k: diagnosis.get(k) for k in ("ranking", "selected", "best", "not_told_apart", "unexplained",
                                                        "calibration", "ground_speed_factor", "diagnosis", "timing")}}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(rec, indent=1, default=str) + "\n")
    tmp.replace(path)                                  # a result is there whole or not at all
    if not args.keep_runs:
        shutil.rmtree(work, ignore_errors=True)
    return rec


# ------------------------------------------------------------------------------------------
# the table
# ------------------------------------------------------------------------------------------
def table(records: list[dict]) -> str:
    for r in records:      # scored as diagnose decides now (see taken())
        case = dict(r["case"], depths_mm=tuple(r["case"]["depths_mm"]) if r["case"].get("depths_mm") else None)
        r["score"] = score(Case(**case), r["diagnosis"])
    lines = []
    for level in sorted({r["case"]["level"] for r in records}):
        rs = [r for r in records if r["case"]["level"] == level]
        lines += ["", f"nuisance ±{level:.0%} on {len(rs[0]['nuisance'])} baseline parameters "
                      f"({len(rs)} datasets done)"]
        eff = [r for r in rs if r["case"]["group"] == "effect"]
        if eff:
            lines.append(f"  {'effect':<28}" + "".join(f"{s:>20}" for s in LEVELS_DB))
            for effect in sorted({r["case"]["effect"] for r in eff}):
                cells = []
                for s in LEVELS_DB:
                    c = [r for r in eff if r["case"]["effect"] == effect and r["case"]["strength"] == s]
                    val = next(iter(c[0]["case"]["params"].values())) if c else None
                    cells.append(f"{sum(x['score']['detected'] for x in c)}/{len(c)} ({val:.3g})" if c else "-")
                lines.append(f"  {effect:<28}" + "".join(f"{x:>20}" for x in cells))
            for s in LEVELS_DB:
                c = [r for r in eff if r["case"]["strength"] == s]
                if c:
                    n = sum(x["score"]["detected"] for x in c)
                    g = sum(x["score"]["detected_or_not_told_apart"] for x in c)
                    lines.append(f"  detection at the {s} strength: {n}/{len(c)} = {n / len(c):.0%}; taken or "
                                 f"named by diagnose as not told apart from the one taken: {g}/{len(c)}")
            for r in eff:
                if not r["score"]["detected"]:
                    first = (r["diagnosis"].get("ranking") or [{}])[0]
                    worse = first.get("error_after_db", 0) >= first.get("error_before_db", 0)
                    marks = (("significant", first.get("significant")), ("suspect", first.get("suspect")),
                             ("held-out error not lower", worse))
                    flags = [w for w, on in marks if on]
                    lines.append(f"    missed {r['case']['name']}: taken {r['score']['taken'] or 'none'}; ranked first "
                                 f"{first.get('effect')} ({', '.join(flags) or 'not significant'})"
                                 + _power_text(r))
        ctl = [r for r in rs if r["case"]["group"] == "control"]
        if ctl:
            n = sum(r["score"]["false_positive"] for r in ctl)
            lines.append(f"  false positives on controls (an effect taken): {n}/{len(ctl)} = {n / len(ctl):.0%}"
                         + "".join(f"; {r['case']['name']}: {r['score']['taken']}"
                                   for r in ctl if r["score"]["false_positive"]))
            lines.append("    " + _null_calibration_text(ctl))
        out = [r for r in rs if r["case"]["group"] == "outside"]
        if out:
            n = sum(r["score"]["outside_ok"] for r in out)
            lines.append(f"  outside the library, none significant and the unexplained line within 5 %: "
                         f"{n}/{len(out)} = {n / len(out):.0%}")
            for r in out:
                s = r["score"]
                lines.append(f"    {r['case']['name']:<28} taken: {s['taken'] or 'none':<22} "
                             f"matching unexplained: {', '.join(f'{x:.3g}' for x in s['unexplained_match']) or 'none'}")
        t = [r["timing_s"]["calibrate_and_diagnose"] for r in rs]
        lines.append(f"  calibrate + diagnose: median {np.median(t) / 60:.1f} min per dataset")
    return "\n".join(lines)


def reduced(todo: list[Case]) -> list[Case]:
    """The set a working session can afford (32 datasets, about 1 h), every category in it,
    interleaved so a run stopped early still has each: at the lowest nuisance level every effect at
    its middle strength, the 6 controls and the 5 outside inputs; at each higher level 3 controls,
    the 5 outside inputs and the first 3 effects (by name) at their middle strength.  The weak and
    strong strengths are left to the full set."""
    lo = min(c.level for c in todo)
    picked = []
    for level in sorted({c.level for c in todo}):
        at = [c for c in todo if c.level == level]
        eff = [c for c in at if c.group == "effect" and c.strength == "middle"]
        ctl = [c for c in at if c.group == "control"]
        out = [c for c in at if c.group == "outside"]
        if level > lo:
            eff, ctl = eff[:3], ctl[:3]
        # round robin over the groups: controls, effects and outside inputs from the start
        groups = [ctl, eff, out]
        while any(groups):
            for g in groups:
                if g:
                    picked.append(g.pop(0))
    return picked


def _null_calibration_text(controls: list[dict], alpha: float = 0.05) -> str:
    """Whether the controls' false positives are more than chance at the nominal ``alpha``: the
    binomial probability of as many or more, and the controls' family-wise p-values (the first-ranked
    candidate's), whose share at or below each level should be that level when the null is right."""
    from scipy import stats

    n, k = len(controls), sum(r["score"]["false_positive"] for r in controls)
    p = np.array([min((c["p_value"] for c in r["diagnosis"].get("ranking") or []), default=1.0) for r in controls])
    shares = ", ".join(f"≤ {a:g}: {np.sum(p <= a + 1e-9)}/{n} (nominal {a * n:.3g})" for a in (0.05, 0.25, 0.5))
    return (f"P(≥ {k} of {n} at the nominal {alpha:g}) = {stats.binom.sf(k - 1, n, alpha):.2f}; "
            f"controls' p-values {shares}")


def _power_text(record: dict) -> str:
    """What diagnose says these runs can detect of the hidden effect (recorded since the power was added)."""
    case = record["case"]
    own = next((c for c in record["diagnosis"].get("ranking") or [] if c["effect"] == case["effect"]), None)
    if not own or not own.get("power"):
        return ""
    p, hidden = own["power"], case["params"].get(own["main_parameter"])
    half = " or ".join(f"{v:.3g}" for v in p["half"]) or "nowhere in its range"
    hidden_text = f"{hidden:.3g} {own['units']}".strip()
    return f"; these runs find it half the time from {half} (hidden {hidden_text})"


def full_run_estimate(records: list[dict], n_total: int) -> str:
    """Wall time of the whole set at the median time per dataset measured so far."""
    t = [r["timing_s"]["make_and_acquire"] + r["timing_s"]["calibrate_and_diagnose"] for r in records]
    med = float(np.median(t))
    boot = sorted({r.get("bootstrap", 100) for r in records})
    return (f"full set: {n_total} datasets; at the median {med / 60:.1f} min per dataset measured here "
            f"(bootstrap {', '.join(map(str, boot))}) about {n_total * med / 3600:.1f} h on this machine")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cache", default=str(HERE / ".power_cache"), help="results and work files (resumable)")
    ap.add_argument("--levels", nargs="+", type=float, default=(0.1, 0.25), help="nuisance levels (±, relative)")
    ap.add_argument("--replicates", type=int, default=1, help="datasets per effect and strength")
    ap.add_argument("--all-strengths", action="store_true",
                    help="every strength at every level (default: above ±10 %% only the middle one)")
    ap.add_argument("--controls", type=int, default=N_CONTROLS,
                    help=f"controls per nuisance level (default {N_CONTROLS}; more narrow the false-positive "
                         "rate's interval, the others' cases stay as they are)")
    ap.add_argument("--subset", type=int, help="only this many datasets, spread over the groups (a trial run)")
    ap.add_argument("--only", nargs="+", help="only these datasets (names as listed by --list)")
    ap.add_argument("--reduced", action="store_true",
                    help="the 32 datasets a session can afford, every category represented (see reduced())")
    ap.add_argument("--list", action="store_true", help="list the datasets and exit")
    ap.add_argument("--table", action="store_true", help="print the table of the cached results and exit")
    ap.add_argument("--workers", type=int, default=2, help="simulation processes (default 2)")
    ap.add_argument("--bootstrap", type=int, default=100,
                    help="null replicates of each dataset's own threshold (default 100, diagnose's; 19 is the "
                         "smallest exact 5 %% Monte-Carlo test: the threshold is the largest of 19 null gains)")
    ap.add_argument("--scheduler", help="a Dask scheduler address for the simulations")
    ap.add_argument("--steady-s", type=float, default=STEADY_S,
                    help=f"steady state kept of each run, s (default {STEADY_S:g}; the thesis' field runs were "
                         "114-455 s, §4.2.3: longer runs see weaker effects and cost proportionally more; use "
                         "another --cache for another length)")
    ap.add_argument("--keep-runs", action="store_true", help="keep each dataset's acquired runs")
    ap.add_argument("--acquire-only", action="store_true",
                    help="only make and record the datasets (a later run diagnoses them without recording again)")
    args = ap.parse_args()
    cache = Path(args.cache)
    cache.mkdir(parents=True, exist_ok=True)
    if not args.table:
        print(f"load {os.getloadavg()[0]:.1f}; cache {cache}", flush=True)
    todo = cases(strengths(cache, args.workers), tuple(args.levels), args.replicates,
                 all_strengths_above=max(args.levels) if args.all_strengths else 0.1, n_controls=args.controls)
    if args.table:
        done = [json.loads(p.read_text()) for p in sorted((cache / "results").glob("*.json"))]
        print(table(done))
        if done:
            print("\n" + full_run_estimate(done, len(todo)))
        return
    n_total = len(todo)
    if args.only:
        todo = [c for c in todo if c.name in set(args.only)]
    elif args.reduced:
        todo = reduced(todo)
    elif args.subset:
        groups = [[c for c in todo if c.group == g] for g in ("effect", "control", "outside")]
        picked = []
        while len(picked) < args.subset and any(groups):
            for g in groups:
                if g and len(picked) < args.subset:
                    picked.append(g.pop(len(g) // 2))
        todo = picked
    if args.list:
        for c in todo:
            print(f"{c.name:<40} {c.effect or '-':<36} {c.params}")
        return
    from drillrig.utils.progress import progress

    if args.acquire_only:
        for case in progress(todo, desc="recording", unit="dataset"):
            if not (cache / "results" / f"{case.name}.json").exists():
                acquire(case, cache / "work" / case.name, args.workers, args.steady_s)
        return
    from drillrig.utils.errors import DrillrigError

    records, failed = [], []
    for case in progress(todo, desc="datasets", unit="dataset"):
        t = time.perf_counter()
        try:
            rec = run_case(case, cache, args)
        except DrillrigError as e:      # one bad dataset does not end an unattended run (it is retried next time)
            failed.append(case.name)
            print(f"{case.name}: failed: {e}", flush=True)
            continue
        records.append(rec)
        print(f"{case.name}: {rec['score']} ({time.perf_counter() - t:.0f} s, load {os.getloadavg()[0]:.1f})",
              flush=True)
    print(table(records))
    print("\n" + full_run_estimate(records, n_total))
    if failed:
        print(f"failed (not cached, rerun to retry): {', '.join(failed)}")


if __name__ == "__main__":
    main()
