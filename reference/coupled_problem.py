"""Residual and Jacobian of the coupled rotor / fuselage harmonic balance (paper Eqs. 12-18).

Unknowns ``x`` (all scaled to order one):

* ``c`` -- Fourier coefficients of blade 1's modal coordinates, N_H harmonics (Eq. 12),
  layout ``(n_dof, 2 N_H + 1)`` as :class:`fmus.rotor.harmonic_balance.PeriodicSolution`;
* ``t`` -- the trim vector ``(lambda, theta0, theta1c, theta1s, alphaR, phiS)`` (propulsive
  trim of the coupled system only);
* ``f`` -- Fourier coefficients of the hub loads the fuselage receives (the Rotor FMU's output
  ``F_blades + M_a a_hub``, ``M_a`` the interface mass) at 0 and k Nb/rev, k = 1..N_f, over
  ``W`` (forces) and ``W R`` (moments);
* ``u`` -- cosine and sine amplitudes of the four actuator forces at omega_d = Nb Omega, over
  ``W`` (controlled case only).

The fuselage degrees of freedom (Eqs. 13-14) are eliminated exactly: the fuselage is linear, so
its hub kinematics and every output follow from ``f`` and ``u`` through its transfer matrices
(:class:`.fuselage_harmonics.FuselageHarmonics`).

Equations:

* blade harmonic balance (Eqs. 15-16): Fourier projection of the rotor core's residual
  ``BladeModel.residual`` on N collocation azimuths (N a multiple of Nb), with the hub
  kinematics of the fuselage response at each azimuth;
* hub equilibrium (Eqs. 17-18): ``f`` equals the k Nb/rev coefficients of
  ``sum_blades root_loads + M_a a_hub``.  With identical blades and an Nb/rev-periodic hub, blade
  k's loads are blade 1's shifted by ``2 pi (k-1) / Nb``, so the k Nb/rev coefficients of the sum
  are Nb times those of blade 1 (exact on the grid);
* propulsive trim (``fmus.rotor.trim``: force and moment balance, Glauert inflow) on the mean of
  ``f``, or, with fixed controls, nothing (the trim vector is the isolated rotor's);
* control: the Nb/rev leg forces vanish (``"leg_forces"``) or the IMP's steady-state condition
  ``G_d^H W Y + R U = 0`` holds for the actual coupled sensor phasors ``Y`` (``"sensors"``).

Jacobian: blade columns from the pointwise linearisations (central differences at all
collocation points at once) mapped onto the Fourier unknowns exactly; the columns of ``t``,
``f`` and ``u`` (few) by central differences of the whole residual.
"""

from __future__ import annotations

import numpy as np

from fmus.rotor.blade_model import HUB_NAMES
from fmus.rotor.harmonic_balance import BladeResidual, FourierBasis, projection_matrix
from fmus.rotor.trim import (
    equilibrium_residual,
    gravity_in_hub,
    inflow_residual,
    thrust_coefficient,
)

from .fuselage_harmonics import FuselageHarmonics

__all__ = ["CoupledProblem"]

_LOAD_FD_STEP = 1e-6  # modal-coordinate step of the pointwise root-load derivatives [-]
_COLUMN_FD_STEP = 1e-7  # step of the trim / load / actuator columns [scaled units]

ACTUATOR_INPUTS = ("act.u1", "act.u2", "act.u3", "act.u4")
LEG_FORCES = ("act.f1", "act.f2", "act.f3", "act.f4")


