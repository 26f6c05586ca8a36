"""One report layer for both diagnoses (diagnosis.report): a round of the engine is shown one way."""
from drillrig.diagnosis.report import round_section


def test_a_round_is_headed_by_what_it_tests_what_it_is_on_top_of_and_its_threshold():
    first = round_section(0, "forward", [], 9.5, ["effect"], [["a"]])
    assert "Round 1: candidates on the calibrated baseline: threshold 9.50" in first and "<td>a</td>" in first
    later = round_section(1, "forward", ["a"], 8.0, ["effect"], [["b"]])
    assert "Round 2 (on top of a): threshold 8.00" in later
    back = round_section(2, "backward", ["b"], 7.25, ["effect"], [["a"]], tested="a", note="why")
    assert "Round 3: is a still needed? (on top of b): threshold 7.25" in back and "<p>why</p>" in back
    assert "Round 3 (backward: an effect taken earlier tested again) (on top of b)" in round_section(
        2, "backward", ["b"], 7.25, ["effect"], [])
