"""Benchmark of the fuselage core (``acsr bench fuselage``).

Measures (best of ``--repeat`` runs, wall time): the airframe build (geometry, element matrices),
sparse assembly with constraint elimination, the free-free eigen-analysis, the whole
:func:`build_reference_fuselage`, and the cost of one step of the reduced model in
:class:`FuselageSimulator` (one dense matrix-vector product on preallocated arrays).
Targets: model build under 2 s, one step under 20 us.

Beside them, the step of the FMU adapter (``fmu_adapter.FuselageAdapter``, 10 inputs set and
``doStep``, in process: CPU time, best of 9 blocks) with the inputs held and with the hub loads
ramped (``input_interpolation`` 0 and 1); with ``--fmu dist/Fuselage.fmu`` also through fmpy
(ctypes arrays allocated once, every output read).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence

import numpy as np

from . import modal
from .airframe import build_airframe
from .constraints import ConstrainedSystem
from .model import DEFAULT_CUTOFF_NBREV, FuselageOptions, build_reference_fuselage
from .simulator import FuselageSimulator

#: targets [s]
BUILD_TARGET_S = 2.0
STEP_TARGET_S = 20e-6


def _best(fn, repeat: int) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def measure(repeat: int = 3, n_steps: int = 20000) -> dict[str, float]:
    """Timings [s] of the build stages and of one simulator step."""
    opt = FuselageOptions()
    t_af, af = _best(lambda: build_airframe(
        leg_stiffness_axial=opt.leg_stiffness_axial,
        leg_stiffness_inplane=opt.leg_stiffness_inplane,
        actuator_axes=opt.actuator_axes, mast_EI=opt.mast_EI), repeat)

    def assemble():
        K, M = af.fe.assemble()
        return ConstrainedSystem.from_matrices(K, M, af.fe.constraint_set())

    t_asm, cs = _best(assemble, repeat)
    K_r, M_r = cs.K_r.toarray(), cs.M_r.toarray()
    t_eig, _ = _best(lambda: modal.solve_free_free(
        K_r, M_r, f_max_hz=DEFAULT_CUTOFF_NBREV * opt.nb_rev_hz), repeat)
    t_total, fus = _best(lambda: build_reference_fuselage(opt), repeat)
    ss = fus.state_space
    dt = 2 * np.pi / opt.Omega / 64
    t_disc, sim = _best(lambda: FuselageSimulator(ss, dt), repeat)
    u = ss.u_trim.copy()
    for _ in range(1000):
        sim.step(u)
    t = time.perf_counter()
    for _ in range(n_steps):
        sim.step(u)
    t_step = (time.perf_counter() - t) / n_steps
    return {
        "airframe_build_s": t_af,
        "assembly_constraints_s": t_asm,
        "eigen_s": t_eig,
        "build_reference_fuselage_s": t_total,
        "discretisation_s": t_disc,
        "step_s": t_step,
        "n_states": float(ss.n_states),
        "n_outputs": float(len(ss.outputs)),
        "n_elastic": float(fus.basis.n_elastic),
        "n_residual": float(fus.basis.n_residual),
    }


def _step_rows(n_in: int) -> np.ndarray:
    """Two input rows (trim hub loads plus a part, actuator forces) alternated by the timings,
    so that the ramp has a slope at every step."""
    from .trim import reference_trim_loads

    rows = np.zeros((2, n_in))
    rows[:, :6] = np.asarray(reference_trim_loads(), dtype=float)
    rows[0, :6] += [300.0, -200.0, 1000.0, 400.0, -600.0, 250.0]
    rows[1, 6:] = 500.0
    return rows


#: interleaved rounds of the held and ramped timings (the least is kept: a load burst on the
#: shared machine during one round does not bias one mode)
ROUNDS = 3


def measure_adapter_step(repeats: int = 2000, fmu: str | None = None) -> dict[str, float]:
    """CPU time [us] of one adapter step, inputs held (``input_interpolation = 0``) and hub
    loads ramped (``= 1``): in process (``adapter_held_us``, ``adapter_ramp_us``: 10 inputs
    set, ``do_step``) and, with ``fmu``, through fmpy (``fmu_held_us``, ``fmu_ramp_us``:
    ``fmi2SetReal`` of the 10 inputs, ``fmi2DoStep``, ``fmi2GetReal`` of every output, ctypes
    arrays allocated once).  Best of :data:`ROUNDS` interleaved rounds of 9 blocks of
    ``repeats`` steps."""
    from ..fmi.bench import time_callable  # the adapter side (not copied into the FMU)

    steppers: dict[str, Callable[[], None]] = {}
    closers: list[Callable[[], None]] = []
    try:
        for mode, label in ((0, "held"), (1, "ramp")):
            steppers[f"adapter_{label}_us"] = _adapter_stepper(mode)
        if fmu is not None:
            for mode, label in ((0, "held"), (1, "ramp")):
                step, close = _fmu_stepper(fmu, mode)
                closers.append(close)
                steppers[f"fmu_{label}_us"] = step
        result = {key: float("inf") for key in steppers}
        for _ in range(ROUNDS):
            for key, step in steppers.items():
                result[key] = min(result[key], time_callable(step, repeats))
    finally:
        for close in closers:
            close()
    return result


def _adapter_stepper(mode: int) -> Callable[[], None]:
    """One in-process adapter step (inputs set, ``do_step``), alternating two input rows."""
    from .fmu_adapter import _STEP, FuselageAdapter
    from .state_space import INPUTS

    slave = FuselageAdapter(instance_name=f"bench{mode}")
    slave.set_integer([slave.variable("input_interpolation").value_reference], [mode])
    slave.setup_experiment(0.0)
    slave.exit_initialization_mode()
    refs = [slave.variable(n).value_reference for n in INPUTS]
    values = [list(map(float, r)) for r in _step_rows(len(INPUTS))]
    clock = [0]

    def one_step() -> None:
        k = clock[0]
        slave.set_real(refs, values[k & 1])
        slave.do_step(k * _STEP, _STEP)
        clock[0] = k + 1

    return one_step


def _fmu_stepper(fmu: str, mode: int) -> tuple[Callable[[], None], Callable[[], None]]:
    """One FMU step through fmpy's raw calls, and the function that frees the instance."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2ValueReference

    from .fmu_adapter import _STEP
    from .state_space import INPUTS, OUTPUTS

    md = read_model_description(fmu)
    refs = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu),
                      modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=f"bench{mode}")
    slave.instantiate()

    def close() -> None:
        slave.terminate()
        slave.freeInstance()

    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setInteger([refs["input_interpolation"]], [mode])
        slave.exitInitializationMode()
    except BaseException:
        slave.freeInstance()
        raise
    n_in, n_out = len(INPUTS), len(OUTPUTS)
    vr_in = (fmi2ValueReference * n_in)(*[refs[n] for n in INPUTS])
    values = [(fmi2Real * n_in)(*map(float, r)) for r in _step_rows(n_in)]
    vr_out = (fmi2ValueReference * n_out)(*[refs[n] for n in OUTPUTS])
    value_out = (fmi2Real * n_out)()
    component = slave.component
    clock = [0]

    def one_step() -> None:
        k = clock[0]
        slave.fmi2SetReal(component, vr_in, n_in, values[k & 1])
        slave.fmi2DoStep(component, k * _STEP, _STEP, 1)
        slave.fmi2GetReal(component, vr_out, n_out, value_out)
        clock[0] = k + 1

    return one_step, close


