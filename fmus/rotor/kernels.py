"""Evaluation kernels of the blade equations and root loads (numpy and numba versions).

One evaluation takes a blade azimuth, its modal state ``q, q', q''`` (derivatives d/dpsi) and the
hub kinematics (SI, in H) and returns

* ``Q``: the generalised forces of the Galerkin reduction by virtual work (non-dimensional with
  ``m_b``, ``Omega``, ``R``), ``Q = f(q, q', psi) - M q''`` with the constant modal mass ``M``;
* the root loads (force summation, the loads the blade exerts on the hub) resolved in H, SI.

The physics is documented in :mod:`fmus.rotor.blade_model` and ``docs/rotor_model.md``; the two
implementations here compute exactly the same formulas:

* :func:`evaluate_numpy` vectorised over evaluations and Gauss points (the fallback, always
  available);
* :func:`evaluate_numba`, a compiled loop (``numba.njit(cache=True)``), used when numba imports
  and the environment variable ``ACSR_NO_NUMBA`` is not ``1``.

Arguments shared by both (all float64, C-contiguous):

``psi`` (P,) blade azimuths [rad]; ``q, qd, qdd`` (P, n) modal coordinates and d/dpsi rates;
``hub`` (P, 18) hub kinematics [SI]; ``consts`` (22,) see :data:`CONST_NAMES`;
``damp`` (n,) modal damping ``2 zeta omega M_ii``; ``minv`` (n, n) inverse modal mass; the
tables of :class:`fmus.rotor.modal_tables.ModalTables`; ``basis`` (G, G) from
:func:`lift_basis` (reverse-flow cut weights); ``solve``: if True the given ``qdd`` is ignored,
``qdd = M^-1 f`` is computed and the loads include it.

The time stepping (:func:`rk4_advance_numpy`; compiled: ``_rk4_packed``, one call per
``RotorSimulator.step``) evaluates the RK4 stages without the root loads (``want_loads=False``
here, ``loads=False`` in the compiled single-blade routine: the generalised forces and
accelerations are the same numbers, the load sums are skipped) and the loads once, at the end
state.
"""

from __future__ import annotations

import os

import numpy as np

from .kernel_layout import CONST_NAMES, N_CONSTS  # re-exported

__all__ = [
    "CONST_NAMES",
    "HAVE_NUMBA",
    "N_CONSTS",
    "evaluate",
    "evaluate_numpy",
    "evaluate_numba",
    "pack_tables",
    "rk4_advance",
    "rk4_advance_numba",
    "rk4_advance_numpy",
]


def pack_tables(consts, damp, minv, x, wts, phi_w, dphi_w, ddphi_w, phi_v, dphi_v, ddphi_v,
                phi_t, dphi_t, S_w, S_v, basis, interface_mass) -> np.ndarray:
    """All constant inputs of one time-domain step in one flat float64 array.

    Layout: ``nw, nv, nt, G`` (mode counts and Gauss points, stored as floats), then ``consts``,
    ``damp``, ``minv``, ``x``, ``wts``, the mode tables, ``S_w``, ``S_v``, ``basis`` and the
    (6, 6) ``interface_mass`` [SI], each flattened in C order.  One array argument instead of
    seventeen keeps the call overhead of the compiled step small (the dispatcher unboxes every
    argument on every call).
    """
    nw, G = np.shape(phi_w)
    nv = np.shape(phi_v)[0]
    nt = np.shape(phi_t)[0]
    n = nw + nv + nt
    parts = [np.array([nw, nv, nt, G], dtype=float), consts, damp, minv, x, wts, phi_w,
             dphi_w, ddphi_w, phi_v, dphi_v, ddphi_v, phi_t, dphi_t, S_w, S_v, basis,
             interface_mass]
    shapes = [(4,), (N_CONSTS,), (n,), (n, n), (G,), (G,), (nw, G), (nw, G), (nw, G), (nv, G),
              (nv, G), (nv, G), (nt, G), (nt, G), (G, nw, nw), (G, nv, nv), (G, G), (6, 6)]
    for a, shape in zip(parts, shapes, strict=True):
        if np.shape(a) != shape:
            raise ValueError(f"table of shape {np.shape(a)} where {shape} is required")
    return np.ascontiguousarray(np.concatenate([np.ravel(np.asarray(a, dtype=float))
                                                for a in parts]))


