"""The blocks of ``summary.json`` (DESIGN.md section 6) from one revolution of recorded signals.

Everything is computed from the samples of the last revolution of a phase (``n`` equal steps,
the end point excluded), with :func:`.harmonics.harmonic_phasors` at ``Nb`` per revolution.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .description import FUSELAGE, HUB_LOADS, N_ACTUATORS, ROTOR, STATIONS
from .harmonics import continuous_acceleration_phasors, harmonic_phasors

#: Standard gravity [m/s^2] (reports give accelerations in g).
G0 = 9.80665
#: Summary key of each hub-load channel.
HUB_LOAD_KEYS: dict[str, str] = {"hub.Fx": "Fx_N", "hub.Fy": "Fy_N", "hub.Fz": "Fz_N",
                                 "hub.Mx": "Mx_Nm", "hub.My": "My_Nm", "hub.Mz": "Mz_Nm"}
AXES = ("x", "y", "z")
#: ``accel_basis`` of a phase block: continuous amplitudes from the station displacements
#: (preferred: the held command's staircase aliases least there) or velocities, or the Nb/rev
#: DFT of the acceleration samples
ACCEL_CONTINUOUS_DISPLACEMENT = "continuous ((Nb Omega)^2 |displacement phasor|)"
ACCEL_CONTINUOUS = "continuous (Nb Omega |velocity phasor|)"
ACCEL_SAMPLES = "samples"
#: the continuous bases (``accel_basis.startswith("continuous")`` holds for each)
CONTINUOUS_BASES = (ACCEL_CONTINUOUS_DISPLACEMENT, ACCEL_CONTINUOUS)


def contract_load_name(load: str, columns: Mapping[str, np.ndarray]) -> str:
    """Column of the contract hub load ``load`` (``hub.Fx`` ...): the Rotor's ``loads.*``
    (``F_blades + M_r a_hub``, independent of the interface-mass split) when it has them, else
    its interface output ``hub.*`` (a rotor FMU without them)."""
    name = f"{ROTOR}.loads.{load[4:]}"
    return name if name in columns else f"{ROTOR}.{load}"


def monitored_channels() -> tuple[list[str], list[int]]:
    """Signals whose Nb/rev phasors decide the steady state, and their groups.

    Groups: 0 station accelerations [m/s^2], 1 hub forces [N], 2 hub moments [N m],
    3 actuator commands [N] (zero in the baseline).
    """
    names, groups = [], []
    for st in STATIONS:
        for ax in AXES:
            names.append(f"{FUSELAGE}.{st}.a{ax}")
            groups.append(0)
    for load in HUB_LOADS:
        names.append(f"{ROTOR}.{load}")
        groups.append(1 if load[4] == "F" else 2)
    for i in range(1, N_ACTUATORS + 1):
        names.append(f"{FUSELAGE}.act.u{i}")
        groups.append(3)
    return names, groups


#: the continuous bases in order of preference: (accel_basis, kind of
#: :func:`.harmonics.continuous_acceleration_phasors`, stem of ``<station>.<stem><axis>``)
MOTION_BASES = ((ACCEL_CONTINUOUS_DISPLACEMENT, "displacement", ""),
                (ACCEL_CONTINUOUS, "velocity", "v"))


def station_motion_basis(columns: Mapping[str, object]) -> tuple[str, str, str]:
    """The best basis of continuous station accelerations that ``columns`` offer.

    Returns ``(accel_basis, kind, stem)`` from :data:`MOTION_BASES` when every station has the
    outputs ``<station>.<stem>{x,y,z}`` (displacements preferred), else
    ``(ACCEL_SAMPLES, "samples", "a")``: the acceleration samples themselves.
    """
    for basis, kind, stem in MOTION_BASES:
        if all(f"{FUSELAGE}.{st}.{stem}{ax}" in columns for st in STATIONS for ax in AXES):
            return basis, kind, stem
    return ACCEL_SAMPLES, "samples", "a"


def phase_block(columns: Mapping[str, np.ndarray], nb: int, omega: float,
                radius: float) -> dict:
    """One phase block of the summary (``baseline`` or ``controlled``).

    Parameters
    ----------
    columns : mapping
        ``Component.variable`` -> samples over exactly one revolution (end point excluded), in
        the FMUs' units (m/s^2, N, N m, m, rad).
    nb : int
        Number of blades (the analysed harmonic per revolution).
    omega : float
        Rotor speed [rad/s].
    radius : float
        Rotor radius [m] (tip response over R).

    Returns
    -------
    dict
        ``hub_loads_nbrev`` [N, N m] (the contract hub loads, :func:`contract_load_name`),
        ``accel_nbrev_g`` [g] per station and axis: the continuous Nb/rev amplitude,
        ``(Nb Omega)^2 |X|`` from the station displacements or ``Nb Omega |V|`` from the
        velocities (both are continuous when inputs are held over a step; accelerations jump
        with the held actuator force, so the Nb/rev DFT of acceleration samples is not the
        vibration's amplitude: docs/verify_imp.md; the displacements alias the held
        command's staircase ``n/Nb`` times less than the velocities), or of the acceleration
        samples when the Fuselage has neither (``accel_basis`` says which,
        :func:`station_motion_basis`); ``accel_nbrev_samples_g`` the Nb/rev
        amplitude of the acceleration samples (what a controller reading them sees),
        ``actuators``
        (``force_N``, ``stroke_m``, ``power_W`` = F Nb Omega W as the paper defines it,
        ``power_mean_W`` = 1/2 Re(F conj(V)) with V = j Nb Omega W the stroke-rate phasor,
        ``power_total_W`` the sum of ``power_W``, ``power_mean_total_W``), ``tip`` (blade-1
        ``w_over_R``, ``v_over_R``, ``phi_rad``: mean and peak-to-peak).
    """
    def ph(name: str) -> complex:
        return complex(harmonic_phasors(columns[name], nb))

    hub = {key: abs(ph(contract_load_name(name, columns))) for name, key in HUB_LOAD_KEYS.items()}
    w = nb * omega
    samples = {st: {ax: abs(ph(f"{FUSELAGE}.{st}.a{ax}")) / G0 for ax in AXES}
               for st in STATIONS}
    basis, kind, stem = station_motion_basis(columns)
    if basis == ACCEL_SAMPLES:  # a fuselage FMU without station motion outputs
        accel = samples
    else:  # -(Nb Omega)^2 X or j Nb Omega V: the continuous acceleration phasor
        accel = {st: {ax: abs(continuous_acceleration_phasors(
            columns[f"{FUSELAGE}.{st}.{stem}{ax}"], nb, omega, kind)) / G0 for ax in AXES}
            for st in STATIONS}
    force, stroke, power, power_mean = [], [], [], []
    for i in range(1, N_ACTUATORS + 1):
        f = ph(f"{FUSELAGE}.act.u{i}")
        d = ph(f"{FUSELAGE}.act.d{i}")
        force.append(abs(f))
        stroke.append(abs(d))
        power.append(abs(f) * w * abs(d))
        power_mean.append(0.5 * float(np.real(f * np.conj(1j * w * d))))
    tip = {}
    for name, key, scale in (("tip.w", "w_over_R", radius), ("tip.v", "v_over_R", radius),
                             ("tip.phi", "phi_rad", 1.0)):
        x = np.asarray(columns[f"{ROTOR}.{name}"]) / scale
        tip[key] = {"mean": float(np.mean(x)), "peak_to_peak": float(np.ptp(x))}
    return {
        "hub_loads_nbrev": hub,
        "accel_nbrev_g": accel,
        "accel_nbrev_samples_g": samples,
        "accel_basis": basis,
        "actuators": {"force_N": force, "stroke_m": stroke, "power_W": power,
                      "power_mean_W": power_mean, "power_total_W": float(sum(power)),
                      "power_mean_total_W": float(sum(power_mean))},
        "tip": tip,
    }


def accel_table(baseline: dict, controlled: dict | None) -> str:
    """Text table of the Nb/rev accelerations per station [g], baseline versus controlled."""
    head = f"{'station':<10}" + "".join(f"{'base ' + a:>9}" for a in AXES)
    if controlled is not None:
        head += "".join(f"{'ctrl ' + a:>9}" for a in AXES)
    lines = [head]
    for st in STATIONS:
        row = f"{st:<10}" + "".join(f"{baseline['accel_nbrev_g'][st][a]:9.4f}" for a in AXES)
        if controlled is not None:
            row += "".join(f"{controlled['accel_nbrev_g'][st][a]:9.4f}" for a in AXES)
        lines.append(row)
    return "\n".join(lines)
