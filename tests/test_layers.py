"""The package is cut into layers (docs/design.md §2), and every import points down or sideways.

Bottom to top: the shared services; the pure array kernels (arrays and a sample rate in, arrays
out); the configuration (the instrument, the parameter set); the run file; the stages, each of
which may use those before it; and the commands on top (``drillrig.cli``, ``drillrig.demo`` and
every stage's ``cli`` module), which may use everything.  The import graph is the one
``test_import_graph`` builds: function-level and lazy imports count.
"""
from __future__ import annotations

from fnmatch import fnmatchcase

from test_import_graph import build_graph

KERNELS = ["drillrig.processing.filters", "drillrig.processing.spectra", "drillrig.processing.gravity",
           "drillrig.processing.linkage", "drillrig.processing.steady", "drillrig.comparison.metrics",
           "drillrig.comparison.likelihood", "drillrig.comparison.effect_test", "drillrig.comparison.peaks_tracking"]
LAYERS = [
    ("shared services", ["drillrig", "drillrig.utils*"]),
    ("kernels", KERNELS),
    ("configuration", ["drillrig.instrument*", "drillrig.simulation.parameters", "drillrig.simulation.priors"]),
    ("run file", ["drillrig.runfile*"]),
    ("processing", ["drillrig.processing*"]),
    ("simulation", ["drillrig.simulation*"]),
    ("effects", ["drillrig.effects*"]),
    ("datasets", ["drillrig.datasets*"]),
    ("acquisition", ["drillrig.acquisition*"]),
    ("interop", ["drillrig.interop*"]),
    ("comparison", ["drillrig.comparison*"]),
    ("studies", ["drillrig.studies*"]),
    ("reference", ["drillrig.reference*"]),
    ("diagnosis", ["drillrig.diagnosis*"]),
]
COMMANDS = ["drillrig.cli", "drillrig.demo", "drillrig.*.cli", "drillrig.*.cli_*"]


def layer_of(module: str) -> int:
    """The index of ``module``'s layer (commands: above every layer)."""
    if any(fnmatchcase(module, p) for p in COMMANDS):
        return len(LAYERS)
    for i, (_, patterns) in enumerate(LAYERS):     # the specific (kernels, configuration) before packages
        if any(module == p or fnmatchcase(module, p) for p in patterns):
            return i
    raise AssertionError(f"{module} is in no layer: add it to LAYERS (docs/design.md §2)")


def _name(i: int) -> str:
    return LAYERS[i][0] if i < len(LAYERS) else "commands"


def upward_imports(graph) -> list[str]:
    return [f"{m} ({_name(layer_of(m))}) imports {t} ({_name(layer_of(t))})"
            for m, targets in sorted(graph.items()) for t in sorted(targets) if layer_of(t) > layer_of(m)]


def test_every_module_is_in_a_layer_and_imports_only_downwards():
    bad = upward_imports(build_graph())
    assert not bad, "imports against the layers:\n" + "\n".join(bad)


def test_the_check_sees_an_upward_import():
    graph = {"drillrig.reference.target": {"drillrig.diagnosis.runs"}, "drillrig.diagnosis.runs": set()}
    assert upward_imports(graph) == ["drillrig.reference.target (reference) imports drillrig.diagnosis.runs "
                                     "(diagnosis)"]
    assert layer_of("drillrig.processing.cli") == len(LAYERS) and layer_of("drillrig.processing.spectra") == 1
