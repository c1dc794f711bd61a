"""Command-line entry point ``acsr``.

Sub-commands are added as the units land (see the README).  Every user mistake ends in one
clear line on stderr and a non-zero exit status, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

# One BLAS thread per process unless the user sets it (before numpy is first imported): on small
# machines OpenBLAS's spinning worker threads make a rotor trim about 3x slower, and sweeps run
# one process per core anyway.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

#: benchmark name -> module providing ``main(argv) -> int``
BENCHMARKS: dict[str, str] = {
    "rotor": "fmus.rotor.benchmark",
    "fuselage": "fmus.fuselage.benchmark",
    "controller": "fmus.controller.benchmark",
    "master": "orchestrator.benchmark",
    "case": "orchestrator.case.bench",
}


class UserError(Exception):
    """A mistake in the command line or its inputs: reported in one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """Argument errors in one line (``acsr: error: ...``), exit status 2, no usage dump."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"acsr: error: {message} (see `{self.prog} --help`)\n")


def _cmd_simulate(args: argparse.Namespace) -> int:
    from fmpy.fmi1 import FMICallException

    from orchestrator.errors import FmuCallError
    from orchestrator.master import Master, MasterOptions
    from orchestrator.ssp import load_system

    order = [name.strip() for name in args.order.split(",")] if args.order else None
    options = MasterOptions(step=args.step, algorithm=args.algorithm, order=order,
                            extrapolation=args.extrapolation, accelerator=args.accelerator,
                            max_iterations=args.max_iterations, rtol=args.rtol,
                            hold=args.hold, sweep=args.sweep,
                            record_every=args.record_every)
    options.validate()
    system = load_system(args.system)
    try:
        with Master(system, options) as master:
            stop = args.stop_time if args.stop_time is not None else system.stop_time
            if stop is None:
                raise UserError("--stop-time is required: the system has no DefaultExperiment "
                                "stopTime")
            try:
                result = master.run(stop)
            except (FmuCallError, FMICallException) as exc:
                raise UserError(f"simulation failed: {exc}") from None
    finally:
        system.close()
    print(result.stats.summary(), file=sys.stderr)
    if args.output:
        path = result.to_csv(args.output)
        print(f"wrote {path} ({len(result.time)} rows, {len(result.names)} signals)",
              file=sys.stderr)
    else:
        _print_csv(result)
    return 0


def _print_csv(result) -> None:
    import csv

    writer = csv.writer(sys.stdout)
    writer.writerow(["time [s]"] + [f"{n} [{u}]" if u else n
                                    for n, u in zip(result.names, result.units, strict=True)])
    for t, row in zip(result.time.tolist(), result.values.tolist(), strict=True):
        writer.writerow([t, *row])


def _cmd_bench(args: argparse.Namespace) -> int:
    names = args.parts or list(BENCHMARKS)
    unknown = [n for n in names if n not in BENCHMARKS]
    if unknown:
        raise UserError(f"unknown benchmark {unknown[0]!r}; valid: {', '.join(BENCHMARKS)}")
    status = 0
    with tempfile.TemporaryDirectory() as scratch:
        for name in names:
            module = importlib.import_module(BENCHMARKS[name])
            print(f"== benchmark: {name} ==", flush=True)
            argv = _controller_bench_argv(scratch) if name == "controller" else []
            if name == "case":
                argv = _case_bench_argv(args)
            status |= int(module.main(argv) or 0)
    return status


def _case_bench_argv(args: argparse.Namespace) -> list[str]:
    """The coupled-case benchmark's options (orchestrator/case/bench.py)."""
    argv = ["--system", args.system, "--mu", repr(args.mu), "--controller", args.controller,
            "--revs", str(args.revs), "--libcosim-steps", str(args.libcosim_steps)]
    if args.algorithm:
        argv += ["--algorithm", args.algorithm]
    if args.no_libcosim:
        argv.append("--no-libcosim")
    if args.json:
        argv += ["--json", args.json]
    return argv


def _controller_bench_argv(scratch: str) -> list[str]:
    """The controller benchmark runs on the reference fuselage plant (saved as .npz: the
    controller package itself never imports the fuselage package)."""
    import numpy as np

    from fmus.fuselage import build_reference_fuselage

    ss = build_reference_fuselage().state_space
    path = Path(scratch) / "reference_fuselage_plant.npz"
    np.savez(path, A=ss.A, B=ss.B, C=ss.C, D=ss.D, inputs=np.array(ss.inputs),
             outputs=np.array(ss.outputs))
    return ["--plant", str(path)]


