"""Coupled rotor / flexible-fuselage harmonic balance: options, solve and result.

:func:`solve_coupled` builds (or takes) a :class:`.case.ReferenceCase`, sets up
:class:`.coupled_problem.CoupledProblem` and solves all its equations simultaneously with
``scipy.optimize.root`` (Powell hybrid, MINPACK ``hybrj``) and the problem's Jacobian.  See
docs/reference_hb.md for the formulation, defaults and the measured convergence.

Trim modes (``CoupledOptions.trim``):

* ``"coupled"`` (default): the propulsive trim equations are imposed on the mean hub loads of
  the coupled solution, and the fuselage's trim balance cancels exactly those (zero mean
  fuselage response): the paper's single-pass solution;
* ``"fixed"``: the controls, attitude and inflow are held at the isolated-rotor trim (what the
  Rotor FMU does after its trim at initialisation), the fuselage's trim balance cancels the
  isolated trim's mean loads, and the suspension takes the difference as a static deflection:
  the co-simulation's set-up.  ``CoupledOptions.fixed_trim`` holds another trim vector instead
  (e.g. the controls a re-trimmed co-simulation flies with, docs/verify_imp.md section 10);
  the fuselage's balance stays the isolated trim's.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from fmus.fuselage.state_space import STATIONS
from fmus.rotor import FlightCondition
from fmus.rotor.harmonic_balance import (
    ConvergenceError,
    PeriodicSolution,
    collocation_count,
    solve_nonlinear,
)

from .case import ReferenceCase, build_case
from .continuation import SteadyStateFoldError, continue_static_compliance
from .coupled_problem import ACTUATOR_INPUTS, LEG_FORCES, CoupledProblem
from .fuselage_harmonics import FuselageHarmonics

__all__ = ["ControlSpec", "CoupledOptions", "CoupledSolution", "ReferenceInputError",
           "SteadyStateFoldError", "build_case", "default_collocation", "make_problem",
           "solve_coupled"]

G_STANDARD = 9.80665  # [m/s^2]
LOAD_KEYS = ("Fx_N", "Fy_N", "Fz_N", "Mx_Nm", "My_Nm", "Mz_Nm")
TRIM_KEYS = ("lambda", "theta0_deg", "theta1c_deg", "theta1s_deg", "alphaR_deg", "phiS_deg")


class ReferenceInputError(ValueError):
    """Bad input to the reference solution (message names the parameter and its range)."""


@dataclass(frozen=True, eq=False)
class ControlSpec:
    """Regulated channels of the controlled case (the IMP's steady state).

    Parameters
    ----------
    regulated : {"leg_forces", "sensors"}
        ``"leg_forces"``: the Nb/rev leg forces ``act.f1..4`` vanish (square, the paper);
        ``"sensors"``: ``G_d^H W Y + R U = 0`` with ``Y`` the coupled Nb/rev phasors of
        ``sensors``.
    sensors : tuple of str, optional
        Fuselage outputs for ``"sensors"`` (at least four).
    W : array, optional
        (p, p) sensor weight (default identity).
    R : array, optional
        (4, 4) control weight [unit of G^H W G]; default ``1e-3 trace(G_d^H W G_d)/4 I`` for
        ``"sensors"`` (as ``fmus.controller.regulation_problem``), unused for leg forces.
        It may be complex: the steady-state condition of a sampled-data controller, written in
        the continuous-time phasors this solver uses, has a complex matrix of ``U`` (the hold,
        the loop delay and the sampling of the outputs; ``orchestrator.case.verify``).
    design_transfer : array, optional
        Complex (p, 4) design plant ``G_d(i omega_d)`` actuators -> sensors [sensor unit / N];
        default the fuselage model's own continuous transfer at Nb Omega.
    """

    regulated: str = "leg_forces"
    sensors: tuple[str, ...] | None = None
    W: np.ndarray | None = None
    R: np.ndarray | None = None
    design_transfer: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.regulated not in ("leg_forces", "sensors"):
            raise ReferenceInputError(f"regulated = {self.regulated!r} is outside the valid set "
                                 "'leg_forces', 'sensors'")
        if self.regulated == "sensors" and (self.sensors is None or len(self.sensors) < 4):
            raise ReferenceInputError("sensors must name at least 4 outputs (valid range 4..n_out) "
                                 "when regulated = 'sensors'")

    @property
    def channels(self) -> tuple[str, ...]:
        """The regulated output names."""
        return LEG_FORCES if self.regulated == "leg_forces" else tuple(self.sensors)

    def resolved(self, harmonics: FuselageHarmonics) -> ControlSpec:
        """Copy with W, R and the design transfer filled in (defaults above)."""
        p = len(self.channels)
        w = np.eye(p) if self.W is None else np.asarray(self.W, dtype=float)
        if w.shape != (p, p):
            raise ReferenceInputError(f"W has shape {w.shape}; valid ({p}, {p})")
        gd = self.design_transfer
        if gd is None:
            io = harmonics.output_index(self.channels)
            ia = [harmonics.inputs.index(n) for n in ACTUATOR_INPUTS]
            gd = harmonics.transfer[1][np.ix_(io, ia)]
        gd = np.asarray(gd, dtype=complex)
        if gd.shape != (p, 4):
            raise ReferenceInputError(f"design_transfer has shape {gd.shape}; valid ({p}, 4)")
        if self.R is None:
            r = (np.zeros((4, 4)) if self.regulated == "leg_forces" else
                 1e-3 * float(np.real(np.trace(gd.conj().T @ w @ gd))) / 4.0 * np.eye(4))
        else:
            r = np.asarray(self.R)
            r = r.astype(complex) if np.iscomplexobj(r) else r.astype(float)
            if not np.all(np.isfinite(r)):
                raise ReferenceInputError("R has non-finite entries; valid: finite numbers")
        if r.shape != (4, 4):
            raise ReferenceInputError(f"R has shape {r.shape}; valid (4, 4)")
        return ControlSpec(self.regulated, self.sensors, w, r, gd)


@dataclass(frozen=True)
class CoupledOptions:
    """Discretisation and solver options.

    Parameters
    ----------
    n_harmonics : int
        Blade harmonics N_H [-], 4..32 (default 12, the rotor's).
    n_fuselage_harmonics : int
        Multiples of Nb/rev N_f in the hub loads and fuselage response [-], 1..4 (default 2).
    n_points : int or None
        Collocation azimuths (default :func:`default_collocation`: the rotor's
        ``collocation_count``, for odd Nb at least 200).
    n_elastic_modes : int or None
        Fuselage elastic modes N_e (None: the fuselage default).
    trim : {"coupled", "fixed"}
        See the module docstring.
    fixed_trim : tuple of 6 float or None
        ``trim="fixed"`` only: the held ``(lambda, theta0, theta1c, theta1s, alphaR, phiS)``
        [-, rad]; None: the isolated-rotor trim.
    tol : float
        Required norm of the scaled residual [-].
    max_evaluations : int
        MINPACK ``maxfev`` [-].
    """

    n_harmonics: int = 12
    n_fuselage_harmonics: int = 2
    n_points: int | None = None
    n_elastic_modes: int | None = None
    trim: str = "coupled"
    tol: float = 1e-9
    max_evaluations: int = 200
    fixed_trim: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.n_harmonics, int) and 4 <= self.n_harmonics <= 32):
            raise ReferenceInputError(f"n_harmonics = {self.n_harmonics!r} is outside the valid "
                                 "range 4..32")
        if not (isinstance(self.n_fuselage_harmonics, int) and 1 <= self.n_fuselage_harmonics
                <= 4):
            raise ReferenceInputError(f"n_fuselage_harmonics = {self.n_fuselage_harmonics!r} is "
                                 "outside the valid range 1..4")
        if self.trim not in ("coupled", "fixed"):
            raise ReferenceInputError(f"trim = {self.trim!r} is outside the valid set 'coupled', "
                                 "'fixed'")
        if self.fixed_trim is not None:
            values = tuple(float(v) for v in self.fixed_trim)
            if self.trim != "fixed" or len(values) != 6 or not all(np.isfinite(values)):
                raise ReferenceInputError(
                    f"fixed_trim = {self.fixed_trim!r} is not valid: 6 finite values "
                    "(lambda, theta0, theta1c, theta1s, alphaR, phiS) with trim = 'fixed'")
            object.__setattr__(self, "fixed_trim", values)
        if not (0.0 < self.tol <= 1e-4):
            raise ReferenceInputError(f"tol = {self.tol!r} is outside the valid range (0, 1e-4]")


def _trim_dict(vec: np.ndarray) -> dict[str, float]:
    lam, *angles = (float(v) for v in vec)
    return {"lambda": lam, **{k: float(np.degrees(a)) for k, a in zip(TRIM_KEYS[1:], angles,
                                                                      strict=True)}}


@dataclass(frozen=True, eq=False)
class CoupledSolution:
    """Periodic coupled solution at one advance ratio and phase (baseline or controlled).

    Attributes
    ----------
    mu : float
        Advance ratio [-].
    phase : str
        ``"baseline"`` (actuators off) or ``"controlled"``.
    options : CoupledOptions
    control : ControlSpec or None
        Resolved regulated channels (None for the baseline).
    trim_vector : np.ndarray
        (6,) ``(lambda, theta0, theta1c, theta1s, alphaR, phiS)`` of the solution [-, rad].
    isolated_trim_vector : np.ndarray
        (6,) the isolated-rotor trim (hub fixed) [-, rad].
    periodic : PeriodicSolution
        Blade-1 modal response.
    hub_load_coefficients : np.ndarray
        (2N_f+1, 6) hub loads passed to the fuselage (``F_blades + M_a a_hub``, ``M_a`` the
        case's interface mass) as ``[c0, a1, b1, ...]`` of Nb/rev [N, N m].
    blade_load_coefficients : np.ndarray
        (2N_f+1, 6) the blades' own hub loads (before the interface-mass term) [N, N m].
    actuator_phasors : np.ndarray
        Complex (4,) actuator forces at Nb/rev, ``a - i b`` [N].
    output_names : tuple of str
        Fuselage outputs.
    output_mean : np.ndarray
        (n_out,) mean fuselage response (static deflection; zero in the coupled trim) [SI].
    output_phasors : np.ndarray
        Complex (N_f, n_out) fuselage outputs at k Nb/rev [SI].
    tip_psi : np.ndarray
        (P,) azimuths of blade 1 over one revolution [rad].
    tip_response : np.ndarray
        (P, 3) blade-1 tip flap w/R [-], lag v/R [-], elastic twist [rad].
    residual_norm : float
        Norm of the scaled residual at the solution [-].
    evaluations : int
        Residual evaluations [-].
    solve_time_s : float
        Wall time of the coupled solve (not counting the case build) [s].
    unknowns : np.ndarray
        The solver's unknown vector (for warm starts).
    nb_omega : float
        Blade-passage circular frequency ``Nb Omega`` [rad/s].
    contract_load_coefficients : np.ndarray or None
        (2N_f+1, 6) the contract hub loads ``F_blades + M_r a_hub`` with the blades' rigid-body
        mass (the Rotor FMU's ``loads.*``; independent of the interface mass) [N, N m]; None:
        ``hub_load_coefficients``.
    continuation_steps : int
        Steps of the static-compliance continuation (:mod:`.continuation`) the fixed-trim
        solve needed after the direct solve stalled; 0: none [-].
    """

    mu: float
    phase: str
    options: CoupledOptions
    control: ControlSpec | None
    trim_vector: np.ndarray
    isolated_trim_vector: np.ndarray
    periodic: PeriodicSolution
    hub_load_coefficients: np.ndarray
    blade_load_coefficients: np.ndarray
    actuator_phasors: np.ndarray
    output_names: tuple[str, ...]
    output_mean: np.ndarray
    output_phasors: np.ndarray
    tip_psi: np.ndarray
    tip_response: np.ndarray
    residual_norm: float
    evaluations: int
    solve_time_s: float
    unknowns: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    nb_omega: float = 0.0
    contract_load_coefficients: np.ndarray | None = field(repr=False, default=None)
    continuation_steps: int = 0

    # ---------------------------------------------------------------- accessors
    def output_phasor(self, name: str, harmonic: int = 1) -> complex:
        """Phasor of fuselage output ``name`` at ``harmonic`` x Nb/rev [SI]."""
        if name not in self.output_names:
            raise ReferenceInputError(
                f"unknown output {name!r}; valid: {', '.join(self.output_names)}")
        return complex(self.output_phasors[harmonic - 1, self.output_names.index(name)])

    def output_amplitude(self, name: str, harmonic: int = 1) -> float:
        """Amplitude of fuselage output ``name`` at ``harmonic`` x Nb/rev [SI]."""
        return abs(self.output_phasor(name, harmonic))

    @property
    def hub_loads_nbrev(self) -> np.ndarray:
        """(6,) Nb/rev amplitudes of the contract hub loads ``F_blades + M_r a_hub`` [N, N m]
        (the summary's ``hub_loads_nbrev``; independent of the interface-mass split)."""
        c = (self.hub_load_coefficients if self.contract_load_coefficients is None
             else self.contract_load_coefficients)
        return np.hypot(c[1], c[2])

    @property
    def trim(self) -> dict[str, float]:
        """Trim of the solution (summary.json names) [-, deg]."""
        return _trim_dict(self.trim_vector)

    @property
    def isolated_trim(self) -> dict[str, float]:
        """Isolated-rotor trim (summary.json names) [-, deg]."""
        return _trim_dict(self.isolated_trim_vector)

    def summary_block(self) -> dict:
        """The phase block of the co-simulation's summary.json schema (DESIGN.md section 6)."""
        g = G_STANDARD
        accel = {s: {a: self.output_amplitude(f"{s}.a{a}") / g for a in "xyz"}
                 for s in STATIONS}
        force = np.abs(self.actuator_phasors)
        stroke = np.array([self.output_amplitude(f"act.d{i}") for i in range(1, 5)])
        nb_omega = float(self.nb_omega)
        vel = 1j * nb_omega * np.array([self.output_phasor(f"act.d{i}") for i in range(1, 5)])
        power_mean = 0.5 * np.real(self.actuator_phasors * np.conj(vel))
        tip = self.tip_response
        return {
            "hub_loads_nbrev": dict(zip(LOAD_KEYS, map(float, self.hub_loads_nbrev),
                                        strict=True)),
            "accel_nbrev_g": accel,
            "actuators": {
                "force_N": [float(v) for v in force],
                "stroke_m": [float(v) for v in stroke],
                "leg_force_N": [self.output_amplitude(f"act.f{i}") for i in range(1, 5)],
                "power_W": [float(v) for v in force * nb_omega * stroke],
                "power_mean_W": [float(v) for v in power_mean],
                "power_total_W": float(np.sum(force * nb_omega * stroke)),
            },
            "tip": {
                name: {"mean": float(tip[:, k].mean()), "peak_to_peak": float(np.ptp(tip[:, k]))}
                for k, name in enumerate(("w_over_R", "v_over_R", "phi_rad"))
            },
        }

    def amplitudes(self) -> dict[str, float]:
        """Flat dict of the named Nb/rev amplitudes of :meth:`summary_block`.

        Keys ``hub_loads_nbrev.Fx_N`` ... ``accel_nbrev_g.<station>.<x|y|z>``,
        ``actuators.force_N.<1..4>``, ``actuators.stroke_m.<1..4>``,
        ``actuators.leg_force_N.<1..4>``.
        """
        block = self.summary_block()
        out = {f"hub_loads_nbrev.{k}": v for k, v in block["hub_loads_nbrev"].items()}
        for s, axes in block["accel_nbrev_g"].items():
            out.update({f"accel_nbrev_g.{s}.{a}": v for a, v in axes.items()})
        for key in ("force_N", "stroke_m", "leg_force_N"):
            out.update({f"actuators.{key}.{i + 1}": v
                        for i, v in enumerate(block["actuators"][key])})
        return out


def _check_mu(mu: float) -> float:
    try:
        m = float(mu)
    except (TypeError, ValueError):
        raise ReferenceInputError(
            f"mu = {mu!r} is not a number; valid range [0.05, 0.45]") from None
    if not 0.05 <= m <= 0.45:
        raise ReferenceInputError(f"mu = {mu!r} is outside the valid range [0.05, 0.45]")
    return m


def solve_coupled(mu: float | None = None, *, case: ReferenceCase | None = None,
                  control: ControlSpec | None = None, options: CoupledOptions | None = None,
                  n_blades: int = 4, initial: CoupledSolution | None = None) -> CoupledSolution:
    """Coupled harmonic-balance solution (baseline, or controlled with ``control``).

    Parameters
    ----------
    mu : float, optional
        Advance ratio [-], 0.05..0.45 (required unless ``case`` is given).
    case : ReferenceCase, optional
        Pre-built case (:func:`.case.build_case`), e.g. shared by the baseline and controlled
        solves; its ``n_elastic_modes`` then rules.
    control : ControlSpec, optional
        None: actuators off (baseline).
    options : CoupledOptions, optional
    n_blades : int
        Nb when the case is built here.
    initial : CoupledSolution, optional
        Warm start (same options); else the isolated-rotor trim.

    Raises
    ------
    SteadyStateFoldError
        (a ``ConvergenceError``) fixed trim only: the solution branch followed from no static
        deflection of the suspension folds before the full deflection: no steady state.
    ConvergenceError
        The residual norm is not below ``options.tol`` (no numbers returned).
    """
    opt = options or CoupledOptions()
    if case is None:
        if mu is None:
            raise ReferenceInputError("mu or case must be given (valid mu range [0.05, 0.45])")
        case = build_case(_check_mu(mu), n_blades, opt.n_harmonics, opt.n_elastic_modes)
    t0 = time.perf_counter()
    params, model, iso = case.params, case.model, case.isolated
    prob = make_problem(case, opt, control)
    harm, spec, nh, n_pts = prob.harm, prob.control, opt.n_harmonics, prob.basis.psi.size
    fixed = prob.fixed_trim

    if initial is not None and initial.unknowns is not None and initial.options == opt \
            and initial.unknowns.size == prob.size:
        x0 = initial.unknowns.copy()
    else:
        if initial is not None:
            c0 = initial.periodic.with_harmonics(nh).coefficients
            trim0 = initial.trim_vector
            f0 = initial.hub_load_coefficients
            u0 = np.stack([initial.actuator_phasors.real, -initial.actuator_phasors.imag])
        else:
            c0 = iso.periodic.with_harmonics(nh).coefficients
            trim0 = iso.trim_vector
            coef = iso.hub_load_coefficients
            f0 = np.zeros((2 * opt.n_fuselage_harmonics + 1, 6))
            f0[0] = iso.mean_hub_loads
            for k in range(1, opt.n_fuselage_harmonics + 1):
                if 2 * k * params.Nb < coef.shape[0]:
                    f0[2 * k - 1:2 * k + 1] = coef[2 * k * params.Nb - 1:2 * k * params.Nb + 1]
            u0 = np.zeros((2, 4))
        if spec is not None and not np.any(u0):
            u0 = _linear_control_estimate(prob, f0)
        x0 = prob.pack(c0, trim0, f0, u0)
    counter = {"n": 0}

    def residual(x):
        counter["n"] += 1
        return prob.residual(x)

    x, res = solve_nonlinear(residual, prob.jacobian, x0, opt.max_evaluations)
    norm = float(np.linalg.norm(res))
    steps = 0
    if not norm < opt.tol and fixed is not None:
        # near the static divergence of the held-control suspension (docs/reference_hb.md,
        # "Existence at mu = 0.4"): follow the branch from no static deflection; raises
        # SteadyStateFoldError when it folds before the full compliance
        try:
            cont = continue_static_compliance(prob, x0, opt.tol)
        except SteadyStateFoldError as exc:
            reason = str(exc).rsplit(" (residual norm", 1)[0]  # the new error adds it again
            raise SteadyStateFoldError(f"coupled harmonic balance at mu = {params.mu:g}: "
                                       f"{reason}", exc.residual, exc.fold_scale,
                                       exc.branch) from None
        x, steps = cont.x, cont.steps
        res = residual(x)
        norm = float(np.linalg.norm(res))
    if not norm < opt.tol:
        raise ConvergenceError(f"coupled harmonic balance at mu = {params.mu:g} did not converge"
                               f" to tol = {opt.tol:g}", res)
    ev = prob.evaluate(x)
    c, trim, f, u = prob.unpack(x)
    periodic = PeriodicSolution(c.reshape(prob.n_dof, -1), residual_norm=norm, n_points=n_pts)
    accel = prob.p_nb @ ev["hub"][:, 12:18]
    blade_loads = f - accel @ prob.mass_r.T
    tip_psi = 2.0 * np.pi * np.arange(360) / 360
    q, _, _ = periodic.evaluate(tip_psi)
    sol = CoupledSolution(
        mu=float(params.mu), phase="baseline" if spec is None else "controlled", options=opt,
        control=spec, trim_vector=np.asarray(trim, dtype=float).copy(),
        isolated_trim_vector=iso.trim_vector, periodic=periodic, hub_load_coefficients=f,
        blade_load_coefficients=blade_loads, actuator_phasors=u[0] - 1j * u[1],
        output_names=harm.outputs, output_mean=ev["mean"], output_phasors=ev["phasors"],
        tip_psi=tip_psi, tip_response=model.tip_response(q), residual_norm=norm,
        evaluations=counter["n"], solve_time_s=time.perf_counter() - t0, unknowns=x,
        nb_omega=params.Nb * params.Omega,
        contract_load_coefficients=blade_loads + accel @ np.asarray(model.interface_mass).T,
        continuation_steps=steps,
    )
    return sol


#: fewest collocation azimuths for an odd blade number (reverse-flow quadrature, below) [-]
ODD_NB_MIN_POINTS = 200


def default_collocation(n_harmonics: int, n_blades: int) -> int:
    """Default collocation azimuths per revolution of the coupled harmonic balance [-].

    The rotor's ``collocation_count`` (smallest multiple of Nb >= 4 N_H + 8); for an odd Nb
    at least :data:`ODD_NB_MIN_POINTS`, as an odd multiple of Nb.  Why: the blade loads have
    a kink in azimuth where the reverse-flow region appears and leaves at the root (the lift-type
    terms are cut there), so their harmonics decay as n^-2 and the collocation sums alias them
    onto Nb/rev with an error falling as N^-2, independent of N_H.  For Nb = 4 it is < 2e-4 of
    the significant Nb/rev amplitudes at 56 points; for Nb = 5 it is 2.6e-2 at 60 points
    (mu = 0.1), 5.5e-4 at 205, and even multiples of 5 are 2-4 times worse than the odd
    neighbours (docs/reference_hb.md, "Collocation count and the reverse-flow kink").

    Parameters
    ----------
    n_harmonics : int
        Blade harmonics N_H [-].
    n_blades : int
        Nb [-].
    """
    n = collocation_count(n_harmonics, n_blades)
    nb = int(n_blades)
    if nb % 2:
        n = max(n, nb * -(-ODD_NB_MIN_POINTS // nb))
        if (n // nb) % 2 == 0:
            n += nb
    return int(n)


def make_problem(case: ReferenceCase, options: CoupledOptions,
                 control: ControlSpec | None = None) -> CoupledProblem:
    """The coupled algebraic system of ``case`` with ``options`` and ``control``.

    Parameters
    ----------
    case : ReferenceCase
    options : CoupledOptions
    control : ControlSpec, optional
        Resolved here against the fuselage harmonics (None: baseline).
    """
    params = case.params
    harm = FuselageHarmonics(case.fuselage.state_space, params.Nb, params.Omega,
                             options.n_fuselage_harmonics)
    spec = None if control is None else control.resolved(harm)
    n_pts = options.n_points or default_collocation(options.n_harmonics, params.Nb)
    while n_pts <= 2 * options.n_fuselage_harmonics * params.Nb:
        n_pts += params.Nb
    fixed = None
    if options.trim == "fixed":
        fixed = (case.isolated.trim_vector if options.fixed_trim is None
                 else np.array(options.fixed_trim, dtype=float))
    return CoupledProblem(case.model, params, FlightCondition, harm, options.n_harmonics,
                          n_pts, fixed, spec, interface_mass=case.interface_mass)


def _linear_control_estimate(prob: CoupledProblem, f0: np.ndarray) -> np.ndarray:
    """Actuator amplitudes that meet the control condition for the hub loads ``f0`` held."""
    spec = prob.control
    g = prob.harm.transfer[1][prob.i_reg]
    g_f = g[:, prob.i_loads] @ (f0[1] - 1j * f0[2])
    g_a = g[:, prob.i_act]
    if spec.regulated == "leg_forces":
        u = -np.linalg.solve(spec.W @ g_a, spec.W @ g_f)
    else:
        gd = spec.design_transfer
        u = -np.linalg.solve(gd.conj().T @ spec.W @ g_a + spec.R, gd.conj().T @ spec.W @ g_f)
    return np.stack([u.real, -u.imag])
