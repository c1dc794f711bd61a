"""Coupled rotor / fuselage harmonic balance: equilibrium, convergence, trim, control."""

import dataclasses

import numpy as np
import pytest

from fmus.rotor.harmonic_balance import fourier_coefficients, hub_load_history
from reference import ControlSpec, CoupledOptions, ReferenceInputError, build_case, solve_coupled
from reference.case import ReferenceCase
from reference.compare import relative_differences


def _worst(ref, other, skip=()):
    """Largest relative change over the significant amplitudes (>= 1 % of the family peak)."""
    d = relative_differences(ref, other)
    rows = [(k, v[0]) for k, v in d.items() if v[2] and not any(s in k for s in skip)]
    return max(rows, key=lambda kv: kv[1])


def _check_hub_equilibrium(case, s):
    """Hub loads passed to the fuselage versus an explicit sum over ALL blades of the core's
    root loads on a fine grid (not the solver's Nb x blade-1 shortcut) plus M_a a_hub (the
    case's interface mass)."""
    from fmus.rotor import FlightCondition
    from fmus.rotor.trim import gravity_in_hub

    model = case.model
    nb = int(case.params.Nb)
    n_fine = 60 * nb
    psi = 2 * np.pi * np.arange(n_fine) / n_fine
    names = s.output_names
    idx = [names.index(f"hub.{q}") for q in ("x", "y", "z", "rx", "ry", "rz", "vx", "vy", "vz",
                                             "wx", "wy", "wz", "ax", "ay", "az", "alx", "aly",
                                             "alz")]
    k = np.arange(1, s.output_phasors.shape[0] + 1)

    def hub(p):
        r = np.exp(1j * nb * np.outer(p, k))
        return s.output_mean[idx][None] + (r @ s.output_phasors[:, idx]).real

    lam, th0, th1c, th1s, a, ph = s.trim_vector
    flight = FlightCondition(mu=s.mu, inflow=lam, theta0=th0, theta1c=th1c, theta1s=th1s,
                             gravity_hub=gravity_in_hub(a, ph, 9.80665))
    _, loads = hub_load_history(model, flight, s.periodic, n_fine, hub)
    total = loads + hub(psi)[:, 12:18] @ case.interface_mass.T
    coef = fourier_coefficients(total, 2 * nb)
    ref = s.hub_load_coefficients
    peak = np.hypot(ref[1], ref[2]).max()
    # the collocation grid (N = 56 for Nb = 4, 60 for Nb = 5) integrates the reverse-flow region
    # less exactly than the fine grid and aliases harmonics N -+ k Nb: measured 2.2e-4 of the
    # largest Nb/rev load for Nb = 5 (its small Nb/rev Fz, 14.8 N, is 0.23 % off); tolerance
    # 5e-4 of the largest Nb/rev amplitude
    for j, (row_c, row_s) in enumerate([(2 * nb - 1, 2 * nb), (4 * nb - 1, 4 * nb)]):
        got = np.hypot(coef[row_c], coef[row_s])
        want = np.hypot(ref[2 * j + 1], ref[2 * j + 2])
        np.testing.assert_allclose(got, want, rtol=2e-4, atol=5e-4 * peak)
    # collocation-grid versus fine-grid means: quadrature error of the reverse-flow region only
    np.testing.assert_allclose(coef[0], ref[0], rtol=0, atol=1e-5 * np.abs(ref[0]).max())
    # and no other harmonic of the hub loads survives (identical blades)
    assert np.abs(coef[1:2 * nb - 1]).max() < 1e-6 * np.abs(coef[0]).max()


def test_hub_equilibrium_against_explicit_blade_sum(case_03, baseline_03):
    """Four blades: hub equilibrium against the explicit blade sum (see the helper)."""
    _check_hub_equilibrium(case_03, baseline_03)


def test_five_blades_equilibrium_and_control():
    """Five blades (Nb = 5 must work): hub equilibrium at 5 and 10/rev against the explicit
    blade sum, and leg-force regulation."""
    case = build_case(0.3, n_blades=5)
    base = solve_coupled(case=case)
    _check_hub_equilibrium(case, base)
    ctrl = solve_coupled(case=case, control=ControlSpec(), initial=base)
    legs = np.array(ctrl.summary_block()["actuators"]["leg_force_N"])
    legs0 = np.array(base.summary_block()["actuators"]["leg_force_N"])
    assert legs.max() < 1e-9 * legs0.max()


def test_jacobian_matches_finite_differences(case_03, baseline_03):
    """The structured Jacobian equals a plain central-difference Jacobian of the residual."""
    from fmus.rotor import FlightCondition
    from reference.coupled_problem import CoupledProblem
    from reference.fuselage_harmonics import FuselageHarmonics

    harm = FuselageHarmonics(case_03.fuselage.state_space, 4, case_03.params.Omega, 1)
    spec = ControlSpec().resolved(harm)
    prob = CoupledProblem(case_03.model, case_03.params, FlightCondition, harm, 6, 40, None,
                          spec)
    rng = np.random.default_rng(1)
    c = case_03.isolated.periodic.with_harmonics(6).coefficients
    f = baseline_03.hub_load_coefficients[:3]
    x = prob.pack(c, case_03.isolated.trim_vector, f, 100.0 * rng.standard_normal((2, 4)))
    jac = prob.jacobian(x)
    fd = np.empty_like(jac)
    for j in range(x.size):
        xp, xm = x.copy(), x.copy()
        xp[j] += 1e-6
        xm[j] -= 1e-6
        fd[:, j] = (prob.residual(xp) - prob.residual(xm)) / 2e-6
    assert np.abs(jac - fd).max() < 1e-5 * np.abs(fd).max()