def _cmd_build(args: argparse.Namespace) -> int:
    from orchestrator.build import build

    print(f"building the FMUs into {args.out}/", flush=True)
    results = build(args.out)
    print(f"{len(results)} FMUs built")
    if not args.no_variants:
        from orchestrator.build.system import build_variants

        variants = build_variants(args.out)
        print(f"{len(variants)} study variants built (5-blade controllers and system, "
              "single-station IMP designs)")
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from orchestrator import demo

    return demo.main(out=args.out)


def _case_options(args: argparse.Namespace):
    from orchestrator.case.runner import CaseOptions

    return CaseOptions(mu=getattr(args, "mu_value", 0.3), controller=args.controller,
                       blades=args.blades, step=args.step, algorithm=args.algorithm,
                       accelerator=args.accelerator, rtol_interface=args.rtol,
                       max_iterations=args.max_iterations, steady_rtol=args.steady_rtol,
                       max_revs=args.max_revs, min_revs=args.min_revs,
                       confirm=args.confirm, progress=not args.no_progress,
                       plots=not args.no_plots, csv=not args.no_csv,
                       interface_mass=args.interface_mass,
                       input_interpolation=args.input_interpolation)


def _cmd_run(args: argparse.Namespace) -> int:
    from fmpy.fmi1 import FMICallException

    from orchestrator.case.branching import run_branched_case
    from orchestrator.case.prepare import check_blades, check_mu
    from orchestrator.case.runner import run_case
    from orchestrator.case.sweep import parse_controllers
    from orchestrator.errors import FmuCallError

    args.mu_value = check_mu(args.mu)
    check_blades(args.blades)
    controllers = parse_controllers(args.controller)
    options = _case_options(args)
    try:
        if len(controllers) == 1:
            run_case(args.system, args.out, options)
        else:  # one baseline, every controller branched from its snapshot
            if not Path(args.system).exists():
                raise UserError(f"system file '{args.system}' does not exist (run `acsr build` "
                                "first)")
            result = run_branched_case(args.system, args.out, controllers, options,
                                       strict=True)
            return 1 if result["failed"] else 0
    except (FmuCallError, FMICallException) as exc:
        raise UserError(f"simulation failed: {exc}") from None
    return 0  # a run that did not converge says so in its report and summary.json


def _cmd_sweep(args: argparse.Namespace) -> int:
    from orchestrator.case.sweep import parse_blades, parse_controllers, parse_mu_list, run_sweep
    from orchestrator.executors import check_executor

    mus = parse_mu_list(args.mu)
    controllers = parse_controllers(args.controller)
    blades = parse_blades(args.blades)
    check_executor(args.executor, args.jobs, args.scheduler)
    if not Path(args.system).is_file():
        raise UserError(f"system file '{args.system}' does not exist (run `acsr build` first)")
    args.blades = blades[0]
    result = run_sweep(args.system, args.out, mus, controllers, jobs=args.jobs,
                       options=_case_options(args), blades=blades, executor=args.executor,
                       scheduler=args.scheduler)
    return 1 if result["failed"] else 0


def _cmd_verify(args: argparse.Namespace) -> int:
    from orchestrator.case.prepare import check_blades
    from orchestrator.case.verify import parse_verify_mu, run_verify

    mus = parse_verify_mu(args.mu)
    check_blades(args.blades)
    if args.jobs < 1:
        raise UserError(f"--jobs {args.jobs} is outside the valid range 1..")
    if not Path(args.system).is_file():
        raise UserError(f"system file '{args.system}' does not exist (run `acsr build` first)")
    result = run_verify(args.system, args.out, mus, controller=args.controller, jobs=args.jobs,
                        options=_case_options(args), retrim=args.retrim)
    return 1 if result["failed_cases"] else 0