class CoupledProblem:
    """The coupled algebraic system (module docstring).

    Parameters
    ----------
    model : BladeModel
        Rotor core.
    params : RotorParameters
    flight_factory : callable
        ``FlightCondition`` constructor.
    harmonics : FuselageHarmonics
        Fuselage transfer matrices (inputs hub.Fx..hub.Mz, act.u1..4).
    n_harmonics : int
        Blade harmonics N_H.
    n_points : int
        Collocation azimuths per revolution (multiple of Nb, > 2 N_f Nb).
    fixed_trim : np.ndarray or None
        (6,) trim vector held fixed (then the fuselage's mean response is the suspension's
        static deflection under the mean-load change); None: propulsive trim of the coupled
        system (the fuselage's trim balance then cancels the coupled mean loads exactly).
    control : ControlSpec or None
        Regulated channels (None: actuators off).
    interface_mass : np.ndarray or None
        (6, 6) interface mass the fuselage's hub node carries, added back to the blades' hub
        loads [kg, kg m, kg m^2] (``ReferenceCase.interface_mass``); None: the blades'
        rigid-body ``model.interface_mass``.
    """

    def __init__(self, model, params, flight_factory, harmonics: FuselageHarmonics,
                 n_harmonics: int, n_points: int, fixed_trim: np.ndarray | None, control=None,
                 interface_mass: np.ndarray | None = None):
        self.model = model
        self.params = params
        self.flight_factory = flight_factory
        self.harm = harmonics
        self.nb = int(params.Nb)
        self.nf = harmonics.n_harmonics
        if n_points % self.nb or n_points <= 2 * self.nf * self.nb:
            raise ValueError(f"n_points = {n_points} must be a multiple of Nb = {self.nb} above "
                             f"2 N_f Nb = {2 * self.nf * self.nb}")
        self.basis = FourierBasis.create(n_harmonics, n_points)
        e, d = self.basis.synthesis, self.basis.derivative
        self._e = (e, e @ d, e @ d @ d)
        self.n_dof = int(model.n_dof)
        self.n_coef = self.basis.n_coefficients
        full = projection_matrix(self.nf * self.nb, n_points)
        rows = [0] + [r for k in range(1, self.nf + 1)
                      for r in (2 * k * self.nb - 1, 2 * k * self.nb)]
        self.p_nb = full[rows]  # (2 N_f + 1, N): projection on 0 and k Nb/rev
        self.fixed_trim = None if fixed_trim is None else np.asarray(fixed_trim, dtype=float)
        self.control = control
        w, r = float(params.weight), float(params.R)
        self.weight = w
        self.load_scale = np.array([w, w, w, w * r, w * r, w * r])
        self.i_hub = harmonics.output_index(HUB_NAMES)
        self.i_act = [harmonics.inputs.index(n) for n in ACTUATOR_INPUTS]
        self.i_loads = [harmonics.inputs.index(n) for n in
                        ("hub.Fx", "hub.Fy", "hub.Fz", "hub.Mx", "hub.My", "hub.Mz")]
        self.mass_r = np.asarray(model.interface_mass if interface_mass is None
                                 else interface_mass, dtype=float)
        self.n_b = self.n_dof * self.n_coef
        self.n_t = 0 if self.fixed_trim is not None else 6
        self.n_f = 6 * (2 * self.nf + 1)
        self.n_u = 0 if control is None else 8
        if control is not None:
            self.i_reg = harmonics.output_index(control.channels)
        #: scale of the suspension's static deflection (fixed trim only) [-]: 1 the model;
        #: 0 no static deflection (homotopy parameter of :mod:`.continuation`)
        self.static_scale = 1.0

    # ------------------------------------------------------------------ layout
    @property
    def size(self) -> int:
        """Number of unknowns (and equations)."""
        return self.n_b + self.n_t + self.n_f + self.n_u

    def unpack(self, x: np.ndarray):
        """``c`` (n_b,), trim (6,), hub-load coefficients (2N_f+1, 6) [N, N m], actuator
        coefficients (2, 4) (cos, sin at Nb/rev) [N]."""
        x = np.asarray(x, dtype=float)
        c = x[: self.n_b]
        i = self.n_b
        trim = self.fixed_trim if self.fixed_trim is not None else x[i:i + 6]
        i += self.n_t
        f = x[i:i + self.n_f].reshape(2 * self.nf + 1, 6) * self.load_scale
        i += self.n_f
        u = (x[i:i + 8].reshape(2, 4) * self.weight) if self.n_u else np.zeros((2, 4))
        return c, trim, f, u

    def pack(self, c, trim, f, u) -> np.ndarray:
        """Inverse of :meth:`unpack`."""
        parts = [np.asarray(c, dtype=float).ravel()]
        if self.n_t:
            parts.append(np.asarray(trim, dtype=float))
        parts.append((np.asarray(f, dtype=float) / self.load_scale).ravel())
        if self.n_u:
            parts.append((np.asarray(u, dtype=float) / self.weight).ravel())
        return np.concatenate(parts)

    def flight(self, trim: np.ndarray):
        """Flight condition of the trim vector."""
        lam, th0, th1c, th1s, alpha, phi = (float(v) for v in trim)
        return self.flight_factory(
            mu=float(self.params.mu), inflow=lam, theta0=th0, theta1c=th1c, theta1s=th1s,
            gravity_hub=gravity_in_hub(alpha, phi, float(self.params.gravity)))

    def input_coefficients(self, f: np.ndarray, u: np.ndarray) -> np.ndarray:
        """All ten fuselage inputs as Nb/rev Fourier coefficients, (2N_f+1, 10)."""
        out = np.zeros((2 * self.nf + 1, len(self.harm.inputs)))
        out[:, self.i_loads] = f
        out[1:3, self.i_act] = u
        return out

    def fuselage_response(self, f: np.ndarray, u: np.ndarray):
        """Output mean (n_out,) and phasors (N_f, n_out) of the fuselage (the mean times
        :attr:`static_scale`)."""
        mean, ph = self.harm.response(self.input_coefficients(f, u),
                                      static_offset=self.fixed_trim is not None)
        if self.static_scale != 1.0:
            mean = self.static_scale * mean
        return mean, ph

    def states(self, c: np.ndarray):
        """Blade ``q, q', q''`` at the collocation points, each (N, n_dof)."""
        cm = np.reshape(c, (self.n_dof, self.n_coef)).T
        return tuple(m @ cm for m in self._e)

    # ------------------------------------------------------------------ residual
    def evaluate(self, x: np.ndarray) -> dict:
        """Residual and the intermediate quantities at ``x``."""
        c, trim, f, u = self.unpack(x)
        flight = self.flight(trim)
        mean, ph = self.fuselage_response(f, u)
        y = self.harm.synthesize(mean, ph, self.basis.psi)
        hub = np.ascontiguousarray(y[:, self.i_hub])
        q, qd, qdd = self.states(c)
        psi = self.basis.psi
        r_blade = (self.basis.projection @ self.model.residual(psi, q, qd, qdd, flight, hub))
        loads = self.model.root_loads(psi, q, qd, qdd, flight, hub)
        f_out = self.nb * (self.p_nb @ loads) + self.p_nb @ (hub[:, 12:18] @ self.mass_r.T)
        parts = [r_blade.T.ravel()]
        if self.n_t:
            parts.append(self.trim_equations(f[0], trim))
        parts.append(((f - f_out) / self.load_scale).ravel())
        if self.n_u:
            parts.append(self.control_equations(ph[0], u))
        return {"r": np.concatenate(parts), "flight": flight, "hub": hub, "mean": mean,
                "phasors": ph, "f_out": f_out, "trim": trim, "f": f, "u": u, "c": c}

    def residual(self, x: np.ndarray) -> np.ndarray:
        """The scaled residual vector (size,)."""
        return self.evaluate(x)["r"]

    def trim_equations(self, mean_loads: np.ndarray, trim: np.ndarray) -> np.ndarray:
        """Propulsive trim of ``fmus.rotor.trim`` on the coupled mean hub loads (6,) [-]."""
        lam, _, _, _, alpha, phi = trim
        ct = thrust_coefficient(mean_loads, alpha, phi, self.params)
        return np.concatenate([equilibrium_residual(mean_loads, alpha, phi, self.params),
                               [inflow_residual(lam, self.params.mu, alpha, ct)]])

    def control_equations(self, phasors: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Real and imaginary parts of the regulated quantity (8,), scaled."""
        y = phasors[self.i_reg]
        spec = self.control
        if spec.regulated == "leg_forces":
            e = spec.W @ y
            scale = self.weight
        else:
            u_ph = u[0] - 1j * u[1]
            gd = spec.design_transfer
            e = gd.conj().T @ (spec.W @ y) + spec.R @ u_ph
            scale = self.weight * float(np.linalg.norm(gd.conj().T @ spec.W @ gd + spec.R, 2))
        return np.concatenate([e.real, e.imag]) / scale

    # ------------------------------------------------------------------ Jacobian
    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Jacobian of :meth:`residual` (module docstring)."""
        ev = self.evaluate(x)
        c, flight, hub = ev["c"], ev["flight"], ev["hub"]
        jac = np.zeros((self.size, self.size))
        nb_, ncf = self.n_b, self.n_coef
        blade = BladeResidual(self.model, self.basis, hub)
        jac[:nb_, :nb_] = blade.jacobian(c, flight)
        # hub-equilibrium rows, blade columns: -(Nb / scale) P_nb dL/dc
        psi = self.basis.psi
        states = list(self.states(c))
        h = _LOAD_FD_STEP
        dfc = np.zeros((2 * self.nf + 1, 6, self.n_dof, ncf))
        for which in range(3):
            for a in range(self.n_dof):
                plus = [s.copy() for s in states]
                minus = [s.copy() for s in states]
                plus[which][:, a] += h
                minus[which][:, a] -= h
                dl = (self.model.root_loads(psi, *plus, flight, hub)
                      - self.model.root_loads(psi, *minus, flight, hub)) / (2.0 * h)
                dfc[:, :, a, :] += np.einsum("rj,jl,jm->rlm", self.p_nb, dl, self._e[which])
        row0 = nb_ + self.n_t
        dfc *= -self.nb / self.load_scale[None, :, None, None]
        jac[row0:row0 + self.n_f, :nb_] = dfc.reshape(self.n_f, nb_)
        # remaining columns by central differences of the whole residual
        step = _COLUMN_FD_STEP
        for k in range(nb_, self.size):
            xp, xm = x.copy(), x.copy()
            xp[k] += step
            xm[k] -= step
            jac[:, k] = (self.residual(xp) - self.residual(xm)) / (2.0 * step)
        return jac
