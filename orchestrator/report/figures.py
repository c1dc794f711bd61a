"""The figures of the paper study (issue 8), one PNG each, from a :class:`.loader.Study`.

Conventions: accelerations in g, forces in N with lbf on the right axis, moments in N m with
lbf ft, displacements in mm, power in W; black circles = baseline (controller off), coloured
dashed lines = controller engaged; hollow markers = that phase did not pass the steady-state
test (the number is the last revolution's).  Each figure's title carries the paper's figure
number it corresponds to.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .loader import ReportInputError, Study, case_info, read_last_revolutions

#: 1 lbf in N
LBF = 4.4482216152605
#: 1 lbf ft in N m
LBF_FT = LBF * 0.3048
#: standard gravity [m/s^2]
G0 = 9.80665
#: line style per controller label
STYLES: dict[str, dict] = {
    "none": {"color": "k", "marker": "o", "ls": "-", "label": "baseline (controller off)"},
    "imp": {"color": "tab:red", "marker": "s", "ls": "--", "label": "IMP engaged"},
    "acsr": {"color": "tab:blue", "marker": "^", "ls": ":", "label": "ACSR engaged"},
    "hhc": {"color": "tab:green", "marker": "v", "ls": "-.", "label": "HHC engaged"},
    "imp-midcabin": {"color": "tab:purple", "marker": "D", "ls": "--",
                     "label": "IMP, station 1 (mid-cabin)"},
    "imp-rearcabin": {"color": "tab:orange", "marker": "P", "ls": "-.",
                      "label": "IMP, station 2 (rear cabin)"},
}
#: main controllers (the nine-channel designs) drawn in the comparison figures
MAIN = ("imp", "acsr", "hhc")
#: stations of Figs. 6-8: (summary key, label)
FIG68_STATIONS: tuple[tuple[str, str], ...] = (
    ("rearcabin", "rear cabin"), ("pilot", "pilot seat"), ("midcabin", "mid-cabin"),
    ("cg", "CG"), ("actbase2", "front actuator 2, airframe end"),
    ("actbase3", "front actuator 3, airframe end"), ("acttip2", "front actuator 2, platform end"),
    ("acttip3", "front actuator 3, platform end"))


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _style(label: str) -> dict:
    return STYLES.get(label, {"color": "tab:gray", "marker": "x", "ls": "--", "label": label})


def _plot_series(ax, study: Study, label: str, blades: int, getter: Callable,
                 scale: float = 1.0, suffix: str = "", legend: str | None = None,
                 **over) -> bool:
    mu, value, conv = study.series(label, blades, getter)
    if mu.size == 0:
        return False
    st = {**_style(label), **over}
    if legend is not None:
        st["label"] = legend
    ax.plot(mu, value * scale, color=st["color"], ls=st["ls"], lw=1.6,
            label=st["label"] + suffix)
    ax.scatter(mu[~conv], value[~conv] * scale, marker=st["marker"], facecolors="white",
               edgecolors=st["color"], s=50, zorder=3, linewidths=1.4)
    ax.scatter(mu[conv], value[conv] * scale, marker=st["marker"], color=st["color"], s=36,
               zorder=4)
    return True


def _secondary(ax, factor: float, label: str) -> None:
    sec = ax.secondary_yaxis("right", functions=(lambda y: y / factor, lambda y: y * factor))
    sec.set_ylabel(label)


def _finish(fig, path: Path, title: str, note: str = "") -> Path:
    fig.suptitle(title, fontsize=12)
    if note:
        fig.text(0.5, 0.005, note, ha="center", va="bottom", fontsize=8, color="0.3")
    fig.tight_layout(rect=(0, 0.03 if note else 0, 1, 0.95))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    _plt().close(fig)
    return path


HOLLOW = "hollow markers: phase not converged (value of its last revolution)"


def _nb_suffix(blades: int) -> str:
    return "" if blades == 4 else f"_nb{blades}"


def fig_hub_loads(study: Study, out: Path, blades: int, moments: bool) -> Path | None:
    """Figs. 4 (shears) / 5 (moments): Nb/rev hub loads vs mu, baseline and controllers."""
    plt = _plt()
    keys = ("Mx_Nm", "My_Nm", "Mz_Nm") if moments else ("Fx_N", "Fy_N", "Fz_N")
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    drawn = False
    for ax, key in zip(axes, keys, strict=True):
        for label in ("none", *MAIN):
            drawn |= _plot_series(ax, study, label, blades,
                                  lambda b, k=key: b["hub_loads_nbrev"][k])
        name = key.split("_")[0]
        unit = "N m" if moments else "N"
        ax.set_title(f"hub {name[0]}{name[1].lower()} ({name})")
        ax.set_xlabel("advance ratio mu [-]")
        ax.set_ylabel(f"{blades}/rev amplitude [{unit}]")
        _secondary(ax, LBF_FT if moments else LBF, "[lbf ft]" if moments else "[lbf]")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    if not drawn:
        plt.close(fig)
        return None
    axes[0].legend(fontsize=8)
    n = 5 if moments else 4
    what = "moments" if moments else "shears"
    return _finish(fig, out / f"paper_fig{n:02d}_hub_{what}{_nb_suffix(blades)}.png",
                   f"Fig. {n} equivalent: {blades}/rev hub {what} vs advance ratio, baseline "
                   f"and controlled (Nb = {blades})", HOLLOW)


def fig_accelerations(study: Study, out: Path, blades: int, axis: str) -> Path | None:
    """Figs. 6/7/8 (x/y/z): Nb/rev accelerations vs mu at the stations, off and on."""
    plt = _plt()
    fig, axes = plt.subplots(2, 4, figsize=(17, 7.5), sharex=True)
    drawn = False
    for ax, (station, name) in zip(axes.flat, FIG68_STATIONS, strict=True):
        for label in ("none", *MAIN):
            drawn |= _plot_series(ax, study, label, blades,
                                  lambda b, s=station: b["accel_nbrev_g"][s][axis])
        ax.axhline(0.05, color="0.4", ls="--", lw=0.9)
        ax.text(ax.get_xlim()[0], 0.05, " 0.05 g", va="bottom", fontsize=7, color="0.4")
        if axis == "x":
            ax.axhline(0.02, color="0.6", ls=":", lw=0.9)
        ax.set_title(name, fontsize=10)
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    if not drawn:
        plt.close(fig)
        return None
    for ax in axes[1]:
        ax.set_xlabel("advance ratio mu [-]")
    for ax in axes[:, 0]:
        ax.set_ylabel(f"{blades}/rev acceleration {axis} [g]")
    axes[0, 0].legend(fontsize=8)
    n = {"x": 6, "y": 7, "z": 8}[axis]
    word = {"x": "longitudinal (x)", "y": "lateral (y)", "z": "vertical (z)"}[axis]
    return _finish(fig, out / f"paper_fig{n:02d}_accel_{axis}{_nb_suffix(blades)}.png",
                   f"Fig. {n} equivalent: {blades}/rev {word} accelerations vs advance ratio, "
                   f"controller engaged or disengaged (Nb = {blades})",
                   HOLLOW + "; dashed grey: 0.05 g" + ("; dotted: 0.02 g" if axis == "x" else ""))


def _nearest(study: Study, mu: float, blades: int, labels: tuple[str, ...]):
    cands = [m for (m, nb, c) in study.controlled if nb == blades and c in labels]
    cands += [m for (m, nb) in study.baselines if nb == blades]
    if not cands:
        return None
    return min(cands, key=lambda m: abs(m - mu))


def tip_histories(study: Study, mu: float, blades: int = 4
                  ) -> dict[str, dict[str, np.ndarray]]:
    """Blade-tip flap w/R, lag v/R, torsion phi [rad] over the last revolution vs azimuth
    [deg], baseline and each of IMP and ACSR engaged, read from ``timeseries.csv``.

    The radius comes from the case's own summary (CSV mean of ``tip.w`` over the summary's
    ``w_over_R`` mean), so no constant is assumed.
    """
    cols = ["Rotor.psi", "Rotor.tip.w", "Rotor.tip.v", "Rotor.tip.phi"]
    result: dict[str, dict[str, np.ndarray]] = {}
    sources = [("none", study.baselines.get((mu, blades)), 0)]
    sources += [(c, study.controlled.get((mu, blades, c)), 1) for c in ("acsr", "imp")]
    for label, phase, ph_no in sources:
        if phase is None or phase.timeseries is None:
            continue
        spr = case_info(phase)["steps_per_rev"]
        revs = read_last_revolutions(phase.timeseries, cols, spr)
        if ph_no not in revs:
            continue
        r = revs[ph_no]
        tip = phase.block["tip"]
        radius = float(np.mean(r["Rotor.tip.w"]) / tip["w_over_R"]["mean"])
        psi = np.degrees(np.mod(r["Rotor.psi"], 2 * math.pi))
        order = np.argsort(psi)
        result[label] = {"psi_deg": psi[order], "w_over_R": r["Rotor.tip.w"][order] / radius,
                         "v_over_R": r["Rotor.tip.v"][order] / radius,
                         "phi_rad": r["Rotor.tip.phi"][order], "radius_m": radius,
                         "converged": phase.converged}
    return result


def fig_tip(study: Study, out: Path, mu: float = 0.3, blades: int = 4) -> Path | None:
    """Fig. 9: blade-tip flap, lag, torsion vs azimuth at mu (nearest available): no control,
    ACSR, IMP."""
    near = _nearest(study, mu, blades, ("imp", "acsr"))
    if near is None:
        return None
    try:
        hist = tip_histories(study, near, blades)
    except ReportInputError:
        return None
    if not hist:
        return None
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    for label, h in hist.items():
        st = _style(label)
        text = st["label"] + ("" if h["converged"] else " (not converged)")
        for ax, key in zip(axes, ("w_over_R", "v_over_R", "phi_rad"), strict=True):
            ax.plot(h["psi_deg"], h[key], color=st["color"], ls=st["ls"], lw=1.6, label=text)
    for ax, name in zip(axes, ("flap w/R [-]", "lag v/R [-]", "torsion phi [rad]"),
                        strict=True):
        ax.set_xlabel("blade azimuth psi [deg]")
        ax.set_ylabel(name)
        ax.set_xlim(0, 360)
        ax.set_xticks(range(0, 361, 90))
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return _finish(fig, out / f"paper_fig09_tip{_nb_suffix(blades)}.png",
                   f"Fig. 9 equivalent: blade-1 tip deflections over the last revolution, "
                   f"mu = {near:g}, Nb = {blades}: no control, ACSR, IMP")


def _actuator_getter(key: str, i: int) -> Callable:
    """``block -> actuators[key][i]`` for actuator ``i`` (0..3), the sum of the four for 4."""
    def getter(block: dict) -> float:
        values = block["actuators"][key]
        return float(values[i]) if i < 4 else float(sum(values))
    return getter


def _per_actuator(study: Study, out: Path, blades: int, labels: tuple[str, ...], key: str,
                  scale: float, ylabel: str, secondary: tuple[float, str] | None,
                  name: str, title: str, total: bool = False,
                  labels_override: dict[str, str] | None = None) -> Path | None:
    plt = _plt()
    n = 5 if total else 4
    fig, axes = plt.subplots(1, n, figsize=(3.6 * n + 1, 4.4))
    drawn = False
    for i, ax in enumerate(axes):
        for label in labels:
            extra = {"legend": labels_override[label]} if labels_override and \
                label in labels_override else {}
            drawn |= _plot_series(ax, study, label, blades, _actuator_getter(key, i),
                                  scale=scale, **extra)
        ax.set_title(f"actuator {i + 1}" if i < 4 else "sum of four", fontsize=10)
        ax.set_xlabel("advance ratio mu [-]")
        ax.grid(alpha=0.3)
        if secondary:
            _secondary(ax, secondary[0], secondary[1])
    if not drawn:
        plt.close(fig)
        return None
    axes[0].set_ylabel(ylabel)
    axes[0].legend(fontsize=8)
    return _finish(fig, out / f"{name}{_nb_suffix(blades)}.png", title, HOLLOW)


def fig_forces(study: Study, out: Path, blades: int) -> Path | None:
    """Fig. 10: actuator control forces vs mu, ACSR versus IMP (and HHC)."""
    return _per_actuator(study, out, blades, MAIN, "force_N", 1.0,
                         f"{blades}/rev control force amplitude [N]", (LBF, "[lbf]"),
                         "paper_fig10_forces",
                         f"Fig. 10 equivalent: actuator control forces vs advance ratio, ACSR "
                         f"vs IMP (Nb = {blades})")


def fig_displacements(study: Study, out: Path, blades: int) -> Path | None:
    """Fig. 11: actuator tip displacements vs mu (platform ends acttip1..4: |a| / (Nb Omega)^2,
    engaged and disengaged) and strokes W_i."""
    plt = _plt()
    fig, axes = plt.subplots(1, 5, figsize=(19, 4.4))
    drawn = False
    omega_d = None
    for phase in [*study.baselines.values(), *study.controlled.values()]:
        if phase.blades == blades:
            info = case_info(phase)
            omega_d = 2 * math.pi / (info["steps_per_rev"] * info["step_s"]) * blades
            break
    if omega_d is None:
        plt.close(fig)
        return None
    scale = G0 / omega_d**2 * 1e3   # g -> mm at Nb/rev
    for i in range(4):
        ax = axes[i]
        for label in ("none", *MAIN):
            def getter(b, i=i):
                a = b["accel_nbrev_g"][f"acttip{i + 1}"]
                return math.sqrt(a["x"] ** 2 + a["y"] ** 2 + a["z"] ** 2)
            drawn |= _plot_series(ax, study, label, blades, getter, scale=scale)
        ax.set_title(f"tip of actuator {i + 1}" + (" (front)" if i in (1, 2) else ""),
                     fontsize=10)
        ax.set_xlabel("advance ratio mu [-]")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(f"{blades}/rev tip displacement |(x, y, z)| [mm]")
    ax = axes[4]
    for label in MAIN:
        for i, ls in enumerate(("-", "--", ":", "-.")):
            _plot_series(ax, study, label, blades, _actuator_getter("stroke_m", i),
                         scale=1e3, suffix=f", W{i + 1}", ls=ls)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    ax.set_title("strokes W1..W4 (net displacement)", fontsize=10)
    ax.set_xlabel("advance ratio mu [-]")
    ax.set_ylabel("stroke amplitude [mm]")
    ax.grid(alpha=0.3)
    if not drawn:
        plt.close(fig)
        return None
    axes[0].legend(fontsize=8)
    return _finish(fig, out / f"paper_fig11_displacements{_nb_suffix(blades)}.png",
                   f"Fig. 11 equivalent: actuator tip displacements vs advance ratio, "
                   f"controller engaged or disengaged (Nb = {blades})",
                   HOLLOW + "; tip displacement = |acceleration| / (Nb Omega)^2 of acttip1..4")


def fig_power(study: Study, out: Path, blades: int, labels: tuple[str, ...] = ("imp",),
              number: int = 12) -> Path | None:
    """Fig. 12 (IMP) / 14 (station variants): actuator power vs mu, the paper's
    Pw_i = F_i Nb Omega W_i (solid) and the true mean power 1/2 Re(F conj(V)) (thin), per
    actuator and total."""
    plt = _plt()
    fig, axes = plt.subplots(1, 5, figsize=(19, 4.4))
    drawn = False
    for i, ax in enumerate(axes):
        for label in labels:
            paper = _actuator_getter("power_W", i)
            mean = _actuator_getter("power_mean_W", i)
            drawn |= _plot_series(ax, study, label, blades, paper, suffix=": F Nb Omega W")
            _plot_series(ax, study, label, blades, mean, suffix=": true mean power", ls=":")
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_title(f"actuator {i + 1}" if i < 4 else "total", fontsize=10)
        ax.set_xlabel("advance ratio mu [-]")
        ax.grid(alpha=0.3)
    if not drawn:
        plt.close(fig)
        return None
    axes[0].set_ylabel("power [W]")
    axes[0].legend(fontsize=7)
    what = ("actuator power requirement for IMP" if number == 12 else
            "actuator power vs advance ratio, baseline vibration measured at mid-cabin "
            "(station 1) vs rear cabin (station 2)")
    name = "paper_fig12_power" if number == 12 else "paper_fig14_power_stations"
    return _finish(fig, out / f"{name}{_nb_suffix(blades)}.png",
                   f"Fig. {number} equivalent: {what} (Nb = {blades})",
                   HOLLOW + "; dotted: true mean power (negative: the actuator absorbs power)")


def fig_station_forces(study: Study, out: Path, blades: int = 4) -> Path | None:
    """Fig. 13: control forces vs mu when IMP regulates mid-cabin (station 1) or rear-cabin
    (station 2) accelerations only (with the nine-channel IMP for reference)."""
    labels = ("imp-midcabin", "imp-rearcabin")
    if not any(c in labels for _, nb, c in study.controlled if nb == blades):
        return None
    return _per_actuator(study, out, blades, (*labels, "imp"), "force_N", 1.0,
                         f"{blades}/rev control force amplitude [N]", (LBF, "[lbf]"),
                         "paper_fig13_forces_stations",
                         "Fig. 13 equivalent: control forces vs advance ratio, IMP engaged, "
                         "baseline vibration measured at station 1 (mid-cabin) vs station 2 "
                         f"(rear cabin) (Nb = {blades})", total=True,
                         labels_override={"imp": "IMP, nine cabin channels"})


def fig_station_power(study: Study, out: Path, blades: int = 4) -> Path | None:
    """Fig. 14: actuator power of the two single-station IMP designs."""
    labels = ("imp-midcabin", "imp-rearcabin")
    if not any(c in labels for _, nb, c in study.controlled if nb == blades):
        return None
    return fig_power(study, out, blades, labels, number=14)


def fig_mesh(out: Path) -> Path:
    """The airframe mesh with the platform, actuators and stations (Fig. 1 in spirit)."""
    from fmus.fuselage import build_reference_fuselage
    from fmus.fuselage.plot import plot_mesh

    return plot_mesh(build_reference_fuselage(), out / "paper_fig01_mesh.png")


def _box(ax, xy, w, h, text, color="#dde8f5"):
    from matplotlib.patches import FancyBboxPatch

    ax.add_patch(FancyBboxPatch((xy[0] - w / 2, xy[1] - h / 2), w, h,
                                boxstyle="round,pad=0.02", fc=color, ec="k", lw=1.2))
    ax.text(xy[0], xy[1], text, ha="center", va="center", fontsize=9)


def _arrow(ax, a, b, text="", offset=(0.0, 0.02), **kw):
    ax.annotate("", xy=b, xytext=a, arrowprops={"arrowstyle": "->", "lw": 1.3, **kw})
    if text:
        ax.text((a[0] + b[0]) / 2 + offset[0], (a[1] + b[1]) / 2 + offset[1], text,
                ha="center", va="bottom", fontsize=7.5)


def fig_block_diagram(out: Path) -> Path:
    """Block diagrams: the coupled co-simulation (Fig. 2 in spirit) and the IMP loop with the
    internal model (Fig. 3 in spirit), drawn with matplotlib."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(16, 5.8))
    for ax in (a1, a2):
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.axis("off")
    _box(a1, (0.2, 0.75), 0.26, 0.16, "Rotor.fmu\nNb elastic blades,\nquasi-steady aero, trim")
    _box(a1, (0.75, 0.75), 0.3, 0.16, "Fuselage.fmu\n3-D FE airframe (161 nodes)\n"
         "+ ACSR platform, 4 actuators")
    _box(a1, (0.75, 0.25), 0.3, 0.16, "Controller.fmu\nIMP / ACSR / HHC\n(explicit, 1-step delay)",
         color="#f7e1d7")
    _box(a1, (0.2, 0.25), 0.26, 0.14, "master (fmpy)\niterative coupling,\nAitken, rollback",
         color="#e5f2e0")
    _arrow(a1, (0.33, 0.79), (0.6, 0.79), "hub loads F, M (6)")
    _arrow(a1, (0.6, 0.71), (0.33, 0.71), "hub motion x, v, a (18)", offset=(0, -0.06))
    _arrow(a1, (0.8, 0.67), (0.8, 0.33), "station\naccelerations y", offset=(0.08, 0))
    _arrow(a1, (0.7, 0.33), (0.7, 0.67), "forces u1..u4", offset=(-0.08, 0))
    _arrow(a1, (0.26, 0.67), (0.62, 0.30), "psi", offset=(-0.02, 0.0))
    a1.text(0.5, 0.97, "coupled rotor / flexible fuselage / ACSR system (Fig. 2 in spirit)",
            ha="center", fontsize=11)
    _box(a2, (0.1, 0.55), 0.1, 0.1, "r = 0", color="white")
    a2.add_patch(plt.Circle((0.25, 0.55), 0.03, fc="white", ec="k"))
    a2.text(0.25, 0.55, "-", ha="center", va="center")
    _box(a2, (0.42, 0.55), 0.16, 0.14, "internal model\nD_I^-1(s): poles\nat ±j Nb Omega",
         color="#f7e1d7")
    _box(a2, (0.62, 0.55), 0.12, 0.12, "stabilising\ngain K", color="#f7e1d7")
    _box(a2, (0.84, 0.55), 0.2, 0.16, "plant G(s):\nrotor + airframe\n(actuators -> y)")
    _box(a2, (0.84, 0.87), 0.2, 0.1, "rotor disturbance\nd(t) at Nb/rev", color="#eeeeee")
    _arrow(a2, (0.15, 0.55), (0.22, 0.55))
    _arrow(a2, (0.28, 0.55), (0.34, 0.55), "e")
    _arrow(a2, (0.5, 0.55), (0.56, 0.55))
    _arrow(a2, (0.68, 0.55), (0.74, 0.55), "u")
    _arrow(a2, (0.84, 0.82), (0.84, 0.63))
    a2.plot([0.94, 0.98, 0.98, 0.25], [0.55, 0.55, 0.2, 0.2], color="k", lw=1.3)
    _arrow(a2, (0.25, 0.2), (0.25, 0.515))
    a2.text(0.6, 0.21, "y: regulated channels (cabin accelerations, or leg forces in the "
            "paper)", ha="center", va="bottom", fontsize=8)
    a2.text(0.5, 0.97, "unity feedback with the internal model (Fig. 3 in spirit)",
            ha="center", fontsize=11)
    return _finish(fig, out / "paper_fig02_03_block_diagrams.png",
                   "Block diagrams of the co-simulation and of the IMP loop")


