"""What every result shares (comparison.result): JSON-ready numbers, the printed table, the JSON file."""
import json

import numpy as np

from drillrig.comparison.result import Result, plain


def test_plain_makes_numpy_and_nan_json_ready():
    got = plain({1: np.arange(2), "x": (np.float32(0.5), np.nan), "b": np.bool_(True), "s": b"t"})
    assert got == {"1": [0, 1], "x": [0.5, None], "b": True, "s": "t"}
    assert json.dumps(got, allow_nan=False)


def test_a_result_prints_as_its_table_and_writes_its_json(tmp_path):
    class Small(Result):
        def table(self):
            return "the words"

        def to_json(self):
            return {"n": 1}

    assert str(Small()) == "the words"
    path = Small().write_json(tmp_path / "out" / "r.json")
    assert json.loads(path.read_text()) == {"n": 1}
