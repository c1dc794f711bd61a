"""One helicopter case to periodic steady state: baseline, snapshot, controlled.

``run_case`` drives the generic :class:`orchestrator.master.Master` one revolution at a time:

1. the baseline (controller disabled) until the Nb/rev phasors of the monitored outputs
   (:func:`.summary.monitored_channels`) pass :class:`.steady_state.ConvergenceMonitor`, or
   ``max_revs`` (then reported as not converged);
2. a snapshot of every FMU (:meth:`Master.snapshot`), kept in the run's memory (a further
   controller could branch from it in the same process);
3. the controller's tunable ``enabled`` set true (``fmi2SetBoolean`` between two steps) and the
   run continued to steady state again;
4. ``summary.json`` (DESIGN.md section 6), ``timeseries.csv`` (units in the header, a
   ``phase`` column), plots; every file written atomically (temporary name, then renamed).
"""

from __future__ import annotations

import csv
import json
import math
import os
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from orchestrator.master import Master, MasterOptions
from orchestrator.results import RunResult, RunStatistics
from orchestrator.ssp import load_system, rewrite_ssp

from .description import CONTROLLER, ROTOR, TRIM_CONTROLS, TRIM_LOADS
from .errors import CaseError
from .harmonics import harmonic_phasors
from .plots import plot_loads_and_forces, plot_nbrev_amplitudes, plot_time_histories
from .prepare import CONTROLLERS, check_blades, check_mu, write_case_system
from .steady_state import ConvergenceMonitor
from .summary import accel_table, monitored_channels, phase_block

#: Steps per revolution of the reference communication step (2 deg of azimuth).
STEPS_PER_REV = 180


#: ``CaseOptions.interface_mass`` -> the Rotor FMU's ``interface_mass`` parameter value
INTERFACE_MASS_FLAGS: dict[str, int] = {"instantaneous": 1, "rigid": 2}


#: ``CaseOptions.input_interpolation`` values (``auto``: ``ramp`` with the iterative scheme)
INPUT_INTERPOLATIONS = ("auto", "ramp", "hold")
#: Largest communication step [deg of azimuth] at which ``auto`` ramps: the ramped iterative
#: coupling was measured stable at 2 and 2.5 deg (every multiplier of the discrete map inside
#: the unit circle, its exponents Floquet's to 3 digits) and divergent at 3 and 4.5 deg, where
#: the hold is still stable (docs/cosim_stability.md, "Ramped inputs").
RAMP_MAX_STEP_DEG = 2.5


def resolved_input_interpolation(options: CaseOptions) -> str:
    """``"ramp"`` or ``"hold"``: how Rotor and Fuselage interpolate their coupled inputs.

    ``auto`` is ``ramp`` with the iterative scheme at steps up to :data:`RAMP_MAX_STEP_DEG`
    (the iterative master sets every input to its converged step-end value before the step,
    so a ramp from the previous step's value is a trapezoidal-like, second-order coupling) and
    ``hold`` otherwise (an explicit scheme's step-start inputs a ramp would delay by one step;
    coarser steps diverge with the ramp).  ``options.steps_per_rev`` must be final
    (:func:`case_setup` sets it from ``options.step``).
    """
    choice = options.input_interpolation
    if choice == "auto":
        fine = 360.0 / options.steps_per_rev <= RAMP_MAX_STEP_DEG * (1.0 + 1e-9)
        return "ramp" if options.algorithm == "iterative" and fine else "hold"
    return choice


def _interpolation_flag(options: CaseOptions) -> dict[str, int]:
    return {"input_interpolation": 1 if resolved_input_interpolation(options) == "ramp" else 0}


#: Rotor parameters of ``CaseOptions.rotor_controls``, in that order [rad]
ROTOR_CONTROL_NAMES = ("theta0", "theta1c", "theta1s", "alphaR", "phiS")


def rotor_interface_values(options: CaseOptions) -> dict[str, int | float | bool]:
    """Rotor parameter values implied by ``options.interface_mass`` (None: as bound),
    ``options.input_interpolation`` and ``options.rotor_controls`` (fixed controls)."""
    values: dict[str, int | float | bool] = dict(_interpolation_flag(options))
    if options.interface_mass is not None:
        values["interface_mass"] = INTERFACE_MASS_FLAGS[options.interface_mass]
    if options.rotor_controls is not None:
        values["trim"] = False
        values.update(zip(ROTOR_CONTROL_NAMES, map(float, options.rotor_controls), strict=True))
    return values