def _cross(a, b):
    """Cross product along the last axis of stacked 3-vectors."""
    return np.stack(
        (
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ),
        axis=-1,
    )


def lift_basis(x: np.ndarray, wts: np.ndarray) -> np.ndarray:
    """Matrix ``B`` (G, G) with ``int_{x0}^1 l_g(x) dx = sum_k B[g, k] I_k(2 x0 - 1)``.

    ``l_g`` is the Lagrange polynomial of Gauss point ``g`` (degree G - 1) on [0, 1]; for
    Gauss-Legendre nodes ``l_g(xi) = w_g sum_k (2k+1)/2 P_k(xi_g) P_k(xi)`` (discrete
    orthogonality), and ``I_k(xi0) = int_{xi0}^1 P_k dxi``.  Used for the reverse-flow cut.
    """
    G = x.shape[0]
    xi = 2.0 * x - 1.0
    P = np.polynomial.legendre.legvander(xi, G - 1)  # (G, G): P_k(xi_g)
    k = np.arange(G)
    return np.ascontiguousarray(wts[:, None] * (2 * k + 1) / 2.0 * P)


def _reverse_flow_boundary(UT, x):
    """Span station ``x0`` (P,) where U_T changes sign (linear between Gauss points; 0: none)."""
    P, G = UT.shape
    neg = UT <= 0.0
    has = neg.any(axis=1)
    gs = G - 1 - np.argmax(neg[:, ::-1], axis=1)
    x0 = np.zeros(P)
    d = UT[:, 1] - UT[:, 0]
    ext = np.where(d > 0.0, x[0] - UT[:, 0] * (x[1] - x[0]) / np.where(d > 0.0, d, 1.0), 0.0)
    x0 = np.where(has, 0.0, np.maximum(ext, 0.0))
    inner = has & (gs < G - 1)
    gi = np.where(inner, gs, 0)
    u0 = UT[np.arange(P), gi]
    u1 = UT[np.arange(P), np.minimum(gi + 1, G - 1)]
    den = np.where(inner, u1 - u0, 1.0)
    xin = x[gi] + (x[np.minimum(gi + 1, G - 1)] - x[gi]) * (-u0) / den
    x0 = np.where(inner, xin, x0)
    x0 = np.where(has & (gs == G - 1), 1.0, x0)
    return x0


def _lift_weights(UT, x, wts, basis):
    """Quadrature weights (P, G) of the lift-type terms: the forward-flow part [x0, 1] of the
    span integrated exactly for the Gauss interpolant of the (smooth) forward-flow integrand."""
    P, G = UT.shape
    x0 = _reverse_flow_boundary(UT, x)
    out = np.broadcast_to(wts, (P, G)).copy()
    cut = (x0 > 0.0) & (x0 < 1.0)
    if cut.any():
        xi0 = 2.0 * x0[cut] - 1.0
        leg = np.polynomial.legendre.legvander(xi0, G)  # (m, G + 1)
        ik = np.empty((xi0.size, G))
        ik[:, 0] = 1.0 - xi0
        kk = np.arange(1, G)
        ik[:, 1:] = (leg[:, kk - 1] - leg[:, kk + 1]) / (2 * kk + 1)
        out[cut] = ik @ basis.T
    out[x0 >= 1.0] = 0.0
    return out


