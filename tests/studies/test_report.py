"""drillrig report renders every thesis figure for a mixed set of simulated and measured runs."""
import h5py
import numpy as np
import pytest

from drillrig.studies.report import FIGURES, ReportRun, runs_table, write_report
from drillrig.studies.study import Study, run_study
from tests.studies.conftest import write_study


@pytest.fixture(scope="module")
def simulated_runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("sim")
    study = Study.load(write_study(d, "rep", duration_s=6.0, conditions={
        "speed_mps": [2.2, 3.3], "pressure_kpa": [5500, 8270], "depth_mm": 25}))
    table = run_study(study, d / "out", workers=0, write_runs=True, progress=False).table
    return list(table["run_file"])


def test_report_renders_every_figure_and_the_page(tmp_path, simulated_runs, processed_samples):
    from drillrig.cli import main

    out = tmp_path / "report"
    assert main(["report", *simulated_runs, *map(str, processed_samples), "--out", str(out)]) == 0
    page = (out / "index.html").read_text()
    for name in FIGURES:
        png = out / f"{name}.png"
        assert png.stat().st_size > 15_000, name       # axes, points and labels drawn, not an empty canvas
        assert f'src="{name}.png"' in page
    assert page.count("<tr") == 1 + 6                  # header + one row per run
    from drillrig.studies.report import FORCE_SIGNS
    assert f"Sign convention: {FORCE_SIGNS['pw_force']}" in page     # under Fig. 4.9


def test_report_values_are_the_runs_own(simulated_runs, processed_samples):
    paths = simulated_runs + [str(p) for p in processed_samples]
    table = runs_table([ReportRun.load(p) for p in paths])
    for path, (_, row) in zip(paths, table.iterrows()):
        with h5py.File(path) as h:
            assert row["pw_force_mean_n"] == pytest.approx(h["processed/pw_force"][()].mean(), rel=1e-12)
            share = h["analysis/peak_contribution/ru_accel_z"][()]
            assert row["peak_contribution_difference_pct"] == pytest.approx(share[0] - share[1])
            assert row["ru_accel_z_var"] == pytest.approx(np.var(h["processed/ru_accel_z"][()]), rel=1e-9)
    assert set(table["source"]) == {"simulated", "acquired"}
    assert sorted(table["speed_mps"]) == [1.1, 2.2, 2.2, 2.2, 3.3, 3.3]


def test_a_run_recorded_from_devices_daqmx_simulates_is_named_as_such(tmp_path, processed_samples):
    import shutil

    from drillrig.studies.report import _body

    run = tmp_path / "simulated_device.h5"
    shutil.copyfile(processed_samples[0], run)
    with h5py.File(run, "r+") as h:
        h["meta"].attrs["daq_is_simulated"] = 1
    table = runs_table([ReportRun.load(run), ReportRun.load(processed_samples[1])])
    assert list(table["daq_simulated"]) == [True, False]
    page = "\n".join(_body("t", table, {}))
    said = page.split("Recorded from DAQ devices that DAQmx simulates")[1].split("</p>")[0]
    assert table["run_id"][0] in said and table["run_id"][1] not in said
    assert "DAQmx simulates" not in "\n".join(_body("t", table.iloc[1:], {}))


def test_a_raw_run_is_reported_as_processing_it_would_give_and_its_file_is_left_as_it_was(tmp_path):
    import hashlib
    import shutil

    from drillrig.processing import process_run
    from tests.studies.conftest import REPO

    raw, on_disk = tmp_path / "raw.h5", tmp_path / "processed.h5"
    shutil.copy(REPO / "sample_data" / "synthetic_1p1mps.h5", raw)
    shutil.copy(raw, on_disk)
    before = hashlib.sha256(raw.read_bytes()).hexdigest()
    row = runs_table([ReportRun.load(raw)]).iloc[0]
    assert hashlib.sha256(raw.read_bytes()).hexdigest() == before      # processed in memory only
    process_run(on_disk)                                                  # the same run, processed to its file
    with h5py.File(on_disk) as h:
        assert row["pw_force_mean_n"] == pytest.approx(h["processed/pw_force"][()].mean(), rel=1e-12)
        assert row["ru_accel_z_var"] == pytest.approx(np.var(h["processed/ru_accel_z"][()]), rel=1e-9)
        share = h["analysis/peak_contribution/ru_accel_z"][()]
        assert row["peak_contribution_difference_pct"] == pytest.approx(share[0] - share[1])


