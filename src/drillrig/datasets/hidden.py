"""Field-like datasets with a hidden effect, for testing ``drillrig diagnose`` (issue 5 §4).

Each dataset is a directory ``<out>/<name>/`` of raw run files at 1.1, 2.2, 3.3 and 4.4 m/s
(5500 kPa, 25 mm), made by the simulator with one effect switched on that the baseline
model lacks (or none: the control) and played back as field-like raw runs
(:mod:`drillrig.datasets.fieldlike`: calibration errors of one instrument, sensor noise, a stationary
period and the lowering/raising ramps).  The terrain seeds (9000 and up) are ones the
diagnosis never uses (its ensembles start at seed 0).  What is hidden lives only in
``truth.json`` beside the runs (``{"effect": name, "params": {...}}``, or ``{"effect": null}``);
the directory and run names do not say it.

A dataset may also carry a **nuisance baseline** (``nuisance``: relative changes of baseline
parameters, e.g. ``{"masses.boom_kg": 0.08}`` for 8 % heavier; :func:`draw_nuisance` draws them
uniformly within ±a level on :data:`NUISANCE_PARAMETERS`), a **ground-speed factor** (the machine
moves at ``speed_factor`` × the speed written in ``/meta``), and any effect given by import path
(``module:Class``, an input outside the library).  :func:`drillrig.acquisition.cli.play_back` records a field-like
run through the simulated cDAQ-9174 (``drillrig acquire --simulate --scenario RUN``: the real nidaqmx
client over gRPC), the route the demo and the power benchmark take.

The files are generated, not committed (about 4 MB a run): ``python -m drillrig.datasets.sample_data``
(``make sample-data``) writes them when missing, from fixed seeds, and rewrites a dataset made
with another version of the model (``truth.json`` keeps a fingerprint of the parameter set and
of the hidden effect's resolved parameters).
"""
from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drillrig.datasets.fieldlike import DEFAULT_DAQ_CONFIG, draw_channel_errors, write_fieldlike_run
from drillrig.instrument.daqconfig import DaqConfig
from drillrig.utils.outputs import write_file

SPEEDS_MPS = (1.1, 2.2, 3.3, 4.4)
PRESSURE_KPA = 5500.0
DEPTH_MM = 25.0
STEADY_S = 32.0
TRUTH_FILE = "truth.json"


# baseline parameters a field machine does not match to 10 %: masses, tires, soil, link damping
NUISANCE_PARAMETERS = ("masses.boom_kg", "masses.subframe_kg", "masses.row_unit_kg",
                       "tires.walking_axle.stiffness_n_per_m", "tires.walking_axle.damping_ns_per_m",
                       "tires.packer.stiffness_n_per_m", "tires.packer.damping_ns_per_m", "soil.field.kphi",
                       "soil.tilled.kphi", "soil.tilled.n", "row_unit.link_viscous_nms_per_rad")


@dataclass(frozen=True)
class HiddenDataset:
    """What a dataset hides: an effect (registered name or ``module:Class``; None for a control)
    with its parameters, ``more_effects`` beside it, a ``nuisance`` baseline ({dotted key: relative
    change}) and a ground-speed ``speed_factor`` (true / written speed); ``depths_mm``: the opener
    depth of each run (default :data:`DEPTH_MM` for all)."""

    name: str
    effect: str | None
    params: dict = field(default_factory=dict)
    first_seed: int = 9000
    nuisance: dict = field(default_factory=dict)
    more_effects: tuple = ()
    speed_factor: float = 1.0
    depths_mm: tuple | None = None          # one per speed (default: DEPTH_MM for all)

    @property
    def effects(self) -> list[tuple[str, dict]]:
        first = [(self.effect, dict(self.params))] if self.effect else []
        return first + [(n, dict(p)) for n, p in self.more_effects]

    def overrides(self, params=None) -> dict:
        """The nuisance as parameter-set overrides ({dotted key: value})."""
        from drillrig.simulation import Parameters

        p = params or Parameters.load(None)
        return {k: p[k] * (1.0 + d) for k, d in self.nuisance.items()}


def draw_nuisance(rng: np.random.Generator, level: float, keys=NUISANCE_PARAMETERS) -> dict[str, float]:
    """Relative changes uniform in ``±level`` for each of ``keys`` (e.g. ``level=0.1``: masses, tires, soil ±10 %)."""
    return {k: float(rng.uniform(-level, level)) for k in keys}


HIDDEN_DATASETS = (
    # broadband row-unit excess growing with speed (impulsive input at the packer)
    HiddenDataset("hidden_a", "residue_clumps", {"clumps_per_m": 0.8}, first_seed=9100),
    # soil strength tied to the old furrows: the furrow-pass response of the packer grows
    HiddenDataset("hidden_b", "furrow_soil_strength", {"packer_amplitude": 0.3}, first_seed=9200),
    HiddenDataset("hidden_control", None, {}, first_seed=9300),
)


def _resolved(spec: HiddenDataset) -> list[list]:
    from drillrig.simulation import get_effect

    return [[n, get_effect(n).resolve(p)] for n, p in spec.effects]


