"""``acsr bench case``: the coupled helicopter case, one run, one table (issue 6 item 9).

What is measured, and how:

* **Real-time factor** of the coupled case (default mu = 0.3 with IMP, the case's own scheme
  and options, :class:`.runner.CaseOptions` defaults): simulated time / wall time of the
  stepping on one core, over ``revs`` baseline and ``revs`` controlled revolutions after one
  warm-up revolution (first-call costs), with the interface iterations per step.
* **Per-FMU cost**: one controlled revolution is stepped with every FMU call of the master
  (``set_inputs``, ``do_step``, ``get_outputs``, and for the iterative scheme
  ``get_state`` / ``set_state`` / ``free_state``) timed and logged.  The timers add about
  0.1-0.2 us to each call; that revolution is not used for the other figures.
* **Master overhead beyond the FMI calls** (replay method): from one snapshot the same
  revolution is run (a) by the master, timed, and (b) as a bare replay of the logged FMI calls
  -- the C functions ``fmi2SetReal``, ``fmi2DoStep``, ``fmi2GetReal``, ``fmi2Get/Set/
  FreeFMUstate`` called through ctypes with the master's prepared arrays, in the same order and
  number, with nothing else.  Overhead per communication step = (a - b) / steps.  The replay
  does not update the input values between calls (the FMUs' cost does not depend on them);
  its own loop cost is counted as FMI time, so the overhead is if anything underestimated by
  about 0.1 us per call.
* **Bookkeeping alone**: the master's loop on the case's layout with every FMI call replaced
  by a no-op (:func:`orchestrator.benchmark.measure_noop_loop`): precise where the difference
  of two FMI-dominated timings is not (an upper bound: it includes calling the no-ops; the
  iterative scheme then converges in one iteration).
* **Peak memory**: ``ru_maxrss`` of the child process that runs all of the above (one process
  per run, as ``acsr run``), from ``os.wait4``; plus the recorded signals' size per revolution
  (a full case holds every revolution in memory).
* **libcosim** on the same case SSP (a separate child: libcosim and fmpy hosting the same
  pythonfmu FMUs in one process can corrupt the heap at exit): its fixed-step algorithm at the
  step rounded to whole nanoseconds, wall time per step and real-time factor after warm-up
  steps (the Rotor's numba kernels compile inside libcosim's process at its first step).  With
  an interface on which explicit coupling diverges, libcosim's run ends when the Rotor
  refuses a step; the timing covers the steps before.

Usage: ``acsr bench case [--system dist/acsr_bo105.ssp] [--mu 0.3] [--controller imp]
[--revs 2] [--algorithm A] [--libcosim-steps 120] [--no-libcosim] [--json FILE]``.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import math
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from orchestrator.bench_options import add_case_bench_arguments

#: FMU calls the master makes on a unit (``FmuUnit`` method names).
CALLS = ("set_inputs", "do_step", "get_outputs", "get_state", "set_state", "free_state")


class _CallLog:
    """Times every FMU call of the master and logs them for the replay."""

    def __init__(self, units) -> None:
        self.units = units
        self.seconds = {(u.name, c): 0.0 for u in units for c in CALLS}
        self.counts = {(u.name, c): 0 for u in units for c in CALLS}
        self.calls: list[tuple] = []
        self._saved = []

    def install(self) -> None:
        for k, unit in enumerate(self.units):
            originals = {c: getattr(unit, c) for c in CALLS}
            self._saved.append((unit, originals))
            for call in CALLS:
                setattr(unit, call, self._timed(unit.name, k, call, originals[call]))

    def remove(self) -> None:
        for unit, originals in self._saved:
            for call in CALLS:
                delattr(unit, call)  # back to the class's methods
            del originals
        self._saved = []

    def _timed(self, name: str, k: int, call: str, fn):
        seconds, counts, log = self.seconds, self.counts, self.calls
        key = (name, call)
        clock = time.perf_counter

        if call == "do_step":
            def wrapper(t, h, final=True):
                t0 = clock()
                fn(t, h, final)
                seconds[key] += clock() - t0
                counts[key] += 1
                log.append(("do_step", k, t, h, 1 if final else 0))
        elif call == "get_state":
            def wrapper(t):
                t0 = clock()
                state = fn(t)
                seconds[key] += clock() - t0
                counts[key] += 1
                log.append(("get_state", k, id(state)))
                return state
        elif call in ("set_state", "free_state"):
            def wrapper(state, *args):
                t0 = clock()
                fn(state, *args)
                seconds[key] += clock() - t0
                counts[key] += 1
                log.append((call, k, id(state)))
        else:
            def wrapper(t):
                t0 = clock()
                fn(t)
                seconds[key] += clock() - t0
                counts[key] += 1
                log.append((call, k))
        return wrapper


def _replay(units, calls: list[tuple]) -> float:
    """Wall time [s] of the logged FMI calls made directly through ctypes."""
    from fmpy.fmi2 import fmi2FMUstate

    c_calls = [(u._set_real, u._do_step, u._get_real, u._get_state, u._set_state,
                u._free_state, u.component_, u._vr_in, u.n_in, u._in_ptr, u._vr_out, u.n_out,
                u._out_ptr) for u in units]
    states: dict[int, fmi2FMUstate] = {}
    byref = ctypes.byref
    start = time.perf_counter()
    for entry in calls:
        kind, k = entry[0], entry[1]
        (set_real, do_step, get_real, get_state, set_state, free_state, comp, vr_in, n_in,
         p_in, vr_out, n_out, p_out) = c_calls[k]
        if kind == "do_step":
            do_step(comp, entry[2], entry[3], entry[4])
        elif kind == "set_inputs":
            if n_in:
                set_real(comp, vr_in, n_in, p_in)
        elif kind == "get_outputs":
            if n_out:
                get_real(comp, vr_out, n_out, p_out)
        elif kind == "get_state":
            state = fmi2FMUstate()
            get_state(comp, byref(state))
            states[entry[2]] = state
        elif kind == "set_state":
            set_state(comp, states[entry[2]])
        else:
            free_state(comp, byref(states.pop(entry[2])))
    return time.perf_counter() - start


def measure_case(system: str | Path, folder: str | Path, mu: float = 0.3,
                 controller: str = "imp", revs: int = 2, algorithm: str | None = None) -> dict:
    """Everything but the memory and libcosim figures, in this process (see the module
    docstring); returns a JSON-ready dict (seconds, counts) with ``case_ssp``.

    ``algorithm``: the master algorithm (default: the case's, :class:`.runner.CaseOptions`).
    """
    from orchestrator.master import Master

    from .description import CONTROLLER
    from .prepare import write_case_system
    from .runner import CaseOptions, case_setup, fuselage_interface_values, rotor_interface_values

    options = CaseOptions(mu=mu, controller=controller, progress=False, plots=False,
                          csv=False)
    if algorithm:
        options.algorithm = algorithm
    setup = case_setup(system, options)
    t0 = time.perf_counter()
    case_ssp, resolved, _ = write_case_system(system, folder, mu, setup.nb, controller,
                                              setup.step,
                                              rotor_values=rotor_interface_values(options),
                                              fuselage_values=fuselage_interface_values(options))
    prepare_s = time.perf_counter() - t0
    rev = setup.rev_time
    result = {"mu": mu, "controller": resolved.name, "algorithm": options.algorithm,
              "accelerator": options.accelerator, "step_s": setup.step,
              "steps_per_rev": options.steps_per_rev, "revs": revs, "case_ssp": str(case_ssp),
              "prepare_s": prepare_s}
    with Master(case_ssp, setup.master_options, log=None) as master:
        t0 = time.perf_counter()
        master.initialize()
        result["initialise_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        master.run(master.time + rev)  # warm-up
        result["warmup_rev_s"] = time.perf_counter() - t0
        phases = {}
        base = master.run(master.time + revs * rev)
        phases["baseline"] = base.stats
        if resolved.record is not None:
            unit = master.units[list(master.system.components).index(CONTROLLER)]
            var = master.system.components[CONTROLLER].variable("enabled")
            unit.fmu.setBoolean([var.valueReference], [True])
            phases["controlled"] = master.run(master.time + revs * rev).stats
        wall = sum(s.wall_s for s in phases.values())
        steps = sum(s.steps for s in phases.values())
        iterations = sum(s.iterations_total for s in phases.values())
        result["phases"] = {k: {"steps": s.steps, "wall_s": s.wall_s,
                                "iterations_per_step": (s.iterations_total / s.steps
                                                        if s.iterations_total else 1.0),
                                "iterations_max": s.iterations_max or 1,
                                "not_converged_steps": s.not_converged_steps,
                                "real_time_factor": s.steps * setup.step / s.wall_s}
                            for k, s in phases.items()}
        result["real_time_factor"] = steps * setup.step / wall
        result["iterations_per_step"] = iterations / steps if iterations else 1.0
        result["wall_per_rev_s"] = wall / (steps / options.steps_per_rev)
        result["record_bytes_per_rev"] = (8 * options.steps_per_rev
                                          * len(base.names))
        # per-FMU costs (timed, logged revolution), then master vs replay from one snapshot
        snapshot = master.snapshot()
        log = _CallLog(master.units)
        log.install()
        try:
            logged = master.run(master.time + rev)
        finally:
            log.remove()
        master.restore(snapshot)
        timed = master.run(master.time + rev)
        master.restore(snapshot)
        bare = _replay(master.units, log.calls)
        master.free_snapshot(snapshot)
        n = logged.stats.steps
        result["fmus"] = {
            u.name: {call: {"calls_per_step": log.counts[(u.name, call)] / n,
                            "us_per_call": (1e6 * log.seconds[(u.name, call)]
                                            / max(log.counts[(u.name, call)], 1))}
                     for call in CALLS if log.counts[(u.name, call)]}
            for u in master.units}
        for calls in result["fmus"].values():
            calls["total_us_per_step"] = sum(c["calls_per_step"] * c["us_per_call"]
                                             for c in calls.values())
        result["overhead"] = {"steps": n, "master_us_per_step": 1e6 * timed.stats.wall_s / n,
                              "fmi_calls_us_per_step": 1e6 * bare / n,
                              "overhead_us_per_step": 1e6 * (timed.stats.wall_s - bare) / n,
                              "fmi_calls_per_step": len(log.calls) / n,
                              "iterations_per_step": (timed.stats.iterations_total / n
                                                      if timed.stats.iterations_total else 1.0)}
    result["explicit"] = _explicit_overhead(case_ssp, setup.step)
    from orchestrator.benchmark import measure_noop_loop

    result["noop_us_per_step"] = {
        alg: 1e6 * measure_noop_loop(case_ssp, setup.step, alg, n_steps=3000, repeats=5)
        for alg in ("jacobi", "gauss-seidel", options.algorithm)}
    return result


def _explicit_overhead(case_ssp: Path, step: float, n_steps: int = 40,
                       repeats: int = 7) -> dict:
    """Jacobi on the same FMUs: the master against the bare loop of its FMI calls
    (:func:`orchestrator.benchmark._bare_loop`), both from one snapshot taken after 20 warm-up
    steps, ``repeats`` interleaved samples of ``n_steps`` each, the fastest of each kept.  The
    samples stay within the first 60 steps: where explicit coupling diverges (the Rotor
    refuses a step after about 190 steps with the current interface split) the cost per step
    is measured before it does."""
    from fmpy.fmi1 import FMICallException

    from orchestrator.benchmark import _bare_loop
    from orchestrator.errors import FmuCallError
    from orchestrator.master import Master, MasterOptions

    options = MasterOptions(step=step, algorithm="jacobi", estimate_loop_gain=False)
    try:
        with Master(case_ssp, options, log=None) as master:
            master.run(master.time + 20 * step)
            snapshot = master.snapshot()
            with_master, bare = [], []
            for _ in range(repeats):
                master.restore(snapshot)
                with_master.append(master.run(master.time + n_steps * step).stats.wall_s)
                master.restore(snapshot)
                bare.append(_bare_loop(master, n_steps))
            master.free_snapshot(snapshot)
    except (FmuCallError, FMICallException) as exc:
        return {"note": f"explicit coupling failed within the first {20 + n_steps} steps: {exc}"}
    m, b = min(with_master) / n_steps, min(bare) / n_steps
    return {"master_us_per_step": 1e6 * m, "fmi_calls_us_per_step": 1e6 * b,
            "overhead_us_per_step": 1e6 * (m - b), "real_time_factor": step / m,
            "steps": n_steps, "repeats": repeats,
            "note": f"fastest of {repeats} samples of {n_steps} steps from one snapshot"}


def run_bench(system: str | Path, mu: float = 0.3, controller: str = "imp", revs: int = 2,
              libcosim: bool = True, libcosim_steps: int = 120, libcosim_warmup: int = 20,
              timeout_s: float = 1800.0, algorithm: str | None = None) -> dict:
    """The case child (memory from ``os.wait4``) and the libcosim child; one dict."""
    from orchestrator.benchmark import libcosim_series_in_child, run_child_json

    with tempfile.TemporaryDirectory(prefix="acsr_bench_case_") as tmp:
        cmd = [sys.executable, "-m", "orchestrator.case.bench", "--child", "--system",
               str(system), "--mu", repr(mu), "--controller", controller, "--revs",
               str(revs), "--folder", tmp] + (["--algorithm", algorithm] if algorithm else [])
        result, maxrss = run_child_json(cmd, timeout_s, "benchmark child")
        result["peak_memory_MB"] = maxrss / 1024.0
        result["libcosim"] = None
        if libcosim:
            step_ns = round(result["step_s"] * 1e9)
            try:
                lc = libcosim_series_in_child(result["case_ssp"], step_ns, libcosim_steps, [],
                                              tmp, timeout_s, warmup_steps=libcosim_warmup)
            except RuntimeError as exc:
                lc = {"error": str(exc)}
            if lc is not None and "error" not in lc:
                per_step = lc["wall_s"] / max(lc["timed_steps"], 1)
                lc = {"step_ns": step_ns, "steps": lc["steps"], "ok": lc["ok"],
                      "timed_steps": lc["timed_steps"], "us_per_step": 1e6 * per_step,
                      "real_time_factor": step_ns * 1e-9 / per_step,
                      "peak_memory_MB": lc["maxrss_kb"] / 1024.0}
            result["libcosim"] = lc if lc is not None else {"error": "libcosimpy not installed"}
    return result


def format_table(r: dict) -> str:
    """The benchmark table (Markdown)."""
    lines = [f"coupled case mu = {r['mu']:g}, controller {r['controller']}, "
             f"{r['algorithm']} ({r['accelerator']}), {r['steps_per_rev']} steps per "
             f"revolution (h = {r['step_s'] * 1e6:.1f} us)", "",
             "| what | measured | target |", "|---|---|---|"]
    rtf = r["real_time_factor"]
    lines.append(f"| real-time factor (simulated / wall, one core), {2 * r['revs']} revolutions "
                 f"| {rtf:.3f} ({r['wall_per_rev_s']:.2f} s per revolution; "
                 f"{r['iterations_per_step']:.1f} interface iterations per step) | >= 10 |")
    for name, ph in r["phases"].items():
        lines.append(f"| - {name} phase | real-time factor {ph['real_time_factor']:.3f}, "
                     f"{ph['iterations_per_step']:.1f} iterations per step (max "
                     f"{ph['iterations_max']}) | |")
    for name, calls in r["fmus"].items():
        parts = ", ".join(f"{c} {v['us_per_call']:.1f} us x {v['calls_per_step']:.1f}"
                          for c, v in calls.items() if c != "total_us_per_step")
        lines.append(f"| {name}.fmu per communication step | {calls['total_us_per_step']:.0f} "
                     f"us ({parts}) | |")
    o = r["overhead"]
    lines.append(f"| master overhead beyond the FMI calls | {o['overhead_us_per_step']:.1f} us "
                 f"per step (master {o['master_us_per_step']:.0f} us, the same "
                 f"{o['fmi_calls_per_step']:.0f} FMI calls replayed alone "
                 f"{o['fmi_calls_us_per_step']:.0f} us) | < 10 us |")
    ex = r.get("explicit") or {}
    if "master_us_per_step" in ex:
        note = f"; {ex['note']}" if ex["note"] else ""
        lines.append(f"| Jacobi on the same FMUs (what explicit coupling would cost) | master "
                     f"{ex['master_us_per_step']:.0f} us per step, FMI calls alone "
                     f"{ex['fmi_calls_us_per_step']:.0f} us, overhead "
                     f"{ex['overhead_us_per_step']:.1f} us; real-time factor "
                     f"{ex['real_time_factor']:.2f}{note} | overhead < 10 us |")
    elif ex:
        lines.append(f"| Jacobi on the same FMUs | {ex['note']} | |")
    noop = r.get("noop_us_per_step")
    if noop:
        parts = ", ".join(f"{alg} {us:.1f} us" for alg, us in noop.items())
        lines.append(f"| master bookkeeping with every FMI call a no-op (the case's layout; "
                     f"upper bound, includes calling the no-ops) | {parts} per step (iterative: "
                     "one iteration) | < 10 us |")
    lines.append(f"| peak memory of the run (child process maxrss) | "
                 f"{r['peak_memory_MB']:.0f} MB (recorded signals "
                 f"{r['record_bytes_per_rev'] / 1e6:.2f} MB per revolution more) | < 500 MB |")
    lc = r.get("libcosim")
    if lc is None:
        lines.append("| libcosim on the same SSP | not run | (comparison) |")
    elif "error" in lc:
        lines.append(f"| libcosim on the same SSP | {lc['error']} | (comparison) |")
    else:
        end = "" if lc["ok"] else f"; its run ended after {lc['steps']} steps (a step failed)"
        lines.append(f"| libcosim on the same SSP (fixed step {lc['step_ns']} ns) | "
                     f"{lc['us_per_step']:.0f} us per step over {lc['timed_steps']} steps, "
                     f"real-time factor {lc['real_time_factor']:.2f}, peak memory "
                     f"{lc['peak_memory_MB']:.0f} MB{end} | (comparison) |")
    lines.append(f"\ninitialisation {r['initialise_s']:.1f} s, case preparation (rotor trim) "
                 f"{r['prepare_s']:.1f} s, warm-up revolution {r['warmup_rev_s']:.1f} s")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """``acsr bench case``; returns the exit status."""
    parser = argparse.ArgumentParser(prog="acsr bench case", description=__doc__.split("\n")[0])
    add_case_bench_arguments(parser)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--folder", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(list(argv or []))
    if not 1 <= args.revs <= 1000:
        print(f"acsr: error: --revs {args.revs} is outside the valid range 1..1000")
        return 2
    if not Path(args.system).is_file():
        print(f"acsr: error: system file '{args.system}' does not exist (run `acsr build` "
              "first)")
        return 2
    if args.child:
        from orchestrator.benchmark import PEAK_RSS_KEY, own_peak_rss_kb

        result = measure_case(args.system, args.folder, args.mu, args.controller, args.revs,
                              args.algorithm)
        result[PEAK_RSS_KEY] = own_peak_rss_kb()
        print("RESULT " + json.dumps(result), flush=True)
        return 0
    if not 21 <= args.libcosim_steps <= 10**6:
        print(f"acsr: error: --libcosim-steps {args.libcosim_steps} is outside the valid range "
              "21..1000000")
        return 2
    try:
        result = run_bench(args.system, args.mu, args.controller, args.revs,
                           libcosim=not args.no_libcosim, libcosim_steps=args.libcosim_steps,
                           algorithm=args.algorithm)
    except RuntimeError as exc:
        print(f"acsr: error: {exc}")
        return 1
    print(format_table(result), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))
    if not math.isfinite(result["real_time_factor"]):
        return 1
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main(sys.argv[1:]))
