"""The case layer's numerics against closed forms: Nb/rev phasors, the steady-state test,
the actuator power definitions, parsing of sweep specifications.  No FMU is involved."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.case.description import FUSELAGE, ROTOR, STATIONS
from orchestrator.case.errors import CaseError
from orchestrator.case.harmonics import harmonic_phasors
from orchestrator.case.runner import steps_per_revolution
from orchestrator.case.steady_state import ConvergenceMonitor
from orchestrator.case.summary import G0, phase_block
from orchestrator.case.sweep import parse_controllers, parse_mu_list, sweep_cases


def test_orchestrator_case_phasor_of_a_sampled_harmonic():
    """A 4/rev cosine with phase, plus 1/rev, 8/rev and a mean: the 4/rev phasor is exact."""
    n = 180
    psi = 2 * np.pi * np.arange(n) / n
    x = 3.0 + 0.7 * np.cos(psi) + 2.5 * np.cos(4 * psi + 0.4) + 0.3 * np.sin(8 * psi)
    X = harmonic_phasors(x, 4)
    assert abs(X) == pytest.approx(2.5, rel=1e-12)
    assert np.angle(X) == pytest.approx(0.4, abs=1e-12)
    with pytest.raises(ValueError, match="harmonic = 90 is outside the valid range 1..89"):
        harmonic_phasors(x, 90)


def test_orchestrator_case_steady_state_sees_through_slow_transients():
    """A transient decaying by r per revolution: with r = 0.5 the test passes once the
    remaining error is small; with r = 0.98 (a lightly damped mode) the revolution-to-revolution
    change drops below the tolerance long before the error does, and the extrapolated estimate
    keeps the test from passing until the true error is below the tolerance too."""
    rtol = 1e-3
    for r in (0.5, 0.98):
        monitor = ConvergenceMonitor([0, 0], rtol=rtol, confirm=2)
        final = np.array([1.0 + 0.5j, 0.4])
        k = 0
        while True:
            k += 1
            value = final + 0.5 * r**k * np.array([1.0, 1j])
            if monitor.update(value):
                break
            assert k < 2000
        true_error = np.max(np.abs(value - final) / np.maximum(np.abs(final), 0.05 * 1.118))
        assert true_error <= rtol
        change = 0.5 * r**k * (1 - r) / 0.4  # what a plain change test would have seen
        if r > 0.9:
            assert change < 0.05 * rtol  # a change test would have stopped far too early
    never = ConvergenceMonitor([0], rtol=rtol)
    for k in range(50):  # undamped beat: does not decay, never converged
        assert not never.update(np.array([1.0 + 1e-2 * math.sin(0.7 * k)]))


def _revolutions_to_pass(monitor: ConvergenceMonitor, sequence, limit: int = 2000) -> int:
    for k in range(1, limit):
        if monitor.update(sequence(k)):
            return k
    raise AssertionError("the steady-state test never passed")


def test_orchestrator_case_steady_state_oscillating_transient_stops_when_error_is_small():
    """A transient that rotates the phasor (complex multiplier 0.9 e^(1.2 i), a mode 0.19/rev
    off the harmonic): the test passes only once the true error is below the tolerance, and
    within two revolutions (+ confirm) of that; a modulus-only estimate d |lam| / (1 - |lam|)
    would still read about 10x the true error there."""
    rtol, lam = 1e-3, 0.9 * np.exp(1.2j)
    final = np.array([2.0 + 1.0j, -0.5])

    def seq(k):
        return final + 0.3 * lam**k * np.array([1.0, 0.5j])

    k = _revolutions_to_pass(ConvergenceMonitor([0, 0], rtol=rtol, confirm=1), seq)
    scale = np.maximum(np.abs(final), 0.05 * np.abs(final).max())
    true_error = np.max(np.abs(seq(k) - final) / scale)
    assert true_error <= rtol
    first_ok = next(j for j in range(1, k + 1)
                    if np.max(np.abs(seq(j) - final) / scale) <= rtol)
    assert k <= first_ok + 2
    d = np.abs(seq(k) - seq(k - 1)) / scale
    assert np.max(d * abs(lam) / (1 - abs(lam))) > 5 * true_error


def test_orchestrator_case_steady_state_two_beating_modes_and_noise():
    """Two decaying modes of similar size beat (the two-point ratio of the moduli exceeds 1 on
    many revolutions): the windowed fit still passes, with the true error below the
    tolerance.  Changes at the noise floor (1e-4 of the tolerance, not contracting) pass;
    an undamped mode never does."""
    rtol = 2e-3
    final = np.array([1.0 + 0.0j])

    def seq(k):
        return final + 0.2 * (0.85**k * np.exp(0.5j * k) + 0.84**k * np.exp(-0.6j * k))

    d = [abs(seq(k) - seq(k - 1))[0] for k in range(1, 40)]
    assert sum(b > a for a, b in zip(d, d[1:], strict=False)) >= 5  # jittery changes
    k = _revolutions_to_pass(ConvergenceMonitor([0], rtol=rtol), seq)
    assert abs(seq(k) - final)[0] <= rtol
    rng = np.random.default_rng(1)
    noisy = ConvergenceMonitor([0], rtol=rtol)
    k = _revolutions_to_pass(noisy, lambda k: final + 1e-4 * rtol * rng.standard_normal())
    assert k <= 5
    undamped = ConvergenceMonitor([0], rtol=rtol)
    for k in range(1, 300):
        assert not undamped.update(final + 1e-2 * np.exp(0.3j * k))


def test_orchestrator_case_steady_state_rejects_bad_options():
    with pytest.raises(ValueError, match="rtol = 0 is outside the valid range"):
        ConvergenceMonitor([0], rtol=0)
    with pytest.raises(ValueError, match="confirm = 0 is outside the valid range"):
        ConvergenceMonitor([0], confirm=0)
    with pytest.raises(ValueError, match="window = 0 is outside the valid range"):
        ConvergenceMonitor([0], window=0)
    with pytest.raises(ValueError, match="noise_fraction = 2 is outside the valid range"):
        ConvergenceMonitor([0], noise_fraction=2)


def test_orchestrator_case_phase_block_power_and_amplitudes():
    """Synthetic revolution: the block's amplitudes, the paper's power F Nb Omega W and the true
    mean power equal the closed forms; the mean power also equals mean(F * d_dot) computed
    from the time signals by finite differences (independent of the phasor formula)."""
    nb, omega, radius, n = 4, 44.4, 4.91, 720
    t = np.arange(n) * 2 * np.pi / omega / n
    w = nb * omega
    cols = {}
    for st in STATIONS:
        for k, ax in enumerate("xyz"):
            cols[f"{FUSELAGE}.{st}.a{ax}"] = (0.1 * (k + 1)) * G0 * np.cos(w * t + k)
    for k, name in enumerate(("Fx", "Fy", "Fz", "Mx", "My", "Mz")):
        cols[f"{ROTOR}.hub.{name}"] = 100.0 + (k + 1) * 50.0 * np.sin(w * t)
    amps, strokes, phases = [1000.0, 2000.0, 0.0, 500.0], [1e-4, 2e-4, 3e-4, 0.0], [0.3, -1.0,
                                                                                   0.5, 2.0]
    for i in range(4):
        cols[f"{FUSELAGE}.act.u{i + 1}"] = amps[i] * np.cos(w * t)
        cols[f"{FUSELAGE}.act.d{i + 1}"] = 0.01 + strokes[i] * np.cos(w * t + phases[i])
    cols[f"{ROTOR}.tip.w"] = radius * (0.05 + 0.01 * np.cos(omega * t))
    cols[f"{ROTOR}.tip.v"] = radius * 0.002 * np.ones(n)
    cols[f"{ROTOR}.tip.phi"] = -0.01 + 0.002 * np.sin(omega * t)
    block = phase_block(cols, nb, omega, radius)
    assert block["accel_nbrev_g"]["pilot"]["z"] == pytest.approx(0.3, rel=1e-12)
    assert block["hub_loads_nbrev"]["Mz_Nm"] == pytest.approx(300.0, rel=1e-12)
    act = block["actuators"]
    np.testing.assert_allclose(act["force_N"], amps, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(act["stroke_m"], strokes, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(act["power_W"], np.array(amps) * w * np.array(strokes),
                               rtol=1e-12, atol=1e-9)
    closed = [-0.5 * a * s * w * math.sin(p) for a, s, p in zip(amps, strokes, phases,
                                                                  strict=True)]
    np.testing.assert_allclose(act["power_mean_W"], closed, rtol=1e-10, atol=1e-9)
    for i in range(4):
        f = cols[f"{FUSELAGE}.act.u{i + 1}"]
        d = cols[f"{FUSELAGE}.act.d{i + 1}"]
        d_dot = (np.roll(d, -1) - np.roll(d, 1)) / (2 * (t[1] - t[0]))  # periodic
        assert np.mean(f * d_dot) == pytest.approx(act["power_mean_W"][i], rel=1e-3, abs=1e-6)
    assert act["power_total_W"] == pytest.approx(sum(act["power_W"]))
    assert block["tip"]["w_over_R"]["mean"] == pytest.approx(0.05, rel=1e-12)
    assert block["tip"]["w_over_R"]["peak_to_peak"] == pytest.approx(0.02, rel=1e-4)
    assert block["tip"]["phi_rad"]["mean"] == pytest.approx(-0.01, rel=1e-9)
    # with the Rotor's contract loads loads.* (F_blades + M_r a_hub) present, the summary's hub
    # loads are those, not the interface loads hub.* (which depend on the interface mass)
    for k, name in enumerate(("Fx", "Fy", "Fz", "Mx", "My", "Mz")):
        cols[f"{ROTOR}.loads.{name}"] = (k + 1) * 70.0 * np.cos(w * t)
    block = phase_block(cols, nb, omega, radius)
    assert block["hub_loads_nbrev"]["Mz_Nm"] == pytest.approx(420.0, rel=1e-12)
    assert block["hub_loads_nbrev"]["Fx_N"] == pytest.approx(70.0, rel=1e-12)


def test_orchestrator_case_sweep_specifications():
    assert parse_mu_list("0.1:0.4:0.05") == [0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4]
    assert parse_mu_list("0.3") == [0.3]
    assert parse_mu_list("0,0.5") == [0.0, 0.5]
    with pytest.raises(CaseError, match="mu = 0.6 is outside the valid range 0..0.5"):
        parse_mu_list("0.2:0.6:0.4")
    with pytest.raises(CaseError, match="is not START:STOP:STEP"):
        parse_mu_list("a:b")
    assert parse_controllers("none, imp,acsr") == ["none", "imp", "acsr"]
    with pytest.raises(CaseError, match="unknown controller 'pid'"):
        parse_controllers("imp,pid")
    names = [c.name for c in sweep_cases([0.1, 0.3], ["none", "my/Ctrl.fmu"])]
    assert names == ["mu0.100_none", "mu0.100_Ctrl", "mu0.300_none", "mu0.300_Ctrl"]


def test_orchestrator_case_step_must_divide_the_revolution():
    omega = 44.4
    period = 2 * math.pi / omega
    assert steps_per_revolution(period / 360, omega) == 360
    with pytest.raises(CaseError, match="must divide the revolution"):
        steps_per_revolution(1e-3, omega)
    with pytest.raises(CaseError, match="outside the valid range"):
        steps_per_revolution(-1.0, omega)


def test_orchestrator_case_mu_list_reversed_range_names_the_rule():
    """A reversed or zero-step range says so (it used to be reported as a malformed list)."""
    assert parse_mu_list("0.1:0.2:0.05") == [0.1, 0.15, 0.2]
    for spec in ("0.4:0.1:0.05", "0.1:0.4:0"):
        with pytest.raises(CaseError, match="need START <= STOP and STEP > 0"):
            parse_mu_list(spec)
    with pytest.raises(CaseError, match="is not START:STOP:STEP"):
        parse_mu_list("0.1:0.4")


def test_orchestrator_case_interface_mass_option():
    """``CaseOptions.interface_mass``: the two cuts or None; anything else names the option."""
    from orchestrator.case.runner import INTERFACE_MASS_FLAGS, CaseOptions

    assert INTERFACE_MASS_FLAGS == {"instantaneous": 1, "rigid": 2}
    for value in (None, "instantaneous", "rigid"):
        CaseOptions(interface_mass=value).validate()
    with pytest.raises(ValueError, match="interface_mass"):
        CaseOptions(interface_mass="elastic").validate()


def test_orchestrator_case_input_interpolation_option():
    """``CaseOptions.input_interpolation``: auto is ramp with the iterative scheme and hold
    with the explicit ones; ramp with an explicit scheme, or an unknown value, names the
    option; both FMUs get the same ``input_interpolation`` flag."""
    from orchestrator.case.runner import (
        CaseOptions,
        fuselage_interface_values,
        resolved_input_interpolation,
        rotor_interface_values,
    )

    assert resolved_input_interpolation(CaseOptions()) == "ramp"
    assert resolved_input_interpolation(CaseOptions(algorithm="jacobi")) == "hold"
    assert resolved_input_interpolation(CaseOptions(input_interpolation="hold")) == "hold"
    # coarser than 2.5 deg the ramped coupling diverges: auto holds there, ramp is honoured
    assert resolved_input_interpolation(CaseOptions(steps_per_rev=144)) == "ramp"  # 2.5 deg
    assert resolved_input_interpolation(CaseOptions(steps_per_rev=120)) == "hold"  # 3 deg
    assert resolved_input_interpolation(CaseOptions(steps_per_rev=120,
                                                    input_interpolation="ramp")) == "ramp"
    assert rotor_interface_values(CaseOptions()) == {"input_interpolation": 1}
    assert rotor_interface_values(CaseOptions(interface_mass="rigid",
                                              input_interpolation="hold")) == {
        "input_interpolation": 0, "interface_mass": 2}
    assert fuselage_interface_values(CaseOptions(algorithm="gauss-seidel")) == {
        "input_interpolation": 0}
    for value in ("auto", "ramp", "hold"):
        CaseOptions(input_interpolation=value).validate()
    with pytest.raises(ValueError, match="input_interpolation = 'spline'"):
        CaseOptions(input_interpolation="spline").validate()
    with pytest.raises(ValueError, match="needs algorithm = 'iterative'"):
        CaseOptions(input_interpolation="ramp", algorithm="jacobi").validate()


def test_orchestrator_case_continuous_accelerations_from_displacements_and_velocities():
    """A station's acceleration ``a = A cos(w t + p)`` plus a staircase-like high harmonic near
    the sampling rate: the summary prefers displacement columns, whose amplitude
    ``(Nb Omega)^2 |X|`` equals ``A`` exactly for the pure harmonic; with a 176/rev
    disturbance of equal acceleration amplitude ratio the displacement basis aliases
    (176/4)^2 times less than the acceleration samples and 176/4 times less than the
    velocities (closed forms of the aliasing at 180 samples per revolution)."""
    from orchestrator.case.harmonics import continuous_acceleration_phasors
    from orchestrator.case.summary import (
        ACCEL_CONTINUOUS,
        ACCEL_CONTINUOUS_DISPLACEMENT,
        ACCEL_SAMPLES,
        station_motion_basis,
    )

    nb, omega, n = 4, 44.4, 180
    t = np.arange(n) * 2 * np.pi / omega / n
    w, wh = nb * omega, (n - nb) * omega  # the 176/rev component aliases onto 4/rev
    amp, eps = 2.0, 0.01  # m/s^2; the 176/rev acceleration relative to the 4/rev one
    acc = amp * np.cos(w * t + 0.3) + eps * amp * np.cos(wh * t)
    vel = amp / w * np.sin(w * t + 0.3) + eps * amp / wh * np.sin(wh * t)
    dis = -amp / w**2 * np.cos(w * t + 0.3) - eps * amp / wh**2 * np.cos(wh * t)
    err_a = abs(abs(harmonic_phasors(acc, nb)) - amp)
    err_v = abs(abs(continuous_acceleration_phasors(vel, nb, omega, "velocity")) - amp)
    err_x = abs(abs(continuous_acceleration_phasors(dis, nb, omega, "displacement")) - amp)
    ratio = (n - nb) / nb
    assert err_a == pytest.approx(eps * amp, rel=0.05)
    assert err_v == pytest.approx(eps * amp / ratio, rel=0.05)
    assert err_x == pytest.approx(eps * amp / ratio**2, rel=0.05)
    with pytest.raises(ValueError, match="kind = 'jerk'"):
        continuous_acceleration_phasors(dis, nb, omega, "jerk")
    # the basis the summary picks
    cols = {f"{FUSELAGE}.{st}.a{ax}": acc for st in STATIONS for ax in "xyz"}
    assert station_motion_basis(cols)[0] == ACCEL_SAMPLES
    cols.update({f"{FUSELAGE}.{st}.v{ax}": vel for st in STATIONS for ax in "xyz"})
    assert station_motion_basis(cols)[0] == ACCEL_CONTINUOUS
    cols.update({f"{FUSELAGE}.{st}.{ax}": dis for st in STATIONS for ax in "xyz"})
    assert station_motion_basis(cols) == (ACCEL_CONTINUOUS_DISPLACEMENT, "displacement", "")


def test_orchestrator_case_drift_free_phasor_removes_a_slow_transient():
    """A periodic signal of 4/rev multiples (with a 176/rev alias) has the plain DFT's phasor
    to 1e-12; adding a slow exponential transient (decay 0.184 1/s over one revolution of
    0.14 s, 50 times the 4/rev amplitude) shifts the plain DFT's phasor by several per cent
    and the drift-free one by under 1e-4 of the amplitude."""
    from orchestrator.case.harmonics import drift_free_phasors

    n, omega = 180, 44.4
    t = np.arange(n) * 2 * np.pi / omega / n
    periodic = (1e-5 * np.cos(4 * omega * t + 0.7) + 3e-6 * np.sin(8 * omega * t)
                + 1e-7 * np.cos(176 * omega * t) + 2e-6)
    X = complex(harmonic_phasors(periodic, 4))
    assert abs(complex(drift_free_phasors(periodic, 4)) - X) < 1e-12 * abs(X)
    slow = 5e-4 * np.exp(-0.184 * (t + 3.0))
    plain = complex(harmonic_phasors(periodic + slow, 4))
    drift_free = complex(drift_free_phasors(periodic + slow, 4))
    assert abs(plain - X) > 0.02 * abs(X)
    assert abs(drift_free - X) < 1e-4 * abs(X)
    with pytest.raises(ValueError, match="harmonic = 50"):
        drift_free_phasors(periodic, 50)


def test_orchestrator_case_retrim_options_bind_fixed_controls_and_the_balance():
    """``rotor_controls`` binds the Rotor's fixed controls (trim off) and
    ``fuselage_trim_loads`` the Fuselage's balance; wrong sizes or non-finite values name the
    option; the held trim vector is read back from a summary's trim block."""
    from orchestrator.case.description import TRIM_LOADS
    from orchestrator.case.runner import (
        ROTOR_CONTROL_NAMES,
        CaseOptions,
        fuselage_interface_values,
        rotor_interface_values,
    )
    from orchestrator.case.verify import cosim_trim_vector

    controls = (0.24, 0.033, -0.149, 0.16, 0.0099)
    loads = (40.0, 150.0, 21000.0, 220.0, 85.0, -6300.0)
    options = CaseOptions(rotor_controls=controls, fuselage_trim_loads=loads)
    options.validate()
    rotor = rotor_interface_values(options)
    assert rotor["trim"] is False
    assert [rotor[n] for n in ROTOR_CONTROL_NAMES] == list(controls)
    fuselage = fuselage_interface_values(options)
    assert [fuselage[n] for n in TRIM_LOADS] == list(loads)
    assert "trim" not in rotor_interface_values(CaseOptions())
    with pytest.raises(ValueError, match="rotor_controls"):
        CaseOptions(rotor_controls=controls[:4]).validate()
    with pytest.raises(ValueError, match="fuselage_trim_loads"):
        CaseOptions(fuselage_trim_loads=(*loads[:5], float("inf"))).validate()
    summary = {"trim": {"lambda": 0.07, **{f"{n}_deg": math.degrees(v) for n, v in
                                            zip(ROTOR_CONTROL_NAMES, controls, strict=True)}}}
    np.testing.assert_allclose(cosim_trim_vector(summary), (0.07, *controls), rtol=1e-14)
