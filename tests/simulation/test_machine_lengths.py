"""Machine lengths come from the parameter set, one owner for each."""
import math
import subprocess
import sys

import pytest
import yaml

from drillrig.processing import ProcessingOptions
from drillrig.simulation.parameters import DEFAULT_PARAMETER_FILE, MACHINE_LENGTH_LABELS, machine_lengths_m


def test_machine_lengths_are_the_parameter_set_s_geometry():
    # read the YAML independently of Parameters
    tree = yaml.safe_load(DEFAULT_PARAMETER_FILE.read_text())
    def v(section, *keys):
        return _leaf(tree[section], keys)

    lengths = machine_lengths_m()
    assert set(lengths) == set(MACHINE_LENGTH_LABELS)
    spacing = v("terrain", "furrow_row_spacing_m") / math.sin(math.radians(v("terrain", "furrow_crossing_angle_deg")))
    assert lengths["furrow_spacing_along_travel"] == pytest.approx(spacing, rel=1e-12)
    assert lengths["furrow_spacing_along_travel"] == pytest.approx(0.254 * math.sqrt(2), rel=1e-9)  # thesis 3.6.1
    assert lengths["opener_packer_distance"] == v("geometry", "opener_packer_separation_m") == 0.66  # thesis 3.4.3
    for tire in ("packer", "walking_axle", "tail_wheel"):
        key = f"{tire}_wheel_circumference".replace("_wheel_wheel", "_wheel")
        assert lengths[key] == pytest.approx(2 * math.pi * v("tires", tire, "radius_m"), rel=1e-12)


def _leaf(node, keys):
    for k in keys:
        node = node[k]
    return node["value"]


def test_machine_lengths_follow_a_changed_parameter_set(params):
    p = params.with_overrides({"terrain.furrow_crossing_angle_deg": 90.0, "geometry.opener_packer_separation_m": 0.8,
                               "tires.packer.radius_m": 0.25})
    lengths = machine_lengths_m(p)
    assert lengths["furrow_spacing_along_travel"] == pytest.approx(params["terrain.furrow_row_spacing_m"])
    assert lengths["opener_packer_distance"] == 0.8
    assert lengths["packer_wheel_circumference"] == pytest.approx(0.5 * math.pi)
    assert machine_lengths_m()["opener_packer_distance"] == 0.66      # the default set is untouched


def test_processing_defaults_to_the_parameter_set_and_a_measured_run_may_override():
    lengths = machine_lengths_m()
    opts = ProcessingOptions()
    assert opts.furrow_spacing_along_travel_m == lengths["furrow_spacing_along_travel"]
    assert opts.opener_packer_distance_m == lengths["opener_packer_distance"]
    assert ProcessingOptions(opener_packer_distance_m=0.7).opener_packer_distance_m == 0.7


def test_machine_lengths_are_light_no_numba_no_kernel():
    code = ("import sys; from drillrig.simulation.parameters import machine_lengths_m; machine_lengths_m(); "
            "heavy = [m for m in ('numba', 'scipy', 'drillrig.simulation.integrator') if m in sys.modules]; "
            "assert not heavy, heavy")
    subprocess.run([sys.executable, "-c", code], check=True)