def _add_case_arguments(cmd: argparse.ArgumentParser, steady_rtol: float = 2e-3,
                        max_revs: int = 80) -> None:
    cmd.add_argument("--system", default="dist/acsr_bo105.ssp",
                     help="helicopter system file (default dist/acsr_bo105.ssp, from `acsr build`)")
    cmd.add_argument("--blades", type=int, default=4, help="number of blades (default 4)")
    cmd.add_argument("--step", type=float, default=None,
                     help="communication step [s], a whole fraction of a revolution (default "
                     "2 deg of azimuth, 180 per revolution)")
    cmd.add_argument("--algorithm", default="iterative",
                     choices=["auto", "jacobi", "gauss-seidel", "iterative"],
                     help="co-simulation algorithm (default iterative: the rotor/airframe loop "
                     "diverges with jacobi and gauss-seidel, see docs/running.md)")
    cmd.add_argument("--interface-mass", default=None, choices=["instantaneous", "rigid"],
                     help="where the rotor/airframe interface is cut (default: as the system "
                     "file binds the Rotor, rigid; see docs/interface.md)")
    cmd.add_argument("--input-interpolation", default="auto", choices=["auto", "ramp", "hold"],
                     help="how Rotor and Fuselage interpolate their coupled inputs over a step: "
                     "ramp (linear to the step-end value, second order; needs --algorithm "
                     "iterative), hold (first order); default auto: ramp with the iterative "
                     "scheme (docs/running.md)")
    cmd.add_argument("--accelerator", default="newton",
                     choices=["iqn-ils", "aitken", "newton"],
                     help="iterative scheme's accelerator (default newton: fixed interface "
                     "Jacobian, about 2 passes per step; see docs/orchestrator.md)")
    cmd.add_argument("--rtol", type=float, default=1e-6,
                     help="iterative scheme: relative interface tolerance (default 1e-6; the "
                     "5-blade rotor's Nb/rev loads are 1e-3 of the mean loads)")
    cmd.add_argument("--max-iterations", type=int, default=50,
                     help="iterative scheme: iterations per step (default 50)")
    cmd.add_argument("--steady-rtol", type=float, default=steady_rtol,
                     help="steady state: relative change and extrapolated error of the Nb/rev "
                     f"phasors (default {steady_rtol:g})")
    cmd.add_argument("--max-revs", type=int, default=max_revs,
                     help=f"revolutions per phase at most (default {max_revs}; then: not "
                     "converged)")
    cmd.add_argument("--min-revs", type=int, default=24,
                     help="revolutions per phase at least (default 24: a slow transient can "
                     "hide beneath a faster one in the first revolutions, docs/running.md)")
    cmd.add_argument("--confirm", type=int, default=3,
                     help="consecutive revolutions passing the steady-state test (default 3)")
    cmd.add_argument("--no-progress", action="store_true", help="no progress bar")
    cmd.add_argument("--no-plots", action="store_true", help="no figures")
    cmd.add_argument("--no-csv", action="store_true", help="no time-series CSV")


# --- acsr stability (issues 6/7: stability of the discrete co-simulation map) ---------------
def _stability_controller(name: str, step_deg: float):
    """The controller core of ``--controller``: None, the IMP as ``acsr build`` designs it, or
    the design stored in a controller FMU."""
    if name == "none":
        return None
    if name == "imp":
        import tempfile as _tempfile

        from fmus.controller import load_controller
        from fmus.controller.fmu_adapter import DESIGN_FILE
        from orchestrator.build.controllers import controller_spec

        with _tempfile.TemporaryDirectory() as tmp:
            spec = controller_spec("imp", work_dir=tmp)
            return load_controller(spec.resource_files[DESIGN_FILE])
    if name.endswith(".fmu"):
        if not Path(name).is_file():
            raise UserError(f"controller FMU '{name}' does not exist")
        from orchestrator.case.verify import load_fmu_controller

        return load_fmu_controller(name)
    raise UserError(f"--controller {name!r} is not one of none, imp or a controller .fmu path")


def _cmd_stability(args: argparse.Namespace) -> int:
    from reference.discrete_cosim import check_step_deg
    from reference.discrete_report import run_stability

    if not (0.05 <= args.mu <= 0.45):
        raise UserError(f"--mu {args.mu} is outside the valid range [0.05, 0.45]")
    if not 1 <= args.newton_iterations <= 50:
        raise UserError(f"--newton-iterations {args.newton_iterations} is outside the valid "
                        "range 1..50")
    check_step_deg(args.step_deg)
    controller = _stability_controller(args.controller, args.step_deg)
    run_stability(args.mu, args.split, args.algorithm, args.step_deg, controller,
                  out=args.out, plots=not args.no_plots,
                  newton_iterations=args.newton_iterations,
                  input_interpolation=args.input_interpolation)
    return 0