def fuselage_interface_values(options: CaseOptions) -> dict[str, int | float]:
    """Fuselage parameter values implied by ``options.input_interpolation`` and
    ``options.fuselage_trim_loads`` (they replace the Rotor's trim-mean loads as the balance)."""
    values: dict[str, int | float] = dict(_interpolation_flag(options))
    if options.fuselage_trim_loads is not None:
        values.update(zip(TRIM_LOADS, map(float, options.fuselage_trim_loads), strict=True))
    return values


@dataclass
class CaseOptions:
    """Options of one case (the ``acsr run`` command line).

    Attributes
    ----------
    mu : float
        Advance ratio [-], 0..0.5.
    controller : str
        ``imp``, ``acsr``, ``hhc``, ``none`` or a controller FMU path.
    blades : int
        Number of blades.
    steps_per_rev : int
        Communication steps per revolution (the step is ``2 pi / (Omega steps_per_rev)``).
    step : float, optional
        Communication step [s]; when given it must divide the revolution into a whole number
        of steps and it replaces ``steps_per_rev``.
    algorithm, accelerator, rtol_interface, max_iterations
        Master options (:class:`orchestrator.master.MasterOptions`).  Default: the iterative
        scheme with the fixed-Jacobian Newton accelerator, about 2 passes per step (the
        rotor/airframe loop diverges with Jacobi and Gauss-Seidel with either interface cut,
        docs/cosim_stability.md; Aitken needs 14-19 iterations per step).  The controller is
        always coupled explicitly (``MasterOptions.explicit``): its inputs and commands hold
        their step-start values, the one-step loop delay its discrete design assumes.
    steady_rtol : float
        Relative tolerance of the steady-state test [-].
    confirm : int
        Consecutive revolutions passing the test.
    max_revs : int
        Largest number of revolutions per phase.
    min_revs : int
        Smallest number of revolutions per phase (capped at ``max_revs``).  Default 24: in
        the BO-105 baseline at mu = 0.4 a slow drift (0.99 per revolution) is masked by the
        decaying lag transient of opposite sign until revolution 22, so a test passing
        earlier can be wrong by 5x its tolerance (docs/running.md, "Periodic steady state").
    progress : bool
        tqdm progress bar on stderr.
    plots, csv : bool
        Write the figures and the time series.
    interface_mass : str or None
        Where the rotor/airframe interface is cut: ``"rigid"`` (the blades' rigid-body mass
        M_r, the Rotor FMU's default) or ``"instantaneous"`` (their instantaneous apparent
        mass M_inst); None: as the system file binds the Rotor's ``interface_mass``.  The
        physics does not depend on it (docs/interface.md); the coupling's stability does
        (with M_inst every scheme diverges at 2 deg, docs/cosim_stability.md).
    input_interpolation : str
        How Rotor and Fuselage interpolate their coupled inputs over a step (their
        ``input_interpolation`` parameter): ``"ramp"`` linearly from the previous step's
        value to the step-end value the iterative master sets (hub kinematics into the
        Rotor, hub loads into the Fuselage; the actuator commands stay held, the sampled
        controller's zero-order hold): the coupling is then second order in the step;
        ``"hold"`` holds them (first order, FMI's default); ``"auto"`` (default): ``ramp``
        with ``algorithm="iterative"`` at steps up to 2.5 deg (:data:`RAMP_MAX_STEP_DEG`),
        else ``hold``.  ``ramp`` with an explicit scheme is refused (it would delay the
        inputs by one step).
    rotor_controls : sequence of 5 float or None
        Re-trimmed controls ``(theta0, theta1c, theta1s, alphaR, phiS)`` [rad] held by the Rotor
        (bound ``trim = false``), e.g. the coupled harmonic balance's with the controller on
        (``acsr verify --retrim``); None: the Rotor's own propulsive trim (default).
    fuselage_trim_loads : sequence of 6 float or None
        The Fuselage's trim balance ``trim.F0x ... trim.M0z`` [N, N m] (the mean hub loads it
        cancels); None: the Rotor's trim-mean loads (default).
    """

    mu: float = 0.3
    controller: str = "imp"
    blades: int = 4
    steps_per_rev: int = STEPS_PER_REV
    step: float | None = None
    algorithm: str = "iterative"
    accelerator: str = "newton"
    rtol_interface: float = 1e-6
    max_iterations: int = 50
    steady_rtol: float = 2e-3
    confirm: int = 3
    max_revs: int = 80
    min_revs: int = 24
    progress: bool = True
    plots: bool = True
    csv: bool = True
    extra: dict = field(default_factory=dict)
    interface_mass: str | None = None
    input_interpolation: str = "auto"
    rotor_controls: tuple[float, ...] | None = None
    fuselage_trim_loads: tuple[float, ...] | None = None

    def validate(self) -> None:
        """Raise ValueError naming the option and its range."""
        checks = [("steps_per_rev", self.steps_per_rev, 8, 100000),
                  ("max_revs", self.max_revs, 3, 100000),
                  ("min_revs", self.min_revs, 3, 100000),
                  ("confirm", self.confirm, 1, 100)]
        for name, value, lo, hi in checks:
            if not lo <= value <= hi:
                raise ValueError(f"{name} = {value} is outside the valid range {lo}..{hi}")
        if not 0.0 < self.steady_rtol < 1.0:
            raise ValueError(f"steady_rtol = {self.steady_rtol} is outside the valid range "
                             "(0, 1)")
        if self.interface_mass not in (None, *INTERFACE_MASS_FLAGS):
            raise ValueError(f"interface_mass = {self.interface_mass!r} is not one of "
                             f"{', '.join(INTERFACE_MASS_FLAGS)}")
        if self.input_interpolation not in INPUT_INTERPOLATIONS:
            raise ValueError(f"input_interpolation = {self.input_interpolation!r} is not one "
                             f"of {', '.join(INPUT_INTERPOLATIONS)}")
        for name, size in (("rotor_controls", 5), ("fuselage_trim_loads", 6)):
            value = getattr(self, name)
            if value is not None and (len(value) != size or not all(
                    math.isfinite(float(v)) for v in value)):
                raise ValueError(f"{name} = {value!r} is not valid: {size} finite values")
        if self.input_interpolation == "ramp" and self.algorithm != "iterative":
            raise ValueError(f"input_interpolation = 'ramp' needs algorithm = 'iterative' "
                             f"(got {self.algorithm!r}): an explicit scheme sets step-start "
                             "inputs, which a ramp would delay by one step")