def test_harmonic_convergence_baseline(case_03, baseline_03):
    """Raising N_H 12 -> 16, N_f 2 -> 3 changes every significant Nb/rev amplitude < 0.1 %."""
    for opt in (CoupledOptions(n_harmonics=16), CoupledOptions(n_fuselage_harmonics=3)):
        other = solve_coupled(case=case_03, options=opt)
        key, rel = _worst(baseline_03.amplitudes(), other.amplitudes())
        assert rel < 1e-3, (opt, key, rel)


def test_fuselage_mode_convergence_baseline(case_03, baseline_03):
    """Raising the fuselage elastic modes N_e by 10 changes the baseline amplitudes < 0.1 %."""
    n_e = len(case_03.fuselage.frequencies_hz) - 6
    case = ReferenceCase(case_03.params, case_03.model, case_03.isolated,
                         build_case(0.3, n_elastic_modes=n_e + 10).fuselage, 0.0,
                         case_03.interface_mass)
    other = solve_coupled(case=case)
    key, rel = _worst(baseline_03.amplitudes(), other.amplitudes())
    assert rel < 1e-3, (key, rel)


def test_harmonic_convergence_controlled(case_03, controlled_03):
    """Controlled case: N_H and N_f converged to 0.1 % (the regulated leg forces are ~0 and
    are checked by their own test)."""
    for opt in (CoupledOptions(n_harmonics=16), CoupledOptions(n_fuselage_harmonics=3)):
        other = solve_coupled(case=case_03, options=opt, control=ControlSpec())
        key, rel = _worst(controlled_03.amplitudes(), other.amplitudes(), skip=("leg_force",))
        assert rel < 1e-3, (opt, key, rel)


def test_coupled_trim_close_to_isolated_and_balanced(baseline_03, case_03):
    """The coupled trim differs from the isolated-rotor trim by a small amount (< 0.02 deg,
    < 0.1 % in inflow) and its mean hub loads satisfy the propulsive trim equations."""
    from fmus.rotor.trim import equilibrium_residual

    d = baseline_03.trim_vector - baseline_03.isolated_trim_vector
    assert np.abs(np.degrees(d[1:])).max() < 0.02
    assert abs(d[0]) < 1e-3 * baseline_03.isolated_trim_vector[0]
    _, _, _, _, a, ph = baseline_03.trim_vector
    mean = baseline_03.hub_load_coefficients[0]
    assert np.abs(equilibrium_residual(mean, a, ph, case_03.params)).max() < 1e-9


def test_coupled_trim_tends_to_isolated_on_a_rigid_massive_airframe(case_03):
    """The difference comes from the hub motion: with the fuselage's compliance scaled by 1e-6
    the coupled trim equals the isolated one to 1e-5 deg."""
    ss = case_03.fuselage.state_space
    stiff = dataclasses.replace(ss, B=ss.B * 1e-6, D=ss.D * 1e-6)
    fus = type("F", (), {"state_space": stiff})()
    case = ReferenceCase(case_03.params, case_03.model, case_03.isolated, fus, 0.0,
                         case_03.interface_mass)
    s = solve_coupled(case=case)
    d = np.degrees(s.trim_vector[1:] - s.isolated_trim_vector[1:])
    assert np.abs(d).max() < 1e-5


def test_fixed_trim_mode_holds_isolated_controls(case_03, baseline_03):
    """Fixed controls (the co-simulation's set-up) keep the isolated trim and give Nb/rev
    amplitudes within 0.2 % of the coupled trim."""
    s = solve_coupled(case=case_03, options=CoupledOptions(trim="fixed"))
    np.testing.assert_array_equal(s.trim_vector, s.isolated_trim_vector)
    key, rel = _worst(baseline_03.amplitudes(), s.amplitudes())
    assert rel < 2e-3, (key, rel)


def test_controlled_zeroes_leg_forces(baseline_03, controlled_03):
    """Leg-force regulation: Nb/rev leg forces vanish; the blades' own Nb/rev hub loads change
    little (documented), the actuators work."""
    legs = np.array(controlled_03.summary_block()["actuators"]["leg_force_N"])
    legs0 = np.array(baseline_03.summary_block()["actuators"]["leg_force_N"])
    assert legs.max() < 1e-9 * legs0.max()
    assert np.abs(controlled_03.actuator_phasors).min() > 100.0
    b0 = np.hypot(*baseline_03.blade_load_coefficients[1:3])
    b1 = np.hypot(*controlled_03.blade_load_coefficients[1:3])
    assert np.all(np.abs(b1 - b0) < 0.5 * np.maximum(b0, 0.05 * b0.max()))