def _add_stability_parser(sub) -> None:
    cmd = sub.add_parser(
        "stability", help="discrete co-simulation map vs Floquet (multipliers, exponents)",
        description="Periodic orbit of the co-simulation's discrete map (core level, the FMUs' "
        "doStep bit for bit), its multipliers over 2 pi/Nb and exponents, paired with the "
        "continuous Floquet analysis of the same case; table, stability.csv, stability.png.")
    cmd.add_argument("--mu", type=float, default=0.3, help="advance ratio, 0.05..0.45 "
                     "(default 0.3)")
    cmd.add_argument("--split", default="rigid", choices=["rigid", "instantaneous"],
                     help="interface mass: rigid M_r (the case today) or instantaneous M_inst")
    cmd.add_argument("--algorithm", default="jacobi",
                     choices=["jacobi", "gauss-seidel", "iterative"],
                     help="coupling scheme (default jacobi; gauss-seidel steps the Rotor first)")
    cmd.add_argument("--step-deg", type=float, default=2.0,
                     help="communication step [deg of azimuth] dividing 360/Nb (default 2)")
    cmd.add_argument("--controller", default="none",
                     help="none (default), imp (designed as acsr build does) or a controller "
                     ".fmu; one step delayed")
    cmd.add_argument("--out", default="out/stability", help="folder for stability.csv and "
                     "stability.png (default out/stability)")
    cmd.add_argument("--newton-iterations", type=int, default=30,
                     help="iterative: interface corrections per step at most, 1..50 (default "
                     "30: converged to 1e-11; 1: one Newton correction)")
    cmd.add_argument("--input-interpolation", default="hold", choices=["hold", "ramp"],
                     help="iterative: coupled inputs held over the step (default) or ramped "
                     "linearly to the step-end value, as the FMUs with input_interpolation = 1")
    cmd.add_argument("--no-plots", action="store_true", help="no PNG")
    cmd.set_defaults(func=_cmd_stability)
