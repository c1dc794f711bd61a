"""Master overhead per communication step beyond the FMI calls themselves (``acsr bench master``).

The same system is stepped (a) by the master and (b) by a bare loop that makes exactly the
FMI calls of the algorithm (``fmi2SetReal``, ``fmi2DoStep``, ``fmi2GetReal`` of every FMU with
the master's prepared arrays) and nothing else.  Overhead per step = (a - b) / steps, from the
fastest of interleaved repeats of each (the least disturbed by other load).  It covers the
master's index gathering, hold and extrapolation arithmetic, status checks, recording and
Python loop costs.

Usage: ``python -m orchestrator.benchmark [SYSTEM.ssp] [--step H] [--steps N]``; without a
system it builds the two-DOF test system of ``tests/orchestrator/fixtures`` (needs the source
tree).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .master import Master, MasterOptions


def _bare_loop(master: Master, n_steps: int) -> float:
    """Wall time [s] of ``n_steps`` of the algorithm's FMI calls alone."""
    units = [master.units[i] for i in master.order]
    calls = [(u._set_real, u._do_step, u._get_real, u.component_, u._vr_in, u.n_in, u._in_ptr,
              u._vr_out, u.n_out, u._out_ptr) for u in units]
    t, h = master.time, master.step
    start = time.perf_counter()
    if master.algorithm == "jacobi":
        for n in range(n_steps):
            tn = t + n * h
            for set_real, _, _, c, vr_in, n_in, p_in, _, _, _ in calls:
                set_real(c, vr_in, n_in, p_in)
            for _, do_step, _, c, *_ in calls:
                do_step(c, tn, h, 1)
            for _, _, get_real, c, _, _, _, vr_out, n_out, p_out in calls:
                get_real(c, vr_out, n_out, p_out)
    else:
        for n in range(n_steps):
            tn = t + n * h
            for set_real, do_step, get_real, c, vr_in, n_in, p_in, vr_out, n_out, p_out in calls:
                set_real(c, vr_in, n_in, p_in)
                do_step(c, tn, h, 1)
                get_real(c, vr_out, n_out, p_out)
    wall = time.perf_counter() - start
    master.time = t + n_steps * h
    return wall


def measure_overhead(system: str | Path, step: float, n_steps: int = 2000, repeats: int = 5,
                     algorithm: str = "gauss-seidel", extrapolation: int = 0) -> dict:
    """Master overhead per step [s] beyond the FMI calls, for a non-iterative algorithm.

    Parameters
    ----------
    system
        SSP system.
    step
        Communication step [s].
    n_steps
        Steps per timed sample.
    repeats
        Interleaved samples of each loop (the fastest of each is compared).
    algorithm
        ``"jacobi"`` or ``"gauss-seidel"``.
    extrapolation
        Input polynomial degree of the master run.

    Returns
    -------
    dict
        ``master_step_s``, ``fmi_calls_step_s``, ``overhead_step_s`` (per communication step)
        and the inputs.
    """
    if algorithm not in ("jacobi", "gauss-seidel"):
        raise ValueError(f"algorithm = {algorithm!r} is not one of 'jacobi', 'gauss-seidel'")
    options = MasterOptions(step=step, algorithm=algorithm, extrapolation=extrapolation,
                            estimate_loop_gain=False)
    with Master(system, options, log=None) as master:
        master.run(master.time + 50 * step)  # warm-up (caches, first calls)
        _bare_loop(master, 50)
        with_master, bare = [], []
        for _ in range(repeats):
            result = master.run(master.time + n_steps * step)
            with_master.append(result.stats.wall_s / n_steps)
            bare.append(_bare_loop(master, n_steps) / n_steps)
        n_fmus = len(master.units)
    m, b = float(np.min(with_master)), float(np.min(bare))
    return {"algorithm": algorithm, "extrapolation": extrapolation, "fmus": n_fmus,
            "steps": n_steps, "repeats": repeats, "master_step_s": m, "fmi_calls_step_s": b,
            "overhead_step_s": m - b}


