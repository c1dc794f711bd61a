"""One baseline, several controllers: every controller branches from a snapshot of the baseline.

``run_branched_case`` runs the baseline of one (mu, blades) case once, to periodic steady
state, with the controller disabled; it saves a snapshot of every FMU (:meth:`Master.snapshot`);
then, for each requested controller, it restores the snapshot, swaps the Controller component
for that controller's FMU (:meth:`Master.replace_component`) and runs the controlled phase to
steady state.

The swapped-in controller is not started fresh at the snapshot: the controllers *observe*
while disabled (ACSR averages the baseline's Nb/rev response, HHC keeps the last baseline
revolution), so it is instantiated at the start time and **replayed** through the sensor and
azimuth signals recorded during the baseline.  The master checks that its connected outputs
(zero commands while disabled) reproduce the recorded ones at every step, so the branch is
exactly the continuation a run with that controller from the start would have had
(``test_orchestrator_case_runner_branching.py`` compares with such a run bit for bit).

Layout of ``out``::

    baseline/summary.json      case.controller "none", the baseline block only (+ CSV, plots)
    baseline/case.ssp          the system the baseline ran (controller disabled throughout; a
                               disabled controller designed for another blade count keeps its
                               design's Nb, summary case.disabled_controller_Nb)
    <controller>/summary.json  baseline and controlled blocks (DESIGN.md section 6), as a
                               single-controller ``acsr run`` writes them
    <controller>/case.ssp      that controller's system (same values, its FMU and sensors)
    <controller>.failed.txt    instead of the folder when that controller failed
    branches.json              which controllers finished or failed

``<controller>`` is the built-in name (``imp``) or the FMU file's stem.
"""

from __future__ import annotations

import json
import shutil
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path

from fmpy.fmi1 import FMICallException

from orchestrator.errors import FmuCallError, MasterError
from orchestrator.master import Master
from orchestrator.ssp import ComponentSpec, SystemDescriptionError, load_system, write_ssp

from .description import CONTROLLER, helicopter_connections
from .errors import CaseError
from .prepare import ResolvedController, resolve_controller, write_case_system
from .runner import (
    CaseOptions,
    _Phase,
    _phase_stats,
    _run_phase,
    _write_atomic,
    case_block,
    case_setup,
    check_controller_blades,
    controller_for_blades,
    disabled_controller_blades,
    finish_summary,
    fuselage_interface_values,
    recorded_run,
    report_phases,
    rotor_interface_values,
    start_baseline,
    system_for_blades,
    trim_block,
)
from .summary import accel_table, monitored_channels

#: Folder of the baseline inside a branched case.
BASELINE = "baseline"

#: Errors of one controller branch that leave the other branches running.
BRANCH_ERRORS = (CaseError, MasterError, SystemDescriptionError, FmuCallError, FMICallException)


def controller_label(name: str) -> str:
    """Folder name of a controller: the built-in name, ``baseline`` for ``none``, or the FMU
    file's stem."""
    key = name.strip()
    if key.lower() == "none":
        return BASELINE
    return Path(key).stem if key.lower().endswith(".fmu") else key.lower()


def _branch_system(base_ssp: Path, folder: Path, resolved: ResolvedController,
                   blades: int) -> Path:
    """The case SSP of one controller: the baseline case's components and values, the
    controller's FMU (bound with the case's blade count) and its recorded sensors wired to
    ``y[i]``."""
    base = load_system(base_ssp)
    try:
        specs = []
        for comp in base.components.values():
            values = {k: v.value for k, v in comp.parameters.items()}
            fmu = comp.fmu_path
            if comp.name == CONTROLLER:
                fmu = resolved.record.fmu
                values["Nb"] = int(blades)
            specs.append(ComponentSpec(comp.name, Path(fmu), values))
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / "case.ssp"
        write_ssp(path, specs, helicopter_connections(resolved.record.sensors), name=base.name,
                  start_time=base.start_time, stop_time=base.stop_time)
    finally:
        base.close()
    return path


def _resolve_branches(system_path: Path, controllers: Sequence[str], blades: int
                      ) -> tuple[dict, dict]:
    """Resolve and check every controller (no FMU initialised).

    Returns ``(ready, failed)``: label -> ResolvedController and label -> exception.
    """
    ready, failed = {}, {}
    system = load_system(system_path)
    try:
        for name in controllers:
            label = controller_label(name)
            if label == BASELINE:
                continue
            try:
                chosen = controller_for_blades(name, system_path, blades)
                check_controller_blades(chosen, system_path, blades)
                resolved = resolve_controller(chosen, system, system_path)
                if resolved.record is not None:
                    ready[label] = resolved
            except BRANCH_ERRORS as exc:
                failed[label] = exc
    finally:
        system.close()
    return ready, failed