def test_sensor_regulation_meets_imp_condition(case_03, baseline_03):
    """Sensor regulation: G_d^H W Y + R U = 0 for the actual coupled sensor phasors, and the
    weighted sensor response falls below the baseline's."""
    sensors = ("pilot.az", "midcabin.az", "rearcabin.az", "cg.az", "pilot.ax", "cg.ay")
    s = solve_coupled(case=case_03, control=ControlSpec("sensors", sensors),
                      initial=baseline_03)
    y = np.array([s.output_phasor(n) for n in sensors])
    spec = s.control
    e = spec.design_transfer.conj().T @ spec.W @ y + spec.R @ s.actuator_phasors
    scale = np.linalg.norm(spec.design_transfer.conj().T @ spec.W @ spec.design_transfer, 2)
    assert np.abs(e).max() < 1e-8 * scale * np.abs(s.actuator_phasors).max()
    y0 = np.array([baseline_03.output_phasor(n) for n in sensors])
    assert np.linalg.norm(y) < 0.5 * np.linalg.norm(y0)


def test_result_names_follow_summary_schema(baseline_03):
    amps = baseline_03.amplitudes()
    for key in ("hub_loads_nbrev.Fx_N", "hub_loads_nbrev.Mz_Nm", "accel_nbrev_g.pilot.z",
                "accel_nbrev_g.acttip4.x", "actuators.force_N.1", "actuators.stroke_m.4"):
        assert key in amps
    block = baseline_03.summary_block()
    assert set(block) == {"hub_loads_nbrev", "accel_nbrev_g", "actuators", "tip"}
    assert baseline_03.tip_response.shape == (360, 3)


@pytest.mark.parametrize("kwargs, word", [
    ({"mu": 0.6}, "mu"), ({"mu": "x"}, "mu"),
])
def test_bad_mu(kwargs, word):
    with pytest.raises(ReferenceInputError, match=word):
        solve_coupled(**kwargs)


def test_bad_options():
    with pytest.raises(ValueError, match="n_harmonics"):
        CoupledOptions(n_harmonics=2)
    with pytest.raises(ValueError, match="n_fuselage_harmonics"):
        CoupledOptions(n_fuselage_harmonics=9)
    with pytest.raises(ValueError, match="trim"):
        CoupledOptions(trim="free")
    with pytest.raises(ValueError, match="regulated"):
        ControlSpec("forces")
    with pytest.raises(ValueError, match="sensors"):
        ControlSpec("sensors", ("pilot.az",))


def test_time_domain_rotor_on_the_hb_hub_motion_converges_to_hb(case_03, baseline_03):
    """Independent path: the rotor core's RK4 time integration (RotorSimulator), driven by the
    harmonic-balance hub motion (held over each step, at mid-step), gives Nb/rev contract hub
    loads that converge to the harmonic balance at first order in the step; the Richardson
    extrapolation of 0.5 and 0.25 deg agrees to 0.02 %."""
    from fmus.rotor import FlightCondition, RotorSimulator
    from fmus.rotor.trim import gravity_in_hub

    s = baseline_03
    lam, th0, th1c, th1s, a, ph = s.trim_vector
    flight = FlightCondition(mu=0.3, inflow=lam, theta0=th0, theta1c=th1c, theta1s=th1s,
                             gravity_hub=gravity_in_hub(a, ph, 9.80665))
    names = s.output_names
    idx = [names.index(f"hub.{q}") for q in ("x", "y", "z", "rx", "ry", "rz", "vx", "vy", "vz",
                                             "wx", "wy", "wz", "ax", "ay", "az", "alx", "aly",
                                             "alz")]
    k = np.arange(1, s.output_phasors.shape[0] + 1)

    def nbrev(deg):
        sim = RotorSimulator.from_periodic(case_03.model, flight, s.periodic, 0.0,
                                           max_step_deg=deg)
        h = np.radians(deg)
        n = int(round(360 / deg))
        out = []
        for j in range(2 * n):
            mid = (j + 0.5) * h
            hub = s.output_mean[idx] + (np.exp(1j * 4 * mid * k) @ s.output_phasors[:, idx]).real
            out.append(sim.step(h / case_03.params.Omega, np.ascontiguousarray(hub)))
        out = np.array(out[-n:])
        psi = h * (np.arange(n) + 1)
        c = 2 / n * (out * np.cos(4 * psi)[:, None]).sum(0)
        sn = 2 / n * (out * np.sin(4 * psi)[:, None]).sum(0)
        return np.hypot(c, sn)

    coarse, fine = nbrev(0.5), nbrev(0.25)
    want = s.hub_loads_nbrev
    err_c, err_f = np.abs(coarse - want) / want, np.abs(fine - want) / want
    assert err_f.max() < 0.6 * err_c.max() and err_c.max() < 5e-3
    np.testing.assert_allclose(2 * fine - coarse, want, rtol=2e-4)
