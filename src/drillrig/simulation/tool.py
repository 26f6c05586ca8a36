"""Soil-tool forces on the hoe opener: McKyes and Ali (1977) with the N-factors of Zhang and
Kushwaha (1995) (thesis section 2.2.1, Eqs. 2.2-2.7, and 3.4.4).

The extracted Eq. 2.2 lacks the tool width; restored (McKyes 1985)::

    P = w (gamma d^2 N_gamma + c d N_c + q d N_q)                                 (2.2)
    N_gamma = (cot a + cot b)/2 * (1 + 2 d/(3 w) s) * sin(b + phi) / sin(a + dl + b + phi)   (2.3)
    N_q     = (cot a + cot b)   * (1 +   d/w    s) * sin(b + phi) / sin(a + dl + b + phi)    (2.4)
    N_c     = cos(phi) (1 + d/w s) / (sin b sin(a + dl + b + phi))                       (2.5)
    s = sqrt(cot^2 b + 2 cot a cot b)   (the side crescents' r sin(rho) / d)

a = rake angle from the horizontal, dl = soil-metal friction angle, b = failure-plane angle,
found by minimising P (the soil fails where it is weakest).  The soil pushes the tool
back with ``H = P sin(a + dl)`` (2.6) and down with ``P cos(a + dl)`` (2.7): the vertical
force on the tool is ``-P cos(a + dl)``, a lift when ``a + dl > 90 deg``.
Face adhesion is neglected as in McKyes-Ali; side adhesion acts as depth-rate damping.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ToolSoil:
    width_m: float
    rake_rad: float
    delta_rad: float          # soil-metal friction angle
    phi_rad: float            # internal friction angle
    cohesion_pa: float
    unit_weight_n_per_m3: float
    surcharge_pa: float = 0.0

    @classmethod
    def from_parameters(cls, p) -> ToolSoil:
        return cls(width_m=p["tool.width_m"], rake_rad=np.radians(p["tool.rake_angle_deg"]),
                   delta_rad=np.radians(p["tool.soil_metal_friction_deg"]),
                   phi_rad=np.radians(p["tool.friction_angle_deg"]), cohesion_pa=p["tool.cohesion_pa"],
                   unit_weight_n_per_m3=p["tool.unit_weight_n_per_m3"], surcharge_pa=p["tool.surcharge_pa"])


def n_factors(beta: float, depth_m: float, s: ToolSoil) -> tuple[float, float, float]:
    """(N_gamma, N_c, N_q) of Eqs. 2.3-2.5 for failure angle ``beta``; width -> inf gives the 2-D wedge."""
    a, dl, phi = s.rake_rad, s.delta_rad, s.phi_rad
    cot_a, cot_b = 1.0 / np.tan(a), 1.0 / np.tan(beta)
    side = np.sqrt(max(cot_b ** 2 + 2.0 * cot_a * cot_b, 0.0)) * depth_m / s.width_m
    den = np.sin(a + dl + beta + phi)
    n_gamma = 0.5 * (cot_a + cot_b) * (1.0 + 2.0 / 3.0 * side) * np.sin(beta + phi) / den
    n_q = (cot_a + cot_b) * (1.0 + side) * np.sin(beta + phi) / den
    n_c = np.cos(phi) * (1.0 + side) / (np.sin(beta) * den)
    return n_gamma, n_c, n_q


def cutting_force(beta: float, depth_m: float, s: ToolSoil) -> float:
    """P of Eq. 2.2 (N) for a given failure angle."""
    ng, nc, nq = n_factors(beta, depth_m, s)
    d = depth_m
    return s.width_m * (s.unit_weight_n_per_m3 * d * d * ng + s.cohesion_pa * d * nc + s.surcharge_pa * d * nq)


def beta_bounds(s: ToolSoil) -> tuple[float, float]:
    """Failure angles with a positive denominator sin(a + dl + b + phi)."""
    hi = min(np.pi / 2 - 1e-3, np.pi - (s.rake_rad + s.delta_rad + s.phi_rad) - 1e-3)
    return 1e-3, hi


def solve(depth_m: float, s: ToolSoil) -> tuple[float, float, float, float]:
    """``(P, beta, H, V)`` at ``depth_m``: beta minimises P; H is the draft (backwards on the tool),
    V the vertical force on the tool (positive up)."""
    # imported here: a machine whose table is in the rest cache never needs scipy.optimize
    from scipy.optimize import minimize_scalar

    lo, hi = beta_bounds(s)
    res = minimize_scalar(lambda b: cutting_force(b, depth_m, s), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-7})
    p_n = float(res.fun)
    ad = s.rake_rad + s.delta_rad
    return p_n, float(res.x), p_n * np.sin(ad), -p_n * np.cos(ad)   # Eqs. 2.6, 2.7


TABLE_SIZE = 151          # depths in the kernel's force table


def force_table(s: ToolSoil, max_depth_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Depth grid with draft H(d) and lift V(d) for the kernel's linear interpolation."""
    depth = np.linspace(0.0, max_depth_m, TABLE_SIZE)
    h, v = np.zeros(TABLE_SIZE), np.zeros(TABLE_SIZE)
    for i, d in enumerate(depth[1:], start=1):
        _, _, h[i], v[i] = solve(d, s)
    return depth, h, v
