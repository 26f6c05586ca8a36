"""drillrig process over many files on the executor: parallel, one bad file recorded, the rest done."""
import shutil

import h5py
import numpy as np

from drillrig.studies.batch import process_many
from tests.studies.conftest import REPO


def test_process_many_on_the_cluster_matches_serial_and_records_a_bad_file(tmp_path, cluster_address):
    files = []
    for name in ("synthetic_1p1mps.h5", "synthetic_2p2mps.h5"):
        files.append(tmp_path / name)
        shutil.copy(REPO / "sample_data" / name, files[-1])
    broken = tmp_path / "broken.h5"
    broken.write_bytes(b"not an HDF5 file")
    rows = process_many([files[0], broken, files[1]], scheduler=cluster_address, progress=False)
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert str(broken) in rows[1]["error"]
    assert rows[2]["result"].run_id == "synthetic_2p2mps"
    with h5py.File(files[0]) as h:
        parallel = h["processed/ru_accel_z"][()]
    serial = process_many([files[0]], workers=0, progress=False)[0]
    assert serial["status"] == "ok"
    with h5py.File(files[0]) as h:
        assert np.array_equal(h["processed/ru_accel_z"][()], parallel)


def test_process_cli_uses_the_batch_executor_with_workers(tmp_path, capsys):
    from drillrig.cli import main

    a = tmp_path / "a.h5"
    shutil.copy(REPO / "sample_data" / "synthetic_1p1mps.h5", a)
    missing = tmp_path / "missing.h5"
    assert main(["process", str(a), str(missing), "--workers", "0"]) == 1
    out, err = capsys.readouterr()
    assert "processed 1 of 2 files, 1 failed" in out
    assert f"{missing}: error:" in err and "run synthetic_1p1mps: steady window" in out


def test_a_successful_two_worker_batch_is_quiet(tmp_path):
    """Dask logs only warnings by default, and a normal shutdown prints no traceback."""
    import subprocess
    import sys

    files = [tmp_path / f"{i}.h5" for i in range(2)]
    for f in files:
        shutil.copy(REPO / "sample_data" / "synthetic_1p1mps.h5", f)
    p = subprocess.run([sys.executable, "-m", "drillrig.cli", "process", *map(str, files), "--workers", "2"],
                       capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "processed 2 of 2 files" in p.stdout
    noise = [line for line in p.stderr.splitlines() if "INFO" in line or "Traceback" in line or "Error" in line]
    assert not noise, "\n".join(noise)
