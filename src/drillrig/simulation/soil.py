"""Soil-tire contact: Bekker-Wong rigid treadband with Wong's elastic rebound and soil memory
(thesis 2.2.2, 3.4.2, Eqs. 2.9-2.16, 3.1-3.2, A.51).

The treadband is a rigid circle (radius R, width b) and massless.  The terrain is a grid of
nodes (spacing dx) per wheel track, each with its original surface height and the deepest
sinkage it has seen (``umax``; as Project Chrono's SCM terrain keeps it).  At a node with
sinkage u below the original surface:

    loading   (u >= umax):  p = (kc/b + kphi) u^n                                   (2.9)
    unloading (u <  umax):  p = p(umax) - k_u (umax - u),  k_u = k0 + Au umax, p >= 0   (2.14-2.16)

Vertical and drag forces integrate p over the arc; on horizontally spaced nodes
``Fz = b sum(p) dx`` (3.1, since R cos(theta) d(theta) = dx) and ``Fx = -b sum(p tan(theta)) dx`` (3.2).
With the sidewall spring k(d) and a backward-Euler damper, the treadband height z solves

    G(z) = k(d) + c ((z - z_prev)/dt - zdot_wc) - Fz_soil(z) = 0,   d = z - (z_wc - R)    (A.51)

G is strictly increasing (dk/dd > 0, c/dt > 0, dFz_soil/dz <= 0), so it has one root and can
always be bracketed; loss of contact is simply a root above the surface.  This replaces the
thesis' transition-point heuristic and its secant / Nelder-Mead iterations.

Optional (off by default): a Grahn (1991)-type sinkage-rate factor ((w_ref + w)/w_ref)^m on
the loading pressure, w the downward speed of the treadband point (rolling v tan(theta) plus
the treadband's sinking rate).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

# contact description, one row per tire (float64 array), columns:
C_R, C_B, C_KA, C_KB, C_DAMP, C_N, C_K, C_K0, C_AU, C_TRACK = range(10)
N_CONTACT_COLS = 10


@njit(cache=True)
def sidewall(d, ka, kb):
    """Sidewall force and stiffness: a d + b d^2 in compression, a d in extension."""
    if d > 0.0:
        return ka * d + kb * d * d, ka + 2.0 * kb * d
    return ka * d, ka


@njit(cache=True)
def _surface_max(x_w, R, surf, x0, dx):
    j_lo = max(int(math.ceil((x_w - R - x0) / dx)), 0)
    j_hi = min(int(math.floor((x_w + R - x0) / dx)), surf.size - 1)
    zmax = -1e30
    for j in range(j_lo, j_hi + 1):
        if surf[j] > zmax:
            zmax = surf[j]
    return zmax


@njit(cache=True)
def soil_force(z_bot, x_w, zmax, R, b, n, k, k0, au, surf, umax, mult, x0, dx,
               v, zdot_down, m_rate, w_ref):
    """(Fz, Fx, dFz/dz_bot, deepest sinkage) of the treadband whose lowest point is at ``z_bot``."""
    span = zmax - z_bot
    if span <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    hw = math.sqrt(min(R * R, 2.0 * R * span)) + dx
    j_lo = max(int(math.ceil((x_w - hw - x0) / dx)), 0)
    j_hi = min(int(math.floor((x_w + hw - x0) / dx)), surf.size - 1)
    fz = 0.0
    fx = 0.0
    dfz = 0.0
    umx = 0.0
    for j in range(j_lo, j_hi + 1):
        dxr = x0 + j * dx - x_w
        q = R * R - dxr * dxr
        if q <= 0.0:
            continue
        root = math.sqrt(q)
        u = surf[j] - (z_bot + R - root)
        if u <= 0.0:
            continue
        kj = k * mult[j]
        um = umax[j]
        if u >= um:                                           # virgin loading, Eq. 2.9
            p = kj * math.exp(n * math.log(u))
            dp = n * p / u
            if m_rate != 0.0:
                w = v * dxr / root + zdot_down
                if w < 0.0:
                    w = 0.0
                f = ((w_ref + w) / w_ref) ** m_rate
                dp = dp * f                                   # rate term's slope left out: keeps G monotone
                p = p * f
        else:                                                 # Wong unloading / reloading, Eqs. 2.14-2.16
            ku = k0 + au * um
            p = kj * math.exp(n * math.log(um)) - ku * (um - u)
            if p <= 0.0:
                continue
            dp = ku
        fz += p
        dfz += dp
        fx -= p * dxr / root
        if u > umx:
            umx = u
    return fz * b * dx, fx * b * dx, -dfz * b * dx, umx


@njit(cache=True)
def solve_treadband(x_w, z_wc, zdot_wc, z_prev, dt, row, surf, umax, mult, x0, dx, v, m_rate, w_ref,
                    tol, max_iter):
    """Treadband height from the monotone force balance G(z) = 0 (bracketed safeguarded Newton).

    Returns (z_bot, Fz, Fx, dFz_soil/dz, sinkage, iterations, converged)."""
    R, b = row[C_R], row[C_B]
    ka, kb, c = row[C_KA], row[C_KB], row[C_DAMP]
    n, k, k0, au = row[C_N], row[C_K], row[C_K0], row[C_AU]
    zmax = _surface_max(x_w, R, surf, x0, dx)
    free = z_wc - R
    trail = z_prev + zdot_wc * dt
    hi = max(max(zmax, free), trail) + 1e-7       # G(hi) > 0: no soil force, d >= 0, ddot >= 0
    lo = min(free, trail) - 1e-7                  # G(lo) < 0: d < 0, ddot < 0, soil force >= 0
    if lo >= hi:
        lo = hi - 1e-6
    z = min(max(z_prev, lo), hi)
    fz = fx = dfz = umx = 0.0
    for it in range(max_iter):
        fz, fx, dfz, umx = soil_force(z, x_w, zmax, R, b, n, k, k0, au, surf, umax, mult, x0, dx,
                                      v, (z_prev - z) / dt, m_rate, w_ref)
        fs, ks = sidewall(z - free, ka, kb)
        g = fs + c * ((z - z_prev) / dt - zdot_wc) - fz
        if abs(g) < tol:
            return z, fz, fx, dfz, umx, it + 1, True
        if g > 0.0:
            hi = z
        else:
            lo = z
        slope = ks + c / dt - dfz
        z_new = z - g / slope
        # plain bisection after a few Newton steps: the slope leaves out the loading-rate term,
        # so with velocity-dependent sinkage Newton can crawl inside the bracket
        if not (lo < z_new < hi) or it >= 8:
            z_new = 0.5 * (lo + hi)
        if hi - lo < 1e-12:
            return z, fz, fx, dfz, umx, it + 1, True
        z = z_new
    return z, fz, fx, dfz, umx, max_iter, False


@njit(cache=True)
def commit_memory(z_bot, x_w, R, surf, umax, x0, dx):
    """Record the deepest sinkage at every node under the treadband (soil memory)."""
    zmax = _surface_max(x_w, R, surf, x0, dx)
    span = zmax - z_bot
    if span <= 0.0:
        return
    hw = math.sqrt(min(R * R, 2.0 * R * span)) + dx
    j_lo = max(int(math.ceil((x_w - hw - x0) / dx)), 0)
    j_hi = min(int(math.floor((x_w + hw - x0) / dx)), surf.size - 1)
    for j in range(j_lo, j_hi + 1):
        dxr = x0 + j * dx - x_w
        q = R * R - dxr * dxr
        if q <= 0.0:
            continue
        u = surf[j] - (z_bot + R - math.sqrt(q))
        if u > umax[j]:
            umax[j] = u


def static_sinkage_force(u: float, R: float, b: float, n: float, k: float) -> float:
    """Vertical force of a treadband pressed straight into flat virgin soil to sinkage ``u``
    (both halves loading), by the same node quadrature as the kernel on a fine grid."""
    dx = R / 4000.0
    x = np.arange(-R, R + dx / 2, dx)
    h = R - np.sqrt(np.maximum(R * R - x * x, 0.0))
    s = np.maximum(u - h, 0.0)
    return float(b * dx * np.sum(k * s ** n))
