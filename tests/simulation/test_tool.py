"""McKyes-Ali opener forces against an independent 2-D wedge-equilibrium solve."""
import numpy as np
import pytest

from drillrig.simulation import tool


def wedge_force(beta, d, w, a, dl, phi, c, gamma, q):
    """Force P on a wide blade from the equilibrium of the soil wedge (2x2 linear solve)."""
    W = gamma * w * d * d * (1 / np.tan(a) + 1 / np.tan(beta)) / 2
    Q = q * w * d * (1 / np.tan(a) + 1 / np.tan(beta))
    C = c * w * d / np.sin(beta)
    # unknowns P (on the wedge at a + dl from the vertical) and R (on the failure plane at phi from its normal)
    A = np.array([[np.sin(a + dl), -np.sin(beta + phi)], [np.cos(a + dl), np.cos(beta + phi)]])
    rhs = np.array([C * np.cos(beta), C * np.sin(beta) + W + Q])
    P, R = np.linalg.solve(A, rhs)
    return P


@pytest.mark.parametrize("rake_deg", [45.0, 80.0])
def test_2d_limit_matches_wedge_equilibrium(rake_deg):
    s = tool.ToolSoil(width_m=1e7, rake_rad=np.radians(rake_deg), delta_rad=np.radians(22), phi_rad=np.radians(32),
                      cohesion_pa=12e3, unit_weight_n_per_m3=15700.0, surcharge_pa=500.0)
    d = 0.05
    P, beta, H, V = tool.solve(d, s)
    lo, hi = tool.beta_bounds(s)
    betas = np.linspace(lo, hi, 20001)
    Pw = np.array([wedge_force(b, d, s.width_m, s.rake_rad, s.delta_rad, s.phi_rad, 12e3, 15700.0, 500.0)
                   for b in betas])
    i = int(np.argmin(Pw))
    assert P == pytest.approx(Pw[i], rel=1e-5)
    assert beta == pytest.approx(betas[i], abs=2e-3)
    assert H == pytest.approx(P * np.sin(s.rake_rad + s.delta_rad))


def test_vertical_force_sign_and_side_effects():
    base = dict(width_m=0.025, delta_rad=np.radians(22), phi_rad=np.radians(32), cohesion_pa=12e3,
                unit_weight_n_per_m3=15700.0)
    _, _, _, v_lift = tool.solve(0.05, tool.ToolSoil(rake_rad=np.radians(80), **base))      # a + dl > 90: lift
    _, _, _, v_down = tool.solve(0.05, tool.ToolSoil(rake_rad=np.radians(45), **base))      # a + dl < 90: pulled down
    assert v_lift > 0 > v_down
    narrow = tool.solve(0.05, tool.ToolSoil(rake_rad=np.radians(80), **base))[0]
    wide_per_m = tool.solve(0.05, tool.ToolSoil(rake_rad=np.radians(80), **{**base, "width_m": 10.0}))[0] / 10.0
    assert narrow / 0.025 > 1.5 * wide_per_m       # 3-D side crescents add force on a narrow tine
