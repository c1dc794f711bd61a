"""Rotor benchmark: wall time of one trim and of one revolution of time-domain response.

Run by ``acsr bench rotor`` (or ``python -m fmus.rotor.benchmark``).  Single-threaded: every
figure is the wall time on one core, best of ``--repeat`` runs after a warm-up (which also
triggers the numba compilation or loads it from the cache), with the CPU time of the calling
thread beside it.  The trims are timed after all time responses (their LAPACK calls leave
spinning OpenBLAS threads behind).  Times on a shared machine vary; the best-of figure is the
least disturbed one.
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys
import time

import numpy as np

from . import kernels
from .blade_model import BladeModel, FlightCondition
from .parameters import RotorParameters
from .time_domain import RotorSimulator

__all__ = ["main", "time_revolution"]


def _best(fn, repeat: int) -> tuple[float, float]:
    """Best wall time and best CPU time (of the calling thread) over ``repeat`` runs [s].

    Thread, not process, CPU time: after a LAPACK call (the trim) the idle OpenBLAS worker
    threads spin for a while, and their CPU time would be counted in the process time of the
    next (single-threaded) measurement (measured: the Nb = 5 one-call figure printed 8.0 ms of
    process CPU right after the Nb = 4 trim, 4.6 ms otherwise).
    """
    best = math.inf
    best_cpu = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        c0 = time.thread_time()
        fn()
        best_cpu = min(best_cpu, time.thread_time() - c0)
        best = min(best, time.perf_counter() - t0)
    return best, best_cpu


def time_revolution(params: RotorParameters, use_numba: bool, per_step_calls: bool,
                    repeat: int = 5, hub_varies: bool = False,
                    modes=None, ramp: bool = False,
                    reuse: bool = True) -> tuple[float, float]:
    """Best wall and CPU time [s] of one revolution of time response at the default 2 deg step.

    Parameters
    ----------
    params : RotorParameters
    use_numba : bool
        Compiled kernel (True) or numpy fallback (False).
    per_step_calls : bool
        True: 180 calls of ``step(dt)`` with ``dt`` = 2 deg of azimuth, a hub-kinematics vector
        each (as a co-simulation master drives it); False: one ``step`` call of one revolution.
    repeat : int
        Number of timed repetitions [-].
    hub_varies : bool
        Only with ``per_step_calls``: a new hub-kinematics vector every call (a vertical hub
        acceleration of 0.1 m/s^2 at Nb/rev, precomputed), as in a coupled co-simulation, where
        the first RK4 stage cannot reuse the previous call's end evaluation; False: the same
        vector every call (hub motion held, as in a standalone run).
    modes : optional
        Rotating modes of ``params`` (``BladeModel.modes``) to reuse; None: computed here.
    ramp : bool
        Only with ``per_step_calls``: ``step(dt, hub, ramp=True)``, the hub kinematics linear
        over each call from the previous call's (docs/fmu_rotor.md "Input interpolation").
    reuse : bool
        False: the compiled first-stage reuse is switched off before every call, as after a
        rollback (``restore_state_vector``) of an iterative master; True: as it comes.
    """
    model = BladeModel(params, use_numba=use_numba, modes=modes)
    flight = FlightCondition(mu=0.3, inflow=0.04, theta0=math.radians(9.0),
                             theta1c=math.radians(1.0), theta1s=math.radians(-5.0))
    nb, n = params.Nb, model.n_dof
    sim = RotorSimulator(model, flight, 0.0, np.zeros((nb, n)), np.zeros((nb, n)))
    steps = 180
    dt = 2.0 * math.pi / params.Omega / steps
    hub = np.zeros(18)
    hub[14] = 0.1
    hubs = np.zeros((steps, 18))
    hubs[:, 14] = 0.1 * np.cos(nb * 2.0 * np.pi * np.arange(steps) / steps)
    hub_list = list(hubs) if hub_varies else [hub] * steps
    sim.step(dt, hub)  # warm-up / compile

    def one_rev() -> None:
        if per_step_calls and not reuse:
            for h in hub_list:
                sim._reuse_k1 = False  # what restore_state_vector does
                sim.step(dt, h, ramp)
        elif per_step_calls:
            for h in hub_list:
                sim.step(dt, h, ramp)
        else:
            sim.step(steps * dt, hub)

    return _best(one_rev, repeat)


def _print_ramp_rows(params: RotorParameters, modes, repeat: int) -> None:
    """Step cost of the input ramp beside the hold: 180 calls of 2 deg, new hub each, numba.

    Hold and ramp are timed alternately, ``repeat`` rounds of each (best of); with the reuse
    as it comes (the ramp's first stage always reuses the previous end evaluation, the
    hold's never with a new hub) and with the reuse off (every call after a rollback).
    """
    for reuse in (True, False):
        best = {False: (math.inf, math.inf), True: (math.inf, math.inf)}
        for _ in range(max(1, repeat)):
            for ramp in (False, True):
                t, cpu = time_revolution(params, True, True, repeat=1, hub_varies=True,
                                         modes=modes, ramp=ramp, reuse=reuse)
                best[ramp] = (min(best[ramp][0], t), min(best[ramp][1], cpu))
        label = "reuse as it comes" if reuse else "reuse off (rollback)"
        per_step = {k: (v[0] / 180 * 1e6, v[1] / 180 * 1e6) for k, v in best.items()}
        extra = per_step[True][1] / per_step[False][1] - 1.0
        print(f"  step cost, numba, new hub each, {label:20s}: hold {per_step[False][0]:6.1f} us "
              f"wall ({per_step[False][1]:6.1f} us CPU), ramp {per_step[True][0]:6.1f} us wall "
              f"({per_step[True][1]:6.1f} us CPU): ramp {extra * 100:+5.1f} % CPU per step "
              "(target: < +10 %)")


def main(argv: list[str] | None = None) -> int:
    """Print the rotor benchmark figures; returns 0."""
    ap = argparse.ArgumentParser(prog="acsr bench rotor", description=__doc__)
    ap.add_argument("--blades", type=int, nargs="*", default=[4, 5], help="blade counts")
    ap.add_argument("--repeat", type=int, default=5, help="timed repetitions (best of)")
    ap.add_argument("--no-trim", action="store_true", help="skip the trim timing")
    ap.add_argument("--no-numpy", action="store_true", help="skip the numpy-fallback timing")
    ap.add_argument("--no-ramp", action="store_true",
                    help="skip the input-ramp (hold versus ramp) step-cost rows")
    args = ap.parse_args(argv or [])
    rev_s = {nb: 2.0 * math.pi / RotorParameters(Nb=nb).Omega for nb in args.blades}
    print(f"numba kernel available: {kernels.HAVE_NUMBA}")
    for nb in args.blades:
        p = RotorParameters(Nb=nb)
        real = rev_s[nb]
        print(f"Nb = {nb}: one revolution lasts {real * 1e3:.1f} ms of simulated time "
              f"(target: at most 7 ms of wall time per revolution)")
        modes = BladeModel(p).modes
        variants = ([(True, False, False), (True, True, False), (True, True, True)]
                    if kernels.HAVE_NUMBA else [])
        if not args.no_numpy:
            variants += [(False, False, False), (False, True, True)]
        for use_numba, per_step, varies in variants:
            t, cpu = time_revolution(p, use_numba, per_step,
                                     repeat=args.repeat if use_numba else max(1, args.repeat // 3),
                                     hub_varies=varies, modes=modes)
            kind = "numba" if use_numba else "numpy fallback"
            calls = ("one step() call" if not per_step
                     else "180 step() calls, new hub each" if varies
                     else "180 step() calls, same hub")
            print(f"  time response, RK4 at 2 deg, {kind:14s}, {calls:30s}: "
                  f"{t * 1e3:8.2f} ms/rev wall ({real / t:6.1f} x real time), "
                  f"{cpu * 1e3:8.2f} ms CPU")
        if kernels.HAVE_NUMBA and not args.no_ramp:
            _print_ramp_rows(p, modes, args.repeat)
    # the trims last: their LAPACK calls leave spinning OpenBLAS threads that would disturb the
    # single-threaded time-response figures (wall time on a 2-core machine)
    if not args.no_trim:
        try:
            trim = importlib.import_module(f"{__package__}.trim")
        except ImportError:
            trim = None
        for nb in args.blades:
            p = RotorParameters(Nb=nb)
            if trim is None or not hasattr(trim, "trim_rotor"):
                print("  trim: fmus.rotor.trim.trim_rotor not available")
                break
            model = BladeModel(p)
            trim.trim_rotor(p, model)  # warm-up
            t, cpu = _best(lambda p=p, model=model, tr=trim: tr.trim_rotor(p, model),
                           max(1, args.repeat // 2))
            print(f"Nb = {nb}: propulsive trim (mu = {p.mu}), trim_rotor: {t:8.3f} s wall, "
                  f"{cpu:8.3f} s CPU of the main thread (BLAS threads not counted)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main(sys.argv[1:]))
