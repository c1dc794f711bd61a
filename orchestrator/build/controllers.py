"""Build recipe of the controller FMUs (issue 5): ``ImpController``, ``AcsrController``,
``HhcController``, their leg-force variants, and user state spaces.

Design at build time (``design="coupled"``, the default): the controllers are designed on the
coupled rotor + airframe Nb/rev transfer ``G_c`` from the actuator forces to the regulated
channels, computed once per process by the harmonic-balance reference (``reference.build_case``,
``solve_coupled`` with the co-simulation's fixed rotor trim, ``coupled_actuator_transfer``) at
``mu = 0.3`` (:func:`coupled_design`) and passed as ``design_transfer`` to the regulation
problem; the state-space design plant is then the case's bound fuselage (rotor interface mass,
isolated trim loads: the model the system file makes the Fuselage FMU build), so the plant hash
is that of the FMU's model.  Designs on the rigid interface mass are slowly unstable in the
coupled system (docs/controller.md section 11); ``design="rigid"`` gives them back.

Rigid design (``design="rigid"``): the design plant is the reference fuselage model
(:func:`fmus.fuselage.build_reference_fuselage`, rotor interface mass included) from the four
actuator forces ``act.u1..4`` to the regulated channels.  Default channels: the nine station
accelerations ``pilot``/``midcabin``/``rearcabin`` ``.ax .ay .az`` (``regulated="sensors"``,
``R > 0``).  The paper's formulation, the four leg forces ``act.f1..4`` (``regulated=
"leg_forces"``), is a build option: ``fmu_specs(regulated="leg_forces")`` gives
``ImpControllerLegForces``, ``AcsrControllerLegForces``, ``HhcControllerLegForces``
(``python -m orchestrator.build.controllers --regulated leg_forces --out dist``).

Each FMU gets ``controller.npz`` (:func:`fmus.controller.save_controller`: the minimal design
plant, weights, options; name-independent) and ``controller.json`` (sensor names and units,
plant hash, design parameters) in its resources; the provenance repeats the sensor list, the
plant hash and the fuselage options so that the orchestrator can check them against the wiring.

User controllers: :func:`build_user_controller` turns a python-control ``StateSpace`` into an
FMU with the same interface (``y[1..n]``, ``psi`` -> ``u[1..4]``).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import hashlib
import json
import math
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fmus.controller import (
    CommonParameters,
    Controller,
    DesignPlant,
    RegulationProblem,
    design_controller,
    from_statespace,
    regulation_problem,
    save_controller,
)
from fmus.controller.fmu_adapter import DEFAULT_STEPS, DESIGN_FILE, INFO_FILE, REFERENCE_DT
from fmus.controller.regulation import ACTUATORS, DEFAULT_RELATIVE_R, LEG_FORCES
from fmus.fmi.builder import BuildResult, FmuSpec, build_fmu
from fmus.fmi.model_description import Experiment

__all__ = [
    "CONTROLLER_FMUS",
    "DEFAULT_FORCE_LIMIT",
    "DEFAULT_SENSORS",
    "DISTURBANCE",
    "FmuAsController",
    "build_user_controller",
    "COUPLED_TRIMS",
    "DESIGNS",
    "DESIGN_MU",
    "CoupledDesign",
    "closed_loop_figure",
    "controller_spec",
    "coupled_design",
    "design_plant",
    "fmu_specs",
    "main",
    "sensor_unit",
    "step_costs",
    "transfer_hash",
    "NB5_SUFFIX",
    "STATION_VARIANTS",
    "station_sensors",
    "variant_specs",
]

#: controller package folder (copied into each FMU under a unique name)
CONTROLLER_PACKAGE = Path(__file__).resolve().parents[2] / "fmus" / "controller"
#: design-time modules the FMUs do not need (analysis, figures, benchmarks, test plant)
DESIGN_TIME_MODULES: tuple[str, ...] = (
    "figures.py", "benchmark.py", "closed_loop.py", "robustness.py", "loop_analysis.py",
    "synthesis_report.py", "example_plant.py",
)
#: default regulated channels: nine station accelerations [m/s^2]
DEFAULT_SENSORS: tuple[str, ...] = tuple(
    f"{station}.{axis}" for station in ("pilot", "midcabin", "rearcabin")
    for axis in ("ax", "ay", "az"))
#: default actuator force limit [N] per actuator
DEFAULT_FORCE_LIMIT = 20e3
#: model name -> (design kind, adapter class)
CONTROLLER_FMUS: dict[str, tuple[str, str]] = {
    "ImpController": ("imp", "ImpController"),
    "AcsrController": ("acsr", "AcsrController"),
    "HhcController": ("hhc", "HhcController"),
}
_KIND_CLASS = {"imp": "ImpController", "acsr": "AcsrController", "hhc": "HhcController"}

_HUB_UNITS = {"x": "m", "y": "m", "z": "m", "rx": "rad", "ry": "rad", "rz": "rad",
              "vx": "m/s", "vy": "m/s", "vz": "m/s", "wx": "rad/s", "wy": "rad/s",
              "wz": "rad/s", "ax": "m/s2", "ay": "m/s2", "az": "m/s2", "alx": "rad/s2",
              "aly": "rad/s2", "alz": "rad/s2"}


def sensor_unit(name: str) -> str | None:
    """Unit of a fuselage output by its contract name (``None`` if unknown)."""
    head, _, tail = name.rpartition(".")
    if head == "hub":
        return _HUB_UNITS.get(tail)
    if tail in ("ax", "ay", "az"):
        return "m/s2"
    if head == "act":
        return {"f": "N", "d": "m", "u": "N"}.get(tail[:1])
    if head == "trans":
        return {"F": "N", "M": "N.m"}.get(tail[:1])
    return None


def _build_plant(options: dict[str, Any]) -> DesignPlant:
    from fmus.fuselage import FuselageOptions, build_reference_fuselage

    return DesignPlant.from_model(build_reference_fuselage(FuselageOptions(**options))
                                  .state_space)


@functools.lru_cache(maxsize=4)
def _reference_plant(options_key: tuple) -> DesignPlant:
    return _build_plant(dict(options_key))


def design_plant(**fuselage_options: Any) -> DesignPlant:
    """The full design plant: the reference fuselage model (interface mass included).

    Parameters
    ----------
    **fuselage_options
        :class:`fmus.fuselage.FuselageOptions` fields (e.g. ``Nb=5``); default the reference.
    """
    key = tuple(sorted(fuselage_options.items()))
    try:
        hash(key)
    except TypeError:                 # e.g. an interface-mass array: not cached
        return _build_plant(fuselage_options)
    return _reference_plant(key)


#: advance ratio [-] of the default coupled design (stable for mu = 0.1..0.4, controller.md s. 11)
DESIGN_MU = 0.3
#: design choices: coupled rotor + airframe transfer G_c, or the rigid-interface-mass fuselage
DESIGNS: tuple[str, ...] = ("coupled", "rigid")
#: rotor trim of the coupled baseline about which G_c is computed
COUPLED_TRIMS: tuple[str, ...] = ("fixed", "coupled")


def transfer_hash(transfer: np.ndarray, channels: Sequence[str], omega: float) -> str:
    """SHA-256 (hex) of a design transfer: complex128 matrix (C order), channels, frequency.

    Parameters
    ----------
    transfer : (p, 4) complex array
        Transfer from ``act.u1..4`` [N] to the channels [SI].
    channels : sequence of str
        Row names, in order.
    omega : float
        Frequency of the transfer [rad/s].
    """
    h = hashlib.sha256()
    a = np.ascontiguousarray(transfer, dtype=np.complex128)
    h.update(str(a.shape).encode())
    h.update(a.tobytes())
    h.update("\n".join(channels).encode())
    h.update(f"\x00{float(omega)!r}".encode())
    return h.hexdigest()


@dataclasses.dataclass(frozen=True)
class CoupledDesign:
    """Coupled Nb/rev transfer ``G_c`` of the reference case and its bound fuselage plant.

    Attributes
    ----------
    mu : float
        Advance ratio of the case [-].
    trim : {"fixed", "coupled"}
        Rotor trim of the coupled baseline (``"fixed"``: isolated trim, as in the co-simulation).
    channels : tuple of str
        Rows of :attr:`transfer` (fuselage output names).
    transfer : (p, 4) complex array
        ``G_c`` from ``act.u1..4`` [N] to the channels [SI units of the channels per N].
    plant : DesignPlant
        The case's fuselage (``case.fuselage.state_space``), minimal realisation not applied.
    Nb : int
        Number of blades [-].
    Omega : float
        Rotor speed of the case [rad/s].
    seconds : float
        Wall time of the case, baseline and transfer [s].
    """

    mu: float
    trim: str
    channels: tuple[str, ...]
    transfer: np.ndarray = dataclasses.field(repr=False)
    plant: DesignPlant = dataclasses.field(repr=False)
    Nb: int
    Omega: float
    seconds: float

    @property
    def omega_d(self) -> float:
        """Frequency of :attr:`transfer`, ``Nb * Omega`` [rad/s]."""
        return self.Nb * self.Omega

    def matrix(self, sensors: Sequence[str]) -> np.ndarray:
        """Rows of ``G_c`` for ``sensors`` in that order, (len(sensors), 4) complex."""
        missing = [s for s in sensors if s not in self.channels]
        if missing:
            raise ValueError(f"sensors: '{missing[0]}' is not among the channels of the coupled "
                             f"transfer ({', '.join(self.channels)})")
        return self.transfer[[self.channels.index(s) for s in sensors]].copy()

    def hash(self, sensors: Sequence[str]) -> str:
        """:func:`transfer_hash` of the rows for ``sensors``."""
        return transfer_hash(self.matrix(sensors), list(sensors), self.omega_d)


@functools.lru_cache(maxsize=4)
def _coupled_design_cached(mu: float, trim: str, channels: tuple[str, ...], n_blades: int,
                           options_key: tuple) -> CoupledDesign:
    from reference import (
        CoupledOptions,
        build_case,
        coupled_actuator_transfer,
        solve_coupled,
    )

    t0 = time.perf_counter()
    case = build_case(mu, n_blades=n_blades, fuselage_options=dict(options_key) or None)
    base = solve_coupled(case=case, options=CoupledOptions(trim=trim))
    G = np.asarray(coupled_actuator_transfer(case, base, list(channels)), dtype=complex)
    G.setflags(write=False)
    return CoupledDesign(mu=float(mu), trim=trim, channels=channels, transfer=G,
                         plant=DesignPlant.from_model(case.fuselage.state_space),
                         Nb=int(case.params.Nb), Omega=float(case.params.Omega),
                         seconds=time.perf_counter() - t0)


def coupled_design(mu: float = DESIGN_MU, *, trim: str = "fixed",
                   channels: Sequence[str] | None = None, n_blades: int = 4,
                   **fuselage_options: Any) -> CoupledDesign:
    """The coupled transfer ``G_c`` of the reference case at ``mu`` (cached in the process).

    Runs ``reference.build_case(mu)``, ``reference.solve_coupled(case=case,
    options=CoupledOptions(trim=trim))`` and ``reference.coupled_actuator_transfer`` for all
    ``channels`` in one call (about 4-10 s on one core; the number of channels hardly matters).

    Parameters
    ----------
    mu : float
        Advance ratio [-] (valid range that of ``RotorParameters``).
    trim : {"fixed", "coupled"}
        Rotor trim of the baseline: ``"fixed"`` (isolated trim, like the co-simulation's Rotor
        FMU) or ``"coupled"`` (re-trimmed in the coupled system).
    channels : sequence of str, optional
        Fuselage outputs; default ``act.f1..4`` followed by :data:`DEFAULT_SENSORS`.
    n_blades : int
        Nb [-].
    **fuselage_options
        Extra :class:`fmus.fuselage.FuselageOptions` fields of the case (hashable values).
    """
    if trim not in COUPLED_TRIMS:
        raise ValueError(f"trim = {trim!r} is outside the valid set {', '.join(COUPLED_TRIMS)}")
    channels = tuple(channels) if channels is not None else (*LEG_FORCES, *DEFAULT_SENSORS)
    key = tuple(sorted(fuselage_options.items()))
    try:
        hash(key)
    except TypeError as err:
        raise ValueError("fuselage_options of a coupled design must have hashable values "
                         "(numbers, strings); give arrays through design='rigid'") from err
    return _coupled_design_cached(float(mu), trim, channels, int(n_blades), key)


def _options_record(options: dict[str, Any]) -> dict[str, Any]:
    from fmus.fuselage import FuselageOptions

    record = {}
    for f in dataclasses.fields(FuselageOptions):
        value = options.get(f.name, getattr(FuselageOptions(), f.name))
        record[f.name] = value.tolist() if isinstance(value, np.ndarray) else value
    return record


def _write_resources(ctrl: Controller, folder: Path, info: dict[str, Any]) -> dict[str, Path]:
    folder.mkdir(parents=True, exist_ok=True)
    save_controller(ctrl, folder / DESIGN_FILE)
    (folder / INFO_FILE).write_text(json.dumps(info, indent=2), encoding="utf-8")
    return {DESIGN_FILE: folder / DESIGN_FILE, INFO_FILE: folder / INFO_FILE}


def _common_record(c: CommonParameters) -> dict[str, float]:
    return {"Nb": c.Nb, "Omega": c.Omega, "dt": c.dt, "omega_d": c.omega_d,
            "force_limit": c.force_limit}


def controller_spec(kind: str, *, regulated: str = "sensors",
                    sensors: Sequence[str] | None = None, model_name: str | None = None,
                    common: CommonParameters | None = None, R_relative: float | None = None,
                    delay: int = 1, target: str = "continuous",
                    work_dir: str | Path | None = None,
                    fuselage_options: dict[str, Any] | None = None, design: str = "coupled",
                    mu: float = DESIGN_MU, coupled_trim: str = "fixed",
                    **design_options: Any) -> FmuSpec:
    """Design one controller and return its :class:`FmuSpec`.

    Parameters
    ----------
    kind : {"imp", "acsr", "hhc"}
        Controller design.
    regulated : {"sensors", "leg_forces"}
        Regulated channels: the station accelerations (default) or the paper's leg forces.
    sensors : sequence of str, optional
        Sensor outputs of the fuselage (default :data:`DEFAULT_SENSORS` for ``"sensors"``,
        ``act.f1..4`` for ``"leg_forces"``).
    model_name : str, optional
        Default ``ImpController`` etc., with the suffix ``LegForces`` for ``"leg_forces"``.
    common : CommonParameters, optional
        Default: Nb = 4, Omega = 44.4 rad/s, dt = 2 deg of azimuth, force limit 20 kN.
    R_relative : float, optional
        Control weight relative to ``trace(G^H W G) / 4`` [-]; default 1e-3 for
        ``"sensors"``, 0 for ``"leg_forces"``.
    delay : int
        Loop delay of the design [steps] (1: Jacobi master).
    target : {"continuous", "sampled"}
        What the design regulates (docs/controller.md section 8): ``"continuous"`` (default)
        the Nb/rev fundamental of the continuous vibration (the sampled loop corrected by the
        airframe model's aliasing of the held command), ``"sampled"`` the Nb/rev phasor of
        the samples the controller reads.  The samples of a station with a large direct
        feed-through from the held actuator force are not its vibration (cg x 0.26 g in the
        samples, 0.018 g continuous at mu = 0.3 with a "sampled" IMP; docs/verify_imp.md).
    work_dir : path, optional
        Folder for the resource files (default: a new temporary folder).
    fuselage_options : dict, optional
        :class:`fmus.fuselage.FuselageOptions` fields of the design plant (``"coupled"``: extra
        fields of the reference case, hashable values only).
    design : {"coupled", "rigid"}
        ``"coupled"`` (default): design on the coupled rotor + airframe transfer ``G_c`` at
        ``mu`` (:func:`coupled_design`), state-space plant the case's bound fuselage;
        ``"rigid"``: design on the fuselage with the rotor as a rigid interface mass
        (:func:`design_plant`; slowly unstable in the coupled system).
    mu : float
        Advance ratio of the coupled design [-] (default 0.3).
    coupled_trim : {"fixed", "coupled"}
        Rotor trim of the coupled baseline (default ``"fixed"``, as in the co-simulation).
    **design_options
        Options of the design function (``time_constant_revs``, ``n_average_revs``,
        ``alpha``, ``settle_revs``, ...).
    """
    if kind not in _KIND_CLASS:
        raise ValueError(f"kind = {kind!r} is outside the valid set imp, acsr, hhc")
    if design not in DESIGNS:
        raise ValueError(f"design = {design!r} is outside the valid set {', '.join(DESIGNS)}")
    fuselage_options = dict(fuselage_options or {})
    common = common or CommonParameters(dt=REFERENCE_DT, force_limit=DEFAULT_FORCE_LIMIT)
    if sensors is None:
        sensors = DEFAULT_SENSORS if regulated == "sensors" else LEG_FORCES
    sensors = tuple(sensors)
    if R_relative is None:
        R_relative = DEFAULT_RELATIVE_R if regulated == "sensors" else 0.0
    coupled: CoupledDesign | None = None
    transfer: dict[str, Any] = {}
    if design == "coupled":
        channels = (*LEG_FORCES, *DEFAULT_SENSORS)
        channels += tuple(s for s in sensors if s not in channels)
        coupled = coupled_design(mu, trim=coupled_trim, channels=channels, n_blades=common.Nb,
                                 **fuselage_options)
        if abs(common.Omega - coupled.Omega) > 1e-12 * coupled.Omega:
            raise ValueError(f"common.Omega = {common.Omega:.6g} rad/s differs from the coupled "
                             f"case's Omega = {coupled.Omega:.6g} rad/s (valid: equal)")
        plant = coupled.plant
        transfer = {"design_transfer": coupled.matrix(sensors),
                    "design_omega": coupled.omega_d}
    else:
        plant = design_plant(**fuselage_options)
    if len(sensors) < len(ACTUATORS):
        problem = _underdetermined_problem(plant, sensors, common, delay, target,
                                           float(R_relative), transfer)
    else:
        probe = regulation_problem(plant, regulated=regulated, sensors=sensors, common=common,
                                   delay=delay, target=target, R=0.0, **transfer)
        G = probe.effective_matrix()
        m = len(probe.actuators)
        scale = float(np.real(np.trace(G.conj().T @ probe.W @ G))) / m
        problem = regulation_problem(plant, regulated=regulated, sensors=sensors, common=common,
                                     delay=delay, target=target,
                                     R=float(R_relative) * scale * np.eye(m), **transfer)
    ctrl = design_controller(kind, problem, **design_options)
    name = model_name or _KIND_CLASS[kind] + ("LegForces" if regulated == "leg_forces" else "")
    from fmus.controller.storage import read_provenance

    folder = Path(work_dir) if work_dir else Path(tempfile.mkdtemp(prefix="acsr_ctrl_"))
    folder = folder / name
    info: dict[str, Any] = {"kind": type(ctrl).__name__, "design_kind": kind,
                            "regulated": regulated, "sensors": list(problem.sensors),
                            "sensor_units": [sensor_unit(s) for s in problem.sensors],
                            "plant_hash": problem.plant_hash, "common": _common_record(common),
                            "delay": int(delay), "target": target,
                            "R_relative": float(R_relative), "design": design}
    if coupled is not None:
        info["coupled"] = {"mu": coupled.mu, "trim": coupled.trim, "Nb": coupled.Nb,
                           "Omega": coupled.Omega, "omega": coupled.omega_d,
                           "transfer_sha256": coupled.hash(sensors),
                           "transfer_channels": list(sensors),
                           "built_by": "reference.coupled_actuator_transfer(build_case(mu), "
                                       "solve_coupled(case, CoupledOptions(trim)), channels)"}
    files = _write_resources(ctrl, folder, info)
    info["options"] = read_provenance(files[DESIGN_FILE])["options"]
    (folder / INFO_FILE).write_text(json.dumps(info, indent=2), encoding="utf-8")
    provenance = {
        "controller": info["kind"], "regulated": regulated, "sensors": info["sensors"],
        "sensor_units": info["sensor_units"], "plant_hash": problem.plant_hash,
        "design": design,
        "design_plant": (
            "reference.build_case(mu).fuselage (rotor interface mass and isolated trim loads, "
            "as bound by the system file)" if coupled is not None else
            "fmus.fuselage.build_reference_fuselage (interface mass included)")
        + f", minimal realisation: {problem.plant.n_states} states of {plant.n_states}",
        "fuselage_options": (dict(fuselage_options) if coupled is not None
                             else _options_record(fuselage_options)),
        "common": info["common"],
        "delay": int(delay), "target": target, "R_relative": float(R_relative),
        "options": info["options"],
    }
    if coupled is not None:
        provenance["coupled"] = info["coupled"]
    return FmuSpec(
        model_name=name,
        adapter=f"controller.fmu_adapter:{_KIND_CLASS[kind]}",
        packages={"controller": CONTROLLER_PACKAGE},
        resource_files=files,
        provenance=provenance,
        experiment=Experiment(0.0, DEFAULT_STEPS * common.dt, common.dt),
        exclude=DESIGN_TIME_MODULES,
        # the discrete design holds for one communication step (re-discretised once if the
        # first step differs from dt; later changes are refused)
        variable_step=False,
    )


def _underdetermined_problem(plant: DesignPlant, sensors: Sequence[str],
                             common: CommonParameters, delay: int, target: str,
                             R_relative: float, transfer: dict[str, Any]) -> RegulationProblem:
    """Regulation problem with fewer regulated channels than the four actuators.

    :func:`fmus.controller.regulation_problem` refuses ``p < m`` (``G^H W G`` is then singular);
    with a positive control weight ``R = R_relative trace(G^H W G)/m I`` the weighted
    least-squares solution ``(G^H W G + R)^-1 G^H W`` is unique.  The problem is assembled
    here exactly as that factory does (sub-plant, minimal realisation, ``W = I``) and checked
    by :meth:`RegulationProblem.gains`.
    """
    if not R_relative > 0.0:
        raise ValueError(f"R_relative = {R_relative} is outside the valid range (0, inf) for "
                         f"{len(sensors)} regulated channels and {len(ACTUATORS)} actuators "
                         "(R > 0 makes the solution unique)")
    sub = plant.select(ACTUATORS, tuple(sensors)).minimal()
    p, m = len(sensors), len(ACTUATORS)
    W = np.eye(p)
    probe = RegulationProblem(sub, plant.model_hash(), tuple(sensors), ACTUATORS, W,
                              np.zeros((m, m)), common, delay, target, **transfer)
    G = probe.effective_matrix()
    scale = float(np.real(np.trace(G.conj().T @ W @ G))) / m
    problem = dataclasses.replace(probe, R=R_relative * scale * np.eye(m))
    problem.gains()  # raises if G^H W G + R is singular
    return problem


def fmu_specs(regulated: str = "sensors", work_dir: str | Path | None = None,
              **kwargs: Any) -> list[FmuSpec]:
    """The three controller FMUs of one choice of regulated channels.

    ``fmu_specs()``: ``ImpController``, ``AcsrController``, ``HhcController`` (station
    accelerations); ``fmu_specs("leg_forces")``: the ``...LegForces`` variants.  Further
    keywords go to :func:`controller_spec` (e.g. ``design="rigid"``, ``mu=0.2``); the coupled
    transfer is computed once per process and shared by all of them.
    """
    work = Path(work_dir) if work_dir else Path(tempfile.mkdtemp(prefix="acsr_ctrl_"))
    return [controller_spec(kind, regulated=regulated, work_dir=work, **kwargs)
            for kind in ("imp", "acsr", "hhc")]


#: model-name suffix of the 5-blade designs (``ImpController_nb5`` ...)
NB5_SUFFIX = "_nb5"
#: sensor-station variants of IMP (paper Figs. 13/14): station -> model name
STATION_VARIANTS: dict[str, str] = {"midcabin": "ImpControllerMidcabin",
                                    "rearcabin": "ImpControllerRearcabin"}


def station_sensors(station: str) -> tuple[str, ...]:
    """The three acceleration channels ``<station>.ax .ay .az`` of one airframe station."""
    if station not in STATION_VARIANTS:
        raise ValueError(f"station = {station!r} is outside the valid set "
                         f"{', '.join(STATION_VARIANTS)}")
    return tuple(f"{station}.{axis}" for axis in ("ax", "ay", "az"))


def variant_specs(work_dir: str | Path | None = None, *, blades: Sequence[int] = (5,),
                  stations: Sequence[str] = tuple(STATION_VARIANTS),
                  **kwargs: Any) -> list[FmuSpec]:
    """The controller variants of the paper study (issue 8), all on the coupled transfer.

    * ``ImpController_nb5``, ``AcsrController_nb5``, ``HhcController_nb5`` (one per entry of
      ``blades``, suffix ``_nb<Nb>``): the nine cabin channels, designed at ``Nb``/rev on the
      ``Nb``-blade coupled transfer ``G_c`` (``coupled_design(n_blades=Nb)``), ``Nb`` in their
      common parameters; the plant hash is that of the ``Nb``-blade case's fuselage.
    * ``ImpControllerMidcabin``, ``ImpControllerRearcabin``: 4 blades, IMP regulating the three
      accelerations of one station only (paper Figs. 13/14).  Three channels for four
      actuators: the regulation problem alone has a one-parameter family of exact solutions;
      the control weight ``R = R_relative trace(G^H W G)/4 I`` with ``R_relative = 1e-3``
      (:data:`fmus.controller.regulation.DEFAULT_RELATIVE_R`, the default of the nine-channel
      designs) makes it unique (close to the least-force exact solution).  Recorded in the
      FMU's ``controller.json`` (``R_relative``, ``sensors``, ``target``) and provenance.
      Designed for target ``"sampled"`` (unless ``target`` is given): the mid-cabin design
      for target ``"continuous"`` did not settle in the coupled co-simulation.

    Parameters
    ----------
    work_dir : path, optional
        Scratch folder of the resources.
    blades : sequence of int
        Blade counts of the multi-blade designs (each 2..8, not 4: the 4-blade designs are
        :func:`fmu_specs`).
    stations : sequence of str
        Stations of the single-station IMP variants (keys of :data:`STATION_VARIANTS`).
    **kwargs
        Further :func:`controller_spec` keywords (e.g. ``mu``).
    """
    work = Path(work_dir) if work_dir else Path(tempfile.mkdtemp(prefix="acsr_ctrl_"))
    specs = []
    for nb in blades:
        if int(nb) != nb or not 2 <= nb <= 8 or nb == 4:
            raise ValueError(f"blades = {nb} is outside the valid range 2..8 without 4 (the "
                             "4-blade designs are fmu_specs())")
        common = CommonParameters(Nb=int(nb), dt=REFERENCE_DT, force_limit=DEFAULT_FORCE_LIMIT)
        for kind in ("imp", "acsr", "hhc"):
            specs.append(controller_spec(kind, common=common, work_dir=work,
                                         model_name=f"{_KIND_CLASS[kind]}_nb{int(nb)}",
                                         **kwargs))
    # target "sampled" unless given: with target "continuous" the mid-cabin design did not
    # settle in the coupled co-simulation (study of 2026-12-13: midcabin z rose to 0.86 g at
    # mu = 0.3, the steady-state test failing at every mu), the rear-cabin one did
    station_options = {"target": "sampled", **kwargs}
    for station in stations:
        specs.append(controller_spec("imp", sensors=station_sensors(station), work_dir=work,
                                     model_name=STATION_VARIANTS[station],
                                     R_relative=DEFAULT_RELATIVE_R, **station_options))
    return specs


def build_user_controller(sys: Any, sensors: Sequence[str], out: str | Path, *,
                          model_name: str = "UserController",
                          common: CommonParameters | None = None, plant_hash: str | None = None,
                          sensor_units: Sequence[str | None] | None = None,
                          design: str = "coupled") -> BuildResult:
    """Build ``<out>/<model_name>.fmu`` from a python-control ``StateSpace``.

    Parameters
    ----------
    sys : control.StateSpace
        Controller from the sensors (inputs, in ``sensors`` order) to the four actuator
        force commands [N] (outputs); continuous (discretised at ``common.dt``, ZOH) or
        discrete with ``dt`` equal to ``common.dt``.
    sensors : sequence of str
        Fuselage outputs feeding ``y[1..n]``.
    out : path
        Output folder.
    model_name : str
        Model name of the FMU.
    common : CommonParameters, optional
        Default: Nb = 4, Omega = 44.4 rad/s, dt = 2 deg of azimuth, force limit 20 kN.
    plant_hash : str, optional
        Hash of the plant the controller was designed on; default that of the built-in
        controllers of ``design``.
    design : {"coupled", "rigid"}
        Which built-in design plant the default ``plant_hash`` refers to: the coupled case's
        bound fuselage (:func:`coupled_design`, default; the system file's model) or
        :func:`design_plant`.
    sensor_units : sequence, optional
        Units of the sensors; default from their contract names.
    """
    common = common or CommonParameters(dt=REFERENCE_DT, force_limit=DEFAULT_FORCE_LIMIT)
    if design not in DESIGNS:
        raise ValueError(f"design = {design!r} is outside the valid set {', '.join(DESIGNS)}")
    if plant_hash is None:
        plant = coupled_design().plant if design == "coupled" else design_plant()
        plant_hash = plant.model_hash()
    ctrl = from_statespace(sys, list(sensors), common=common, plant_hash=plant_hash)
    units = list(sensor_units) if sensor_units is not None else [sensor_unit(s) for s in sensors]
    if len(units) != len(sensors):
        raise ValueError(f"sensor_units has {len(units)} entries, expected {len(sensors)}")
    continuous = ctrl._continuous is not None
    info = {"kind": "StateSpaceController", "design_kind": "user", "regulated": "user",
            "sensors": list(sensors), "sensor_units": units, "plant_hash": plant_hash,
            "common": _common_record(common), "continuous": continuous,
            "n_states": int(ctrl.A.shape[0])}
    with tempfile.TemporaryDirectory(prefix="acsr_user_ctrl_") as tmp:
        files = _write_resources(ctrl, Path(tmp), info)
        spec = FmuSpec(
            model_name=model_name,
            adapter="controller.fmu_adapter:UserController",
            packages={"controller": CONTROLLER_PACKAGE},
            resource_files=files,
            provenance={"controller": "StateSpaceController (user)", "sensors": list(sensors),
                        "sensor_units": units, "plant_hash": plant_hash,
                        "common": info["common"], "continuous": continuous,
                        "n_states": info["n_states"]},
            experiment=Experiment(0.0, DEFAULT_STEPS * common.dt, common.dt),
            exclude=DESIGN_TIME_MODULES,
            variable_step=False,  # a discrete (or discretised) design holds for one step
        )
        return build_fmu(spec, out)


def step_costs(fmu: str | Path, repeats: int = 3000) -> dict[str, float]:
    """CPU time of one step of a controller FMU through fmpy and of its core alone [us].

    One FMU step: set ``y[1..n]`` and ``psi``, ``fmi2DoStep``, get ``u[1..4]`` (constant
    inputs ``y = 0.1``, ``psi = 0.3``), through fmpy's list wrappers and with preallocated
    ctypes arrays (:func:`fmus.fmi.bench.time_fmu_step`).  Core step: ``Controller.step`` of
    the FMU's stored design with the same inputs (:func:`fmus.fmi.bench.time_callable`).
    """
    import zipfile

    from fmus.controller import load_controller
    from fmus.fmi.bench import time_callable, time_fmu_step

    with zipfile.ZipFile(fmu) as archive, tempfile.TemporaryDirectory() as tmp:
        archive.extract(f"resources/{DESIGN_FILE}", tmp)
        archive.extract(f"resources/{INFO_FILE}", tmp)
        info = json.loads((Path(tmp) / "resources" / INFO_FILE).read_text())
        core = load_controller(Path(tmp) / "resources" / DESIGN_FILE)
    core.enabled = True
    n = len(info["sensors"])
    y = np.full(n, 0.1)
    inputs = {f"y[{i + 1}]": 0.1 for i in range(n)} | {"psi": 0.3}
    outputs = [f"u[{i + 1}]" for i in range(4)]
    dt = float(info["common"]["dt"])
    lists = time_fmu_step(fmu, inputs, outputs, step_size=dt, repeats=repeats)
    raw = time_fmu_step(fmu, inputs, outputs, step_size=dt, repeats=repeats, raw=True)
    core_us = time_callable(lambda: core.step(y, 0.3), repeats)
    return {"core_us": core_us, "fmu_us": lists, "raw_fmu_us": raw,
            "overhead_us": lists - core_us, "raw_overhead_us": raw - core_us}


class FmuAsController:
    """A controller FMU instance behind the core's ``step(y, psi)`` / ``enabled`` interface."""

    def __init__(self, instance: Any, n_sensors: int, step: float) -> None:
        self.instance, self.step_size = instance, step
        self.names = [f"y[{i + 1}]" for i in range(n_sensors)]
        self._enabled = True

    @property
    def enabled(self) -> bool:
        return self._enabled

    @enabled.setter
    def enabled(self, value: bool) -> None:
        self._enabled = bool(value)
        self.instance.set_values({"enabled": self._enabled})

    def step(self, y: np.ndarray, psi: float) -> np.ndarray:
        self.instance.set_values({**dict(zip(self.names, y, strict=True)), "psi": psi})
        self.instance.step(self.step_size)
        return np.array(self.instance.get("u[1]", "u[2]", "u[3]", "u[4]"))


#: 4/rev hub loads of the controller verification (docs/controller.md) [N, N m]
DISTURBANCE = {"hub.Fx": 500.0, "hub.Fy": 500.0 * np.exp(0.7j), "hub.Fz": 1000.0,
               "hub.Mx": 2000.0j, "hub.My": 2000.0 * np.exp(-1.2j), "hub.Mz": 500.0 * np.exp(2j)}


def closed_loop_figure(fmu_dir: str | Path, path: str | Path, revs_before: int = 5,
                       revs_after: int = 30) -> dict[str, Any]:
    """Plot each controller FMU (stepped by fmpy) in the sampled loop with the reference
    fuselage and 4/rev hub loads :data:`DISTURBANCE`; engaged after ``revs_before``.

    Returns the 4/rev amplitudes [g] of the nine station accelerations in the last baseline
    and the last controlled revolution per FMU.  Only for rigid-mass designs
    (``design="rigid"``): a design on the coupled transfer is not meant for, and not stable on,
    the fuselage with a rigid interface mass (docs/controller.md section 11).
    """
    import zipfile

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fmus.controller.closed_loop import DisturbedPlant, simulate
    from fmus.controller.harmonic_analysis import fit_phasor
    from fmus.fmi.runner import FmuInstance

    g = 9.80665
    spr = round(2 * math.pi / (44.4 * REFERENCE_DT))
    n = spr * (revs_before + revs_after)
    dp = DisturbedPlant(design_plant(), DISTURBANCE, 4 * 44.4, REFERENCE_DT,
                        outputs=DEFAULT_SENSORS)
    for name in ("ImpController", "AcsrController", "HhcController"):
        with zipfile.ZipFile(Path(fmu_dir) / f"{name}.fmu") as archive:
            info = json.loads(archive.read(f"resources/{INFO_FILE}"))
        if info.get("design", "rigid") != "rigid":
            raise ValueError(f"design = {info['design']!r} of {name}.fmu is outside the valid "
                             "set rigid of closed_loop_figure (the loop is the fuselage alone)")
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True)
    summary: dict[str, Any] = {}
    for col, name in enumerate(("ImpController", "AcsrController", "HhcController")):
        with FmuInstance(Path(fmu_dir) / f"{name}.fmu") as inst:
            inst.initialize()
            res = simulate(dp, FmuAsController(inst, len(DEFAULT_SENSORS), REFERENCE_DT), n,
                           sensors=DEFAULT_SENSORS, engage_step=spr * revs_before, Omega=44.4)
        revs = res.t * 44.4 / (2 * math.pi)
        th = 4.0 * res.psi
        base = slice(spr * (revs_before - 1), spr * revs_before)
        summary[name] = {
            "baseline_g": (np.abs(fit_phasor(res.y[base], th[base])) / g).tolist(),
            "controlled_g": (np.abs(fit_phasor(res.y[-spr:], th[-spr:])) / g).tolist(),
            "force_N": np.abs(fit_phasor(res.u[-spr:], th[-spr:])).tolist()}
        for station in ("pilot.az", "rearcabin.az", "midcabin.ax"):
            axes[0, col].plot(revs, res.output(station) / g, lw=0.6, label=station)
        for i in range(4):
            axes[1, col].plot(revs, res.u[:, i] / 1e3, lw=0.6, label=f"u[{i + 1}]")
        axes[0, col].set_title(f"{name}.fmu (fmpy), engaged at rev {revs_before}")
        axes[1, col].set_xlabel("revolutions")
    axes[0, 0].set_ylabel("station acceleration [g]")
    axes[1, 0].set_ylabel("actuator command [kN]")
    axes[0, 0].legend(loc="upper right", fontsize=8)
    axes[1, 0].legend(loc="upper right", fontsize=8, ncol=2)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return summary


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m orchestrator.build.controllers [--regulated leg_forces] [--out dist]
    [--bench]``."""
    from fmus.fmi.builder import build_all

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--regulated", choices=("sensors", "leg_forces"), default="sensors")
    parser.add_argument("--design", choices=DESIGNS, default="coupled",
                        help="design on the coupled rotor + airframe transfer (default) or on "
                        "the fuselage with a rigid rotor mass")
    parser.add_argument("--mu", type=float, default=DESIGN_MU,
                        help="advance ratio of the coupled design (default 0.3)")
    parser.add_argument("--out", default="dist")
    parser.add_argument("--bench", action="store_true",
                        help="also time one doStep of each built FMU (CPU us)")
    parser.add_argument("--figure", help="also plot the FMUs in the loop with the fuselage "
                        "(PNG; station-acceleration, rigid design only)")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    specs = fmu_specs(args.regulated, design=args.design, mu=args.mu)
    print(f"designed {len(specs)} controllers ({args.design}) in "
          f"{time.perf_counter() - t0:.1f} s")
    results = build_all(specs, args.out)
    for result in results:
        print(f"built {result.path}")
    if args.bench:
        print(f"{'FMU':<26} {'core':>6} {'FMU lists':>10} {'overhead':>9} {'FMU ctypes':>11} "
              f"{'overhead':>9}  (CPU us per step)")
        for result in results:
            r = step_costs(result.path)
            print(f"{result.path.stem:<26} {r['core_us']:6.1f} {r['fmu_us']:10.1f} "
                  f"{r['overhead_us']:9.1f} {r['raw_fmu_us']:11.1f} {r['raw_overhead_us']:9.1f}")
    if args.figure:
        summary = closed_loop_figure(args.out, args.figure)
        print(f"plot: {args.figure}")
        for name, entry in summary.items():
            print(f"{name}: 4/rev [g] baseline max {max(entry['baseline_g']):.3f}, controlled "
                  f"max {max(entry['controlled_g']):.3f}; forces [N] "
                  + " ".join(f"{f:.0f}" for f in entry["force_N"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
