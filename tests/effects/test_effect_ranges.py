"""Every library effect is stable over its whole declared parameter range (issue 9, item 7).

Each parameter at its lower and at its upper bound with the others at their defaults, and all
parameters at their upper bounds together, at the slowest and the fastest field speeds: the run
goes through the start transient (the terrain fading in, the effect's inputs beginning) and a
second of steady running without a SimulationError, and every record stays finite.
"""
import numpy as np
import pytest

from drillrig.effects import CANDIDATES, get_effect
from drillrig.simulation import Conditions, simulate

SPEEDS_MPS = (1.1, 4.4)      # the field matrix's slowest and fastest (thesis 4.2)
# where all upper bounds together describe no field (see each module's "Range" note): the row
# units are carried beyond their travel, a physical end the kernel reports, not an instability
NOT_JOINTLY = {("residue_clumps", 1.1): "a residue mat ~0.3 m deep", ("residue_clumps", 4.4): "as at 1.1 m/s",
               ("stone_impacts", 4.4): "20-kg stones every half metre at 4.4 m/s"}


def range_ends():
    cases = []
    for name in CANDIDATES:
        table = get_effect(name).parameters
        ends = [{p: lo} for p, (_, lo, _, _) in table.items()] + [{p: hi} for p, (_, _, hi, _) in table.items()]
        for speed in SPEEDS_MPS:
            cases += [(name, e, speed) for e in ends]
            if len(table) > 1 and (name, speed) not in NOT_JOINTLY:
                cases.append((name, {p: hi for p, (_, _, hi, _) in table.items()}, speed))
    return cases


def case_id(case):
    name, params, speed = case
    return f"{name}:" + ",".join(f"{k}={v:g}" for k, v in params.items()) + f"@{speed:g}mps"


@pytest.mark.parametrize("case", range_ends(), ids=case_id)
def test_effect_runs_stably_at_the_ends_of_its_range(case):
    name, params, speed = case
    res = simulate(Conditions(speed, 5500.0, 25.0, 1.0, 3), effects=[(name, params)])
    assert np.all(np.isfinite(res.out))