def _write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w") as handle:
        handle.write(text)
    os.replace(tmp, path)


class _Phase:
    """Recorded revolutions of one phase and its convergence history."""

    def __init__(self, name: str, groups: list[int], options: CaseOptions) -> None:
        self.name = name
        self.monitor = ConvergenceMonitor(groups, rtol=options.steady_rtol,
                                          confirm=options.confirm)
        self.revolutions: list[tuple[np.ndarray, np.ndarray]] = []  # (time, values) w/o end
        self.converged = False
        self.wall_s = 0.0
        self.names: list[str] = []  # column names of this phase's records (set by _run_phase)


def _run_phase(master: Master, phase: _Phase, rev_time: float, nb: int,
               monitored: list[int], names: list[str], options: CaseOptions) -> None:
    bar = None
    if options.progress:
        from tqdm import tqdm

        bar = tqdm(total=options.max_revs, desc=f"{phase.name:>10}", unit="rev",
                   file=sys.stderr, leave=True, dynamic_ncols=True)
    start = time.perf_counter()
    try:
        for rev in range(options.max_revs):
            result = master.run(master.time + rev_time)
            if not names:
                names.extend(result.names)
            if not phase.names:
                phase.names = list(result.names)
            t, v = result.time[:-1], result.values[:-1]
            phase.revolutions.append((t, v))
            done = phase.monitor.update(harmonic_phasors(v[:, monitored], nb))
            if bar is not None:
                bar.update(1)
                bar.set_postfix_str(f"steady-state error {phase.monitor.last_error:.2e}")
            if done and rev + 1 >= min(options.min_revs, options.max_revs):
                phase.converged = True
                break
    finally:
        if bar is not None:
            bar.close()
        phase.wall_s = time.perf_counter() - start


