"""``acsr stability``: discrete co-simulation exponents against Floquet, table, CSV and plot.

:func:`run_stability` builds the case (:func:`.discrete_cosim.build_discrete_case`), finds the
discrete periodic orbit and its multipliers (:func:`.discrete_cosim.discrete_stability`), the
continuous Floquet analysis of the same case (:func:`.discrete_cosim.continuous_floquet`),
pairs them (:func:`.discrete_cosim.compare_with_floquet`), prints the table and writes
``stability.csv`` and ``stability.png`` (multipliers over ``2 pi / Nb`` in the complex plane
with the unit circle).
"""

from __future__ import annotations

import csv
import math
import time
from pathlib import Path

import numpy as np

from .discrete_cosim import (
    ALGORITHMS,
    SPLITS,
    DiscreteInputError,
    build_discrete_case,
    check_step_deg,
    compare_with_floquet,
    continuous_floquet,
    discrete_stability,
)

__all__ = ["CSV_COLUMNS", "format_table", "plot_multipliers", "run_stability", "write_csv"]

CSV_COLUMNS = ("source", "frequency_per_rev", "frequency_hz", "decay_rate_per_s",
               "multiplier_abs", "multiplier_arg_deg", "label", "blade_dof", "blade_phase",
               "blade_fraction", "hub_dof", "connector_share", "floquet_frequency_per_rev",
               "floquet_decay_rate_per_s")


def _pairing(discrete, floquet, max_decay: float) -> dict[int, object]:
    """Index of each discrete mode -> its Floquet mode: one to one, nearest in (decay rate,
    frequency), accepted only within 0.03/rev and 30 % + 1 1/s of the Floquet decay rate."""
    pairs: dict[int, object] = {}
    for fm in sorted(floquet.modes, key=lambda m: m.decay_rate_per_s):
        if fm.decay_rate_per_s > max_decay:
            continue
        best, dist = None, math.inf
        for i, dm in enumerate(discrete.modes):
            if i in pairs:
                continue
            d_f = abs(dm.frequency_per_rev - fm.frequency_per_rev)
            d_s = abs(dm.decay_rate_per_s - fm.decay_rate_per_s)
            if d_f > 0.03 or d_s > 0.3 * fm.decay_rate_per_s + 1.0:
                continue
            d = d_f / 0.03 + d_s / (0.3 * fm.decay_rate_per_s + 1.0)
            if d < dist:
                best, dist = i, d
        if best is not None:
            pairs[best] = fm
    return pairs


