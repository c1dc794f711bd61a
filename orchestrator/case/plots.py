"""Figures of one case: time histories over the last revolution, and Nb/rev amplitudes per
station and axis, baseline versus controlled."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .description import FUSELAGE, N_ACTUATORS, STATIONS
from .summary import AXES, G0, contract_load_name


def plot_time_histories(phases: Mapping[str, Mapping[str, np.ndarray]], path: str | Path,
                        title: str) -> Path:
    """Last revolution of each phase: cabin accelerations, hub loads, actuator forces.

    Parameters
    ----------
    phases : mapping
        Phase name (``baseline``, ``controlled``) -> columns over the last revolution,
        including ``"time"`` [s].
    path : str or Path
        PNG file.
    title : str
        Figure title.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 2, figsize=(12, 9), sharex=True)
    panels = [(f"{FUSELAGE}.{st}.a{ax}", f"{st}.a{ax} [g]", 1.0 / G0)
              for st in ("pilot", "midcabin", "rearcabin") for ax in ("x", "z")]
    for ax_plot, (name, label, scale) in zip(axes.flat, panels, strict=True):
        for phase, cols in phases.items():
            t = np.asarray(cols["time"])
            ax_plot.plot((t - t[0]) / (t[-1] - t[0] + (t[1] - t[0])), np.asarray(cols[name])
                         * scale, label=phase)
        ax_plot.set_ylabel(label)
        ax_plot.grid(alpha=0.3)
    for ax_plot in axes[-1]:
        ax_plot.set_xlabel("fraction of the last revolution")
    axes[0, 0].legend()
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def plot_loads_and_forces(phases: Mapping[str, Mapping[str, np.ndarray]], path: str | Path,
                          title: str) -> Path:
    """Last revolution of each phase: hub loads and actuator commands."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True)
    first = next(iter(phases.values()))
    loads = [contract_load_name(f"hub.{n}", first) for n in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")]
    panels = [loads[:3], loads[3:],
              [f"{FUSELAGE}.act.u{i}" for i in range(1, N_ACTUATORS + 1)],
              [f"{FUSELAGE}.act.d{i}" for i in range(1, N_ACTUATORS + 1)]]
    labels = ["hub force - mean [N]", "hub moment - mean [N m]", "actuator force [N]",
              "actuator stroke - mean [m]"]
    styles = {"baseline": ":", "controlled": "-"}
    for ax_plot, names, label in zip(axes.flat, panels, labels, strict=True):
        for phase, cols in phases.items():
            t = np.asarray(cols["time"])
            frac = (t - t[0]) / (t[-1] - t[0] + (t[1] - t[0]))
            for name in names:
                x = np.asarray(cols[name])
                if "act.u" not in name:
                    x = x - x.mean()
                ax_plot.plot(frac, x, styles.get(phase, "-"),
                             label=f"{name.split('.', 1)[1]} {phase}")
        ax_plot.set_ylabel(label)
        ax_plot.grid(alpha=0.3)
        ax_plot.legend(fontsize=6, ncol=2)
    for ax_plot in axes[-1]:
        ax_plot.set_xlabel("fraction of the last revolution")
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def plot_nbrev_amplitudes(blocks: Mapping[str, dict], path: str | Path, title: str) -> Path:
    """Bar chart: Nb/rev acceleration amplitude [g] per station and axis, per phase."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(12, 8), sharex=True)
    x = np.arange(len(STATIONS))
    width = 0.8 / max(len(blocks), 1)
    for ax_plot, axis in zip(axes, AXES, strict=True):
        for k, (phase, block) in enumerate(blocks.items()):
            values = [block["accel_nbrev_g"][st][axis] for st in STATIONS]
            ax_plot.bar(x + (k - (len(blocks) - 1) / 2) * width, values, width, label=phase)
        ax_plot.axhline(0.05, color="k", lw=0.8, ls="--", label="0.05 g (paper's claim)")
        ax_plot.set_ylabel(f"Nb/rev a{axis} [g]")
        ax_plot.set_yscale("log")
        ax_plot.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize=8)
    axes[-1].set_xticks(x, STATIONS, rotation=30)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def _save(fig, path: str | Path) -> Path:
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
