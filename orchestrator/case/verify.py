"""``acsr verify``: the co-simulation against the harmonic-balance reference (issue 7, item 4).

For each advance ratio, both solution paths of the same physics, baseline and IMP phase:

* **co-simulation**: the case runner (:func:`.runner.run_case` through :func:`.sweep.run_sweep`:
  one worker process per case, finished case folders ``<out>/cases/mu<mu>_<controller>`` are
  reused), read back from each case's ``summary.json``;
* **harmonic balance**: ``reference.build_case(mu)`` and ``reference.solve_coupled`` with the
  co-simulation's fixed rotor trim (``CoupledOptions(trim="fixed")``), baseline and with the
  IMP's steady-state condition (:func:`imp_control_spec`) from the controller FMU's own stored
  design (its ``resources/controller.npz``: regulated channels, ``W``, ``R``, the design
  transfer ``G_c``, target and loop delay; re-discretised at the co-simulation's step), and
  ``reference.floquet_analysis`` baseline and with that same controller in the loop.
  The controller regulates the *samples* it reads at the communication points and writes a
  held command one step late; the condition is imposed with those semantics
  (:class:`SamplingModel`) and the controlled amplitudes are compared as samples
  (:func:`sampled_amplitudes`), as the co-simulation reports them (docs/verify_imp.md).

The comparison (:func:`compare_amplitudes`) follows the issue's acceptance rule: an amplitude is
*significant* when the harmonic-balance value is at least 1 % of the largest of its family
(``reference.compare.family``: hub forces, hub moments, accelerations, actuator forces, strokes;
same mu and phase); significant amplitudes must agree within 1 % relative, the smaller station
accelerations within 0.002 g absolute; the smaller amplitudes of other families are listed
but not judged (``n/a``).  Outputs: ``verify.csv`` (columns exactly ``mu, phase, quantity,
cosim, hb, rel_diff``), ``verify.md`` (the table with the check per row and a summary line, the
Floquet table) and ``floquet.csv``.
"""

from __future__ import annotations

import csv
import json
import math
import time
import zipfile
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .errors import CaseError
from .prepare import CONTROLLERS
from .summary import CONTINUOUS_BASES

__all__ = [
    "CSV_COLUMNS",
    "FLOQUET_COLUMNS",
    "PHASES",
    "HbResult",
    "IMP_CONDITIONS",
    "SAMPLED_OUTPUTS",
    "SamplingModel",
    "VerifyRow",
    "compare_amplitudes",
    "flatten_phase_block",
    "floquet_rows",
    "imp_control_spec",
    "format_table",
    "load_fmu_controller",
    "parse_verify_mu",
    "plot_differences",
    "run_verify",
    "sampled_amplitudes",
    "summary_line",
    "solve_reference",
    "write_floquet_csv",
    "write_verify_csv",
    "write_verify_md",
]

#: columns of ``verify.csv`` (the issue's contract)
CSV_COLUMNS: tuple[str, ...] = ("mu", "phase", "quantity", "cosim", "hb", "rel_diff")
#: columns of ``floquet.csv``
FLOQUET_COLUMNS: tuple[str, ...] = ("mu", "phase", "mode", "label", "blade_dof",
                                    "blade_phase", "frequency_per_rev", "frequency_hz",
                                    "decay_rate_per_s", "damping_ratio", "blade_fraction")
#: summary.json phase blocks compared, in order
PHASES: tuple[str, ...] = ("baseline", "controlled")
#: advance ratios the harmonic-balance reference accepts [-]
MU_RANGE = (0.05, 0.45)
#: acceptance: significance threshold relative to the family's largest amplitude [-]
SIGNIFICANCE = 0.01
#: acceptance: relative tolerance on significant amplitudes [-]
REL_TOL = 0.01
#: acceptance: absolute tolerance on the smaller station accelerations [g]
ACCEL_ABS_TOL_G = 0.002


@dataclass(frozen=True)
class VerifyRow:
    """One compared amplitude.

    Attributes
    ----------
    mu : float
        Advance ratio [-].
    phase : str
        ``"baseline"`` or ``"controlled"``.
    quantity : str
        Flat amplitude name (``hub_loads_nbrev.Fz_N``, ``accel_nbrev_g.pilot.z``,
        ``actuators.force_N.1``, ``actuators.stroke_m.1``), unit in the name.
    cosim, hb : float
        Nb/rev amplitude from the co-simulation and from the harmonic balance [unit of the
        quantity: N, N m, g, m].
    rel_diff : float
        ``|cosim - hb| / |hb|`` [-] (0 when both are 0, inf when only ``hb`` is 0).
    family : str
        Quantity group of the rule.
    significant : bool
        ``|hb|`` at least 1 % of the family's largest ``|hb|``.
    check : str
        ``"pass"``, ``"FAIL"`` or ``"n/a"`` (small amplitude outside the accelerations).
    """

    mu: float
    phase: str
    quantity: str
    cosim: float
    hb: float
    rel_diff: float
    family: str
    significant: bool
    check: str