def run_stability(mu: float = 0.3, split: str = "rigid", algorithm: str = "jacobi",
                  step_deg: float = 2.0, controller=None, out: str | Path | None = None,
                  max_decay_per_s: float = 20.0, table_max_decay_per_s: float = 5.0,
                  plots: bool = True, echo=print, newton_iterations: int = 30,
                  input_interpolation: str = "hold") -> dict:
    """Discrete exponents vs Floquet for one configuration; print, write CSV and PNG.

    Parameters
    ----------
    mu : float
        Advance ratio [-], 0.05..0.45.
    split : {"rigid", "instantaneous"}
    algorithm : {"jacobi", "gauss-seidel", "iterative"}
    step_deg : float
        Communication step [deg of azimuth].
    controller : Controller, optional
        Controller core in the loop (one step delayed), e.g. the IMP of ``acsr build``.
    out : path, optional
        Folder for ``stability.csv`` and ``stability.png``.
    max_decay_per_s : float
        CSV: modes with decay rates below this [1/s] (plus every unstable mode).
    table_max_decay_per_s : float
        Terminal table: the same with this limit [1/s].
    newton_iterations : int
        ``"iterative"``: interface corrections per step at most (1: one Newton correction).
    input_interpolation : {"hold", "ramp"}
        ``"iterative"``: inputs held over the step or ramped to the step-end value
        (:class:`reference.discrete_cosim.DiscreteCosim`).
    """
    if split not in SPLITS:
        raise DiscreteInputError(f"split = {split!r} is not one of {', '.join(SPLITS)}")
    if algorithm not in ALGORITHMS:
        raise DiscreteInputError(f"algorithm = {algorithm!r} is not one of "
                                 f"{', '.join(ALGORITHMS)}")
    check_step_deg(step_deg)
    t0 = time.perf_counter()
    case = build_discrete_case(mu, split)
    t_case = time.perf_counter() - t0
    t0 = time.perf_counter()
    ctrl_cont = None
    if controller is not None:
        ctrl_cont = controller.for_step(math.radians(float(step_deg)) / float(case.params.Omega))
    floquet, _ = continuous_floquet(case, ctrl_cont)
    t_floquet = time.perf_counter() - t0
    t0 = time.perf_counter()
    disc = discrete_stability(case, algorithm, step_deg, controller,
                              newton_iterations=newton_iterations,
                              input_interpolation=input_interpolation)
    t_disc = time.perf_counter() - t0
    pairs = _pairing(disc, floquet, max_decay_per_s)
    rows = []
    for i, dm in enumerate(disc.modes):
        fm = pairs.get(i)
        if dm.decay_rate_per_s > max_decay_per_s and fm is None:
            continue
        rows.append({
            "source": "discrete", "frequency_per_rev": dm.frequency_per_rev,
            "frequency_hz": dm.frequency_hz, "decay_rate_per_s": dm.decay_rate_per_s,
            "multiplier_abs": abs(dm.multiplier),
            "multiplier_arg_deg": math.degrees(np.angle(dm.multiplier)),
            "label": dm.label, "blade_dof": dm.blade_dof, "blade_phase": dm.blade_phase,
            "blade_fraction": dm.blade_fraction, "hub_dof": dm.hub_dof,
            "connector_share": dm.connector_share,
            "floquet_frequency_per_rev": fm.frequency_per_rev if fm else float("nan"),
            "floquet_decay_rate_per_s": fm.decay_rate_per_s if fm else float("nan")})
    for fm in floquet.modes:
        if fm.decay_rate_per_s > max_decay_per_s:
            continue
        lam = complex(np.exp(fm.exponent * floquet.period))
        rows.append({
            "source": "floquet", "frequency_per_rev": fm.frequency_per_rev,
            "frequency_hz": fm.frequency_hz, "decay_rate_per_s": fm.decay_rate_per_s,
            "multiplier_abs": abs(lam), "multiplier_arg_deg": math.degrees(np.angle(lam)),
            "label": fm.label, "blade_dof": fm.blade_dof, "blade_phase": fm.blade_phase,
            "blade_fraction": fm.blade_fraction, "hub_dof": "", "connector_share": 0.0,
            "floquet_frequency_per_rev": fm.frequency_per_rev,
            "floquet_decay_rate_per_s": fm.decay_rate_per_s})
    result = {"mu": float(mu), "split": split, "algorithm": algorithm,
              "input_interpolation": input_interpolation,
              "step_deg": float(step_deg),
              "controller": "none" if controller is None else type(controller).__name__,
              "rows": rows, "discrete": disc, "floquet": floquet,
              "pairs": compare_with_floquet(disc, floquet, max_decay_per_s),
              "seconds": {"case": t_case, "floquet": t_floquet, "discrete": t_disc},
              "files": {}}
    echo(format_table(result, table_max_decay_per_s))
    if out is not None:
        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        result["files"]["csv"] = str(write_csv(rows, folder / "stability.csv"))
        if plots:
            result["files"]["png"] = str(plot_multipliers(disc, floquet,
                                                          folder / "stability.png"))
        for path in result["files"].values():
            echo(f"wrote {path}")
    return result


