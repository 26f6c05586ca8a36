"""Fixtures for the effect tests."""
import numpy as np
import pytest

from drillrig.simulation import integrator as K


@pytest.fixture
def long_inputs():
    """Bare SimulationInputs on a 2 km flat grid (for checking what an effect writes)."""
    from drillrig.simulation.inputs import SimulationInputs
    from drillrig.simulation.model import TRACKS

    def make(n_nodes=400_001, dx=0.005, speed=2.2, n_steps=400_000, dt=0.0025):
        z = {t: np.zeros(n_nodes) for t in TRACKS}
        taper = {t: np.clip(np.arange(n_nodes) * dx / 2.0, 0, 1) for t in TRACKS}
        return SimulationInputs(x0_m=0.0, dx_m=dx, dt_s=dt, n_steps=n_steps, speed_mps=speed,
                                roughness={t: v.copy() for t, v in z.items()},
                                furrow={t: v.copy() for t, v in z.items()},
                                extra_height={t: v.copy() for t, v in z.items()},
                                soil_strength={t: np.ones(n_nodes) for t in TRACKS},
                                external_force=np.zeros((n_steps, K.N_EXT)), coefficients={}, taper=taper)
    return make
