"""Compiled (numba) kernels of the blade equations: one blade evaluation, all blades, RK4.

The same formulas as the numpy version in :mod:`fmus.rotor.kernels` (which documents the
arguments); this module imports numba at the top and defines every kernel at module level,
so that ``numba.njit(cache=True)`` finds its on-disk cache in a later process.  (Kernels made
inside a factory function are closures: their cache key holds the closure's captured
dispatchers, which differ in every process, so each process compiled them again, 5-7 s.)
"""

from __future__ import annotations

import numba
import numpy as np

from .kernel_layout import N_CONSTS


@numba.njit(cache=True)
def _eval_one(psi, q, qd, qdd, hub, consts, damp, minv, x, wts,
              phi_w, dphi_w, ddphi_w, phi_v, dphi_v, ddphi_v, phi_t, dphi_t,
              S_w, S_v, basis, solve, loads, Q, L, qdd_out, wk3, wk):
    mu = consts[0]
    lam = consts[1]
    th0 = consts[2]
    th1c = consts[3]
    th1s = consts[4]
    A = consts[8]
    c = consts[9]
    cda = consts[10]
    km2 = consts[11]
    EIy = consts[12]
    EIz = consts[13]
    GJ = consts[14]
    nw = phi_w.shape[0]
    nv = phi_v.shape[0]
    nt = phi_t.shape[0]
    n = nw + nv + nt
    G = x.shape[0]
    cps = np.cos(psi)
    sps = np.sin(psi)
    r0 = hub[3]
    r1 = hub[4]
    r2 = hub[5]
    # 6 hub vectors rotated into the hub frame (X - r x X), then to blade components
    for k in range(3):
        wk3[0, k] = hub[6 + k] * consts[15]
        wk3[1, k] = hub[9 + k] * consts[16]
        wk3[2, k] = hub[12 + k] * consts[17]
        wk3[3, k] = hub[15 + k] * consts[18]
        wk3[5, k] = consts[5 + k]
    wk3[4, 0] = -mu
    wk3[4, 1] = 0.0
    wk3[4, 2] = -lam
    # dvf_h = -(omh x vf_h) with the unrotated omh, vf_h
    o0 = wk3[1, 0] - (r1 * wk3[1, 2] - r2 * wk3[1, 1])
    o1 = wk3[1, 1] - (r2 * wk3[1, 0] - r0 * wk3[1, 2])
    o2 = wk3[1, 2] - (r0 * wk3[1, 1] - r1 * wk3[1, 0])
    f0 = wk3[4, 0]
    f1 = wk3[4, 1]
    f2 = wk3[4, 2]
    wk3[6, 0] = -(o1 * f2 - o2 * f1)
    wk3[6, 1] = -(o2 * f0 - o0 * f2)
    wk3[6, 2] = -(o0 * f1 - o1 * f0)
    for i in range(7):
        X0 = wk3[i, 0]
        X1 = wk3[i, 1]
        X2 = wk3[i, 2]
        if i == 6:
            wk3[7 + i, 0] = X0
            wk3[7 + i, 1] = X1
            wk3[7 + i, 2] = X2
        else:
            wk3[7 + i, 0] = X0 - (r1 * X2 - r2 * X1)
            wk3[7 + i, 1] = X1 - (r2 * X0 - r0 * X2)
            wk3[7 + i, 2] = X2 - (r0 * X1 - r1 * X0)
    for i in range(7):
        wk3[14 + i, 0] = -cps * wk3[7 + i, 0] - sps * wk3[7 + i, 1]
        wk3[14 + i, 1] = sps * wk3[7 + i, 0] - cps * wk3[7 + i, 1]
        wk3[14 + i, 2] = wk3[7 + i, 2]
        wk3[21 + i, 0] = sps * wk3[7 + i, 0] - cps * wk3[7 + i, 1]
        wk3[21 + i, 1] = cps * wk3[7 + i, 0] + sps * wk3[7 + i, 1]
        wk3[21 + i, 2] = 0.0
    vb0 = wk3[14 + 0, 0]
    vb1 = wk3[14 + 0, 1]
    vb2 = wk3[14 + 0, 2]
    dvb0 = wk3[21 + 0, 0] + wk3[14 + 2, 0]
    dvb1 = wk3[21 + 0, 1] + wk3[14 + 2, 1]
    dvb2 = wk3[21 + 0, 2] + wk3[14 + 2, 2]
    om0 = wk3[14 + 1, 0]
    om1 = wk3[14 + 1, 1]
    om2 = wk3[14 + 1, 2] + 1.0
    ab0 = wk3[14 + 2, 0]
    ab1 = wk3[14 + 2, 1]
    ab2 = wk3[14 + 2, 2]
    al0 = wk3[14 + 3, 0] + wk3[21 + 1, 0]
    al1 = wk3[14 + 3, 1] + wk3[21 + 1, 1]
    al2 = wk3[14 + 3, 2] + wk3[21 + 1, 2]
    vf0 = wk3[14 + 4, 0]
    vf1 = wk3[14 + 4, 1]
    vf2 = wk3[14 + 4, 2]
    dvf0 = wk3[21 + 4, 0] + wk3[14 + 6, 0]
    dvf1 = wk3[21 + 4, 1] + wk3[14 + 6, 1]
    dvf2 = wk3[21 + 4, 2] + wk3[14 + 6, 2]
    gb0 = wk3[14 + 5, 0]
    gb1 = wk3[14 + 5, 1]
    gb2 = wk3[14 + 5, 2]
    thc = th0 + th1c * cps + th1s * sps
    thcd = -th1c * sps + th1s * cps
    thcdd = -th1c * cps - th1s * sps

    for j in range(n):
        Q[j] = 0.0
    F0 = 0.0
    F1 = 0.0
    F2 = 0.0
    M0 = 0.0
    M1 = 0.0
    M2 = 0.0
    # Work storage is indexed directly, never sliced into views: every numba array view
    # costs two atomic reference-count updates, and the ~19 views per evaluation of the
    # previous version cost 7-10 % of the run time (measured, docs/rotor_model.md).
    # wk3 rows: 0-6 raw hub vectors (velocity, rate, acceleration, angular acceleration,
    # free stream, gravity, d(free stream)/dpsi), 7-13 the same in the perturbed hub frame,
    # 14-20 blade components, 21-27 their psi-derivatives.  wk rows (per Gauss point g):
    # 0-2 rho, 3 v', 4 w', 5 U_T, 6 lift-type normal force, 7 lift-type in-plane force,
    # 8 aerodynamic pitching moment, 9 lift-weight corrections, 10 Legendre values
    # (G + 1), 11 (S_w q)_j, 12 (S_v q)_j at the current point, 13 (S_w q) at
    # [g * nw + j], 14 (S_v q) at [g * nv + j].
    for g in range(G):
        W = wts[g]
        w = 0.0
        wp = 0.0
        wpp = 0.0
        wd = 0.0
        wdp = 0.0
        for i in range(nw):
            qi = q[i]
            di = qd[i]
            w += qi * phi_w[i, g]
            wp += qi * dphi_w[i, g]
            wpp += qi * ddphi_w[i, g]
            wd += di * phi_w[i, g]
            wdp += di * dphi_w[i, g]
        v = 0.0
        vp = 0.0
        vpp = 0.0
        vd = 0.0
        vdp = 0.0
        for i in range(nv):
            qi = q[nw + i]
            di = qd[nw + i]
            v += qi * phi_v[i, g]
            vp += qi * dphi_v[i, g]
            vpp += qi * ddphi_v[i, g]
            vd += di * phi_v[i, g]
            vdp += di * dphi_v[i, g]
        ph = 0.0
        php = 0.0
        phd = 0.0
        for i in range(nt):
            qi = q[nw + nv + i]
            ph += qi * phi_t[i, g]
            php += qi * dphi_t[i, g]
            phd += qd[nw + nv + i] * phi_t[i, g]
        u = 0.0
        ud = 0.0
        udd = 0.0
        for j in range(nw):
            s = 0.0
            sd = 0.0
            for i in range(nw):
                s += S_w[g, i, j] * q[i]
                sd += S_w[g, i, j] * qd[i]
            wk[11, j] = s
            u += s * q[j]
            ud += s * qd[j]
            udd += sd * qd[j]
        for j in range(nv):
            s = 0.0
            sd = 0.0
            for i in range(nv):
                s += S_v[g, i, j] * q[nw + i]
                sd += S_v[g, i, j] * qd[nw + i]
            wk[12, j] = s
            u += s * q[nw + j]
            ud += s * qd[nw + j]
            udd += sd * qd[nw + j]
        u = -0.5 * u
        ud = -ud
        udd = -udd
        xg = x[g]
        p0 = xg + u
        p1 = v
        p2 = w
        # omega x rho
        oxr0 = om1 * p2 - om2 * p1
        oxr1 = om2 * p0 - om0 * p2
        oxr2 = om0 * p1 - om1 * p0
        axr0 = al1 * p2 - al2 * p1
        axr1 = al2 * p0 - al0 * p2
        axr2 = al0 * p1 - al1 * p0
        oxd0 = om1 * wd - om2 * vd
        oxd1 = om2 * ud - om0 * wd
        oxd2 = om0 * vd - om1 * ud
        a0 = ab0 + axr0 + (om1 * oxr2 - om2 * oxr1) + 2.0 * oxd0 + udd
        a1 = ab1 + axr1 + (om2 * oxr0 - om0 * oxr2) + 2.0 * oxd1
        a2 = ab2 + axr2 + (om0 * oxr1 - om1 * oxr0) + 2.0 * oxd2
        va0 = vf0 - (vb0 + oxr0 + ud)
        va1 = vf1 - (vb1 + oxr1 + vd)
        va2 = vf2 - (vb2 + oxr2 + wd)
        dva0 = dvf0 - (dvb0 + axr0 + oxd0 + udd)
        dva1 = dvf1 - (dvb1 + axr1 + oxd1)
        dva2 = dvf2 - (dvb2 + axr2 + oxd2)
        UT = -(va1 - vp * va0)
        UP = -(va2 - wp * va0)
        UTd = -(dva1 - vdp * va0 - vp * dva0)
        UPd = -(dva2 - wdp * va0 - wp * dva0)
        th = thc + ph
        thd = thcd + phd + om0
        thdd = thcdd + al0
        # lift-type terms (forward-flow formula) with the full Gauss weight here; where the
        # reverse-flow cut applies, the weight is corrected after this loop
        wk[5, g] = UT
        fnl = (A * (UT * UT * th - UT * UP + 0.5 * c * UT * thd)
               + A * 0.25 * c * (UTd * th + UT * thd - UPd + 0.25 * c * thdd))
        Ma = A * 0.25 * c * (0.25 * c * UPd - 0.5 * c * UT * thd
                             - 3.0 / 32.0 * c * c * thdd)
        ftl = -A * UP * (UT * th - UP + 0.5 * c * thd)
        wk[6, g] = fnl
        wk[8, g] = Ma
        wk[7, g] = ftl
        for j in range(nw):
            wk[13, g * nw + j] = wk[11, j]
        for j in range(nv):
            wk[14, g * nv + j] = wk[12, j]
        aUT = abs(UT)
        ft = ftl - A * cda * aUT * UT
        fn = fnl - A * cda * aUT * UP
        cth = np.cos(th)
        sth = np.sin(th)
        om_eta = om1 * cth + om2 * sth
        om_zeta = -om1 * sth + om2 * cth
        Mt = -km2 * (thdd + om_eta * om_zeta) + Ma
        fx0 = -a0 + gb0 - vp * ft - wp * fn
        fx1 = -a1 + gb1 + ft
        fx2 = -a2 + gb2 + fn
        kf = wpp * cth - vpp * sth
        kc = vpp * cth + wpp * sth
        Mf = EIy * kf
        Mc = EIz * kc
        bw = (Mf * cth + Mc * sth) * W
        bvv = (-Mf * sth + Mc * cth) * W
        for j in range(nw):
            Q[j] += W * (fx2 * phi_w[j, g] - fx0 * wk[11, j]) - bw * ddphi_w[j, g]
        for j in range(nv):
            Q[nw + j] += W * (fx1 * phi_v[j, g] - fx0 * wk[12, j]) - bvv * ddphi_v[j, g]
        tq = (EIz - EIy) * kf * kc
        for j in range(nt):
            Q[nw + nv + j] += W * ((Mt - tq) * phi_t[j, g] - GJ * php * dphi_t[j, g])
        if loads:
            F0 += W * fx0
            F1 += W * fx1
            F2 += W * fx2
            M0 += W * (p1 * fx2 - p2 * fx1 + Mt)
            M1 += W * (p2 * fx0 - p0 * fx2 + Mt * vp)
            M2 += W * (p0 * fx1 - p1 * fx0 + Mt * wp)
        wk[0, g] = p0
        wk[1, g] = p1
        wk[2, g] = p2
        wk[3, g] = vp
        wk[4, g] = wp
    # reverse-flow boundary x0 (U_T = 0, linear between Gauss points) and lift weights
    gs = -1
    for g in range(G - 1, -1, -1):
        if wk[5, g] <= 0.0:
            gs = g
            break
    if gs == -1:
        d = wk[5, 1] - wk[5, 0]
        x0 = 0.0
        if d > 0.0:
            x0 = x[0] - wk[5, 0] * (x[1] - x[0]) / d
        if x0 < 0.0:
            x0 = 0.0
    elif gs == G - 1:
        x0 = 1.0
    else:
        x0 = x[gs] + (x[gs + 1] - x[gs]) * (-wk[5, gs]) / (wk[5, gs + 1] - wk[5, gs])
    # weight corrections Wls = (lift weight - Gauss weight); zero without reverse flow
    correct = True
    if consts[21] == 0.0:
        for g in range(G):
            wk[9, g] = 0.0 if wk[5, g] > 0.0 else -wts[g]
    elif x0 <= 0.0:
        correct = False
    elif x0 >= 1.0:
        for g in range(G):
            wk[9, g] = -wts[g]
    else:
        xi0 = 2.0 * x0 - 1.0
        wk[10, 0] = 1.0
        wk[10, 1] = xi0
        for k in range(1, G):
            wk[10, k + 1] = ((2 * k + 1) * xi0 * wk[10, k] - k * wk[10, k - 1]) / (k + 1)
        for g in range(G):
            s = basis[g, 0] * (1.0 - xi0)
            for k in range(1, G):
                s += basis[g, k] * (wk[10, k - 1] - wk[10, k + 1]) / (2 * k + 1)
            wk[9, g] = s - wts[g]
    for g in range(G if correct else 0):
        W = wk[9, g]
        if W == 0.0:
            continue
        vp = wk[3, g]
        wp = wk[4, g]
        ft = wk[7, g]
        fn = wk[6, g]
        Ma = wk[8, g]
        fx0 = -vp * ft - wp * fn
        p0 = wk[0, g]
        p1 = wk[1, g]
        p2 = wk[2, g]
        for j in range(nw):
            Q[j] += W * (fn * phi_w[j, g] - fx0 * wk[13, g * nw + j])
        for j in range(nv):
            Q[nw + j] += W * (ft * phi_v[j, g] - fx0 * wk[14, g * nv + j])
        for j in range(nt):
            Q[nw + nv + j] += W * Ma * phi_t[j, g]
        if loads:
            F0 += W * fx0
            F1 += W * ft
            F2 += W * fn
            M0 += W * (p1 * fn - p2 * ft + Ma)
            M1 += W * (p2 * fx0 - p0 * fn + Ma * vp)
            M2 += W * (p0 * ft - p1 * fx0 + Ma * wp)
    for j in range(n):
        Q[j] -= damp[j] * qd[j]
    if solve:
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += minv[j, k] * Q[k]
            qdd_out[j] = s
    else:
        for j in range(n):
            qdd_out[j] = qdd[j]
    # inertial loads of q'' (and, with solve False, its generalised forces); skipped for
    # an acceleration-only evaluation (loads False): Q and qdd do not depend on this pass
    for g in range(G if (loads or not solve) else 0):
        W = wts[g]
        wdd = 0.0
        vdd = 0.0
        phdd = 0.0
        for i in range(nw):
            wdd += qdd_out[i] * phi_w[i, g]
        for i in range(nv):
            vdd += qdd_out[nw + i] * phi_v[i, g]
        for i in range(nt):
            phdd += qdd_out[nw + nv + i] * phi_t[i, g]
        Mq = -km2 * phdd
        if not solve:
            for j in range(nw):
                Q[j] -= W * wdd * phi_w[j, g]
            for j in range(nv):
                Q[nw + j] -= W * vdd * phi_v[j, g]
            for j in range(nt):
                Q[nw + nv + j] += W * Mq * phi_t[j, g]
        if loads:
            p0 = wk[0, g]
            p1 = wk[1, g]
            p2 = wk[2, g]
            F1 -= W * vdd
            F2 -= W * wdd
            M0 += W * (-p1 * wdd + p2 * vdd + Mq)
            M1 += W * (p0 * wdd + Mq * wk[3, g])
            M2 += W * (-p0 * vdd + Mq * wk[4, g])
    if not loads:
        return
    fs = consts[19]
    ms = consts[20]
    # blade -> H: X = e_r Xb0 + e_t Xb1 + e_z Xb2, then X + r x X
    X0 = -cps * F0 + sps * F1
    X1 = -sps * F0 - cps * F1
    X2 = F2
    L[0] = fs * (X0 + (r1 * X2 - r2 * X1))
    L[1] = fs * (X1 + (r2 * X0 - r0 * X2))
    L[2] = fs * (X2 + (r0 * X1 - r1 * X0))
    X0 = -cps * M0 + sps * M1
    X1 = -sps * M0 - cps * M1
    X2 = M2
    L[3] = ms * (X0 + (r1 * X2 - r2 * X1))
    L[4] = ms * (X1 + (r2 * X0 - r0 * X2))
    L[5] = ms * (X2 + (r0 * X1 - r1 * X0))

