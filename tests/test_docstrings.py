"""The public API has numpydoc docstrings: a summary line, every parameter documented (and none that does not
exist), a Returns section where something is returned — checked with numpydoc's own validator."""
import importlib
import inspect

import pytest

validate = pytest.importorskip("numpydoc.validate", reason="numpydoc is in the [test] extra").validate

PACKAGES = ("drillrig", "drillrig.processing", "drillrig.comparison", "drillrig.simulation", "drillrig.runfile",
            "drillrig.interop", "drillrig.reference", "drillrig.diagnosis", "drillrig.effects",
            "drillrig.acquisition.simdaq")
# the array kernels (arrays and a sample rate in, arrays out) the README names: every public function
KERNELS = ("drillrig.processing.filters", "drillrig.processing.spectra", "drillrig.processing.steady",
           "drillrig.processing.gravity", "drillrig.processing.linkage")
# drillrig.studies has no __all__ (importing it imports none of its modules, so neither matplotlib nor dask): the
# functions and classes a user calls, named where they are defined
STUDIES = ("drillrig.studies.study.Study", "drillrig.studies.study.run_study", "drillrig.studies.study.SweepResult",
           "drillrig.studies.report.write_report", "drillrig.studies.batch.process_many",
           "drillrig.studies.designs.Design", "drillrig.studies.designs.series_spring_damper",
           "drillrig.studies.metrics.RunData", "drillrig.studies.metrics.compute_metrics",
           "drillrig.studies.executor.run_tasks", "drillrig.studies.executor.Journal")
# GL08 no docstring, SS01 no summary, PR01 a parameter not documented, PR02 one documented that does not exist,
# RT01 no Returns section
CHECKS = ("GL08", "SS01", "PR01", "PR02", "RT01")
# result objects drillrig builds (compare, diagnose, calibrate, simulate) and a protocol: nobody constructs them
# from their fields, so their docstrings say what they hold instead of a Parameters section
BUILT_NOT_CONSTRUCTED = {"drillrig.comparison.compare.Comparison", "drillrig.diagnosis.runs.Diagnosis",
                         "drillrig.comparison.calibrate.Calibration", "drillrig.comparison.protocol.CalibrationTarget",
                         "drillrig.diagnosis.protocol.DiagnosisTarget",
                         "drillrig.diagnosis.reference.ReferenceDiagnosis",
                         "drillrig.simulation.inputs.SimulationInputs", "drillrig.runfile.truth.SimulationTruth"}


def _public():
    names = {}
    for package in PACKAGES:
        module = importlib.import_module(package)
        for name in module.__all__:
            obj = getattr(module, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                names[f"{obj.__module__}.{obj.__qualname__}"] = f"{package}.{name}"
    for kernel in KERNELS:
        for name, obj in vars(importlib.import_module(kernel)).items():
            if inspect.isfunction(obj) and obj.__module__ == kernel and not name.startswith("_"):
                names[f"{kernel}.{name}"] = f"{kernel}.{name}"
    for qualname in STUDIES:
        module, _, name = qualname.rpartition(".")
        obj = getattr(importlib.import_module(module), name)
        assert f"{obj.__module__}.{obj.__qualname__}" == qualname, f"{qualname} is defined elsewhere"
        names[qualname] = qualname
    return names


PUBLIC = _public()


def test_the_public_api_is_what_is_checked():
    assert {"drillrig.processing.process_run", "drillrig.comparison.compare", "drillrig.diagnosis.diagnose",
            "drillrig.simulation.simulate", "drillrig.runfile.open_run", "drillrig.runfile.Spectrum",
            "drillrig.processing.filters.decimate", "drillrig.processing.spectra.welch_psd",
            "drillrig.reference.compare_reference", "drillrig.effects.list_effects",
            "drillrig.acquisition.simdaq.SimulatedCDAQ", "drillrig.studies.study.run_study",
            "drillrig.studies.report.write_report", "drillrig.studies.batch.process_many"} <= set(PUBLIC.values())
    assert BUILT_NOT_CONSTRUCTED <= set(PUBLIC)


@pytest.mark.parametrize("qualname", sorted(PUBLIC), ids=lambda q: PUBLIC[q])
def test_numpydoc_sections(qualname):
    checks = set(CHECKS) - ({"PR01"} if qualname in BUILT_NOT_CONSTRUCTED else set())
    errors = [f"{code}: {message}" for code, message in validate(qualname)["errors"] if code in checks]
    assert not errors, errors


def _half_documented(speed_mps, depth_mm):
    """A function that documents one of its two parameters and not what it returns.

    Parameters
    ----------
    speed_mps : float
        Towing speed (m/s).
    """
    return speed_mps * depth_mm


def test_the_validator_finds_an_undocumented_parameter():
    """The check can fail: numpydoc flags the parameter the docstring does not name, and the missing Returns."""
    errors = dict(validate(f"{__name__}._half_documented")["errors"])
    assert "depth_mm" in errors["PR01"] and "RT01" in errors
