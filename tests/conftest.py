"""Shared fixtures: repository and packaged-data paths, and small run files built through the schema module."""
import signal
from pathlib import Path

import numpy as np
import pytest

from drillrig.utils.resources import data_dir

REPO = Path(__file__).resolve().parents[1]

# A runner started in the background (`&`, nohup, some CI agents) ignores SIGINT, and every child it
# starts inherits that: NI's examples and `simdaq serve`, which the tests stop with Ctrl-C as a user
# does, would never see it.  A handled signal is reset to its default in a child, an ignored one is not.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
DATA = data_dir()   # the packaged sim/, calibrations/, daq_configs/


# test folders whose tests pace a simulated cDAQ in real time: `make test` runs them on their own, after
# the rest has run on every core, so another worker's load cannot make them late
REALTIME_FOLDERS = ("acquisition",)


def pytest_collection_modifyitems(config, items):
    for item in items:
        try:
            folder = item.path.relative_to(REPO / "tests").parts[0]
        except ValueError:
            continue
        if folder in REALTIME_FOLDERS:
            item.add_marker(pytest.mark.realtime)


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def data() -> Path:
    """The packaged data directory (the repository's top level in a checkout, ``drillrig/data`` installed)."""
    return DATA


@pytest.fixture
def meta():
    return {"run_id": "t1", "speed_mps": 2.2, "hydraulic_pressure_kpa": 5500.0, "depth_mm": 25.0}


@pytest.fixture
def small_run(tmp_path, meta):
    """A minimal acquired run with two raw channels."""
    from drillrig.runfile import RunWriter

    path = tmp_path / "small.h5"
    with RunWriter(path, source="acquired", meta=meta) as w:
        w.write_raw("a", np.arange(10.0), units="V", sample_rate_hz=100.0, physical_channel="cDAQ1Mod1/ai0")
        w.write_raw("b", np.ones(10), units="A", sample_rate_hz=100.0)
        w.add_event(0.05, "lowered", "row units down")
    return path


@pytest.fixture(scope="session")
def attack_runs(tmp_path_factory):
    """A short processed simulated run (``sim.h5``) and the field-like raw run of it (``raw.h5``): the
    files the fault audit's attacks start from (docs: issue 30).  Copy them before changing them."""
    from drillrig.datasets.fieldlike import write_fieldlike_run
    from drillrig.simulation import simulate

    d = tmp_path_factory.mktemp("attack_runs")
    res = simulate(speed_mps=2.2, pressure_kpa=5500.0, depth_mm=25.0, duration_s=8.0, seed=1)
    res.write(d / "sim.h5")
    write_fieldlike_run(d / "raw.h5", res)
    return d


# what a disconnected sensor reads on each module: the NI-9220's, NI-9203's and NI-9237's top of range
RAIL = {"V": 10.4, "A": 0.0215, "V/V": 0.025}


def write_tdms_with_dead_channels(path: Path, run_path: Path, dead: dict[str, str]) -> Path:
    """A run's raw channels as a TDMS recording (a group per module, channels ``ai0``, …), each channel of
    ``dead`` (channel -> ``"empty"``, ``"nan"`` or ``"rail"``) declared without samples, all NaN, or stuck at
    its module's rail."""
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    from drillrig.runfile import open_run

    run = open_run(run_path)
    objects, groups = [RootObject({"name": "run with dead channels"})], set()
    for name in run.raw_channels:
        ch = run.raw(name)
        module, local = ch.stats.physical_channel.split("/")
        if module not in groups:
            groups.add(module)
            objects.append(GroupObject(module))
        data = {"empty": np.array([]), "nan": np.full(ch.data.size, np.nan),
                "rail": np.full(ch.data.size, RAIL[ch.stats.units]), None: ch.data}[dead.get(name)]
        objects.append(ChannelObject(module, local, data, properties={
            "wf_increment": 1.0 / ch.stats.sample_rate_hz, "wf_start_offset": 0.0, "unit_string": ch.stats.units}))
    with TdmsWriter(str(path)) as w:
        w.write_segment(objects)
    return path


@pytest.fixture(scope="session")
def dead_channel_run(tmp_path_factory):
    """``make(dead, source="synthetic_1p1mps")`` -> ``(recording, run)``: the sample run ``source`` written as a
    TDMS recording with the channels of ``dead`` dead (:func:`write_tdms_with_dead_channels`) and the raw run
    imported from it (made once per session: copy the run before processing it).  ``make.rail``: :data:`RAIL`."""
    from drillrig.interop.recording import import_recording
    from drillrig.runfile import open_run

    made = {}

    def make(dead: dict[str, str], source: str = "synthetic_1p1mps") -> tuple[Path, Path]:
        key = (source, tuple(sorted(dead.items())))
        if key not in made:
            folder = tmp_path_factory.mktemp("dead_channels")
            acquired = REPO / "sample_data" / f"{source}.h5"
            tdms = write_tdms_with_dead_channels(folder / "recording.tdms", acquired, dead)
            meta = {k: open_run(acquired).meta[k] for k in ("speed_mps", "hydraulic_pressure_kpa", "depth_mm")}
            made[key] = (tdms, import_recording(tdms, folder / "run.h5", config=REPO / "daq_configs" / "plotdrill.yaml",
                                                meta=meta))
        return made[key]

    make.rail = RAIL          # what the railed channels hold, by raw units
    return make
