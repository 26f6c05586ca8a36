"""``drillrig process`` options: the window spans are parsed with a message that names the text."""
import argparse

import pytest

from drillrig.processing.cli import parse_span


def test_a_span_is_two_times_in_seconds():
    assert parse_span("12.5:80") == (12.5, 80.0)


@pytest.mark.parametrize("text", ["12.5", "a:b", "10:5", "1:2:3", "nan:4", "5:5"])
def test_a_bad_span_is_refused_naming_it(text):
    with pytest.raises(argparse.ArgumentTypeError, match=repr(text).replace("(", r"\(")):
        parse_span(text)


def test_a_file_given_twice_is_processed_once_with_a_warning(repo, tmp_path, capsys, monkeypatch):
    import shutil
    import warnings

    from drillrig.cli import main

    run = tmp_path / "run.h5"
    shutil.copyfile(repo / "sample_data" / "synthetic_1p1mps.h5", run)
    monkeypatch.setattr(warnings, "showwarning", warnings.showwarning)   # main() routes warnings to lines
    monkeypatch.chdir(tmp_path)
    assert main(["process", "run.h5", str(run)]) == 0
    out, err = capsys.readouterr()
    assert out.count("steady window") == 1
    assert f"{run}: given more than once; processed once" in err


def test_figures_of_runs_sharing_a_run_id_do_not_overwrite_one_another(repo, tmp_path, capsys):
    import shutil

    from drillrig.cli import main

    runs = []
    for day in ("day1", "day2"):                    # the same file name (and run id) on two days
        (tmp_path / day).mkdir()
        runs.append(tmp_path / day / "run1.h5")
        shutil.copyfile(repo / "sample_data" / "synthetic_1p1mps.h5", runs[-1])
    figs = tmp_path / "figs"
    assert main(["process", *map(str, runs), "--plot", str(figs)]) == 0
    variance = sorted(p.name for p in figs.glob("*variance.png"))
    assert variance == ["synthetic_1p1mps_day1_run1_variance.png", "synthetic_1p1mps_day2_run1_variance.png"]
    assert main(["process", str(runs[0]), "--plot", str(tmp_path / "one")]) == 0      # alone: its run id
    assert [p.name for p in (tmp_path / "one").glob("*variance.png")] == ["synthetic_1p1mps_variance.png"]


def test_several_files_processed_one_after_another_show_a_bar_with_the_count(repo, tmp_path, capsys, monkeypatch):
    import io
    import shutil
    import sys

    from drillrig.cli import main

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    runs = [tmp_path / f"r{i}.h5" for i in range(2)]
    for r in runs:
        shutil.copy(repo / "sample_data" / "synthetic_1p1mps.h5", r)
    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    assert main(["process", *map(str, runs)]) == 0
    assert "process:" in term.getvalue() and "2/2" in term.getvalue() and "file" in term.getvalue()
    assert capsys.readouterr().out.count("steady window") == 2     # the summaries, on stdout as before
    one = Terminal()
    monkeypatch.setattr(sys, "stderr", one)
    assert main(["process", str(runs[0])]) == 0
    assert "1/1" not in one.getvalue()                               # one file: no bar
