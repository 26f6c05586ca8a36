"""The rest cache: a machine's static equilibrium and tool table read back from disk are the ones solved,
a different machine never reads another's, and a cache that cannot be used is passed over."""
from __future__ import annotations

import numpy as np
import pytest

from drillrig.simulation import model, rest_cache
from drillrig.simulation.parameters import Parameters


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv(rest_cache.CACHE_ENV, str(tmp_path / "cache"))
    return tmp_path / "cache" / "rest"


def _machine(pressure_kpa=5500.0, depth_mm=25.0):
    return model.build_machine(Parameters.load(), pressure_kpa, depth_mm)


def _same(a: model.StaticState, b: model.StaticState) -> None:
    for name, value in vars(a).items():
        np.testing.assert_array_equal(getattr(b, name), value, err_msg=name)


def test_the_equilibrium_read_back_is_the_one_solved(cache):
    m = _machine()
    solved = model._solve_static_equilibrium(m, m.laws)
    first = model.static_equilibrium(m)            # solves and stores
    stored = sorted(p.name for p in cache.glob("equilibrium-*.npz"))
    assert stored
    second = model.static_equilibrium(m)           # reads
    _same(solved, first)
    _same(solved, second)
    assert isinstance(second.residual, float)


def test_another_machine_or_other_laws_get_their_own_entry(cache):
    m = _machine()
    model.static_equilibrium(m)
    n_before = len(list(cache.glob("equilibrium-*.npz")))
    deeper = _machine(depth_mm=50.0)
    st = model.static_equilibrium(deeper)
    assert len(list(cache.glob("equilibrium-*.npz"))) == n_before + 1
    _same(model._solve_static_equilibrium(deeper, deeper.laws), st)
    laws = m.laws.copy()
    laws["tool_force_scale"] = 2.0                 # as an effect replaces a law
    _same(model._solve_static_equilibrium(m, laws), model.static_equilibrium(m, laws=laws))


def test_a_damaged_entry_is_solved_again(cache):
    m = _machine()
    model.static_equilibrium(m)
    for p in cache.glob("equilibrium-*.npz"):
        p.write_bytes(b"not an npz")
    _same(model._solve_static_equilibrium(m, m.laws), model.static_equilibrium(m))


def test_a_cache_that_cannot_be_written_is_passed_over(tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    monkeypatch.setenv(rest_cache.CACHE_ENV, str(blocker))      # its "rest" folder cannot be made
    m = _machine()
    _same(model._solve_static_equilibrium(m, m.laws), model.static_equilibrium(m))


def test_the_key_follows_the_code(monkeypatch):
    name = rest_cache.key_of("equilibrium", b"machine")
    monkeypatch.setattr(rest_cache, "code_stamp", lambda: "other code")
    assert rest_cache.key_of("equilibrium", b"machine") != name
