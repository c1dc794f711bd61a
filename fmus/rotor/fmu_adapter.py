"""FMI 2.0 co-simulation adapter of the rotor core: ``Rotor.fmu`` (DESIGN.md section 3).

A thin translation layer on :class:`fmus.fmi.slave.AcsrSlave`; no physics here:

* ``__init__`` declares the contract's variables (parameters with the ranges of
  :class:`.parameters.RotorParameters`, the 18 hub kinematics, the outputs);
* :meth:`RotorAdapter.setup` (``fmi2ExitInitializationMode``) builds ``RotorParameters`` and
  the ``BladeModel``, runs :func:`.trim.trim_rotor` (propulsive trim, or the fixed-control
  periodic solution when ``trim`` is false) and starts a
  :class:`.time_domain.RotorSimulator` on the periodic solution at ``psi = 0``;
* :meth:`RotorAdapter.step` advances the simulator by the communication step with the hub
  kinematics held over the step (zero-order hold; or, with ``input_interpolation = 1``,
  linear from the previous communication point's inputs to the ones set for this step: see
  below) and publishes the interface hub loads
  ``hub.* = F_blades + M_a a_hub``, the contract hub loads ``loads.* = F_blades + M_r a_hub``,
  the azimuth and the blade-1 tip response.

Interface mass (parameter ``interface_mass``, docs/interface.md): the matrix ``M_a`` the Rotor
adds back to ``hub.*`` and outputs in ``imass.*`` for the Fuselage's hub node: 1 the blades'
instantaneous apparent mass ``M_inst`` (weak one-step loop, but every coupling scheme is
unstable at practical steps: a multi-step instability of the held coupling), 2 (default) their
rigid-body mass ``M_r`` (strong one-step loop, stable with the iterative scheme).  The coupled
physics does not depend on it.

Input interpolation (parameter ``input_interpolation``, docs/fmu_rotor.md): 0 (default) the
hub inputs are held over the step (the FMI 2.0 semantics); 1 they vary linearly over the step
from the values of the previous communication point (at the exit of initialisation: the inputs
then) to the values set for this step (``RotorSimulator.step(..., ramp=True)``).  Meant for
masters that set step-END inputs (the project's iterative master with ``hold="end"``: the
converged coupling is then second order in the step instead of first); a master that sets
step-start values gets a delay of one step.  The ramp's start value is the simulator's held hub
kinematics, part of its state vector, so rollback restores it.

Communication step versus the core's internal step: the simulator integrates with RK4 at a
fixed azimuth step of at most ``max_step_deg`` (default 2 deg); a communication step of
``Omega h`` rad is divided into ``ceil(Omega h / max_step)`` equal sub-steps.  A step that is not
a multiple of 2 deg is therefore *handled*, not refused: its sub-steps are a little shorter than
``max_step_deg``.  A step size that is not positive and finite is rejected (``fmi2Discard``,
instance usable).

The FMU state (``fmi2GetFMUstate``, :class:`fmus.fmi.state.FlatStateMixin`) is one copy of
the adapter's state vector (inputs and outputs: every Real input and output is a view of it,
in value-reference order, so one ``fmi2GetReal`` of the outputs is one slice), one copy of the
simulator's :attr:`RotorSimulator.state_vector` (modal coordinates, rates and accelerations of
every blade, held hub input, loads) with its time and azimuth, and the adapter's scalars and
parameter values, in a pooled state object; the model, the simulator object and the trim
result are read-only after initialisation and shared.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from ..fmi import DefaultExperiment
from ..fmi.slave import AcsrSlave
from .blade_model import BladeModel
from .parameters import _FLOAT_RANGES, _INT_RANGES, RotorParameters
from .time_domain import RotorSimulator
from .trim import trim_rotor

__all__ = [
    "DEFAULT_STEP",
    "DEFAULT_STOP",
    "HUB_INPUTS",
    "HUB_OUTPUTS",
    "IMASS_OUTPUTS",
    "INPUT_INTERPOLATIONS",
    "INTERFACE_MASSES",
    "CONTRACT_LOAD_OUTPUTS",
    "INTEGER_PARAMETERS",
    "REAL_PARAMETERS",
    "RotorAdapter",
    "TRIM_LOAD_OUTPUTS",
]

_DEFAULTS = RotorParameters()
_OMEGA = _DEFAULTS.Omega
#: Default communication step: 2 deg of azimuth at the default rotor speed [s].
DEFAULT_STEP = 2.0 * math.pi / _OMEGA / 180.0
#: Default stop time: seven whole revolutions (about 0.99 s) [s].
DEFAULT_STOP = 7 * 180 * DEFAULT_STEP

#: Real parameters: name -> (unit, description).  Ranges come from RotorParameters.
REAL_PARAMETERS: dict[str, tuple[str, str]] = {
    "R": ("m", "rotor radius"),
    "Omega": ("rad/s", "rotor speed"),
    "mu": ("1", "advance ratio (in-plane), V cos(alphaR) / (Omega R)"),
    "CW": ("1", "weight coefficient W / (rho pi R^2 (Omega R)^2)"),
    "lock": ("1", "Lock number gamma = rho a c R^4 / I_b at lock_air_density"),
    "sigma": ("1", "solidity Nb c / (pi R)"),
    "lift_slope": ("1", "section lift-curve slope a [1/rad]"),
    "cd0": ("1", "profile drag coefficient"),
    "rho_air": ("kg/m3", "air density of the aerodynamic loads (0: in vacuo)"),
    "lock_air_density": ("kg/m3", "air density at which lock is defined (fixes blade mass)"),
    "EIflap_nd": ("1", "flap bending stiffness / (m_b Omega^2 R^4)"),
    "EIlag_nd": ("1", "lag bending stiffness / (m_b Omega^2 R^4)"),
    "GJ_nd": ("1", "torsional stiffness / (m_b Omega^2 R^4)"),
    "km_nd": ("1", "section mass radius of gyration about the elastic axis / R"),
    "zeta_flap": ("1", "blade structural damping ratio, flap modes (zeta_struct)"),
    "zeta_lag": ("1", "blade structural damping ratio, lag modes (zeta_struct)"),
    "zeta_torsion": ("1", "blade structural damping ratio, torsion modes (zeta_struct)"),
    "f_nd": ("1", "fuselage flat-plate area f / (pi R^2)"),
    "h_nd": ("1", "hub height above the CG / R"),
    "hub_mass": ("kg", "hub mass (belongs to the airframe model; carried for the system)"),
    "theta0": ("rad", "collective pitch, used when trim is false"),
    "theta1c": ("rad", "lateral cyclic pitch (cos psi), used when trim is false"),
    "theta1s": ("rad", "longitudinal cyclic pitch (sin psi), used when trim is false"),
    "alphaR": ("rad", "disk tilt, > 0 nose down (forward), used when trim is false"),
    "phiS": ("rad", "roll, > 0 right side down, used when trim is false"),
    "gravity": ("m/s2", "gravitational acceleration"),
}

INTEGER_PARAMETERS: dict[str, str] = {
    "Nb": "number of blades",
    "n_harmonics": "harmonics of the harmonic-balance (trim) solution",
    "n_flap": "flap modes kept",
    "n_lag": "lag modes kept",
    "n_torsion": "torsion modes kept",
}

_HUB_UNITS = ("m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s",
              "rad/s", "m/s2", "m/s2", "m/s2", "rad/s2", "rad/s2", "rad/s2")
_HUB_NAMES = ("x", "y", "z", "rx", "ry", "rz", "vx", "vy", "vz", "wx", "wy", "wz", "ax", "ay",
              "az", "alx", "aly", "alz")
_HUB_MEANING = ("displacement", "displacement", "displacement", "rotation", "rotation",
                "rotation", "velocity", "velocity", "velocity", "angular velocity",
                "angular velocity", "angular velocity", "acceleration", "acceleration",
                "acceleration", "angular acceleration", "angular acceleration",
                "angular acceleration")
#: Inputs: hub kinematics in H (perturbations about trim), in the core's order.
HUB_INPUTS: tuple[tuple[str, str, float, str], ...] = tuple(
    (f"hub.{n}", u, 0.0, f"hub {m}, component {n[-1]}, frame H (perturbation about trim)")
    for n, u, m in zip(_HUB_NAMES, _HUB_UNITS, _HUB_MEANING, strict=True))
#: Outputs: interface hub loads F_blades + M_a a_hub (M_a = imass.*), frame H.
HUB_OUTPUTS: tuple[tuple[str, str, str], ...] = tuple(
    (f"hub.{n}", u, f"hub {'force' if n[0] == 'F' else 'moment'} {n[1]} on the hub, "
     "F_blades + M_a a_hub with the interface mass M_a = imass.*, frame H")
    for n, u in zip(("Fx", "Fy", "Fz", "Mx", "My", "Mz"), ("N",) * 3 + ("N.m",) * 3,
                    strict=True))
#: Outputs: contract hub loads F_blades + M_r a_hub (independent of the interface mass).
CONTRACT_LOAD_OUTPUTS: tuple[tuple[str, str, str], ...] = tuple(
    (f"loads.{n}", u, f"hub {'force' if n[0] == 'F' else 'moment'} {n[1]} on the hub with "
     "the blades' rigid-body mass added back, F_blades + M_r a_hub (the contract hub loads, "
     "whatever interface_mass), frame H")
    for n, u in zip(("Fx", "Fy", "Fz", "Mx", "My", "Mz"), ("N",) * 3 + ("N.m",) * 3,
                    strict=True))
#: Values of the ``input_interpolation`` parameter -> meaning.
INPUT_INTERPOLATIONS: dict[int, str] = {
    0: "hub inputs held over the step (FMI 2.0 default semantics)",
    1: "hub kinematics linear over the step from the previous communication point's inputs "
       "to the values set for this step",
}
#: Values of the ``interface_mass`` parameter -> RotorSimulator ``add_back``.
INTERFACE_MASSES: dict[int, str] = {1: "instantaneous", 2: "rigid"}
#: Outputs: revolution-mean blades' own hub loads in trim.
TRIM_LOAD_OUTPUTS: tuple[tuple[str, str, str], ...] = tuple(
    (f"trim.{n}", u, f"revolution-mean blades' hub {'force' if n[0] == 'F' else 'moment'} "
     f"{n[2]} in trim, frame H")
    for n, u in zip(("F0x", "F0y", "F0z", "M0x", "M0y", "M0z"), ("N",) * 3 + ("N.m",) * 3,
                    strict=True))
#: Outputs: interface mass M_a, row-major, imass.mIJ = M_a[I-1, J-1] (M_inst or M_r).
IMASS_OUTPUTS: tuple[tuple[str, str | None, str], ...] = tuple(
    (f"imass.m{i + 1}{j + 1}",
     # translation-rotation couplings are kg m (zero for undeformed blades in the hub plane)
     "kg" if i < 3 and j < 3 else "kg.m2" if i >= 3 and j >= 3 else "kg.m",
     f"interface mass M_a about the hub added back to hub.* (interface_mass 1: the blades' "
     f"instantaneous apparent mass M_inst, 2: their rigid-body mass M_r), row {i + 1} "
     f"column {j + 1} (order x y z rx ry rz)")
    for i in range(6) for j in range(6))
_TRIM_CONTROLS: tuple[tuple[str, str, str], ...] = (
    ("trim.theta0", "rad", "collective pitch of the periodic solution"),
    ("trim.theta1c", "rad", "lateral cyclic pitch (cos psi)"),
    ("trim.theta1s", "rad", "longitudinal cyclic pitch (sin psi)"),
    ("trim.alphaR", "rad", "disk tilt, > 0 nose down (forward)"),
    ("trim.phiS", "rad", "roll, > 0 right side down (the parameter phiS with fixed controls)"),
    ("trim.lambda", "1", "total inflow ratio, > 0 down through the disk"),
)
_IMASS_PARAMETERS = ("Nb", "R", "sigma", "lock", "lift_slope", "lock_air_density", "km_nd",
                     "rho_air", "EIflap_nd", "EIlag_nd", "GJ_nd", "n_flap", "n_lag",
                     "n_torsion", "interface_mass")


def _range(name: str) -> tuple[float | None, float | None]:
    """FMI ``min``/``max`` of a parameter from the core's validation ranges (None: open)."""
    if name in _INT_RANGES:
        return _INT_RANGES[name]
    lo, hi, _, _ = _FLOAT_RANGES[name]
    return (None if math.isinf(lo) else lo), (None if math.isinf(hi) else hi)


