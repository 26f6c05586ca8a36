"""Simulate what a reference needs: every condition over several seeds, each run reduced in
its worker to a :class:`~drillrig.reference.measures.RunSummary` (a few kB instead of the
run's full record), through the model pool calibrate and diagnose use
(:class:`drillrig.comparison.model_pool.ModelPool`: spawn-started local processes, a Dask cluster
with ``scheduler``, in this process with ``workers=0``), with a progress bar and, with
``cache_dir``, a journal so a repeated comparison reuses the runs.
"""
from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drillrig.reference.measures import RunSummary, feature_lengths_m
from drillrig.reference.schema import Condition, Reference

log = logging.getLogger(__name__)

DEFAULT_DURATION_S = 60.0       # when a reference does not say how long its runs were


@dataclass(frozen=True)
class ModelSpec:
    """The model a reference is compared with: a parameter set (tree + where it came from) and effects."""

    params_tree: dict
    params_origin: str
    effects: tuple[tuple[str, tuple[tuple[str, float], ...]], ...] = ()
    label: str = "model"

    @classmethod
    def make(cls, parameter_set=None, effects=(), overrides=None, label: str = "model") -> ModelSpec:
        """From a parameter set (path, :class:`Parameters` or None for the packaged one), effects as
        names or (name, params) pairs, and ``{dotted key: value}`` overrides."""
        from drillrig.simulation.parameters import Parameters

        p = parameter_set if isinstance(parameter_set, Parameters) else Parameters.load(parameter_set)
        if overrides:
            p = p.with_overrides(dict(overrides))
        pairs = [(e, {}) if isinstance(e, str) else (e[0], dict(e[1] or {})) for e in effects]
        eff = tuple((n, tuple(sorted(v.items()))) for n, v in pairs)
        return cls(p.tree, p.origin, eff, label)

    def parameters(self):
        from drillrig.simulation.parameters import Parameters

        return Parameters(self.params_tree, self.params_origin)

    @property
    def effect_list(self) -> list[tuple[str, dict]]:
        return [(n, dict(v)) for n, v in self.effects]

    def key(self) -> str:
        """A fingerprint of the parameter values and effects (what a cached run depends on)."""
        text = json.dumps([self.params_tree, self.effects], sort_keys=True, default=str)
        return hashlib.sha1(text.encode()).hexdigest()[:16]


def needed_signals(reference: Reference) -> tuple[list[str], list[tuple[str, str]]]:
    """The signals and signal pairs (coherence) the reference's statements measure."""
    names, pairs = {"ru_accel_z", "pw_force"}, set()
    for st in reference:
        q = st.quantity
        names.add(q.signal)
        if q.other:
            names.add(q.other)
            if q.measure.startswith("coherence"):
                pairs.add((q.signal, q.other))
    return sorted(names), sorted(pairs)


def run_durations(reference: Reference, max_duration_s: float | None = None) -> dict[Condition, float]:
    """Simulated duration per condition: as long as the measured run (``runs`` of the reference,
    else :data:`DEFAULT_DURATION_S`), at most ``max_duration_s``."""
    out = {}
    for c in reference.conditions:
        d = reference.measured_duration_s(c) or DEFAULT_DURATION_S
        out[c] = float(min(d, max_duration_s) if max_duration_s else d)
    return out


def _task_key(model_key: str, c: Condition, seed: int, duration_s: float, names, pairs) -> str:
    return (f"{model_key}|v{c.speed_mps:g}|p{c.pressure_kpa:g}|d{c.depth_mm:g}|s{seed}|t{duration_s:.3f}|"
            f"{','.join(names)}|{','.join(a + '~' + b for a, b in pairs)}")


@dataclass(frozen=True)
class Summariser:
    """Reduce a :class:`~drillrig.simulation.SimulationResult` to the :class:`RunSummary` a
    reference needs (picklable: it runs in the worker that simulated the run)."""

    names: tuple[str, ...]
    pairs: tuple[tuple[str, str], ...] = ()

    def __call__(self, res) -> RunSummary:
        from drillrig.simulation import integrator as K

        t0, t1 = res.window_s
        steady = (res.t_s >= t0) & (res.t_s < t1)
        o = res.out[steady]
        diag = {"opener_depth_mm": 1e3 * float(np.mean(o[:, K.O_DEPTH])),
                "packer_sinkage_mm": 1e3 * float(np.mean(o[:, K.O_SINK + 3])),
                "packer_force_n": float(np.mean(o[:, K.O_FZ + 3])),
                "opener_lift_n": float(np.mean(o[:, K.O_LIFT])),
                "opener_draft_n": float(np.mean(o[:, K.O_DRAFT])),
                "wall_time_s": float(res.wall_time_s)}
        return RunSummary.from_signals(res.processed(), 100.0, self.names, self.pairs, diag)