def flatten_phase_block(block: Mapping) -> dict[str, float]:
    """A ``summary.json`` phase block -> flat amplitude dict (``CoupledSolution.amplitudes``
    names): hub loads [N, N m], station accelerations [g], actuator forces [N], strokes [m]."""
    try:
        out = {f"hub_loads_nbrev.{k}": float(v) for k, v in block["hub_loads_nbrev"].items()}
        for station, axes in block["accel_nbrev_g"].items():
            out.update({f"accel_nbrev_g.{station}.{a}": float(v) for a, v in axes.items()})
        for key in ("force_N", "stroke_m"):
            out.update({f"actuators.{key}.{i + 1}": float(v)
                        for i, v in enumerate(block["actuators"][key])})
    except (KeyError, AttributeError, TypeError) as exc:
        raise CaseError(f"summary phase block lacks {exc}: not a summary.json of `acsr run`"
                        ) from None
    return out


def compare_amplitudes(mu: float, phase: str, cosim: Mapping[str, float],
                       hb: Mapping[str, float]) -> list[VerifyRow]:
    """Rows of the comparison of one mu and phase, with the acceptance check per row.

    Parameters
    ----------
    mu : float
        Advance ratio [-].
    phase : str
        Phase name.
    cosim, hb : mapping
        Flat amplitude dicts (co-simulation, harmonic balance); the quantities of ``cosim``
        are compared, each must exist in ``hb``.
    """
    from reference.compare import family

    missing = [k for k in cosim if k not in hb]
    if missing:
        raise CaseError(f"quantity '{missing[0]}' of the co-simulation has no harmonic-balance "
                        "value")
    peaks: dict[str, float] = {}
    for k in cosim:
        peaks[family(k)] = max(peaks.get(family(k), 0.0), abs(hb[k]))
    rows = []
    for k, c in cosim.items():
        h = float(hb[k])
        d = abs(float(c) - h)
        rel = d / abs(h) if h != 0.0 else (0.0 if d == 0.0 else math.inf)
        fam = family(k)
        sig = peaks[fam] > 0.0 and abs(h) >= SIGNIFICANCE * peaks[fam]
        if sig:
            check = "pass" if rel <= REL_TOL else "FAIL"
        elif fam == "accel":
            check = "pass" if d <= ACCEL_ABS_TOL_G else "FAIL"
        else:
            check = "n/a"
        rows.append(VerifyRow(float(mu), phase, k, float(c), h, rel, fam, sig, check))
    return rows


@dataclass
class HbResult:
    """Harmonic-balance results of one advance ratio.

    Attributes
    ----------
    amplitudes : dict
        Phase -> flat amplitude dict.
    floquet : dict
        Phase -> ``reference.FloquetResult``.
    seconds : dict
        Wall times [s]: ``case``, ``baseline``, ``controlled``, ``floquet_baseline``,
        ``floquet_controlled``.
    failures : dict
        Phase -> why the harmonic balance has no solution for it (e.g. the controlled phase
        beyond the fixed-trim fold, ``reference.SteadyStateFoldError``); its other phases
        are still compared.
    """

    amplitudes: dict[str, dict[str, float]]
    floquet: dict
    seconds: dict[str, float]
    failures: dict[str, str] = field(default_factory=dict)


def load_fmu_controller(fmu: str | Path):
    """The controller a controller FMU runs (its ``resources/controller.npz``), rebuilt with
    :func:`fmus.controller.load_controller`."""
    import tempfile

    from fmus.controller import load_controller

    fmu = Path(fmu)
    try:
        with zipfile.ZipFile(fmu) as archive, tempfile.TemporaryDirectory() as tmp:
            archive.extract("resources/controller.npz", tmp)
            return load_controller(Path(tmp) / "resources" / "controller.npz")
    except (KeyError, zipfile.BadZipFile, FileNotFoundError):
        raise CaseError(f"controller FMU '{fmu}' has no resources/controller.npz (not a "
                        "controller FMU of `acsr build`)") from None


#: station accelerations and strokes whose sample phasors :func:`sampled_amplitudes` corrects
SAMPLED_OUTPUTS: tuple[str, ...] = (
    *(f"{s}.a{a}" for s in ("pilot", "midcabin", "rearcabin", "cg", "actbase1", "actbase2",
                            "actbase3", "actbase4", "acttip1", "acttip2", "acttip3", "acttip4")
      for a in "xyz"),
    *(f"act.d{i}" for i in range(1, 5)))
#: hub-load names of the flat amplitude dict, in the order of the interface-mass rows
HUB_LOAD_KEYS: tuple[str, ...] = ("Fx_N", "Fy_N", "Fz_N", "Mx_Nm", "My_Nm", "Mz_Nm")
#: the fuselage's hub accelerations, in the order of the interface-mass rows
HUB_ACCELERATIONS: tuple[str, ...] = ("hub.ax", "hub.ay", "hub.az", "hub.alx", "hub.aly",
                                      "hub.alz")
#: the two IMP conditions the harmonic balance can impose (docs/verify_imp.md)
IMP_CONDITIONS: tuple[str, ...] = ("sampled", "continuous")


