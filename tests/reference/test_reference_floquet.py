"""Floquet analysis of the coupled rotor / airframe system."""

import dataclasses

import numpy as np
import pytest

from fmus.rotor import BladeModel, FlightCondition, RotorParameters
from fmus.rotor.harmonic_balance import PeriodicSolution
from reference import floquet_analysis, solve_coupled
from reference.case import ReferenceCase
from reference.floquet import isolated_blade_floquet


@pytest.fixture(scope="module")
def floquet_03(case_03, baseline_03):
    return floquet_analysis(case_03, baseline_03)


@pytest.fixture(scope="module")
def floquet_small():
    """A 4 x Nb/rev fuselage (26 modes, 1-deg RK4 steps), with the full-revolution monodromy:
    the relabelling check does not depend on the fuselage size and is 4x cheaper here."""
    from reference import CoupledOptions, build_case

    small = build_case(0.3, n_elastic_modes=26)
    sol = solve_coupled(case=small, options=CoupledOptions(trim="fixed"))
    return small, floquet_analysis(small, sol, full_revolution=True)


def test_relabelled_period_matches_full_revolution(floquet_small):
    """Multipliers over 2 pi / Nb with the blade relabelling, raised to the Nb-th power, are
    the multipliers of the full-revolution monodromy integrated without the relabelling."""
    _, fl = floquet_small
    lam4 = np.sort_complex(fl.multipliers ** 4)
    lam_full = np.sort_complex(np.linalg.eigvals(fl.full_revolution))
    np.testing.assert_allclose(np.sort(np.abs(lam4)), np.sort(np.abs(lam_full)), atol=1e-9)


def test_isolated_blade_in_vacuo_hover_gives_rotating_frequencies():
    """Independent reference: in vacuo, hover, no gravity, the isolated blade's Floquet
    exponents are -zeta w +- i w sqrt(1 - zeta^2) with the rotating natural frequencies of the
    blade-mode solver (Table 1)."""
    p = RotorParameters(rho_air=0.0, mu=0.0)
    model = BladeModel(p)
    flight = FlightCondition(mu=0.0, inflow=0.0, gravity_hub=np.zeros(3))
    periodic = PeriodicSolution(np.zeros((model.n_dof, 9)))
    ex = isolated_blade_floquet(model, flight, periodic, n_steps=360)
    m = model.modes
    freq = np.concatenate([m.flap_frequencies[:3], m.lag_frequencies[:2],
                           m.torsion_frequencies[:2]])
    zeta = np.array([p.zeta_flap] * 3 + [p.zeta_lag] * 2 + [p.zeta_torsion] * 2)
    for w, z in zip(freq, zeta, strict=True):
        sig = -z * w
        wd = w * np.sqrt(1 - z**2)
        # the exponent's imaginary part is known modulo 1/rev
        d = np.abs(ex.real - sig) + np.abs(((ex.imag - wd + 0.5) % 1.0) - 0.5)
        assert d.min() < 2e-4 * w, (w, d.min())


def test_stiff_massive_airframe_reproduces_isolated_blade(case_03, baseline_03):
    """With the fuselage compliance scaled by 1e-6 every isolated-blade exponent appears in the
    coupled analysis Nb times (one per inter-blade phase), same real part, same frequency
    modulo 1/rev."""
    ss = case_03.fuselage.state_space
    stiff = dataclasses.replace(ss, B=ss.B * 1e-6, D=ss.D * 1e-6)
    case = ReferenceCase(case_03.params, case_03.model, case_03.isolated,
                         type("F", (), {"state_space": stiff})(), 0.0,
                         case_03.interface_mass)
    sol = solve_coupled(case=case)
    fr = floquet_analysis(case, sol, state_space=stiff)
    iso = isolated_blade_floquet(case_03.model, case_03.isolated.flight,
                                 case_03.isolated.periodic, n_steps=4 * fr.n_steps)  # same step
    coupled = np.log(fr.multipliers) / fr.period
    for s in iso[iso.imag >= 0]:
        d = np.abs(coupled.real - s.real) + np.abs(((coupled.imag - s.imag + 0.5) % 1.0) - 0.5)
        assert np.sum(d < 1e-4) >= 4, (s, np.sort(d)[:5])