def evaluate_numpy(psi, q, qd, qdd, hub, consts, damp, minv, x, wts,
                   phi_w, dphi_w, ddphi_w, phi_v, dphi_v, ddphi_v, phi_t, dphi_t,
                   S_w, S_v, basis, solve, want_loads=True):
    """Generalised forces ``Q`` (P, n) [-] and root loads (P, 6) [N, N m] (numpy version).

    When ``solve`` is True, also the accelerations ``qdd = M^-1 Q(qdd=0)`` are used in the loads;
    returns ``(Q, loads, qdd)`` in all cases (``qdd`` the one used).  ``want_loads`` False
    (numpy only, with ``solve``): skip the loads (returned as None), for integrator stages.
    """
    (mu, lam, th0, th1c, th1s, gxn, gyn, gzn, A, c, cda, km2, EIy, EIz, GJ,
     ivel, irate, iacc, ialp, fscale, mscale, cut) = consts
    nw = phi_w.shape[0]
    nv = phi_v.shape[0]
    qw, qv, qt = q[:, :nw], q[:, nw:nw + nv], q[:, nw + nv:]
    dw, dv, dt_ = qd[:, :nw], qd[:, nw:nw + nv], qd[:, nw + nv:]
    P = psi.shape[0]
    cps, sps = np.cos(psi), np.sin(psi)
    # hub kinematics, non-dimensional, rotated into the perturbed hub frame: X - r x X
    rot = hub[:, 3:6]

    def to_hub(X):
        return X - _cross(rot, X)

    vel = to_hub(hub[:, 6:9] * ivel)
    omh = to_hub(hub[:, 9:12] * irate)
    acc = to_hub(hub[:, 12:15] * iacc)
    alh = to_hub(hub[:, 15:18] * ialp)
    vf_h = np.zeros((P, 3))
    vf_h[:, 0] = -mu
    vf_h[:, 2] = -lam
    dvf_h = -_cross(omh, vf_h)
    vf_h = to_hub(vf_h)
    grav = to_hub(np.broadcast_to(np.array([gxn, gyn, gzn]), (P, 3)))

    def to_blade(X):  # components on (e_r, e_t, e_z)
        return np.stack((-cps * X[:, 0] - sps * X[:, 1], sps * X[:, 0] - cps * X[:, 1],
                         X[:, 2]), axis=-1)

    def dto_blade(X):  # d(T)/dpsi X = (e_t . X, -e_r . X, 0)
        return np.stack((sps * X[:, 0] - cps * X[:, 1], cps * X[:, 0] + sps * X[:, 1],
                         np.zeros(P)), axis=-1)

    vb = to_blade(vel)
    dvb = dto_blade(vel) + to_blade(acc)
    wb = to_blade(omh)
    ab = to_blade(acc)
    alb = to_blade(alh) + dto_blade(omh)
    vfb = to_blade(vf_h)
    dvfb = dto_blade(vf_h) + to_blade(dvf_h)
    gb = to_blade(grav)
    om = wb.copy()
    om[:, 2] += 1.0
    # control pitch and its psi-derivatives
    thc = th0 + th1c * cps + th1s * sps
    thcd = -th1c * sps + th1s * cps
    thcdd = -th1c * cps - th1s * sps

    # deflections at Gauss points (P, G)
    w = qw @ phi_w
    wp = qw @ dphi_w
    wpp = qw @ ddphi_w
    wd = dw @ phi_w
    wdp = dw @ dphi_w
    v = qv @ phi_v
    vp = qv @ dphi_v
    vpp = qv @ ddphi_v
    vd = dv @ phi_v
    vdp = dv @ dphi_v
    ph = qt @ phi_t
    php = qt @ dphi_t
    phd = dt_ @ phi_t
    Sq_w = np.einsum("gij,pi->pgj", S_w, qw)  # (P, G, nw)
    Sq_v = np.einsum("gij,pi->pgj", S_v, qv)
    u = -0.5 * (np.einsum("pgj,pj->pg", Sq_w, qw) + np.einsum("pgj,pj->pg", Sq_v, qv))
    ud = -(np.einsum("pgj,pj->pg", Sq_w, dw) + np.einsum("pgj,pj->pg", Sq_v, dv))
    udd = -(np.einsum("gij,pi,pj->pg", S_w, dw, dw) + np.einsum("gij,pi,pj->pg", S_v, dv, dv))
    dudq_w = -Sq_w
    dudq_v = -Sq_v

    G = x.shape[0]
    rho = np.stack((x[None, :] + u, v, w), axis=-1)  # (P, G, 3)
    rhod = np.stack((ud, vd, wd), axis=-1)
    rhodd = np.stack((udd, np.zeros((P, G)), np.zeros((P, G))), axis=-1)
    omg = np.broadcast_to(om[:, None, :], (P, G, 3))
    alg = np.broadcast_to(alb[:, None, :], (P, G, 3))
    omxr = _cross(omg, rho)
    a = (ab[:, None, :] + _cross(alg, rho) + _cross(omg, omxr) + 2.0 * _cross(omg, rhod) + rhodd)
    vsec = vb[:, None, :] + omxr + rhod
    vair = vfb[:, None, :] - vsec
    dvsec = dvb[:, None, :] + _cross(alg, rho) + _cross(omg, rhod) + rhodd
    dvair = dvfb[:, None, :] - dvsec
    UT = -(vair[..., 1] - vp * vair[..., 0])
    UP = -(vair[..., 2] - wp * vair[..., 0])
    UTd = -(dvair[..., 1] - vdp * vair[..., 0] - vp * dvair[..., 0])
    UPd = -(dvair[..., 2] - wdp * vair[..., 0] - wp * dvair[..., 0])
    th = thc[:, None] + ph
    # absolute pitch rate and acceleration of the section about the span axis: control and
    # elastic twist rates plus the hub's angular velocity / acceleration along e_r (q'' excluded)
    thd = thcd[:, None] + phd + om[:, None, 0]
    thdd = np.broadcast_to((thcdd + alb[:, 0])[:, None], (P, G))
    # reverse flow: lift-type terms integrated over the forward-flow part of the span only
    if cut != 0.0:
        fwd = _lift_weights(UT, x, wts, basis) / wts[None, :]
    else:
        fwd = (UT > 0.0).astype(float)
    Lc = fwd * (A * (UT * UT * th - UT * UP + 0.5 * c * UT * thd))
    Lnc = fwd * (A * 0.25 * c * (UTd * th + UT * thd - UPd + 0.25 * c * thdd))
    Ma = fwd * (A * 0.25 * c * (0.25 * c * UPd - 0.5 * c * UT * thd
                                - 3.0 / 32.0 * c * c * thdd))
    ftl = fwd * (-A * UP * (UT * th - UP + 0.5 * c * thd))
    absUT = np.abs(UT)
    ft = ftl - A * cda * absUT * UT
    fn = Lc + Lnc - A * cda * absUT * UP
    cth, sth = np.cos(th), np.sin(th)
    om_eta = om[:, None, 1] * cth + om[:, None, 2] * sth
    om_zeta = -om[:, None, 1] * sth + om[:, None, 2] * cth
    MI = -km2 * (thdd + om_eta * om_zeta)

    f = -a + gb[:, None, :]
    f = f + np.stack((-vp * ft - wp * fn, ft, fn), axis=-1)
    M = MI + Ma

    def project(f, M):
        Qw = ((f[..., 2] * wts) @ phi_w.T + np.einsum("pg,pgj->pj", f[..., 0] * wts, dudq_w))
        Qv = ((f[..., 1] * wts) @ phi_v.T + np.einsum("pg,pgj->pj", f[..., 0] * wts, dudq_v))
        Qt = (M * wts) @ phi_t.T
        return Qw, Qv, Qt

    def root_loads(f, M):
        mom = _cross(rho, f)
        mom = mom + M[..., None] * np.stack((np.ones_like(vp), vp, wp), axis=-1)
        Fb = np.einsum("pgk,g->pk", f, wts)
        Mb = np.einsum("pgk,g->pk", mom, wts)
        return Fb, Mb

    Qw, Qv, Qt = project(f, M)
    # structural operator (Hodges-Dowell), bending stiffness rotated by the total pitch
    kf = wpp * cth - vpp * sth
    kc = vpp * cth + wpp * sth
    Mf = EIy * kf
    Mc = EIz * kc
    Qw = Qw - ((Mf * cth + Mc * sth) * wts) @ ddphi_w.T
    Qv = Qv - ((-Mf * sth + Mc * cth) * wts) @ ddphi_v.T
    Qt = Qt - ((GJ * php) * wts) @ dphi_t.T - (((EIz - EIy) * kf * kc) * wts) @ phi_t.T
    Q = np.concatenate((Qw, Qv, Qt), axis=1) - qd * damp[None, :]
    if solve:
        qdd = Q @ minv.T
        if not want_loads:
            return Q, None, qdd
    else:
        qdd = np.array(qdd, dtype=float)
    Fb, Mb = root_loads(f, M)
    # linear inertia of the elastic accelerations (the only place qdd enters)
    wdd = qdd[:, :nw] @ phi_w
    vdd = qdd[:, nw:nw + nv] @ phi_v
    phdd = qdd[:, nw + nv:] @ phi_t
    fq = np.stack((np.zeros((P, G)), -vdd, -wdd), axis=-1)
    Mq = -km2 * phdd
    if not solve:
        Qw2, Qv2, Qt2 = project(fq, Mq)
        Q = Q + np.concatenate((Qw2, Qv2, Qt2), axis=1)
    Fq, Mqb = root_loads(fq, Mq)
    Fb = Fb + Fq
    Mb = Mb + Mqb
    # blade components -> H (rotate back by the hub rotation: X + r x X)
    er = np.stack((-cps, -sps, np.zeros(P)), axis=-1)
    et = np.stack((sps, -cps, np.zeros(P)), axis=-1)
    ez = np.zeros((P, 3))
    ez[:, 2] = 1.0

    def to_h(Xb):
        X = er * Xb[:, 0:1] + et * Xb[:, 1:2] + ez * Xb[:, 2:3]
        return X + _cross(rot, X)

    loads = np.concatenate((to_h(Fb) * fscale, to_h(Mb) * mscale), axis=1)
    return Q, loads, qdd