@dataclass(frozen=True)
class SamplingModel:
    """How the co-simulation's samples of the fuselage outputs differ from the continuous-time
    Nb/rev phasors the harmonic balance computes, for a held, delayed actuator command.

    With the command samples ``u_k`` (phasor ``U_s``) held over a step and applied one step
    late (``w_k = u_{k-1}``, the master's explicit coupling of the controller), the force's
    fundamental is ``U_c = H U_s`` and the samples of an output read at the communication
    points have the phasor ``Y_s = Y_c + Delta U_s``, ``Delta = G_loop - H G(j omega_d)``: the
    staircase's harmonics aliased onto Nb/rev, mostly through the airframe's direct feedthrough
    of force to acceleration (docs/controller.md section 8).  ``Delta`` is the bound fuselage
    model's (the rotor is assumed not to change the aliasing, the controller design's own
    assumption; measured in docs/verify_imp.md).

    Attributes
    ----------
    outputs : tuple of str
        Fuselage output names (rows of ``delta``).
    delta : (n, 4) complex array
        ``Delta`` [output unit / N].
    hold : complex
        ``H = (1 - exp(-j w dt)) / (j w dt) exp(-j w dt delay)`` [-].
    hub_delta : (6, 4) complex array, optional
        Aliasing of the Rotor's hub-load samples ``F_blades + M_r a_hub`` through the sampled
        hub acceleration in its interface-mass term, ``M_r Delta_hub`` [N/N, N m/N] (the
        blades' own part is not modelled; measured in docs/verify_imp.md); ``None``: none.
    """

    outputs: tuple[str, ...]
    delta: np.ndarray
    hold: complex
    hub_delta: np.ndarray | None = None

    @classmethod
    def of(cls, state_space, outputs: Sequence[str], dt: float, omega: float,
           delay: int = 1, interface_mass: np.ndarray | None = None) -> SamplingModel:
        """From a fuselage state space (``FuselageModel.state_space``) at step ``dt`` [s],
        frequency ``omega`` [rad/s] and ``delay`` whole steps; with the rotor's
        ``interface_mass`` (6, 6) [kg, kg m, kg m^2] also :attr:`hub_delta`."""
        from fmus.controller import DesignPlant
        from fmus.controller.regulation import ACTUATORS
        from fmus.controller.sampling import SampledPlant

        outputs = tuple(outputs)
        hub = HUB_ACCELERATIONS if interface_mass is not None else ()
        rows = tuple(dict.fromkeys(outputs + hub))
        plant = DesignPlant.from_model(state_space).select(ACTUATORS, rows)
        sampled = SampledPlant.from_plant(plant, dt, delay)
        wdt = omega * dt
        hold = complex((1 - np.exp(-1j * wdt)) / (1j * wdt) * np.exp(-1j * wdt * delay))
        full = sampled.loop_response(omega) - hold * plant.frequency_response(omega)
        delta = full[[rows.index(n) for n in outputs]]
        hub_delta = None
        if interface_mass is not None:
            hub_delta = np.asarray(interface_mass, dtype=float) @ full[
                [rows.index(n) for n in hub]]
        return cls(outputs, delta, hold, hub_delta)

    def rows(self, names: Sequence[str]) -> np.ndarray:
        """Rows of :attr:`delta` for ``names``."""
        return self.delta[[self.outputs.index(n) for n in names]]


def imp_control_spec(controller, sampling: SamplingModel, condition: str = "sampled"):
    """The ``reference.ControlSpec`` of the IMP's steady state, as the controller has it.

    The IMP's internal model forces the Nb/rev phasor of ``M y_k + (R - M Delta_c) u_{k-1}``
    (rotated) to zero: ``M Y_s + (R - M Delta_c) U_s = 0`` with ``M = G_e^H W`` (``G_e`` the
    problem's effective matrix), ``Delta_c`` its sampling correction (zero for the target
    "sampled") and ``Y_s``, ``U_s`` the phasors of the *samples* it reads and writes.

    * ``"sampled"`` (default: the co-simulation's semantics): with ``Y_s = Y_c + Delta U_s``
      and ``U_c = H U_s`` (:class:`SamplingModel`) the condition on the harmonic balance's
      continuous-time phasors is ``M Y_c + [M (Delta - Delta_c) + R] U_c / H = 0``:
      ``ControlSpec(design_transfer=G_e, W, R=[M (Delta - Delta_c) + R] / H)`` (complex).
    * ``"continuous"``: ``G_d^H W Y_c + R U_c = 0`` with the design transfer ``G_d``, i.e. the
      controller's outputs read as continuous-time signals (what ``acsr verify`` imposed
      before; it is the IMP's steady state only for the target "continuous" and dt -> 0).

    Parameters
    ----------
    controller : fmus.controller.ImpController
        The co-simulation's controller (at the co-simulation's step).
    sampling : SamplingModel
        Must contain the controller's sensors.
    condition : {"sampled", "continuous"}
    """
    from reference import ControlSpec

    if condition not in IMP_CONDITIONS:
        raise CaseError(f"condition = {condition!r} is outside the valid set "
                        f"{', '.join(IMP_CONDITIONS)}")
    problem = controller.problem
    sensors = tuple(problem.sensors)
    if condition == "continuous":
        return ControlSpec("sensors", sensors=sensors, W=problem.W, R=problem.R,
                           design_transfer=problem.design_matrix())
    G_e = problem.effective_matrix()
    M = G_e.conj().T @ problem.W
    delta = sampling.rows(sensors)
    R_eff = (M @ (delta - problem.sampling_correction()) + problem.R) / sampling.hold
    return ControlSpec("sensors", sensors=sensors, W=problem.W, R=R_eff, design_transfer=G_e)


def case_control_spec(case, controller, condition: str = "sampled"):
    """The IMP's ``ControlSpec`` (:func:`imp_control_spec`) for a reference case, with the
    :class:`SamplingModel` of the case's fuselage at the controller's step and delay.

    Returns
    -------
    (reference.ControlSpec, SamplingModel)
    """
    c = controller.common
    sampling = SamplingModel.of(case.fuselage.state_space, SAMPLED_OUTPUTS, c.dt, c.omega_d,
                                controller.problem.delay, case.model.interface_mass)
    return imp_control_spec(controller, sampling, condition), sampling


