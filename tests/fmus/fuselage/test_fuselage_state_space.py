"""Reduced state-space model against the full FE model; suspension; trim; load path; signs."""

from __future__ import annotations

import numpy as np
import pytest

from fmus.fuselage import INPUTS, OUTPUTS, STATIONS, FuselageSimulator, build_reference_fuselage
from fmus.fuselage.reference import G_STANDARD
from fmus.fuselage.verification import direct_frequency_response, full_modes, row_relative_error

ACCEL = [f"{s}.{a}" for s in STATIONS for a in ("ax", "ay", "az")]
IA = [OUTPUTS.index(n) for n in ACCEL]


@pytest.fixture(scope="module")
def fus():
    return build_reference_fuselage()


@pytest.fixture(scope="module")
def nbrev(fus):
    """Nb/rev responses: full FE model (direct solve, modal damping matrix of all modes) and
    reduced model, both free-free and suspended."""
    w = fus.options.Nb * fus.options.Omega
    modes = full_modes(fus)
    return {
        "w": w,
        "full_free": direct_frequency_response(fus, w, modes=modes),
        "full_susp": direct_frequency_response(fus, w, suspended=True, modes=modes),
        "red_free": fus.build_state_space(suspended=False).frequency_response(w),
        "red_susp": fus.state_space.frequency_response(w),
    }


def test_modal_truncation_station_accelerations_within_2_percent(nbrev):
    """Every actuator and hub-load component to every station acceleration at Nb/rev: reduced
    vs full model within 2 % of each row's largest entry (free-free and suspended)."""
    for case in ("free", "susp"):
        err = row_relative_error(nbrev[f"red_{case}"][IA], nbrev[f"full_{case}"][IA])
        assert err.max() < 0.02, (case, ACCEL[int(np.argmax(err))], err.max())


def test_modal_truncation_other_outputs(nbrev):
    """Hub kinematics, strokes, leg forces and transmitted loads also follow the full model."""
    err = row_relative_error(nbrev["red_free"], nbrev["full_free"])
    assert err.max() < 0.02, (OUTPUTS[int(np.argmax(err))], err.max())


def test_suspension_changes_nb_rev_station_response_by_under_1_percent(nbrev):
    d = row_relative_error(nbrev["red_susp"][IA], nbrev["red_free"][IA])
    assert d.max() < 0.01
    # the same holds on the full model (independent of the reduction)
    d_full = row_relative_error(nbrev["full_susp"][IA], nbrev["full_free"][IA])
    assert d_full.max() < 0.01


def test_suspension_poles_soft_and_damped(fus):
    ev = np.linalg.eigvals(fus.state_space.A)
    f = np.abs(ev) / (2 * np.pi)
    low = ev[f < 3.0]
    assert low.size == 18  # six rigid-body modes x (2 + Maxwell dashpot state)
    assert np.all(np.abs(low) / (2 * np.pi) > 0.3)
    assert np.all(-low.real / np.abs(low) > 0.5)  # heavily damped
    assert np.all(ev.real < 0.0)


def test_trim_equilibrium_at_rest_for_100_revolutions(fus):
    ss = fus.state_space
    # balance loads have zero resultant: the suspension carries nothing at equilibrium
    assert np.abs(ss.x0[:6]).max() < 1e-9 * np.abs(ss.x0).max()
    dt = 2 * np.pi / fus.options.Omega / 32
    sim = FuselageSimulator(ss, dt)
    worst = 0.0
    for _ in range(100 * 32):
        y = sim.step(ss.u_trim)
        worst = max(worst, np.abs(y[IA]).max())
    assert worst / G_STANDARD < 1e-6
    np.testing.assert_allclose(sim.state, ss.x0, rtol=0, atol=1e-9 * np.abs(ss.x0).max())