@numba.njit(cache=True)
def evaluate_nb(psi, q, qd, qdd, hub, consts, damp, minv, x, wts,
                phi_w, dphi_w, ddphi_w, phi_v, dphi_v, ddphi_v, phi_t, dphi_t,
                S_w, S_v, basis, solve):
    P = psi.shape[0]
    n = q.shape[1]
    Q = np.empty((P, n))
    L = np.empty((P, 6))
    qdd_out = np.empty((P, n))
    wk3 = np.empty((28, 3))
    wk = np.empty((15, max(x.shape[0] + 1, x.shape[0] * n)))
    for p in range(P):
        _eval_one(psi[p], q[p], qd[p], qdd[p], hub[p], consts, damp, minv, x, wts,
                  phi_w, dphi_w, ddphi_w, phi_v, dphi_v, ddphi_v, phi_t, dphi_t,
                  S_w, S_v, basis, solve, True, Q[p], L[p], qdd_out[p], wk3, wk)
    return Q, L, qdd_out

@numba.njit(cache=True)
def rk4_packed(psi0, h, nsteps, q, qd, hub, pack, last_hub, qdd_all, reuse, ramp):
    """One ``RotorSimulator.step`` in one compiled call.

    Checks that ``hub`` is finite, runs ``nsteps`` classical RK4 steps of ``h`` [rad] for
    all blades (``q, qd`` (Nb, n) updated in place) with the tables of
    :func:`pack_tables`, then evaluates loads and accelerations (into ``qdd_all``) at the
    end state and copies ``hub`` into ``last_hub``.  Returns ``out`` (13,): the blades'
    own hub loads (6) [N, N m], the same plus ``interface_mass @ a_hub`` (6), the end
    azimuth [rad].  With a non-finite ``hub`` nothing changes and ``out[12]`` is NaN.
    ``reuse``: ``qdd_all`` and ``last_hub`` are the previous call's end values at this
    state (then an unchanged hub skips one evaluation per blade).
    ``ramp``: the hub kinematics vary linearly over the call, from ``last_hub`` at its start
    to ``hub`` at its end: a stage at the fraction ``s`` of the whole call (``nsteps * h``)
    uses ``last_hub + s (hub - last_hub)`` (exactly ``hub`` at ``s = 1``); a ``hub`` equal to
    ``last_hub`` is the hold, bit for bit.  The first stage then always sees ``last_hub``,
    so ``reuse`` holds whatever ``hub``.  False: ``hub`` held over the call.
    """
    out = np.empty(13)
    for k in range(18):
        if not np.isfinite(hub[k]):
            out[:] = np.nan
            return out
    nb = q.shape[0]
    nw = int(pack[0])
    nv = int(pack[1])
    nt = int(pack[2])
    G = int(pack[3])
    n = nw + nv + nt
    o = 4
    consts = pack[o:o + N_CONSTS]
    o += N_CONSTS
    damp = pack[o:o + n]
    o += n
    minv = pack[o:o + n * n].reshape((n, n))
    o += n * n
    x = pack[o:o + G]
    o += G
    wts = pack[o:o + G]
    o += G
    phi_w = pack[o:o + nw * G].reshape((nw, G))
    o += nw * G
    dphi_w = pack[o:o + nw * G].reshape((nw, G))
    o += nw * G
    ddphi_w = pack[o:o + nw * G].reshape((nw, G))
    o += nw * G
    phi_v = pack[o:o + nv * G].reshape((nv, G))
    o += nv * G
    dphi_v = pack[o:o + nv * G].reshape((nv, G))
    o += nv * G
    ddphi_v = pack[o:o + nv * G].reshape((nv, G))
    o += nv * G
    phi_t = pack[o:o + nt * G].reshape((nt, G))
    o += nt * G
    dphi_t = pack[o:o + nt * G].reshape((nt, G))
    o += nt * G
    S_w = pack[o:o + G * nw * nw].reshape((G, nw, nw))
    o += G * nw * nw
    S_v = pack[o:o + G * nv * nv].reshape((G, nv, nv))
    o += G * nv * nv
    basis = pack[o:o + G * G].reshape((G, G))
    o += G * G
    imass = pack[o:o + 36].reshape((6, 6))
    k1q = np.empty((nb, n))
    k1v = np.empty((nb, n))
    k2q = np.empty((nb, n))
    k2v = np.empty((nb, n))
    k3q = np.empty((nb, n))
    k3v = np.empty((nb, n))
    k4q = np.empty((nb, n))
    k4v = np.empty((nb, n))
    qs = np.empty(n)
    vs = np.empty(n)
    Q = np.empty(n)
    acc = np.empty(n)
    zero = np.zeros(n)
    L = np.empty(6)
    wk3 = np.empty((28, 3))
    wk = np.empty((15, max(G + 1, G * n)))
    # reuse: qdd_all holds the accelerations at this start state (the end evaluation of the
    # previous call); with the same hub they are the first RK4 stage of the first step
    # (the same call with the same arguments, bitwise the same numbers)
    # ramp: stage hub vectors hs_c (c = stage 1, stages 2-3, stage 4) from hub0 and dhub;
    # with a hub equal to last_hub the ramp is the hold (the same code path, bitwise)
    ramping = False
    if ramp:
        for k in range(18):
            if hub[k] != last_hub[k]:
                ramping = True
                break
    hub0 = np.empty(18)
    dhub = np.empty(18)
    hs1 = np.empty(18)
    hs2 = np.empty(18)
    hs4 = np.empty(18)
    for k in range(18):
        hub0[k] = last_hub[k]
        dhub[k] = hub[k] - last_hub[k]
        hs1[k] = hub[k]
        hs2[k] = hub[k]
        hs4[k] = hub[k]
    reuse_k1 = reuse
    if reuse_k1 and not ramping:
        for k in range(18):
            if hub[k] != last_hub[k]:
                reuse_k1 = False
                break
    total = out[0:6]
    spacing = 2.0 * np.pi / nb
    psi = psi0
    for step in range(nsteps):
        if ramping:
            s1 = step / nsteps
            s2 = (step + 0.5) / nsteps
            for k in range(18):
                hs1[k] = hub0[k] + s1 * dhub[k] if step > 0 else hub0[k]
                hs2[k] = hub0[k] + s2 * dhub[k]
            if step + 1 == nsteps:
                for k in range(18):
                    hs4[k] = hub[k]
            else:
                s4 = (step + 1.0) / nsteps
                for k in range(18):
                    hs4[k] = hub0[k] + s4 * dhub[k]
        for b in range(nb):
            pb = psi + b * spacing
            if reuse_k1 and step == 0:
                for j in range(n):
                    acc[j] = qdd_all[b, j]
            else:
                _eval_one(pb, q[b], qd[b], zero, hs1, consts, damp, minv, x, wts,
                          phi_w, dphi_w, ddphi_w, phi_v, dphi_v, ddphi_v, phi_t, dphi_t,
                          S_w, S_v, basis, True, False, Q, L, acc, wk3, wk)
            for j in range(n):
                k1q[b, j] = qd[b, j]
                k1v[b, j] = acc[j]
            for j in range(n):
                qs[j] = q[b, j] + 0.5 * h * k1q[b, j]
                vs[j] = qd[b, j] + 0.5 * h * k1v[b, j]
            _eval_one(pb + 0.5 * h, qs, vs, zero, hs2, consts, damp, minv, x, wts,
                      phi_w, dphi_w, ddphi_w, phi_v, dphi_v, ddphi_v, phi_t, dphi_t,
                      S_w, S_v, basis, True, False, Q, L, acc, wk3, wk)
            for j in range(n):
                k2q[b, j] = vs[j]
                k2v[b, j] = acc[j]
            for j in range(n):
                qs[j] = q[b, j] + 0.5 * h * k2q[b, j]
                vs[j] = qd[b, j] + 0.5 * h * k2v[b, j]
            _eval_one(pb + 0.5 * h, qs, vs, zero, hs2, consts, damp, minv, x, wts,
                      phi_w, dphi_w, ddphi_w, phi_v, dphi_v, ddphi_v, phi_t, dphi_t,
                      S_w, S_v, basis, True, False, Q, L, acc, wk3, wk)
            for j in range(n):
                k3q[b, j] = vs[j]
                k3v[b, j] = acc[j]
            for j in range(n):
                qs[j] = q[b, j] + h * k3q[b, j]
                vs[j] = qd[b, j] + h * k3v[b, j]
            _eval_one(pb + h, qs, vs, zero, hs4, consts, damp, minv, x, wts,
                      phi_w, dphi_w, ddphi_w, phi_v, dphi_v, ddphi_v, phi_t, dphi_t,
                      S_w, S_v, basis, True, False, Q, L, acc, wk3, wk)
            for j in range(n):
                k4q[b, j] = vs[j]
                k4v[b, j] = acc[j]
            for j in range(n):
                q[b, j] += h / 6.0 * (k1q[b, j] + 2.0 * k2q[b, j] + 2.0 * k3q[b, j]
                                      + k4q[b, j])
                qd[b, j] += h / 6.0 * (k1v[b, j] + 2.0 * k2v[b, j] + 2.0 * k3v[b, j]
                                       + k4v[b, j])
        psi = psi + h
    for k in range(6):
        total[k] = 0.0
    for b in range(nb):
        _eval_one(psi + b * spacing, q[b], qd[b], zero, hub, consts, damp, minv, x, wts,
                  phi_w, dphi_w, ddphi_w, phi_v, dphi_v, ddphi_v, phi_t, dphi_t,
                  S_w, S_v, basis, True, True, Q, L, acc, wk3, wk)
        for k in range(6):
            total[k] += L[k]
        for j in range(n):
            qdd_all[b, j] = acc[j]
    for i in range(6):
        s = 0.0
        for k in range(6):
            s += imass[i, k] * hub[12 + k]
        out[6 + i] = total[i] + s
    out[12] = psi
    for k in range(18):
        last_hub[k] = hub[k]
    return out