class _NoOpUnit:
    """Stands in for an FMU unit: every FMI call returns at once (for the no-op measurement)."""

    def __init__(self, unit) -> None:
        self.name = unit.name
        self.steps = 0

    def set_inputs(self, time: float) -> None:
        """No-op."""

    def do_step(self, time: float, step: float, final: bool = True) -> None:
        """No-op."""

    def get_outputs(self, time: float) -> None:
        """No-op."""

    def get_state(self, time: float) -> None:
        """No-op."""

    def set_state(self, state, time: float) -> None:
        """No-op."""

    def free_state(self, state) -> None:
        """No-op."""


def measure_noop_loop(system: str | Path, step: float, algorithm: str, n_steps: int = 5000,
                      repeats: int = 5, extrapolation: int = 0) -> float:
    """Per-step wall time [s] of the master's loop with every FMI call replaced by a no-op:
    an upper bound of the bookkeeping (it includes the cost of calling the no-ops).  For the
    iterative scheme the interface then converges in one iteration per step."""
    options = MasterOptions(step=step, algorithm=algorithm, extrapolation=extrapolation,
                            estimate_loop_gain=False)
    with Master(system, options, log=None) as master:
        master.initialize()
        real = master.units
        master.units = [_NoOpUnit(u) for u in real]
        try:
            best = min(master.run(master.time + n_steps * step).stats.wall_s
                       for _ in range(repeats))
        finally:
            master.units = real
    return best / n_steps


def libcosim_step_time(system: str | Path, step: float, n_steps: int = 2000) -> float | None:
    """Wall time per communication step [s] of the same SSP in OSP libcosim (its fixed-step
    algorithm), or None when libcosimpy is not installed."""
    try:
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    except ImportError:
        return None
    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(str(system), step_size=round(step * 1e9))
    execution.step(step_count=50)
    start = time.perf_counter()
    execution.step(step_count=n_steps)
    return (time.perf_counter() - start) / n_steps


def _default_system(folder: Path) -> Path:
    fixtures = Path(__file__).resolve().parents[1] / "tests" / "orchestrator" / "fixtures"
    if not (fixtures / "orch_systems.py").is_file():
        raise FileNotFoundError(
            f"no system given and the two-DOF test system is not available ({fixtures}); "
            "pass SYSTEM.ssp"
        )
    import importlib.util
    import sys

    spec = importlib.util.spec_from_file_location("orch_systems", fixtures / "orch_systems.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("orch_systems", module)
    spec.loader.exec_module(module)
    fmus = module.build_fmus(folder)
    return module.force_motion(fmus, folder / "two_dof.ssp")


def main(argv: Sequence[str] | None = None) -> int:
    """Print the master overhead per communication step; returns the exit status."""
    parser = argparse.ArgumentParser(prog="acsr bench master", description=__doc__.split("\n")[0])
    parser.add_argument("system", nargs="?", help="SSP system (default: two-DOF test system)")
    parser.add_argument("--step", type=float, default=1e-3, help="communication step [s]")
    parser.add_argument("--steps", type=int, default=2000, help="steps per sample")
    args = parser.parse_args(list(argv or []))
    with tempfile.TemporaryDirectory(prefix="acsr_bench_") as tmp:
        try:
            system = args.system or _default_system(Path(tmp))
        except FileNotFoundError as exc:
            print(f"acsr: error: {exc}")
            return 2
        for algorithm, extrapolation in (("jacobi", 0), ("gauss-seidel", 0),
                                         ("gauss-seidel", 1)):
            r = measure_overhead(system, args.step, args.steps, algorithm=algorithm,
                                 extrapolation=extrapolation)
            print(f"master {algorithm:12s} extrapolation {extrapolation}: "
                  f"{r['master_step_s'] * 1e6:7.2f} us/step, FMI calls alone "
                  f"{r['fmi_calls_step_s'] * 1e6:7.2f} us/step, overhead "
                  f"{r['overhead_step_s'] * 1e6:6.2f} us/step ({r['fmus']} FMUs)", flush=True)
        for algorithm, extrapolation in (("jacobi", 0), ("gauss-seidel", 0), ("jacobi", 1),
                                         ("gauss-seidel", 1), ("iterative", 0)):
            noop = measure_noop_loop(system, args.step, algorithm, args.steps,
                                     extrapolation=extrapolation)
            # the iterative scheme's first guess is MasterOptions.predictor (default: cubic
            # when extrapolation is 0), not the held-input extrapolation
            guess = ("predictor cubic" if algorithm == "iterative" and not extrapolation
                     else f"extrapolation {extrapolation}")
            print(f"master {algorithm:12s} {guess}, no-op FMI calls: "
                  f"{noop * 1e6:6.2f} us/step")
        cosim = libcosim_step_time(system, args.step, args.steps)
        if cosim is None:
            print("libcosim: libcosimpy not installed (pip install libcosimpy)")
        else:
            print(f"libcosim fixed-step on the same SSP: {cosim * 1e6:7.2f} us/step")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())