def sampled_amplitudes(solution, sampling: SamplingModel,
                       accelerations: str = "continuous") -> dict[str, float]:
    """``solution.amplitudes()`` with the co-simulation's sample semantics: the outputs of
    :attr:`SamplingModel.outputs` as ``|Y_c + Delta U_c / H|`` [g, m], the actuator forces as
    the command samples ``|U_c / H|`` [N], the hub loads (with :attr:`SamplingModel.hub_delta`)
    as ``|F_c + M_r Delta_hub U_c / H|`` [N, N m] (the aliasing of the blades' own loads is
    not modelled).  ``accelerations="continuous"`` (the co-simulation's summaries since the
    Fuselage outputs station velocities: ``accel_basis``) keeps the harmonic balance's
    continuous station accelerations; ``"samples"`` treats them like the other outputs."""
    if accelerations not in ("continuous", "samples"):
        raise CaseError(f"accelerations = {accelerations!r} is outside the valid set "
                        "continuous, samples")
    amps = solution.amplitudes()
    u_s = np.asarray(solution.actuator_phasors) / sampling.hold
    if sampling.hub_delta is not None:
        c = np.asarray(solution.hub_load_coefficients)
        loads = (c[1] - 1j * c[2]) + sampling.hub_delta @ u_s
        for key, f in zip(HUB_LOAD_KEYS, loads, strict=True):
            amps[f"hub_loads_nbrev.{key}"] = float(abs(f))
    ys = np.array([solution.output_phasor(n) for n in sampling.outputs]) + sampling.delta @ u_s
    for name, y in zip(sampling.outputs, ys, strict=True):
        head, _, tail = name.rpartition(".")
        if tail.startswith("a") and len(tail) == 2:
            if accelerations == "samples":
                amps[f"accel_nbrev_g.{head}.{tail[1]}"] = float(abs(y)) / 9.80665
        else:
            amps[f"actuators.stroke_m.{tail[1:]}"] = float(abs(y))
    for i, u in enumerate(u_s, start=1):
        amps[f"actuators.force_N.{i}"] = float(abs(u))
    return amps


