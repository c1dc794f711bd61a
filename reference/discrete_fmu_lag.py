"""Lag-mode decay measured in the FMU co-simulation (issue 7, lag acceptance item).

``python -m reference.discrete_fmu_lag dist/acsr_bo105.ssp [--revs 16]``

The master runs the helicopter SSP as the case does (iterative coupling, Aitken, rtol 1e-4,
the controller held explicit and disengaged) for ``settle`` revolutions and takes a snapshot of
every FMU; two continuations follow from it: one unchanged and one with a side force
``A sin(2 pi f_r t)`` at the regressive lag frequency ``f_r`` added to the Fuselage's
``hub.Fy`` input through its ``exc.*`` parameters for ``pulse`` revolutions (then switched
off).  Their difference is the response to the perturbation; the blade-1 tip lag
``Rotor.tip.v`` (rotating frame: the regressive mode at ``1 - f_r/f_Omega`` per rev, but one
blade also carries the other lag modes within 0.6 Hz of it) and the hub side force
``Rotor.hub.Fy`` (non-rotating: ``f_r``; fitted with the progressive lag mode at 1.81/rev
and a quadratic trend for the slow suspension drift the side-force pulse leaves) are fitted
for the decay rate (:func:`.discrete_cosim.fit_decay_rate`) after ``skip`` revolutions from
the end of the pulse.
The master and the FMUs are used unchanged (only their public API); the FMUs know nothing of
this measurement.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from .discrete_cosim import fit_decay_rate

__all__ = ["fmu_lag_decay", "main"]


def fmu_lag_decay(system_path: str | Path, frequency_hz: float = 1.933, amplitude: float = 500.0,
                  settle: int = 2, pulse: int = 2, revs: int = 20, skip: float = 2.0,
                  steps_per_rev: int = 180) -> dict:
    """Decay of a regressive-lag perturbation in the FMU co-simulation.

    Parameters
    ----------
    system_path : path
        The helicopter SSP (``acsr build``'s ``acsr_bo105.ssp``).
    frequency_hz : float
        Excitation frequency [Hz] (the Floquet regressive lag frequency, non-rotating).
    amplitude : float
        Side-force amplitude [N].
    settle, pulse, revs : int
        Revolutions before the snapshot, of excitation, and observed after it.
    skip : float
        Revolutions after the pulse left out of the fit (faster modes).

    Returns
    -------
    dict
        ``decay_rate_tip_v_per_s``, ``frequency_tip_v_hz``, ``decay_rate_hub_Fy_per_s``,
        ``frequency_hub_Fy_hz``, ``time`` [s], ``tip_v`` [m], ``hub_Fy`` [N],
        ``iterations_per_step``.
    """
    from orchestrator.master import Master, MasterOptions

    path = Path(system_path)
    if not path.is_file():
        raise ValueError(f"system file '{path}' does not exist (run `acsr build` first)")
    if not (isinstance(revs, int) and 6 <= revs <= 200):
        raise ValueError(f"revs = {revs!r} is outside the valid range 6..200")
    omega = 44.4
    period = 2 * math.pi / omega
    h = period / steps_per_rev
    options = MasterOptions(step=h, algorithm="iterative", accelerator="aitken", rtol=1e-4,
                            explicit=["Controller"], estimate_loop_gain=False)
    names = ("Rotor.tip.v", "Rotor.hub.Fy")
    with Master(str(path), options, log=None) as master:
        fus_comp = master.system.components["Fuselage"]
        master.initialize()
        unit = master.units[list(master.system.components).index("Fuselage")]

        def vr(name: str) -> int:
            return fus_comp.variable(name).valueReference

        for _ in range(settle):
            master.run(master.time + period)
        snapshot = master.snapshot()
        t0 = master.time

        def branch(amp: float) -> tuple[np.ndarray, np.ndarray, float]:
            master.restore(snapshot)
            unit.fmu.setInteger([vr("exc.component")], [2])
            unit.fmu.setReal([vr("exc.amplitude"), vr("exc.frequency"), vr("exc.phase")],
                             [amp, 2 * math.pi * frequency_hz, -2 * math.pi * frequency_hz * t0])
            res = master.run(master.time + pulse * period)
            iters = res.stats.iterations if hasattr(res.stats, "iterations") else 0
            unit.fmu.setReal([vr("exc.amplitude")], [0.0])
            res = master.run(master.time + revs * period)
            cols = [res.names.index(n) for n in names]
            return res.time[:-1] - res.time[0], res.values[:-1][:, cols], float(iters)

        t, on, iters = branch(amplitude)
        _, off, _ = branch(0.0)
        master.free_snapshot(snapshot)
    diff = on - off
    k = int(round(skip * steps_per_rev))
    f_rot = omega / (2 * math.pi) - frequency_hz
    sig_v, f_v = fit_decay_rate(t[k:], diff[k:, 0], f_rot)
    sig_f, f_f = fit_decay_rate(t[k:], diff[k:, 1], frequency_hz, 1.81 * omega / (2 * math.pi),
                                trend=2)
    return {"decay_rate_tip_v_per_s": sig_v, "frequency_tip_v_hz": f_v,
            "decay_rate_hub_Fy_per_s": sig_f, "frequency_hub_Fy_hz": f_f, "time": t,
            "tip_v": diff[:, 0], "hub_Fy": diff[:, 1], "iterations_per_step": iters}


def main(argv: list[str] | None = None) -> int:
    """Print the fitted decay rates (and write ``fmu_lag_decay.npz`` with ``--out``)."""
    parser = argparse.ArgumentParser(prog="python -m reference.discrete_fmu_lag")
    parser.add_argument("system", help="helicopter SSP (acsr build's acsr_bo105.ssp)")
    parser.add_argument("--revs", type=int, default=20)
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    res = fmu_lag_decay(args.system, revs=args.revs)
    print(f"tip.v  : decay {res['decay_rate_tip_v_per_s']:.4f} 1/s at "
          f"{res['frequency_tip_v_hz']:.4f} Hz (rotating frame)")
    print(f"hub.Fy : decay {res['decay_rate_hub_Fy_per_s']:.4f} 1/s at "
          f"{res['frequency_hub_Fy_hz']:.4f} Hz")
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        np.savez(out / "fmu_lag_decay.npz", time=res["time"], tip_v=res["tip_v"],
                 hub_Fy=res["hub_Fy"])
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