def test_a_run_with_nothing_to_report_says_so(tmp_path):
    from drillrig.simulation import Conditions, simulate
    from drillrig.utils.errors import RunFileError

    path = tmp_path / "bare.h5"
    simulate(Conditions(2.2, 5500.0, 25.0, 6.0, 0)).write(path, analyse=False)
    with pytest.raises(RunFileError, match="nothing to report"):
        write_report([path], tmp_path / "r")


def test_a_raw_run_that_needs_options_to_process_names_them_and_drillrig_process(tmp_path, capsys):
    import shutil

    from drillrig.cli import main
    from drillrig.utils.shell import shell_command
    from tests.studies.conftest import REPO

    raw = tmp_path / "no lowering.h5"
    shutil.copy(REPO / "sample_data" / "synthetic_1p1mps.h5", raw)
    with h5py.File(raw, "r+") as h:        # the drill was never lowered: its window must be given by hand
        h["raw/p_ru"][...] = h["raw/p_ru"][0]
    before = raw.read_bytes()
    assert main(["report", str(raw), "--out", str(tmp_path / "rep"), "--no-single-inputs", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"{raw} (" in err and "no row-unit lowering found" in err and "--window T0:T1" in err
    assert f"process it first, `{shell_command(['drillrig', 'process', str(raw)])}`" in err and "Traceback" not in err
    assert raw.read_bytes() == before


def test_a_run_given_twice_is_reported_once_and_out_must_be_a_folder(tmp_path, processed_samples, capsys):
    from drillrig.cli import main

    run = str(processed_samples[0])
    a_file = tmp_path / "report.html"
    a_file.write_text("mine")
    assert main(["report", run, "--out", str(a_file), "--no-single-inputs", "--no-progress"]) == 2
    assert f"--out {a_file}: is a file, and a report is a folder" in capsys.readouterr().err
    assert a_file.read_text() == "mine"
    out = tmp_path / "rep"
    assert main(["report", run, run, "--out", str(out), "--no-single-inputs", "--no-progress"]) == 0
    assert f"{run}: given more than once; reported once" in capsys.readouterr().err
    assert (out / "index.html").read_text().count("<tr") == 1 + 1
    assert main(["report", str(tmp_path / "absent.h5"), "--out", str(tmp_path / "none"), "--no-progress"]) == 2
    assert not (tmp_path / "none").exists()          # nothing made for a report that could not be made


def test_the_sinkage_illustration_reproduces_the_thesis_numbers():
    """Thesis §4.3.1: Δu = 0.0026 m at 125 kPa and 0.00325 m at 150 kPa between the two soils (Eq. 2.8)."""
    from drillrig.studies.report import SINKAGE_SOILS_KPA_M, sinkage_m

    (k1, n1), (k2, n2) = SINKAGE_SOILS_KPA_M.values()
    for p, du in ((125.0, 0.0026), (150.0, 0.00325)):
        assert sinkage_m(p, k2, n2) - sinkage_m(p, k1, n1) == pytest.approx(du, abs=5e-5)
        assert k1 * sinkage_m(p, k1, n1) ** n1 == pytest.approx(p)        # the inverse of p = k u^n


def test_measured_and_simulated_are_drawn_apart_and_the_force_sign_is_stated(simulated_runs, processed_samples):
    from matplotlib.figure import Figure

    from drillrig.studies.report import (
        FORCE_SIGNS,
        STYLE,
        kind_of,
        plot_coherence_by_speed,
        plot_grouped,
        plot_psd_grid,
        plot_single_inputs,
    )

    runs = [ReportRun.load(p) for p in simulated_runs + [str(p) for p in processed_samples]]
    table = runs_table(runs)
    ax = Figure().subplots()
    plot_grouped(table, "ru_accel_z_var", ax)
    kinds = {kind_of(s) for s in table["source"]}
    assert kinds == {"measured", "simulated"}
    filled = {line.get_marker(): line.get_markerfacecolor() != "none" for line in ax.lines
              if line.get_marker() not in ("None", "", None)}
    assert filled == {"o": True, "s": False}                  # measured filled circles, simulated open squares
    assert {"measured", "simulated"} <= set(ax.get_legend_handles_labels()[1]) | {
        t.get_text() for t in ax.get_legend().get_texts()}
    single = {"all wheels": runs[0].spectrum.frequency_hz, "row unit only": runs[0].spectrum.frequency_hz}
    single = {k: (f, np.ones_like(f)) for k, f in single.items()}
    measured_runs = [r for r in runs if kind_of(r.source) == "measured"]
    for fig in (plot_psd_grid(runs), plot_coherence_by_speed(runs), plot_single_inputs(single, measured_runs, 2.2)):
        styles = {(line.get_label().split()[0].rstrip(":"), line.get_linestyle()) for a in fig.axes
                  for line in a.lines if line.get_label().split()[0].rstrip(":") in ("measured", "simulated")}
        assert styles == {("measured", "-"), ("simulated", "--")}
    assert STYLE["measured"]["ls"] != STYLE["simulated"]["ls"]
    # the convention stated is the one the data follow, measured and simulated: the cylinder presses the wheel
    # into the soil, so the mean packer force is negative on both sides (Fig. 4.9 plots it as it is)
    assert "compression" in FORCE_SIGNS["pw_force"] and FORCE_SIGNS["pw_force"].startswith("negative")
    assert (table["pw_force_mean_n"] < 0).all(), table[["source", "pw_force_mean_n"]]


def test_the_single_input_simulations_follow_the_thesis(tmp_path):
    """Fig. 4.11 (§4.3.2): the row unit responds to its own terrain most; tail-wheel input barely reaches it."""
    from drillrig.studies.report import single_input_spectra

    s = single_input_spectra(2.2, 5500, 25, duration_s=8.0, resolution_hz=0.5, progress=False)
    power = {k: float(np.sum(p)) for k, (f, p) in s.items()}
    assert power["row unit only"] > 0.5 * power["all wheels"]
    assert power["tail wheel only"] < 0.05 * power["all wheels"]


def test_a_run_with_a_dead_channel_is_reported_saying_what_processing_left_out_and_why(dead_channel_run, tmp_path,
                                                                                      processed_samples, capsys):
    import pandas as pd

    from drillrig.cli import main

    _, raw = dead_channel_run({"loadcell_pw": "rail"})       # raw: processed in memory for the report
    out = tmp_path / "report"
    assert main(["report", str(raw), *map(str, processed_samples), "--out", str(out)]) == 0
    said = ("run: left out by processing, so missing from the figures of them: pw_force (its channel loadcell_pw "
            "is dead: every sample is 0.025 V/V")
    assert said in capsys.readouterr().err
    page = (out / "index.html").read_text()
    assert "<b>Signals left out</b>" in page and said in page.replace("&#x27;", "'")
    table = pd.read_csv(out / "runs.csv", keep_default_na=False)
    assert dict(zip(table["run_id"], table["left_out"])) == {"run": "pw_force",
                                                              **{r: "" for r in table["run_id"] if r != "run"}}
    assert table.loc[table["run_id"] == "run", "pw_force_mean_n"].tolist() == [""]      # no force: no mean (NaN)