def run_branched_case(system_path: str | Path, out: str | Path, controllers: Sequence[str],
                      options: CaseOptions | None = None,
                      log: Callable[..., None] | None = print, strict: bool = False) -> dict:
    """Run one baseline and branch every controller from its converged snapshot.

    Parameters
    ----------
    system_path : str or Path
        The helicopter SSP (``dist/acsr_bo105.ssp``).
    out : str or Path
        Results folder of the (mu, blades) case (created; layout in the module docstring).
    controllers : sequence of str
        ``imp``, ``acsr``, ``hhc``, ``none`` or controller FMU paths; ``none`` (the baseline) is
        always run.  ``options.controller`` is ignored.
    options : CaseOptions, optional
        Case options (mu, blades, step, tolerances ...).
    log : callable or None
        Progress lines and the final tables.
    strict : bool
        A controller that does not fit (unknown, designed for other blades, not an FMU) is
        raised as CaseError before any FMU is initialised (``acsr run``), instead of being
        reported as that branch's failure while the others run (``acsr sweep``).

    Returns
    -------
    dict
        ``baseline`` (its summary), ``controllers`` (label -> summary), ``failed``
        (label -> one-line reason), ``wall_s``.

    Raises
    ------
    CaseError
        Mistakes that concern the whole case (mu, blades, options, system file, duplicate
        controllers), before any FMU is initialised.  A controller that does not fit (unknown,
        designed for other blades, corrupt FMU) or fails while running is reported in
        ``failed`` (and ``<label>.failed.txt``); the others still run.
    """
    options = options or CaseOptions()
    say = log or (lambda *a, **k: None)
    wall0 = time.perf_counter()
    system_path, out = Path(system_path), Path(out)
    labels = [controller_label(c) for c in controllers]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:
        raise CaseError(f"--controller names '{dup[0]}' twice")
    setup = case_setup(system_path, options)
    nb, rev_time = setup.nb, setup.rev_time
    if not system_path.is_file() and not system_path.is_dir():
        raise CaseError(f"system file '{system_path}' does not exist (run `acsr build` first)")
    system_path = system_for_blades(system_path, nb)  # acsr_bo105_nb5.ssp for 5 blades
    out.mkdir(parents=True, exist_ok=True)
    resolved_ready, failed = _resolve_branches(system_path, controllers, nb)
    if strict and failed:
        label, exc = next(iter(failed.items()))
        raise CaseError(str(exc)) from None
    for label, exc in failed.items():
        say(f"controller {label}: FAILED: {_one_line(exc)}")
    if not resolved_ready and BASELINE not in labels:  # nothing to run
        _write_failures(out, failed)
        return {"baseline": None, "controllers": {}, "failed": _reasons(failed),
                "wall_s": time.perf_counter() - wall0}
    base_dir = out / BASELINE
    base_dir.mkdir(exist_ok=True)
    base_ssp, _, trim = write_case_system(system_path, base_dir, options.mu, nb, "none",
                                          setup.step,
                                          rotor_values=rotor_interface_values(options),
                                          fuselage_values=fuselage_interface_values(options))
    disabled_nb = disabled_controller_blades(base_ssp, nb)
    ready = {}
    for label, resolved in resolved_ready.items():
        try:
            ready[label] = (resolved, _branch_system(base_ssp, out / label, resolved, nb))
        except BRANCH_ERRORS as exc:
            failed[label] = exc
    monitored_names = monitored_channels()[0]
    names: list[str] = []
    results: dict[str, dict] = {}
    opened = []
    with Master(base_ssp, setup.master_options, log=lambda m: say(m)) as master:
        baseline, _, groups, init_s = start_baseline(master, options, rev_time, nb, names)
        units = master.out_units + master.in_units
        base_stats = _phase_stats(baseline, rev_time)
        base_summary = _summary(options, setup, "none", None, [baseline], {"baseline": base_stats},
                                trim, init_s, system_path)
        if disabled_nb is not None:
            base_summary["case"]["disabled_controller_Nb"] = disabled_nb
        title = f"mu = {options.mu:g}, Nb = {nb}"
        finish_summary(base_summary, [baseline], names, units, setup, options, base_dir,
                       f"{title}, baseline")
        base_summary["wall_s"] = time.perf_counter() - wall0
        _write_atomic(base_dir / "summary.json", json.dumps(base_summary, indent=2))
        if ready:
            history = recorded_run(baseline, names, units)
            snapshot = master.snapshot()
            try:
                for label, (resolved, case_ssp) in ready.items():
                    t_branch = time.perf_counter()
                    try:
                        master.restore(snapshot, keep=[CONTROLLER])
                        system = load_system(case_ssp)
                        opened.append(system)
                        cons = [c for c in system.connections
                                if CONTROLLER in (c.start_element, c.end_element)]
                        master.replace_component(CONTROLLER, system.components[CONTROLLER],
                                                 connections=cons, replay=history)
                        unit = master.units[list(master.system.components).index(CONTROLLER)]
                        enabled = master.system.components[CONTROLLER].variable("enabled")
                        unit.fmu.setBoolean([enabled.valueReference], [True])
                        # the layout changes with the controller's inputs (its sensor count)
                        where = {n: k for k, n in enumerate(master.out_names + master.in_names)}
                        controlled = _Phase("controlled", groups, options)
                        _run_phase(master, controlled, rev_time, nb,
                                   [where[n] for n in monitored_names], [], options)
                        summary = _summary(options, setup, label, str(resolved.record.fmu),
                                           [baseline, controlled],
                                           {"baseline": base_stats,
                                            "controlled": _phase_stats(controlled, rev_time)},
                                           trim, init_s, system_path)
                        summary["branch"] = {"baseline": str(base_dir),
                                             "snapshot_time_s": snapshot.time,
                                             "replayed_steps": len(history.time),
                                             "branch_wall_s": None}
                        # the CSV holds the controlled phase, in the branch's own layout
                        finish_summary(summary, [baseline, controlled], controlled.names,
                                       master.out_units + master.in_units, setup, options,
                                       out / label, f"{title}, controller {label}",
                                       csv_phases=[(1, controlled)])
                        summary["branch"]["branch_wall_s"] = time.perf_counter() - t_branch
                        summary["wall_s"] = base_summary["wall_s"] + summary["branch"][
                            "branch_wall_s"]
                        _write_atomic(out / label / "summary.json", json.dumps(summary, indent=2))
                        report_phases(say, summary, [baseline, controlled],
                                      f"{title}, controller {label}", summary["files"], out / label)
                        results[label] = summary
                    except Exception as exc:  # noqa: BLE001 - one branch must not lose the rest
                        failed[label] = exc
                        say(f"controller {label}: FAILED: {_one_line(exc)}")
            finally:
                master.free_snapshot(snapshot)
    for system in opened:
        system.close()
    _write_failures(out, failed)
    if not ready and not failed:
        say(f"\nNb/rev accelerations [g], {title}, baseline:")
        say(accel_table(base_summary["baseline"], None))
    index_file = {"baseline": str(base_dir / "summary.json"),
                  "controllers": {k: str(out / k / "summary.json") for k in results},
                  "failed": _reasons(failed),
                  "wall_s": time.perf_counter() - wall0}
    _write_atomic(out / "branches.json", json.dumps(index_file, indent=2))
    say(f"baseline and {len(results)} controller branch(es) in "
        f"{index_file['wall_s']:.1f} s wall; {len(failed)} failed"
        + (": " + ", ".join(failed) if failed else ""))
    return {"baseline": base_summary, "controllers": results,
            "failed": index_file["failed"], "wall_s": index_file["wall_s"]}


def _summary(options: CaseOptions, setup, controller: str, fmu: str | None,
             phases: list[_Phase], stats: dict, trim: dict, init_s: float,
             system_path) -> dict:
    return {
        "case": case_block(options, setup, controller, fmu,
                           {p.name: len(p.revolutions) for p in phases}, system_path),
        "trim": trim_block(trim),
        "converged": all(p.converged for p in phases),
        "wall_s": None,
        "simulated_s": sum(len(p.revolutions) for p in phases) * setup.rev_time,
        "initialisation_s": init_s,
        "steady_state": stats,
    }


def _write_failures(out: Path, failed: dict) -> None:
    for label, exc in failed.items():
        shutil.rmtree(out / label, ignore_errors=True)  # a failed branch leaves no folder
        (out / f"{label}.failed.txt").write_text(
            _one_line(exc) + "\n\n" + "".join(traceback.format_exception(exc)))


def _reasons(failed: dict) -> dict[str, str]:
    return {k: _one_line(v) for k, v in failed.items()}


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}"