def main(argv: Sequence[str] | None = None) -> int:
    """Print the timings; exit status 1 if a target is missed."""
    parser = argparse.ArgumentParser(prog="acsr bench fuselage",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per stage (best is kept)")
    parser.add_argument("--steps", type=int, default=20000, help="steps timed")
    parser.add_argument("--fmu", help="also time the adapter step through fmpy on this "
                        "Fuselage.fmu (held and ramped hub loads)")
    args = parser.parse_args(list(argv) if argv is not None else None)  # None: sys.argv
    r = measure(args.repeat, args.steps)
    rows = (
        ("airframe build (geometry, element matrices)", "airframe_build_s"),
        ("assembly + constraint elimination", "assembly_constraints_s"),
        ("free-free eigen-analysis (shift-invert)", "eigen_s"),
        ("build_reference_fuselage (all, target 2 s)", "build_reference_fuselage_s"),
        ("exact discretisation (expm)", "discretisation_s"),
    )
    for label, key in rows:
        print(f"{label + ':':45s}{1e3 * r[key]:8.1f} ms")
    print(f"{'one reduced-model step (target 20 us):':45s}{1e6 * r['step_s']:8.2f} us "
          f"({int(r['n_states'])} states, {int(r['n_outputs'])} outputs, "
          f"{int(r['n_elastic'])} elastic modes + {int(r['n_residual'])} residual vectors)")
    a = measure_adapter_step(max(args.steps // 10, 100), args.fmu)
    print(f"{'adapter step, inputs held (10 set, doStep):':45s}{a['adapter_held_us']:8.2f} us "
          f"(CPU, in process)")
    print(f"{'adapter step, hub loads ramped:':45s}{a['adapter_ramp_us']:8.2f} us "
          f"(+{a['adapter_ramp_us'] - a['adapter_held_us']:.2f} us)")
    if args.fmu:
        print(f"{'FMU step via fmpy, held (all outputs read):':45s}{a['fmu_held_us']:8.2f} us")
        print(f"{'FMU step via fmpy, hub loads ramped:':45s}{a['fmu_ramp_us']:8.2f} us "
              f"(+{a['fmu_ramp_us'] - a['fmu_held_us']:.2f} us)")
    ok = r["build_reference_fuselage_s"] < BUILD_TARGET_S and r["step_s"] < STEP_TARGET_S
    print("targets met" if ok else "TARGET MISSED")
    return 0 if ok else 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