def start_baseline(master: Master, options: CaseOptions, rev_time: float, nb: int,
                   names: list[str]) -> tuple[_Phase, list[int], list[int], float]:
    """Initialise ``master`` and run the baseline phase to its steady state.

    Returns the phase, the indices of the monitored channels in the master's records, their
    groups (:func:`.summary.monitored_channels`) and the initialisation wall time [s];
    ``names`` receives the record's column names.
    """
    monitored_names, groups = monitored_channels()
    t_init = time.perf_counter()
    master.initialize()
    init_s = time.perf_counter() - t_init
    index = {n: k for k, n in enumerate(master.out_names + master.in_names)}
    monitored = [index[n] for n in monitored_names]
    baseline = _Phase("baseline", groups, options)
    _run_phase(master, baseline, rev_time, nb, monitored, names, options)
    return baseline, monitored, groups, init_s


def _last_rev_columns(phase: _Phase, names: list[str]) -> dict[str, np.ndarray]:
    t, v = phase.revolutions[-1]
    cols = {n: v[:, k] for k, n in enumerate(phase.names or names)}
    cols["time"] = t
    return cols


def _write_csv(path: Path, phases: list[tuple[int, _Phase]], names: list[str],
               units: list[str]) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["time [s]", "phase (0 baseline, 1 controlled)"]
                        + [f"{n} [{u}]" if u else n for n, u in zip(names, units, strict=True)])
        for k, phase in phases:
            for t, v in phase.revolutions:
                writer.writerows(np.column_stack([t, np.full(len(t), k), v]).tolist())
    os.replace(tmp, path)


@dataclass
class CaseSetup:
    """What every run of one case needs before any FMU is initialised.

    Attributes
    ----------
    omega, radius : float
        Rotor speed [rad/s] and radius [m] (bound or default values of the system's Rotor).
    step : float
        Communication step [s].
    rev_time : float
        One revolution [s] (``steps_per_rev`` steps).
    nb : int
        Number of blades.
    master_options : MasterOptions
        Validated master options of the case.
    """

    omega: float
    radius: float
    step: float
    rev_time: float
    nb: int
    master_options: MasterOptions


def case_setup(system_path: str | Path, options: CaseOptions) -> CaseSetup:
    """Validate the options and derive the step and master options (no FMU initialised).

    ``options.steps_per_rev`` is set from ``options.step`` when that is given.
    """
    options.validate()
    check_mu(options.mu)
    nb = check_blades(options.blades)
    probe = load_system(system_path)
    try:
        rotor = probe.components[ROTOR] if ROTOR in probe.components else None
        omega = float(_value(rotor, "Omega", 44.4))
        radius = float(_value(rotor, "R", 4.91))
    finally:
        probe.close()
    if options.step is not None:
        options.steps_per_rev = steps_per_revolution(options.step, omega)
    step = 2.0 * math.pi / omega / options.steps_per_rev
    master_options = MasterOptions(step=step, algorithm=options.algorithm,
                                   accelerator=options.accelerator,
                                   rtol=options.rtol_interface,
                                   max_iterations=options.max_iterations,
                                   explicit=[CONTROLLER],
                                   estimate_loop_gain=options.extra.get("estimate_loop_gain",
                                                                        False))
    master_options.validate()  # option mistakes before any FMU is initialised
    return CaseSetup(omega, radius, step, options.steps_per_rev * step, nb, master_options)


def system_for_blades(system_path: str | Path, blades: int) -> Path:
    """The helicopter system to run a ``blades``-blade case from.

    A system whose own controller was designed for another blade count (``acsr_bo105.ssp``
    holds the 4-blade IMP) is replaced by its sibling ``<stem>_nb<blades>.ssp`` when that
    exists (``acsr_bo105_nb5.ssp``, whose controller and plant hash are the 5-blade design's:
    a 5-blade controller's recorded plant hash matches that system, not the 4-blade one);
    otherwise the given system is used.
    """
    path = Path(system_path)
    sibling = path.with_name(f"{path.stem}_nb{blades}{path.suffix}")
    if not path.is_file() or not sibling.is_file():
        return path
    try:
        system = load_system(path)
    except ValueError:
        return path
    try:
        designed = designed_blades(system.components[CONTROLLER].fmu_path) if (
            CONTROLLER in system.components) else None
    finally:
        system.close()
    return sibling if designed is not None and designed != blades else path