def test_trim_static_load_path(fus):
    """At trim the legs and struts carry the hub loads less the platform-side weight."""
    ss = fus.state_space
    y = ss.C @ ss.x0 + ss.D @ ss.u_trim + ss.y_offset
    trans = y[ss.index([f"trans.{q}" for q in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")])]
    up = fus.airframe.upper_nodes
    dofs = np.concatenate([np.arange(6 * n, 6 * n + 6) for n in up])
    R = fus.fe.rigid_body_modes(fus.airframe.trans_reference)
    f_hub = ss.u_trim[:6].copy()
    arm = fus.fe.node_coords[fus.airframe.hub] - fus.airframe.trans_reference
    f_hub[3:] += np.cross(arm, f_hub[:3])
    # upper-assembly inertia/body loads: the balance field on its mass minus the interface
    # mass (gravity does not act on M_r)
    f_bal_up = np.zeros(6)
    fb = fus.balance_load
    for d in dofs:
        f_bal_up += R[d] * fb[d]
    np.testing.assert_allclose(trans, f_hub + f_bal_up, rtol=0, atol=1e-6 * abs(f_hub).max())
    assert trans[2] < ss.u_trim[2]
    legs = y[ss.index([f"act.f{i}" for i in range(1, 5)])]
    assert np.all(legs < 0.0)  # thrust pulls the platform up: the legs are in tension


def _upper_inertia(fus):
    """6x6 rigid-body mass matrix of the platform side (platform, transmission, mast, hub,
    interface mass) about the transmitted-load reference point."""
    up = fus.airframe.upper_nodes
    dofs = np.concatenate([np.arange(6 * n, 6 * n + 6) for n in up])
    R = fus.fe.rigid_body_modes(fus.airframe.trans_reference)[dofs]
    Muu = fus.M_full[np.ix_(dofs, dofs)].toarray()
    return R.T @ Muu @ R


def test_quasi_static_hub_loads_carried_into_airframe(fus):
    """A slowly varying hub load (0.2 Hz and 1 Hz, each component): the transmitted loads equal
    the applied loads moved to the reference point, less the inertia of the platform side
    moving with the hub (time-domain run with the exact-discretisation simulator).

    Free-free model: the suspension acts on the rigid-body coordinates, i.e. as a field over
    all masses, so below its frequency it would carry the platform side's share of the load
    directly (about m_up / m = 15 %) instead of the inertia doing so."""
    ss = fus.build_state_space(suspended=False)
    m_up = _upper_inertia(fus)
    r0 = fus.airframe.trans_reference
    arm = fus.fe.node_coords[fus.airframe.hub] - r0
    i_tr = ss.index([f"trans.{q}" for q in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")])
    i_acc = ss.index(["hub.ax", "hub.ay", "hub.az", "hub.alx", "hub.aly", "hub.alz"])
    dt = 0.005
    y_trim = ss.C @ ss.x0 + ss.D @ ss.u_trim + ss.y_offset
    amp = np.array([2000.0, 2000.0, 4000.0, 2000.0, 2000.0, 3000.0])
    for f_hz in (0.2, 1.0):
        sim = FuselageSimulator(ss, dt, hold="foh")
        t = np.arange(int(2.0 / f_hz / dt) + 1) * dt
        ramp = np.minimum(t / (1.0 / f_hz), 1.0)
        worst = 0.0
        for k in range(t.size - 1):
            u0, u1 = ss.u_trim.copy(), ss.u_trim.copy()
            u0[:6] += amp * ramp[k] * np.sin(2 * np.pi * f_hz * t[k])
            u1[:6] += amp * ramp[k + 1] * np.sin(2 * np.pi * f_hz * t[k + 1])
            y = sim.step(u0, u1)
            dF = u1[:6] - ss.u_trim[:6]
            expect = dF.copy()
            expect[3:] += np.cross(arm, dF[:3])
            a = y[i_acc].copy()
            a_ref = a.copy()
            a_ref[:3] += np.cross(a[3:], r0 - fus.fe.node_coords[fus.airframe.hub])
            expect -= m_up @ a_ref
            worst = max(worst, np.abs((y[i_tr] - y_trim[i_tr]) - expect).max() / amp.max())
        assert worst < 0.01, (f_hz, worst)


def test_actuator_sign_conventions(fus):
    """u_i > 0 extends actuator i (stroke > 0, platform up, roof down) and the leg force, the
    push of the leg on the platform, is positive but less than u_i (its spring resists)."""
    ss = fus.state_space
    w = 2 * np.pi * 3.0  # quasi-static for the internal actuator loads (first mode 9.3 Hz)
    for i in range(1, 5):
        H = ss.frequency_response(w, [f"act.u{i}"], [f"act.d{i}", f"act.f{i}",
                                                      f"acttip{i}.az", f"actbase{i}.az"])
        d, f, a_tip, a_base = H[:, 0]
        assert d.real > 0 and abs(d.imag) < 0.1 * d.real
        assert 0.0 < f.real < 1.0
        # acceleration = -w^2 displacement: tip up (negative acceleration phasor real part)
        assert a_tip.real < 0.0 < a_base.real


def test_hub_load_sign(fus):
    ss = fus.state_space
    H = ss.frequency_response(2 * np.pi * 3.0, ["hub.Fz"], ["trans.Fz", "act.f1"])
    tf, f1 = H[:, 0]
    assert tf.real > 0.0 and f1.real < 0.0  # pulls the platform up, legs in tension
    z = ss.frequency_response(2 * np.pi * 0.01, ["hub.Fz"], ["hub.z"])[0, 0]
    assert z.real > 0.0  # below the suspension: the helicopter rises


def test_output_and_input_names_follow_contract(fus):
    ss = fus.state_space
    assert ss.inputs == INPUTS
    assert ss.outputs[:18] == tuple(
        f"hub.{q}" for q in ("x", "y", "z", "rx", "ry", "rz", "vx", "vy", "vz", "wx", "wy",
                             "wz", "ax", "ay", "az", "alx", "aly", "alz"))
    assert len(ss.outputs) == 18 + 36 + 8 + 6 + 36 + 36
    with pytest.raises(ValueError, match="unknown"):
        ss.index(["hub.q"])


def test_station_velocities_are_the_integrals_of_the_accelerations(fus):
    """At any frequency the station acceleration response is j omega times the velocity
    response (from every input; 4/rev and an airframe-mode frequency), and a held input
    step leaves the velocity continuous while the acceleration jumps (direct feed-through)."""
    ss = fus.state_space
    acc = [f"{s}.a{a}" for s in STATIONS for a in "xyz"]
    vel = [f"{s}.v{a}" for s in STATIONS for a in "xyz"]
    for f_hz in (4 * 44.4 / (2 * np.pi), 9.33):
        w = 2 * np.pi * f_hz
        Ha = ss.frequency_response(w, list(ss.inputs), acc)
        Hv = ss.frequency_response(w, list(ss.inputs), vel)
        assert np.max(np.abs(Ha - 1j * w * Hv)) <= 1e-9 * np.max(np.abs(Ha))
    iv, ia = ss.index(vel), ss.index(acc)
    assert np.all(ss.D[iv] == 0.0)
    assert np.max(np.abs(ss.D[ia])) > 0.0


def test_station_displacements_are_the_integrals_of_the_velocities(fus):
    """Station displacements come after the velocities (every earlier output keeps its index)
    and, from every input at 4/rev and at an airframe-mode frequency, ``H_a = -omega^2 H_x``
    and ``H_v = j omega H_x`` (1e-9 relative); no direct feed-through; at the trim
    equilibrium they read zero (perturbations about trim)."""
    ss = fus.state_space
    acc = [f"{s}.a{a}" for s in STATIONS for a in "xyz"]
    vel = [f"{s}.v{a}" for s in STATIONS for a in "xyz"]
    disp = [f"{s}.{a}" for s in STATIONS for a in "xyz"]
    assert list(ss.outputs[-36:]) == disp
    assert list(ss.outputs[-72:-36]) == vel
    mode_hz = float(fus.frequencies_hz[6])  # the first elastic mode
    for f_hz in (4 * 44.4 / (2 * np.pi), mode_hz):
        w = 2 * np.pi * f_hz
        Ha = ss.frequency_response(w, list(ss.inputs), acc)
        Hv = ss.frequency_response(w, list(ss.inputs), vel)
        Hx = ss.frequency_response(w, list(ss.inputs), disp)
        assert np.max(np.abs(Ha + w**2 * Hx)) <= 1e-9 * np.max(np.abs(Ha))
        assert np.max(np.abs(Hv - 1j * w * Hx)) <= 1e-9 * np.max(np.abs(Hv))
    ix = ss.index(disp)
    assert np.all(ss.D[ix] == 0.0)
    y_eq = ss.C @ ss.x0 + ss.D @ ss.u_trim + ss.y_offset
    assert np.max(np.abs(y_eq[ix])) <= 1e-12


def test_station_displacement_samples_alias_a_held_staircase_far_less(fus):
    """A 4/rev input held over 2 deg steps is a staircase with lines at 4/rev + m 180/rev
    (weights (1 - exp(-i w_m h)) / (i w_m h)); sampled at the step ends they fold onto 4/rev:
    ``sum_{m != 0} H(i w_m) c_m``.  Per kN of every input, the Nb/rev acceleration estimated
    as ``(Nb Omega)^2 |X|`` from the displacement samples is off by under 1e-4 g at every
    station and axis (measured 3.9e-5 g); ``Nb Omega |V|`` from the velocities by up to
    0.027 g (more than 100 times more)."""
    ss = fus.state_space
    omega, h = 4 * 44.4, 2 * np.pi / 44.4 / 180
    disp = [f"{s}.{a}" for s in STATIONS for a in "xyz"]
    vel = [f"{s}.v{a}" for s in STATIONS for a in "xyz"]
    alias = {"x": 0.0, "v": 0.0}
    for m in [k for k in range(-20, 21) if k != 0]:
        w_m = omega + m * 2 * np.pi / h
        c_m = (1 - np.exp(-1j * w_m * h)) / (1j * w_m * h)
        for key, names in (("x", disp), ("v", vel)):
            H = ss.frequency_response(abs(w_m), list(ss.inputs), names)
            alias[key] = alias[key] + c_m * (H if w_m > 0 else np.conj(H))
    g_per_kn = 1000.0 / 9.80665
    from_x = np.max(np.abs(alias["x"])) * omega**2 * g_per_kn
    from_v = np.max(np.abs(alias["v"])) * omega * g_per_kn
    assert from_x < 1e-4, from_x
    assert from_v > 100 * from_x, (from_v, from_x)


@pytest.mark.parametrize("options", [{"Nb": 5}, {"actuator_axes": "inclined"}],
                         ids=["five_blades", "inclined_axes"])
def test_modal_truncation_variants(options):
    """Five blades (35.3 Hz, more modes by default) and inclined actuator axes: the reduced
    model still follows the full FE model at Nb/rev within 2 % on every output row."""
    from fmus.fuselage import FuselageOptions

    opt = FuselageOptions(**options)
    model = build_reference_fuselage(opt)
    w = opt.Nb * opt.Omega
    err = row_relative_error(model.build_state_space(suspended=False).frequency_response(w),
                             direct_frequency_response(model, w))
    assert err.max() < 0.02, (OUTPUTS[int(np.argmax(err))], err.max())