def test_regressive_lag_mode_identified_and_converged(case_03, baseline_03, floquet_03):
    """The soft-in-plane regressive lag mode: cyclic, lag-dominated, near 1 - w_lag per rev,
    damped; its decay rate converged in the RK4 step (default vs 1.5 x the steps per period)
    to 0.5 %."""
    lag = floquet_03.regressive_lag()
    w_lag = case_03.model.modes.lag_frequencies[0]
    assert abs(lag.frequency_per_rev - (1.0 - w_lag)) < 0.1
    assert lag.blade_phase in (1, 3)
    assert lag.decay_rate_per_s > 0.0
    fine = floquet_analysis(case_03, baseline_03,
                            n_steps=int(1.5 * floquet_03.n_steps)).regressive_lag()
    assert abs(fine.decay_rate_per_s - lag.decay_rate_per_s) < 5e-3 * lag.decay_rate_per_s
    assert all(m.decay_rate_per_s > 0 for m in floquet_03.modes)


def test_bad_steps(case_03, baseline_03, floquet_03):
    with pytest.raises(ValueError, match="n_steps"):
        floquet_analysis(case_03, baseline_03, n_steps=3)
    # fewer steps than the fuselage model's fastest eigenvalue allows: refused, not garbage
    with pytest.raises(ValueError, match=f"n_steps = 48 is outside the valid range "
                                         f"{floquet_03.n_steps}..2000"):
        floquet_analysis(case_03, baseline_03, n_steps=48)


def test_imp_loop_floquet_matches_coupled_plant_prediction(case_03, baseline_03,
                                                           controlled_03):
    """Two independent paths agree on the IMP loop's stability in the coupled system: the
    sampled-data Floquet analysis (IMP state space in the loop) and the harmonic balance's
    coupled plant ``G_c`` against the design plant ``G_d`` (first-order averaged loop, modes
    decaying at ``Re(eig(G_d^-1 G_c)) / tau``).  Checked: the same number of growing modes and,
    for the slowest, a rate within 20 %."""
    from fmus.controller import CommonParameters, DesignPlant, design_imp, regulation_problem
    from reference.coupled_plant import coupled_actuator_transfer

    plant = DesignPlant.from_model(case_03.fuselage.state_space)
    problem = regulation_problem(plant, regulated="leg_forces",
                                 common=CommonParameters(Nb=4, Omega=case_03.params.Omega))
    imp = design_imp(problem, time_constant_revs=6.0)
    fl = floquet_analysis(case_03, controlled_03, controller=imp)
    legs = tuple(f"act.f{i}" for i in range(1, 5))
    g_c = coupled_actuator_transfer(case_03, baseline_03, legs)
    g_d = controlled_03.control.design_transfer
    lam = np.linalg.eigvals(np.linalg.solve(g_d, g_c))
    tau = 6.0 * 2 * np.pi / case_03.params.Omega
    predicted = np.sort(lam.real / tau)
    growing = sorted(m.decay_rate_per_s for m in fl.modes if m.decay_rate_per_s < 0)
    assert len(growing) == int(np.sum(predicted < 0))
    if growing:
        assert abs(growing[0] - predicted[0]) < 0.2 * abs(predicted[0])


def test_floquet_step_follows_the_fuselage_model_fastest_mode(case_03, floquet_03,
                                                              floquet_small):
    """The default fuselage model (12 x Nb/rev cut-off, 97 modes) has eigenvalues that would
    make the 1-deg RK4 transition unstable; the step shrinks to keep |lambda| h <= 1.5.  A
    4 x Nb/rev model (26 modes) keeps the 1-deg step; both give the same regressive lag mode
    (its value does not depend on the fuselage truncation)."""
    from reference.floquet import MAX_OMEGA_STEP, stable_step_deg

    ss = case_03.fuselage.state_space
    step = stable_step_deg(ss, case_03.params.Omega)
    fastest = np.max(np.abs(np.linalg.eigvals(ss.A)))
    assert step < 1.0
    assert np.radians(step) / case_03.params.Omega * fastest <= MAX_OMEGA_STEP + 1e-12
    assert floquet_03.n_steps == int(np.ceil(90.0 / step - 1e-9))
    small, result = floquet_small
    assert stable_step_deg(small.fuselage.state_space, small.params.Omega) == 1.0
    assert result.n_steps == 90
    lag, lag_default = result.regressive_lag(), floquet_03.regressive_lag()
    assert lag.decay_rate_per_s == pytest.approx(lag_default.decay_rate_per_s, rel=1e-3)
    assert lag.frequency_hz == pytest.approx(lag_default.frequency_hz, rel=1e-4)
