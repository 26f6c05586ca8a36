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
