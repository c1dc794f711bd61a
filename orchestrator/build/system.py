"""``dist/acsr_bo105.ssp``: the helicopter system file (DESIGN.md sections 3 and 6).

Three components in one SSP 1.0 archive, the FMUs under ``resources/``:

* ``Controller`` (``ImpController.fmu`` by default; any controller FMU of the same interface),
  bound ``enabled = false`` (the baseline; the case layer engages it mid-run);
* ``Rotor`` (``Rotor.fmu``), bound ``mu`` and ``Nb``;
* ``Fuselage`` (``Fuselage.fmu``), bound ``Nb`` and the Rotor's trim-mean hub loads
  ``trim.F0x ... trim.M0z`` and interface mass ``imass.m11 ... imass.m66``, computed here by
  initialising the Rotor FMU itself (:func:`orchestrator.case.rotor_trim.rotor_initial_outputs`).

Connections: Fuselage hub kinematics (18) -> Rotor; Rotor hub loads (6) -> Fuselage; the
controller's recorded sensors (Fuselage station accelerations) -> ``y[1..n]``; Rotor ``psi`` ->
``psi``; ``u[1..4]`` -> Fuselage ``act.u1..4``.  The trim values are plain inline parameter
values, so libcosim and ecos run the archive unchanged, at the reference mu.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path

from orchestrator.case.controller_record import read_controller_record
from orchestrator.case.description import (
    CONTROLLER,
    FUSELAGE,
    IMASS,
    ROTOR,
    TRIM_LOADS,
    helicopter_connections,
)
from orchestrator.case.rotor_trim import rotor_initial_outputs
from orchestrator.ssp import ComponentSpec, load_system, rewrite_ssp, write_ssp

#: File name of the system in the build folder.
SYSTEM_FILE = "acsr_bo105.ssp"
#: Reference advance ratio of the system file.
REFERENCE_MU = 0.3
#: Reference number of blades.
REFERENCE_NB = 4
#: Default controller FMU of the system file.
DEFAULT_CONTROLLER = "ImpController.fmu"
#: Communication step of the reference case: 2 deg of azimuth at 44.4 rad/s [s].
REFERENCE_STEP = 2.0 * 3.141592653589793 / 44.4 / 180.0
#: DefaultExperiment stop time: 10 revolutions [s].
REFERENCE_STOP = 10 * 180 * REFERENCE_STEP


def system_file(blades: int = REFERENCE_NB) -> str:
    """File name of the helicopter system of ``blades`` blades in the build folder
    (:func:`orchestrator.case.controllers.system_file`): ``acsr_bo105.ssp`` for 4 blades,
    ``acsr_bo105_nb5.ssp`` for 5 (written by :func:`build_variants`)."""
    from orchestrator.case.controllers import system_file as _system_file

    return _system_file(blades)


def write_system(out: str | Path = "dist", controller: str = DEFAULT_CONTROLLER,
                 mu: float = REFERENCE_MU, nb: int = REFERENCE_NB,
                 path: str | Path | None = None) -> Path:
    """Write the helicopter SSP from the FMUs built in ``out``.

    Parameters
    ----------
    out : str or Path
        Build folder holding ``Rotor.fmu``, ``Fuselage.fmu`` and the controller FMU.
    controller : str
        File name (in ``out``) or path of the controller FMU.
    mu : float
        Advance ratio bound into the Rotor [-].
    nb : int
        Number of blades bound into Rotor, Fuselage and Controller.
    path : str or Path, optional
        Output archive (default ``out/acsr_bo105.ssp``).

    Returns
    -------
    Path
        The archive written (schema-valid, read back and checked).
    """
    out = Path(out)
    path = Path(path) if path is not None else out / SYSTEM_FILE
    ctrl_fmu = Path(controller) if Path(controller).is_file() else out / controller
    record = read_controller_record(ctrl_fmu)
    components = [
        ComponentSpec(CONTROLLER, ctrl_fmu, {"enabled": False, "Nb": nb,
                                             "dt": REFERENCE_STEP}),
        ComponentSpec(ROTOR, out / "Rotor.fmu", {"mu": float(mu), "Nb": nb}),
        ComponentSpec(FUSELAGE, out / "Fuselage.fmu", {"Nb": nb}),
    ]
    connections = helicopter_connections(record.sensors)
    draft = path.with_name(path.stem + ".draft.ssp")
    write_ssp(draft, components, connections, name="acsr_bo105", stop_time=REFERENCE_STOP)
    try:
        system = load_system(draft)
        try:
            trim = rotor_initial_outputs(system.components[ROTOR], {})
        finally:
            system.close()
        bound = {name: trim[name] for name in (*TRIM_LOADS, *IMASS)}
        rewrite_ssp(draft, path, parameters={FUSELAGE: bound})
    finally:
        draft.unlink(missing_ok=True)
    return path


def build_variants(out: str | Path = "dist", blades: Sequence[int] = (5,),
                   verbose: bool = True) -> list[Path]:
    """Build the controller variants of the paper study and the other blade counts' systems.

    Builds :func:`orchestrator.build.controllers.variant_specs` (``ImpController_nb5``,
    ``AcsrController_nb5``, ``HhcController_nb5``, ``ImpControllerMidcabin``,
    ``ImpControllerRearcabin``) into ``out`` and writes ``out/acsr_bo105_nb5.ssp``
    (:func:`system_file`; Rotor and Fuselage bound ``Nb = 5``, Controller
    ``ImpController_nb5.fmu``, the 5-blade rotor's trim and interface mass bound into the
    Fuselage).  ``Rotor.fmu`` and ``Fuselage.fmu`` must already be in ``out`` (``acsr build``).

    Returns
    -------
    list of Path
        The FMUs and system files written.
    """
    from fmus.fmi.builder import build_fmu
    from orchestrator.build.controllers import variant_specs
    from orchestrator.case.controllers import controller_file

    out = Path(out)
    for name in ("Rotor.fmu", "Fuselage.fmu"):
        if not (out / name).is_file():
            raise ValueError(f"out = '{out}': {name} is missing (run `acsr build --out {out}` "
                             "first)")
    t0 = time.perf_counter()
    specs = variant_specs(blades=blades)
    if verbose:
        print(f"  designed {len(specs)} controller variants in {time.perf_counter() - t0:.1f} s",
              flush=True)
    written = []
    for spec in specs:
        t1 = time.perf_counter()
        written.append(Path(build_fmu(spec, out).path))
        if verbose:
            print(f"  built {written[-1]} ({time.perf_counter() - t1:.1f} s)", flush=True)
    for nb in blades:
        t1 = time.perf_counter()
        path = write_system(out, controller=controller_file("imp", int(nb)), nb=int(nb),
                            path=out / system_file(nb))
        written.append(path)
        if verbose:
            print(f"  wrote {path} (rotor trimmed at Nb = {int(nb)}, "
                  f"{time.perf_counter() - t1:.1f} s)", flush=True)
    return written


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m orchestrator.build.system [--out dist]``: the variants of
    :func:`build_variants` (after ``acsr build``)."""
    parser = argparse.ArgumentParser(description="controller variants (5 blades, single "
                                     "sensor station) and the 5-blade system file")
    parser.add_argument("--out", default="dist")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    paths = build_variants(args.out)
    print(f"{len(paths)} files in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
