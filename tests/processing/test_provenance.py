"""The processing-step decorator records each call's arguments, bound and with defaults applied."""
import json
from dataclasses import dataclass, field

import numpy as np

from drillrig.processing.provenance import MAX_RECORDED_ELEMENTS, processing_step, summarise


@dataclass
class Chain:
    provenance: list = field(default_factory=list)


@processing_step("scale", skip=("data",))
def scale(chain, data, factor, *, offset=0.0, **extra):
    return data * factor + offset


def test_a_call_records_its_bound_arguments_with_defaults_and_flattened_extras():
    chain = Chain()
    assert scale(chain, np.ones(3), 2.0, mode="fast").tolist() == [2.0, 2.0, 2.0]
    scale(chain, np.ones(3), factor=3, offset=1.5)
    assert chain.provenance == [{"step": "scale", "params": {"factor": 2.0, "offset": 0.0, "mode": "fast"}},
                                {"step": "scale", "params": {"factor": 3, "offset": 1.5}}]
    json.dumps(chain.provenance)                     # what the run file stores


def test_a_changed_default_is_what_gets_recorded():
    chain = Chain()
    original = scale.__wrapped__.__kwdefaults__["offset"]
    scale.__wrapped__.__kwdefaults__["offset"] = 7.0
    try:
        assert scale(chain, np.zeros(1), 1.0)[0] == 7.0
    finally:
        scale.__wrapped__.__kwdefaults__["offset"] = original
    assert chain.provenance[0]["params"]["offset"] == 7.0


def test_arrays_are_summarised_not_stored():
    big = np.zeros((3, 1000), dtype=np.float32)
    small = np.arange(MAX_RECORDED_ELEMENTS, dtype=float)
    assert summarise(big) == "<float32 array (3, 1000)>"
    assert summarise(small) == small.tolist()
    assert summarise({"a": (np.float64(1.5), [big])}) == {"a": [1.5, ["<float32 array (3, 1000)>"]]}

    @dataclass
    class Geometry:
        length_m: float
        _cache: dict = field(default_factory=dict)

    assert summarise(Geometry(0.3)) == {"length_m": 0.3}


def test_a_step_that_states_its_method_records_it_beside_its_arguments():
    @processing_step("convert", method="applied after decimation")
    def convert(chain, *, gain):
        return gain

    chain = Chain()
    convert(chain, gain=2.0)
    assert chain.provenance == [{"step": "convert", "params": {"gain": 2.0}, "method": "applied after decimation"}]
