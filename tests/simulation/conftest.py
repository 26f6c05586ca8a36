"""Shared simulator fixtures."""
import pytest

from drillrig.simulation import Parameters


@pytest.fixture(scope="session")
def params():
    return Parameters.load()