def controller_for_blades(name: str, system_path: str | Path, blades: int) -> str:
    """The ``--controller`` value to run for a case with ``blades`` blades.

    A built-in name (``imp``, ``acsr``, ``hhc``) whose FMU next to the system was designed for
    another blade count maps to the variant ``<Stem>_nb<blades>.fmu`` beside it when that file
    exists; anything else is returned unchanged (and checked by
    :func:`check_controller_blades`).
    """
    key = name.strip().lower()
    if key not in CONTROLLERS:
        return name
    fmu = Path(system_path).parent / CONTROLLERS[key]
    designed = designed_blades(fmu) if fmu.is_file() else None
    if designed is None or designed == blades:
        return name
    variant = fmu.with_name(f"{fmu.stem}_nb{blades}.fmu")
    return str(variant) if variant.is_file() else name


def check_controller_blades(name: str, system_path: str | Path, blades: int) -> None:
    """Refuse a controller designed for another blade count (its record's ``common.Nb``),
    before any FMU is initialised.

    Parameters
    ----------
    name : str
        ``--controller`` value (built-in name, ``none`` or FMU path).
    system_path : str or Path
        The helicopter SSP (built-in controllers lie beside it).
    blades : int
        Blade count of the case.

    Raises
    ------
    CaseError
        One line naming the controller, its design blade count and the case's.
    """
    key = name.strip().lower()
    if key in CONTROLLERS:
        fmu = Path(system_path).parent / CONTROLLERS[key]
    elif key.endswith(".fmu"):
        fmu = Path(name.strip())
    else:
        return  # none, or an unknown name (prepare.resolve_controller reports it)
    designed = designed_blades(fmu) if fmu.is_file() else None
    if designed is not None and designed != blades:
        raise CaseError(f"controller '{name}' ({fmu.name}) was designed for {designed} blades "
                        f"(Nb/rev = {designed}/rev), the case has {blades} blades: build a "
                        f"{blades}-blade design ({fmu.stem}_nb{blades}.fmu beside the system) "
                        "or pass one with --controller PATH.fmu")


def disabled_controller_blades(case_ssp: Path, blades: int) -> int | None:
    """Let the case's controller, disabled throughout, keep the blade count of its design.

    With ``--controller none`` the system's own controller FMU holds the controller slot
    disabled (zero commands).  A controller FMU refuses a blade count other than its
    design's at initialisation, so when they differ its ``Nb`` is bound to the design's
    (it never acts; its commands stay zero) and the SSP rewritten in place.  Returns that
    blade count, or None when nothing had to change.
    """
    system = load_system(case_ssp)
    try:
        fmu = system.components[CONTROLLER].fmu_path
        designed = designed_blades(fmu)
    finally:
        system.close()
    if designed is None or designed == blades:
        return None
    tmp = case_ssp.with_name(case_ssp.stem + ".tmp.ssp")
    rewrite_ssp(case_ssp, tmp, parameters={CONTROLLER: {"Nb": designed}})
    os.replace(tmp, case_ssp)
    return designed


def designed_blades(fmu: str | Path) -> int | None:
    """Blade count a controller FMU was designed for (``common.Nb`` of its record), or None."""
    import zipfile

    try:
        with zipfile.ZipFile(fmu) as archive:
            record = json.loads(archive.read("resources/controller.json"))
        return int(record["common"]["Nb"])
    except (OSError, KeyError, TypeError, ValueError, zipfile.BadZipFile):
        return None


def recorded_run(phase: _Phase, names: list[str], units: list[str]) -> RunResult:
    """Every recorded step of a phase as one :class:`RunResult` (step starts, held inputs)."""
    time_ = np.concatenate([t for t, _ in phase.revolutions])
    values = np.vstack([v for _, v in phase.revolutions])
    return RunResult(time_, list(names), list(units), values,
                     RunStatistics(algorithm="recorded", step_s=float("nan")))


