"""What simulate(...) takes: conditions and seeds it checks up front, and pressures the model holds."""
from __future__ import annotations

import pytest

from drillrig.errors import ConfigError
from drillrig.simulation import Conditions, SimulationError, simulate
from drillrig.simulation.api import max_static_pressure_kpa
from drillrig.simulation.parameters import Parameters


def test_a_negative_seed_is_a_user_error_naming_the_seed():
    with pytest.raises(ConfigError, match=r"seed: expected an integer in \[0, inf\], got -1"):
        simulate(Conditions(2.2, 5500, 25, 1.0, -1))


def test_the_pressure_the_model_holds_rises_with_depth_and_covers_the_thesis_matrix():
    """Beyond it the row-unit cylinders press the row units past their link travel (found by
    bisecting the static equilibrium, to 50 kPa): about 11800 kPa at 0 mm, 14500 at 25 mm."""
    p = Parameters.load(None)
    at = {d: max_static_pressure_kpa(p, d) for d in (0.0, 25.0, 50.0)}
    assert 8275 < at[0.0] < at[25.0] < at[50.0] < 25000
    assert at[25.0] == pytest.approx(14500, abs=300)


def test_a_pressure_beyond_what_the_model_holds_says_so_and_what_works():
    limit = max_static_pressure_kpa(Parameters.load(None), 25.0)
    simulate(Conditions(2.2, limit, 25, 1.0, 1))                  # the limit itself runs
    for pressure in (limit + 500, 25000):    # past the link travel; no static equilibrium at all
        with pytest.raises(SimulationError, match=rf"{pressure:g} kPa is beyond what the model holds at 25 mm depth"
                                                  rf".*holds up to about {limit:.0f} kPa at this depth.*--pressure"):
            simulate(Conditions(2.2, pressure, 25, 1.0, 1))
