"""Why IMP and ACSR need different forces: design-model mismatch versus regulated channels.

DESIGN.md section 5: with the same regulated channels, weights and an exact model, IMP, ACSR
and HHC reach the same steady state, so a force difference comes from model mismatch or from
what each regulates.  Here both schemes regulate the same channels (their FMUs' recorded
sensor lists are compared) with the same weights ``W = I``, ``R = R_rel trace(G_d^H G_d)/4 I``
and the same design transfer ``G_d`` (the coupled transfer at the design advance ratio).  Per
advance ratio of the study, with the baseline phasors ``y_b`` of the regulated channels (from
the baseline's ``timeseries.csv``) and the coupled transfer ``G_t(mu)`` of the harmonic-balance
reference at that mu (the plant the design model stands for):

* exact-model optimum (both schemes, no mismatch): ``u* = -(G_t^H G_t + R)^-1 G_t^H y_b``;
* ACSR (one command from the baseline on the design model, no feedback):
  ``u_A = -(G_d^H G_d + R)^-1 G_d^H y_b``;
* IMP (integral action: the fixed point of ``G_d^H (y_b + G_t u) + R u = 0``):
  ``u_I = -(G_d^H G_t + R)^-1 G_d^H y_b``.

``|y_b + G_t u*|`` is what the exact-model optimum leaves on the regulated channels: with
more channels than the four actuators it is not zero.

The regulated-channel share of the difference is zero when the sensor lists agree; the rest is
design-model mismatch, and the predictions ``u_A``, ``u_I`` say how much of the measured
difference that mismatch explains.  The measured closed-loop change ``y_c - y_b`` against
``G_t u_measured`` checks the transfer (and its phasor convention) on the co-simulation itself.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .loader import Phase, ReportInputError, Study, case_info, read_last_revolutions


@dataclass
class Attribution:
    """Force attribution at one advance ratio (forces: sum over the four actuators of the
    Nb/rev amplitude [N])."""

    mu: float
    same_channels: bool
    sensors: tuple[str, ...]
    measured_imp_N: float
    measured_acsr_N: float
    exact_N: float
    predicted_imp_N: float
    predicted_acsr_N: float
    design_mismatch: float
    transfer_check: float
    design_mu: float
    exact_residual_g: float = 0.0
    exact_residual_channel: str = ""


def _record(phase: Phase) -> dict:
    fmu = phase.summary["case"].get("controller_fmu")
    if not fmu or not Path(fmu).is_file():
        raise FileNotFoundError(f"controller FMU of {phase.folder} not found ({fmu})")
    with zipfile.ZipFile(fmu) as archive:
        return json.loads(archive.read("resources/controller.json"))


def _phasors(phase: Phase, names: list[str], which: int,
             fallback: Phase | None = None) -> np.ndarray:
    """Nb/rev phasors of ``Fuselage.<names>`` over the last revolution of phase ``which`` of
    the case's CSV (or of ``fallback``'s CSV when the case's has no such phase: a branched
    controller's CSV holds its controlled phase only)."""
    from orchestrator.case.description import STATIONS
    from orchestrator.case.harmonics import continuous_acceleration_phasors, harmonic_phasors
    from orchestrator.case.summary import MOTION_BASES

    info = case_info(phase)
    nb = info["Nb"]
    # station accelerations as continuous phasors (what the summaries report and the
    # controllers regulate): -(Nb Omega)^2 X from the station displacements, else j Nb Omega V
    # from the velocities, else (an older CSV) the acceleration samples
    accel = [n.split(".")[0] in STATIONS and n.split(".")[-1] in ("ax", "ay", "az")
             for n in names]
    revs, kind = None, "samples"
    for _basis, basis_kind, stem in MOTION_BASES:
        cols = [f"Fuselage.{n[:-2]}{stem}{n[-1]}" if a else f"Fuselage.{n}"
                for n, a in zip(names, accel, strict=True)]
        try:
            revs = _last_revolutions(phase, fallback, which, cols, info)
            kind = basis_kind
            break
        except ReportInputError:
            continue
    if revs is None:
        cols = [f"Fuselage.{n}" for n in names]
        revs = _last_revolutions(phase, fallback, which, cols, info)
        accel = [False] * len(names)
    omega = 2.0 * np.pi / (info["steps_per_rev"] * info["step_s"]) if any(accel) else 0.0
    return np.array([complex(continuous_acceleration_phasors(revs[c], nb, omega, kind)) if a
                     else complex(harmonic_phasors(revs[c], nb))
                     for c, a in zip(cols, accel, strict=True)])


def _last_revolutions(phase: Phase, fallback: Phase | None, which: int, cols: list[str],
                      info: dict) -> dict[str, np.ndarray]:
    revs = read_last_revolutions(phase.timeseries, cols, info["steps_per_rev"])
    if which not in revs and fallback is not None:
        revs = read_last_revolutions(fallback.timeseries, cols, info["steps_per_rev"])
    return revs[which]


