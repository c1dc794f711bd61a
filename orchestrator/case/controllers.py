"""Which built FMU a ``--controller`` name means for a number of blades (issue 8).

``acsr build`` makes the 4-blade controllers ``ImpController.fmu``, ``AcsrController.fmu``,
``HhcController.fmu`` and the system ``acsr_bo105.ssp``; the study's variants
(:func:`orchestrator.build.system.build_variants`) add, next to them,

* ``ImpController_nb5.fmu``, ``AcsrController_nb5.fmu``, ``HhcController_nb5.fmu``: designed at
  5/rev on the 5-blade coupled transfer, and the 5-blade system ``acsr_bo105_nb5.ssp`` (its
  Controller is ``ImpController_nb5.fmu``, so its plant hash is the 5-blade fuselage's);
* ``ImpControllerMidcabin.fmu``, ``ImpControllerRearcabin.fmu``: 4-blade IMP regulating one
  station's three accelerations (paper Figs. 13/14), names ``imp-midcabin``, ``imp-rearcabin``.

A 4-blade controller FMU cannot run a 5-blade case: its design transfer is at 4/rev and the
FMU refuses ``Nb = 5`` at initialisation (``design_transfer was given at omega = ...``).
"""

from __future__ import annotations

from .errors import CaseError

#: ``--controller`` name -> model name of the 4-blade FMU.
BASE_NAMES: dict[str, str] = {"imp": "ImpController", "acsr": "AcsrController",
                              "hhc": "HhcController"}
#: single-station variants (4 blades only) -> model name.
STATION_NAMES: dict[str, str] = {"imp-midcabin": "ImpControllerMidcabin",
                                 "imp-rearcabin": "ImpControllerRearcabin"}
#: blade count of the default designs and of ``acsr_bo105.ssp``.
REFERENCE_BLADES = 4
#: blade counts with built designs (``acsr build`` and its variants).
BUILT_BLADES: tuple[int, ...] = (4, 5)


def _check_blades(blades: int) -> int:
    if blades not in BUILT_BLADES:
        raise CaseError(f"blades = {blades} is outside the valid set "
                        f"{', '.join(map(str, BUILT_BLADES))} (the blade counts with built "
                        "controller designs)")
    return int(blades)


def controller_file(name: str, blades: int = REFERENCE_BLADES) -> str:
    """File name (in the build folder) of the built-in controller ``name`` for ``blades``.

    ``controller_file("imp", 4) == "ImpController.fmu"``,
    ``controller_file("imp", 5) == "ImpController_nb5.fmu"``,
    ``controller_file("imp-midcabin", 4) == "ImpControllerMidcabin.fmu"``.

    Raises
    ------
    CaseError
        Unknown name, a blade count without designs, or a station variant with 5 blades.
    """
    key = name.strip().lower()
    nb = _check_blades(blades)
    if key in STATION_NAMES:
        if nb != REFERENCE_BLADES:
            raise CaseError(f"controller '{name}' exists for {REFERENCE_BLADES} blades only "
                            f"(blades = {nb})")
        return f"{STATION_NAMES[key]}.fmu"
    if key not in BASE_NAMES:
        raise CaseError(f"unknown controller '{name}'; valid: "
                        f"{', '.join([*BASE_NAMES, *STATION_NAMES])}")
    suffix = "" if nb == REFERENCE_BLADES else f"_nb{nb}"
    return f"{BASE_NAMES[key]}{suffix}.fmu"


def system_file(blades: int = REFERENCE_BLADES) -> str:
    """File name of the helicopter system of ``blades`` blades in the build folder:
    ``acsr_bo105.ssp`` (4), ``acsr_bo105_nb5.ssp`` (5)."""
    nb = _check_blades(blades)
    return "acsr_bo105.ssp" if nb == REFERENCE_BLADES else f"acsr_bo105_nb{nb}.ssp"
