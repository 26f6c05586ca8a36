"""The numba kernel: planar kinematics, generalised forces and the time-stepping loop.

Generalised coordinates (thesis 3.4, A.2): q = [boom z, walking-axle angle, subframe angle,
row-unit link angle 1..3] (link angles relative to the subframe; the row units keep the
subframe's orientation through their parallel links, A.1.9).  The rear 4-bar links follow the
subframe angle through tabulated rotations psi(theta) (see linkage.py).

Every point p of the machine is ``r = r_base + R(angle) off``; its velocity Jacobian
``J`` (dr/dq) and velocity-product acceleration ``ac`` (the part of the acceleration at
zero qdd) are built along that chain, so that::

    M = sum m J^T J + I Ja^T Ja,      Q = sum J^T F  - sum (m J^T ac + I Ja^T alpha_c)     (A.1-A.58)

Integration: semi-implicit Euler with the velocity-dependent forces (tire dampers seen
through the treadband, side adhesion, friction and viscous laws) linearly implicit,
``(M + dt C) qdd = Q``, so stiff damping (e.g. a Coulomb law with a small regularising
speed) stays stable.  Each tire's treadband is solved per step (soil.solve_treadband); the
packer tracks are written online as the openers pass (Eq. 3.3).  No Python runs per step:
effects act through the input tracks, the external-force series and the coefficients.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from drillrig.simulation.soil import C_R, C_TRACK, commit_memory, solve_treadband

NQ = 6
N_RU = 3
N_CONTACT = 6          # walking axle front, rear, tail wheel, packers 1-3
N_TRACK = 8            # walking axle, tail wheel, packer 1-3, opener 1-3
TRACK_WA, TRACK_TW, TRACK_PW0, TRACK_OP0 = 0, 1, 2, 5

# point ids
P_BOOM, P_W, P_A, P_J, P_M, P_IMU, P_WACG, P_WF, P_WR, P_SFCG, P_K, P_C, P_D, P_SFACC, \
    P_HCG, P_SCG, P_E, P_TCG, P_TW, P_TSCG = range(20)
P_RU0 = 20                                 # per row unit k: P_RU0 + 8 k + offset
RU_B, RU_B3, RU_R1, RU_CG, RU_Y, RU_PC, RU_T, RU_ACC = range(8)
N_POINTS = P_RU0 + 8 * N_RU
# angle ids
A_WA, A_SF, A_H, A_S, A_T, A_TS, A_L0 = 0, 1, 2, 3, 4, 5, 6
N_ANG = A_L0 + N_RU

# coefficient ids (effects and switches act on these)
(K_FEEDBACK, K_LINK_COULOMB, K_LINK_COULOMB_VEL, K_LINK_VISCOUS, K_CYL_COULOMB, K_CYL_COULOMB_VEL,
 K_CYL_VISCOUS, K_HYD_STIFF, K_HYD_RELAX, K_SINK_RATE_EXP, K_SINK_RATE_REF, K_TOOL_SCALE, K_ADHESION,
 K_ADH_VEL, K_FRAME_FORCE, K_RU_FORCE, K_GRAVITY, K_TOL, K_MAXIT, K_TOOL_DEPTH_STEP) = range(20)
N_COEF = 20

# external force series columns
(E_OPENER_X0, E_OPENER_Z0) = (0, 3)        # opener tip k: x at 0+k, z at 3+k
(E_PACKER_X0, E_PACKER_Z0) = (6, 9)        # packer centre k
E_BOOM_Z, E_SF_Z = 12, 13                  # boom CG, subframe CG
N_EXT = 14

# output columns
O_T, O_Q, O_QD, O_QDD = 0, 1, 7, 13
O_A_IMU, O_A_SF, O_A_RU = 19, 21, 23       # (x, z) pairs; row units 3 pairs
O_ZTB, O_FZ, O_FX, O_SINK, O_SURF = 29, 35, 41, 47, 53      # per contact (6)
O_DEPTH, O_DRAFT, O_LIFT = 59, 62, 65      # per opener (3)
O_RU_CYL_LEN, O_FRAME_CYL_LEN, O_RU_CYL_F, O_FRAME_CYL_F = 68, 71, 72, 75
O_DOP, O_OPSURF, O_XBOOM, O_ITER = 76, 79, 82, 83
N_OUT = 84

# status codes
OK, ERR_CONTACT, ERR_UNSTABLE, ERR_NONFINITE = 0, 1, 2, 3


@njit(cache=True)
def _interp_uniform(x, x0, step, ys):
    """Linear interpolation in ``ys`` sampled at ``x0 + i step``, held at the ends (tables and tracks)."""
    s = (x - x0) / step
    i = int(math.floor(s))
    if i < 0:
        return ys[0]
    if i >= ys.size - 1:
        return ys[ys.size - 1]
    f = s - i
    return ys[i] * (1.0 - f) + ys[i + 1] * f


@njit(cache=True)
def kinematics(q, qd, pt_base, pt_ang, pt_off, boom_z0, lk, lk_t0, lk_step, R, JP, AC, ang, JA, W):
    """Positions R, Jacobians JP, velocity-product accelerations AC of all points."""
    # angles
    for a in range(N_ANG):
        for i in range(NQ):
            JA[a, i] = 0.0
    ang[A_WA] = q[1]
    JA[A_WA, 1] = 1.0
    ang[A_SF] = q[2]
    JA[A_SF, 2] = 1.0
    alc = np.zeros(N_ANG)
    th, thd = q[2], qd[2]
    for i in range(4):
        psi = _interp_uniform(th, lk_t0, lk_step, lk[0, i])
        dpsi = _interp_uniform(th, lk_t0, lk_step, lk[1, i])
        d2psi = _interp_uniform(th, lk_t0, lk_step, lk[2, i])
        ang[A_H + i] = psi
        JA[A_H + i, 2] = dpsi
        alc[A_H + i] = d2psi * thd * thd
    for k in range(N_RU):
        ang[A_L0 + k] = q[2] + q[3 + k]
        JA[A_L0 + k, 2] = 1.0
        JA[A_L0 + k, 3 + k] = 1.0
    for a in range(N_ANG):
        w = 0.0
        for i in range(NQ):
            w += JA[a, i] * qd[i]
        W[a] = w
    # points, in order (bases precede)
    for p in range(N_POINTS):
        b = pt_base[p]
        a = pt_ang[p]
        if b < 0:          # boom CG: vertical DOF only
            R[p, 0] = pt_off[p, 0]
            R[p, 1] = boom_z0 + q[0]
            for i in range(NQ):
                JP[p, 0, i] = 0.0
                JP[p, 1, i] = 0.0
            JP[p, 1, 0] = 1.0
            AC[p, 0] = 0.0
            AC[p, 1] = 0.0
            continue
        ox, oz = pt_off[p, 0], pt_off[p, 1]
        if a < 0:
            dxr, dzr = ox, oz
            for i in range(NQ):
                JP[p, 0, i] = JP[b, 0, i]
                JP[p, 1, i] = JP[b, 1, i]
            AC[p, 0] = AC[b, 0]
            AC[p, 1] = AC[b, 1]
        else:
            c, s = math.cos(ang[a]), math.sin(ang[a])
            dxr = c * ox - s * oz
            dzr = s * ox + c * oz
            w = W[a]
            for i in range(NQ):
                JP[p, 0, i] = JP[b, 0, i] - dzr * JA[a, i]
                JP[p, 1, i] = JP[b, 1, i] + dxr * JA[a, i]
            AC[p, 0] = AC[b, 0] - dzr * alc[a] - w * w * dxr
            AC[p, 1] = AC[b, 1] + dxr * alc[a] - w * w * dzr
        R[p, 0] = R[b, 0] + dxr
        R[p, 1] = R[b, 1] + dzr
    return alc


@njit(cache=True)
def _add_force(Q, JP, p, fx, fz):
    for i in range(NQ):
        Q[i] += JP[p, 0, i] * fx + JP[p, 1, i] * fz


@njit(cache=True)
def _add_damping(Cm, JP, p, dirx, dirz, c):
    """C += c (J^T e)(e^T J) for a damper of rate c acting along unit direction e at point p."""
    g = np.empty(NQ)
    for i in range(NQ):
        g[i] = JP[p, 0, i] * dirx + JP[p, 1, i] * dirz
    for i in range(NQ):
        for j in range(NQ):
            Cm[i, j] += c * g[i] * g[j]


@njit(cache=True)
def _add_pair_force(Q, Cm, JP, R, p1, p2, f, c_eff, v):
    """Force f pushing points p1 and p2 apart along their line (cylinder); returns (length, rate)."""
    ex = R[p1, 0] - R[p2, 0]
    ez = R[p1, 1] - R[p2, 1]
    ln = math.sqrt(ex * ex + ez * ez)
    ex /= ln
    ez /= ln
    g = np.empty(NQ)
    rate = 0.0
    for i in range(NQ):
        g[i] = (JP[p1, 0, i] - JP[p2, 0, i]) * ex + (JP[p1, 1, i] - JP[p2, 1, i]) * ez
        rate += g[i] * v[i]
    for i in range(NQ):
        Q[i] += f * g[i]
    if c_eff > 0.0:
        for i in range(NQ):
            for j in range(NQ):
                Cm[i, j] += c_eff * g[i] * g[j]
    return ln, rate


@njit(cache=True)
def _cholesky_solve(A, b):
    n = b.size
    L = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                if s <= 0.0:
                    return b * np.nan
                L[i, i] = math.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    y = np.empty(n)
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
    return x


@njit(cache=True)
def evaluate(q, qd, x_boom, v, dt, damp_on, geo_i, geo_f, lk, crow, c_pt, c_scale, surf, umax, mult,
             x0, dx, tool_h, tool_v, coef, ext_row, z_tb_prev, hyd_dev, out_contact, out_misc):
    """Mass matrix, damping matrix and generalised forces at one instant.

    ``damp_on`` = 0 gives the quasi-static contact (no sidewall damping), used for the static
    equilibrium and the linearisation.  Per-contact results go to ``out_contact`` (6 x 6:
    z_tb, Fz, Fx, dFz/dz, sinkage, converged) and the rest to ``out_misc``."""
    pt_base = geo_i[0]
    pt_ang = geo_i[1]
    body_pt = geo_i[2]
    body_ang = geo_i[3]
    pt_off = geo_f[0:N_POINTS, 0:2]
    boom_z0 = geo_f[N_POINTS, 0]
    lk_t0 = geo_f[N_POINTS, 1]
    lk_step = geo_f[N_POINTS + 1, 0]
    R = np.empty((N_POINTS, 2))
    JP = np.empty((N_POINTS, 2, NQ))
    AC = np.empty((N_POINTS, 2))
    ang = np.empty(N_ANG)
    JA = np.empty((N_ANG, NQ))
    W = np.empty(N_ANG)
    alc = kinematics(q, qd, pt_base, pt_ang, pt_off, boom_z0, lk, lk_t0, lk_step, R, JP, AC, ang, JA, W)
    M = np.zeros((NQ, NQ))
    Cm = np.zeros((NQ, NQ))
    Q = np.zeros(NQ)
    g = coef[K_GRAVITY]
    nb = body_pt.size
    for bi in range(nb):
        p = body_pt[bi]
        if p < 0:
            continue
        a = body_ang[bi]
        m = geo_f[N_POINTS + 2 + bi, 0]
        inertia = geo_f[N_POINTS + 2 + bi, 1]
        for i in range(NQ):
            Q[i] -= m * (JP[p, 0, i] * AC[p, 0] + JP[p, 1, i] * (AC[p, 1] + g))
            for j in range(NQ):
                M[i, j] += m * (JP[p, 0, i] * JP[p, 0, j] + JP[p, 1, i] * JP[p, 1, j])
        if a >= 0 and inertia > 0.0:
            for i in range(NQ):
                Q[i] -= inertia * JA[a, i] * alc[a]
                for j in range(NQ):
                    M[i, j] += inertia * JA[a, i] * JA[a, j]
    # tires (A.49-A.51 with the treadband solve)
    tol = coef[K_TOL]
    maxit = int(coef[K_MAXIT])
    iters = 0
    for ci in range(N_CONTACT):
        p = c_pt[ci]
        tr = int(crow[ci, C_TRACK])
        x_w = x_boom + R[p, 0]
        vz = 0.0
        for i in range(NQ):
            vz += JP[p, 1, i] * qd[i]
        row = crow[ci].copy()
        if damp_on == 0:
            row[4] = 0.0
        # quasi-static calls (damp_on = 0) have no loading rate: z_tb_prev is then only a guess
        z, fz, fx, dfz, sink, it, conv = solve_treadband(
            x_w, R[p, 1], vz, z_tb_prev[ci], dt, row, surf[tr], umax[tr], mult[tr], x0, dx, v,
            coef[K_SINK_RATE_EXP] if damp_on != 0 else 0.0, coef[K_SINK_RATE_REF], tol, maxit)
        iters += it
        sc = c_scale[ci]
        _add_force(Q, JP, p, sc * fx, sc * fz)
        if damp_on != 0:
            ks = -dfz
            c = row[4]
            ka = row[2] + 2.0 * row[3] * max(z - (R[p, 1] - row[C_R]), 0.0)
            c_eff = c * ks / (ka + c / dt + ks)
            _add_damping(Cm, JP, p, 0.0, 1.0, sc * c_eff)
        out_contact[ci, 0] = z
        out_contact[ci, 1] = fz
        out_contact[ci, 2] = fx
        out_contact[ci, 3] = dfz
        out_contact[ci, 4] = sink
        out_contact[ci, 5] = 1.0 if conv else 0.0
    # frame cylinder (3.4.1): constant force pushing boom point M and subframe point K apart
    ln, rate = _add_pair_force(Q, Cm, JP, R, P_M, P_K, coef[K_FRAME_FORCE], 0.0, qd)
    out_misc[0] = ln
    out_misc[1] = coef[K_FRAME_FORCE]
    # row units: cylinders, link friction/damping, opener, external forces
    for k in range(N_RU):
        base = P_RU0 + 8 * k
        # cylinder: constant force (+ series-compliance deviation) with optional friction and viscosity
        p1, p2 = base + RU_Y, base + RU_B3
        ex = R[p1, 0] - R[p2, 0]
        ez = R[p1, 1] - R[p2, 1]
        ln = math.sqrt(ex * ex + ez * ez)
        rate = 0.0
        for i in range(NQ):
            rate += ((JP[p1, 0, i] - JP[p2, 0, i]) * ex + (JP[p1, 1, i] - JP[p2, 1, i]) * ez) / ln * qd[i]
        f = coef[K_RU_FORCE] + hyd_dev[k]
        c_eff = coef[K_CYL_VISCOUS]
        fc = coef[K_CYL_COULOMB]
        if fc > 0.0:
            vs = coef[K_CYL_COULOMB_VEL]
            th_ = math.tanh(rate / vs)
            f -= fc * th_
            c_eff += fc * (1.0 - th_ * th_) / vs
        f -= coef[K_CYL_VISCOUS] * rate
        ln, rate = _add_pair_force(Q, Cm, JP, R, p1, p2, f, c_eff, qd)
        out_misc[2 + k] = ln
        out_misc[5 + k] = f
        out_misc[8 + k] = rate
        # link joint: Coulomb (tanh) and viscous torque on the relative link angle
        jl = 3 + k
        tc = coef[K_LINK_COULOMB]
        if tc > 0.0:
            ws = coef[K_LINK_COULOMB_VEL]
            th_ = math.tanh(qd[jl] / ws)
            Q[jl] -= tc * th_
            Cm[jl, jl] += tc * (1.0 - th_ * th_) / ws
        if coef[K_LINK_VISCOUS] > 0.0:
            Q[jl] -= coef[K_LINK_VISCOUS] * qd[jl]
            Cm[jl, jl] += coef[K_LINK_VISCOUS]
        # opener (3.4.4): McKyes-Ali draft/lift by depth, side adhesion against the vertical motion
        pt = base + RU_T
        xt = x_boom + R[pt, 0]
        surf_op = _interp_uniform(xt, x0, dx, surf[TRACK_OP0 + k])
        depth = surf_op - R[pt, 1]
        draft = 0.0
        lift = 0.0
        if depth > 0.0 and coef[K_TOOL_SCALE] > 0.0:
            sm = coef[K_TOOL_SCALE] * _interp_uniform(xt, x0, dx, mult[TRACK_OP0 + k])
            draft = sm * _interp_uniform(depth, 0.0, coef[K_TOOL_DEPTH_STEP], tool_h)
            lift = sm * _interp_uniform(depth, 0.0, coef[K_TOOL_DEPTH_STEP], tool_v)
            vzt = 0.0
            for i in range(NQ):
                vzt += JP[pt, 1, i] * qd[i]
            fa = sm * coef[K_ADHESION] * depth
            va = coef[K_ADH_VEL]
            act = 1.0 - math.exp(-abs(vzt) / va)         # exponential low-speed activation
            lift -= math.copysign(fa * act, vzt)
            if damp_on != 0:
                _add_damping(Cm, JP, pt, 0.0, 1.0, fa * math.exp(-abs(vzt) / va) / va)
        _add_force(Q, JP, pt, -draft + ext_row[E_OPENER_X0 + k], lift + ext_row[E_OPENER_Z0 + k])
        _add_force(Q, JP, base + RU_PC, ext_row[E_PACKER_X0 + k], ext_row[E_PACKER_Z0 + k])
        out_misc[11 + k] = depth
        out_misc[14 + k] = draft
        out_misc[17 + k] = lift
        out_misc[20 + k] = surf_op
        out_misc[23 + k] = R[pt, 1]
    _add_force(Q, JP, P_BOOM, 0.0, ext_row[E_BOOM_Z])
    _add_force(Q, JP, P_SFCG, 0.0, ext_row[E_SF_Z])
    out_misc[26] = iters
    return M, Cm, Q, R, JP, AC


@njit(cache=True)
def run_kernel(q0, qd0, ztb0, hyd0, n_steps, dt, v, x_boom0, geo_i, geo_f, lk, crow, c_pt, c_scale,
               surf, umax, mult, x0, dx, tool_h, tool_v, coef, ext, pw_base, tip_static, q_lim, out):
    """Integrate ``n_steps``; returns (status, failing step, failing coordinate or contact index).

    ``tip_static`` is (2, 3): the openers' static tip heights and their x positions at t = 0."""
    q = q0.copy()
    qd = qd0.copy()
    ztb = ztb0.copy()
    hyd = hyd0.copy()
    oc = np.zeros((N_CONTACT, 6))
    om = np.zeros(32)
    fb = coef[K_FEEDBACK]
    # next packer-track node to write, per row unit: the node just ahead of the opener tip at t = 0
    next_node = np.zeros(N_RU, dtype=np.int64)
    for k in range(N_RU):
        next_node[k] = int(math.floor((tip_static[1, k] - x0) / dx)) + 1
    n_ext = ext.shape[0]
    for n in range(n_steps):
        t = n * dt
        xb = x_boom0 + v * t
        er = ext[min(n, n_ext - 1)]
        M, Cm, Q, R, JP, AC = evaluate(q, qd, xb, v, dt, 1, geo_i, geo_f, lk, crow, c_pt, c_scale, surf, umax,
                                       mult, x0, dx, tool_h, tool_v, coef, er, ztb, hyd, oc, om)
        for ci in range(N_CONTACT):
            if oc[ci, 5] == 0.0:
                return ERR_CONTACT, n, ci
        A = M + dt * Cm
        qdd = _cholesky_solve(A, Q)
        for i in range(NQ):
            if not math.isfinite(qdd[i]):
                return ERR_NONFINITE, n, i
        # record
        o = out[n]
        o[O_T] = t
        for i in range(NQ):
            o[O_Q + i] = q[i]
            o[O_QD + i] = qd[i]
            o[O_QDD + i] = qdd[i]
        pts = (P_IMU, P_SFACC, P_RU0 + RU_ACC, P_RU0 + 8 + RU_ACC, P_RU0 + 16 + RU_ACC)
        for s in range(5):
            p = pts[s]
            ax = AC[p, 0]
            az = AC[p, 1]
            for i in range(NQ):
                ax += JP[p, 0, i] * qdd[i]
                az += JP[p, 1, i] * qdd[i]
            o[O_A_IMU + 2 * s] = ax
            o[O_A_IMU + 2 * s + 1] = az
        for ci in range(N_CONTACT):
            p = c_pt[ci]
            o[O_ZTB + ci] = oc[ci, 0]
            o[O_FZ + ci] = oc[ci, 1]
            o[O_FX + ci] = oc[ci, 2]
            o[O_SINK + ci] = oc[ci, 4]
            o[O_SURF + ci] = _interp_uniform(xb + R[p, 0], x0, dx, surf[int(crow[ci, C_TRACK])])
        for k in range(N_RU):
            o[O_DEPTH + k] = om[11 + k]
            o[O_DRAFT + k] = om[14 + k]
            o[O_LIFT + k] = om[17 + k]
            o[O_RU_CYL_LEN + k] = om[2 + k]
            o[O_RU_CYL_F + k] = om[5 + k]
            o[O_OPSURF + k] = om[20 + k]
            o[O_DOP + k] = om[23 + k] - tip_static[0, k]
        o[O_FRAME_CYL_LEN] = om[0]
        o[O_FRAME_CYL_F] = om[1]
        o[O_XBOOM] = xb
        o[O_ITER] = om[26]
        # soil memory and damper history
        for ci in range(N_CONTACT):
            p = c_pt[ci]
            commit_memory(oc[ci, 0], xb + R[p, 0], crow[ci, C_R], surf[int(crow[ci, C_TRACK])],
                          umax[int(crow[ci, C_TRACK])], x0, dx)
            ztb[ci] = oc[ci, 0]
        # packer terrain made online from the opener's (Eq. 3.3): nodes the opener tip has passed
        for k in range(N_RU):
            j_tip = int(math.floor((xb + R[P_RU0 + 8 * k + RU_T, 0] - x0) / dx))
            d_op = om[23 + k] - tip_static[0, k]
            while next_node[k] <= j_tip and next_node[k] < pw_base.shape[1]:
                surf[TRACK_PW0 + k, next_node[k]] = pw_base[k, next_node[k]] + fb * d_op
                next_node[k] += 1
        # hydraulic series compliance of the row-unit cylinders (off when stiffness is 0)
        if coef[K_HYD_STIFF] > 0.0:
            for k in range(N_RU):
                hyd[k] += dt * (-coef[K_HYD_STIFF] * om[8 + k] - hyd[k] / coef[K_HYD_RELAX])
        # semi-implicit Euler
        for i in range(NQ):
            qd[i] += dt * qdd[i]
            q[i] += dt * qd[i]
        for i in range(NQ):
            if abs(q[i]) > q_lim[i] or not math.isfinite(q[i]):
                return ERR_UNSTABLE, n, i
    return OK, n_steps, -1