# ----------------------------------------------------------------------- libcosim, separately

def libcosim_series(system: str | Path, step_ns: int, n_steps: int, signals: Sequence[str],
                    out: str | Path, warmup_steps: int = 0) -> dict:
    """Run an SSP in OSP libcosim (its fixed-step algorithm) in *this* process and save the
    time series of ``signals`` (``Component.variable``) to ``out`` (``.npz``).

    Steps in chunks of 50 until ``n_steps`` or until libcosim reports a failed step; the
    first ``warmup_steps`` of them are not timed (first-call costs such as a JIT compile).
    Returns ``steps`` (completed), ``wall_s`` (the timed steps only), ``timed_steps``, ``ok``.
    Run it in a separate process (:func:`libcosim_series_in_child`): libcosim and fmpy
    hosting the same pythonfmu FMUs in one process can corrupt the heap at exit.
    """
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(str(system), step_size=int(step_ns))
    index = {info.name.decode(): info.index for info in execution.slave_infos()}
    observer = CosimObserver.create_time_series(buffer_size=n_steps + 10)
    execution.add_observer(observer)
    refs = {}
    for signal in signals:
        comp, var = signal.split(".", 1)
        vr = next(v.reference for v in execution.slave_variables(index[comp])
                  if v.name.decode() == var)
        refs[signal] = (index[comp], vr)
        observer.start_time_series(index[comp], vr, CosimVariableType.REAL)
    done, ok = 0, True
    if warmup_steps:
        ok = bool(execution.step(step_count=int(warmup_steps)))
        done = int(warmup_steps) if ok else 0
    start = time.perf_counter()
    chunk = 50
    while ok and done < n_steps:
        k = min(chunk, n_steps - done)
        if not execution.step(step_count=k):
            ok = False
            break
        done += k
    wall = time.perf_counter() - start
    arrays = {}
    for signal, (slave, vr) in refs.items():
        times, _, values = observer.time_series_real_samples(slave, vr, from_step=0,
                                                             sample_count=n_steps + 1)
        arrays[signal] = np.array(values)
        arrays["time"] = np.array(times) * 1e-9
    np.savez(out, **arrays)
    return {"steps": done, "wall_s": wall, "timed_steps": done - int(warmup_steps), "ok": ok}