def format_table(result: dict, max_decay_per_s: float = 5.0) -> str:
    """The terminal table: every discrete mode below the decay limit [1/s] or unstable, with
    its Floquet partner."""
    disc = result["discrete"]
    lines = [f"discrete co-simulation map vs Floquet: mu = {result['mu']:g}, split "
             f"{result['split']}, {result['algorithm']}"
             f"{' (inputs ramped)' if result.get('input_interpolation') == 'ramp' else ''}, "
             f"h = {result['step_deg']:g} deg, "
             f"controller {result['controller']}",
             f"unstable multipliers: {len(disc.unstable)} (largest |lambda| over 2 pi/Nb = "
             f"{max(abs(m.multiplier) for m in disc.modes):.4f}); Newton "
             f"{disc.newton_iterations} iterations; "
             f"{result['seconds']['discrete']:.1f} s discrete, "
             f"{result['seconds']['floquet']:.1f} s Floquet",
             "",
             "| f [1/rev] | f [Hz] | decay [1/s] | Floquet decay [1/s] (f [1/rev]) | mode "
             "| blade share | hub DOF | connector share |",
             "|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        if r["source"] != "discrete" or r["decay_rate_per_s"] > max_decay_per_s:
            continue
        fl = ("–" if math.isnan(r["floquet_decay_rate_per_s"]) else
              f"{r['floquet_decay_rate_per_s']:.3f} ({r['floquet_frequency_per_rev']:.4f})")
        mode = (f"{r['blade_dof']} m={r['blade_phase']}" if r["label"] != "fuselage"
                else f"fuselage ({r['blade_dof']} m={r['blade_phase']})")
        flag = " **unstable**" if r["multiplier_abs"] > 1.0 else ""
        lines.append(f"| {r['frequency_per_rev']:.4f} | {r['frequency_hz']:.3f} | "
                     f"{r['decay_rate_per_s']:.3f}{flag} | {fl} | {mode} | "
                     f"{r['blade_fraction']:.2f} | {r['hub_dof']} | "
                     f"{r['connector_share']:.2f} |")
    return "\n".join(lines)


def write_csv(rows: list[dict], path: str | Path) -> Path:
    """Rows to CSV with :data:`CSV_COLUMNS` (written under a temporary name, renamed)."""
    path = Path(path)
    tmp = path.with_suffix(".csv.tmp")
    with tmp.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=CSV_COLUMNS)
        writer.writeheader()
        for r in rows:
            writer.writerow({k: r[k] for k in CSV_COLUMNS})
    tmp.replace(path)
    return path