# --------------------------------------------------------------------------- numba version
HAVE_NUMBA = False
_evaluate_nb = None
_rk4_packed = None
if os.environ.get("ACSR_NO_NUMBA", "0") != "1":
    try:
        from .kernels_numba import evaluate_nb as _evaluate_nb
        from .kernels_numba import rk4_packed as _rk4_packed

        HAVE_NUMBA = True
    except ImportError:  # pragma: no cover - numba missing: numpy fallback
        HAVE_NUMBA = False


def evaluate_numba(*args):
    """Compiled version of :func:`evaluate_numpy` (same arguments and results)."""
    if _evaluate_nb is None:
        raise RuntimeError("numba is not available (or ACSR_NO_NUMBA=1)")
    return _evaluate_nb(*args)


def evaluate(*args, use_numba: bool | None = None):
    """Dispatch to the numba kernel when available (``use_numba`` None), else numpy."""
    if use_numba is None:
        use_numba = HAVE_NUMBA
    if use_numba:
        return evaluate_numba(*args)
    return evaluate_numpy(*args)


def rk4_advance_numpy(psi0, h, nsteps, q, qd, hub, consts, damp, minv, x, wts,
                      phi_w, dphi_w, ddphi_w, phi_v, dphi_v, ddphi_v, phi_t, dphi_t,
                      S_w, S_v, basis, hub0=None):
    """Classical RK4 over ``nsteps`` steps of ``h`` [rad] for all blades (numpy version).

    ``q, qd`` (Nb, n) are updated in place; returns ``(psi_end, hub_loads (6,), qdd (Nb, n))``
    with the loads and accelerations at the end state.  ``hub0`` (18,), optional: the hub
    kinematics at the start of the call; they then vary linearly to ``hub`` at its end (a
    stage at the fraction ``s`` of ``nsteps * h`` sees ``hub0 + s (hub - hub0)``, exactly
    ``hub`` at ``s = 1``; the input ramp of :meth:`.time_domain.RotorSimulator.step`).  None,
    or equal to ``hub``: ``hub`` held over the call (bitwise the same numbers).
    """
    nb = q.shape[0]
    spacing = 2.0 * np.pi / nb
    offs = spacing * np.arange(nb)
    hubs = np.broadcast_to(hub, (nb, 18))
    zero = np.zeros_like(q)
    tab = (consts, damp, minv, x, wts, phi_w, dphi_w, ddphi_w, phi_v, dphi_v, ddphi_v,
           phi_t, dphi_t, S_w, S_v, basis)
    ramp = hub0 is not None and not np.array_equal(hub0, hub)
    if ramp:
        hub0 = np.array(hub0, dtype=float)
        dhub = np.asarray(hub, dtype=float) - hub0

    def stage_hubs(step, frac):
        """(Nb, 18) hub kinematics of a stage at ``frac`` of sub-step ``step`` [-]."""
        if not ramp:
            return hubs
        if frac == 0.0 and step == 0:
            return np.broadcast_to(hub0, (nb, 18))
        if frac == 1.0 and step + 1 == nsteps:
            return hubs
        return np.broadcast_to(hub0 + ((step + frac) / nsteps) * dhub, (nb, 18))

    def acc(ps, qq, vv, hh):
        return evaluate_numpy(ps + offs, qq, vv, zero, hh, *tab, True, want_loads=False)[2]

    psi = psi0
    for step in range(nsteps):
        h1, h2, h4 = stage_hubs(step, 0.0), stage_hubs(step, 0.5), stage_hubs(step, 1.0)
        k1q = qd.copy()
        k1v = acc(psi, q, qd, h1)
        k2q = qd + 0.5 * h * k1v
        k2v = acc(psi + 0.5 * h, q + 0.5 * h * k1q, k2q, h2)
        k3q = qd + 0.5 * h * k2v
        k3v = acc(psi + 0.5 * h, q + 0.5 * h * k2q, k3q, h2)
        k4q = qd + h * k3v
        k4v = acc(psi + h, q + h * k3q, k4q, h4)
        q += h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q)
        qd += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        psi = psi + h
    _, loads, qdd = evaluate_numpy(psi + offs, q, qd, zero, hubs, *tab, True)
    return psi, loads.sum(axis=0), qdd


