"""The shared validators: messages say where, what was allowed, what came, and the likely intended spelling."""
import pytest

from drillrig.errors import ConfigError
from drillrig.validate import did_you_mean, reject_unknown_keys


def test_did_you_mean_picks_the_closest_known_spelling_or_says_nothing():
    assert did_you_mean(["sampel_rate"], ["sample_rate_hz", "channels"]) == " (did you mean 'sample_rate_hz'?)"
    assert did_you_mean(["zzz"], ["sample_rate_hz", "channels"]) == ""
    assert did_you_mean(["rnage", "chanels"], ["range", "channels"]) == \
        " (did you mean 'range' for 'rnage', 'channels' for 'chanels'?)"


def test_reject_unknown_keys_lists_the_allowed_ones():
    with pytest.raises(ConfigError, match=r"^f\.yaml: unknown key\(s\) \['spead'\] \(did you mean 'speed'\?\); "
                                          r"allowed: \['depth', 'speed'\]"):
        reject_unknown_keys({"spead": 1, "depth": 2}, ["speed", "depth"], "f.yaml")
    reject_unknown_keys({"speed": 1}, ["speed", "depth"], "f.yaml")


def test_numpy_scalars_are_numbers_and_integers():
    import numpy as np

    from drillrig.validate import check_number

    assert check_number(np.int64(6), "seed", lo=0, integer=True) == 6
    assert check_number(np.float32(2.5), "speed", lo=0.0) == 2.5