# --- end acsr stability ---------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="acsr", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    bench = sub.add_parser(
        "bench", help="benchmark the physics cores, the master and the coupled case (`acsr "
        "bench case`: real-time factor, per-FMU cost, master overhead, peak memory, libcosim)"
    )
    bench.add_argument("parts", nargs="*", help=f"any of {', '.join(BENCHMARKS)} (default all)")
    case_bench = bench.add_argument_group("the coupled case (`acsr bench case`)")
    from orchestrator.bench_options import add_case_bench_arguments

    add_case_bench_arguments(case_bench)
    bench.set_defaults(func=_cmd_bench)

    build_cmd = sub.add_parser("build", help="build every FMU of the reference case")
    build_cmd.add_argument("--out", default="dist", help="output folder (default dist)")
    build_cmd.add_argument("--no-variants", action="store_true",
                           help="skip the paper study's variants (5-blade controllers and "
                           "system, mid- and rear-cabin IMP designs; about 10-20 s)")
    build_cmd.set_defaults(func=_cmd_build)

    demo = sub.add_parser("demo", help="what `make demo` runs")
    demo.add_argument("--out", default="out/demo", help="folder for plots (default out/demo)")
    demo.set_defaults(func=_cmd_demo)

    sim = sub.add_parser(
        "simulate", help="run any SSP of FMI 2.0 co-simulation FMUs through the master",
        description="Run an SSP system (.ssp archive, folder with SystemStructure.ssd, or .ssd) "
        "at a fixed communication step and write every output and connected input as CSV "
        "(units in the header).")
    sim.add_argument("system", help="the .ssp archive (or .ssd, or folder)")
    sim.add_argument("--stop-time", type=float, default=None,
                     help="end time [s] (default: the SSP DefaultExperiment stopTime)")
    sim.add_argument("--step", type=float, required=True, help="communication step [s]")
    sim.add_argument("--algorithm", default="auto",
                     choices=["auto", "jacobi", "gauss-seidel", "iterative"],
                     help="co-simulation algorithm (default auto: from the loop-gain estimate)")
    sim.add_argument("--order", default=None,
                     help="Gauss-Seidel order, comma-separated component names")
    sim.add_argument("--extrapolation", type=int, default=0,
                     help="degree of the input extrapolation polynomial, 0..3 (default 0)")
    sim.add_argument("--accelerator", default="iqn-ils", choices=["iqn-ils", "aitken", "newton"],
                     help="iterative scheme: interface quasi-Newton or Aitken relaxation")
    sim.add_argument("--max-iterations", type=int, default=50,
                     help="iterative scheme: iterations per step (default 50)")
    sim.add_argument("--rtol", type=float, default=1e-8,
                     help="iterative scheme: relative interface tolerance (default 1e-8)")
    sim.add_argument("--hold", default="end", choices=["end", "mid"],
                     help="iterative scheme: held input from the step-end values (end, robust) "
                     "or the mean of step start and end (mid, trapezoidal, second order without "
                     "direct feedthrough)")
    sim.add_argument("--sweep", default="gauss-seidel", choices=["gauss-seidel", "jacobi"],
                     help="iterative scheme: FMUs stepped in order with fresh values "
                     "(gauss-seidel, default) or all from the same inputs (jacobi)")
    sim.add_argument("--record-every", type=int, default=1,
                     help="write every N-th communication point (default 1: all)")
    sim.add_argument("--output", default=None, help="CSV file (default: standard output)")
    sim.set_defaults(func=_cmd_simulate)

    run = sub.add_parser(
        "run", help="one helicopter case to periodic steady state, baseline then controlled",
        description="Run the BO-105-like case: baseline (controller off) to periodic steady "
        "state, snapshot, controller engaged, steady state again; writes summary.json, "
        "timeseries.csv and plots, prints the Nb/rev accelerations per station in g.  With "
        "several controllers (--controller imp,acsr,hhc) the baseline runs once and each "
        "controller branches from its snapshot: OUT/baseline/ and OUT/<controller>/, each "
        "with its summary.json.")
    run.add_argument("--mu", type=float, default=0.3, help="advance ratio, 0..0.5 (default 0.3)")
    run.add_argument("--controller", default="imp",
                     help="imp, acsr, hhc, none, the path of a controller FMU, or a comma list "
                     "of them (one baseline, each branched from it) (default imp)")
    run.add_argument("--out", default="out/run", help="results folder (default out/run)")
    _add_case_arguments(run)
    run.set_defaults(func=_cmd_run)

    sweep = sub.add_parser(
        "sweep", help="the paper's study: advance ratios x blades x controllers, in parallel",
        conflict_handler="resolve",
        description="Without options the paper's parametric study: mu = 0.1 ... 0.4 in steps "
        "of 0.05, controllers none (baseline), acsr, imp, hhc, 4 and 5 blades.  One folder per "
        "(mu, blades), OUT/mu0.300_nb4/, in which the baseline runs once and every controller "
        "branches from its snapshot (baseline/, imp/, ... each with summary.json); written "
        "atomically; a rerun skips finished cases; failed cases are listed.")
    sweep.add_argument("--mu", default="0.1:0.4:0.05",
                       help="START:STOP:STEP (inclusive) or a comma list (default 0.1:0.4:0.05)")
    sweep.add_argument("--controller", default="none,acsr,imp,hhc",
                       help="comma list of imp, acsr, hhc, none, *.fmu (default "
                       "none,acsr,imp,hhc)")
    sweep.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    sweep.add_argument("--executor", default="process", choices=["process", "dask"],
                       help="where the cases run: local worker processes (default) or a Dask "
                       "distributed cluster (needs the dask extra)")
    sweep.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="Dask scheduler address, tcp://host:port (default with --executor "
                       "dask: a local cluster of --jobs worker processes)")
    sweep.add_argument("--out", default="out/sweep", help="sweep folder (default out/sweep)")
    _add_case_arguments(sweep)
    sweep.add_argument("--blades", default="4,5",
                       help="comma list of blade counts (default 4,5); each needs controllers "
                       "designed for it (a case whose controller was designed for another "
                       "blade count fails with its reason)")
    sweep.set_defaults(func=_cmd_sweep)

    verify = sub.add_parser(
        "verify", help="co-simulation against the harmonic-balance reference (issue 7)",
        description="For each advance ratio run the co-simulation case (baseline, then IMP) and "
        "the coupled harmonic balance with the same regulated channels, weights and design "
        "transfer, plus Floquet analyses; print and write verify.csv, verify.md, floquet.csv.")
    verify.add_argument("--mu", default="0.1:0.4:0.05",
                        help="START:STOP:STEP (inclusive) or a comma list (default 0.1:0.4:0.05)")
    verify.add_argument("--controller", default="imp",
                        help="imp or the path of an IMP controller FMU (default imp)")
    verify.add_argument("--jobs", type=int, default=1,
                        help="worker processes of the co-simulation cases (default 1)")
    verify.add_argument("--out", default="out/verify", help="results folder (default out/verify)")
    verify.add_argument("--retrim", action="store_true",
                        help="hold the rotor controls at the coupled trim with the controller "
                        "on (the Fuselage balancing its mean loads), one case per mu, and "
                        "compare at the controls the Rotor held: the controlled comparison "
                        "where the isolated trim's steady state does not exist (mu = 0.4; "
                        "docs/verify_imp.md section 10)")
    # the 1 % rule judges amplitudes down to 1 % of their family's largest: the steady state
    # must be 100 times tighter than a run's default (docs/verify_imp.md section 10)
    _add_case_arguments(verify, steady_rtol=2e-5, max_revs=300)
    verify.set_defaults(func=_cmd_verify)

    # issue 8: `acsr report` and `acsr study` (orchestrator/report/commands.py)
    from orchestrator.report.commands import add_report_commands

    add_report_commands(sub)
    _add_stability_parser(sub)  # issues 6/7: `acsr stability`
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except UserError as exc:
        print(f"acsr: error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:  # parameter validation errors of the cores name the parameter
        print(f"acsr: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
