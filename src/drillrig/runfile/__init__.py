"""The run file (HDF5, schema ``drillrig.run``; every group is described in ``docs/schema.md``).

One package owns the file: nothing outside it spells an HDF5 path or imports h5py for a run.

* :mod:`.core` — the layout and h5py: :class:`RunWriter` (create a run; acquisition streams into
  it), :func:`open_run` / :class:`Run` (read), :func:`write_results` (``/processed`` and
  ``/analysis`` in one crash-consistent transaction), :func:`recover_run`; the root, ``/meta``,
  ``/raw``, ``/events`` and ``/processed`` (:class:`ProcessedSignals`) groups.
* :mod:`.analysis` — ``/analysis/<kind>``: :class:`Spectrum`, :class:`VarianceTable`,
  :class:`Coherence`, :class:`BandPower`, :class:`PeakContribution`, bundled as :class:`Analysis`.
* :mod:`.truth` — ``/truth`` of a simulated run: :class:`SimulationTruth`.

Each typed object gives its group's form (``to_hdf5()``) and is built from it (``from_hdf5``,
``from_run``), so the group's contents live beside the type that carries them; :mod:`.core` does
the writing and reading.
"""
from drillrig.constants import PROCESSED_RATE_HZ
from drillrig.runfile.analysis import (RESULT_TYPES, Analysis, BandPower, Coherence, PeakContribution, Spectrum,
                                       VarianceTable)
from drillrig.runfile.core import (REQUIRED_META, SCHEMA, SCHEMA_VERSION, SOURCES, ChannelStats, ProcessedSignals,
                                   RawChannel, Recovery, Run, RunWriter, check_new_run_path, open_run, partial_path,
                                   recover_run, write_results)
from drillrig.runfile.truth import SimulationTruth

__all__ = ["PROCESSED_RATE_HZ", "REQUIRED_META", "RESULT_TYPES", "SCHEMA", "SCHEMA_VERSION", "SOURCES", "Analysis",
           "BandPower", "ChannelStats", "Coherence", "PeakContribution", "ProcessedSignals", "RawChannel", "Recovery",
           "Run", "RunWriter", "SimulationTruth", "Spectrum", "VarianceTable", "check_new_run_path", "open_run",
           "partial_path", "recover_run", "write_results"]