def _range_note(name: str) -> str:
    if name in _INT_RANGES:
        lo, hi = _INT_RANGES[name]
        return f"{lo}..{hi}"
    lo, hi, lo_inc, hi_inc = _FLOAT_RANGES[name]
    right = "inf)" if math.isinf(hi) else f"{hi:g}{']' if hi_inc else ')'}"
    return f"{'[' if lo_inc else '('}{lo:g}, {right}"


class RotorAdapter(AcsrSlave):
    """``Rotor.fmu``: the Nb-bladed hingeless rotor with prescribed hub kinematics.

    See the module docstring and docs/fmu_rotor.md for the variables.  Public attributes after
    initialisation: ``params`` (RotorParameters), ``model`` (BladeModel), ``trim_result``
    (TrimResult), ``sim`` (RotorSimulator).
    """

    default_experiment = DefaultExperiment(start_time=0.0, stop_time=DEFAULT_STOP,
                                           step_size=DEFAULT_STEP)
    shared_attributes: ClassVar[tuple[str, ...]] = ("params", "model", "trim_result", "sim",
                                                    "_publish_args")
    #: the adapter's arrays in the state vector, in value-reference order
    STATE_ARRAYS: ClassVar[tuple[str, ...]] = ("hub_in", "hub_out", "psi_out", "tip",
                                               "trim_controls", "trim_loads", "imass",
                                               "loads_out")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.params: RotorParameters | None = None
        self.model: BladeModel | None = None
        self.trim_result: Any = None
        self.sim: RotorSimulator | None = None
        #: hub kinematics ramped over a step (input_interpolation = 1), set in setup
        self._ramp = False
        #: views and tables of the output equations, set in setup (see _publish)
        self._publish_args: tuple[Any, ...] | None = None
        physics: list[str] = []
        self.declare_integer("Nb", causality="parameter", start=_DEFAULTS.Nb,
                             min=_range("Nb")[0], max=_range("Nb")[1],
                             description=f"{INTEGER_PARAMETERS['Nb']} ({_range_note('Nb')})")
        physics.append("Nb")
        for name, (unit, text) in REAL_PARAMETERS.items():
            lo, hi = _range(name)
            self.declare_real(name, causality="parameter", start=getattr(_DEFAULTS, name),
                              unit=unit, min=lo, max=hi,
                              description=f"{text}; valid {_range_note(name)}")
            physics.append(name)
        for name, text in INTEGER_PARAMETERS.items():
            if name == "Nb":
                continue
            lo, hi = _range(name)
            self.declare_integer(name, causality="parameter", start=getattr(_DEFAULTS, name),
                                 min=lo, max=hi, description=f"{text} ({_range_note(name)})")
            physics.append(name)
        self.declare_boolean("trim", causality="parameter", start=_DEFAULTS.trim,
                             description="propulsive trim at initialisation (true) or fixed "
                                         "controls theta0, theta1c, theta1s, alphaR, phiS "
                                         "(false)")
        physics.append("trim")
        self.declare_integer("interface_mass", causality="parameter", start=2, min=1, max=2,
                             description="interface mass added back to hub.* and output in "
                                         "imass.*: 1 the blades' instantaneous apparent mass "
                                         "M_inst, 2 their rigid-body mass M_r (default; "
                                         "docs/interface.md)")
        physics.append("interface_mass")
        self.declare_integer("input_interpolation", causality="parameter", variability="fixed",
                             start=0, min=0, max=1,
                             description="hub inputs over a communication step: 0 held "
                                         "(default, FMI 2.0 semantics); 1 linear from the "
                                         "values of the previous communication point (at "
                                         "initialisation: the inputs then) to the values set "
                                         "for this step, for masters that set step-end inputs "
                                         "(iterative coupling: second order in the step); "
                                         "with a master that sets step-start values it adds "
                                         "a delay of one step (docs/fmu_rotor.md)")
        self.declare_real("max_step_deg", causality="parameter", start=2.0, unit="1",
                          min=0.01, max=10.0,
                          description="largest azimuth step of the core's RK4 integrator "
                                      "[deg]; a communication step is split into equal "
                                      "sub-steps no longer than this")
        self.declare_table("hub_in", HUB_INPUTS, causality="input")
        self.declare_table("hub_out", [(n, u, 0.0, d) for n, u, d in HUB_OUTPUTS],
                           causality="output", depends_on=physics, feedthrough=())
        self.declare_table("psi_out", [("psi", "rad", 0.0, "blade-1 azimuth (0 over the "
                                               "tail, growing with rotation; not wrapped)")],
                           causality="output", depends_on=(), feedthrough=())
        self.declare_table("tip", [("tip.w", "m", 0.0, "blade-1 tip flap displacement, up"),
                                   ("tip.v", "m", 0.0, "blade-1 tip lag displacement, lead"),
                                   ("tip.phi", "rad", 0.0, "blade-1 tip elastic twist, nose "
                                                           "up")],
                           causality="output", depends_on=physics, feedthrough=())
        self.declare_table("trim_controls", [(n, u, 0.0, d) for n, u, d in _TRIM_CONTROLS],
                           causality="output", depends_on=physics, feedthrough=())
        self.declare_table("trim_loads", [(n, u, 0.0, d) for n, u, d in TRIM_LOAD_OUTPUTS],
                           causality="output", depends_on=physics, feedthrough=())
        self.declare_table("imass", [(n, u, 0.0, d) for n, u, d in IMASS_OUTPUTS],
                           causality="output", depends_on=_IMASS_PARAMETERS, feedthrough=())
        self.declare_table("loads_out", [(n, u, 0.0, d) for n, u, d in CONTRACT_LOAD_OUTPUTS],
                           causality="output", depends_on=physics, feedthrough=())
        self.pack_state_arrays(self.STATE_ARRAYS)

    # ------------------------------------------------------------------ life cycle
    def rotor_parameters(self) -> RotorParameters:
        """``RotorParameters`` from the parameter values (raises RotorParameterError)."""
        v = self.values
        fields = {name: v[name] for name in REAL_PARAMETERS}
        fields.update({name: int(v[name]) for name in INTEGER_PARAMETERS})
        fields["trim"] = bool(v["trim"])
        return RotorParameters(**fields)

    def setup(self) -> None:
        """Trim (or fixed-control periodic solution) and start the simulator at psi = 0."""
        params = self.rotor_parameters()
        try:
            model = BladeModel(params)
            result = trim_rotor(params, model)
            sim = RotorSimulator.from_periodic(
                model, result.flight, result.periodic, 0.0,
                max_step_deg=float(self.values["max_step_deg"]),
                add_back=INTERFACE_MASSES[int(self.values["interface_mass"])])
        except ValueError:
            raise
        except Exception as exc:  # noqa: BLE001 - a fatal status would abort some hosts
            raise ValueError(f"rotor initialisation failed ({type(exc).__name__}: {exc})") \
                from exc
        self.params, self.model, self.trim_result, self.sim = params, model, result, sim
        self.trim_controls[:] = (result.theta0, result.theta1c, result.theta1s, result.alphaR,
                                 result.phiS, result.inflow)
        self.trim_loads[:] = result.mean_hub_loads
        self.imass[:] = sim.add_back_mass.reshape(-1)
        self._publish_args = self._output_equations(sim)
        self._publish()
        self._ramp = int(self.values["input_interpolation"]) == 1
        if self._ramp:
            # the first step ramps from the inputs at the exit of initialisation (set after
            # publishing: the initial outputs are those of the hold, whatever this parameter)
            for row, value in zip(HUB_INPUTS, self.hub_in, strict=True):
                if not math.isfinite(value):
                    raise ValueError(f"{row[0]} = {float(value)!r} at the exit of "
                                     "initialisation is not finite (valid range (-inf, inf)); "
                                     "with input_interpolation = 1 the first step ramps from "
                                     "it")
            sim.set_held_hub(self.hub_in)

    @staticmethod
    def _output_equations(sim: RotorSimulator) -> tuple[Any, ...]:
        """Views of the simulator's state vector and the tables :meth:`_publish` needs.

        The simulator restores states in place, so the views stay valid for its lifetime.
        ``loads.*`` is :attr:`RotorSimulator.rigid_hub_loads` and ``tip.*`` is
        :meth:`RotorSimulator.tip_response`, evaluated by the same numpy operations into
        the output arrays (bitwise the same numbers, no temporaries).
        """
        model = sim.model
        nb, n = model.params.Nb, model.n_dof
        vector = sim.state_vector
        q1 = vector[0:n].reshape(1, n)  # blade 1's coordinates, as tip_response sees them
        nw, nv = model.n_flap, model.n_lag
        hub_acc = vector[3 * nb * n + 12:3 * nb * n + 18]
        tables = model.tables
        return (sim.hub_loads, sim.blade_hub_loads, model.interface_mass, hub_acc,
                np.zeros(6), q1[:, :nw], q1[:, nw:nw + nv], q1[:, nw + nv:], tables.tip_w,
                tables.tip_v, tables.tip_t, float(model.params.R))

    def _publish(self) -> None:
        (hub_loads, blade_loads, rigid_mass, hub_acc, scratch, qw, qv, qt, tip_w, tip_v,
         tip_t, radius) = self._publish_args
        self.hub_out[...] = hub_loads
        np.matmul(rigid_mass, hub_acc, out=scratch)
        np.add(blade_loads, scratch, out=self.loads_out)
        tip = self.tip
        tip[0] = (qw @ tip_w)[0] * radius
        tip[1] = (qv @ tip_v)[0] * radius
        tip[2] = (qt @ tip_t)[0]
        self.psi_out[0] = self.sim.psi

    def step(self, current_time: float, step_size: float) -> bool | None:
        """Advance the rotor by ``step_size`` [s] with the hub inputs held (or ramped, with
        ``input_interpolation = 1``); publish the outputs."""
        if not (step_size > 0.0 and math.isfinite(step_size)):
            return self.reject_step(f"doStep at t = {current_time!r} s refused: step_size = "
                                    f"{step_size!r} is outside the valid range (0, inf) s")
        self.sim.step(step_size, self.hub_in, self._ramp)
        self._publish()
        return True

    # ------------------------------------------------------------------ state
    def state_core(self) -> RotorSimulator | None:
        """The simulator: its state vector is saved with the adapter's (None before setup)."""
        return self.sim
