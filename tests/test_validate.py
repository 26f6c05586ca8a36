"""The shared validators: messages say where, what was allowed, what came, and the likely intended spelling."""
import pytest

from drillrig.errors import ConfigError
from drillrig.validate import as_names, as_seeds, did_you_mean, reject_unknown_keys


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


def test_one_name_is_a_list_of_one_not_its_letters():
    assert as_names("masses.row_unit_kg", "params") == ["masses.row_unit_kg"]
    assert as_names(("a", "b"), "params") == ["a", "b"] and as_names(None, "params") is None
    with pytest.raises(ConfigError, match="params: expected a name or a list of names, got"):
        as_names(["a", 3], "params")


def test_seeds_are_a_count_as_on_the_command_line_or_the_seeds_themselves():
    assert as_seeds(3, "seeds") == (0, 1, 2) and as_seeds([7, 9], "seeds") == (7, 9)
    for bad in (0, -2, 2.5, [1.5], [-1], ["x"], "12", []):
        with pytest.raises(ConfigError, match="seeds: expected a count of seeds"):
            as_seeds(bad, "seeds")