def model_fingerprint(spec: HiddenDataset) -> str:
    """Hash of what made a dataset: the default parameter set, the effects' resolved parameters,
    the nuisance and the speed factor."""
    from drillrig.simulation import Parameters

    extra = ([spec.nuisance, spec.speed_factor, spec.depths_mm]
             if spec.nuisance or spec.speed_factor != 1.0 or spec.depths_mm else [])
    what = [spec.effect, _resolved(spec)[0][1] if spec.effect else {}, *_resolved(spec)[1:], *extra]
    text = Parameters.load(None).to_yaml() + json.dumps(what, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _stem(speed_mps: float) -> str:
    return f"run_{speed_mps:.1f}mps".replace(".", "p")


def write_hidden_dataset(out_dir: str | os.PathLike, spec: HiddenDataset, *, speeds_mps=SPEEDS_MPS,
                         steady_s: float = STEADY_S, workers: int | None = 2,
                         daq_config: str | os.PathLike = DEFAULT_DAQ_CONFIG, n_jobs: int | None = None) -> list[Path]:
    """Simulate and write one dataset into ``out_dir/spec.name`` on ``workers`` processes; returns the
    run files.  ``n_jobs`` is the deprecated spelling of ``workers``."""
    from drillrig.simulation import Conditions, simulate_many

    if n_jobs is not None:
        import warnings

        warnings.warn("write_hidden_dataset(n_jobs=...) is deprecated; use workers=...", DeprecationWarning,
                      stacklevel=2)
        workers = n_jobs

    d = Path(out_dir) / spec.name
    d.mkdir(parents=True, exist_ok=True)
    seeds = [spec.first_seed + i for i in range(len(speeds_mps))]
    depths = spec.depths_mm or (DEPTH_MM,) * len(speeds_mps)
    conds = [Conditions(v * spec.speed_factor, PRESSURE_KPA, d, steady_s, s)
             for v, d, s in zip(speeds_mps, depths, seeds)]
    overrides = spec.overrides()
    results = simulate_many(conds, workers=workers, effects=spec.effects, overrides=overrides, progress=True)
    errors = draw_channel_errors(DaqConfig.from_file(daq_config), np.random.default_rng(spec.first_seed))
    paths = []
    for res, seed, v in zip(results, seeds, speeds_mps):
        run_id = f"{spec.name}_{_stem(v)[4:]}"
        paths.append(write_fieldlike_run(d / f"{_stem(v)}.h5", res, run_id=run_id, seed=seed, errors=errors,
                                         daq_config=daq_config, overwrite=True, field="test area (field-like)",
                                         operator="drillrig", speed_mps=float(v)))
    resolved = _resolved(spec)
    truth = {"effect": spec.effect, "params": resolved[0][1] if spec.effect else {},
             "terrain_seeds": seeds, "speeds_mps": list(speeds_mps), "steady_s": steady_s,
             "model_fingerprint": model_fingerprint(spec)}
    if spec.more_effects:
        truth["more_effects"] = resolved[1:] if spec.effect else resolved
    if spec.nuisance:
        truth["nuisance"] = {k: {"relative": d, "value": overrides[k]} for k, d in spec.nuisance.items()}
    if spec.speed_factor != 1.0:
        truth["speed_factor"] = spec.speed_factor
    if spec.depths_mm:
        truth["depths_mm"] = list(depths)
    write_file(d / TRUTH_FILE, json.dumps(truth, indent=2) + "\n")
    return paths


def write_hidden_run(path: str | os.PathLike, spec: HiddenDataset, *, speed_mps: float, pressure_kpa: float,
                     depth_mm: float, steady_s: float, seed: int,
                     daq_config: str | os.PathLike = DEFAULT_DAQ_CONFIG) -> Path:
    """One more run of ``spec``'s machine (its hidden effects and nuisance baseline) at other conditions,
    on terrain ``seed``, recorded by the same instrument (the dataset's calibration errors): the run a
    plan proposed, as the field would give it."""
    from drillrig.simulation import Conditions, simulate

    res = simulate(Conditions(speed_mps * spec.speed_factor, pressure_kpa, depth_mm, steady_s, seed),
                   effects=spec.effects, overrides=spec.overrides())
    errors = draw_channel_errors(DaqConfig.from_file(daq_config), np.random.default_rng(spec.first_seed))
    return write_fieldlike_run(path, res, run_id=f"{spec.name}_{Path(path).stem}", seed=seed, errors=errors,
                               daq_config=daq_config, overwrite=True, field="test area (field-like)",
                               operator="drillrig", speed_mps=float(speed_mps))


def dataset_complete(directory: str | os.PathLike, spec: HiddenDataset | None = None, speeds_mps=SPEEDS_MPS) -> bool:
    """All runs and truth.json present (and, given ``spec``, made by the current model)."""
    d = Path(directory)
    if not ((d / TRUTH_FILE).exists() and all((d / f"{_stem(v)}.h5").exists() for v in speeds_mps)):
        return False
    return spec is None or read_truth(d).get("model_fingerprint") == model_fingerprint(spec)


def write_hidden_datasets(out_dir: str | os.PathLike, *, if_missing: bool = False,
                          datasets=HIDDEN_DATASETS) -> list[Path]:
    """Write every hidden dataset (only the incomplete ones with ``if_missing``); returns the directories."""
    written = []
    for spec in datasets:
        if if_missing and dataset_complete(Path(out_dir) / spec.name, spec):
            continue
        write_hidden_dataset(out_dir, spec)
        written.append(Path(out_dir) / spec.name)
    return written


def read_truth(directory: str | os.PathLike) -> dict:
    return json.loads((Path(directory) / TRUTH_FILE).read_text())


def dataset_runs(directory: str | os.PathLike) -> list[Path]:
    """The run files of a dataset, slowest first."""
    return sorted(Path(directory).glob("run_*mps.h5"))
