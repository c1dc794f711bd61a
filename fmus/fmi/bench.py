"""Design time: cost of one ``doStep`` through fmpy, and the adapter's share of it.

``python -m fmus.fmi.bench`` builds, in a temporary folder, trivial "gain" FMUs (``u[i] = g *
y[i]``) in two flavours with the same variables: one on :class:`fmus.fmi.slave.AcsrSlave`
(through :mod:`fmus.fmi.builder`) and one on bare pythonfmu ``Fmi2Slave``; it times one
communication step through ``fmpy.fmi2.FMU2Slave`` (set every input, ``doStep``, get every
output) and the core step alone (the same arithmetic called directly), and prints

- ``fmu_us``: one FMU step through fmpy [µs];
- ``core_us``: the core step called in Python [µs];
- ``overhead_us = fmu_us - core_us``: what the FMU boundary costs (fmpy's ctypes calls,
  pythonfmu's C++/Python bridge, the adapter);
- ``framework_us``: AcsrSlave minus bare pythonfmu, the cost of this package's checks.

``--fmu PATH --input NAME=VALUE ... --output NAME ...`` times any FMU the same way.

``--fmu PATH --state`` times the rollback calls of any FMU instead (:func:`time_fmu_state`):
``fmi2GetFMUstate`` + ``fmi2FreeFMUstate`` (one pair: what a master does once per step),
``fmi2SetFMUstate``, and ``fmi2SetFMUstate`` + ``fmi2DoStep`` (a re-pass), through ctypes as
a master calls them, CPU time, best of 9 blocks.
"""

from __future__ import annotations

import argparse
import tempfile
import textwrap
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .builder import FmuSpec, build_fmu


def time_callable(function: Callable[[], Any], repeats: int, blocks: int = 9) -> float:
    """Mean CPU time of ``function()`` over ``repeats`` calls, best of ``blocks`` [µs].

    CPU time of this process (``time.process_time``), not wall time: on a machine shared with
    other jobs it measures the cost of the call rather than the wait for a core.
    """
    best = float("inf")
    for _ in range(blocks):
        start = time.process_time()
        for _ in range(repeats):
            function()
        best = min(best, (time.process_time() - start) / repeats)
    return best * 1e6


