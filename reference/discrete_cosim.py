"""Core-level co-simulation of the helicopter case and the stability of its DISCRETE map.

What the master does with the three FMUs, done with their cores (the FMUs' ``doStep`` equals the
cores bit for bit, docs/fmu_rotor.md, docs/fmu_fuselage.md):

* Rotor: :class:`fmus.rotor.time_domain.RotorSimulator` started on the isolated-rotor trim at
  ``psi = 0`` (as ``Rotor.fmu`` initialises), hub kinematics held over a step, output at the
  step end ``F_blades + M a_hub`` with ``M`` the rigid ``M_r`` (``split="rigid"``, the case
  today) or the instantaneous ``M_inst`` (``split="instantaneous"``);
* Fuselage: :class:`fmus.fuselage.simulator.FuselageSimulator` (first-order hold with equal end
  values, as ``Fuselage.fmu``), model from :func:`fmus.fuselage.fmu_adapter.model_options` with
  the Rotor's trim loads and interface mass bound (the hub node carries ``M``, the mass budget
  the full rotor mass);
* Controller (optional): a controller core (e.g. ``ImpController``) reading the sensors at
  ``t_k`` and applied over ``[t_k+1, t_k+2)`` (Jacobi, ``MasterOptions.explicit`` semantics,
  one step of delay: the design's and :func:`reference.floquet.floquet_analysis`'s).

Coupling at a fixed step ``h`` (``algorithm``): ``"jacobi"`` (both from the outputs at ``t_k``),
``"gauss-seidel"`` (Rotor first, the SSD order; or Fuselage first) or ``"iterative"`` (the
interface converged every step with step-end hold, the master's iterative scheme; solved here
by Newton with the exact fuselage feed-through and a finite-difference rotor Jacobian).

The discrete state after a step (everything the next step depends on) is
``s = [q (Nb n), q' (Nb n), x (fuselage), F (6 rotor outputs), y_hub (18), y_sensors, z_c, u_c]``.
Over ``T = 2 pi / Nb`` (``N/Nb`` steps) the map returns the periodic orbit up to a relabelling
of the blades, so the multipliers are the eigenvalues of ``P^T dPhi_T/ds`` (central finite
differences about the discrete periodic orbit, found by Newton), as in
:mod:`reference.floquet` for the continuous system.  Exponents ``s = ln(lambda)/T``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fmus.fuselage import fmu_adapter as fus_adapter
from fmus.fuselage.model import build_reference_fuselage
from fmus.fuselage.simulator import FuselageSimulator
from fmus.rotor import BladeModel, RotorParameters
from fmus.rotor.time_domain import RotorSimulator, SimulatorState
from fmus.rotor.trim import trim_rotor

from .case import ReferenceCase
from .floquet import FloquetResult, _describe

__all__ = [
    "ALGORITHMS",
    "SPLITS",
    "DiscreteCase",
    "DiscreteCosim",
    "DiscreteInputError",
    "DiscreteMode",
    "DiscreteStability",
    "build_discrete_case",
    "check_step_deg",
    "compare_with_floquet",
    "continuous_floquet",
    "describe_modes",
    "discrete_stability",
    "fit_decay_rate",
    "lag_perturbation_decay",
    "periodic_orbit",
]

SPLITS = ("rigid", "instantaneous")
ALGORITHMS = ("jacobi", "gauss-seidel", "iterative")
ORDERS = ("rotor-first", "fuselage-first")
INTERPOLATIONS = ("hold", "ramp")
HUB_ACC = slice(12, 18)


class DiscreteInputError(ValueError):
    """Bad argument to the discrete co-simulation analysis (names the parameter and range)."""


# --------------------------------------------------------------------------- the case
class _SplitModel:
    """A :class:`BladeModel` whose ``interface_mass`` is another matrix (e.g. ``M_inst``).

    The harmonic balance and the Floquet analysis add ``model.interface_mass @ a_hub`` to the
    hub loads; with this view they use the split of the co-simulation.
    """

    def __init__(self, model: BladeModel, mass: np.ndarray):
        self._model = model
        self.interface_mass = np.array(mass, dtype=float)

    def __getattr__(self, name):
        return getattr(self._model, name)


@dataclass(frozen=True, eq=False)
class DiscreteCase:
    """Rotor and fuselage of the co-simulated case, built as the FMUs build them.

    Attributes
    ----------
    mu : float
        Advance ratio [-].
    split : str
        ``"rigid"`` (hub node and add-back ``M_r``) or ``"instantaneous"`` (``M_inst``).
    params : RotorParameters
    model : BladeModel
    trim : TrimResult
        Isolated-rotor propulsive trim (the Rotor FMU's at initialisation).
    add_back_mass : np.ndarray
        (6, 6) interface mass of the split [kg, kg m, kg m^2].
    fuselage : FuselageModel
        Built from ``fmu_adapter.model_options`` with trim loads and ``imass`` bound.
    """

    mu: float
    split: str
    params: RotorParameters
    model: BladeModel
    trim: object
    add_back_mass: np.ndarray
    fuselage: object

    @property
    def state_space(self):
        """The fuselage state space (the Fuselage FMU's model)."""
        return self.fuselage.state_space

    def reference_case(self) -> ReferenceCase:
        """The same case for :mod:`reference` (harmonic balance, Floquet) with this split."""
        model = self.model if self.split == "rigid" else _SplitModel(self.model,
                                                                      self.add_back_mass)
        return ReferenceCase(self.params, model, self.trim, self.fuselage, 0.0)


def build_discrete_case(mu: float = 0.3, split: str = "rigid", n_blades: int = 4,
                        fuselage_values: dict | None = None) -> DiscreteCase:
    """Rotor trim and fuselage model as the case's FMUs build them.

    Parameters
    ----------
    mu : float
        Advance ratio [-], 0.05..0.45.
    split : {"rigid", "instantaneous"}
        Interface mass carried by the fuselage's hub node and added back by the rotor.
    n_blades : int
        Nb, 2..8.
    fuselage_values : dict, optional
        Other Fuselage FMU parameter values (e.g. ``{"modal_damping": 0.01}``).
    """
    if not (isinstance(mu, (int, float)) and 0.05 <= float(mu) <= 0.45):
        raise DiscreteInputError(f"mu = {mu!r} is outside the valid range [0.05, 0.45]")
    if split not in SPLITS:
        raise DiscreteInputError(f"split = {split!r} is not one of {', '.join(SPLITS)}")
    params = RotorParameters(mu=float(mu), Nb=int(n_blades))
    model = BladeModel(params)
    trim = trim_rotor(params, model)
    mass = (model.interface_mass if split == "rigid"
            else model.instantaneous_interface_mass)
    values = fus_adapter.default_parameter_values()
    values.update({"Nb": params.Nb, "Omega": params.Omega, "hub_mass": params.hub_mass})
    values.update(zip(fus_adapter.TRIM_NAMES, np.asarray(trim.mean_hub_loads).tolist(),
                      strict=True))
    values.update(zip(fus_adapter.IMASS_NAMES, np.asarray(mass).ravel().tolist(), strict=True))
    values.update(fuselage_values or {})
    fuselage = build_reference_fuselage(fus_adapter.model_options(values))
    return DiscreteCase(float(mu), split, params, model, trim,
                        np.array(mass, dtype=float), fuselage)


# --------------------------------------------------------------------------- the scheme
def check_step_deg(step_deg, nb: int = 4) -> float:
    """``step_deg`` as a float if it is in [0.1, 10] deg and divides ``360 / nb``; else raise
    :class:`DiscreteInputError` naming the range."""
    try:
        value = float(step_deg)
    except (TypeError, ValueError):
        value = float("nan")
    per = 360.0 / nb / value if value > 0 else float("nan")
    if not (0.1 <= value <= 10.0) or abs(per - round(per)) > 1e-9:
        raise DiscreteInputError(f"step_deg = {step_deg!r} is outside the valid range "
                                 f"[0.1, 10] deg dividing 360/Nb = {360.0 / nb:g} deg")
    return value


class DiscreteCosim:
    """The co-simulation of the case at a fixed communication step, with its cores.

    Parameters
    ----------
    case : DiscreteCase
    step_deg : float
        Communication step [deg of azimuth], must divide ``360 / Nb``; 0.1..10.
    algorithm : {"jacobi", "gauss-seidel", "iterative"}
    order : {"rotor-first", "fuselage-first"}
        Gauss-Seidel order (the case's SSD order steps the Rotor before the Fuselage).
    controller : fmus.controller.Controller, optional
        Controller core (enabled, step ``dt`` = the communication step), one step delayed.
    newton_iterations : int
        ``"iterative"``: interface corrections per step at most, 1..50 (1: one Newton
        correction, a fixed cost of two rotor steps per step).
    tol : float
        ``"iterative"``: relative interface tolerance [-].
    extrapolation : int
        ``"jacobi"`` / ``"gauss-seidel"``: 0 (inputs held at the latest output, the plain
        scheme) or 1 (the master's linear extrapolation to the step midpoint: from the last two
        samples ``1.5 y_k - 0.5 y_k-1``, or ``(y_k + y_k+1) / 2`` for an input from a unit
        already stepped), applied to the hub kinematics and the hub loads.
    input_interpolation : {"hold", "ramp"}
        ``"iterative"``: inputs held over the step (``"hold"``, FMI's default) or, as the FMUs
        with ``input_interpolation = 1`` do, linear from the previous step's value to the
        step-end value (``"ramp"``: the rotor's hub kinematics and the fuselage's hub loads;
        the actuator commands stay held); ``"ramp"`` with the explicit schemes is refused.
    hub_substeps, hub_integrate : int, bool
        Experiment on the rotor side (not what the Rotor FMU does): the rotor step split into
        ``hub_substeps`` calls (1..16), the hub kinematics held (``False``) or integrated
        from the held acceleration at each sub-step midpoint (``True``: ``x + v t + a t^2/2``,
        ``v + a t``, rotations alike).
    """

    def __init__(self, case: DiscreteCase, step_deg: float = 2.0, algorithm: str = "jacobi",
                 order: str = "rotor-first", controller=None, newton_iterations: int = 30,
                 tol: float = 1e-11, extrapolation: int = 0, hub_substeps: int = 1,
                 hub_integrate: bool = False, input_interpolation: str = "hold"):
        if algorithm not in ALGORITHMS:
            raise DiscreteInputError(f"algorithm = {algorithm!r} is not one of "
                                     f"{', '.join(ALGORITHMS)}")
        if order not in ORDERS:
            raise DiscreteInputError(f"order = {order!r} is not one of {', '.join(ORDERS)}")
        nb = int(case.params.Nb)
        step_deg = check_step_deg(step_deg, nb)
        per = 360.0 / nb / step_deg
        if not (isinstance(newton_iterations, int) and 1 <= newton_iterations <= 50):
            raise DiscreteInputError(f"newton_iterations = {newton_iterations!r} is outside the "
                                     "valid range 1..50")
        if extrapolation not in (0, 1) or (extrapolation and algorithm == "iterative"):
            raise DiscreteInputError(f"extrapolation = {extrapolation!r} is outside the valid "
                                     "set 0, 1 (1 with jacobi or gauss-seidel only)")
        self.extrapolation = int(extrapolation)
        if input_interpolation not in INTERPOLATIONS or (
                input_interpolation == "ramp" and algorithm != "iterative"):
            raise DiscreteInputError(f"input_interpolation = {input_interpolation!r} is outside "
                                     "the valid set hold, ramp (ramp with iterative only)")
        self.ramp = input_interpolation == "ramp"
        if not (isinstance(hub_substeps, int) and 1 <= hub_substeps <= 16):
            raise DiscreteInputError(f"hub_substeps = {hub_substeps!r} is outside the valid "
                                     "range 1..16")
        self.hub_substeps, self.hub_integrate = hub_substeps, bool(hub_integrate)
        self.newton_iterations, self.tol = newton_iterations, float(tol)
        #: iterative scheme: interface corrections made (total)
        self.corrections = 0
        self.case = case
        self.algorithm, self.order = algorithm, order
        self.step_deg = step_deg
        self.steps_per_period = int(round(per))
        self.omega = float(case.params.Omega)
        self.dt = math.radians(step_deg) / self.omega
        self.nb, self.nd = nb, int(case.model.n_dof)
        ss = case.state_space
        self.ss = ss
        self.fus = FuselageSimulator(ss, dt=self.dt, hold="foh")
        self.rotor = RotorSimulator.from_periodic(case.model, case.trim.flight,
                                                  case.trim.periodic, 0.0, max_step_deg=2.0,
                                                  add_back=case.split)
        self._rotor0 = self.rotor.get_state()
        outs, ins = ss.outputs, ss.inputs
        self.i_hub = np.array([outs.index(f"hub.{n}") for n in
                               ("x", "y", "z", "rx", "ry", "rz", "vx", "vy", "vz", "wx", "wy",
                                "wz", "ax", "ay", "az", "alx", "aly", "alz")])
        self.controller = controller
        if controller is not None:
            if abs(float(controller.dt) - self.dt) > 1e-9 * self.dt:
                raise DiscreteInputError(f"controller dt = {controller.dt!r} s differs from the "
                                         f"step {self.dt!r} s (valid: equal; use for_step)")
            controller.enabled = True
            self.sensors = tuple(controller.sensor_names)
            self._ctrl_ns = int(controller.get_state()["_z"].size - len(self.sensors))
        else:
            self.sensors = ()
            self._ctrl_ns = 0
        self.i_sens = np.array([outs.index(n) for n in self.sensors], dtype=int)
        self.i_act = [ins.index(f"act.u{k}") for k in range(1, 5)]
        nbq = nb * self.nd
        nx = ss.A.shape[0]
        sizes = [("q", nbq), ("qd", nbq), ("x", nx), ("F", 6), ("hub", 18),
                 ("sens", len(self.sensors)), ("zc", self._ctrl_ns),
                 ("uc", 4 if controller is not None else 0),
                 ("hub_prev", 18 * self.extrapolation), ("F_prev", 6 * self.extrapolation)]
        self.slices: dict[str, slice] = {}
        k = 0
        for name, n in sizes:
            self.slices[name] = slice(k, k + n)
            k += n
        self.n = k
        # exact fuselage feed-through of the step-end hub loads into the hub outputs at the
        # step end (iterative scheme): C Bd + D held, C B1 + D ramped (start value fixed)
        b_end = self.fus.B1 if self.ramp else self.fus.Bd
        self._d_hub_f = (ss.C[self.i_hub] @ b_end + ss.D[self.i_hub])[:, :6]
        self._rotor_jac = None
        #: iterative scheme: steps whose interface did not converge to the tolerance
        self.unconverged_steps = 0
        self.reset()

    # ------------------------------------------------------------------ state handling
    def reset(self) -> None:
        """The master's start: every FMU initialised, connectors from the initial outputs."""
        self.rotor.set_state(self._rotor0)
        ss = self.ss
        self.fus.set_state({"x": np.array(ss.x0, dtype=float), "time": 0.0})
        u_start = np.zeros(len(ss.inputs))
        u_start[:6] = fus_adapter.default_trim_loads()
        y0 = ss.C @ ss.x0 + ss.D @ u_start + ss.y_offset
        self.y = np.array(y0)
        self.F = np.array(self.rotor.hub_loads)
        self.uc = np.zeros(4)
        self.hub_prev = np.array(self.y[self.i_hub])
        self.F_prev = np.array(self.F)
        if self.controller is not None:
            self.controller.reset()
        self.time = 0.0

    def state(self) -> np.ndarray:
        """The discrete state vector ``s`` (see the module docstring)."""
        s = np.empty(self.n)
        sl = self.slices
        s[sl["q"]] = self.rotor.q.ravel()
        s[sl["qd"]] = self.rotor.qd.ravel()
        s[sl["x"]] = self.fus.state
        s[sl["F"]] = self.F
        s[sl["hub"]] = self.y[self.i_hub]
        s[sl["sens"]] = self.y[self.i_sens]
        if self.controller is not None:
            s[sl["zc"]] = self.controller.get_state()["_z"][:self._ctrl_ns]
        if self.controller is not None:
            s[sl["uc"]] = self.uc
        if self.extrapolation:
            s[sl["hub_prev"]] = self.hub_prev
            s[sl["F_prev"]] = self.F_prev
        return s

    def set_state(self, s: np.ndarray, psi: float = 0.0) -> None:
        """Put every core in state ``s`` with blade 1 at azimuth ``psi`` [rad]."""
        sl = self.slices
        nb, nd = self.nb, self.nd
        st = self.rotor.get_state()
        st = SimulatorState(st.time, float(psi), s[sl["q"]].reshape(nb, nd),
                            s[sl["qd"]].reshape(nb, nd), st.qdd, st.blade_hub_loads,
                            np.array(s[sl["F"]]),
                            np.array(s[sl["hub"]]) if self.ramp else st.hub)
        self.rotor.set_state(st)
        self.fus.set_state({"x": np.array(s[sl["x"]]), "time": self.fus.time})
        self.F = np.array(s[sl["F"]])
        y = np.zeros(len(self.ss.outputs))
        y[self.i_hub] = s[sl["hub"]]
        y[self.i_sens] = s[sl["sens"]]
        self.y = y
        if self.extrapolation:
            self.hub_prev = np.array(s[sl["hub_prev"]])
            self.F_prev = np.array(s[sl["F_prev"]])
        if self.controller is not None:
            self.uc = np.array(s[sl["uc"]])
            cs = self.controller.get_state()
            cs["_z"] = np.array(cs["_z"])
            cs["_z"][:self._ctrl_ns] = s[sl["zc"]]
            self.controller.set_state(cs)

    # ------------------------------------------------------------------ stepping
    def _fuselage(self, F: np.ndarray, act: np.ndarray) -> np.ndarray:
        u = np.empty(len(self.ss.inputs))
        u[:6] = F
        u[self.i_act] = act
        if not self.ramp:
            return np.array(self.fus.step(u, u))
        u0 = np.array(u)
        u0[:6] = self.F  # the previous step's hub loads: linear from them to F
        return np.array(self.fus.step(u0, u))

    def step(self) -> None:
        """One communication step of the chosen scheme (the master's, with the cores)."""
        hub = np.ascontiguousarray(self.y[self.i_hub])
        act = self.uc
        if self.controller is not None:
            uc_next = self.controller.step(self.y[self.i_sens], self.rotor.psi)
        else:
            uc_next = self.uc
        ex = self.extrapolation
        hub_stale = np.ascontiguousarray(1.5 * hub - 0.5 * self.hub_prev) if ex else hub
        F_stale = 1.5 * self.F - 0.5 * self.F_prev if ex else self.F
        if self.algorithm == "jacobi":
            F_next = self._rotor_step(hub_stale)
            y_next = self._fuselage(F_stale, act)
        elif self.algorithm == "gauss-seidel":
            if self.order == "rotor-first":
                F_next = self._rotor_step(hub_stale)
                y_next = self._fuselage(0.5 * (F_next + self.F) if ex else F_next, act)
            else:
                y_next = self._fuselage(F_stale, act)
                h_new = y_next[self.i_hub]
                F_next = self._rotor_step(np.ascontiguousarray(
                    0.5 * (h_new + hub) if ex else h_new))
        else:
            F_next, y_next = self._iterate(hub, act)
        if ex:
            self.hub_prev, self.F_prev = np.array(hub), np.array(self.F)
        self.F, self.y, self.uc = F_next, y_next, np.array(uc_next)
        self.time += self.dt

    def _rotor_step(self, hub: np.ndarray) -> np.ndarray:
        """The rotor over one communication step (see ``hub_substeps``)."""
        if self.hub_substeps == 1:
            return self.rotor.step(self.dt, hub)
        n, d = self.hub_substeps, self.dt / self.hub_substeps
        for i in range(n):
            hk = np.array(hub)
            if self.hub_integrate:
                t = (i + 0.5) * d
                hk[0:6] = hub[0:6] + hub[6:12] * t + 0.5 * hub[12:18] * t * t
                hk[6:12] = hub[6:12] + hub[12:18] * t
            F = self.rotor.step(d, hk)
        return F

    def _iterate(self, hub0: np.ndarray, act: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Step-end hold, interface converged: ``h = Y_hub(F(h))`` by Newton (interface
        Jacobian: the fuselage's exact feed-through times the rotor's one-step ``dF/dh``,
        computed once)."""
        tol, max_iter = self.tol, self.newton_iterations
        r0, x0, t0 = self.rotor.get_state(), np.array(self.fus.state), self.fus.time
        if self._rotor_jac is None:
            self._rotor_jac = self._rotor_hub_jacobian(r0, hub0)
            self._jac_inv = np.linalg.inv(self._d_hub_f @ self._rotor_jac - np.eye(18))
        h = np.array(hub0)
        for it in range(max_iter + 1):
            self.rotor.set_state(r0)
            F = self.rotor.step(self.dt, np.ascontiguousarray(h), ramp=self.ramp)
            self.fus.set_state({"x": x0, "time": t0})
            y = self._fuselage(F, act)
            r = y[self.i_hub] - h
            # per quantity (position, rotation, ... angular acceleration): largest component
            scale = np.repeat(np.abs(h).reshape(6, 3).max(axis=1), 3)
            if np.all(np.abs(r) <= tol * np.maximum(scale, 1e-30)):
                return F, y
            if it == max_iter:
                break
            h = h - self._jac_inv @ r
            self.corrections += 1
        if max_iter >= 30:
            self.unconverged_steps += 1
        return F, y

    def _rotor_hub_jacobian(self, r0, hub0: np.ndarray) -> np.ndarray:
        """dF/dh of one rotor step (central differences), (6, 18)."""
        J = np.zeros((6, 18))
        base = np.maximum(np.abs(hub0), 1e-6)
        for j in range(18):
            d = 1e-4 * base[j]
            out = []
            for sign in (1.0, -1.0):
                h = np.array(hub0)
                h[j] += sign * d
                self.rotor.set_state(r0)
                out.append(self.rotor.step(self.dt, h, ramp=self.ramp))
            J[:, j] = (out[0] - out[1]) / (2 * d)
        self.rotor.set_state(r0)
        return J

    def run(self, n_steps: int, record: bool = False):
        """Advance ``n_steps``; optionally return the states after each step, (n_steps, n)."""
        rec = np.empty((n_steps, self.n)) if record else None
        for k in range(n_steps):
            self.step()
            if record:
                rec[k] = self.state()
        return rec

    # ------------------------------------------------------------------ the period map
    def permutation(self) -> np.ndarray:
        """Blade relabelling ``(P s)_k = s_{k+1}`` (identity on the other states)."""
        nb, nd, nbq = self.nb, self.nd, self.nb * self.nd
        idx = np.arange(self.n)
        for blk in range(2):
            for b in range(nb):
                c = (b + 1) % nb
                idx[blk * nbq + b * nd: blk * nbq + (b + 1) * nd] = \
                    np.arange(blk * nbq + c * nd, blk * nbq + (c + 1) * nd)
        return idx

    def period_map(self, s: np.ndarray) -> np.ndarray:
        """``P^T Phi_T(s)``: one period ``2 pi / Nb`` from blade 1 at psi = 0, relabelled."""
        self.set_state(s, 0.0)
        self.run(self.steps_per_period)
        out = self.state()
        res = np.empty_like(out)
        res[self.permutation()] = out  # (P^T v)_{k+1} = v_k
        return res

    def step_jacobian(self, s: np.ndarray, psi: float = 0.0,
                      rel_step: float = 1e-6) -> np.ndarray:
        """Jacobian of ONE communication step at azimuth ``psi`` (central differences), (n, n).

        Its eigenvalues ``mu`` (per step) resolve the frequency of a mode of the scheme up to
        the Nyquist frequency ``1 / (2 h)``, which the period map folds modulo Nb/rev.
        """
        sc = self.scales(s) * rel_step
        J = np.empty((self.n, self.n))
        for j in range(self.n):
            cols = []
            for sign in (1.0, -1.0):
                v = np.array(s)
                v[j] += sign * sc[j]
                self.set_state(v, psi)
                self.step()
                cols.append(self.state())
            J[:, j] = (cols[0] - cols[1]) / (2.0 * sc[j])
        return J

    #: smallest finite-difference / residual scale per state block (a block that is zero at
    #: the start, e.g. the controller's, still gets a meaningful perturbation) [SI]
    SCALE_FLOORS = {"q": 1e-3, "qd": 1e-3, "x": 1e-4, "F": 1.0, "hub": 1e-3, "sens": 1e-2,
                    "zc": 1.0, "uc": 1.0, "hub_prev": 1e-3, "F_prev": 1.0}

    def scales(self, s: np.ndarray) -> np.ndarray:
        """Finite-difference scale per state component: the largest magnitude of its block,
        at least :attr:`SCALE_FLOORS`."""
        sc = np.empty(self.n)
        for name, sl in self.slices.items():
            if sl.stop > sl.start:
                sc[sl] = max(np.abs(s[sl]).max(), self.SCALE_FLOORS[name])
        return sc

    def period_jacobian(self, s: np.ndarray, rel_step: float = 1e-6,
                        base: np.ndarray | None = None) -> np.ndarray:
        """``d(P^T Phi_T)/ds``, (n, n): central differences, or forward differences from
        ``base = P^T Phi_T(s)`` when it is given (half the cost; for Newton's chord)."""
        sc = self.scales(s) * rel_step
        J = np.empty((self.n, self.n))
        for j in range(self.n):
            sp = np.array(s)
            sp[j] += sc[j]
            if base is not None:
                J[:, j] = (self.period_map(sp) - base) / sc[j]
                continue
            sm = np.array(s)
            sm[j] -= sc[j]
            J[:, j] = (self.period_map(sp) - self.period_map(sm)) / (2.0 * sc[j])
        return J


def periodic_orbit(cosim: DiscreteCosim, s0: np.ndarray | None = None, tol: float = 1e-10,
                   max_iter: int = 40, warm_revs: int = 0) -> tuple[np.ndarray, np.ndarray, int]:
    """Periodic orbit of the discrete map (``P^T Phi_T(s) = s``) by a chord Newton method.

    The period Jacobian (forward differences) is computed at the start and reused (the map is
    nearly linear: the fuselage is linear, the blades mildly nonlinear), recomputed when an
    iteration reduces the residual by less than half; steps are halved until the residual
    decreases.  At the orbit it is computed once more by central differences: that is the
    monodromy.

    Parameters
    ----------
    cosim : DiscreteCosim
    s0 : np.ndarray, optional
        Start (default: the master's initial state after ``warm_revs`` revolutions).
    tol : float
        Relative residual (per block scale) [-].
    max_iter : int
        Period-map evaluations of the chord iteration at most.

    Returns
    -------
    (s, J, iterations)
        The orbit's state at psi = 0, the period Jacobian there (the monodromy), the number of
        chord iterations.
    """
    if s0 is None:
        cosim.reset()
        cosim.run(warm_revs * cosim.steps_per_period * cosim.nb)
        s0 = cosim.state()
    eye = np.eye(cosim.n)

    def residual(x: np.ndarray) -> tuple[np.ndarray, float]:
        try:
            r = cosim.period_map(x) - x
        except ValueError:  # the rotor refuses non-finite hub kinematics: a step too far
            return x, math.inf
        err = float(np.max(np.abs(r) / cosim.scales(x)))
        return r, (err if math.isfinite(err) else math.inf)

    s = np.array(s0)
    r, err = residual(s)
    inv = np.linalg.inv(cosim.period_jacobian(s, base=r + s) - eye)
    fresh = True
    for it in range(1, max_iter + 1):
        if err < tol:
            return s, cosim.period_jacobian(s), it
        ds = -(inv @ r)
        lam, accepted = 1.0, False
        for _ in range(8):  # backtracking: the residual must decrease
            s_try = s + lam * ds
            r_try, err_try = residual(s_try)
            if err_try < err:
                accepted = True
                break
            lam *= 0.5
        if not accepted:
            if fresh:
                break
            inv = np.linalg.inv(cosim.period_jacobian(s, base=r + s) - eye)
            fresh = True
            continue
        stalled = err_try > 0.5 * err
        s, r, err = s_try, r_try, err_try
        fresh = False
        if stalled:  # chord stalls: refresh the Jacobian (forward differences)
            inv = np.linalg.inv(cosim.period_jacobian(s, base=r + s) - eye)
            fresh = True
    raise RuntimeError(f"periodic orbit not found in {max_iter} iterations: residual "
                       f"{err:.3g} (tolerance {tol:g})")


# --------------------------------------------------------------------------- analysis
@dataclass(frozen=True)
class DiscreteMode:
    """One multiplier of the discrete co-simulation map over ``2 pi / Nb``.

    Attributes
    ----------
    multiplier : complex
    exponent_per_rev : complex
        ``ln(lambda) / (2 pi / Nb)`` [per rad of psi] (imaginary part the principal value).
    decay_rate_per_s : float
        ``-Re(s) Omega`` [1/s], > 0 decaying.
    frequency_per_rev, frequency_hz : float
        Non-rotating frequency modulo Nb/rev [1/rev], [Hz].
    label, blade_dof : str
        As :class:`reference.floquet.FloquetMode`.
    blade_phase : int
    blade_fraction : float
    hub_dof : str
        Dominant hub acceleration in the connector part (``ax`` .. ``alz``, weighted by the
        interface mass diagonal).
    connector_share : float
        Share of the connector values (hub loads, hub kinematics) in the eigenvector, each
        normalised by its orbit scale [-]: near 1 for a mode of the coupling scheme itself.
    """

    multiplier: complex
    exponent_per_rev: complex
    decay_rate_per_s: float
    frequency_per_rev: float
    frequency_hz: float
    label: str
    blade_dof: str
    blade_phase: int
    blade_fraction: float
    hub_dof: str
    connector_share: float


@dataclass(frozen=True, eq=False)
class DiscreteStability:
    """Stability of the discrete co-simulation map.

    Attributes
    ----------
    mu, split, algorithm, step_deg, controller
        The configuration.
    modes : tuple of DiscreteMode
        One per complex pair (Im s >= 0) and every real multiplier, sorted by decay rate.
    orbit : np.ndarray
        Discrete periodic orbit at psi = 0.
    monodromy : np.ndarray
    newton_iterations : int
    """

    mu: float
    split: str
    algorithm: str
    step_deg: float
    controller: str
    modes: tuple
    orbit: np.ndarray
    monodromy: np.ndarray
    newton_iterations: int
    extra: dict = field(default_factory=dict)

    @property
    def unstable(self) -> tuple:
        """Modes with a multiplier outside the unit circle."""
        return tuple(m for m in self.modes if abs(m.multiplier) > 1.0)

    def least_damped(self):
        """The mode of smallest decay rate."""
        return self.modes[0]

    def regressive_lag(self):
        """Lag-dominated cyclic mode of lowest non-rotating frequency (as Floquet's; lightly
        damped or growing: |decay| < 50 1/s, not a mode of the coupling)."""
        cands = [m for m in self.modes if m.blade_dof == "v1" and m.blade_phase not in (-1, 0)
                 and m.frequency_per_rev < 0.6 and m.blade_fraction > 0.2
                 and m.connector_share < 0.5 and abs(m.decay_rate_per_s) < 50.0]
        if not cands:
            raise RuntimeError("no regressive lag mode identified")
        return min(cands, key=lambda m: m.frequency_per_rev)


def describe_modes(cosim: DiscreteCosim, orbit: np.ndarray, J: np.ndarray) -> tuple:
    """Multipliers, exponents and make-up of the eigenvectors of the period Jacobian."""
    lam, vec = np.linalg.eig(J)
    case = cosim.case
    period = 2.0 * np.pi / cosim.nb
    nx = cosim.ss.A.shape[0]
    sl = cosim.slices
    sc = cosim.scales(orbit)
    wm = np.diag(case.model.interface_mass)
    names = ("ax", "ay", "az", "alx", "aly", "alz")
    out = []
    for k in range(lam.size):
        if abs(lam[k]) < 1e-10:
            continue
        s = np.log(lam[k]) / period
        if s.imag < -1e-9:
            continue
        v = vec[:, k]
        fl = _describe(lam[k:k + 1], v[:, None], period, cosim.omega, cosim.nb, cosim.nd, nx,
                       case.model, case.params)
        f = fl[0] if fl else None
        w = np.abs(v) / sc
        conn = np.concatenate([w[sl["F"]], w[sl["hub"]]])
        share = float(np.sum(conn**2) / max(np.sum(w**2), 1e-300))
        acc = np.abs(v[sl["hub"]][12:18]) ** 2 * wm
        out.append(DiscreteMode(complex(lam[k]), complex(s), float(-s.real * cosim.omega),
                                abs(s.imag), abs(s.imag) * cosim.omega / (2 * np.pi),
                                f.label if f else "?", f.blade_dof if f else "",
                                f.blade_phase if f else -1,
                                f.blade_fraction if f else 0.0,
                                names[int(np.argmax(acc))], share))
    return tuple(sorted(out, key=lambda m: m.decay_rate_per_s))


def discrete_stability(case: DiscreteCase, algorithm: str = "jacobi", step_deg: float = 2.0,
                       controller=None, order: str = "rotor-first",
                       s0: np.ndarray | None = None, newton_iterations: int = 30,
                       extrapolation: int = 0, input_interpolation: str = "hold"
                       ) -> DiscreteStability:
    """Periodic orbit and multipliers of the discrete co-simulation map.

    Parameters
    ----------
    case : DiscreteCase
    algorithm, step_deg, order
        As :class:`DiscreteCosim`.
    controller : Controller, optional
        Controller core for the step (``for_step`` is applied here).
    s0 : np.ndarray, optional
        Newton start.
    newton_iterations : int
        ``"iterative"``: interface corrections per step at most (1: one Newton correction).
    extrapolation : int
        0 or 1, as :class:`DiscreteCosim`.
    input_interpolation : {"hold", "ramp"}
        As :class:`DiscreteCosim`.
    """
    cosim = _make_cosim(case, algorithm, step_deg, controller, order, newton_iterations,
                        extrapolation, input_interpolation)
    orbit, J, its = periodic_orbit(cosim, s0)
    modes = describe_modes(cosim, orbit, J)
    name = "none" if controller is None else type(controller).__name__
    return DiscreteStability(case.mu, case.split, algorithm, float(step_deg), name, modes,
                             orbit, J, its)


def _make_cosim(case, algorithm, step_deg, controller, order="rotor-first",
                newton_iterations: int = 30, extrapolation: int = 0,
                input_interpolation: str = "hold") -> DiscreteCosim:
    ctrl = None
    if controller is not None:
        dt = math.radians(float(step_deg)) / float(case.params.Omega)
        ctrl = controller.for_step(dt)
    return DiscreteCosim(case, step_deg, algorithm, order, ctrl, newton_iterations,
                         extrapolation=extrapolation, input_interpolation=input_interpolation)


# --------------------------------------------------------------------------- continuous
def continuous_floquet(case: DiscreteCase, controller=None, n_steps: int | None = None
                       ) -> tuple[FloquetResult, object]:
    """Floquet analysis of the continuous coupled system of the same case and split.

    The periodic solution is the harmonic balance with the co-simulation's held isolated trim
    (``CoupledOptions(trim="fixed")``); with a controller, the controlled solution with its
    regulated channels, weights and design transfer, and the sampled-data loop in the
    analysis (:func:`reference.floquet.floquet_analysis`).

    Returns
    -------
    (FloquetResult, CoupledSolution)
    """
    from .coupled_hb import ControlSpec, CoupledOptions, solve_coupled
    from .floquet import floquet_analysis

    rc = case.reference_case()
    options = CoupledOptions(trim="fixed")
    base = solve_coupled(case=rc, options=options)
    if controller is None:
        return floquet_analysis(rc, base, n_steps=n_steps), base
    problem = controller.problem
    spec = ControlSpec("sensors", sensors=tuple(problem.sensors), W=problem.W, R=problem.R,
                       design_transfer=problem.design_transfer)
    sol = solve_coupled(case=rc, options=options, control=spec, initial=base)
    return floquet_analysis(rc, sol, controller=controller), sol


def compare_with_floquet(discrete: DiscreteStability, floquet: FloquetResult,
                         max_decay_per_s: float = 50.0) -> list[dict]:
    """Pair every Floquet mode (decay below ``max_decay_per_s``) with the nearest discrete
    exponent (per rev, complex distance); rows with both descriptions and the differences."""
    rows = []
    used = set()
    for fm in sorted(floquet.modes, key=lambda m: m.decay_rate_per_s):
        if fm.decay_rate_per_s > max_decay_per_s:
            continue
        best, dist = None, math.inf
        for i, dm in enumerate(discrete.modes):
            if i in used:
                continue
            d = abs(complex(-dm.decay_rate_per_s, dm.frequency_per_rev)
                    - complex(-fm.decay_rate_per_s, fm.frequency_per_rev))
            if d < dist:
                best, dist = i, d
        if best is None:
            continue
        used.add(best)
        dm = discrete.modes[best]
        rows.append({"floquet_label": fm.label, "floquet_dof": fm.blade_dof,
                     "floquet_phase": fm.blade_phase,
                     "floquet_frequency_per_rev": fm.frequency_per_rev,
                     "floquet_decay_per_s": fm.decay_rate_per_s,
                     "discrete_frequency_per_rev": dm.frequency_per_rev,
                     "discrete_decay_per_s": dm.decay_rate_per_s,
                     "discrete_label": dm.label, "discrete_dof": dm.blade_dof,
                     "discrete_phase": dm.blade_phase, "hub_dof": dm.hub_dof,
                     "connector_share": dm.connector_share, "distance": dist})
    return rows


# --------------------------------------------------------------------------- lag decay
def fit_decay_rate(t: np.ndarray, signal: np.ndarray, frequency_hz: float,
                   second_frequency_hz: float | None = None, trend: int = -1
                   ) -> tuple[float, float]:
    """Decay rate and frequency of a damped oscillation by nonlinear least squares (scipy).

    Model ``exp(-s t) (a cos(w t) + b sin(w t))`` with ``s`` and ``w`` free (``w`` started at
    ``2 pi frequency_hz``), optionally plus a second damped oscillation started at
    ``second_frequency_hz`` (a neighbouring mode in the same signal) and a polynomial trend of
    degree ``trend`` (a slow non-oscillating mode; -1: none).

    Returns
    -------
    (s [1/s], frequency [Hz]) of the first oscillation.
    """
    from scipy.optimize import least_squares

    t = np.asarray(t, dtype=float)
    y = np.asarray(signal, dtype=float)
    if t.shape != y.shape or t.size < 20:
        raise DiscreteInputError("t and signal must have the same shape, at least 20 samples")
    env = float(np.abs(y).max()) or 1.0
    n_osc = 1 if second_frequency_hz is None else 2
    freqs = [frequency_hz] if n_osc == 1 else [frequency_hz, second_frequency_hz]
    tau = t - t[0]

    def model(p):
        out = np.zeros_like(t)
        for k in range(n_osc):
            sig, w, a, b = p[4 * k:4 * k + 4]
            out += np.exp(-sig * tau) * (a * np.cos(w * t) + b * np.sin(w * t))
        if trend >= 0:
            out += np.polyval(p[4 * n_osc:], tau / max(tau[-1], 1e-30))
        return out

    best = None
    for phase in np.linspace(0, np.pi, 4, endpoint=False):
        p0 = []
        for k, f in enumerate(freqs):
            amp = env if k == 0 else env / 3
            p0 += [0.5, 2 * np.pi * f, amp * np.cos(phase), amp * np.sin(phase)]
        p0 += [0.0] * (trend + 1)
        res = least_squares(lambda p: model(p) - y, p0)
        if best is None or res.cost < best.cost:
            best = res
    return float(best.x[0]), float(best.x[1] / (2 * np.pi))


def lag_perturbation_decay(case: DiscreteCase, algorithm: str = "iterative",
                           step_deg: float = 2.0, revolutions: int = 16,
                           amplitude: float = 0.01, frequency_per_rev: float = 0.2735,
                           from_orbit: bool = True, settle_revs: int = 1,
                           skip_revs: float = 4.0, newton_iterations: int = 30) -> dict:
    """Perturb the regressive lag mode at the steady state and fit the decay of the response.

    Two runs from the same state: unperturbed, and with every blade's first lag coordinate
    given the regressive-whirl pattern of the non-rotating frequency ``f_r``
    (``v_k += A cos psi_k``, ``v_k' += -A (1 - f_r) sin psi_k``: the cyclic lag components
    ``v_c = A cos(w_r t)``, ``v_s = A sin(w_r t)`` at t = 0).  Their difference is the
    perturbation's response; the cyclic lag coordinate ``v_c = (2/Nb) sum_k v_k cos psi_k`` and
    the hub side force ``hub.Fy`` are fitted (:func:`fit_decay_rate`: the regressive mode plus
    the progressive lag mode at 1.81/rev and a quadratic trend for the slow suspension) from
    ``skip_revs`` revolutions on.

    Parameters
    ----------
    case : DiscreteCase
    algorithm, step_deg
        The scheme (it must be stable: ``"iterative"`` for the rigid split).
    revolutions : int
        Length of each run [rev].
    amplitude : float
        ``A`` [modal units of v1].
    frequency_per_rev : float
        ``f_r`` [1/rev] (default the Floquet value at mu = 0.3).
    from_orbit : bool
        Start on the discrete periodic orbit (Newton, costly); else from the master's start
        after ``settle_revs`` revolutions (the difference of the two runs removes the common
        transient to first order).
    newton_iterations : int
        ``"iterative"``: interface corrections per step at most (2 leaves ~1e-6 relative).

    Returns
    -------
    dict
        ``decay_rate_per_s``, ``frequency_hz`` (fit of ``hub.Fy``), ``decay_rate_lag_per_s``,
        ``frequency_lag_hz`` (fit of ``v_c``), ``time`` [s], ``hub_Fy`` [N], ``lag_cyclic``.
    """
    if not (isinstance(revolutions, int) and 3 <= revolutions <= 200):
        raise DiscreteInputError(f"revolutions = {revolutions!r} is outside the valid range "
                                 "3..200")
    cosim = _make_cosim(case, algorithm, step_deg, None, newton_iterations=newton_iterations)
    per_rev = cosim.steps_per_period * cosim.nb
    if from_orbit:
        start, _, _ = periodic_orbit(cosim)
        psi0 = 0.0
    else:
        cosim.reset()
        cosim.run(settle_revs * per_rev)
        start, psi0 = cosim.state(), cosim.rotor.psi
    n = revolutions * per_rev
    cosim.set_state(start, psi0)
    base = cosim.run(n, record=True)
    iv = list(case.model.dof_labels).index("v1")
    nd, nb = cosim.nd, cosim.nb
    psik = psi0 + 2 * np.pi * np.arange(nb) / nb
    pert = np.array(start)
    q0, qd0 = cosim.slices["q"].start, cosim.slices["qd"].start
    pert[q0 + np.arange(nb) * nd + iv] += amplitude * np.cos(psik)
    pert[qd0 + np.arange(nb) * nd + iv] -= amplitude * (1 - frequency_per_rev) * np.sin(psik)
    cosim.set_state(pert, psi0)
    run = cosim.run(n, record=True)
    diff = run - base
    t = cosim.dt * np.arange(1, n + 1)
    psi = psi0 + cosim.omega * t
    v = diff[:, cosim.slices["q"]].reshape(n, nb, nd)[:, :, iv]
    ang = psi[:, None] + 2 * np.pi * np.arange(nb)[None, :] / nb
    vc = (v * np.cos(ang)).sum(axis=1) * 2 / nb
    fy = diff[:, cosim.slices["F"]][:, 1]
    skip = int(round(skip_revs * per_rev))
    f_guess = frequency_per_rev * cosim.omega / (2 * np.pi)
    f_prog = 1.81 * cosim.omega / (2 * np.pi)
    sig_f, f_f = fit_decay_rate(t[skip:], fy[skip:], f_guess, f_prog, trend=2)
    sig_v, f_v = fit_decay_rate(t[skip:], vc[skip:], f_guess, f_prog, trend=2)
    return {"decay_rate_per_s": sig_f, "frequency_hz": f_f, "decay_rate_lag_per_s": sig_v,
            "frequency_lag_hz": f_v, "time": t, "hub_Fy": fy, "lag_cyclic": vc,
            "algorithm": algorithm, "step_deg": float(step_deg),
            "interface_corrections_per_step": cosim.corrections / max(2 * n, 1)}