def simulate_reference(reference: Reference, model: ModelSpec, *, seeds: Sequence[int] = (0, 1, 2, 3),
                       max_duration_s: float | None = None, workers: int | None = None, scheduler=None,
                       progress: bool = True, cache_dir: str | os.PathLike | None = None, pool=None,
                       measurement=None):
    """Simulate every condition of ``reference`` over ``seeds``; returns an
    :class:`~drillrig.reference.evaluate.Ensemble` ready for judging.

    The runs go through :class:`drillrig.comparison.model_pool.ModelPool` (spawn-started local
    processes, or the Dask cluster at ``scheduler``; pass ``pool`` to share one), each summarised
    in its worker.  With ``cache_dir`` every finished run is appended to
    ``cache_dir/reference_runs.jsonl`` (keyed by the model's fingerprint, the simulated condition,
    seed and length) and not simulated again.  ``measurement``
    (:class:`~drillrig.reference.measurement.MeasurementParameters`, default nominal): each set
    speed is simulated at its ground-speed factor over the distance of its set-speed run, and the
    instruments' gains scale the summaries."""
    from drillrig.comparison.model_pool import Failure, ModelPoint, ModelPool, Task
    from drillrig.reference.evaluate import Ensemble
    from drillrig.reference.measurement import MeasurementParameters
    from drillrig.simulation import Conditions
    from drillrig.studies.executor import Journal

    meas = measurement or MeasurementParameters.make(reference)
    names, pairs = needed_signals(reference)
    summarise = Summariser(tuple(names), tuple(pairs))
    durations = run_durations(reference, max_duration_s)
    mkey = model.key()
    params = model.parameters()
    point = ModelPoint.make(None, model.effect_list)
    settle_s = float(params["numerics.settle_s"])
    simulated = {c: meas.simulated(c, durations[c], settle_s) for c in reference.conditions}   # (speed, duration)
    jobs = [(c, int(s), _task_key(mkey, Condition(simulated[c][0], c.pressure_kpa, c.depth_mm), int(s),
                                  simulated[c][1], names, pairs))
            for c in reference.conditions for s in seeds]
    journal = Journal(Path(cache_dir) / "reference_runs.jsonl") if cache_dir is not None else None
    done = journal.rows() if journal is not None else {}
    todo = [j for j in jobs if j[2] not in done]
    log.info("simulating %d runs (%d cached) for %s", len(todo), len(jobs) - len(todo), model.label)
    own = pool is None
    pool = pool or ModelPool(workers=workers, scheduler=scheduler, progress=None if progress else False)
    found: dict[str, object] = {}
    try:
        step = max(8, 2 * pool.n_workers) if journal is not None else max(len(todo), 1)
        for i in range(0, len(todo), step):
            chunk = todo[i:i + step]
            tasks = [Task(Conditions(simulated[c][0], c.pressure_kpa, c.depth_mm, simulated[c][1], s), point,
                          summarise, params) for c, s, _ in chunk]
            for (_, _, key), out in zip(chunk, pool.map(tasks, desc=f"runs ({model.label})")):
                found[key] = out
                if journal is not None and not isinstance(out, Failure):
                    journal.append({"run_key": key, "status": "ok", "summary": out.to_dict()})
    finally:
        if own:
            pool.close()
    runs: dict[Condition, list] = {c: [] for c in reference.conditions}
    failures: dict[Condition, list[str]] = {}
    for c, s, key in jobs:
        out = found.get(key)
        if out is None:
            out = RunSummary.from_dict(done[key]["summary"])
        if isinstance(out, Failure):
            runs[c].append(None)
            failures.setdefault(c, []).append(f"seed {s}: {out.message}")
        else:
            runs[c].append(out.scaled(meas.gains))
    groups = {c: (c.speed_mps, durations[c]) for c in reference.conditions}   # same seed -> same terrain
    return Ensemble(runs, feature_lengths_m(params), failures=failures, terrain_groups=groups,
                    speed_factors=meas.speed_factors)