def _figure_tasks(study: Study, out: Path, mesh: bool) -> list[tuple]:
    """(name, function, args, kwargs, takes the study) of every figure to draw."""
    tasks: list[tuple] = []
    if mesh:
        tasks.append(("fig01", fig_mesh, (out,), {}, False))
    tasks.append(("fig02_03", fig_block_diagram, (out,), {}, False))
    for nb in study.blade_counts():
        s = _nb_suffix(nb)
        tasks.append((f"fig04{s}", fig_hub_loads, (out, nb), {"moments": False}, True))
        tasks.append((f"fig05{s}", fig_hub_loads, (out, nb), {"moments": True}, True))
        for n, axis in ((6, "x"), (7, "y"), (8, "z")):
            tasks.append((f"fig{n:02d}{s}", fig_accelerations, (out, nb, axis), {}, True))
        tasks.append((f"fig09{s}", fig_tip, (out, 0.3, nb), {}, True))
        for n, fn in ((10, fig_forces), (11, fig_displacements), (12, fig_power),
                      (13, fig_station_forces), (14, fig_station_power)):
            tasks.append((f"fig{n}{s}", fn, (out, nb), {}, True))
    return tasks


_POOL_STUDY: Study | None = None  # the study of a figure pool's forked workers


def _draw(task: tuple) -> tuple[str, Path | None]:
    name, fn, args, kwargs, takes_study = task
    return name, (fn(_POOL_STUDY, *args, **kwargs) if takes_study else fn(*args, **kwargs))


def all_figures(study: Study, out: str | Path, mesh: bool = True,
                jobs: int = 1) -> dict[str, Path]:
    """Every figure that the study's data allow; name -> PNG path.

    ``jobs > 1`` draws them in that many forked processes (each figure is independent; the
    workers inherit the loaded study instead of receiving a pickled copy).
    """
    global _POOL_STUDY
    out = Path(out)
    tasks = _figure_tasks(study, out, mesh)
    _POOL_STUDY = study
    try:
        if jobs > 1 and len(tasks) > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            context = multiprocessing.get_context("fork")
            with ProcessPoolExecutor(max_workers=min(jobs, len(tasks)),
                                     mp_context=context) as pool:
                drawn = list(pool.map(_draw, tasks))
        else:
            drawn = [_draw(t) for t in tasks]
    finally:
        _POOL_STUDY = None
    return {k: v for k, v in drawn if v is not None}