def case_block(options: CaseOptions, setup: CaseSetup, controller: str,
               controller_fmu: str | None, revolutions: dict, system_path) -> dict:
    """The ``case`` block of a summary."""
    return {"mu": options.mu, "Nb": setup.nb, "controller": controller,
            "controller_fmu": controller_fmu, "step_s": setup.step,
            "steps_per_rev": options.steps_per_rev, "revolutions": revolutions,
            "algorithm": options.algorithm, "accelerator": options.accelerator,
            "rtol_interface": options.rtol_interface, "system": str(system_path)}


def trim_block(trim: dict) -> dict:
    """The ``trim`` block of a summary (degrees where the key says so)."""
    return {key: (math.degrees(trim[name]) if key.endswith("_deg") else trim[name])
            for name, key in TRIM_CONTROLS.items()}


def finish_summary(summary: dict, phases: list[_Phase], names: list[str], units: list[str],
                   setup: CaseSetup, options: CaseOptions, out: Path, title: str,
                   csv_phases: list[tuple[int, _Phase]] | None = None) -> dict:
    """Add the phase blocks, hub-load change, files and timing to ``summary``; write the plots,
    the CSV (``csv_phases``: (phase id, phase) pairs, default all phases) and summary.json."""
    for phase in phases:
        summary[phase.name] = phase_block(_last_rev_columns(phase, names), setup.nb,
                                          setup.omega, setup.radius)
    if "controlled" in summary:
        base, ctrl = summary["baseline"]["hub_loads_nbrev"], summary["controlled"][
            "hub_loads_nbrev"]
        summary["hub_loads_change"] = {k: (ctrl[k] - base[k]) / base[k] if base[k] else None
                                       for k in base}
    files = {}
    if options.plots:
        last = {p.name: _last_rev_columns(p, names) for p in phases}
        files["accelerations_png"] = str(plot_time_histories(last, out / "time_histories.png",
                                                             title))
        files["loads_png"] = str(plot_loads_and_forces(last, out / "loads_and_forces.png",
                                                       title))
        files["nbrev_png"] = str(plot_nbrev_amplitudes(
            {p.name: summary[p.name] for p in phases}, out / "nbrev_amplitudes.png", title))
    if options.csv:
        _write_csv(out / "timeseries.csv", csv_phases or list(enumerate(phases)), names, units)
        files["timeseries_csv"] = str(out / "timeseries.csv")
    summary["files"] = files
    summary["real_time_factor"] = (sum(len(p.revolutions) for p in phases) * setup.rev_time
                                   / max(sum(p.wall_s for p in phases), 1e-12))
    summary["options"] = {k: v for k, v in asdict(options).items() if k != "extra"}
    return summary


def report_phases(say, summary: dict, phases: list[_Phase], title: str, files: dict,
                  out: Path) -> None:
    """The terminal report of one finished case."""
    say(f"\nNb/rev accelerations [g], {title}:")
    say(accel_table(summary["baseline"], summary.get("controlled")))
    for phase in phases:
        state = "converged" if phase.converged else "NOT converged"
        say(f"{phase.name}: {len(phase.revolutions)} revolutions, {state} (steady-state error "
            f"{phase.monitor.last_error:.2e}), {phase.wall_s:.1f} s wall")
    say(f"real-time factor {summary['real_time_factor']:.3f} (simulated / wall time of the "
        f"stepping); wall {summary['wall_s']:.1f} s in all")
    for path in files.values():
        say(f"wrote {path}")
    say(f"wrote {out / 'summary.json'}")