def rk4_advance(*args, use_numba: bool | None = None):
    """Dispatch :func:`rk4_advance_numpy` or its compiled twin (same arguments, results)."""
    if use_numba is None:
        use_numba = HAVE_NUMBA
    if use_numba:
        return rk4_advance_numba(*args)
    return rk4_advance_numpy(*args)


def rk4_advance_numba(psi0, h, nsteps, q, qd, hub, consts, damp, minv, x, wts,
                      phi_w, dphi_w, ddphi_w, phi_v, dphi_v, ddphi_v, phi_t, dphi_t,
                      S_w, S_v, basis, hub0=None):
    """Compiled twin of :func:`rk4_advance_numpy` (same arguments and results), by way of the
    packed step kernel that :class:`fmus.rotor.time_domain.RotorSimulator` calls directly."""
    if _rk4_packed is None:
        raise RuntimeError("numba is not available (or ACSR_NO_NUMBA=1)")
    nb, n = np.shape(q)
    pack = pack_tables(consts, damp, minv, x, wts, phi_w, dphi_w, ddphi_w, phi_v, dphi_v,
                       ddphi_v, phi_t, dphi_t, S_w, S_v, basis, np.zeros((6, 6)))
    hub = np.ascontiguousarray(hub, dtype=float)
    qdd = np.zeros((nb, n))
    start = np.zeros(18) if hub0 is None else np.array(hub0, dtype=float).reshape(18)
    out = _rk4_packed(float(psi0), float(h), int(nsteps), q, qd, hub, pack, start, qdd,
                      False, hub0 is not None)
    if not np.isfinite(out[12]):
        raise ValueError("hub kinematics are not finite; valid range (-inf, inf)")
    return float(out[12]), out[0:6].copy(), qdd
