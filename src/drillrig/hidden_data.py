"""Field-like datasets with a hidden effect, for testing ``drillrig diagnose`` (issue 5 §4).

Each dataset is a directory ``<out>/<name>/`` of raw run files at 1.1, 2.2, 3.3 and 4.4 m/s
(5500 kPa, 25 mm), made by the simulator with one effect switched on that the baseline
model lacks (or none: the control) and played back as field-like raw runs
(:mod:`drillrig.fieldlike`: calibration errors of one instrument, sensor noise, a stationary
period and the lowering/raising ramps).  The terrain seeds (9000 and up) are ones the
diagnosis never uses (its ensembles start at seed 0).  What is hidden lives only in
``truth.json`` beside the runs (``{"effect": name, "params": {...}}``, or ``{"effect": null}``);
the directory and run names do not say it.

The files are generated, not committed (about 4 MB a run): ``python -m drillrig.sample_data``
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

from drillrig.daqconfig import DaqConfig
from drillrig.fieldlike import DEFAULT_DAQ_CONFIG, draw_channel_errors, write_fieldlike_run

SPEEDS_MPS = (1.1, 2.2, 3.3, 4.4)
PRESSURE_KPA = 5500.0
DEPTH_MM = 25.0
STEADY_S = 32.0
TRUTH_FILE = "truth.json"


@dataclass(frozen=True)
class HiddenDataset:
    name: str
    effect: str | None
    params: dict = field(default_factory=dict)
    first_seed: int = 9000


HIDDEN_DATASETS = (
    # broadband row-unit excess growing with speed (impulsive input at the packer)
    HiddenDataset("hidden_a", "residue_clumps", {"clumps_per_m": 0.8}, first_seed=9100),
    # soil strength tied to the old furrows: the furrow-pass response of the packer grows
    HiddenDataset("hidden_b", "furrow_soil_strength", {"packer_amplitude": 0.3}, first_seed=9200),
    HiddenDataset("hidden_control", None, {}, first_seed=9300),
)


def model_fingerprint(spec: HiddenDataset) -> str:
    """Hash of what made a dataset: the default parameter set and the effect's resolved parameters."""
    from drillrig.simulation import Parameters, get_effect

    params = get_effect(spec.effect).resolve(spec.params) if spec.effect else {}
    text = Parameters.load(None).to_yaml() + json.dumps([spec.effect, params], sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _stem(speed_mps: float) -> str:
    return f"run_{speed_mps:.1f}mps".replace(".", "p")


def write_hidden_dataset(out_dir: str | os.PathLike, spec: HiddenDataset, *, speeds_mps=SPEEDS_MPS,
                         steady_s: float = STEADY_S, n_jobs: int | None = 2,
                         daq_config: str | os.PathLike = DEFAULT_DAQ_CONFIG) -> list[Path]:
    """Simulate and write one dataset into ``out_dir/spec.name``; returns the run files."""
    from drillrig.simulation import Conditions, get_effect, simulate_many

    d = Path(out_dir) / spec.name
    d.mkdir(parents=True, exist_ok=True)
    effects = [(spec.effect, spec.params)] if spec.effect else []
    seeds = [spec.first_seed + i for i in range(len(speeds_mps))]
    conds = [Conditions(v, PRESSURE_KPA, DEPTH_MM, steady_s, s) for v, s in zip(speeds_mps, seeds)]
    results = simulate_many(conds, n_jobs=n_jobs, effects=effects)
    errors = draw_channel_errors(DaqConfig.from_file(daq_config), np.random.default_rng(spec.first_seed))
    paths = []
    for res, seed in zip(results, seeds):
        run_id = f"{spec.name}_{_stem(res.conditions.speed_mps)[4:]}"
        paths.append(write_fieldlike_run(d / f"{_stem(res.conditions.speed_mps)}.h5", res, run_id=run_id,
                                         seed=seed, errors=errors, daq_config=daq_config, overwrite=True,
                                         field="test area (field-like)", operator="drillrig"))
    truth = {"effect": spec.effect,
             "params": get_effect(spec.effect).resolve(spec.params) if spec.effect else {},
             "terrain_seeds": seeds, "speeds_mps": list(speeds_mps), "steady_s": steady_s,
             "model_fingerprint": model_fingerprint(spec)}
    (d / TRUTH_FILE).write_text(json.dumps(truth, indent=2) + "\n")
    return paths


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
