"""From the command line's ``--mu``, ``--controller``, ``--blades`` to a case SSP.

Every user mistake is found here, before any FMU is initialised: the system file is loaded and
checked (:func:`orchestrator.ssp.load_system`), the advance ratio and blade count are range
checked, the controller is resolved (a built-in name, ``none``, or a path to an FMU) and its
recorded sensor list and plant hash are checked against the system.  Only then is the Rotor
initialised alone for its trim outputs (:mod:`.rotor_trim`), which are bound into the Fuselage
of the case's own SSP (a plain SSP: the swapped controller is one changed component).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from orchestrator.ssp import ComponentSpec, SystemStructure, load_system, write_ssp

from .controller_record import ControllerRecord, read_controller_record
from .description import CONTROLLER, FUSELAGE, IMASS, ROTOR, TRIM_LOADS, helicopter_connections
from .errors import CaseError
from .rotor_trim import rotor_initial_outputs

#: Built-in controller names -> FMU file next to the system file.
CONTROLLERS: dict[str, str] = {"imp": "ImpController.fmu", "acsr": "AcsrController.fmu",
                               "hhc": "HhcController.fmu"}
#: Valid advance ratios [-] (DESIGN.md section 6).
MU_RANGE = (0.0, 0.5)
#: Valid blade counts (the Fuselage's and controllers' declared range).
BLADES_RANGE = (2, 8)


@dataclass(frozen=True)
class ResolvedController:
    """The controller of a case: ``record`` is None for ``none`` (the system's controller
    then stays disabled throughout)."""

    name: str
    record: ControllerRecord | None


def check_mu(mu: float) -> float:
    """Advance ratio in ``MU_RANGE``, else CaseError."""
    lo, hi = MU_RANGE
    if not (lo <= mu <= hi):  # also refuses NaN
        raise CaseError(f"mu = {mu} is outside the valid range {lo:g}..{hi:g}")
    return float(mu)


def check_blades(nb: int) -> int:
    """Blade count in ``BLADES_RANGE``, else CaseError."""
    lo, hi = BLADES_RANGE
    if not lo <= nb <= hi:
        raise CaseError(f"blades = {nb} is outside the valid range {lo}..{hi}")
    return int(nb)


def _system_controller_record(system: SystemStructure) -> ControllerRecord:
    if CONTROLLER not in system.components:
        raise CaseError(f"system '{system.source}' has no component '{CONTROLLER}': not a "
                        "helicopter system of this project (components: "
                        f"{', '.join(system.components)})")
    return read_controller_record(system.components[CONTROLLER].fmu_path)


def resolve_controller(name: str, system: SystemStructure, system_path: Path
                       ) -> ResolvedController:
    """Resolve ``--controller`` and check its record against the system.

    Parameters
    ----------
    name : str
        ``imp``, ``acsr``, ``hhc``, ``none`` or the path of a controller FMU (``*.fmu``).
    system : SystemStructure
        The loaded helicopter system.
    system_path : Path
        Its file (built-in controllers are looked up next to it).
    """
    key = name.strip()
    for comp in (CONTROLLER, ROTOR, FUSELAGE):
        if comp not in system.components:
            raise CaseError(f"system '{system_path}' has no component '{comp}': not a "
                            "helicopter system of this project")
    reference = _system_controller_record(system)
    if key.lower() == "none":
        return ResolvedController("none", None)
    if key.lower() in CONTROLLERS:
        fmu = system_path.parent / CONTROLLERS[key.lower()]
        if not fmu.is_file():
            raise CaseError(f"controller '{key}': FMU '{fmu}' not found (run `acsr build` "
                            "first)")
    elif key.lower().endswith(".fmu"):
        fmu = Path(key)
        if not fmu.is_file():
            raise CaseError(f"controller FMU '{fmu}' not found")
    else:
        raise CaseError(f"unknown controller '{key}'; valid: {', '.join(CONTROLLERS)}, none, "
                        "or the path of a controller FMU (*.fmu)")
    record = read_controller_record(fmu)
    outputs = {v.name for v in system.components[FUSELAGE].model_description.modelVariables
               if v.causality == "output"}
    unknown = [s for s in record.sensors if s not in outputs]
    if unknown:
        raise CaseError(f"controller '{fmu}': sensor '{unknown[0]}' of its recorded sensor list "
                        "is not an output of the Fuselage")
    if (reference.plant_hash and record.plant_hash
            and record.plant_hash != reference.plant_hash):
        raise CaseError(f"controller '{fmu}' was designed on plant {record.plant_hash[:12]}..., "
                        f"but the system's fuselage plant is {reference.plant_hash[:12]}... "
                        "(recorded plant hash differs)")
    return ResolvedController(key, record)


def write_case_system(system_path: str | Path, out: str | Path, mu: float, blades: int,
                      controller: str, step: float, rotor_values: dict | None = None,
                      fuselage_values: dict | None = None
                      ) -> tuple[Path, ResolvedController, dict]:
    """Check everything, trim the rotor, write the case SSP.

    Parameters
    ----------
    system_path : str or Path
        The helicopter SSP (``dist/acsr_bo105.ssp``).
    out : str or Path
        Case folder; the SSP is written to ``out/case.ssp``.
    mu : float
        Advance ratio [-].
    blades : int
        Number of blades.
    controller : str
        See :func:`resolve_controller`.
    step : float
        Communication step [s] (bound as the controller's design step ``dt``).
    rotor_values : dict, optional
        Further Rotor parameter values bound in the case (e.g. ``{"interface_mass": 2}``),
        applied to its initialisation here too.
    fuselage_values : dict, optional
        Further Fuselage parameter values bound in the case (e.g.
        ``{"input_interpolation": 1}``).

    Returns
    -------
    (Path, ResolvedController, dict)
        The case SSP, the controller, the Rotor's trim outputs (:mod:`.rotor_trim`).
    """
    mu = check_mu(mu)
    blades = check_blades(blades)
    path = Path(system_path)
    if not path.exists():
        raise CaseError(f"system file '{path}' does not exist (run `acsr build` first)")
    system = load_system(path)
    try:
        resolved = resolve_controller(controller, system, path)
        rotor_bound = {"mu": mu, "Nb": blades, **(rotor_values or {})}
        trim = rotor_initial_outputs(system.components[ROTOR], rotor_bound)
        specs = []
        for comp in system.components.values():
            values = {k: v.value for k, v in comp.parameters.items()}
            fmu = comp.fmu_path
            if comp.name == ROTOR:
                values.update(rotor_bound)
            elif comp.name == FUSELAGE:
                values["Nb"] = blades
                values.update({n: trim[n] for n in (*TRIM_LOADS, *IMASS)})
                values.update(fuselage_values or {})
            elif comp.name == CONTROLLER:
                values.update({"enabled": False, "Nb": blades, "dt": float(step)})
                if resolved.record is not None:
                    fmu = resolved.record.fmu
            specs.append(ComponentSpec(comp.name, Path(fmu), values))
        record = resolved.record or _system_controller_record(system)
        case_ssp = Path(out) / "case.ssp"
        write_ssp(case_ssp, specs, helicopter_connections(record.sensors), name=system.name,
                  start_time=system.start_time, stop_time=system.stop_time)
    finally:
        system.close()
    return case_ssp, resolved, trim