def solve_reference(mu: float, controller, n_blades: int = 4, floquet: bool = True,
                    condition: str = "sampled", accelerations: str = "continuous",
                    fixed_trim: Sequence[float] | None = None,
                    trim_loads: Sequence[float] | None = None) -> HbResult:
    """Harmonic balance and Floquet analysis of one advance ratio, baseline and controlled.

    Parameters
    ----------
    mu : float
        Advance ratio [-], 0.05..0.45.
    controller : fmus.controller.ImpController
        The controller of the co-simulation (:func:`load_fmu_controller`); its design problem
        gives the regulated sensors, ``W``, ``R`` and the design transfer of the
        ``ControlSpec``, and the controller itself closes the loop of the Floquet analysis.
    n_blades : int
        Nb [-].
    floquet : bool
        Also the Floquet analyses.
    condition : {"sampled", "continuous"}
        IMP condition of the controlled solve and semantics of its amplitudes
        (:func:`imp_control_spec`; ``"sampled"``: the co-simulation's, compared like for like
        through :func:`sampled_amplitudes`).
    accelerations : {"continuous", "samples"}
        Semantics of the co-simulation's station accelerations (its summary's
        ``accel_basis``), passed to :func:`sampled_amplitudes`.
    fixed_trim : sequence of 6 float, optional
        The held ``(lambda, theta0, theta1c, theta1s, alphaR, phiS)`` [-, rad] of a
        re-trimmed co-simulation (:func:`cosim_trim_vector`); default the isolated trim.
    trim_loads : sequence of 6 float, optional
        The Fuselage's trim balance of that co-simulation [N, N m]; default the isolated
        trim's mean loads.
    """
    from reference import CoupledOptions, build_case, floquet_analysis, solve_coupled

    options = CoupledOptions(trim="fixed", fixed_trim=None if fixed_trim is None
                             else tuple(float(v) for v in fixed_trim))
    seconds: dict[str, float] = {}
    t0 = time.perf_counter()
    case = build_case(mu, n_blades=n_blades, fuselage_options=None if trim_loads is None
                      else {"trim_loads": np.asarray(trim_loads, dtype=float)})
    spec, sampling = case_control_spec(case, controller, condition)
    seconds["case"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    base = solve_coupled(case=case, options=options)
    seconds["baseline"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    failures: dict[str, str] = {}
    try:
        ctrl = solve_coupled(case=case, options=options, control=spec, initial=base)
    except _reference_failures() as exc:  # e.g. beyond the fixed-trim fold: baseline only
        ctrl = None
        failures["controlled"] = str(exc)
    seconds["controlled"] = time.perf_counter() - t0
    results = {}
    if floquet:
        t0 = time.perf_counter()
        results["baseline"] = floquet_analysis(case, base)
        seconds["floquet_baseline"] = time.perf_counter() - t0
        if ctrl is not None:
            t0 = time.perf_counter()
            results["controlled"] = floquet_analysis(case, ctrl, controller=controller)
            seconds["floquet_controlled"] = time.perf_counter() - t0
    amplitudes = {"baseline": base.amplitudes()}
    if ctrl is not None:
        amplitudes["controlled"] = (sampled_amplitudes(ctrl, sampling, accelerations)
                                    if condition == "sampled" else ctrl.amplitudes())
    return HbResult(amplitudes, results, seconds, failures)


def retrimmed_trim(mu: float, controller, n_blades: int = 4
                   ) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Controls and balance of the coupled trim with the IMP on (``acsr verify --retrim``).

    The coupled harmonic balance with the propulsive trim solved (``trim="coupled"``) and the
    IMP's sampled-data condition: its ``(theta0, theta1c, theta1s, alphaR, phiS)`` [rad] and
    its mean hub loads [N, N m].  A co-simulation holding those controls, with those loads as
    the Fuselage's trim balance, has the same controlled periodic solution with no static
    deflection (``test_held_coupled_trim_reproduces_the_coupled_solution``); with the isolated
    trim's controls that solution ceases to exist above mu ~ 0.3835 (docs/reference_hb.md).
    """
    from reference import CoupledOptions, build_case, solve_coupled

    case = build_case(mu, n_blades=n_blades)
    options = CoupledOptions(trim="coupled")
    base = solve_coupled(case=case, options=options)
    ctrl = solve_coupled(case=case, options=options, initial=base,
                         control=case_control_spec(case, controller)[0])
    controls = tuple(float(v) for v in ctrl.trim_vector[1:6])
    loads = tuple(float(v) for v in np.asarray(ctrl.hub_load_coefficients)[0])
    return controls, loads


def cosim_trim_vector(summary: Mapping) -> tuple[float, ...]:
    """``(lambda, theta0, theta1c, theta1s, alphaR, phiS)`` [-, rad] the co-simulated Rotor
    held (its ``summary.json`` ``trim`` block, angles in degrees)."""
    trim = summary["trim"]
    return (float(trim["lambda"]), *(math.radians(float(trim[f"{k}_deg"])) for k in
                                     ("theta0", "theta1c", "theta1s", "alphaR", "phiS")))


def floquet_rows(mu: float, phase: str, result, max_frequency_per_rev: float = 1.0
                 ) -> list[dict]:
    """Rows of ``floquet.csv`` for one analysis: every mode up to ``max_frequency_per_rev``
    [1/rev]; the regressive lag mode is named ``regressive_lag``, the others ``mode<k>``."""
    try:
        lag = result.regressive_lag()
    except RuntimeError:
        lag = None
    rows = []
    for k, mode in enumerate(result.modes):
        if mode.frequency_per_rev > max_frequency_per_rev and mode is not lag:
            continue
        rows.append({"mu": float(mu), "phase": phase,
                     "mode": "regressive_lag" if mode is lag else f"mode{k}",
                     "label": mode.label, "blade_dof": mode.blade_dof,
                     "blade_phase": mode.blade_phase,
                     "frequency_per_rev": mode.frequency_per_rev,
                     "frequency_hz": mode.frequency_hz,
                     "decay_rate_per_s": mode.decay_rate_per_s,
                     "damping_ratio": mode.damping_ratio,
                     "blade_fraction": mode.blade_fraction})
    return rows


def write_verify_csv(rows: Iterable[VerifyRow], path: str | Path) -> Path:
    """``verify.csv`` with exactly :data:`CSV_COLUMNS`."""
    path = Path(path)
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(CSV_COLUMNS)
        for r in rows:
            writer.writerow([f"{r.mu:g}", r.phase, r.quantity, repr(r.cosim), repr(r.hb),
                             repr(r.rel_diff)])
    return path


def write_floquet_csv(rows: Iterable[Mapping], path: str | Path) -> Path:
    """``floquet.csv`` with :data:`FLOQUET_COLUMNS`."""
    path = Path(path)
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=FLOQUET_COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: row[k] for k in FLOQUET_COLUMNS})
    return path


def format_table(rows: Sequence[VerifyRow]) -> str:
    """Plain-text table (mu, phase, quantity, cosim, hb, rel_diff, check)."""
    lines = [f"{'mu':>5} {'phase':<10} {'quantity':<28} {'cosim':>12} {'hb':>12} "
             f"{'rel_diff':>9} check"]
    for r in rows:
        lines.append(f"{r.mu:5.3f} {r.phase:<10} {r.quantity:<28} {r.cosim:12.5g} "
                     f"{r.hb:12.5g} {r.rel_diff:9.2e} {r.check}")
    return "\n".join(lines)


def summary_line(rows: Sequence[VerifyRow]) -> str:
    """One line: rows passed / failed / not judged, worst significant relative difference."""
    passed = sum(r.check == "pass" for r in rows)
    failed = [r for r in rows if r.check == "FAIL"]
    sig = [r for r in rows if r.significant]
    worst = max(sig, key=lambda r: r.rel_diff, default=None)
    text = (f"{'PASS' if not failed and rows else 'FAIL'}: {passed} of {len(rows)} rows pass, "
            f"{len(failed)} fail, {sum(r.check == 'n/a' for r in rows)} not judged")
    if worst is not None:
        text += (f"; largest relative difference of a significant amplitude "
                 f"{worst.rel_diff:.2%} ({worst.quantity}, mu = {worst.mu:g}, {worst.phase})")
    return text


def write_verify_md(rows: Sequence[VerifyRow], floquet: Sequence[Mapping], path: str | Path,
                    notes: Sequence[str] = ()) -> Path:
    """``verify.md``: summary line, acceptance rule, the table with the check per row, the
    Floquet table (regressive lag and least-damped mode per mu and phase)."""
    path = Path(path)
    out = ["# acsr verify: co-simulation against harmonic balance", "",
           f"**{summary_line(rows)}**", "",
           f"Rule (issue 7): every Nb/rev amplitude at least {SIGNIFICANCE:.0%} of the largest "
           f"of its family (same quantity group, mu and phase; harmonic-balance values) agrees "
           f"within {REL_TOL:.0%}; the smaller station accelerations within "
           f"{ACCEL_ABS_TOL_G} g absolute; the smaller amplitudes of other families are not "
           "judged (n/a). rel_diff = |cosim - hb| / |hb|.", ""]
    out += [f"* {n}" for n in notes]
    if notes:
        out.append("")
    out += ["| mu | phase | quantity | cosim | hb | rel_diff | significant | check |",
            "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r.mu:g} | {r.phase} | {r.quantity} | {r.cosim:.6g} | {r.hb:.6g} | "
                   f"{r.rel_diff:.2e} | {'yes' if r.significant else 'no'} | {r.check} |")
    out += ["", "## Floquet: regressive lag mode and least-damped mode", "",
            "| mu | phase | mode | label | frequency [1/rev] | frequency [Hz] | "
            "decay rate [1/s] | damping ratio |", "|---|---|---|---|---|---|---|---|"]
    groups: dict[tuple[float, str], list[Mapping]] = {}
    for row in floquet:
        groups.setdefault((row["mu"], row["phase"]), []).append(row)
    for (mu, phase), items in groups.items():
        picked = [r for r in items if r["mode"] == "regressive_lag"]
        least = min(items, key=lambda r: r["decay_rate_per_s"])
        if least not in picked:
            picked.append({**least, "mode": f"least damped ({least['mode']})"})
        for r in picked:
            out.append(f"| {mu:g} | {phase} | {r['mode']} | {r['label']} | "
                       f"{r['frequency_per_rev']:.4f} | {r['frequency_hz']:.3f} | "
                       f"{r['decay_rate_per_s']:.4f} | {r['damping_ratio']:.4f} |")
    out.append("")
    path.write_text("\n".join(out))
    return path


def parse_verify_mu(spec: str) -> list[float]:
    """``--mu`` of ``acsr verify``: as :func:`.sweep.parse_mu_list`, limited to the range of the
    harmonic-balance reference."""
    from .sweep import parse_mu_list

    mus = parse_mu_list(spec)
    for mu in mus:
        if not MU_RANGE[0] <= mu <= MU_RANGE[1]:
            raise CaseError(f"mu = {mu:g} is outside the valid range {MU_RANGE[0]:g}.."
                            f"{MU_RANGE[1]:g} of the harmonic-balance reference")
    return mus


def plot_differences(rows: Sequence[VerifyRow], path: str | Path) -> Path:
    """``verify.png``: relative difference of every significant amplitude [-] (log scale, one
    panel per phase, one marker series per mu) against the 1 % line, and the absolute
    difference of the small accelerations [g] against 0.002 g."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    quantities = list(dict.fromkeys(r.quantity for r in rows))
    mus = sorted({r.mu for r in rows})
    fig, axes = plt.subplots(2, len(PHASES), figsize=(15, 8), sharex=True, squeeze=False)
    for col, phase in enumerate(PHASES):
        top, bottom = axes[0][col], axes[1][col]
        for mu in mus:
            sel = [r for r in rows if r.phase == phase and r.mu == mu]
            sig = [r for r in sel if r.significant and r.rel_diff > 0 and math.isfinite(r.rel_diff)]
            top.plot([quantities.index(r.quantity) for r in sig], [r.rel_diff for r in sig],
                     "o", ms=4, label=f"mu = {mu:g}")
            small = [r for r in sel if not r.significant and r.family == "accel"]
            bottom.plot([quantities.index(r.quantity) for r in small],
                        [abs(r.cosim - r.hb) for r in small], "s", ms=4, label=f"mu = {mu:g}")
        top.axhline(REL_TOL, color="k", lw=1, ls="--", label="1 % tolerance")
        rel_all = [r.rel_diff for r in rows if r.phase == phase and r.significant
                   and r.rel_diff > 0 and math.isfinite(r.rel_diff)]
        top.set_ylim(0.5 * min([1e-4, *rel_all]), 2.0 * max([10 * REL_TOL, *rel_all]))
        top.set_yscale("log")
        bottom.axhline(ACCEL_ABS_TOL_G, color="k", lw=1, ls="--", label="0.002 g tolerance")
        small_all = [abs(r.cosim - r.hb) for r in rows if r.phase == phase
                     and not r.significant and r.family == "accel"]
        bottom.set_ylim(0.0, 1.1 * max([2 * ACCEL_ABS_TOL_G, *small_all]))
        top.set_title(f"{phase}: significant amplitudes")
        top.set_ylabel("|cosim - hb| / |hb| [-]")
        bottom.set_title(f"{phase}: small accelerations")
        bottom.set_ylabel("|cosim - hb| [g]")
        bottom.set_xticks(range(len(quantities)))
        bottom.set_xticklabels([q.split(".", 1)[1] for q in quantities], rotation=90,
                               fontsize=6)
        top.legend(fontsize=7)
        top.grid(True, which="both", alpha=0.3)
        bottom.grid(True, alpha=0.3)
    fig.suptitle("acsr verify: co-simulation against harmonic balance (Nb/rev amplitudes)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _controller_fmu(system: Path, controller: str) -> Path:
    key = controller.lower()
    if key != "imp" and not key.endswith(".fmu"):
        raise CaseError(f"controller '{controller}' is not supported by verify; valid: imp or "
                        "the path of an IMP controller FMU (*.fmu) (the harmonic balance models "
                        "the IMP's steady state)")
    fmu = system.parent / CONTROLLERS["imp"] if key == "imp" else Path(controller)
    if not fmu.is_file():
        raise CaseError(f"controller FMU '{fmu}' not found (run `acsr build` first)")
    return fmu


#: case options that change the co-simulated numbers: a reused case must have been run with them
_RESULT_OPTIONS = ("blades", "step", "algorithm", "accelerator", "rtol_interface",
                   "max_iterations", "steady_rtol", "max_revs", "min_revs", "confirm")


def _reference_failures() -> tuple[type[BaseException], ...]:
    """Exceptions of the reference solver that mean "no harmonic-balance result at this mu"."""
    from fmus.rotor.harmonic_balance import ConvergenceError

    return (ConvergenceError,)


def _communication_step(options, omega: float) -> float:
    """The co-simulation's communication step [s] of ``options`` (``CaseOptions``) at the rotor
    speed ``omega`` [rad/s]."""
    from .runner import CaseOptions, steps_per_revolution

    options = options if options is not None else CaseOptions()
    steps = (steps_per_revolution(options.step, omega) if options.step is not None
             else options.steps_per_rev)
    return 2.0 * math.pi / omega / steps


def _input_interpolation(options) -> str:
    """``"ramp"`` or ``"hold"``: the coupled inputs' interpolation of the sweep's cases (at the
    reference rotor speed, which sets the steps per revolution of a ``--step`` in seconds)."""
    from fmus.rotor.parameters import RotorParameters

    from .runner import CaseOptions, resolved_input_interpolation, steps_per_revolution

    options = options if options is not None else CaseOptions()
    steps = (steps_per_revolution(options.step, float(RotorParameters().Omega))
             if options.step is not None else options.steps_per_rev)
    return resolved_input_interpolation(replace(options, steps_per_rev=int(steps)))


def _check_reused_cases(folder: Path, cases, options) -> None:
    """Refuse to reuse a finished case folder that was run with other case options (another
    ``--step``, say): its numbers would be compared as if they were this run's."""
    from dataclasses import asdict

    from .runner import CaseOptions

    wanted = asdict(options if options is not None else CaseOptions())
    for case in cases:
        path = folder / case.name / "summary.json"
        if not path.is_file():
            continue
        recorded = json.loads(path.read_text()).get("options", {})
        for key in _RESULT_OPTIONS:
            if key in recorded and recorded[key] != wanted[key]:
                raise CaseError(f"finished case {path.parent} was run with {key} = "
                                f"{recorded[key]!r}, not {wanted[key]!r}: use another --out "
                                "or remove that folder")


def run_verify(system: str | Path, out: str | Path, mus: Sequence[float],
               controller: str = "imp", jobs: int = 1, options=None,
               log: Callable[..., None] | None = print,
               reference: Callable[[float], HbResult] | None = None,
               retrim: bool = False) -> dict:
    """Run both paths for every mu and write ``verify.csv``, ``verify.md``, ``floquet.csv``.

    Parameters
    ----------
    system : str or Path
        The helicopter SSP of ``acsr build``.
    out : str or Path
        Results folder; the co-simulation cases go to ``out/cases`` (finished ones reused).
    mus : sequence of float
        Advance ratios [-].
    controller : str
        ``imp`` or the path of an IMP controller FMU.
    jobs : int
        Worker processes of the co-simulation cases, >= 1.
    options : CaseOptions, optional
        Options of every case (as ``acsr run``).
    log : callable or None
        Progress lines.
    reference : callable, optional
        ``mu -> HbResult`` (default :func:`solve_reference` with the controller FMU's design).
    retrim : bool
        Fly every case with the controls re-trimmed for the controller on
        (:func:`retrimmed_trim`, one case per mu, run one after the other) and compare with
        the harmonic balance at the controls the co-simulated Rotor held: the controlled
        comparison where the isolated trim's steady state does not exist (mu = 0.4).

    Returns
    -------
    dict
        ``rows`` (list of VerifyRow), ``floquet`` (rows), ``failed_cases``, ``hb_seconds``
        (mu -> wall times [s]), ``paths``.
    """
    from .sweep import run_sweep, sweep_cases

    say = log or (lambda *a, **k: None)
    bases: dict[float, str] = {}  # mu -> the co-simulation's acceleration semantics
    system = Path(system)
    if not system.is_file():
        raise CaseError(f"system file '{system}' does not exist (run `acsr build` first)")
    if options is not None:
        options.validate()
    fmu = _controller_fmu(system, controller)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    from .runner import CaseOptions

    retrims: dict[float, tuple[tuple[float, ...], tuple[float, ...]]] = {}
    held: dict[float, tuple[float, ...]] = {}  # mu -> the trim vector the co-simulation held
    nb = options.blades if options is not None else 4
    if reference is None or retrim:
        ctrl = load_fmu_controller(fmu)
        # the case binds the communication step into the controller (re-discretised there)
        ctrl = ctrl.for_step(_communication_step(options, ctrl.common.Omega))
    if reference is None:
        def reference(mu: float) -> HbResult:
            loads = retrims[mu][1] if mu in retrims else None
            return solve_reference(mu, ctrl, n_blades=nb, accelerations=bases.get(mu,
                                                                                   "samples"),
                                   fixed_trim=held.get(mu), trim_loads=loads)

    _check_reused_cases(out / "cases", sweep_cases(list(mus), [controller]), options)
    if not retrim:
        say(f"co-simulation: {len(mus)} case(s) into {out / 'cases'} ({jobs} job(s))")
        sweep = run_sweep(system, out / "cases", list(mus), [controller], jobs=jobs,
                          options=options, log=log)
    else:
        sweep = {"failed": []}
        for mu in mus:
            say(f"re-trimming mu = {mu:g} with the controller on (coupled harmonic balance) ...")
            try:
                retrims[mu] = retrimmed_trim(mu, ctrl, nb)
            except _reference_failures() as exc:
                say(f"  FAILED: {exc}")
                continue
            controls, loads = retrims[mu]
            case_options = replace(options if options is not None else CaseOptions(),
                                   rotor_controls=controls, fuselage_trim_loads=loads)
            say(f"co-simulation, mu = {mu:g}, controls held at theta0 "
                f"{math.degrees(controls[0]):.4f}, theta1c {math.degrees(controls[1]):.4f}, "
                f"theta1s {math.degrees(controls[2]):.4f}, alphaR "
                f"{math.degrees(controls[3]):.4f}, phiS {math.degrees(controls[4]):.4f} deg")
            result = run_sweep(system, out / "cases", [mu], [controller], jobs=1,
                               options=case_options, log=log)
            sweep["failed"] += result["failed"]
    rows: list[VerifyRow] = []
    floquet: list[dict] = []
    hb_seconds: dict[float, dict[str, float]] = {}
    notes: list[str] = []
    for case in sweep_cases(list(mus), [controller]):
        summary_path = out / "cases" / case.name / "summary.json"
        if not summary_path.is_file():
            notes.append(f"mu = {case.mu:g}: co-simulation case failed (see "
                         f"{out / 'cases' / (case.name + '.failed.txt')}); not compared")
            continue
        summary = json.loads(summary_path.read_text())
        if retrim:
            if case.mu not in retrims:
                notes.append(f"mu = {case.mu:g}: the re-trim (coupled harmonic balance with "
                             "the controller) failed; not compared")
                continue
            held[case.mu] = cosim_trim_vector(summary)
        basis = summary.get("controlled", summary.get("baseline", {})).get("accel_basis")
        bases[case.mu] = "continuous" if basis in CONTINUOUS_BASES else "samples"
        if not summary.get("converged", True):
            notes.append(f"mu = {case.mu:g}: the co-simulation did NOT reach the periodic "
                         "steady state (summary.json converged = false)")
        say(f"harmonic balance and Floquet, mu = {case.mu:g} ...")
        try:
            hb = reference(case.mu)
        except _reference_failures() as exc:
            notes.append(f"mu = {case.mu:g}: the harmonic balance failed ({exc}); not compared")
            say(f"  FAILED: {exc}")
            continue
        hb_seconds[case.mu] = hb.seconds
        for phase, why in hb.failures.items():
            notes.append(f"mu = {case.mu:g}: the harmonic balance has no {phase} solution "
                         f"({why}); that phase is not compared")
            say(f"  no {phase} solution: {why}")
        for phase in PHASES:
            if phase in summary and phase in hb.amplitudes:
                rows += compare_amplitudes(case.mu, phase, flatten_phase_block(summary[phase]),
                                           hb.amplitudes[phase])
            if phase in hb.floquet:
                floquet += floquet_rows(case.mu, phase, hb.floquet[phase])
        say("  " + ", ".join(f"{k} {v:.1f} s" for k, v in hb.seconds.items()))
    notes.append("controlled phase: the harmonic balance imposes the IMP's own steady-state "
                 "condition on the samples it reads and writes (held command, one step of "
                 "delay, outputs sampled at the communication points: imp_control_spec "
                 "'sampled'); its strokes, actuator forces and hub loads (interface-mass "
                 "term) are compared as samples (sampled_amplitudes), the station "
                 "accelerations as continuous amplitudes on both sides (the co-simulation's "
                 "from its summaries' accel_basis, the drift-free station displacements when "
                 "the Fuselage outputs them) unless a case reports samples "
                 "(docs/verify_imp.md)")
    step = options.step if options is not None else None
    interpolation = _input_interpolation(options)
    notes.append("co-simulation step: " + (f"{step:g} s" if step else "default 2 deg")
                 + f"; coupled inputs {interpolation}"
                 + (" (linear to the step-end value: second order in the step)"
                    if interpolation == "ramp" else
                    " (held over the step: first order in the step)")
                 + "; docs/verify_imp.md section 10")
    if retrim:
        notes.append("re-trimmed: every case held the rotor controls of the coupled trim with "
                     "the controller on (and the Fuselage balanced that trim's mean hub loads); "
                     "the harmonic balance holds the controls and inflow the co-simulated Rotor "
                     "held, with the same balance")
    paths = {"csv": write_verify_csv(rows, out / "verify.csv"),
             "floquet": write_floquet_csv(floquet, out / "floquet.csv"),
             "md": write_verify_md(rows, floquet, out / "verify.md", notes)}
    if rows and (options is None or options.plots):
        paths["png"] = plot_differences(rows, out / "verify.png")
    say(format_table(rows))
    say(summary_line(rows))
    for n in notes:
        say(f"note: {n}")
    say("wrote " + ", ".join(str(p) for p in paths.values()))
    return {"rows": rows, "floquet": floquet, "failed_cases": sweep["failed"],
            "hb_seconds": hb_seconds, "paths": paths}