def _coupled_transfer(key: tuple[float, int]):
    """The coupled design of ``key = (mu, Nb)`` (a process-pool task)."""
    from orchestrator.build.controllers import coupled_design

    return coupled_design(key[0], n_blades=key[1])


def coupled_designs(keys: list[tuple[float, int]], jobs: int = 1) -> dict:
    """Coupled designs ``(mu, Nb) -> CoupledDesign`` for every key, ``jobs`` in parallel.

    Each costs one reference fuselage, one coupled harmonic balance and its actuator transfer
    (5-10 s on one core); with ``jobs > 1`` they run in a process pool.
    """
    keys = sorted(set(keys))
    if jobs <= 1 or len(keys) <= 1:
        return {k: _coupled_transfer(k) for k in keys}
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=min(jobs, len(keys))) as pool:
        return dict(zip(keys, pool.map(_coupled_transfer, keys), strict=True))


def _attribution_cases(study: Study, blades: int) -> list[tuple]:
    """(mu, nb, baseline, imp, acsr) of every mu with all three phases and time series."""
    cases = []
    for (mu, nb), base in sorted(study.baselines.items()):
        imp = study.controlled.get((mu, nb, "imp"))
        acsr = study.controlled.get((mu, nb, "acsr"))
        if nb != blades or imp is None or acsr is None:
            continue
        if base.timeseries is None or imp.timeseries is None or acsr.timeseries is None:
            continue
        cases.append((mu, nb, base, imp, acsr))
    return cases


def attribute_forces(study: Study, blades: int = 4, jobs: int = 1) -> list[Attribution]:
    """One :class:`Attribution` per advance ratio with a baseline, an IMP and an ACSR case
    (each with its ``timeseries.csv``).  Costs one coupled harmonic balance per mu (about
    5-10 s each), ``jobs`` of them in parallel processes."""
    cases = _attribution_cases(study, blades)
    records = [(_record(imp), _record(acsr)) for _, _, _, imp, acsr in cases]
    design_mus = [float(ri.get("coupled", {}).get("mu", 0.3)) for ri, _ in records]
    keys = [(mu, nb) for mu, nb, *_ in cases] + [(d, nb) for d, (_, nb, *_) in
                                                zip(design_mus, cases, strict=True)]
    designs = coupled_designs(keys, jobs)
    rows = []
    for (mu, nb, base, imp, acsr), (rec_i, rec_a), design_mu in zip(cases, records, design_mus,
                                                                    strict=True):
        sensors = tuple(rec_i["sensors"])
        same = sensors == tuple(rec_a["sensors"]) and rec_i.get("R_relative") == rec_a.get(
            "R_relative")
        r_rel = float(rec_i.get("R_relative", 1e-3))
        Gd = designs[(design_mu, nb)].matrix(sensors)
        Gt = designs[(mu, nb)].matrix(sensors)
        yb = _phasors(base, list(sensors), 0)
        acts = [f"act.u{i}" for i in range(1, 5)]
        u_imp = _phasors(imp, acts, 1)
        yc_imp = _phasors(imp, list(sensors), 1)
        yb_imp = _phasors(imp, list(sensors), 0, fallback=base)
        u_acsr = _phasors(acsr, acts, 1)
        R = r_rel * float(np.real(np.trace(Gd.conj().T @ Gd))) / 4 * np.eye(4)
        u_star = -np.linalg.solve(Gt.conj().T @ Gt + R, Gt.conj().T @ yb)
        u_a = -np.linalg.solve(Gd.conj().T @ Gd + R, Gd.conj().T @ yb)
        u_i = -np.linalg.solve(Gd.conj().T @ Gt + R, Gd.conj().T @ yb)
        resid = np.abs(yb + Gt @ u_star) / 9.80665           # [g] per regulated channel
        dy = yc_imp - yb_imp
        check = float(np.linalg.norm(dy - Gt @ u_imp) / max(np.linalg.norm(dy), 1e-300))
        rows.append(Attribution(
            mu=mu, same_channels=same, sensors=sensors,
            measured_imp_N=float(np.sum(np.abs(u_imp))),
            measured_acsr_N=float(np.sum(np.abs(u_acsr))),
            exact_N=float(np.sum(np.abs(u_star))),
            predicted_imp_N=float(np.sum(np.abs(u_i))),
            predicted_acsr_N=float(np.sum(np.abs(u_a))),
            design_mismatch=float(np.linalg.norm(Gt - Gd) / np.linalg.norm(Gd)),
            transfer_check=check, design_mu=design_mu,
            exact_residual_g=float(resid.max()),
            exact_residual_channel=sensors[int(np.argmax(resid))]))
    return rows