# os._exit after the result: libcosim's teardown with pythonfmu FMUs can abort the process
# ("corrupted double-linked list") after a refused step; the results are complete by then
_CHILD = ("import json, os, sys; from orchestrator.benchmark import libcosim_series; "
          "from orchestrator.benchmark import own_peak_rss_kb; "
          "r = libcosim_series(sys.argv[1], int(sys.argv[2]), "
          "int(sys.argv[3]), [s for s in sys.argv[4].split(',') if s], sys.argv[5], "
          "int(sys.argv[6])); r['peak_rss_kb'] = own_peak_rss_kb(); "
          "print('RESULT ' + json.dumps(r), flush=True); sys.stderr.flush(); os._exit(0)")


def libcosim_series_in_child(system: str | Path, step_ns: int, n_steps: int,
                             signals: Sequence[str], folder: str | Path,
                             timeout_s: float = 900.0, warmup_steps: int = 0,
                             env: dict[str, str] | None = None) -> dict | None:
    """:func:`libcosim_series` in a child process; returns its result plus ``series`` (name ->
    array, ``time`` [s]) and ``maxrss_kb`` of the child, or None when libcosimpy is missing.
    ``env``: extra environment variables of the child.

    Raises
    ------
    RuntimeError
        The child failed (its last stderr lines in the message).
    """
    import importlib.util
    import sys

    if importlib.util.find_spec("libcosimpy") is None:
        return None
    out = Path(folder) / "libcosim_series.npz"
    cmd = [sys.executable, "-c", _CHILD, str(system), str(int(step_ns)), str(int(n_steps)),
           ",".join(signals), str(out), str(int(warmup_steps))]
    result, maxrss = run_child_json(cmd, timeout_s, "libcosim child", env)
    result["maxrss_kb"] = maxrss
    with np.load(out) as data:
        result["series"] = {k: data[k] for k in data.files}
    return result


#: Key of a child's RESULT line carrying its own peak resident memory [kB] (see
#: :func:`own_peak_rss_kb`); :func:`run_child_json` prefers it to ``ru_maxrss``.
PEAK_RSS_KEY = "peak_rss_kb"


def own_peak_rss_kb() -> int:
    """Peak resident memory of this process's own address space [kB] (``VmHWM``).

    ``ru_maxrss`` of a child started by fork + exec is at least the parent's resident size at
    the fork (Linux keeps the old address space's high-water mark across exec), so a large
    parent (a test worker) inflates it; ``VmHWM`` in ``/proc/self/status`` belongs to the new
    address space alone.  Falls back to ``getrusage`` where ``/proc`` is missing.
    """
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    import resource

    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def run_child_json(cmd: Sequence[str], timeout_s: float, what: str,
                   env: dict[str, str] | None = None) -> tuple[dict, int]:
    """Run ``cmd``, wait for it with ``os.wait4`` and return the JSON of its last stdout line
    starting ``RESULT `` and its peak resident memory [kB]: the result's ``peak_rss_kb`` when
    the child reports it (:func:`own_peak_rss_kb`, exact), else ``ru_maxrss`` of that child
    (an upper bound: it includes the parent's resident size at the fork).

    Raises
    ------
    RuntimeError
        Timeout, non-zero exit or no result line (the child's last stderr lines quoted).
    """
    import json
    import os
    import subprocess

    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(list(cmd), stdout=out, stderr=err, text=True,
                                env={**os.environ, **env} if env else None)
        deadline = time.monotonic() + timeout_s
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() > deadline:
                proc.kill()
                os.wait4(proc.pid, 0)
                raise RuntimeError(f"{what} timed out after {timeout_s:g} s")
            time.sleep(0.05)
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        stdout, stderr = out.read(), err.read()
    lines = [ln for ln in stdout.splitlines() if ln.startswith("RESULT ")]
    if proc.returncode != 0 or not lines:
        raise RuntimeError(f"{what} failed (exit {proc.returncode}): "
                           + " | ".join(stderr.strip().splitlines()[-3:]))
    result = json.loads(lines[-1][len("RESULT "):])
    peak = result.pop(PEAK_RSS_KEY, None) if isinstance(result, dict) else None
    return result, int(peak) if peak is not None else int(usage.ru_maxrss)
