"""Floquet stability of the coupled rotor / airframe system about its periodic solution.

State ``z = [dq_1 .. dq_Nb, dq'_1 .. dq'_Nb, dx]``: the modal coordinates of every blade in its
rotating frame and their psi-derivatives, and the fuselage state (``fmus.fuselage``
state space, non-rotating).  The linearised equations about the periodic coupled solution use
the rotor core's own residual and root loads (:mod:`.linearization`) and the fuselage matrices:

* blade k: ``M dq_k'' + R_q dq_k + R_q' dq_k' + R_h dh = 0`` at azimuth ``psi + 2 pi (k-1)/Nb``;
* hub loads to the fuselage: ``dF = sum_k (L_q dq_k + L_q' dq_k' + L_q'' dq_k'' + L_h dh)
  + M_a da_hub`` (the Rotor FMU's output);
* hub kinematics ``dh = C_h dx + D_h dF`` (an algebraic loop, linear, solved exactly at every
  azimuth), fuselage ``dx' = (A dx + B_F dF) / Omega``.

The coefficients repeat after ``T = 2 pi / Nb`` up to a relabelling of the blades,
``A(psi + T) = P A(psi) P^T`` with ``(P z)_k = z_{k+1}``; the characteristic multipliers are the
eigenvalues of ``Q = P^T Phi(T)`` (``Phi`` the transition matrix, fixed-step RK4 over T), whose
Nb-th powers are those of the full-revolution monodromy ``Phi(2 pi)`` (checked by a test).
Exponents ``s = ln(lambda) / T`` [per rad of psi]; ``Im s`` is the frequency in the
non-rotating frame modulo Nb/rev (principal value in (-Nb/2, Nb/2] per rev: the low-frequency
coupled modes, the regressive lag mode among them, need no further identification).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fmus.rotor.blade_model import HUB_NAMES

from .linearization import pointwise_jacobians

__all__ = ["FloquetMode", "FloquetResult", "floquet_analysis", "isolated_blade_floquet"]

LOAD_INPUTS = ("hub.Fx", "hub.Fy", "hub.Fz", "hub.Mx", "hub.My", "hub.Mz")


@dataclass(frozen=True)
class FloquetMode:
    """One characteristic exponent and its eigenvector's make-up.

    Attributes
    ----------
    exponent : complex
        ``s`` [per rad of psi], imaginary part the principal value.
    frequency_per_rev : float
        ``|Im s|`` [1/rev] (non-rotating frame, modulo Nb/rev).
    frequency_hz : float
        ``|Im s| Omega / 2 pi`` [Hz].
    decay_rate_per_s : float
        ``-Re(s) Omega`` [1/s], positive for a decaying mode.
    damping_ratio : float
        ``-Re s / |s|`` [-] with the principal frequency.
    label : str
        Dominant degree of freedom: blade mode (``w1``..``phi2``) or ``fuselage``.
    blade_harmonic : int
        Dominant inter-blade phase index m (0 collective, 1..Nb-1; 1 and Nb-1 are the
        cyclic pair, Nb/2 differential); -1 when the fuselage dominates.
    blade_fraction : float
        Share of the blades in the eigenvector's (mass-weighted displacement) norm [-].
    blade_dof : str
        Dominant blade mode in the blades' part, whatever ``blade_fraction``.
    blade_phase : int
        Dominant inter-blade phase index of the blades' part, whatever ``blade_fraction``.
    """

    exponent: complex
    frequency_per_rev: float
    frequency_hz: float
    decay_rate_per_s: float
    damping_ratio: float
    label: str
    blade_harmonic: int
    blade_fraction: float
    blade_dof: str = ""
    blade_phase: int = -1


@dataclass(frozen=True, eq=False)
class FloquetResult:
    """Floquet analysis of the coupled system.

    Attributes
    ----------
    modes : tuple of FloquetMode
        Sorted by frequency (one per complex-conjugate pair: Im s >= 0).
    multipliers : np.ndarray
        All characteristic multipliers (eigenvalues of ``Q``) [-].
    period : float
        ``T = 2 pi / Nb`` [rad of psi].
    n_steps : int
        RK4 steps per period [-].
    monodromy : np.ndarray
        ``Q = P^T Phi(T)``.
    full_revolution : np.ndarray or None
        ``Phi(2 pi)`` when requested.
    """

    modes: tuple[FloquetMode, ...]
    multipliers: np.ndarray
    period: float
    n_steps: int
    monodromy: np.ndarray
    full_revolution: np.ndarray | None = None

    def regressive_lag(self) -> FloquetMode:
        """The lag-dominated cyclic mode of lowest non-rotating frequency (air resonance)."""
        cands = [m for m in self.modes if m.blade_dof == "v1" and m.blade_phase not in (-1, 0)
                 and m.frequency_per_rev < 0.6 and m.blade_fraction > 0.2]
        if not cands:
            raise RuntimeError("no regressive lag mode identified")
        return min(cands, key=lambda m: m.frequency_per_rev)

    def table(self, max_frequency_per_rev: float | None = None) -> list[dict]:
        """Rows (label, m, frequency, decay rate, damping) for a report."""
        return [{"label": m.label, "blade_harmonic": m.blade_harmonic,
                 "frequency_per_rev": m.frequency_per_rev, "frequency_hz": m.frequency_hz,
                 "decay_rate_per_s": m.decay_rate_per_s, "damping_ratio": m.damping_ratio,
                 "blade_fraction": m.blade_fraction, "blade_dof": m.blade_dof,
                 "blade_phase": m.blade_phase}
                for m in self.modes
                if max_frequency_per_rev is None or m.frequency_per_rev <= max_frequency_per_rev]


def _rk4_transition(system, n_steps: int, n: int) -> np.ndarray:
    """Transition matrix over ``n_steps`` RK4 steps; ``system(i)`` is the matrix at half-step
    index i (0 .. 2 n_steps), step length folded in by the caller."""
    phi = np.eye(n)
    for s in range(n_steps):
        a0, a1, a2 = system(2 * s), system(2 * s + 1), system(2 * s + 2)
        k1 = a0 @ phi
        k2 = a1 @ (phi + 0.5 * k1)
        k3 = a1 @ (phi + 0.5 * k2)
        k4 = a2 @ (phi + k3)
        phi = phi + (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
    return phi


def _hub_history(solution, nb: int, psi: np.ndarray) -> np.ndarray:
    names = solution.output_names
    idx = [names.index(n) for n in HUB_NAMES]
    k = np.arange(1, solution.output_phasors.shape[0] + 1)
    rot = np.exp(1j * nb * np.outer(psi, k))
    y = solution.output_mean[idx][None, :] + (rot @ solution.output_phasors[:, idx]).real
    return np.ascontiguousarray(y)


class _LinearisedCoupledSystem:
    """``z' = A(psi) z + B_w(psi) w``, sensors ``y = C_y(psi) z + D_y(psi) w`` (d/dpsi, per
    half step of the grid; ``w`` the actuator forces)."""

    def __init__(self, case, solution, ss, n_steps: int, sensors=()):
        model, params = case.model, case.params
        nb, nd = int(params.Nb), int(model.n_dof)
        self.nb, self.nd, self.n_steps = nb, nd, n_steps
        self.omega = float(params.Omega)
        self.period = 2.0 * np.pi / nb
        self.n_grid = 2 * n_steps * nb
        psi = 2.0 * np.pi * np.arange(self.n_grid) / self.n_grid
        q, qd, qdd = solution.periodic.evaluate(psi)
        hub = _hub_history(solution, nb, psi)
        from fmus.rotor import FlightCondition
        from fmus.rotor.trim import gravity_in_hub

        lam, th0, th1c, th1s, alpha, phi = (float(v) for v in solution.trim_vector)
        flight = FlightCondition(mu=float(params.mu), inflow=lam, theta0=th0, theta1c=th1c,
                                 theta1s=th1s,
                                 gravity_hub=gravity_in_hub(alpha, phi, float(params.gravity)))
        jac = pointwise_jacobians(model, flight, psi, q, qd, qdd, hub)
        minv = np.linalg.inv(model.mass_matrix)
        outs, ins = tuple(ss.outputs), tuple(ss.inputs)
        i_h = [outs.index(n) for n in HUB_NAMES]
        i_f = [ins.index(n) for n in LOAD_INPUTS]
        i_a = [ins.index(f"act.u{k}") for k in range(1, 5)]
        i_y = [outs.index(n) for n in sensors]
        A, B, C, D = (np.asarray(m) for m in (ss.A, ss.B, ss.C, ss.D))
        self.a_f, self.b_f, self.b_a = A, B[:, i_f], B[:, i_a]
        self.c_h, self.d_hf, self.d_ha = C[i_h], D[np.ix_(i_h, i_f)], D[np.ix_(i_h, i_a)]
        self.c_y, self.d_yf, self.d_ya = C[i_y], D[np.ix_(i_y, i_f)], D[np.ix_(i_y, i_a)]
        self.nx = A.shape[0]
        self.nbq = nb * nd
        self.n = 2 * self.nbq + self.nx
        self.mr = np.zeros((6, 18))
        self.mr[:, 12:18] = case.interface_mass
        self.g_q = -np.einsum("ab,pbc->pac", minv, jac.r_q)
        self.g_qd = -np.einsum("ab,pbc->pac", minv, jac.r_qd)
        self.g_h = -np.einsum("ab,pbc->pac", minv, jac.r_h)
        self.s_q = jac.l_q + jac.l_qdd @ self.g_q
        self.s_qd = jac.l_qd + jac.l_qdd @ self.g_qd
        self.s_h = jac.l_h + jac.l_qdd @ self.g_h

    def matrices(self, j_global: int):
        """``(A, B_w, C_y, D_y)`` at the global half-step index (blade-1 azimuth index)."""
        nb, nd, nbq, n = self.nb, self.nd, self.nbq, self.n
        ks = [(j_global + k * 2 * self.n_steps) % self.n_grid for k in range(nb)]
        sh = self.mr + sum(self.s_h[k] for k in ks)
        ss_ = np.zeros((6, 2 * nbq))
        for b, k in enumerate(ks):
            ss_[:, b * nd:(b + 1) * nd] = self.s_q[k]
            ss_[:, nbq + b * nd:nbq + (b + 1) * nd] = self.s_qd[k]
        kh = np.linalg.inv(np.eye(18) - self.d_hf @ sh)
        h_x, h_s, h_w = kh @ self.c_h, kh @ self.d_hf @ ss_, kh @ self.d_ha
        f_s, f_x, f_w = ss_ + sh @ h_s, sh @ h_x, sh @ h_w
        a = np.zeros((n, n))
        bw = np.zeros((n, 4))
        a[:nbq, nbq:2 * nbq] = np.eye(nbq)
        for b, k in enumerate(ks):
            r = slice(nbq + b * nd, nbq + (b + 1) * nd)
            a[r, b * nd:(b + 1) * nd] += self.g_q[k]
            a[r, nbq + b * nd:nbq + (b + 1) * nd] += self.g_qd[k]
            a[r, :2 * nbq] += self.g_h[k] @ h_s
            a[r, 2 * nbq:] += self.g_h[k] @ h_x
            bw[r] = self.g_h[k] @ h_w
        a[2 * nbq:, :2 * nbq] = self.b_f @ f_s / self.omega
        a[2 * nbq:, 2 * nbq:] = (self.a_f + self.b_f @ f_x) / self.omega
        bw[2 * nbq:] = (self.b_f @ f_w + self.b_a) / self.omega
        cy = np.zeros((self.c_y.shape[0], n))
        cy[:, :2 * nbq] = self.d_yf @ f_s
        cy[:, 2 * nbq:] = self.c_y + self.d_yf @ f_x
        dy = self.d_yf @ f_w + self.d_ya
        return a, bw, cy, dy

    def permutation(self, extra: int = 0) -> np.ndarray:
        """Blade relabelling ``(P z)_k = z_{k+1}`` (identity on fuselage and ``extra`` states)."""
        nb, nd, nbq = self.nb, self.nd, self.nbq
        n = self.n + extra
        perm = np.zeros((n, n))
        for blk in range(2):
            for b in range(nb):
                dst = slice(blk * nbq + b * nd, blk * nbq + (b + 1) * nd)
                c = (b + 1) % nb
                perm[dst, blk * nbq + c * nd:blk * nbq + (c + 1) * nd] = np.eye(nd)
        perm[2 * nbq:, 2 * nbq:] = np.eye(n - 2 * nbq)
        return perm


MAX_STEP_DEG = 1.0
#: Largest |eigenvalue| x step of the fuselage model the RK4 transition may take [-]: RK4 is
#: stable to 2.8 on the imaginary axis; 1.5 keeps a 4 x Nb/rev model at 1 deg steps (its fastest
#: eigenvalue gives 1.26 there) and the fastest, heavily damped modes of larger models stable
#: (the default 12 x Nb/rev model: 4917 1/s, 0.78 deg).
MAX_OMEGA_STEP = 1.5


def stable_step_deg(state_space, omega: float) -> float:
    """Azimuth step of the RK4 transition [deg]: :data:`MAX_STEP_DEG`, or less where the
    fuselage model's fastest eigenvalue would make ``|lambda| h`` exceed
    :data:`MAX_OMEGA_STEP` (a model with many elastic modes: 0.78 deg for the default
    four-blade fuselage, 0.57 deg for five blades; 1 deg up to a 4 x Nb/rev cut-off).

    Parameters
    ----------
    state_space : StateSpaceModel
        The fuselage model (its ``A`` [1/s]).
    omega : float
        Rotor speed [rad/s].
    """
    fastest = float(np.max(np.abs(np.linalg.eigvals(np.asarray(state_space.A, dtype=float)))))
    if not np.isfinite(fastest) or fastest <= 0.0:
        return MAX_STEP_DEG
    return min(MAX_STEP_DEG, np.degrees(MAX_OMEGA_STEP * omega / fastest))
"""Default largest RK4 azimuth step [deg]: heavily damped coupled modes (decay rates up to
~1000 1/s, i.e. ~20 per rad of psi) need it for RK4 stability (2 deg is unstable for Nb = 5)."""


def floquet_analysis(case, solution, state_space=None, n_steps: int | None = None,
                     full_revolution: bool = False, controller=None) -> FloquetResult:
    """Floquet analysis of the coupled system about ``solution``.

    Parameters
    ----------
    case : ReferenceCase
        Rotor model and parameters (and the fuselage, unless ``state_space`` is given).
    solution : CoupledSolution
        The periodic coupled solution (its trim, blade response and hub motion).
    state_space : StateSpaceModel, optional
        Fuselage state space (default ``case.fuselage.state_space``; must be the one the
        solution was computed with).
    n_steps : int, optional
        RK4 steps per period ``2 pi / Nb`` [-], 8..2000 and at least the default; default:
        steps of at most :func:`stable_step_deg` (1 deg, less for a model with fast modes: 116
        steps for the default four-blade fuselage, 127 for five blades).  With a controller the
        steps are sub-steps of its sample time ``dt`` (as short; ``n_steps`` is ignored).
    full_revolution : bool
        Also integrate ``Phi(2 pi)`` (a check of the relabelling; without a controller only).
    controller : object, optional
        Discrete controller in the loop (e.g. ``fmus.controller.ImpController``): has
        ``linear_model() -> (Ac, Bc, Cc, Dc)`` from sensor samples to commands, ``dt`` [s],
        ``sensor_names``; sampled-data loop as ``fmus.controller.sampling`` (zero-order hold,
        the plant applies ``w_k = u_{k-1}``: a Jacobi master, one step of delay).
    """
    ss = case.fuselage.state_space if state_space is None else state_space
    nb = int(case.params.Nb)
    max_step_deg = stable_step_deg(ss, float(case.params.Omega))
    n_sub = 1
    if controller is not None:
        dt_deg = np.degrees(float(controller.dt) * float(case.params.Omega))
        samples = 360.0 / nb / dt_deg
        n_samples = int(round(samples))
        if abs(samples - n_samples) > 1e-6 or n_samples < 4:
            raise ValueError(f"controller dt = {controller.dt!r} s must divide the period "
                             f"2 pi / (Nb Omega) into at least 4 samples")
        n_sub = int(np.ceil(dt_deg / max_step_deg - 1e-9))
        n_steps = n_samples * n_sub
    else:
        # fewest steps per period that keep the RK4 transition stable on this fuselage model
        n_min = max(8, int(np.ceil(360.0 / nb / max_step_deg - 1e-9)))
        if n_steps is None:
            n_steps = n_min
        elif isinstance(n_steps, int) and 8 <= n_steps < n_min:
            raise ValueError(f"n_steps = {n_steps!r} is outside the valid range {n_min}..2000 "
                             f"for this fuselage model: RK4 steps of at most "
                             f"{max_step_deg:.3f} deg keep its fastest eigenvalue stable")
    if not (isinstance(n_steps, int) and 8 <= n_steps <= 2000):
        raise ValueError(f"n_steps = {n_steps!r} is outside the valid range 8..2000")
    sensors = tuple(controller.sensor_names) if controller is not None else ()
    lin = _LinearisedCoupledSystem(case, solution, ss, n_steps, sensors)
    step = lin.period / n_steps
    n = lin.n
    if controller is None:
        cache = [lin.matrices(j)[0] * step for j in range(2 * n_steps + 1)]
        phi_t = _rk4_transition(lambda i: cache[i], n_steps, n)
        mono = lin.permutation().T @ phi_t
        full = None
        if full_revolution:
            full = _rk4_transition(lambda i: lin.matrices(i)[0] * step, n_steps * nb, n)
        extra = 0
    else:
        ac, bc, cc, dc = (np.asarray(m, dtype=float) for m in controller.linear_model())
        nc = ac.shape[0]
        # discrete state s_k = [z_k, zeta_k, w_{k-1}, u_{k-1}]
        extra = nc + 8
        big = np.eye(n + extra)
        iz, izt = slice(0, n), slice(n, n + nc)
        iw, iu = slice(n + nc, n + nc + 4), slice(n + nc + 4, n + nc + 8)
        for k in range(n_steps // n_sub):
            mats = [lin.matrices(2 * k * n_sub + i) for i in range(2 * n_sub + 1)]
            aug = [np.block([[m[0], m[1]], [np.zeros((4, n + 4))]]) * step for m in mats]
            trans = _rk4_transition(lambda i, aug=aug: aug[i], n_sub, n + 4)
            phi_k, gam_k = trans[:n, :n], trans[:n, n:]
            cy, dy = mats[0][2], mats[0][3]
            stepmap = np.zeros((n + extra, n + extra))
            # y_k = cy z_k + dy w_{k-1};  u_k = Cc zeta_k + Dc y_k;  w_k = u_{k-1}
            y_s = np.zeros((cy.shape[0], n + extra))
            y_s[:, iz] = cy
            y_s[:, iw] = dy
            u_s = dc @ y_s
            u_s[:, izt] += cc
            stepmap[iz, iz] = phi_k
            stepmap[iz, iu] = gam_k
            stepmap[izt, izt] = ac
            stepmap[izt] += bc @ y_s
            stepmap[iw, iu] = np.eye(4)
            stepmap[iu] = u_s
            big = stepmap @ big
        mono = lin.permutation(extra).T @ big
        full = None
    lam_all, vec = np.linalg.eig(mono)
    modes = _describe(lam_all, vec, lin.period, lin.omega, nb, lin.nd, lin.nx, case.model,
                      case.params)
    return FloquetResult(modes, lam_all, lin.period, n_steps, mono, full)


def _describe(lam, vec, period, omega, nb, nd, nx, model, params) -> tuple[FloquetMode, ...]:
    nbq = nb * nd
    labels = model.dof_labels
    wb = float(params.m_b) * float(params.R) ** 3 * np.diag(model.mass_matrix)
    out = []
    for k in range(lam.size):
        if abs(lam[k]) < 1e-12:  # pure sample delays of a discrete controller loop
            continue
        s = np.log(lam[k]) / period
        if s.imag < -1e-9:
            continue
        v = vec[:, k]
        blades = v[:nbq].reshape(nb, nd)
        e_dof = (np.abs(blades) ** 2 * wb).sum(axis=0)
        e_f = float(np.sum(np.abs(v[2 * nbq:2 * nbq + (nx - 6) // 2]) ** 2))
        e_b = float(e_dof.sum())
        frac = e_b / (e_b + e_f) if e_b + e_f > 0 else 0.0
        dof = labels[int(np.argmax(e_dof))]
        dft = np.fft.fft(blades, axis=0)  # sum_k z_k exp(-2 pi i m k / Nb)
        phase = int(np.argmax((np.abs(dft) ** 2 * wb).sum(axis=1)))
        label, harm = (dof, phase) if frac >= 0.5 else ("fuselage", -1)
        w = abs(s.imag)
        out.append(FloquetMode(complex(s), float(w), float(w * omega / (2 * np.pi)),
                               float(-s.real * omega), float(-s.real / max(abs(s), 1e-300)),
                               label, harm, float(frac), dof, phase))
    return tuple(sorted(out, key=lambda m: m.frequency_per_rev))


def isolated_blade_floquet(model, flight, periodic, n_steps: int = 192) -> np.ndarray:
    """Characteristic exponents of one blade on a fixed hub over one revolution.

    Returns
    -------
    np.ndarray
        Complex exponents ``ln(lambda) / 2 pi`` [per rad of psi] (imaginary parts modulo 1/rev).
    """
    nd = int(model.n_dof)
    psi = 2.0 * np.pi * np.arange(2 * n_steps) / (2 * n_steps)
    q, qd, qdd = periodic.evaluate(psi)
    jac = pointwise_jacobians(model, flight, psi, q, qd, qdd, np.zeros((psi.size, 18)))
    minv = np.linalg.inv(model.mass_matrix)
    step = 2.0 * np.pi / n_steps

    def system(i: int) -> np.ndarray:
        j = i % (2 * n_steps)
        a = np.zeros((2 * nd, 2 * nd))
        a[:nd, nd:] = np.eye(nd)
        a[nd:, :nd] = -minv @ jac.r_q[j]
        a[nd:, nd:] = -minv @ jac.r_qd[j]
        return a * step

    phi = _rk4_transition(system, n_steps, 2 * nd)
    return np.log(np.linalg.eigvals(phi)) / (2.0 * np.pi)
