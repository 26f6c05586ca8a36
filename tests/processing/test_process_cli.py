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
