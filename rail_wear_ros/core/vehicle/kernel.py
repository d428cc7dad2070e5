"""Numba right-hand side of the 15-body vehicle model (see model.py for the layout).

All bodies move in their own track-following frames (origin on the track centre line at the
body's chainage, x tangent, y left in the canted track plane, z normal). Relative motions are
small; the reference motion (V, curvature, cant) is exact through the frame-to-frame transforms
precomputed on a chainage grid.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from .wheel_rail import N_DIAG, grid_cell, wheelset_contact

N_BODY = 15
N_RIGID = 7
N_DOF = 50
# two-body element kinds (force laws of _two_body_elements)
E_SPRING_DAMPER, E_MAXWELL, E_BUMP = range(3)
# scalar slots
S_V, S_G, S_S0, S_GMOD, S_MU, S_CN, S_RNOM, S_LINEAR, S_KTR, S_CTR, S_NMX = range(11)


@nb.njit(cache=True, inline="always")
def _interp_row(grid, first, step, s, out):
    i, t = grid_cell(grid.shape[0], first, step, s)
    for k in range(grid.shape[1]):
        out[k] = grid[i, k] + t * (grid[i + 1, k] - grid[i, k])


@nb.njit(cache=True)
def _interp_pair(grid, first, step, s, p, out):
    i, t = grid_cell(grid.shape[0], first, step, s)
    for k in range(grid.shape[2]):
        out[k] = grid[i, p, k] + t * (grid[i + 1, p, k] - grid[i, p, k])


@nb.njit(cache=True)
def _point(q, v, b, arm_ws, p, out_u, out_w):
    """Displacement and velocity (own frame) of point p (rel. to the body reference point)."""
    if b < N_RIGID:
        j = 6 * b
        rx, ry, rz = q[j + 3], q[j + 4], q[j + 5]
        wx, wy, wz = v[j + 3], v[j + 4], v[j + 5]
        if b >= 3:
            ry = 0.0
            wy = 0.0
    else:
        j = 6 * arm_ws[b - N_RIGID]
        k = 42 + (b - N_RIGID)
        rx, ry, rz = q[j + 3], q[k], q[j + 5]
        wx, wy, wz = v[j + 3], v[k], v[j + 5]
    out_u[0] = q[j] + ry * p[2] - rz * p[1]
    out_u[1] = q[j + 1] + rz * p[0] - rx * p[2]
    out_u[2] = q[j + 2] + rx * p[1] - ry * p[0]
    out_w[0] = v[j] + wy * p[2] - wz * p[1]
    out_w[1] = v[j + 1] + wz * p[0] - wx * p[2]
    out_w[2] = v[j + 2] + wx * p[1] - wy * p[0]
    # rotated lever for moments
    return rx, ry, rz


@nb.njit(cache=True)
def _apply(gen, b, arm_ws, p, rot, F):
    """Add force F (body's own frame) at lever p (rotated by rot) to the generalised forces."""
    lx = p[0] + rot[1] * p[2] - rot[2] * p[1]
    ly = p[1] + rot[2] * p[0] - rot[0] * p[2]
    lz = p[2] + rot[0] * p[1] - rot[1] * p[0]
    mx = ly * F[2] - lz * F[1]
    my = lz * F[0] - lx * F[2]
    mz = lx * F[1] - ly * F[0]
    if b < N_RIGID:
        gen[b, 0] += F[0]
        gen[b, 1] += F[1]
        gen[b, 2] += F[2]
        gen[b, 3] += mx
        gen[b, 4] += my
        gen[b, 5] += mz
    else:
        w = arm_ws[b - N_RIGID]
        gen[w, 0] += F[0]
        gen[w, 1] += F[1]
        gen[w, 2] += F[2]
        gen[w, 3] += mx
        gen[w, 5] += mz
        gen[b, 4] += my            # arm pitch


@nb.njit(cache=True)
def maxwell_rate(F, vrel, ks, c1, v0, c2):
    """dF/dt of a bilinear damper (c1 up to v0, c2 beyond) in series with stiffness ks
    (models.md section 4): ks (v_rel - f^-1(F))."""
    F0 = c1 * v0
    aF = abs(F)
    if aF <= F0:
        vd = F / c1
    else:
        vd = (v0 + (aF - F0) / c2) * (1.0 if F > 0 else -1.0)
    return ks * (vrel - vd)


@nb.njit(cache=True)
def _bump_force(tab, d):
    a = abs(d)
    n = tab.shape[0]
    if a <= tab[0, 0]:
        return 0.0
    f = 0.0
    if a >= tab[n - 1, 0]:
        slope = (tab[n - 1, 1] - tab[n - 2, 1]) / (tab[n - 1, 0] - tab[n - 2, 0])
        f = tab[n - 1, 1] + slope * (a - tab[n - 1, 0])
    else:
        for i in range(n - 1):
            if a <= tab[i + 1, 0]:
                f = tab[i, 1] + (tab[i + 1, 1] - tab[i, 1]) * (a - tab[i, 0]) / (tab[i + 1, 0] - tab[i, 0])
                break
    return f if d > 0 else -f


@nb.njit(cache=True, inline="always")
def _two_body_elements(kind, el_i, el_f, q, v, x, dx, V, gen, cog, ref, pair_of, arm_ws, pr, bump_tab,
                       uA, wA, uB, wB, PA, PB, F, FB, rotA, rotB):
    """Forces of all two-body elements of one kind (``el_i`` rows (A, B), ``el_f`` rows: point pA on
    body A, point pB on body B, then the kind's data) added to ``gen``. Common to every kind: both
    points' own-frame motion, B's point in A's frame (pair transform pp), the force F in A's frame
    on A at pA and its reaction rotated into B's frame on B at pB. Force laws:

    * E_SPRING_DAMPER: 3-D spring-damper, el_f[6:9] = rest offset, [9:12] stiffness, [12:15]
      damping, [15:18] preload;
    * E_MAXWELL: Maxwell damper along the unit vector el_f[6:9] (force = state x[2 N_DOF + e],
      its rate written to dx; el_f[9:13] = series stiffness, c1, v0, c2);
    * E_BUMP: lateral bump stop, force from ``bump_tab`` at the lateral deflection minus the rest
      lateral offset el_f[7] (el_f[6:9] = rest offset d0; it was el_f[6], the x component --
      the same value, 0, for the model.py layout, so results are unchanged).

    uA ... rotB are (3,) scratch arrays of the caller. One call per element list, not per element:
    the array arguments of a per-element helper (inlined or not) cost NRT reference counting in the
    hot loop (measured +60 % on the RHS); row views of one scratch array instead of ten arrays, +3 %."""
    for e in range(el_i.shape[0]):
        A = el_i[e, 0]
        B = el_i[e, 1]
        pA = el_f[e, 0:3]
        pB = el_f[e, 3:6]
        ra = _point(q, v, A, arm_ws, pA, uA, wA)
        rb = _point(q, v, B, arm_ws, pB, uB, wB)
        rotA[0], rotA[1], rotA[2] = ra
        rotB[0], rotB[1], rotB[2] = rb
        pp = pair_of[ref[B]]
        for k in range(3):
            PA[k] = cog[A, k] + pA[k] + uA[k]
            PB[k] = cog[B, k] + pB[k] + uB[k]
        if kind == E_SPRING_DAMPER:
            for k in range(3):
                acc = pr[pp, 9 + k]
                accv = V * pr[pp, 21 + k]
                for m in range(3):
                    acc += pr[pp, 3 * k + m] * PB[m]
                    accv += pr[pp, 3 * k + m] * wB[m] + V * pr[pp, 12 + 3 * k + m] * PB[m]
                dlt = acc - PA[k] - el_f[e, 6 + k]
                dv = accv - wA[k]
                F[k] = el_f[e, 9 + k] * dlt + el_f[e, 12 + k] * dv + el_f[e, 15 + k]
        elif kind == E_MAXWELL:
            vrel = 0.0
            for k in range(3):
                accv = V * pr[pp, 21 + k]
                for m in range(3):
                    accv += pr[pp, 3 * k + m] * wB[m] + V * pr[pp, 12 + 3 * k + m] * PB[m]
                vrel += (accv - wA[k]) * el_f[e, 6 + k]
            Fm = x[2 * N_DOF + e]
            dx[2 * N_DOF + e] = maxwell_rate(Fm, vrel, el_f[e, 9], el_f[e, 10], el_f[e, 11], el_f[e, 12])
            for k in range(3):
                F[k] = Fm * el_f[e, 6 + k]
        else:
            acc = pr[pp, 9 + 1]
            for m in range(3):
                acc += pr[pp, 3 + m] * PB[m]
            dly = acc - PA[1] - el_f[e, 7]          # minus the rest lateral offset d0_y (el_f = pA, pB, d0)
            F[0] = 0.0
            F[1] = _bump_force(bump_tab, dly)
            F[2] = 0.0
        _apply(gen, A, arm_ws, pA, rotA, F)
        for k in range(3):
            FB[k] = -(pr[pp, k] * F[0] + pr[pp, 3 + k] * F[1] + pr[pp, 6 + k] * F[2])
        _apply(gen, B, arm_ws, pB, rotB, FB)


@nb.njit(cache=True)
def rhs(t, x, dx, sc, minv, cog, ref, pair_of, arm_ws, body_off,
        sd_i, sd_f, mx_i, mx_f, rot_i, rot_f, bump_i, bump_f, bump_tab,
        pair_grid, pair_first, pair_step, frame_grid, frame_first, frame_step,
        irr_grid, irr_first, irr_step, ctab, ctab_first, ctab_step, ws_inertia,
        diag, acc_out):
    """State derivative. x = [q(50), v(50), maxwell forces]. Fills diag (4,2,2,N_DIAG) and
    acc_out (50) with the accelerations."""
    V = sc[S_V]
    g = sc[S_G]
    s_v = sc[S_S0] + V * t
    q = x[0:N_DOF]
    v = x[N_DOF:2 * N_DOF]
    gen = np.zeros((N_BODY, 6))
    # --- frame data per rigid body
    fr = np.zeros((N_RIGID, 4))
    row = np.zeros(4)
    for b in range(N_RIGID):
        _interp_row(frame_grid, frame_first, frame_step, s_v + body_off[b], row)
        for k in range(4):
            fr[b, k] = row[k]
    # --- pair transforms (6 pairs): Rm(9) Dv(3) dRm(9) dDv(3) dalpha, ddalpha
    pr = np.zeros((6, 26))
    prow = np.zeros(26)
    for p in range(6):
        _interp_pair(pair_grid, pair_first, pair_step, s_v, p, prow)
        for k in range(26):
            pr[p, k] = prow[k]
    uA = np.zeros(3)
    wA = np.zeros(3)
    uB = np.zeros(3)
    wB = np.zeros(3)
    PA = np.zeros(3)
    PB = np.zeros(3)
    F = np.zeros(3)
    FB = np.zeros(3)
    rotA = np.zeros(3)
    rotB = np.zeros(3)
    # --- two-body elements in this order (the sums into gen keep it): spring-dampers (3-D, in A's
    # frame), Maxwell dampers, rotational elements, lateral bump stops
    _two_body_elements(E_SPRING_DAMPER, sd_i, sd_f, q, v, x, dx, V, gen, cog, ref, pair_of, arm_ws, pr,
                       bump_tab, uA, wA, uB, wB, PA, PB, F, FB, rotA, rotB)
    _two_body_elements(E_MAXWELL, mx_i, mx_f, q, v, x, dx, V, gen, cog, ref, pair_of, arm_ws, pr,
                       bump_tab, uA, wA, uB, wB, PA, PB, F, FB, rotA, rotB)
    # --- rotational elements (relative rotation about one axis, incl. frame roll difference)
    for e in range(rot_i.shape[0]):
        A = rot_i[e, 0]
        B = rot_i[e, 1]
        ax = rot_i[e, 2]
        if A < N_RIGID:
            aA = q[6 * A + 3 + ax]
            vA = v[6 * A + 3 + ax]
        else:
            aA = q[42 + A - N_RIGID]
            vA = v[42 + A - N_RIGID]
        if B < N_RIGID:
            aB = q[6 * B + 3 + ax]
            vB = v[6 * B + 3 + ax]
        else:
            aB = q[42 + B - N_RIGID]
            vB = v[42 + B - N_RIGID]
        if ax == 0:
            pp = pair_of[ref[B]]
            aB += pr[pp, 24]
            vB += V * pr[pp, 25]
        M = rot_f[e, 0] * (aB - aA) + rot_f[e, 1] * (vB - vA)
        if A < N_RIGID:
            gen[A, 3 + ax] += M
        else:
            gen[A, 4] += M
        if B < N_RIGID:
            gen[B, 3 + ax] -= M
        else:
            gen[B, 4] -= M
    # --- lateral bump stops
    _two_body_elements(E_BUMP, bump_i, bump_f, q, v, x, dx, V, gen, cog, ref, pair_of, arm_ws, pr,
                       bump_tab, uA, wA, uB, wB, PA, PB, F, FB, rotA, rotB)
    # --- speed-holding tie on the car body
    gen[0, 0] += -sc[S_KTR] * q[0] - sc[S_CTR] * v[0]
    # --- wheel-rail contact
    cf = np.zeros(6)
    irr = np.zeros(8)
    rnom = sc[S_RNOM]
    for w in range(4):
        b = 3 + w
        j = 6 * b
        _interp_row(irr_grid, irr_first, irr_step, s_v + body_off[b], irr)
        kappa = fr[b, 0]
        y_rel = q[j + 1] - irr[0]
        z_rel = q[j + 2] - irr[1]
        phi_rel = q[j + 3] - irr[2]
        yd_rel = v[j + 1] - V * irr[4]
        zd_rel = v[j + 2] - V * irr[5]
        phd_rel = v[j + 3] - V * irr[6]
        psi_rel = q[j + 5] - irr[7]
        wheelset_contact(ctab, ctab_first, ctab_step, y_rel, z_rel, phi_rel, yd_rel, zd_rel, phd_rel,
                         v[j], v[j + 1], v[j + 2], v[j + 3], q[j + 5], v[j + 5], psi_rel, v[j + 4],
                         V, kappa, irr[3], sc[S_GMOD], sc[S_MU], sc[S_CN], rnom, sc[S_LINEAR] > 0.5,
                         cf, diag[w])
        for k in range(6):
            gen[b, k] += cf[k]
        # gyroscopic coupling of the spinning wheelset
        Om = V / rnom + v[j + 4]
        Iyy = ws_inertia[1]
        gen[b, 3] += Iyy * Om * (v[j + 5] + V * kappa)
        gen[b, 5] -= Iyy * Om * v[j + 3]
    # --- gravity, centrifugal, frame yaw acceleration; accelerations
    for b in range(N_RIGID):
        m = 1.0 / minv[b, 0]
        kappa = fr[b, 0]
        al = fr[b, 2]
        ca = math.cos(al)
        sa = math.sin(al)
        gen[b, 1] += -m * (V * V * kappa * ca + g * sa)
        gen[b, 2] += -m * (g * ca - V * V * kappa * sa)
        gen[b, 5] += -(1.0 / minv[b, 5]) * V * V * fr[b, 1]
        for k in range(6):
            a = gen[b, k] * minv[b, k]
            dx[N_DOF + 6 * b + k] = a
            acc_out[6 * b + k] = a
    for a_ in range(8):
        b = N_RIGID + a_
        a = gen[b, 4] * minv[b, 4]
        dx[N_DOF + 42 + a_] = a
        acc_out[42 + a_] = a
    for k in range(N_DOF):
        dx[k] = v[k]
