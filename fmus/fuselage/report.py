"""Measured numbers of the fuselage model as Markdown tables (the source of docs/fuselage.md).

``python -m fmus.fuselage.report`` prints: the mass budget, the first elastic modes, the
platform modes against the leg stiffness, the modal-truncation check against the full FE model,
the suspension's effect, the suspension poles, the trim load path and the quasi-static check.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np

from .mode_description import energy_shares
from .model import FuselageOptions, build_reference_fuselage
from .simulator import FuselageSimulator
from .state_space import OUTPUTS, STATIONS
from .verification import direct_frequency_response, full_modes, row_relative_error

ACCEL = [f"{s}.{a}" for s in STATIONS for a in ("ax", "ay", "az")]


def budget_table(model) -> str:
    lines = ["| item | mass [kg] | x [m] | y [m] | z [m] | assumption |",
             "|---|---:|---:|---:|---:|---|"]
    for b in model.airframe.budget:
        lines.append(f"| {b.label} | {b.mass:.1f} | {b.cg[0]:.3f} | {b.cg[1]:.3f} | "
                     f"{b.cg[2]:.3f} | {b.description} |")
    m, c, J = model.fe.mass_properties(model.M_full)
    lines.append(f"| **total (FE mass matrix)** | **{m:.1f}** | {c[0]:.4f} | {c[1]:.4f} | "
                 f"{c[2]:.4f} | inertia about CG diag {np.round(np.diag(J), 0).tolist()} kg m^2,"
                 f" Ixz {J[0, 2]:.0f} |")
    return "\n".join(lines)


def mode_table(model, n: int = 12) -> str:
    desc = model.mode_descriptions()
    lines = ["| # | f [Hz] | f / (Nb/rev) | description (kinetic-energy split) |",
             "|---:|---:|---:|---|"]
    nb = model.options.nb_rev_hz
    for j in range(min(n, len(desc))):
        f = model.frequencies_hz[6 + j]
        lines.append(f"| {j + 1} | {f:.2f} | {f / nb:.3f} | {desc[j]} |")
    return "\n".join(lines)


def platform_modes(model) -> list[tuple[float, str]]:
    names = [""] * model.fe.n_nodes
    for k, v in model.fe.node_names.items():
        names[v] = k
    out = []
    desc = model.mode_descriptions()
    for j in range(6, model.mode_shapes.shape[1]):
        s = energy_shares(model.mode_shapes[:, j], model.M_full, names)
        if s["region"]["platform/rotor"] > 0.3:
            out.append((float(model.frequencies_hz[j]), desc[j - 6]))
    return out


def leg_sweep(values=(5e6, 1e7, 2e7, 5e7)) -> str:
    lines = ["| leg stiffness [N/m] | platform/rotor modes [Hz] (>= 30 % of kinetic energy) |",
             "|---:|---|"]
    for k in values:
        m = build_reference_fuselage(FuselageOptions(leg_stiffness_axial=k))
        pm = platform_modes(m)
        lines.append(f"| {k:.0e} | " + ", ".join(f"{f:.1f} ({d.split(' (')[0].split('/')[-1]})"
                                                 for f, d in pm) + " |")
    return "\n".join(lines)


def truncation_check(model) -> str:
    w = model.options.Nb * model.options.Omega
    modes = full_modes(model)
    hf = direct_frequency_response(model, w, modes=modes)
    hfs = direct_frequency_response(model, w, suspended=True, modes=modes)
    ia = [OUTPUTS.index(a) for a in ACCEL]
    lines = ["| reduced model | elastic modes | residual vectors | max row error, station "
             "accelerations | worst row | max row error, all 68 outputs | worst |",
             "|---|---:|---:|---:|---|---:|---|"]
    # default (12 x Nb/rev), the former 4 x Nb/rev default (26 modes), a 2.35 x Nb/rev cut-off
    for n, sc in ((None, True), (None, False), (26, True), (26, False), (16, True)):
        m = model if (n is None and sc) else build_reference_fuselage(
            FuselageOptions(n_elastic_modes=n, static_correction=sc))
        hr = m.build_state_space(suspended=False).frequency_response(w)
        err = row_relative_error(hr, hf)
        ea = err[ia]
        lines.append(f"| {'default' if n is None else n} modes, static correction "
                     f"{'on' if sc else 'off'} | {m.basis.n_elastic} | {m.basis.n_residual} | "
                     f"{100 * ea.max():.2f} % | {ACCEL[int(np.argmax(ea))]} | "
                     f"{100 * err.max():.2f} % | {OUTPUTS[int(np.argmax(err))]} |")
    hr = model.build_state_space(suspended=False).frequency_response(w)
    hs = model.state_space.frequency_response(w)
    d = row_relative_error(hs[ia], hr[ia])
    amp = (np.abs(np.abs(hs[ia]) - np.abs(hr[ia])) / np.abs(hr[ia]).max(axis=1, keepdims=True))
    es = row_relative_error(hs[ia], hfs[ia])
    lines.append("")
    lines.append(f"Suspension effect at Nb/rev on the station accelerations (reduced model, "
                 f"suspended vs free-free): max row change {100 * d.max():.3f} % (complex), "
                 f"{100 * amp.max():.3f} % (amplitudes); suspended reduced vs suspended full "
                 f"model {100 * es.max():.2f} %.")
    hplain = build_reference_fuselage(FuselageOptions(suspension_corner_hz=None))
    hp = hplain.state_space.frequency_response(w)
    dp = row_relative_error(hp[ia], hr[ia])
    lines.append(f"With a plain viscous dashpot instead of the Maxwell element the change would "
                 f"be {100 * dp.max():.2f} %.")
    return "\n".join(lines)


def suspension_poles(model) -> str:
    ev = np.linalg.eigvals(model.state_space.A)
    low = ev[np.abs(ev) / (2 * np.pi) < 3.0]
    vals = sorted({(round(abs(e) / (2 * np.pi), 3), round(-e.real / abs(e), 3)) for e in low})
    return "Suspension poles (frequency Hz, damping ratio): " + ", ".join(
        f"({f}, {z})" for f, z in vals) + " (each six-fold)."


def trim_path(model) -> str:
    ss = model.state_space
    y = ss.C @ ss.x0 + ss.D @ ss.u_trim + ss.y_offset
    names = [f"act.f{i}" for i in range(1, 5)] + [f"trans.{q}" for q in
                                                   ("Fx", "Fy", "Fz", "Mx", "My", "Mz")]
    vals = y[ss.index(names)]
    u = ss.u_trim
    return ("Trim hub loads (Fx, Fy, Fz, Mx, My, Mz) = " + ", ".join(f"{v:.0f}" for v in u[:6])
            + " N, N m; balance field alpha = " + ", ".join(f"{a:.4f}" for a in
                                                          model.balance_alpha)
            + " m/s^2, rad/s^2.\n\nStatic trim values: " + ", ".join(
                f"{n} = {v:.0f}" for n, v in zip(names, vals, strict=True))
            + f"; rigid-body part of x0: {np.abs(ss.x0[:6]).max():.1e}.")


def quasi_static(model, f_hz: float = 0.2) -> float:
    """Worst mismatch (fraction of the load amplitude) of the quasi-static check."""
    ss = model.build_state_space(suspended=False)
    up = model.airframe.upper_nodes
    dofs = np.concatenate([np.arange(6 * n, 6 * n + 6) for n in up])
    r0 = model.airframe.trans_reference
    R = model.fe.rigid_body_modes(r0)[dofs]
    m_up = R.T @ model.M_full[np.ix_(dofs, dofs)].toarray() @ R
    xh = model.fe.node_coords[model.airframe.hub]
    i_tr = ss.index([f"trans.{q}" for q in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")])
    i_acc = ss.index(["hub.ax", "hub.ay", "hub.az", "hub.alx", "hub.aly", "hub.alz"])
    y_trim = ss.C @ ss.x0 + ss.D @ ss.u_trim + ss.y_offset
    amp = np.array([2000.0, 2000.0, 4000.0, 2000.0, 2000.0, 3000.0])
    dt = 0.005
    sim = FuselageSimulator(ss, dt, hold="foh")
    t = np.arange(int(2.0 / f_hz / dt) + 1) * dt
    ramp = np.minimum(t * f_hz, 1.0)
    worst = 0.0
    for k in range(t.size - 1):
        u0, u1 = ss.u_trim.copy(), ss.u_trim.copy()
        u0[:6] += amp * ramp[k] * np.sin(2 * np.pi * f_hz * t[k])
        u1[:6] += amp * ramp[k + 1] * np.sin(2 * np.pi * f_hz * t[k + 1])
        y = sim.step(u0, u1)
        dF = u1[:6] - ss.u_trim[:6]
        expect = dF.copy()
        expect[3:] += np.cross(xh - r0, dF[:3])
        a = y[i_acc].copy()
        a[:3] += np.cross(a[3:], r0 - xh)
        expect -= m_up @ a
        worst = max(worst, np.abs((y[i_tr] - y_trim[i_tr]) - expect).max() / amp.max())
    return worst


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m fmus.fuselage.report")
    parser.parse_args(list(argv) if argv is not None else None)
    model = build_reference_fuselage()
    print("## mass budget\n")
    print(budget_table(model))
    print(f"\nmast length {model.airframe.mast_length:.3f} m; design-frame CG height above the "
          f"cabin floor {model.airframe.z_shift:.3f} m\n")
    print("## modes\n")
    print(mode_table(model))
    print("\n## leg stiffness sweep\n")
    print(leg_sweep())
    print("\n## truncation\n")
    print(truncation_check(model))
    print("\n" + suspension_poles(model))
    print("\n## trim\n")
    print(trim_path(model))
    for f in (0.2, 1.0):
        print(f"\nquasi-static check at {f} Hz: worst mismatch {100 * quasi_static(model, f):.3f} "
              "% of the load amplitude")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
