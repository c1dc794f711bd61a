"""Propulsive trim of the helicopter solved together with the blade harmonic balance.

The paper (Description of Solution Procedure) solves the trim and the periodic blade response
"in a single pass": the unknowns are the Fourier coefficients of the blade modal coordinates
(:mod:`.harmonic_balance`) and the trim vector ``q_t = (lambda, theta0, theta1c, theta1s,
alphaR, phiS)``; the equations are the projected blade equations and the trim equations, after
the propulsive trim of Papavassiliou, Friedmann & Venkatesan (1991) and Johnson, *Rotorcraft
Aeromechanics* (2013), ch. 8 (helicopter trim) and ch. 4 (momentum theory).

Frames and signs (DESIGN.md section 2).  The hub frame H is parallel to the body frame B
(x forward, y to port, z up; no shaft tilt).  The helicopter flies level at speed V.  Its attitude
is a roll ``phiS`` about the flight-path (wind) axis followed by a pitch about the body's lateral
axis by ``alphaR``:

* ``alphaR > 0`` tilts the disk (and the airframe) nose down, forward, for propulsion;
* ``phiS > 0`` rolls the right (starboard) side down, as DESIGN's ``+rx``.

With this order the relative wind has no component along y_H, so the rotor sees a free stream
``mu`` along ``-x_H`` and ``mu tan alphaR`` down through the disk::

    wind in H        V (-cos alphaR, 0, -sin alphaR),   mu = V cos alphaR / (Omega R)
    gravity in H     g (sin alphaR cos phiS, -sin phiS, -cos alphaR cos phiS)

``mu`` is the parameter (the in-plane advance ratio of ``FlightCondition``), so
``V = mu Omega R / cos alphaR``.

Trim equations (loads the blades exert on the hub ``F, M`` in H, revolution means; they include
the blades' weight, so the airframe's own weight is ``W_a = W - W_b`` with
``W = CW rho pi R^2 (Omega R)^2`` the helicopter's and ``W_b`` the blades'; hub at
``r_h = (0, 0, h)`` above the CG of the whole helicopter, the airframe's weight acting at
``-W_b / W_a r_h``; fuselage drag ``D = rho V^2 f / 2`` at the CG along the wind)::

    F + W_a g_hat + D d_hat = 0                                (3 force equations)
    Mx - h Fy + W_b h g_hat_y = 0,   My + h Fx - W_b h g_hat_x = 0   (roll, pitch about the CG)
    lambda = mu tan alphaR + C_T / (2 sqrt(mu^2 + lambda^2))   (Glauert momentum inflow)

``C_T = T / (rho pi R^2 (Omega R)^2)`` with the rotor thrust ``T = Fz - W_b g_hat_z`` (the
blades' weight added back).  The torque ``Mz`` is taken by a pure yaw couple (the paper has no
tail rotor): no yaw equation.  Forces are scaled by W and moments by W R in the residual.

Fixed controls (``params.trim`` False): theta0, theta1c, theta1s, alphaR and the roll phiS
(default 0) are given, and the unknowns are the blade coefficients and ``lambda`` (the same
Glauert equation); a propulsive trim's controls and roll, held, give that trim back.

Jacobian of the coupled system: the blade block is the linearisation of
:class:`.harmonic_balance.BladeResidual`; the columns of the six trim variables are central
differences of the full residual; the trim rows' dependence on the blade coefficients goes
through the mean hub loads, whose pointwise derivatives with respect to ``q, q', q''`` are
central differences (each perturbation at all collocation points at once) mapped onto the
Fourier unknowns exactly.  Solver: ``scipy.optimize.root`` (Powell hybrid, MINPACK ``hybrj``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .harmonic_balance import (
    BladeResidual,
    ConvergenceError,
    FourierBasis,
    PeriodicSolution,
    collocation_count,
    fourier_coefficients,
    harmonic_amplitudes,
    hub_load_history,
    solve_nonlinear,
)

__all__ = [
    "TRIM_VARIABLES",
    "TrimError",
    "TrimInputError",
    "TrimResult",
    "equilibrium_residual",
    "freestream_direction",
    "gravity_in_hub",
    "initial_trim_estimate",
    "momentum_inflow",
    "solve_trim",
    "thrust_coefficient",
    "trim_rotor",
]

TRIM_VARIABLES: tuple[str, ...] = ("inflow", "theta0", "theta1c", "theta1s", "alphaR", "phiS")
"""Order of the trim unknowns (the paper's ``q_t``)."""

_TRIM_FD_STEP = 1e-7  # central-difference step for the trim variables [rad, -]
_LOAD_FD_STEP = 1e-6  # central-difference step of the modal coordinates for the root loads


class TrimError(ConvergenceError):
    """The trim did not converge; carries ``residual`` and ``residual_norm``, no trim values."""


class TrimInputError(ValueError):
    """Bad input to the trim (message names the parameter and its valid range)."""


# --------------------------------------------------------------------------- flight mechanics


def gravity_in_hub(alphaR: float, phiS: float, gravity: float) -> np.ndarray:
    """Gravity acceleration vector in H for disk tilt ``alphaR`` and roll ``phiS``.

    Parameters
    ----------
    alphaR : float
        Disk tilt, positive forward (nose down) [rad].
    phiS : float
        Roll about the flight path, positive right side down [rad].
    gravity : float
        Magnitude ``g`` [m/s^2].

    Returns
    -------
    np.ndarray
        (3,) ``g (sin aR cos phiS, -sin phiS, -cos aR cos phiS)`` [m/s^2].
    """
    ca, sa, cp, sp = math.cos(alphaR), math.sin(alphaR), math.cos(phiS), math.sin(phiS)
    return gravity * np.array([sa * cp, -sp, -ca * cp])


def freestream_direction(alphaR: float) -> np.ndarray:
    """Unit vector of the relative wind (and of the fuselage drag) in H, (3,) [-]."""
    return np.array([-math.cos(alphaR), 0.0, -math.sin(alphaR)])


def flight_speed(mu: float, alphaR: float, tip_speed: float) -> float:
    """Flight speed ``V = mu Omega R / cos alphaR`` [m/s]."""
    return mu * tip_speed / math.cos(alphaR)


def _weights(params: Any) -> tuple[float, float]:
    """Helicopter weight W and blades' weight W_b [N]."""
    weight = float(params.weight)
    blades = float(params.rotor_mass) * float(params.gravity)
    return weight, blades


def thrust_coefficient(mean_loads: np.ndarray, alphaR: float, phiS: float, params: Any) -> float:
    """``C_T`` from the mean hub loads: ``T = Fz - W_b g_hat_z`` over ``rho pi R^2 (Omega R)^2``.

    Returns 0 in vacuo (``rho_air = 0``).
    """
    q_ref = params.rho_air * params.disk_area * params.tip_speed**2
    if q_ref <= 0.0:
        return 0.0
    _, w_b = _weights(params)
    g_hat_z = -math.cos(alphaR) * math.cos(phiS)
    return float((mean_loads[2] - w_b * g_hat_z) / q_ref)


def equilibrium_residual(
    mean_loads: np.ndarray, alphaR: float, phiS: float, params: Any
) -> np.ndarray:
    """Force and moment equilibrium of the helicopter (module docstring), scaled.

    Parameters
    ----------
    mean_loads : np.ndarray
        (6,) revolution-mean loads of the blades on the hub in H [N, N m].
    alphaR, phiS : float
        Disk tilt and roll [rad].
    params : RotorParameters

    Returns
    -------
    np.ndarray
        (5,) ``[Fx, Fy, Fz]`` balance over W and ``[Mx, My]`` balance over W R [-].
    """
    f, m = np.asarray(mean_loads[:3], dtype=float), np.asarray(mean_loads[3:], dtype=float)
    weight, w_b = _weights(params)
    w_a = weight - w_b
    g_hat = gravity_in_hub(alphaR, phiS, 1.0)
    speed = flight_speed(params.mu, alphaR, params.tip_speed)
    drag = 0.5 * params.rho_air * speed**2 * params.flat_plate_area
    h = params.hub_height
    forces = f + w_a * g_hat + drag * freestream_direction(alphaR)
    m_x = m[0] - h * f[1] + w_b * h * g_hat[1]
    m_y = m[1] + h * f[0] - w_b * h * g_hat[0]
    return np.concatenate([forces / weight, np.array([m_x, m_y]) / (weight * params.R)])


def inflow_residual(inflow: float, mu: float, alphaR: float, ct: float) -> float:
    """Glauert momentum inflow: ``lambda - mu tan aR - C_T / (2 sqrt(mu^2 + lambda^2))`` [-].

    With no thrust (in vacuo) the induced part is zero, also at ``mu = lambda = 0``.
    """
    if ct == 0.0:
        return inflow - mu * math.tan(alphaR)
    return inflow - mu * math.tan(alphaR) - ct / (2.0 * max(math.hypot(mu, inflow), 1e-12))


def momentum_inflow(mu: float, alphaR: float, ct: float) -> float:
    """Solve the Glauert inflow equation for ``lambda`` (fixed-point Newton iteration).

    Parameters
    ----------
    mu, alphaR, ct : float
        Advance ratio [-], disk tilt [rad], thrust coefficient [-] (>= 0).

    Returns
    -------
    float
        Total inflow ratio ``lambda`` (positive down) [-].
    """
    if not ct >= 0.0:
        raise TrimInputError(f"ct = {ct!r} is outside the valid range [0, inf)")
    lam = mu * math.tan(alphaR) + math.sqrt(ct / 2.0) + 1e-12
    for _ in range(100):
        s = math.sqrt(mu**2 + lam**2)
        f = lam - mu * math.tan(alphaR) - ct / (2.0 * s)
        df = 1.0 + ct * lam / (2.0 * s**3)
        step = f / df
        lam -= step
        if abs(step) < 1e-15:
            break
    return lam


def initial_trim_estimate(params: Any) -> np.ndarray:
    """Starting trim from rigid-blade theory (Johnson, ch. 5 and 8), order :data:`TRIM_VARIABLES`.

    ``alphaR = atan(D/W)``; ``lambda`` from Glauert with ``C_T = C_W``; collective from
    ``C_T/(sigma a) = theta0/3 (1 + 3/2 mu^2) - lambda/2``; cyclic that keeps the tip-path plane
    perpendicular to the shaft (``beta1c = beta1s = 0`` of the articulated blade).
    """
    mu = params.mu
    weight, _ = _weights(params)
    drag = 0.5 * params.rho_air * (mu * params.tip_speed) ** 2 * params.flat_plate_area
    alpha = math.atan2(drag, weight)
    ct = params.CW
    lam = momentum_inflow(mu, alpha, ct)
    theta0 = (6.0 * ct / (params.sigma * params.lift_slope) + 1.5 * lam) / (1.0 + 1.5 * mu**2)
    theta1s = -(8.0 / 3.0 * mu * theta0 - 2.0 * mu * lam) / (1.0 + 1.5 * mu**2)
    beta0 = params.effective_lock / 8.0 * (
        theta0 * (1.0 + mu**2) + 4.0 / 3.0 * mu * theta1s - 4.0 / 3.0 * lam)
    theta1c = 4.0 / 3.0 * mu * beta0 / (1.0 + 0.5 * mu**2)
    # kept inside the blade model's control range so that the solver can start
    theta0, theta1c, theta1s = (float(np.clip(v, -0.5, 0.5)) for v in (theta0, theta1c, theta1s))
    return np.array([lam, theta0, theta1c, theta1s, alpha, 0.0])


# --------------------------------------------------------------------------- result


@dataclass(frozen=True, eq=False)
class TrimResult:
    """Trimmed (or fixed-control) periodic rotor state.

    Attributes
    ----------
    theta0, theta1c, theta1s : float
        Collective and cyclic pitch [rad].
    alphaR : float
        Disk tilt, positive forward [rad].
    phiS : float
        Roll, positive right side down [rad] (``params.phiS`` with fixed controls).
    inflow : float
        Total inflow ratio ``lambda`` [-].
    flight : FlightCondition
        The flight condition of the solution (gravity_hub included).
    periodic : PeriodicSolution
        Blade-1 periodic response.
    mean_hub_loads : np.ndarray
        (6,) revolution-mean blades' own hub loads [N, N m] (``trim.F0x .. trim.M0z``), the
        collocation-grid means that the trim equations balance.
    nbrev_hub_loads : np.ndarray
        (6,) Nb/rev amplitudes ``sqrt(c^2 + s^2)`` [N, N m].
    residual_norm : float
        Euclidean norm of the scaled residual (blade and trim equations) at the solution [-].
    converged : bool
        Always True (a failed trim raises :class:`TrimError`).
    nbrev_cos, nbrev_sin : np.ndarray
        (6,) Nb/rev cosine and sine coefficients of the hub loads [N, N m].
    hub_load_coefficients : np.ndarray
        (2K+1, 6) Fourier coefficients ``[c0, a1, b1, ...]`` of the hub loads up to harmonic
        ``K = 3 Nb`` from a fine azimuth grid [N, N m].
    thrust_coefficient : float
        ``C_T`` of the solution [-].
    propulsive : bool
        True for the propulsive trim, False for fixed controls.
    n_blades : int
        Number of blades ``Nb`` [-].
    n_harmonics, n_points : int
        Harmonics of the blade series and collocation points [-].
    evaluations : int
        Residual evaluations used by the solver [-].
    wall_time_s : float
        Wall time of the solve [s].
    """

    theta0: float
    theta1c: float
    theta1s: float
    alphaR: float
    phiS: float
    inflow: float
    flight: Any
    periodic: PeriodicSolution
    mean_hub_loads: np.ndarray
    nbrev_hub_loads: np.ndarray
    residual_norm: float
    converged: bool = True
    nbrev_cos: np.ndarray = field(default_factory=lambda: np.zeros(6))
    nbrev_sin: np.ndarray = field(default_factory=lambda: np.zeros(6))
    hub_load_coefficients: np.ndarray = field(default_factory=lambda: np.zeros((1, 6)))
    thrust_coefficient: float = float("nan")
    propulsive: bool = True
    n_blades: int = 0
    n_harmonics: int = 0
    n_points: int = 0
    evaluations: int = 0
    wall_time_s: float = float("nan")

    @property
    def trim_vector(self) -> np.ndarray:
        """``(lambda, theta0, theta1c, theta1s, alphaR, phiS)`` [-, rad]."""
        return np.array([self.inflow, self.theta0, self.theta1c, self.theta1s, self.alphaR,
                         self.phiS])


# --------------------------------------------------------------------------- coupled problem


class _CoupledTrimProblem:
    """Blade harmonic balance plus trim equations as one algebraic system."""

    def __init__(self, model: Any, params: Any, flight_factory: Callable[..., Any],
                 basis: FourierBasis, propulsive: bool) -> None:
        self.model = model
        self.params = params
        self.flight_factory = flight_factory
        self.blade = BladeResidual(model, basis, None)
        self.basis = basis
        self.propulsive = propulsive
        self.nb = int(params.Nb)
        self.n_trim = 6 if propulsive else 1
        self.n_blade = self.blade.size
        self.fixed = np.array([params.theta0, params.theta1c, params.theta1s, params.alphaR,
                               params.phiS])
        e = basis.synthesis
        self._e = (e, e @ basis.derivative, e @ basis.derivative @ basis.derivative)

    @property
    def size(self) -> int:
        return self.n_blade + self.n_trim

    def trim_vector(self, x: np.ndarray) -> np.ndarray:
        """Full trim vector (6,) from the unknowns."""
        if self.propulsive:
            return np.asarray(x[self.n_blade:], dtype=float)
        return np.concatenate([x[self.n_blade:], self.fixed])

    def flight(self, trim: np.ndarray) -> Any:
        lam, th0, th1c, th1s, alpha, phi = (float(v) for v in trim)
        return self.flight_factory(
            mu=float(self.params.mu), inflow=lam, theta0=th0, theta1c=th1c, theta1s=th1s,
            gravity_hub=gravity_in_hub(alpha, phi, float(self.params.gravity)),
        )

    def mean_loads(self, coefficients: np.ndarray, flight: Any) -> np.ndarray:
        """Revolution-mean blades' own hub loads on the collocation grid (6,) [N, N m].

        The grid is invariant under the blade spacing (N a multiple of Nb), so Nb times the mean
        of blade 1's root loads equals the mean of the Nb-blade sum on the same grid.
        """
        q, qd, qdd = self.blade.states(coefficients)
        loads = self.model.root_loads(self.basis.psi, q, qd, qdd, flight, None)
        return self.nb * loads.mean(axis=0)

    def trim_equations(self, loads: np.ndarray, trim: np.ndarray) -> np.ndarray:
        lam, _, _, _, alpha, phi = trim
        ct = thrust_coefficient(loads, alpha, phi, self.params)
        inflow = np.array([inflow_residual(lam, self.params.mu, alpha, ct)])
        if not self.propulsive:
            return inflow
        return np.concatenate([equilibrium_residual(loads, alpha, phi, self.params), inflow])

    def residual(self, x: np.ndarray) -> np.ndarray:
        c = x[: self.n_blade]
        trim = self.trim_vector(x)
        flight = self.flight(trim)
        r_blade = self.blade(c, flight)
        r_trim = self.trim_equations(self.mean_loads(c, flight), trim)
        return np.concatenate([r_blade, r_trim])

    def _load_jacobian(self, coefficients: np.ndarray, flight: Any) -> np.ndarray:
        """d(mean loads)/d(coefficients), (6, n_blade), by pointwise central differences."""
        psi = self.basis.psi
        states = list(self.blade.states(coefficients))
        n_dof = self.blade.n_dof
        n_pts = psi.size
        out = np.zeros((6, n_dof, self.basis.n_coefficients))
        h = _LOAD_FD_STEP
        for which in range(3):
            for a in range(n_dof):
                plus = [s.copy() for s in states]
                minus = [s.copy() for s in states]
                plus[which][:, a] += h
                minus[which][:, a] -= h
                dl = (self.model.root_loads(psi, *plus, flight, None)
                      - self.model.root_loads(psi, *minus, flight, None)) / (2.0 * h)
                out[:, a, :] += (self.nb / n_pts) * dl.T @ self._e[which]
        return out.reshape(6, -1)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        c = x[: self.n_blade]
        trim = self.trim_vector(x)
        flight = self.flight(trim)
        loads = self.mean_loads(c, flight)
        jac = np.zeros((self.size, self.size))
        nbl = self.n_blade
        jac[:nbl, :nbl] = self.blade.jacobian(c, flight)
        # trim rows through the mean loads: chain rule with d(eqs)/d(loads) by differences
        d_eq_d_loads = np.empty((self.n_trim, 6))
        for k in range(6):
            step = max(1.0, abs(loads[k])) * 1e-6
            lp, lm = loads.copy(), loads.copy()
            lp[k] += step
            lm[k] -= step
            d_eq_d_loads[:, k] = (self.trim_equations(lp, trim)
                                  - self.trim_equations(lm, trim)) / (2.0 * step)
        jac[nbl:, :nbl] = d_eq_d_loads @ self._load_jacobian(c, flight)
        # trim-variable columns of the whole residual
        h = _TRIM_FD_STEP
        for k in range(self.n_trim):
            xp, xm = x.copy(), x.copy()
            xp[nbl + k] += h
            xm[nbl + k] -= h
            jac[:, nbl + k] = (self.residual(xp) - self.residual(xm)) / (2.0 * h)
        return jac


def _check_model(model: Any, params: Any) -> None:
    m_params = getattr(model, "params", None)
    if m_params is not None and int(m_params.Nb) != int(params.Nb):
        raise TrimInputError(
            f"model.params.Nb = {m_params.Nb} differs from params.Nb = {params.Nb}: "
            "build the model from the same parameters"
        )


def solve_trim(
    model: Any,
    params: Any,
    flight_factory: Callable[..., Any],
    *,
    initial: TrimResult | None = None,
    tol: float = 1e-9,
    max_evaluations: int = 100,
    n_harmonics: int | None = None,
    n_points: int | None = None,
) -> TrimResult:
    """Coupled harmonic balance and (propulsive or fixed-control) trim; see the module docstring.

    Parameters
    ----------
    model : BladeModel
        Blade equations and root loads (contract: ``n_dof``, ``mass_matrix``, ``residual``,
        ``root_loads``, ``params.Nb``).
    params : RotorParameters
        Flight and trim data (``mu``, ``CW``, ``f_nd``, ``h_nd``, ``trim`` and fixed controls).
    flight_factory : callable
        Keyword constructor of the flight condition (``FlightCondition``).
    initial : TrimResult, optional
        Starting point (e.g. the neighbouring advance ratio); else :func:`initial_trim_estimate`
        and a zero blade response.
    tol : float
        Required Euclidean norm of the scaled residual [-], in (0, 1e-3].
    max_evaluations : int
        Limit on residual evaluations (MINPACK ``maxfev``) [-], >= 1.
    n_harmonics, n_points : int, optional
        Harmonics (default ``params.n_harmonics``) and collocation points (default
        :func:`.harmonic_balance.collocation_count`).

    Returns
    -------
    TrimResult

    Raises
    ------
    TrimError
        If the residual norm is not below ``tol`` when the solver stops (no numbers returned).
    TrimInputError
        On inconsistent input.
    """
    t_start = time.perf_counter()
    _check_model(model, params)
    if not (isinstance(tol, float | int) and 0.0 < tol <= 1e-3):
        raise TrimInputError(f"tol = {tol!r} is outside the valid range (0, 1e-3]")
    if isinstance(max_evaluations, bool) or not isinstance(max_evaluations, int) \
            or max_evaluations < 1:
        raise TrimInputError(f"max_evaluations = {max_evaluations!r} is outside the valid range "
                             "1..inf")
    propulsive = bool(params.trim)
    weight, w_b = _weights(params)
    if propulsive and not weight > w_b:
        raise TrimInputError(
            f"weight W = CW rho_air pi R^2 (Omega R)^2 = {weight:.6g} N must exceed the blades' "
            f"weight {w_b:.6g} N for a propulsive trim (valid range: W > W_b, rho_air > 0)")
    nh = int(params.n_harmonics if n_harmonics is None else n_harmonics)
    n_pts = collocation_count(nh, int(params.Nb)) if n_points is None else int(n_points)
    basis = FourierBasis.create(nh, n_pts)
    problem = _CoupledTrimProblem(model, params, flight_factory, basis, propulsive)

    if initial is None:
        trim0 = initial_trim_estimate(params)
        if not propulsive:
            trim0[1:5] = problem.fixed[:4]
            trim0[5] = 0.0
            trim0[0] = momentum_inflow(params.mu, params.alphaR, params.CW)
        c0 = np.zeros(problem.n_blade)
    else:
        trim0 = initial.trim_vector
        c0 = initial.periodic.with_harmonics(nh).coefficients.ravel()
    x0 = np.concatenate([c0, trim0 if propulsive else trim0[:1]])

    counter = {"n": 0}
    last = {"r": np.full(problem.size, np.nan)}
    what = "propulsive trim" if propulsive else "fixed-control solution"
    where = f"at mu = {params.mu:g}, Nb = {params.Nb}"

    def guarded(func: Callable[[np.ndarray], np.ndarray], x: np.ndarray) -> np.ndarray:
        # A trial point outside the model's valid ranges (e.g. a collective beyond 0.6 rad)
        # ends the solve as a failed trim, reporting the last residual.
        try:
            out = func(x)
        except ValueError as exc:
            raise TrimError(f"{what} {where} left the valid range of the model ({exc})",
                            last["r"]) from exc
        if not np.all(np.isfinite(out)):
            raise TrimError(f"{what} {where}: non-finite residual or Jacobian", last["r"])
        return out

    def residual(x: np.ndarray) -> np.ndarray:
        counter["n"] += 1
        r = guarded(problem.residual, x)
        last["r"] = r
        return r

    x, res = solve_nonlinear(residual, lambda x: guarded(problem.jacobian, x), x0,
                             max_evaluations)
    norm = float(np.linalg.norm(res))
    if not norm < tol:
        raise TrimError(f"{what} {where} did not converge to tol = {tol:g} within "
                        f"max_evaluations = {max_evaluations}", res)

    trim = problem.trim_vector(x)
    flight = problem.flight(trim)
    periodic = PeriodicSolution(
        x[: problem.n_blade].reshape(problem.blade.n_dof, -1), residual_norm=norm, n_points=n_pts
    )
    mean = problem.mean_loads(x[: problem.n_blade], flight)
    nb = int(params.Nb)
    n_fine = nb * -(-(8 * nh + 16) // nb)
    _, history = hub_load_history(model, flight, periodic, n_fine)
    coef = fourier_coefficients(history, min(3 * nb, (n_fine - 1) // 2))
    amp = harmonic_amplitudes(coef)
    lam, th0, th1c, th1s, alpha, phi = (float(v) for v in trim)
    return TrimResult(
        theta0=th0, theta1c=th1c, theta1s=th1s, alphaR=alpha, phiS=phi, inflow=lam,
        flight=flight, periodic=periodic, mean_hub_loads=mean, nbrev_hub_loads=amp[nb],
        residual_norm=norm, converged=True,
        nbrev_cos=coef[2 * nb - 1].copy(), nbrev_sin=coef[2 * nb].copy(),
        hub_load_coefficients=coef,
        thrust_coefficient=thrust_coefficient(mean, alpha, phi, params),
        propulsive=propulsive, n_blades=nb, n_harmonics=nh, n_points=n_pts,
        evaluations=counter["n"],
        wall_time_s=time.perf_counter() - t_start,
    )


def trim_rotor(
    params: Any,
    model: Any | None = None,
    *,
    initial: TrimResult | None = None,
    tol: float = 1e-9,
    max_evaluations: int = 100,
    n_harmonics: int | None = None,
    n_points: int | None = None,
) -> TrimResult:
    """Propulsive trim (``params.trim``) or fixed-control periodic solution of the rotor.

    Parameters
    ----------
    params : RotorParameters
        Rotor, flight and trim parameters.
    model : BladeModel, optional
        Built from ``params`` if omitted.
    initial, tol, max_evaluations, n_harmonics, n_points
        As :func:`solve_trim`.

    Returns
    -------
    TrimResult

    Raises
    ------
    TrimError
        The solution did not converge (carries the residual).
    """
    from .blade_model import BladeModel, FlightCondition

    if model is None:
        model = BladeModel(params)
    return solve_trim(model, params, FlightCondition, initial=initial, tol=tol,
                      max_evaluations=max_evaluations, n_harmonics=n_harmonics,
                      n_points=n_points)