def plot_multipliers(discrete, floquet, path: str | Path, title: str | None = None) -> Path:
    """Multipliers over ``2 pi / Nb`` in the complex plane, discrete vs Floquet, unit circle."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))
    lam_d = np.array([m.multiplier for m in discrete.modes])
    lam_d = np.concatenate([lam_d, lam_d.conj()])
    lam_f = np.asarray(floquet.multipliers)
    th = np.linspace(0, 2 * np.pi, 400)
    ax = axes[0]
    ax.plot(np.cos(th), np.sin(th), "k-", lw=0.8, label="unit circle")
    ax.plot(lam_f.real, lam_f.imag, "o", mfc="none", mec="C0", ms=7,
            label="Floquet (continuous)")
    ax.plot(lam_d.real, lam_d.imag, "x", color="C3", ms=6, label="discrete co-simulation")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set_xlabel("Re λ")
    ax.set_ylabel("Im λ")
    r = max(1.2, float(np.abs(lam_d).max()) * 1.05)
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_title("multipliers over 2π/Nb")
    ax = axes[1]
    fl = [(m.frequency_per_rev, m.decay_rate_per_s) for m in floquet.modes]
    di = [(m.frequency_per_rev, m.decay_rate_per_s) for m in discrete.modes]
    lo = min(-1.0, min(d for _, d in di) * 1.1)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.plot(*zip(*fl, strict=True), "o", mfc="none", mec="C0", ms=7, label="Floquet")
    ax.plot(*zip(*di, strict=True), "x", color="C3", ms=6, label="discrete")
    ax.set_ylim(lo, 3.0)
    ax.set_xlim(-0.05, 2.05)
    ax.grid(alpha=0.3)
    ax.set_xlabel("frequency, non-rotating, modulo Nb/rev [1/rev]")
    ax.set_ylabel("decay rate [1/s] (< 0: growing)")
    ax.set_title("slow and unstable exponents")
    ax.legend(fontsize=8, loc="lower right")
    axes[0].legend(loc="lower left", fontsize=8)
    fig.suptitle(title or f"mu = {discrete.mu:g}, split {discrete.split}, {discrete.algorithm}, "
                 f"h = {discrete.step_deg:g} deg, controller {discrete.controller} "
                 f"(multipliers over 2π/Nb)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_lag_decay(result: dict, floquet_decay_per_s: float, path: str | Path) -> Path:
    """The perturbation's cyclic lag response and hub side force with the fitted envelopes and
    the Floquet envelope (from :func:`.discrete_cosim.lag_perturbation_decay`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    t = result["time"]
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for ax, key, sig_key, name in ((axes[0], "lag_cyclic", "decay_rate_lag_per_s",
                                    "cyclic lag v_c [-]"),
                                   (axes[1], "hub_Fy", "decay_rate_per_s", "hub.Fy [N]")):
        y = result[key]
        ax.plot(t, y, lw=0.8, label="co-simulation (perturbed - unperturbed)")
        k0 = len(t) // 10
        a0 = np.abs(y[k0:k0 + 200]).max()
        for sig, style, lab in ((result[sig_key], "C3--", f"fit {result[sig_key]:.3f} 1/s"),
                                (floquet_decay_per_s, "k:",
                                 f"Floquet {floquet_decay_per_s:.3f} 1/s")):
            env = a0 * np.exp(-sig * (t - t[k0]))
            ax.plot(t, env, style, lw=1.2, label=lab)
            ax.plot(t, -env, style, lw=1.2)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[1].set_xlabel("time after the perturbation [s]")
    fig.suptitle(f"regressive lag perturbation, {result['algorithm']} scheme, "
                 f"h = {result['step_deg']:g} deg")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    """``python -m reference.discrete_report lag-decay --out DIR``: the lag-decay figure and
    numbers of docs/cosim_stability.md (rigid split, converged interface, 2 deg)."""
    import argparse

    from .discrete_cosim import lag_perturbation_decay

    parser = argparse.ArgumentParser(prog="python -m reference.discrete_report")
    parser.add_argument("what", choices=["lag-decay"])
    parser.add_argument("--out", default="out/stability")
    parser.add_argument("--split", default="rigid", choices=list(SPLITS))
    parser.add_argument("--revolutions", type=int, default=16)
    args = parser.parse_args(argv)
    case = build_discrete_case(0.3, args.split)
    floquet, _ = continuous_floquet(case)
    lag = floquet.regressive_lag()
    res = lag_perturbation_decay(case, "iterative", 2.0, revolutions=args.revolutions,
                                 from_orbit=False, newton_iterations=2)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    png = plot_lag_decay(res, lag.decay_rate_per_s, out / "lag_decay.png")
    print(f"Floquet regressive lag: {lag.decay_rate_per_s:.4f} 1/s at {lag.frequency_hz:.4f} Hz")
    print(f"co-simulation fit, cyclic lag: {res['decay_rate_lag_per_s']:.4f} 1/s at "
          f"{res['frequency_lag_hz']:.4f} Hz "
          f"({res['decay_rate_lag_per_s'] / lag.decay_rate_per_s - 1:+.2%})")
    rel = res["decay_rate_per_s"] / lag.decay_rate_per_s - 1
    print(f"co-simulation fit, hub.Fy:     {res['decay_rate_per_s']:.4f} 1/s at "
          f"{res['frequency_hz']:.4f} Hz ({rel:+.2%})")
    print(f"wrote {png}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
