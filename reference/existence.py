"""Existence of the fixed-trim controlled steady state over mu (docs/reference_hb.md).

``python -m reference.existence [--mu 0.3:0.4:0.01] [--controller ImpController.fmu]
[--floquet]`` solves, per advance ratio, the fixed-trim baseline and the fixed-trim IMP steady
state (the co-simulation's set-up, ``acsr verify``'s harmonic balance) and prints whether it
exists (direct solve, or the static-compliance continuation of :mod:`.continuation`), the fold's
static-compliance scale where it does not, the static hub roll/pitch, the largest actuator
force and the solve times; with ``--floquet`` the slowest Floquet decay rate with the
controller in the loop (it tends to zero at the fold).  The control is the nine cabin
accelerations with the fuselage model's design transfer, or, with ``--controller``, the
controller FMU's own stored design under its sampled-data condition (``acsr verify``'s
``imp_control_spec``; this option imports ``orchestrator.case.verify``).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from .case import build_case
from .continuation import SteadyStateFoldError
from .coupled_hb import ControlSpec, CoupledOptions, solve_coupled

__all__ = ["CABIN_SENSORS", "existence_row", "main"]

#: the nine regulated cabin accelerations of the default IMP
CABIN_SENSORS = tuple(f"{s}.a{a}" for s in ("pilot", "midcabin", "rearcabin") for a in "xyz")


def _fmu_spec(path: str, case):
    from orchestrator.case.verify import case_control_spec, load_fmu_controller

    ctrl = load_fmu_controller(path)
    return case_control_spec(case, ctrl)[0], ctrl


def existence_row(mu: float, controller: str | None = None, floquet: bool = False) -> dict:
    """One advance ratio: status (``"converged"``, ``"fold"`` or ``"baseline fold"``), the fold
    scale, the static hub roll / pitch [deg], the largest actuator force [N], the slowest
    Floquet decay [1/s] (``floquet`` and a ``controller`` only), times [s]."""
    t0 = time.perf_counter()
    case = build_case(mu)
    if controller:
        spec, ctrl = _fmu_spec(controller, case)
    else:
        spec, ctrl = ControlSpec("sensors", CABIN_SENSORS), None
    opt = CoupledOptions(trim="fixed")
    t1 = time.perf_counter()
    row = {"mu": mu, "t_case": t1 - t0, "fold_scale": float("nan"), "steps": 0,
           "rx_deg": float("nan"), "ry_deg": float("nan"), "max_force_N": float("nan"),
           "decay": float("nan"), "t_ctrl": float("nan")}
    try:
        base = solve_coupled(case=case, options=opt)
    except SteadyStateFoldError as exc:
        row.update(status="baseline fold", fold_scale=exc.fold_scale,
                   t_base=time.perf_counter() - t1)
        return row
    t2 = time.perf_counter()
    row["t_base"] = t2 - t1
    try:
        sol = solve_coupled(case=case, options=opt, control=spec, initial=base)
    except SteadyStateFoldError as exc:
        row.update(status="fold", fold_scale=exc.fold_scale, t_ctrl=time.perf_counter() - t2)
        return row
    row.update(status="converged", t_ctrl=time.perf_counter() - t2,
               steps=sol.continuation_steps,
               rx_deg=float(np.degrees(sol.output_mean[sol.output_names.index("hub.rx")])),
               ry_deg=float(np.degrees(sol.output_mean[sol.output_names.index("hub.ry")])),
               max_force_N=float(np.abs(sol.actuator_phasors).max()))
    if floquet and ctrl is not None:
        from .floquet import floquet_analysis

        fl = floquet_analysis(case, sol, controller=ctrl)
        row["decay"] = min(m.decay_rate_per_s for m in fl.modes)
    return row


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point (module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--mu", default="0.3:0.4:0.01", help="START:STOP:STEP or a comma list")
    ap.add_argument("--controller", default=None, help="ImpController.fmu (acsr build)")
    ap.add_argument("--floquet", action="store_true",
                    help="slowest Floquet decay with the controller (needs --controller)")
    a = ap.parse_args(argv)
    try:
        if ":" in a.mu:
            lo, hi, st = (float(v) for v in a.mu.split(":"))
            if not st > 0 or hi < lo:
                raise ValueError
            mus = np.round(np.arange(lo, hi + 0.5 * st, st), 6)
        else:
            mus = np.array([float(v) for v in a.mu.split(",")])
        if not np.all((mus >= 0.05) & (mus <= 0.45)):
            raise ValueError
    except ValueError:
        ap.error(f"--mu {a.mu!r}: valid START:STOP:STEP (STEP > 0, STOP >= START) or a "
                 "comma list of numbers in [0.05, 0.45]")
    if a.floquet and not a.controller:
        ap.error("--floquet needs --controller (the controller closes the Floquet loop)")
    print(f"OPENBLAS_NUM_THREADS = {os.environ.get('OPENBLAS_NUM_THREADS')}")
    print("\n| mu | fixed-trim IMP | fold scale s | continuation steps | static hub roll / pitch"
          " deg | max force N | slowest decay 1/s | case s | baseline s | IMP solve s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for mu in mus:
        r = existence_row(float(mu), a.controller, a.floquet)
        print(f"| {r['mu']:.3f} | {r['status']} | {r['fold_scale']:.4f} | {r['steps']} | "
              f"{r['rx_deg']:.3f} / {r['ry_deg']:.3f} | {r['max_force_N']:.0f} | "
              f"{r['decay']:.4f} | {r['t_case']:.2f} | {r['t_base']:.2f} | {r['t_ctrl']:.2f} |",
              flush=True)


if __name__ == "__main__":
    main()