def _initialised_slave(fmu: str | Path, description: Any,
                       parameters: dict[str, float] | None = None) -> Any:
    """An ``FMU2Slave`` of ``fmu`` instantiated as "bench" and initialised (with
    ``parameters`` set in initialisation mode); the caller terminates and frees it."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    refs = {v.name: v.valueReference for v in description.modelVariables}
    slave = FMU2Slave(guid=description.guid, unzipDirectory=extract(str(fmu)),
                      modelIdentifier=description.coSimulation.modelIdentifier,
                      instanceName="bench")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        if parameters:
            slave.setReal([refs[n] for n in parameters], list(parameters.values()))
        slave.exitInitializationMode()
    except BaseException:
        slave.freeInstance()
        raise
    return slave


def time_fmu_step(
    fmu: str | Path,
    inputs: Mapping[str, float],
    outputs: Sequence[str],
    *,
    step_size: float = 1e-3,
    repeats: int = 5000,
    parameters: Mapping[str, float] | None = None,
    raw: bool = False,
) -> float:
    """Mean CPU time of one communication step of ``fmu`` through fmpy [µs].

    One step is ``setReal(inputs)``, ``doStep``, ``getReal(outputs)``.  Best of 9 blocks of
    ``repeats`` steps each.  ``raw=True`` calls ``fmi2SetReal``/``fmi2GetReal`` with ctypes
    arrays allocated once (what a master loop should do) instead of fmpy's list wrappers,
    which convert the lists at every call.
    """
    from fmpy import read_model_description
    from fmpy.fmi2 import fmi2Real, fmi2ValueReference

    description = read_model_description(str(fmu))
    refs = {v.name: v.valueReference for v in description.modelVariables}
    slave = _initialised_slave(fmu, description, parameters)
    try:
        in_refs = [refs[n] for n in inputs]
        in_values = list(inputs.values())
        out_refs = [refs[n] for n in outputs]
        clock = [0.0]

        def one_step() -> None:
            slave.setReal(in_refs, in_values)
            slave.doStep(clock[0], step_size)
            slave.getReal(out_refs)
            clock[0] += step_size

        n_in, n_out = len(in_refs), len(out_refs)
        vr_in = (fmi2ValueReference * n_in)(*in_refs)
        value_in = (fmi2Real * n_in)(*in_values)
        vr_out = (fmi2ValueReference * n_out)(*out_refs)
        value_out = (fmi2Real * n_out)()
        component = slave.component

        def one_raw_step() -> None:
            slave.fmi2SetReal(component, vr_in, n_in, value_in)
            slave.fmi2DoStep(component, clock[0], step_size, 1)
            slave.fmi2GetReal(component, vr_out, n_out, value_out)
            clock[0] += step_size

        return time_callable(one_raw_step if raw else one_step, repeats)
    finally:
        slave.terminate()
        slave.freeInstance()


def time_fmu_state(fmu: str | Path, *, step_size: float | None = None, warmup_steps: int = 5,
                   repeats: int = 2000) -> dict[str, float]:
    """CPU time of the rollback calls of ``fmu`` through fmpy's C functions [us].

    The FMU is instantiated with its defaults, initialised, stepped ``warmup_steps`` times
    (``step_size``: default the FMU's DefaultExperiment step, else 1 ms), then timed:
    ``get_free_us`` (``fmi2GetFMUstate`` then ``fmi2FreeFMUstate``), ``set_us``
    (``fmi2SetFMUstate`` of one saved state), ``set_step_us`` (``fmi2SetFMUstate`` then
    ``fmi2DoStep``: one re-pass of an iterative master) and ``step_us = set_step_us -
    set_us``.  Best of 9 blocks of ``repeats`` calls (:func:`time_callable`).
    """
    import ctypes

    from fmpy import read_model_description
    from fmpy.fmi2 import fmi2FMUstate

    description = read_model_description(str(fmu))
    if not description.coSimulation.canGetAndSetFMUstate:
        raise ValueError(f"{fmu}: canGetAndSetFMUstate is false (no state to time)")
    if step_size is None:
        experiment = description.defaultExperiment
        step_size = float(experiment.stepSize) if experiment and experiment.stepSize else 1e-3
    slave = _initialised_slave(fmu, description)
    try:
        for k in range(warmup_steps):
            slave.doStep(k * step_size, step_size)
        time_now = warmup_steps * step_size
        component = slave.component
        functions = slave._functions  # the bare ctypes functions, as orchestrator.unit uses
        get, set_ = functions["fmi2GetFMUstate"], functions["fmi2SetFMUstate"]
        free, do_step = functions["fmi2FreeFMUstate"], functions["fmi2DoStep"]
        byref = ctypes.byref
        saved = fmi2FMUstate()
        get(component, byref(saved))

        def get_free() -> None:
            state = fmi2FMUstate()
            get(component, byref(state))
            free(component, byref(state))

        def set_only() -> None:
            set_(component, saved)

        def set_step() -> None:
            set_(component, saved)
            do_step(component, time_now, step_size, 0)

        result = {"get_free_us": time_callable(get_free, repeats),
                  "set_us": time_callable(set_only, repeats),
                  "set_step_us": time_callable(set_step, repeats)}
        result["step_us"] = result["set_step_us"] - result["set_us"]
        set_(component, saved)
        free(component, byref(saved))
        return result
    finally:
        slave.terminate()
        slave.freeInstance()


_GAIN_CORE = '''\
"""Trivial gain core: u = gain * y."""


class Gain:
    def __init__(self, n_in: int, n_out: int, gain: float) -> None:
        self.gain = gain
        self.n_out = n_out

    def step(self, y, u) -> None:
        g = self.gain
        for i in range(self.n_out):
            u[i] = g * y[i % len(y)]
'''

_GAIN_ADAPTER = '''\
"""Gain adapter on AcsrSlave."""

from ..fmi.slave import AcsrSlave
from .core import Gain

N_IN, N_OUT = {n_in}, {n_out}


class GainAdapter(AcsrSlave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare_real("gain", causality="parameter", start=2.0, unit="1", min=-1e3, max=1e3)
        self.declare_table("y", [(f"y[{{i + 1}}]", "m", 0.0) for i in range(N_IN)],
                           causality="input")
        self.declare_table("u", [(f"u[{{i + 1}}]", "N", 0.0) for i in range(N_OUT)],
                           causality="output", initial="exact")
        self.core = Gain(N_IN, N_OUT, 2.0)

    def setup(self):
        self.core = Gain(N_IN, N_OUT, self.values["gain"])

    def step(self, current_time, step_size):
        self.core.step(self.y, self.u)
'''

_BARE_SLAVE = '''\
"""Gain FMU on bare pythonfmu (no checks, no units)."""

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

N_IN, N_OUT = {n_in}, {n_out}


class {model}(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.gain = 2.0
        self.y = np.zeros(N_IN)
        self.u = np.zeros(N_OUT)
        self.register_variable(Real("gain", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))
        for i in range(N_IN):
            self.register_variable(Real(f"y[{{i + 1}}]", causality=Fmi2Causality.input,
                                        getter=lambda i=i: self.y[i],
                                        setter=lambda v, i=i: self.y.__setitem__(i, v)))
        for i in range(N_OUT):
            self.register_variable(Real(f"u[{{i + 1}}]", causality=Fmi2Causality.output,
                                        getter=lambda i=i: self.u[i]))

    def do_step(self, current_time, step_size):
        g = self.gain
        for i in range(N_OUT):
            self.u[i] = g * self.y[i % N_IN]
        return True
'''


def gain_fmus(folder: Path, n_in: int, n_out: int) -> tuple[Path, Path]:
    """Build the AcsrSlave and bare-pythonfmu gain FMUs into ``folder``."""
    from pythonfmu import FmuBuilder

    source = folder / f"src_{n_in}x{n_out}" / "gain"
    source.mkdir(parents=True)
    (source / "__init__.py").write_text('"""Gain test core."""\n')
    (source / "core.py").write_text(_GAIN_CORE)
    (source / "adapter.py").write_text(_GAIN_ADAPTER.format(n_in=n_in, n_out=n_out))
    acsr = build_fmu(FmuSpec(f"Gain{n_in}x{n_out}", "gain.adapter:GainAdapter",
                             {"gain": source}), folder).path
    bare_model = f"BareGain{n_in}x{n_out}"
    script = folder / f"src_{n_in}x{n_out}" / f"bare_gain_{n_in}x{n_out}.py"
    script.write_text(_BARE_SLAVE.format(n_in=n_in, n_out=n_out, model=bare_model))
    bare = FmuBuilder.build_FMU(script, dest=folder / f"{bare_model}.fmu")
    return acsr, Path(bare)


def trivial_overhead(n_in: int = 1, n_out: int = 3, repeats: int = 5000) -> dict[str, float]:
    """Time the gain FMUs with ``n_in`` inputs and ``n_out`` outputs (see module docstring)."""
    import importlib.util

    import numpy as np

    with tempfile.TemporaryDirectory(prefix="acsr_bench_") as tmp:
        acsr, bare = gain_fmus(Path(tmp), n_in, n_out)
        inputs = {f"y[{i + 1}]": 0.5 + i for i in range(n_in)}
        outputs = [f"u[{i + 1}]" for i in range(n_out)]
        fmu_us = time_fmu_step(acsr, inputs, outputs, repeats=repeats)
        bare_us = time_fmu_step(bare, inputs, outputs, repeats=repeats)
        raw_us = time_fmu_step(acsr, inputs, outputs, repeats=repeats, raw=True)
        bare_raw_us = time_fmu_step(bare, inputs, outputs, repeats=repeats, raw=True)
        spec = importlib.util.spec_from_file_location(
            "acsr_bench_gain_core", Path(tmp) / f"src_{n_in}x{n_out}" / "gain" / "core.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        core = module.Gain(n_in, n_out, 2.0)
        y, u = np.array(list(inputs.values())), np.zeros(n_out)
        core_us = time_callable(lambda: core.step(y, u), repeats)
    return {"n_in": n_in, "n_out": n_out, "fmu_us": fmu_us, "bare_pythonfmu_us": bare_us,
            "core_us": core_us, "overhead_us": fmu_us - core_us,
            "framework_us": fmu_us - bare_us, "raw_fmu_us": raw_us,
            "raw_bare_pythonfmu_us": bare_raw_us, "raw_overhead_us": raw_us - core_us}


def main(argv: Sequence[str] | None = None) -> int:
    """Print the benchmark table (``python -m fmus.fmi.bench``)."""
    parser = argparse.ArgumentParser(prog="python -m fmus.fmi.bench", description=__doc__)
    parser.add_argument("--fmu", help="time this FMU instead of the trivial gain FMUs")
    parser.add_argument("--input", action="append", default=[], metavar="NAME=VALUE")
    parser.add_argument("--output", action="append", default=[], metavar="NAME")
    parser.add_argument("--state", action="store_true",
                        help="with --fmu: time fmi2Get/Set/FreeFMUstate and a re-pass")
    parser.add_argument("--repeats", type=int, default=3000)
    parser.add_argument("--plot", help="also write a bar chart of the step costs (PNG)")
    args = parser.parse_args(argv)
    if args.fmu and args.state:
        r = time_fmu_state(args.fmu, repeats=args.repeats)
        print(f"{args.fmu}: get+free state {r['get_free_us']:.2f} us, set state "
              f"{r['set_us']:.2f} us, set state + doStep {r['set_step_us']:.2f} us "
              f"(doStep {r['step_us']:.2f} us); CPU time, best of 9 blocks")
        return 0
    if args.fmu:
        inputs = {k: float(v) for k, _, v in (s.partition("=") for s in args.input)}
        us = time_fmu_step(args.fmu, inputs, args.output, repeats=args.repeats)
        print(f"{args.fmu}: {us:.1f} us per step ({len(inputs)} inputs, "
              f"{len(args.output)} outputs)")
        return 0
    print("CPU us per step           fmpy list wrappers      |   preallocated ctypes arrays")
    print(f"{'in x out':>9} {'core':>6} {'FMU':>7} {'bare':>7} {'overhead':>9} | "
          f"{'FMU':>7} {'bare':>7} {'overhead':>9}")
    results = []
    for n_in, n_out in ((1, 3), (18, 30), (6, 60)):
        r = trivial_overhead(n_in, n_out, args.repeats)
        results.append(r)
        print(f"{n_in:>4} x {n_out:<3} {r['core_us']:6.2f} {r['fmu_us']:7.1f} "
              f"{r['bare_pythonfmu_us']:7.1f} {r['overhead_us']:9.1f} | {r['raw_fmu_us']:7.1f} "
              f"{r['raw_bare_pythonfmu_us']:7.1f} {r['raw_overhead_us']:9.1f}")
    print(textwrap.fill("FMU: AcsrSlave gain FMU; bare: the same FMU on bare pythonfmu; overhead "
                        "= FMU step minus the core step called directly.", 100))
    if args.plot:
        plot_step_costs(results, Path(args.plot))
        print(f"plot: {args.plot}")
    return 0


def plot_step_costs(results: Sequence[Mapping[str, float]], path: Path) -> None:
    """Bar chart of :func:`trivial_overhead` results, one group per interface size."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    series = [("raw_bare_pythonfmu_us", "bare pythonfmu, preallocated ctypes arrays"),
              ("raw_fmu_us", "AcsrSlave, preallocated ctypes arrays"),
              ("bare_pythonfmu_us", "bare pythonfmu, fmpy list wrappers"),
              ("fmu_us", "AcsrSlave, fmpy list wrappers")]
    x = np.arange(len(results))
    width = 0.8 / len(series)
    fig, ax = plt.subplots(figsize=(8, 4.2))
    for k, (key, label) in enumerate(series):
        ax.bar(x + (k - len(series) / 2 + 0.5) * width,
               [r[key] - r["core_us"] for r in results], width, label=label)
    ax.axhline(15.0, color="k", ls="--", lw=0.8)
    ax.text(x[-1] + 0.45, 15.5, "target: 15 us", ha="right", fontsize=8)
    ax.set_xticks(x, [f"{int(r['n_in'])} in / {int(r['n_out'])} out" for r in results])
    ax.set_ylabel("FMU step minus core step, CPU [us]")
    ax.set_title("Overhead of one set-inputs / doStep / get-outputs round (gain FMU, fmpy)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
