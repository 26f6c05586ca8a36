"""drillrig report renders every thesis figure for a mixed set of simulated and measured runs."""
import h5py
import numpy as np
import pandas as pd
import pytest

from drillrig.studies.report import FIGURES, runs_table, ReportRun, write_report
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


def test_report_refuses_an_unprocessed_run(tmp_path):
    import shutil

    from drillrig.errors import RunFileError
    from tests.studies.conftest import REPO

    raw = tmp_path / "raw.h5"
    shutil.copy(REPO / "sample_data" / "synthetic_1p1mps.h5", raw)
    with pytest.raises(RunFileError, match="not processed.*drillrig process"):
        write_report([raw], tmp_path / "r")
