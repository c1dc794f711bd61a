"""Fixed-step co-simulation master for FMI 2.0 co-simulation FMUs described by an SSP system.

Generic: it knows FMI, SSP and numerics, nothing of the physics.  Algorithms at a fixed
communication step ``h``:

``jacobi``
    every FMU steps with the inputs implied by all outputs at ``t_n``;
``gauss-seidel``
    FMUs step one after another in a configurable order, each with the freshest outputs;
``iterative``
    every step is repeated from saved FMU states (``fmi2GetFMUstate`` / ``fmi2SetFMUstate``)
    until the held inputs agree with the outputs at the step end (fixed point accelerated by
    Aitken relaxation or IQN-ILS);
``auto``
    the loop gain is estimated at the start (:mod:`orchestrator.loop_gain`): Gauss-Seidel when
    it is below ``gain_threshold``, otherwise the iterative scheme.

Optional polynomial extrapolation of the held inputs (:mod:`orchestrator.extrapolation`); the
iterative scheme starts each step's unknowns from a polynomial predictor through their
converged values of the last steps.
Connectors start from the FMUs' outputs after initialisation.  Per step the master moves values
between contiguous float64 vectors that the FMUs read and write through pointers prepared once
(:mod:`orchestrator.unit`), so its own bookkeeping costs a few microseconds per step.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .coupling import (
    InterfaceNewton,
    gather_rows,
    interface_defect,
    make_accelerator,
    newton_update,
    push_history,
    start_step_rows,
)
from .errors import MasterError
from .extrapolation import hold_weights
from .loop_gain import LoopGain, estimate_loop_gain
from .results import RunResult, RunStatistics
from .ssp import Component, Connection, SystemStructure, check_system, load_system
from .unit import FmuUnit

ALGORITHMS = ("auto", "jacobi", "gauss-seidel", "iterative")
ACCELERATORS = ("iqn-ils", "aitken", "newton")


def _stderr(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


@dataclass
class MasterOptions:
    """Options of a run.

    Parameters
    ----------
    step
        Communication step ``h`` [s], > 0.
    algorithm
        One of :data:`ALGORITHMS`.
    order
        Gauss-Seidel order (component names, each once); default the SSD order.
    extrapolation
        Degree 0..3 of the input polynomial of Jacobi and Gauss-Seidel (0: plain hold of the
        latest value); the iterative scheme's first guess is ``predictor``.
    accelerator
        ``"iqn-ils"``, ``"aitken"`` or ``"newton"`` (iterative scheme; ``"newton"`` uses the
        interface Jacobian estimated by finite differences at the start of each run, fixed
        for the run).
    max_iterations
        Iterations per step of the iterative scheme, >= 1.
    rtol, atol
        Convergence of the iterative scheme: every channel's residual below
        ``rtol * scale + atol`` (``scale``: the channel's running magnitude, in its unit, over
        the master's steps so far; kept across :meth:`Master.run` calls and in snapshots, so a
        run split into several calls steps as one run).
    omega0
        First relaxation factor of the accelerators [-].
    reuse
        IQN-ILS: previous steps whose secant information is reused.
    gain_threshold
        ``auto`` picks Gauss-Seidel below this loop gain, the iterative scheme above [-].
    estimate_loop_gain
        Estimate the loop gain at the start (None: when every FMU can get and set its state).
    record_every
        Record every n-th communication point (>= 1).
    hold
        Iterative scheme: the held input equals the inputs implied by the outputs at the step
        end (``"end"``) or the mean of those at the step start and end (``"mid"``,
        trapezoidal).
    sweep
        Iterative scheme: FMUs stepped one after another in ``order`` within an iteration,
        each with the freshest outputs (``"gauss-seidel"``; the fixed point is then over the
        inputs whose source steps later) or all from the same inputs (``"jacobi"``).
    predictor
        Iterative scheme: degree 0..3 of the polynomial through the converged unknowns of the
        last steps that gives each step's first pass its guess (0: the values implied by the
        outputs at the step start).  Only the number of passes depends on it, not the
        converged answer.  None (default): ``extrapolation`` when it is > 0, else 3 (cubic:
        on a smooth interface its error is of order ``h^4``, so one Newton correction
        usually converges the step) with ``accelerator="newton"`` and 1 (linear) with Aitken
        and IQN-ILS, which iterate from the guess: a cubic through values converged only to
        a loose ``rtol`` amplifies their error about 8 times (Aitken at ``rtol = 1e-4``
        diverged on the helicopter case with it).
    explicit
        Iterative scheme: components coupled explicitly (Jacobi-like) inside it: every
        connection into or out of them holds the value implied by the outputs at the step
        start and is not part of the fixed point (e.g. a discrete controller whose design
        assumes a one-step loop delay); they step once per communication step, before the
        iterations, and are never rolled back (the same result as re-stepping them with the
        same held inputs in every iteration); default none.
    """

    step: float
    algorithm: str = "auto"
    order: list[str] | None = None
    extrapolation: int = 0
    accelerator: str = "iqn-ils"
    max_iterations: int = 50
    rtol: float = 1e-8
    atol: float = 1e-14
    omega0: float = 0.5
    reuse: int = 4
    gain_threshold: float = 0.5
    estimate_loop_gain: bool | None = None
    record_every: int = 1
    hold: str = "end"
    sweep: str = "gauss-seidel"
    explicit: list[str] | None = None
    predictor: int | None = None

    def validate(self) -> None:
        """Raise MasterError naming the first option outside its valid range."""
        if not (math.isfinite(self.step) and self.step > 0.0):
            raise MasterError(f"step = {self.step} s is outside the valid range > 0")
        if self.algorithm not in ALGORITHMS:
            raise MasterError(
                f"algorithm = {self.algorithm!r} is not one of {', '.join(ALGORITHMS)}"
            )
        if self.accelerator not in ACCELERATORS:
            raise MasterError(
                f"accelerator = {self.accelerator!r} is not one of {', '.join(ACCELERATORS)}"
            )
        if not 0 <= self.extrapolation <= 3:
            raise MasterError(
                f"extrapolation = {self.extrapolation} is outside the valid range 0..3"
            )
        if self.predictor is not None and not 0 <= self.predictor <= 3:
            raise MasterError(f"predictor = {self.predictor} is outside the valid range 0..3")
        if self.max_iterations < 1:
            raise MasterError(
                f"max_iterations = {self.max_iterations} is outside the valid range >= 1"
            )
        if not self.rtol > 0.0:
            raise MasterError(f"rtol = {self.rtol} is outside the valid range > 0")
        if not 0.0 < self.omega0 <= 1.0:
            raise MasterError(f"omega0 = {self.omega0} is outside the valid range (0, 1]")
        if self.hold not in ("end", "mid"):
            raise MasterError(f"hold = {self.hold!r} is not one of 'end', 'mid'")
        if self.sweep not in ("gauss-seidel", "jacobi"):
            raise MasterError(f"sweep = {self.sweep!r} is not one of 'gauss-seidel', 'jacobi'")
        if self.record_every < 1:
            raise MasterError(f"record_every = {self.record_every} is outside the valid range >= 1")


@dataclass
class Snapshot:
    """Saved FMU states and interface vectors of a :class:`Master` at ``time`` [s].

    ``units`` are the FMU instances whose states were saved (a component replaced later by
    :meth:`Master.replace_component` no longer matches), ``out_names`` / ``in_names`` the layout
    of ``outputs`` / ``inputs``.  ``interface`` is the iterative scheme's state over the inputs
    (:class:`InterfaceState`), None before its first step.
    """

    time: float
    states: list | None
    outputs: np.ndarray
    inputs: np.ndarray
    units: list = field(default_factory=list)
    out_names: list[str] = field(default_factory=list)
    in_names: list[str] = field(default_factory=list)
    interface: InterfaceState | None = None


@dataclass
class InterfaceState:
    """What the iterative scheme carries from one communication step to the next, per input
    row (the master's input layout), so that a run split into several :meth:`Master.run`
    calls, or continued from a snapshot, steps exactly as one run.

    Attributes
    ----------
    scale
        Running magnitude of each input [its unit]: the convergence test's ``scale``.
    history
        Converged inputs of the last steps, newest first, shape ``(p + 1, n_in)`` (the
        predictor's samples).
    samples
        How many rows of ``history`` hold steps (0 .. p + 1).
    """

    scale: np.ndarray
    history: np.ndarray
    samples: int = 0

    def copy(self) -> InterfaceState:
        """An independent copy."""
        return InterfaceState(self.scale.copy(), self.history.copy(), self.samples)

    def relaid(self, names: list[str], new_names: list[str],
               inputs: np.ndarray) -> InterfaceState:
        """The same state over another input layout ``new_names`` (by name; an input without
        a saved value takes its current value ``inputs`` as its scale and as every sample of
        its history, i.e. a hold)."""
        if names == new_names:
            return self.copy()
        pos = {name: i for i, name in enumerate(names)}
        scale = np.abs(inputs)
        history = np.repeat(inputs[None, :], len(self.history), axis=0)
        for k, name in enumerate(new_names):
            i = pos.get(name)
            if i is not None:
                scale[k] = self.scale[i]
                history[:, k] = self.history[:, i]
        return InterfaceState(scale, history, self.samples)


class Master:
    """Runs a checked SSP system at a fixed communication step.

    Parameters
    ----------
    system
        A system from :func:`orchestrator.ssp.load_system` (or a path, loaded here).
    options
        Run options.
    log
        Where progress lines go (default: stderr); None to stay silent.

    Examples
    --------
    >>> with Master(load_system("sys.ssp"), MasterOptions(step=1e-3)) as m:  # doctest: +SKIP
    ...     result = m.run(stop_time=2.0)
    """

    def __init__(self, system: SystemStructure | str | Path, options: MasterOptions,
                 log: Callable[[str], None] | None = _stderr) -> None:
        options.validate()
        self._owns_system = not isinstance(system, SystemStructure)
        self.system = load_system(system) if self._owns_system else system
        self.options = options
        self.step = float(options.step)
        self.log = log or (lambda message: None)
        self.units: list[FmuUnit] = []
        self.loop_gain: LoopGain | None = None
        self._jacobian_stale = False  # set when a component is replaced (Newton re-estimates)
        self.algorithm = options.algorithm
        self.time = self.system.start_time
        self._snapshots: list[Snapshot] = []
        self._interface: InterfaceState | None = None  # the iterative scheme's, per input
        try:
            self._layout()
        except BaseException:
            if self._owns_system:
                self.system.close()
            raise

    # ------------------------------------------------------------------- layout

    def _layout(self) -> None:
        """Index arrays: outputs vector, inputs vector, connection sources (no FMU loaded)."""
        comps = list(self.system.components.values())
        names = [c.name for c in comps]
        self.out_names: list[str] = []
        self.out_units: list[str] = []
        self.out_slices: list[tuple[int, int]] = []
        out_vrs: list[list[int]] = []
        out_index: dict[tuple[str, str], int] = {}
        for comp in comps:
            start = len(self.out_names)
            vrs = []
            for var in comp.model_description.modelVariables:
                if var.causality == "output" and var.type == "Real":
                    out_index[(comp.name, var.name)] = len(self.out_names)
                    self.out_names.append(f"{comp.name}.{var.name}")
                    self.out_units.append(_unit(var))
                    vrs.append(var.valueReference)
            out_vrs.append(vrs)
            self.out_slices.append((start, len(self.out_names)))
        by_end = {}
        for con in self.system.connections:
            var = self.system.components[con.end_element].variable(con.end_connector)
            if var.type != "Real":
                raise MasterError(
                    f"connection {con.label()}: {var.type} connections are not supported by the "
                    "master (Real only)"
                )
            by_end[(con.end_element, con.end_connector)] = con
        self.in_names: list[str] = []
        self.in_units: list[str] = []
        self.in_slices: list[tuple[int, int]] = []
        in_vrs: list[list[int]] = []
        src, factor, offset, nominal, owner, src_owner = [], [], [], [], [], []
        for k, comp in enumerate(comps):
            start = len(self.in_names)
            vrs = []
            for var in comp.model_description.modelVariables:
                con = by_end.get((comp.name, var.name))
                if con is None:
                    continue
                self.in_names.append(f"{comp.name}.{var.name}")
                self.in_units.append(_unit(var))
                vrs.append(var.valueReference)
                src.append(out_index[(con.start_element, con.start_connector)])
                factor.append(con.factor)
                offset.append(con.offset)
                nom = float(var.nominal) if var.nominal is not None else 1.0
                nominal.append(abs(nom) if nom else 1.0)
                owner.append(k)
                src_owner.append(names.index(con.start_element))
            in_vrs.append(vrs)
            self.in_slices.append((start, len(self.in_names)))
        self.src = np.array(src, dtype=np.intp)
        self.factor = np.array(factor, dtype=float)
        self.offset = np.array(offset, dtype=float)
        self.nominal = np.array(nominal, dtype=float)
        self.affine = bool(np.any(self.factor != 1.0) or np.any(self.offset != 0.0))
        self.outputs = np.zeros(len(self.out_names))
        self.inputs = np.zeros(len(self.in_names))
        self._in_vrs, self._out_vrs = in_vrs, out_vrs
        order = self.options.order or names
        if sorted(order) != sorted(names):
            raise MasterError(
                f"order = {','.join(order)} must name every component once: {','.join(names)}"
            )
        self.order = [names.index(n) for n in order]
        unknown_explicit = [n for n in (self.options.explicit or []) if n not in names]
        if unknown_explicit:
            raise MasterError(f"explicit = {unknown_explicit[0]!r} is not a component of the "
                              f"system: {','.join(names)}")
        explicit = [names.index(n) for n in (self.options.explicit or [])]
        self.held_rows = (np.isin(np.array(owner, dtype=np.intp), explicit)
                          | np.isin(np.array(src_owner, dtype=np.intp), explicit))
        rank = {unit_index: pos for pos, unit_index in enumerate(self.order)}
        self._owner = np.array(owner, dtype=np.intp)
        self._src_owner = np.array(src_owner, dtype=np.intp)
        self.fresh_rows = np.array(
            [rank[s] < rank[o] for s, o in zip(src_owner, owner, strict=True)], dtype=bool
        )

    # ------------------------------------------------------------- set-up

    def initialize(self) -> None:
        """Instantiate every FMU (parameters applied), initialise, start the connectors from the
        initial outputs, estimate the loop gain and settle the algorithm."""
        if self.units:
            return
        t0 = self.system.start_time
        self.time = t0
        for k, comp in enumerate(self.system.components.values()):
            unit = FmuUnit(comp)
            self.units.append(unit)
            unit.instantiate(t0, None)
            unit.bind(self._in_vrs[k], self.inputs, self.in_slices[k][0], self._out_vrs[k],
                      self.outputs, self.out_slices[k][0])
        for unit in self.units:
            unit.get_outputs(t0)
        self._gather(self.outputs, self.inputs)
        self._settle_algorithm()

    def _settle_algorithm(self) -> None:
        opts = self.options
        can_state = all(u.can_get_set_state for u in self.units)
        want = opts.estimate_loop_gain
        if want is None:
            want = can_state
        if want and len(self.inputs):
            for unit in self.units:
                unit.require_state("the loop-gain estimate")
            self.loop_gain = estimate_loop_gain(self)
            self.log(self.loop_gain.describe(self.step))
        gain = self.loop_gain
        if opts.algorithm == "auto":
            if not len(self.inputs):
                self.algorithm = "gauss-seidel"
                self.log("algorithm auto: no connections: using gauss-seidel")
            elif gain is None:
                self.algorithm = "gauss-seidel"
                self.log("algorithm auto: loop gain not estimated (an FMU cannot get/set its "
                         "state): using gauss-seidel")
            elif gain.gauss_seidel < opts.gain_threshold:
                self.algorithm = "gauss-seidel"
                self.log(f"algorithm auto: loop gain {gain.gauss_seidel:.3g} < "
                         f"{opts.gain_threshold:g}: using gauss-seidel")
            else:
                self.algorithm = "iterative"
                self.log(f"algorithm auto: loop gain {gain.gauss_seidel:.3g} >= "
                         f"{opts.gain_threshold:g}: using iterative coupling ({opts.accelerator})")
        elif gain is not None and opts.algorithm != "iterative":
            value = gain.jacobi if opts.algorithm == "jacobi" else gain.gauss_seidel
            if value >= 1.0:
                self.log(f"warning: loop gain {value:.3g} >= 1: {opts.algorithm} is expected to "
                         "diverge; use --algorithm iterative")
        if self.algorithm == "iterative":
            for unit in self.units:
                unit.require_state("iterative coupling")

    # ---------------------------------------------------------- bookkeeping

    def _gather(self, outputs: np.ndarray, inputs: np.ndarray) -> None:
        np.take(outputs, self.src, out=inputs)
        if self.affine:
            inputs *= self.factor
            inputs += self.offset

    def _steps_to(self, stop_time: float) -> int:
        span = stop_time - self.time
        n = round(span / self.step)
        if n < 1 or abs(n * self.step - span) > 1e-9 * max(abs(span), self.step):
            raise MasterError(
                f"stop time {stop_time:g} s minus the current time {self.time:g} s is not a "
                f"positive whole number of steps of {self.step:g} s"
            )
        return n

    # ------------------------------------------------------------------ run

    def run(self, stop_time: float) -> RunResult:
        """Advance from the current time to ``stop_time`` [s] and return the recorded signals."""
        n_steps = self._steps_to(stop_time)
        self.initialize()
        every = self.options.record_every
        n_rec = n_steps // every + 1
        rec_t = np.empty(n_rec)
        rec_y = np.empty((n_rec, len(self.outputs)))
        rec_u = np.empty((n_rec, len(self.inputs)))
        stats = RunStatistics(algorithm=self.algorithm, step_s=self.step)
        if self.loop_gain is not None:
            stats.loop_gain = {"gauss_seidel": self.loop_gain.gauss_seidel,
                               "jacobi": self.loop_gain.jacobi}
        stepper = {"jacobi": self._run_jacobi, "gauss-seidel": self._run_gauss_seidel,
                   "iterative": self._run_iterative}[self.algorithm]
        t0 = self.time
        fmu_steps_before = sum(u.steps for u in self.units)
        wall = _time.perf_counter()
        residuals = stepper(t0, n_steps, every, rec_t, rec_y, rec_u, stats)
        stats.wall_s = _time.perf_counter() - wall
        self.time = t0 + n_steps * self.step
        last = n_rec - 1
        if n_steps % every == 0:
            rec_t[last] = self.time
            rec_y[last] = self.outputs
            self._gather(self.outputs, rec_u[last])
        else:
            rec_t, rec_y, rec_u = rec_t[:last], rec_y[:last], rec_u[:last]
        stats.steps = n_steps
        stats.fmu_steps = sum(u.steps for u in self.units) - fmu_steps_before
        if residuals is None and every == 1 and len(self.inputs):
            residuals = self._explicit_defects(rec_y, rec_u)
        if residuals is not None and len(residuals):
            stats.residual_max = float(np.max(residuals))
            stats.residual_mean = float(np.mean(residuals))
        if self.algorithm == "iterative" and stats.not_converged_steps:
            self.log(f"warning: the interface did not converge in {stats.not_converged_steps} "
                     f"of {n_steps} steps (max_iterations = {self.options.max_iterations})")
        names = self.out_names + self.in_names
        units = self.out_units + self.in_units
        return RunResult(rec_t, names, units, np.hstack([rec_y, rec_u]), stats)

    def _explicit_defects(self, rec_y: np.ndarray, rec_u: np.ndarray) -> np.ndarray:
        implied = rec_y[1:, self.src] * self.factor + self.offset
        scale = np.max(np.abs(rec_u), axis=0)
        scale = np.where(scale > 0.0, scale, 1.0)
        return np.max(np.abs(implied - rec_u[:-1]) / scale, axis=1)

    def _history(self) -> tuple[np.ndarray, list[np.ndarray], list[np.ndarray]]:
        p = self.options.extrapolation
        return (np.zeros((p + 1, len(self.outputs))), hold_weights(p, fresh=False),
                hold_weights(p, fresh=True))

    # The three steppers share one signature: start time t0 [s], number of steps, recording
    # stride, the preallocated record arrays (times [s], outputs, held inputs) and the
    # statistics to fill; they return the per-step interface residuals or None.

    def _run_jacobi(self, t0: float, n_steps: int, every: int, rec_t: np.ndarray,
                    rec_y: np.ndarray, rec_u: np.ndarray, stats: RunStatistics) -> None:
        """Jacobi: every FMU steps with the inputs implied by the outputs at t_n."""
        units, y, u, h = self.units, self.outputs, self.inputs, self.step
        p = self.options.extrapolation
        hist, w_stale, _ = self._history()
        y_hold = np.empty_like(y)
        for n in range(n_steps):
            t = t0 + n * h
            if p:
                hist[1:] = hist[:-1]
                hist[0] = y
                m = min(n + 1, p + 1)
                np.dot(w_stale[m - 1], hist[:m], out=y_hold)
                self._gather(y_hold, u)
            else:
                self._gather(y, u)
            if n % every == 0:
                k = n // every
                rec_t[k] = t
                rec_y[k] = y
                rec_u[k] = u
            for unit in units:
                unit.set_inputs(t)
            for unit in units:
                unit.do_step(t, h)
            for unit in units:
                unit.get_outputs(t)
        for unit in units:
            unit.steps += n_steps
        return None

    def _run_gauss_seidel(self, t0: float, n_steps: int, every: int, rec_t: np.ndarray,
                          rec_y: np.ndarray, rec_u: np.ndarray, stats: RunStatistics) -> None:
        """Gauss-Seidel: FMUs step in ``self.order``, each with the freshest outputs."""
        y, u, h = self.outputs, self.inputs, self.step
        p = self.options.extrapolation
        n_y = len(y)
        seq = []
        for i in self.order:
            a, b = self.in_slices[i]
            fresh = self.fresh_rows[a:b]
            seq.append((self.units[i], u[a:b], self.src[a:b], self.src[a:b] + n_y * fresh,
                        self.factor[a:b], self.offset[a:b]))
        affine = self.affine
        hist, w_stale, w_fresh = self._history()
        both = np.zeros(2 * n_y)  # [stale hold values | fresh hold values]
        stale, fresh = both[:n_y], both[n_y:]
        older = np.zeros(n_y)
        rec_pending = False
        for n in range(n_steps):
            t = t0 + n * h
            if n % every == 0:
                k = n // every
                rec_t[k] = t
                rec_y[k] = y
                rec_pending = True
            if p:
                hist[1:] = hist[:-1]
                hist[0] = y
                m = min(n + 1, p + 1)
                np.dot(w_stale[m - 1], hist[:m], out=stale)
                wf = w_fresh[min(n + 2, p + 1) - 1]
                np.dot(wf[1:], hist[: len(wf) - 1], out=older)  # fresh hold = wf0 * y + older
                wf0 = wf[0]
            for unit, u_i, src_i, src2_i, f_i, o_i in seq:
                if p:
                    np.multiply(y, wf0, out=fresh)
                    fresh += older
                    np.take(both, src2_i, out=u_i)
                else:
                    np.take(y, src_i, out=u_i)
                if affine:
                    u_i *= f_i
                    u_i += o_i
                unit.set_inputs(t)
                unit.do_step(t, h)
                unit.get_outputs(t)
            if rec_pending:
                rec_u[k] = u
                rec_pending = False
        for unit in self.units:
            unit.steps += n_steps
        return None

    def _iterative_plan(self, serial: bool) -> tuple[np.ndarray, list, list, list]:
        """Layout of the iterative scheme: the unknown rows of the fixed point, the units
        stepped once per step, the iterated units, and the sweep (unit, its fresh input rows)
        in stepping order."""
        units = self.units
        held = self.held_rows
        # unknowns: all inputs (parallel sweep) or, in a Gauss-Seidel sweep, the inputs whose
        # source FMU steps later (the others follow within the sweep); connections of
        # explicit components keep their step-start values (not iterated)
        unknown = np.flatnonzero(~self.fresh_rows) if serial else np.arange(len(self.inputs))
        unknown = np.ascontiguousarray(unknown[~held[unknown]], dtype=np.intp)
        # explicit components: all their inputs are held and their outputs feed held rows
        # only, so they step once per communication step (before the iterations, in order)
        # with the same result as re-stepping them in every iteration, and need no rollback
        names = list(self.system.components)
        explicit = {names.index(n) for n in (self.options.explicit or [])}
        once = [units[i] for i in self.order if i in explicit]
        iterated = [units[i] for i in range(len(units)) if i not in explicit]
        sweep = []
        for i in (self.order if serial else range(len(units))):
            if i in explicit:
                continue
            a, b = self.in_slices[i]
            idx = a + np.flatnonzero(self.fresh_rows[a:b]) if serial else np.arange(0)
            sweep.append((units[i], np.ascontiguousarray(idx[~held[idx]], dtype=np.intp)))
        return unknown, once, iterated, sweep

    def _run_iterative(self, t0: float, n_steps: int, every: int, rec_t: np.ndarray,
                       rec_y: np.ndarray, rec_u: np.ndarray,
                       stats: RunStatistics) -> np.ndarray:
        """Iterative coupling with rollback; returns the residual left in each step [-].

        Per step: every input takes the value implied by the outputs at the step start (the
        held rows of explicit components keep it); the unknowns of the fixed point start from
        the predictor, the polynomial through their converged values of the last steps
        (:attr:`MasterOptions.predictor`); then the iterated FMUs are stepped, rolled back and
        re-stepped until the unknowns agree with the inputs implied by the outputs at the step
        end.  The bookkeeping is compiled loops over the unknown rows only
        (:mod:`orchestrator.coupling` kernels, preallocated buffers): the fresh rows of a
        Gauss-Seidel sweep agree by construction, held rows are not iterated.
        """
        y, u, h = self.outputs, self.inputs, self.step
        opts = self.options
        rtol, atol, max_it = float(opts.rtol), float(opts.atol), opts.max_iterations
        midpoint = opts.hold == "mid"
        serial = opts.sweep == "gauss-seidel"
        unknown, once, iterated, plan = self._iterative_plan(serial)
        accel = make_accelerator(opts.accelerator, opts.omega0, opts.reuse)
        newton = isinstance(accel, InterfaceNewton)
        if newton:
            accel.set_jacobian(self._fixed_point_jacobian(unknown, serial))
        inverse = accel.inverse if newton else None
        newton = newton and inverse is not None
        n_u = len(unknown)
        src, factor, offset = self.src, self.factor, self.offset
        residual = np.empty(n_u)       # H(u) - u over the unknowns
        implied = np.empty(n_u)        # H(u)
        start = np.empty_like(u)       # the inputs implied at the step start
        # cubic by default only for Newton: one correction removes any guess error on a
        # nearly linear interface, whereas the fixed-point accelerators start from the
        # guess, and a cubic through loosely converged values amplifies their error
        # about 8 times (Aitken at rtol 1e-4 diverged on the helicopter case with it)
        p = opts.predictor if opts.predictor is not None else (
            opts.extrapolation or (3 if newton else 1))
        carry = self._interface
        if carry is None or carry.history.shape != (p + 1, len(u)):
            carry = InterfaceState(np.abs(u), np.zeros((p + 1, len(u))))
        self._interface = carry
        scale = carry.scale[unknown]  # running magnitude of each unknown
        history = np.ascontiguousarray(carry.history[:, unknown])  # converged, newest first
        samples = carry.samples
        weights = np.zeros((p + 1, p + 1))  # row m - 1: u_(n-1) .. u_(n-m) -> u_n
        for m, w in enumerate(hold_weights(p, fresh=False, at=1.0), start=1):
            weights[m - 1, :m] = w
        residuals = np.empty(n_steps)
        rollbacks = iterations = not_converged = 0
        it_max = stats.iterations_max
        for n in range(n_steps):
            t = t0 + n * h
            start_step_rows(y, src, factor, offset, u, start, unknown, history, samples,
                            weights)
            if n % every == 0:
                k = n // every
                rec_t[k] = t
                rec_y[k] = y
            for unit in once:
                unit.set_inputs(t)
                unit.do_step(t, h)
                unit.get_outputs(t)
                unit.steps += 1
            states = [unit.get_state(t) for unit in iterated]
            accel.start_step()
            try:
                for it in range(max_it):
                    if it:
                        for unit, state in zip(iterated, states, strict=True):
                            unit.set_state(state, t)
                    for unit, idx in plan:
                        if len(idx):  # fresh inputs from the FMUs already stepped
                            gather_rows(y, src, factor, offset, idx, start, midpoint, u)
                        unit.set_inputs(t)
                        unit.do_step(t, h, False)
                        unit.get_outputs(t)
                        unit.steps += 1
                    converged, worst = interface_defect(y, src, factor, offset, start,
                                                        midpoint, u, unknown, scale, rtol,
                                                        atol, residual, implied)
                    if converged:
                        break
                    if it + 1 < max_it:
                        if newton:  # u += (I - J)^-1 (H(u) - u)
                            newton_update(inverse, residual, u, unknown)
                        else:
                            safe = np.where(scale > 0.0, scale, 1.0)
                            u[unknown] = accel.next(u[unknown], implied.copy(), safe)
                else:
                    not_converged += 1
            finally:
                for unit, state in zip(iterated, states, strict=True):
                    unit.free_state(state)
            rollbacks += it
            iterations += it + 1
            if it >= it_max:
                it_max = it + 1
            residuals[n] = worst
            if p:  # the converged unknowns join the predictor's history
                push_history(history, u, unknown)
                if samples <= p:
                    samples += 1
            if n % every == 0:
                rec_u[k] = u
        carry.scale[unknown] = scale
        carry.history[:, unknown] = history
        carry.samples = samples
        stats.rollbacks += rollbacks
        stats.iterations_total += iterations
        stats.iterations_max = it_max
        stats.not_converged_steps += not_converged
        return residuals

    def _fixed_point_jacobian(self, unknown: np.ndarray, serial: bool) -> np.ndarray:
        """Jacobian of the iterative scheme's fixed-point map over ``unknown`` (Newton).

        From the interface Jacobian ``J``: the loop-gain estimate's, made when the master
        initialised, or estimated now by finite differences through get/set state if there is
        none; kept for the master's life (one linearisation point: the start).  ``J`` itself
        for the parallel sweep; for the serial sweep the inputs refreshed within the sweep
        follow their sources, so the map is the Gauss-Seidel propagation ``(I - L)^-1 R``.
        Held rows (explicit components) are not part of the map.
        """
        n_in = len(self.inputs)
        gain = self.loop_gain
        if gain is None or gain.jacobian.shape != (n_in, n_in) or self._jacobian_stale:
            # none yet, or the wiring or a component changed since (replace_component)
            for unit in self.units:
                unit.require_state("the Newton accelerator's interface Jacobian")
            gain = estimate_loop_gain(self)
            self.log(gain.describe(self.step))
            self.loop_gain = gain
            self._jacobian_stale = False
        jac = np.array(gain.jacobian)
        jac[self.held_rows, :] = 0.0
        jac[:, self.held_rows] = 0.0
        j_uu = jac[np.ix_(unknown, unknown)]
        if not serial:
            return j_uu
        # fresh inputs follow the unknowns within the sweep: du_F = (I - J_FF)^-1 J_FU du_U
        fresh = np.flatnonzero(self.fresh_rows & ~self.held_rows)
        j_ff = jac[np.ix_(fresh, fresh)]
        follow = np.linalg.solve(np.eye(len(fresh)) - j_ff, jac[np.ix_(fresh, unknown)])
        return j_uu + jac[np.ix_(unknown, fresh)] @ follow

    # ------------------------------------------------------------ snapshots

    def snapshot(self) -> Snapshot:
        """Save every FMU's state and the master's interface vectors at the current time.

        Branch several continuations from one point with :meth:`restore` (the FMUs must
        declare ``canGetAndSetFMUstate``).  Free it with :meth:`free_snapshot`.
        """
        self.initialize()
        for unit in self.units:
            unit.require_state("a snapshot")
        states = [unit.get_state(self.time) for unit in self.units]
        snap = Snapshot(self.time, states, self.outputs.copy(), self.inputs.copy(),
                        list(self.units), list(self.out_names), list(self.in_names),
                        None if self._interface is None else self._interface.copy())
        self._snapshots.append(snap)
        return snap

    def restore(self, snapshot: Snapshot, keep: Sequence[str] = ()) -> None:
        """Return every FMU and the master to a snapshot taken by :meth:`snapshot`.

        Parameters
        ----------
        snapshot
            From :meth:`snapshot` of this master, not freed.
        keep
            Components whose FMU state is left as it is: those replaced since the snapshot,
            about to be replaced again by :meth:`replace_component` (which brings the new
            instance to the snapshot time).  Any other replaced component is an error.  The
            master's interface vectors return to the snapshot's values for every component
            (by name), kept ones included.
        """
        if snapshot.states is None:
            raise MasterError("the snapshot was freed")
        keep = set(keep)
        unknown = keep - set(self.system.components)
        if unknown:
            raise MasterError(f"keep = {sorted(unknown)[0]!r} is not a component of the system")
        saved = {unit.name: (unit, state)
                 for unit, state in zip(snapshot.units, snapshot.states, strict=True)}
        for unit in self.units:
            if unit.name in keep:
                continue
            old, state = saved.get(unit.name, (None, None))
            if old is not unit or state is None:
                raise MasterError(f"component '{unit.name}' was replaced after the snapshot; "
                                  f"restore(snapshot, keep=['{unit.name}']) and replace it "
                                  "again")
        for unit in self.units:
            if unit.name not in keep:
                unit.set_state(saved[unit.name][1], snapshot.time)
        if snapshot.out_names == self.out_names:
            self.outputs[:] = snapshot.outputs
        else:  # layout changed by a replacement: copy by name
            old_out = dict(zip(snapshot.out_names, snapshot.outputs, strict=True))
            for k, name in enumerate(self.out_names):
                if name in old_out:
                    self.outputs[k] = old_out[name]
        self._copy_inputs(snapshot.in_names, snapshot.inputs)
        self._interface = (None if snapshot.interface is None else
                           snapshot.interface.relaid(snapshot.in_names, self.in_names,
                                                     self.inputs))
        self.time = snapshot.time

    def _copy_inputs(self, names: list[str], values: np.ndarray) -> None:
        """Set the input vector from saved values by name; inputs without a saved value are
        gathered from the current outputs (the iterative scheme's interface scales start from
        the inputs, so keeping them keeps a continuation bit for bit)."""
        if names == self.in_names:
            self.inputs[:] = values
            return
        saved = dict(zip(names, values.tolist(), strict=True))
        implied = np.empty_like(self.inputs)
        self._gather(self.outputs, implied)
        for k, name in enumerate(self.in_names):
            self.inputs[k] = saved.get(name, implied[k])

    def free_snapshot(self, snapshot: Snapshot) -> None:
        """Release the FMU states of a snapshot."""
        if snapshot.states is not None:
            for unit, state in zip(snapshot.units, snapshot.states, strict=True):
                if state is not None:
                    unit.free_state(state)
            snapshot.states = None
        if snapshot in self._snapshots:
            self._snapshots.remove(snapshot)

    # ---------------------------------------------------------- replacement

    def replace_component(self, name: str, component: Component,
                          connections: Sequence[Connection] | None = None,
                          replay: RunResult | None = None, replay_rtol: float = 0.0) -> None:
        """Swap one component for a fresh instance of another FMU, keeping the wiring.

        The old instance is terminated and freed (its states in live snapshots are released
        first); the new one is instantiated with ``component``'s bound parameters and
        initialised, the interface vectors re-laid out, and the other FMUs keep their state.

        Parameters
        ----------
        name
            The component to replace.
        component
            Its replacement (from a checked system, e.g. ``load_system(...).components[name]``;
            renamed to ``name`` if needed).
        connections
            When given, replace every connection into or out of ``name`` by these (each must
            start or end at ``name``); default: the current connections are kept.
        replay
            Recorded signals from the start of the run to now (the rows of ``Master.run``
            results concatenated, step starts only, each row's held inputs and outputs),
            including the replaced component's connected outputs and the sources of its
            inputs.  The new instance is then initialised at the first row's time and stepped
            through the recorded inputs (through a connection that is unchanged: the recorded
            held input; through a new one: the connection applied to the recorded source
            output at the step start, what a component stepped first or coupled explicitly
            receives) up to the current time.  Its connected outputs must reproduce the recorded
            ones at every step (to ``replay_rtol`` of each channel's largest magnitude):
            then the rest of the system evolved exactly as if the new component had been
            there from the start, and the replacement is exact; otherwise MasterError.
            Default (None): the new instance starts at the current time.
        replay_rtol
            Relative tolerance of the replay check [-] (0: bit for bit).

        Raises
        ------
        MasterError, SystemDescriptionError
            Unknown component, a connector the new FMU lacks, a replay that does not end at
            the current time or does not reproduce the recorded outputs.
        """
        self.initialize()
        if name not in self.system.components:
            raise MasterError(f"replace_component: {name!r} is not a component of the system: "
                              f"{','.join(self.system.components)}")
        if component.name != name:
            component = dataclasses.replace(component, name=name)
        cons = list(self.system.connections)
        if connections is not None:
            bad = [c for c in connections if name not in (c.start_element, c.end_element)]
            if bad:
                raise MasterError(f"replace_component: connection {bad[0].label()} neither "
                                  f"starts nor ends at {name!r}")
            cons = [c for c in cons if name not in (c.start_element, c.end_element)]
            cons += list(connections)
        components = dict(self.system.components)
        components[name] = component
        trial = dataclasses.replace(self.system, components=components, connections=cons,
                                    _workdir=None)
        check_system(trial)  # the new FMU has every connector the wiring needs
        old_cons = {(c.end_element, c.end_connector): c for c in self.system.connections}
        k = list(components).index(name)
        old_unit = self.units[k]
        for snap in self._snapshots:  # the old instance's saved states die with it
            for j, unit in enumerate(snap.units):
                if unit is old_unit and snap.states is not None and snap.states[j] is not None:
                    unit.free_state(snap.states[j])
                    snap.states[j] = None
        old_out = dict(zip(self.out_names, self.outputs.tolist(), strict=True))
        old_in_names, old_in = list(self.in_names), self.inputs.copy()
        old_unit.close()
        workdir = self.system._workdir
        self.system = dataclasses.replace(self.system, components=components, connections=cons,
                                          _workdir=workdir)
        self._layout()
        # the Newton Jacobian holds an explicit component's rows and columns at zero, so only
        # a replaced iterated component (or a new wiring: new shape) makes it stale
        self._jacobian_stale = name not in (self.options.explicit or [])
        index = {n: i for i, n in enumerate(self.out_names)}
        for name_k, value in old_out.items():
            if not name_k.startswith(name + ".") and name_k in index:
                self.outputs[index[name_k]] = value
        unit = FmuUnit(component)
        self.units[k] = unit
        for j, u in enumerate(self.units):
            if j != k:
                u.bind(self._in_vrs[j], self.inputs, self.in_slices[j][0], self._out_vrs[j],
                       self.outputs, self.out_slices[j][0])
        start = self.time if replay is None else float(replay.time[0])
        unit.instantiate(start, None)
        unit.bind(self._in_vrs[k], self.inputs, self.in_slices[k][0], self._out_vrs[k],
                  self.outputs, self.out_slices[k][0])
        if self.algorithm == "iterative":
            unit.require_state("iterative coupling")
        unit.get_outputs(start)
        self._copy_inputs(old_in_names, old_in)
        if self._interface is not None:
            self._interface = self._interface.relaid(old_in_names, self.in_names, self.inputs)
        if replay is not None:
            self._replay(k, replay, old_cons, old_out, replay_rtol)

    def _replay(self, k: int, replay: RunResult, old_cons: dict, old_out: dict,
                rtol: float) -> None:
        """Step unit ``k`` through the recorded inputs and check its outputs (see
        :meth:`replace_component`)."""
        unit, h = self.units[k], self.step
        n = len(replay.time)
        if n < 1 or abs(replay.time[0] + n * h - self.time) > 1e-9 * max(abs(self.time), h):
            raise MasterError(f"replace_component: the replay ({n} rows from t = "
                              f"{replay.time[0] if n else float('nan'):g} s at {h:g} s) does not "
                              f"end at the current time {self.time:g} s")
        column = {nm: i for i, nm in enumerate(replay.names)}
        a, b = self.in_slices[k]
        cols = np.empty((n, b - a))
        for j, in_name in enumerate(self.in_names[a:b]):
            comp, var = in_name.split(".", 1)
            row = a + j
            src_name = self.out_names[self.src[row]]
            old = old_cons.get((comp, var))
            same = (old is not None and f"{old.start_element}.{old.start_connector}" == src_name
                    and old.factor == self.factor[row] and old.offset == self.offset[row])
            if same and in_name in column:
                cols[:, j] = replay.values[:, column[in_name]]
            elif src_name in column:
                cols[:, j] = (replay.values[:, column[src_name]] * self.factor[row]
                              + self.offset[row])
            else:
                raise MasterError(f"replace_component: the replay records neither {in_name} nor "
                                  f"its source {src_name}")
        oa, ob = self.out_slices[k]
        fed = np.unique(self.src[(self.src >= oa) & (self.src < ob)])  # connected outputs
        fed_names = [self.out_names[i] for i in fed]
        missing = [nm for nm in fed_names if nm not in column or nm not in old_out]
        if missing:
            raise MasterError(f"replace_component: the replay does not record {missing[0]}")
        # outputs after step r: the recorded row r + 1; after the last step: the old instance's
        # current outputs
        expected = np.vstack([replay.values[1:, [column[nm] for nm in fed_names]],
                              np.array([[old_out[nm] for nm in fed_names]])])
        got = np.empty_like(expected)
        t0 = float(replay.time[0])
        for r in range(n):
            t = t0 + r * h
            self.inputs[a:b] = cols[r]
            unit.set_inputs(t)
            unit.do_step(t, h)
            unit.get_outputs(t)
            unit.steps += 1
            if len(fed):
                got[r] = self.outputs[fed]
        if len(fed):
            scale = np.max(np.abs(expected), axis=0)
            bad = np.abs(got - expected) > rtol * scale
            if np.any(bad):
                r, c = np.argwhere(bad)[0]
                raise MasterError(
                    f"replace_component: the replay of {unit.name} is not exact: its output "
                    f"{self.out_names[fed[c]]} is {got[r, c]:.9g} after the step from t = "
                    f"{t0 + r * h:.9g} s, the recorded value {expected[r, c]:.9g}")

    # ------------------------------------------------------------- tear-down

    def close(self) -> None:
        """Terminate and free every FMU (and delete the system's extraction folder if the
        master loaded it)."""
        for unit in self.units:
            unit.close()
        self.units = []
        if self._owns_system:
            self.system.close()

    def __enter__(self) -> Master:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _unit(var) -> str:
    if var.unit:
        return var.unit
    declared = getattr(var, "declaredType", None)
    return getattr(declared, "unit", None) or ""


def simulate(system: str | Path | SystemStructure, stop_time: float, step: float,
             log: Callable[[str], None] | None = _stderr, **options) -> RunResult:
    """Load (if a path), run from the start time to ``stop_time`` [s] at ``step`` [s], close.

    Extra keyword arguments are :class:`MasterOptions` fields.
    """
    with Master(system, MasterOptions(step=step, **options), log=log) as master:
        return master.run(stop_time)
