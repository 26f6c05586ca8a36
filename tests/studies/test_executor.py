"""Executor pieces that need no cluster: the journal, the progress line, serial failure capture."""
import io

from drillrig.studies.executor import Journal, Progress, run_tasks


def test_journal_ignores_a_line_cut_short_and_appends_on_a_fresh_line(tmp_path):
    j = Journal(tmp_path / "journal.jsonl")
    j.append({"run_key": "a", "x": 1.0})
    with open(j.path, "a") as f:
        f.write('{"run_key": "b", "x"')          # killed mid-write
    assert list(j.rows()) == ["a"]
    j.append({"run_key": "c", "x": float("nan")})
    rows = j.rows()
    assert list(rows) == ["a", "c"]
    assert rows["c"]["x"] != rows["c"]["x"]       # NaN survives the round trip


def test_progress_line_has_count_rate_and_eta():
    p = Progress(4, stream=io.StringIO(), interval_s=0.0)
    assert "ETA --:--" in p.line()
    p.update()
    p.update(failed=True)
    line = p.line()
    assert "2/4 runs" in line and " 50%" in line and "1 failed" in line and "/min" in line
    assert "#" * 15 in line and "#" * 16 not in line


def _square_or_fail(x):
    if x == 3:
        raise ValueError("three is bad")
    return {"key": str(x), "status": "ok", "y": x * x}


def test_serial_run_records_a_failure_and_finishes_the_rest(tmp_path):
    j = Journal(tmp_path / "j.jsonl", key_field="key")
    rows, n = run_tasks(_square_or_fail, [1, 2, 3, 4], ["1", "2", "3", "4"], workers=0, journal=j, progress=False,
                        failure_row=lambda t, err: {"key": str(t), "status": "failed", "error": err})
    assert n == 4
    assert [r["status"] for r in rows] == ["ok", "ok", "failed", "ok"]
    assert rows[2]["error"] == "ValueError: three is bad"
    assert rows[3]["y"] == 16
    again, n = run_tasks(_square_or_fail, [1, 2, 3, 4], ["1", "2", "3", "4"], workers=0, journal=j, progress=False,
                         failure_row=lambda t, err: {})
    assert n == 0 and again == rows
