"""Diagnostic: the coupled system's Nb/rev transfer from one actuator to the controller's
sensors, measured in the co-simulation by branching from one snapshot, against the
fuselage alone (the kind of plant the controllers were designed on).

``python -m orchestrator.case.diagnostics out/run/case.ssp [--baseline-revs 74] [--revs 25]``
(the case SSP that ``acsr run`` wrote).  Two continuations from the same converged baseline
snapshot, one unchanged and one with ``amplitude`` sin(Nb Omega t) added to ``act.u<k>``
through the Fuselage's ``exc.*`` parameters; their difference over the last revolution is the
coupled response.  The fuselage alone is the Fuselage FMU run by ``fmpy.simulate_fmu`` with the
case's bound parameters, the hub loads held at the trim values and the same excitation.

``python -m orchestrator.case.diagnostics out/run/case.ssp --loop [--baseline-revs 74]``:
:func:`loop_transfer`, the co-simulation's own Nb/rev transfer from the actuator commands to
the sensors, hub loads and strokes, in the two meanings that matter for a sampled-data
controller (docs/verify_imp.md): ``held`` -- per phasor of the *command samples* ``u_k`` when
the command is held over a step and applied one step late (what a controller coupled
explicitly through the master gives the fuselage), read at the communication points (the
controller's loop transfer ``G_loop``); ``smooth`` -- per phasor of a smooth force (the
Fuselage's own ``exc.*`` source, interpolated linearly within the step, close to the
continuous-time transfer the harmonic balance computes).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from orchestrator.master import Master, MasterOptions
from orchestrator.ssp import load_system

from .controller_record import read_controller_record
from .description import CONTROLLER, FUSELAGE, HUB_LOADS, ROTOR, STATIONS, TRIM_LOADS
from .harmonics import harmonic_phasors


def actuator_transfer(case_ssp: str, actuator: int = 1, amplitude: float = 1000.0,
                      baseline_revs: int = 74, revs: int = 25, steps_per_rev: int = 180,
                      nb: int = 4, omega: float = 44.4) -> dict:
    """Coupled and fuselage-alone Nb/rev response per unit actuator force.

    Returns
    -------
    dict
        ``sensors`` (names), ``coupled`` and ``alone`` (complex phasors per newton:
        m/s^2/N), ``ratio`` (coupled / alone).
    """
    h = 2.0 * math.pi / omega / steps_per_rev
    period = steps_per_rev * h
    system = load_system(case_ssp)
    sensors = list(read_controller_record(system.components[CONTROLLER].fmu_path).sensors)
    names = [f"{FUSELAGE}.{s}" for s in sensors]
    fus = system.components[FUSELAGE]
    bound = {k: v.value for k, v in fus.parameters.items()}
    options = MasterOptions(step=h, algorithm="iterative", accelerator="aitken", rtol=1e-4,
                            explicit=[CONTROLLER], estimate_loop_gain=False)
    try:
        return _measure(case_ssp, system, names, sensors, bound, options, actuator, amplitude,
                        baseline_revs, revs, steps_per_rev, nb, omega, period, h)
    finally:
        system.close()


def _measure(case_ssp, system, names, sensors, bound, options, actuator, amplitude,
             baseline_revs, revs, steps_per_rev, nb, omega, period, h) -> dict:
    fus = system.components[FUSELAGE]
    with Master(case_ssp, options, log=None) as master:
        for _ in range(baseline_revs):
            master.run(master.time + period)
        snapshot = master.snapshot()
        unit = master.units[list(master.system.components).index(FUSELAGE)]

        def vr(name: str) -> int:
            return fus.variable(name).valueReference

        def branch(amp: float) -> np.ndarray:
            master.restore(snapshot)
            unit.fmu.setReal([vr("exc.amplitude"), vr("exc.frequency"), vr("exc.phase")],
                             [amp, nb * omega, 0.0])
            unit.fmu.setInteger([vr("exc.component")], [6 + actuator])
            for _ in range(revs):
                result = master.run(master.time + period)
            cols = [result.names.index(n) for n in names]
            return harmonic_phasors(result.values[:-1][:, cols], nb)

        coupled = (branch(amplitude) - branch(0.0)) / amplitude
        master.free_snapshot(snapshot)
    from fmpy import simulate_fmu

    start = dict(bound)
    for name in TRIM_LOADS:  # hub loads held at the trim values: the airframe at rest
        start[f"hub.{name[5]}{name[7]}"] = bound[name]
    start.update({"exc.amplitude": amplitude, "exc.component": 6 + actuator,
                  "exc.frequency": nb * omega})
    res = simulate_fmu(str(fus.fmu_path), start_values=start, stop_time=40 * period,
                       output_interval=h, output=sensors)
    alone = np.array([harmonic_phasors(np.asarray(res[s])[-steps_per_rev - 1:-1], nb)
                      for s in sensors]) / amplitude
    return {"sensors": sensors, "coupled": coupled, "alone": alone, "ratio": coupled / alone}


#: outputs :func:`loop_transfer` measures besides the controller's sensors
LOOP_OUTPUTS: tuple[str, ...] = (
    *(f"{FUSELAGE}.{s}.a{a}" for s in STATIONS for a in "xyz"),
    *(f"{FUSELAGE}.act.d{i}" for i in range(1, 5)),
    *(f"{ROTOR}.{n}" for n in HUB_LOADS))


def _envelope(t: float, t_start: float, ramp: float) -> float:
    """Smooth start of an excitation: sin^2 from 0 to 1 over ``ramp`` seconds [-]."""
    if ramp <= 0.0 or t - t_start >= ramp:
        return 1.0
    return math.sin(0.5 * math.pi * max(t - t_start, 0.0) / ramp) ** 2


def loop_transfer(case_ssp: str, amplitude: float = 1000.0, baseline_revs: int = 74,
                  ramp_revs: int = 4, revs: int = 16, kinds: tuple[str, ...] = ("held", "smooth"),
                  nb: int = 4, log=None) -> dict:
    """The co-simulation's Nb/rev transfer from the four actuator forces, measured by branching.

    From the baseline after ``baseline_revs`` revolutions (controller disabled), one
    unexcited continuation and, per kind and actuator ``j``, one continuation with a 4/rev
    force of ``amplitude`` [N] on ``act.u<j>``, started smoothly over ``ramp_revs`` and kept
    for ``revs`` more revolutions; the difference of the last revolution's Nb/rev phasors
    (``harmonic_phasors`` of the samples at the communication points) divided by the force
    phasor is the transfer.

    * ``"held"``: the master's connection ``Controller.u[j] -> Fuselage.act.u<j>`` gets the
      staircase ``w_k = u_{k-1}``, ``u_k = A cos(Nb Omega t_k)``: the phasor is that of the
      command samples ``u_k`` (the controller's convention, one step of loop delay).
    * ``"smooth"``: the Fuselage's ``exc.*`` source ``A sin(Nb Omega t)`` (linear within a
      step): the phasor is that of the force itself.

    Parameters
    ----------
    case_ssp : str
        The case SSP that ``acsr run`` wrote (``<out>/case.ssp``).
    amplitude : float
        Force amplitude [N], > 0.
    baseline_revs, ramp_revs, revs : int
        Revolutions of the baseline, of the smooth start and after it.
    kinds : tuple of str
        Any of ``"held"``, ``"smooth"``.
    nb : int
        Number of blades (the forcing is at Nb/rev).
    log : callable, optional
        Progress lines.

    Returns
    -------
    dict
        ``outputs`` (names: the controller's sensors first, then the rest of
        :data:`LOOP_OUTPUTS`),
        ``sensors``, per kind a complex ``(n_outputs, 4)`` array [output unit / N], and
        ``settling`` per kind: the largest change of a transfer between the last two
        revolutions relative to its column's largest entry [-].
    """
    if not amplitude > 0.0:
        raise ValueError(f"amplitude = {amplitude!r} N is outside the valid range (0, inf)")
    bad = [k for k in kinds if k not in ("held", "smooth")]
    if bad or not kinds:
        raise ValueError(f"kinds = {kinds!r}: valid entries 'held', 'smooth'")
    say = log or (lambda *a: None)
    system = load_system(case_ssp)
    try:
        sensors = list(read_controller_record(system.components[CONTROLLER].fmu_path).sensors)
        rotor = system.components[ROTOR]
        omega = float(rotor.parameters["Omega"].value) if "Omega" in rotor.parameters else 44.4
        fus = system.components[FUSELAGE]
        steps = _steps_per_rev(case_ssp)
        h = 2.0 * math.pi / omega / steps
        # the case's coupling (CaseOptions defaults): Aitken, used here before, now diverges
        # within a revolution from the case's start (Rotor Discard at 0.09 s)
        options = MasterOptions(step=h, algorithm="iterative", accelerator="newton",
                                rtol=1e-6, explicit=[CONTROLLER])
        with Master(case_ssp, options, log=None) as master:
            return _measure_loop(master, fus, sensors, amplitude, baseline_revs, ramp_revs,
                                 revs, kinds, nb, omega, steps, h, say)
    finally:
        system.close()


def _steps_per_rev(case_ssp: str) -> int:
    """Communication steps per revolution recorded in the case's ``summary.json`` (if the run
    finished) or the reference 180."""
    import json
    from pathlib import Path

    path = Path(case_ssp).parent / "summary.json"
    if path.is_file():
        return int(json.loads(path.read_text())["case"]["steps_per_rev"])
    return 180


def _measure_loop(master, fus, sensors, amplitude, baseline_revs, ramp_revs, revs, kinds, nb,
                  omega, steps, h, say) -> dict:
    period = steps * h
    w = nb * omega
    outputs = list(dict.fromkeys([f"{FUSELAGE}.{s}" for s in sensors] + list(LOOP_OUTPUTS)))
    master.initialize()
    unit = master.units[list(master.system.components).index(FUSELAGE)]
    rows = [master.in_names.index(f"{FUSELAGE}.act.u{j}") for j in range(1, 5)]
    say(f"baseline: {baseline_revs} revolutions")
    for _ in range(baseline_revs):
        master.run(master.time + period)
    snapshot = master.snapshot()

    def vr(name: str) -> int:
        return fus.variable(name).valueReference

    exc = [vr("exc.amplitude"), vr("exc.frequency"), vr("exc.phase")]

    def branch(kind: str | None, j: int) -> tuple[np.ndarray, np.ndarray, float]:
        master.restore(snapshot)
        unit.fmu.setReal(exc, [0.0, w, 0.0])
        unit.fmu.setInteger([vr("exc.component")], [6 + j])
        master.offset[:] = 0.0
        master.affine = True
        t_start = master.time
        n_total = (ramp_revs + revs) * steps
        rec = np.empty((2 * steps, len(outputs)))
        times = np.empty(2 * steps)
        index = None
        for n in range(n_total):
            t = master.time
            env = _envelope(t, t_start, ramp_revs * period)
            if kind == "held":      # w_k = u_{k-1}, u_k = A cos(w t_k)
                master.offset[rows[j - 1]] = amplitude * env * math.cos(w * (t - h))
            elif kind == "smooth":
                unit.fmu.setReal([exc[0]], [amplitude * env])
            result = master.run(t + h)
            if index is None:
                index = [result.names.index(o) for o in outputs]
            k = n - (n_total - 2 * steps)
            if k >= 0:
                rec[k] = result.values[0, index]
                times[k] = t
        master.offset[:] = 0.0
        phasors = [harmonic_phasors(rec[i * steps:(i + 1) * steps], nb) for i in (0, 1)]
        t0 = [times[0], times[steps]]          # window start times
        if kind == "held":   # command-sample phasor: u_k = Re(U exp(j w (t_k - t0)))
            scale = [amplitude * np.exp(1j * w * t) for t in t0]
        elif kind == "smooth":   # A sin(w t) = Re(-j A exp(j w t))
            scale = [-1j * amplitude * np.exp(1j * w * t) for t in t0]
        else:
            scale = [1.0, 1.0]
        return phasors[0] / scale[0], phasors[1] / scale[1], t0[1]

    try:
        ref_prev, ref_last, _ = branch(None, 1)
        out: dict = {"outputs": outputs, "sensors": sensors, "settling": {}}
        for kind in kinds:
            G = np.zeros((len(outputs), 4), dtype=complex)
            Gp = np.zeros_like(G)
            for j in range(1, 5):
                say(f"{kind}: actuator {j}")
                prev, last, t0 = branch(kind, j)
                # the unexcited continuation, referred to the same window and per newton
                if kind == "held":
                    s_last = amplitude * np.exp(1j * w * t0)
                    s_prev = amplitude * np.exp(1j * w * (t0 - period))
                else:
                    s_last = -1j * amplitude * np.exp(1j * w * t0)
                    s_prev = -1j * amplitude * np.exp(1j * w * (t0 - period))
                G[:, j - 1] = last - ref_last / s_last
                Gp[:, j - 1] = prev - ref_prev / s_prev
            out[kind] = G
            out["settling"][kind] = float(np.max(np.abs(G - Gp) / np.max(np.abs(G), axis=0)))
    finally:
        master.affine = bool(np.any(master.factor != 1.0) or np.any(master.offset != 0.0))
        master.free_snapshot(snapshot)
    return out


def imp_comparison_figure(case_dir: str, controller_fmu: str, out: str, mu: float = 0.3
                          ) -> dict:
    """Figure: the controlled phase of one ``acsr run`` case (``case_dir/summary.json``)
    against the harmonic balance with the IMP's sampled-data condition (compared as samples)
    and with the continuous reading of it (what ``acsr verify`` imposed before), per station
    acceleration [g] and actuator force [N]; writes ``out`` (PNG) and returns the amplitudes.
    """
    import json
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .verify import flatten_phase_block, load_fmu_controller, solve_reference

    summary = json.loads((Path(case_dir) / "summary.json").read_text())
    cosim = flatten_phase_block(summary["controlled"])
    ctrl = load_fmu_controller(controller_fmu)
    ctrl = ctrl.for_step(float(summary["case"]["step_s"]))
    hb = {cond: solve_reference(mu, ctrl, floquet=False, condition=cond).amplitudes["controlled"]
          for cond in ("sampled", "continuous")}
    accel = [k for k in cosim if k.startswith("accel_nbrev_g.")]
    force = [k for k in cosim if k.startswith("actuators.force_N.")]
    fig, axes = plt.subplots(2, 1, figsize=(13, 8), gridspec_kw={"height_ratios": [3, 1]})
    for ax, keys, unit in ((axes[0], accel, "g"), (axes[1], force, "N")):
        x = np.arange(len(keys))
        ax.bar(x - 0.27, [cosim[k] for k in keys], 0.27, label="co-simulation (samples)")
        ax.bar(x, [hb["sampled"][k] for k in keys], 0.27,
               label="harmonic balance, IMP sampled-data condition (as samples)")
        ax.bar(x + 0.27, [hb["continuous"][k] for k in keys], 0.27,
               label="harmonic balance, continuous reading (before)")
        ax.set_xticks(x)
        ax.set_xticklabels([k.split(".", 1)[1] for k in keys], rotation=90, fontsize=7)
        ax.set_ylabel(f"Nb/rev amplitude [{unit}]")
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].set_yscale("log")
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"IMP phase, mu = {mu:g}, step {summary['case']['steps_per_rev']} per "
                      "revolution: co-simulation against harmonic balance")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return {"cosim": cosim, **hb}


def imp_transient_figure(case_dir: str, out: str, rates: dict[str, float] | None = None
                         ) -> dict:
    """Figure: convergence of the controlled phase of one ``acsr run`` case
    (``case_dir/timeseries.csv``): per family, the largest change of the Nb/rev phasors from
    one revolution to the next relative to the family's final amplitude [-], against
    revolutions, with reference decay rates ``rates`` (label -> 1/s); writes ``out`` (PNG) and
    returns the fitted decay rates [1/s] over revolutions 5-35 and 80-200."""
    import csv
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .summary import monitored_channels

    path = Path(case_dir) / "timeseries.csv"
    with path.open() as handle:
        head = next(csv.reader(handle))
    names = [h.split(" [")[0] for h in head]
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    monitored, groups = monitored_channels()
    cols = [names.index(n) for n in monitored]
    ctrl = data[data[:, 1] == 1]
    import json

    summary = json.loads((Path(case_dir) / "summary.json").read_text())
    n = int(summary["case"]["steps_per_rev"])
    t_rev = float(summary["case"]["step_s"]) * n
    revs = len(ctrl) // n
    P = np.array([harmonic_phasors(ctrl[i * n:(i + 1) * n][:, cols], 4) for i in range(revs)])
    groups = np.array(groups)
    fig, ax = plt.subplots(figsize=(9, 5))
    fitted = {}
    for g, label in enumerate(("station accelerations", "hub forces", "hub moments",
                               "actuator forces")):
        p = P[:, groups == g]
        d = np.abs(np.diff(p, axis=0)).max(axis=1) / np.abs(p[-1]).max()
        ax.semilogy(np.arange(1, revs), d, label=label)
        fit = {}
        for a, b in ((5, 35), (80, 200)):
            if b < revs - 1:
                fit[f"{a}-{b}"] = float(-np.polyfit(np.arange(a, b) * t_rev, np.log(d[a:b]),
                                                    1)[0])
        fitted[label] = fit
    for k, (label, rate) in enumerate((rates or {}).items()):
        r = np.arange(0, revs)
        ax.semilogy(r, 0.5 * np.exp(-rate * r * t_rev), "k" + ("--" if k == 0 else ":"),
                    lw=1, label=f"{label}: exp(-{rate:g} t)")
    ax.set_xlabel("revolutions after the controller is engaged")
    ax.set_ylabel("largest change of a Nb/rev phasor per revolution / final amplitude [-]")
    ax.set_ylim(1e-9, 2.0)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("IMP phase of the co-simulation: convergence to the periodic steady state")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return fitted


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m orchestrator.case.diagnostics",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("case_ssp", nargs="?", help="the case SSP of `acsr run`")
    parser.add_argument("--imp-figure", metavar="CASE_DIR",
                        help="imp_comparison_figure of this `acsr run` folder (with "
                        "--controller, --figure-out)")
    parser.add_argument("--transient-figure", metavar="CASE_DIR",
                        help="imp_transient_figure of this `acsr run` folder (--figure-out)")
    parser.add_argument("--controller", default="dist/ImpController.fmu")
    parser.add_argument("--figure-out", default="verify_imp.png")
    parser.add_argument("--actuator", type=int, default=1)
    parser.add_argument("--baseline-revs", type=int, default=74)
    parser.add_argument("--revs", type=int, default=25)
    parser.add_argument("--loop", action="store_true",
                        help="loop_transfer: held (command-sample) and smooth transfers of all "
                        "four actuators, written to --save (npz)")
    parser.add_argument("--save", default="loop_transfer.npz")
    parser.add_argument("--ramp-revs", type=int, default=3,
                        help="--loop: revolutions of the smooth start (default 3)")
    parser.add_argument("--loop-revs", type=int, default=12,
                        help="--loop: revolutions after the start (default 12)")
    args = parser.parse_args(argv)
    if args.imp_figure:
        imp_comparison_figure(args.imp_figure, args.controller, args.figure_out)
        print(f"wrote {args.figure_out}")
        return 0
    if args.transient_figure:
        # Floquet decay rates at mu = 0.3 (docs/verify_imp.md): IMP-loop modes, suspension
        fitted = imp_transient_figure(args.transient_figure, args.figure_out,
                                      {"IMP-loop Floquet mode": 1.18,
                                       "suspension mode (least damped)": 0.184})
        print(f"fitted decay rates [1/s]: {fitted}; wrote {args.figure_out}")
        return 0
    if args.case_ssp is None:
        parser.error("case_ssp is required unless --imp-figure or --transient-figure is given")
    if args.loop:
        res = loop_transfer(args.case_ssp, baseline_revs=args.baseline_revs,
                            ramp_revs=args.ramp_revs, revs=args.loop_revs, log=print)
        np.savez(args.save, outputs=np.array(res["outputs"]), sensors=np.array(res["sensors"]),
                 **{k: res[k] for k in ("held", "smooth") if k in res},
                 settling=np.array([res["settling"].get(k, np.nan) for k in ("held", "smooth")]))
        print(f"settling (last two revolutions): {res['settling']}; wrote {args.save}")
        return 0
    out = actuator_transfer(args.case_ssp, args.actuator, baseline_revs=args.baseline_revs,
                            revs=args.revs)
    print(f"{'sensor':<14}{'coupled [g/kN]':>16}{'alone [g/kN]':>14}{'|ratio|':>9}"
          f"{'phase [deg]':>12}")
    for name, c, a, r in zip(out["sensors"], out["coupled"], out["alone"], out["ratio"],
                             strict=True):
        print(f"{name:<14}{abs(c) * 1e3 / 9.80665:16.4f}{abs(a) * 1e3 / 9.80665:14.4f}"
              f"{abs(r):9.3f}{math.degrees(np.angle(r)):12.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