def run_case(system_path: str | Path, out: str | Path, options: CaseOptions | None = None,
             log=print) -> dict:
    """Run one case and write its results into ``out``.

    The baseline and the controlled phase run in one master: the controller is enabled at the
    converged baseline (for several controllers from one baseline see
    :func:`.branching.run_branched_case`).

    Parameters
    ----------
    system_path : str or Path
        The helicopter SSP (``dist/acsr_bo105.ssp``).
    out : str or Path
        Results folder (created).
    options : CaseOptions, optional
        Defaults: mu = 0.3 with IMP.
    log : callable
        Where the progress lines and the final table go (None: silent).

    Returns
    -------
    dict
        The summary (also written to ``out/summary.json``).
    """
    options = options or CaseOptions()
    say = log or (lambda *a, **k: None)
    wall0 = time.perf_counter()
    out = Path(out)
    setup = case_setup(system_path, options)
    nb, rev_time = setup.nb, setup.rev_time
    system_path = system_for_blades(system_path, nb)
    controller = controller_for_blades(options.controller, system_path, nb)
    check_controller_blades(controller, system_path, nb)
    out.mkdir(parents=True, exist_ok=True)
    case_ssp, resolved, trim = write_case_system(system_path, out, options.mu, options.blades,
                                                 controller, setup.step,
                                                 rotor_values=rotor_interface_values(options),
                                                 fuselage_values=fuselage_interface_values(
                                                     options))
    if controller != options.controller:  # a blade-count variant of a built-in name
        resolved = replace(resolved, name=options.controller.strip().lower())
    disabled_nb = None
    if resolved.record is None:
        disabled_nb = disabled_controller_blades(case_ssp, nb)
    names: list[str] = []
    stats = {}
    with Master(case_ssp, setup.master_options, log=lambda m: say(m)) as master:
        baseline, monitored, groups, init_s = start_baseline(master, options, rev_time, nb,
                                                             names)
        phases = [baseline]
        stats["baseline"] = _phase_stats(baseline, rev_time)
        if resolved.record is not None:
            snapshot = master.snapshot()
            ctrl_unit = master.units[list(master.system.components).index(CONTROLLER)]
            enabled = master.system.components[CONTROLLER].variable("enabled")
            ctrl_unit.fmu.setBoolean([enabled.valueReference], [True])
            controlled = _Phase("controlled", groups, options)
            phases.append(controlled)
            _run_phase(master, controlled, rev_time, nb, monitored, names, options)
            stats["controlled"] = _phase_stats(controlled, rev_time)
            master.free_snapshot(snapshot)
        units = master.out_units + master.in_units
    simulated = sum(len(p.revolutions) for p in phases) * rev_time
    summary = {
        "case": case_block(options, setup, resolved.name,
                           str(resolved.record.fmu) if resolved.record else None,
                           {p.name: len(p.revolutions) for p in phases}, system_path),
        "trim": trim_block(trim),
        "converged": all(p.converged for p in phases),
        "wall_s": None,
        "simulated_s": simulated,
        "initialisation_s": init_s,
        "steady_state": stats,
    }
    if disabled_nb is not None:
        summary["case"]["disabled_controller_Nb"] = disabled_nb
    title = f"mu = {options.mu:g}, Nb = {nb}, controller {resolved.name}"
    finish_summary(summary, phases, names, units, setup, options, out, title)
    summary["wall_s"] = time.perf_counter() - wall0
    _write_atomic(out / "summary.json", json.dumps(summary, indent=2))
    report_phases(say, summary, phases, title, summary["files"], out)
    return summary


def steps_per_revolution(step: float, omega: float) -> int:
    """Whole number of communication steps ``step`` [s] per revolution at ``omega`` [rad/s].

    Raises
    ------
    CaseError
        The step is not positive or does not divide the revolution (to 1e-6 relative).
    """
    period = 2.0 * math.pi / omega
    if not (step > 0.0 and math.isfinite(step)):
        raise CaseError(f"step = {step} s is outside the valid range (0, {period:.6g}] s")
    n = round(period / step)
    if n < 8 or abs(n * step - period) > 1e-6 * period:
        raise CaseError(f"step = {step:g} s must divide the revolution 2 pi/Omega = "
                        f"{period:.9g} s into a whole number (>= 8) of steps, e.g. "
                        f"{period / max(n, 8):.9g} s")
    return n


def _phase_stats(phase: _Phase, rev_time: float) -> dict:
    return {"revolutions": len(phase.revolutions), "converged": phase.converged,
            "error_estimate": phase.monitor.last_error,
            "contraction_ratio": phase.monitor.last_ratio, "wall_s": phase.wall_s,
            "error_history": phase.monitor.errors,
            "real_time_factor": len(phase.revolutions) * rev_time / max(phase.wall_s, 1e-12)}


def _value(component, name: str, default: float) -> float:
    if component is None:
        return default
    if name in component.parameters:
        return component.parameters[name].value
    var = component.variable(name)
    return float(var.start) if var is not None and var.start is not None else default
