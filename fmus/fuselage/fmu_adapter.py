"""FMI 2.0 co-simulation adapter of the fuselage core (``Fuselage.fmu``, issue 5).

A thin translation layer (no physics): parameters -> :class:`.FuselageOptions` ->
:func:`.build_reference_fuselage` -> :class:`.StateSpaceModel`; ``doStep`` advances a
:class:`.FuselageSimulator` (exact discretisation, first-order hold) with the connected inputs
held over the step (equal end values) and publishes its outputs.

Input interpolation (Integer parameter ``input_interpolation``): 0 (default) holds every input;
1 ramps the six hub loads linearly over the step from their values at the previous
communication point (``hub_prev``, part of the FMU state vector, set at the exit of
initialisation) to the values set for this step, which makes the coupling second order for a
master that sets step-end inputs (with step-start inputs it delays the hub loads by one step).
The actuator forces ``act.u*`` always stay held: they come from a sampled-data controller
through a zero-order hold.

Variables follow DESIGN.md section 3 / docs/interface.md; the full table is in
docs/fmu_fuselage.md.

Model construction.  The reduced model of the default parameters is built at FMU build time
(``orchestrator/build/fuselage.py``) and stored in the resources (``DEFAULT_MODEL_FILE``, with the
parameter values it was built from and a SHA-256 of its arrays); :meth:`FuselageAdapter.setup`
loads it when the parameters equal those values bit for bit, and otherwise builds the model from
the parameters with the core (about 0.7 s), cached by parameter values within the process.
The discretisation (one matrix exponential, about 0.1 s) is made at the first step size seen and
cached per step size; a step within a relative ``STEP_TOLERANCE`` of a cached one reuses it (fmpy's
``simulate_fmu`` hands ``(n + 1) h - n h``, which differs from ``h`` by round-off).

Excitation (a signal source, not physics): ``exc.amplitude * sin(exc.frequency * t + exc.phase)``
added to the input selected by ``exc.component`` (1..6 = ``hub.Fx .. hub.Mz``, 7..10 =
``act.u1 .. act.u4``), evaluated at both ends of each step and interpolated linearly over it
(first-order hold): the connected inputs are held over the step (the host gives nothing else),
but a known signal would alias badly under a hold (at 180 steps per revolution a held 4/rev hub
force gives ``hub.az`` 44 % above its continuous-time value; linear interpolation 3 %).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..fmi import DefaultExperiment
from ..fmi.slave import AcsrSlave
from .airframe import reference_interface_mass
from .model import FuselageOptions, build_reference_fuselage
from .simulator import FuselageSimulator
from .state_space import INPUTS, OUTPUTS, StateSpaceModel
from .trim import reference_trim_loads

#: resource file holding the default reduced model (written at build time)
DEFAULT_MODEL_FILE = "fuselage_default_model.npz"
#: relative difference below which two step sizes share one discretisation [-]
STEP_TOLERANCE = 1e-10
#: models kept per process (parameter sets) and discretisations kept per instance
MODEL_CACHE_SIZE = 8
DISCRETISATION_CACHE_SIZE = 8
#: ``actuator_axes`` enumeration (Integer parameter)
ACTUATOR_AXES = {1: "vertical", 2: "inclined"}
#: the adapter's arrays in its state vector (fmus.fmi.state.FlatStateMixin): inputs, outputs
#: (value-reference order: one fmi2GetReal of the outputs is one slice), modal state, and the
#: hub loads of the previous communication point (start of the ramp, ``input_interpolation``)
STATE_ARRAYS = ("u", "y", "x", "hub_prev")
#: ``input_interpolation`` enumeration (Integer parameter): 0 held, 1 hub loads linear
INPUT_INTERPOLATION = {0: "held", 1: "hub loads linear over the step"}
#: inputs ramped with ``input_interpolation = 1``: the six hub loads (``act.u*`` stay held)
N_RAMPED = 6

_DEFAULTS = FuselageOptions()
_OMEGA = float(_DEFAULTS.Omega)
_STEP = 2.0 * math.pi / _OMEGA / 180.0  # 2 deg of azimuth [s]

TRIM_NAMES = tuple(f"trim.{q}0{a}" for q in ("F", "M") for a in ("x", "y", "z"))
IMASS_NAMES = tuple(f"imass.m{i}{j}" for i in range(1, 7) for j in range(1, 7))

#: Full blade mass of the reference rotor in the airframe's mass budget [kg].
DEFAULT_ROTOR_MASS = float(np.trace(reference_interface_mass()[:3, :3]) / 3.0)

#: (name, kind, unit, start, min, max, description) of the parameters that define the model
MODEL_PARAMETERS: tuple[tuple[Any, ...], ...] = (
    ("n_elastic_modes", "integer", None, 0, 0, 200,
     "elastic modes kept; 0: every mode up to 12 x Nb/rev (97 for the reference case, "
     "122 for five blades)"),
    ("modal_damping", "real", "1", _DEFAULTS.modal_damping, 1e-4, 0.99,
     "modal damping ratio of every elastic mode and residual vector"),
    ("Nb", "integer", None, _DEFAULTS.Nb, 2, 8,
     "number of blades (sets Nb/rev for the automatic mode count)"),
    ("Omega", "real", "rad/s", _OMEGA, 1.0, 200.0, "rotor speed"),
    ("leg_stiffness_axial", "real", "N/m", _DEFAULTS.leg_stiffness_axial, 1e5, 1e10,
     "axial stiffness of each of the four platform legs (springs in parallel with the actuators)"),
    ("leg_stiffness_inplane", "real", "N/m", _DEFAULTS.leg_stiffness_inplane, 1e5, 1e10,
     "axial stiffness of each of the eight in-plane platform struts"),
    ("actuator_axes", "integer", None, 1, 1, 2,
     "actuator axes: 1 vertical (the paper), 2 inclined 20 deg toward the rotor axis"),
    ("mast_EI", "real", "N.m2", _DEFAULTS.mast_EI, 1e4, 1e9, "mast bending stiffness"),
    ("hub_mass", "real", "kg", _DEFAULTS.hub_mass, 0.0, 1000.0, "hub mass at the hub node"),
    ("rotor_mass", "real", "kg", DEFAULT_ROTOR_MASS, 0.0, 10000.0,
     "full blade mass of the rotor in the mass budget (weight, CG); the hub node carries "
     "imass.* only"),
    ("suspension_frequency", "real", "Hz", _DEFAULTS.suspension_frequency_hz, 0.05, 1.0,
     "frequency of the soft six-DOF suspension at the CG (pilot's trim control)"),
    ("suspension_damping", "real", "1", _DEFAULTS.suspension_damping, 0.05, 1.0,
     "damping ratio of the suspension dashpot"),
)


def default_trim_loads() -> np.ndarray:
    """Reference trim-mean hub loads (mu = 0.3 estimate of the core), (6,) [N, N m]."""
    return np.asarray(reference_trim_loads(), dtype=float)


def default_interface_mass() -> np.ndarray:
    """Reference rotor interface mass (four rigid blades), (6, 6) [kg, kg m, kg m^2].

    What the Rotor FMU outputs in ``imass.*`` by default (its ``interface_mass = 2``, the
    rigid-body M_r).  The instantaneous M_inst
    (:func:`.airframe.reference_instantaneous_interface_mass`, the Rotor's ``interface_mass =
    1``) gives the same physics (the damping and the suspension do not depend on the interface
    mass, docs/fuselage.md "Damping") but no stable coupling scheme (docs/interface.md).
    """
    return np.asarray(reference_interface_mass(), dtype=float)


def default_parameter_values() -> dict[str, Any]:
    """Start values of every model-defining parameter, by FMU variable name."""
    values: dict[str, Any] = {row[0]: row[3] for row in MODEL_PARAMETERS}
    values.update(zip(TRIM_NAMES, default_trim_loads().tolist(), strict=True))
    values.update(zip(IMASS_NAMES, default_interface_mass().ravel().tolist(), strict=True))
    return values


def model_key(values: Mapping[str, Any]) -> tuple[float, ...]:
    """The model-defining parameter values in a fixed order (cache and resource key)."""
    names = [row[0] for row in MODEL_PARAMETERS] + list(TRIM_NAMES) + list(IMASS_NAMES)
    return tuple(float(values[n]) for n in names)


def model_options(values: Mapping[str, Any]) -> FuselageOptions:
    """:class:`.FuselageOptions` from FMU parameter values (by variable name).

    Raises
    ------
    ValueError
        ``actuator_axes`` not in 1..2 (the core checks the rest and names the option).
    """
    axes = int(values["actuator_axes"])
    if axes not in ACTUATOR_AXES:
        raise ValueError(f"actuator_axes = {axes} is outside the valid range 1..2")
    n_modes = int(values["n_elastic_modes"])
    return FuselageOptions(
        n_elastic_modes=None if n_modes == 0 else n_modes,
        modal_damping=float(values["modal_damping"]),
        Nb=int(values["Nb"]),
        Omega=float(values["Omega"]),
        leg_stiffness_axial=float(values["leg_stiffness_axial"]),
        leg_stiffness_inplane=float(values["leg_stiffness_inplane"]),
        actuator_axes=ACTUATOR_AXES[axes],
        mast_EI=float(values["mast_EI"]),
        hub_mass=float(values["hub_mass"]),
        rotor_mass=float(values["rotor_mass"]),
        interface_mass=np.array([values[n] for n in IMASS_NAMES], dtype=float).reshape(6, 6),
        trim_loads=np.array([values[n] for n in TRIM_NAMES], dtype=float),
        suspension_frequency_hz=float(values["suspension_frequency"]),
        suspension_damping=float(values["suspension_damping"]),
    )


_ARRAYS = ("A", "B", "C", "D", "u_trim", "x0", "e", "y_offset")


def state_space_sha256(ss: StateSpaceModel) -> str:
    """SHA-256 over the arrays and names of a state-space model (its provenance hash)."""
    digest = hashlib.sha256()
    for name in _ARRAYS:
        digest.update(np.ascontiguousarray(getattr(ss, name), dtype=np.float64).tobytes())
    digest.update(json.dumps([list(ss.inputs), list(ss.outputs)]).encode())
    return digest.hexdigest()


def save_state_space(path: str | Path, ss: StateSpaceModel, key: tuple[float, ...]) -> str:
    """Write ``ss`` and the parameter key it was built from to ``path`` (.npz); its hash."""
    sha = state_space_sha256(ss)
    np.savez(Path(path), key=np.array(key, dtype=float), sha256=np.array(sha),
             inputs=np.array(ss.inputs), outputs=np.array(ss.outputs),
             **{name: getattr(ss, name) for name in _ARRAYS})
    return sha


def load_state_space(path: str | Path) -> tuple[StateSpaceModel, tuple[float, ...]]:
    """Read a model written by :func:`save_state_space`; check its hash.

    Raises
    ------
    ValueError
        If the arrays do not match the recorded SHA-256 (a damaged resource).
    """
    with np.load(Path(path), allow_pickle=False) as data:
        ss = StateSpaceModel(inputs=tuple(str(s) for s in data["inputs"]),
                             outputs=tuple(str(s) for s in data["outputs"]),
                             **{name: np.array(data[name]) for name in _ARRAYS})
        key = tuple(float(v) for v in data["key"])
        recorded = str(data["sha256"])
    if state_space_sha256(ss) != recorded:
        raise ValueError(f"{Path(path).name}: the model arrays do not match their recorded "
                         "SHA-256 (damaged resource)")
    return ss, key


_MODEL_CACHE: dict[tuple[float, ...], StateSpaceModel] = {}


def _cached_model(values: Mapping[str, Any], resources: Path | None) -> StateSpaceModel:
    key = model_key(values)
    ss = _MODEL_CACHE.get(key)
    if ss is not None:
        return ss
    stored = None if resources is None else resources / DEFAULT_MODEL_FILE
    if stored is not None and stored.is_file():
        default_ss, default_key = load_state_space(stored)
        if default_key == key:
            ss = default_ss
    if ss is None:
        ss = build_reference_fuselage(model_options(values)).state_space
    if ss.inputs != INPUTS or ss.outputs != OUTPUTS:
        raise ValueError("the fuselage model's inputs/outputs differ from the FMU's variables")
    if len(_MODEL_CACHE) >= MODEL_CACHE_SIZE:
        _MODEL_CACHE.pop(next(iter(_MODEL_CACHE)))
    _MODEL_CACHE[key] = ss
    return ss


#: hub output name stem -> (unit, quantity)
_HUB_KINDS = {
    "": ("m", "displacement"), "r": ("rad", "rotation about"), "v": ("m/s", "velocity"),
    "w": ("rad/s", "angular velocity"), "a": ("m/s2", "acceleration"),
    "al": ("rad/s2", "angular acceleration"),
}


def _output_rows() -> list[tuple[str, str, float, str]]:
    rows = []
    for name in OUTPUTS:
        quantity = name.split(".", 1)[1]
        if name.startswith("hub."):
            kind = _HUB_KINDS[quantity.rstrip("xyz")]
            unit, text = kind[0], f"hub {kind[1]} {quantity[-1]} (H frame), perturbation about trim"
        elif name.startswith("act.d"):
            unit = "m"
            text = f"stroke of actuator {quantity[1:]} (upper minus lower end along its axis)"
        elif name.startswith("act.f"):
            unit, text = "N", (f"leg force {quantity[1:]} (actuator + spring) on the platform "
                               "along the axis, positive pushing it up; total value")
        elif name.startswith("trans."):
            unit = "N" if quantity.startswith("F") else "N.m"
            text = (f"load {quantity} from platform to airframe (legs and struts), moments about "
                    "(0, 0, 0.542) m in B; total value")
        elif quantity.startswith("v"):
            station, axis = name.split(".")
            unit, text = "m/s", (f"velocity {axis[1]} at station {station} (B frame), "
                                 "perturbation about trim")
        elif quantity in ("x", "y", "z"):
            station = name.split(".")[0]
            unit, text = "m", (f"displacement {quantity} at station {station} (B frame), "
                               "perturbation about trim")
        else:
            station, axis = name.split(".")
            unit, text = "m/s2", (f"acceleration {axis[1]} at station {station} (B frame, gravity "
                                  "excluded), perturbation about trim")
        rows.append((name, unit, 0.0, text))
    return rows


class FuselageAdapter(AcsrSlave):
    """``Fuselage.fmu``: BO-105-like airframe with the ACSR platform (see module docstring)."""

    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=_STEP)
    #: read-only model and per-instance discretisation cache: not part of the FMU state
    shared_attributes = ("ss", "_simulators", "_u_step", "_u_end")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.ss: StateSpaceModel | None = None
        self._simulators: dict[float, FuselageSimulator] = {}
        self._u_step = np.zeros(len(INPUTS))
        self._u_end = np.zeros(len(INPUTS))
        #: modal state of the model (the FMU state), set in setup()
        self.x = np.zeros(0)
        model_names = []
        for name, kind, unit, start, low, high, text in MODEL_PARAMETERS:
            model_names.append(name)
            if kind == "integer":
                self.declare_integer(name, causality="parameter", start=start, min=low, max=high,
                                     description=text)
            else:
                self.declare_real(name, causality="parameter", start=start, unit=unit, min=low,
                                  max=high, description=text)
        trim = default_trim_loads()
        for k, name in enumerate(TRIM_NAMES):
            model_names.append(name)
            self.declare_real(name, causality="parameter", start=float(trim[k]),
                              unit="N" if k < 3 else "N.m", min=-1e6, max=1e6,
                              description=f"trim-mean hub load {name[5:]} balanced by gravity, "
                              "fuselage drag and couples (bound from the Rotor's output)")
        mass = default_interface_mass()
        for k, name in enumerate(IMASS_NAMES):
            model_names.append(name)
            i, j = divmod(k, 6)
            unit = "kg" if i < 3 and j < 3 else "kg.m2" if i >= 3 and j >= 3 else "kg.m"
            self.declare_real(name, causality="parameter", start=float(mass[i, j]), unit=unit,
                              min=-1e5, max=1e5,
                              description=f"rotor interface mass M_a[{i + 1},{j + 1}] at the hub"
                              + " (bound from the Rotor's imass.*; default the reference "
                              "rotor's rigid-body M_r; symmetric, positive semi-definite)")
        self.declare_real("exc.amplitude", causality="parameter", variability="tunable",
                          start=0.0, unit="N", min=0.0, max=1e6,
                          description="excitation amplitude added to input exc.component "
                          "(read as N.m for a hub moment); 0: no excitation")
        self.declare_integer("exc.component", causality="parameter", variability="tunable",
                             start=3, min=1, max=len(INPUTS),
                             description="excited input: 1..6 hub.Fx..hub.Mz, 7..10 act.u1..u4")
        self.declare_real("exc.frequency", causality="parameter", variability="tunable",
                          start=_DEFAULTS.Nb * _OMEGA, unit="rad/s", min=0.0, max=1e4,
                          description="excitation frequency (default Nb Omega = 4/rev)")
        self.declare_real("exc.phase", causality="parameter", variability="tunable", start=0.0,
                          unit="rad", min=-1e3, max=1e3,
                          description="excitation phase: amplitude sin(frequency t + phase)")
        self.u = np.zeros(len(INPUTS))
        for k, name in enumerate(INPUTS):
            is_hub = k < 6
            self.declare_real(
                name, causality="input", bind=("u", k),
                start=float(trim[k]) if is_hub else 0.0,
                unit=("N" if k < 3 else "N.m") if is_hub else "N",
                description=(f"hub load {name[4:]} the blades exert on the hub (H frame); start: "
                             "the default trim load") if is_hub else
                (f"force of actuator {name[5:]}, > 0 extends it (platform up, airframe down)"),
            )
        depends = model_names + list(INPUTS)
        self.y = self.declare_table("y", _output_rows(), causality="output", depends_on=depends,
                                    feedthrough=())
        # declared last, so that every earlier value reference stays that of the contract
        self.declare_integer("input_interpolation", causality="parameter", start=0,
                             min=min(INPUT_INTERPOLATION), max=max(INPUT_INTERPOLATION),
                             description="0: inputs held over the step (FMI default); 1: the "
                             "six hub loads hub.F*, hub.M* linear over the step from their "
                             "values at the previous communication point to the values set "
                             "for this step (for masters that set step-end inputs, such as an "
                             "iterative master; with step-start inputs this delays the hub "
                             "loads by one step); act.u* always held (zero-order hold of a "
                             "sampled-data controller)")
        #: hub loads at the previous communication point [N, N m] (the start of the ramp)
        self.hub_prev = np.zeros(N_RAMPED)
        #: input_interpolation == 1, read in setup()
        self._ramp = False
        # inputs, outputs and modal state in one contiguous vector (the FMU state)
        self.pack_state_arrays(STATE_ARRAYS)

    # ------------------------------------------------------------------ life cycle
    def setup(self) -> None:
        values = {name: self.values[name] for name in model_key_names()}
        resources = Path(self.resources) if self.resources else None
        self.ss = _cached_model(values, resources)
        self._simulators = {}
        mode = int(self.values["input_interpolation"])
        if mode not in INPUT_INTERPOLATION:
            raise ValueError(f"input_interpolation = {mode} is outside the valid range 0..1")
        self._ramp = mode == 1
        self.x = np.array(self.ss.x0, dtype=float)
        self.pack_state_arrays(STATE_ARRAYS)  # the state vector now holds x
        self.hub_prev[:] = self.u[:N_RAMPED]  # the ramp of the first step starts here
        # initial outputs: the core's output equation y = C x0 + D u + y_offset
        self.y[:] = self.ss.C @ self.x + self.ss.D @ self.u + self.ss.y_offset

    def step(self, current_time: float, step_size: float) -> bool | None:
        if not step_size > 0.0:
            return self.reject_step(f"step_size = {step_size!r} s is outside the valid range "
                                    "(0, inf)")
        sim = self._simulators.get(step_size)
        if sim is None:
            sim = self._simulator(step_size)
        v = self.values
        amplitude = v["exc.amplitude"]
        u = u_end = self.u  # held inputs: the same values at both ends
        if self._ramp:  # hub loads from the previous communication point's values
            u = self._u_step
            u[:N_RAMPED] = self.hub_prev
            u[N_RAMPED:] = self.u[N_RAMPED:]
        if amplitude != 0.0:
            if u is self.u:
                u = self._u_step
                u[:] = self.u
            u_end = self._u_end
            u_end[:] = self.u
            k, omega, phase = v["exc.component"] - 1, v["exc.frequency"], v["exc.phase"]
            u[k] += amplitude * math.sin(omega * current_time + phase)
            u_end[k] += amplitude * math.sin(omega * (current_time + step_size) + phase)
        sim.set_state(self.x)
        self.y[:] = sim.step(u, u_end)
        self.x[:] = sim.state
        self.hub_prev[:] = self.u[:N_RAMPED]
        return True

    def _simulator(self, step_size: float) -> FuselageSimulator:
        sim = self._simulators.get(step_size)
        if sim is not None:
            return sim
        for dt, cached in self._simulators.items():
            if abs(dt - step_size) <= STEP_TOLERANCE * dt:
                if len(self._simulators) < DISCRETISATION_CACHE_SIZE:
                    self._simulators[step_size] = cached  # an alias; the cache stays bounded
                return cached
        if len(self._simulators) >= DISCRETISATION_CACHE_SIZE:
            self._simulators.pop(next(iter(self._simulators)))
        sim = FuselageSimulator(self.ss, dt=step_size, hold="foh", x0=self.x)
        self._simulators[step_size] = sim
        return sim


def model_key_names() -> list[str]:
    """Names of the model-defining parameters, in :func:`model_key` order."""
    return [row[0] for row in MODEL_PARAMETERS] + list(TRIM_NAMES) + list(IMASS_NAMES)
