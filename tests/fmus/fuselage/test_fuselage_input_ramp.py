"""Fuselage adapter ``input_interpolation`` (hub loads linear over a step): bitwise agreement
with the hold for constant inputs, exact integration of the piecewise-linear load, order of
the coupling error (1 held, 2 ramped), actuator forces held, rollback.

The adapter runs in process (no FMU build); the FMU-level checks of the parameter are in
``test_fuselage_fmu.py`` (its built-FMU fixture).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla
from scipy import signal

from fmus.fuselage import INPUTS, OUTPUTS, STATIONS
from fmus.fuselage import fmu_adapter as adapter
from fmus.fuselage.fmu_adapter import FuselageAdapter

OMEGA = 44.4
DEG = 2.0 * math.pi / OMEGA / 360.0  # one degree of azimuth [s]
H = 2.0 * DEG
TRIM = adapter.default_trim_loads()
N_HUB = 6


def make_adapter(mode: int, u0: np.ndarray | None = None, **parameters: float) -> FuselageAdapter:
    """An initialised in-process adapter; ``u0`` the inputs set before initialisation."""
    slave = FuselageAdapter(instance_name=f"fuselage{mode}")
    slave.set_integer([slave.variable("input_interpolation").value_reference], [mode])
    for name, value in parameters.items():
        slave.set_real([slave.variable(name).value_reference], [value])
    if u0 is not None:
        set_inputs(slave, u0)
    slave.setup_experiment(0.0)
    slave.exit_initialization_mode()
    assert slave._failure is None, slave._failure
    return slave


def set_inputs(slave: FuselageAdapter, row: np.ndarray) -> None:
    slave.set_real([slave.variable(n).value_reference for n in INPUTS], list(map(float, row)))


def run(slave: FuselageAdapter, rows: np.ndarray, h: float = H, k0: int = 0) -> np.ndarray:
    """Row n is set before step n (a step-end master: the value at t_{n+1}); outputs after."""
    out = []
    for n, row in enumerate(rows, start=k0):
        set_inputs(slave, row)
        assert slave.do_step(n * h, h)
        out.append(slave.y.copy())
    return np.array(out)


def random_inputs(n: int, seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    u = np.zeros((n, len(INPUTS)))
    u[:, :N_HUB] = TRIM + rng.normal(scale=[300.0, 200.0, 1000.0, 400.0, 600.0, 250.0],
                                     size=(n, N_HUB))
    u[:, N_HUB:] = rng.normal(scale=800.0, size=(n, 4))
    return u


# ----------------------------------------------------------------------------- hold vs ramp
@pytest.mark.parametrize("excitation", [0.0, 700.0], ids=["plain", "excited"])
def test_ramp_equals_hold_bitwise_for_constant_inputs(excitation: float) -> None:
    """Constant inputs (not the trim ones): the ramp has zero slope and the outputs are those
    of the hold bit for bit, also with the exc.* excitation on top."""
    row = np.concatenate([TRIM + [150.0, -80.0, 900.0, 40.0, -300.0, 120.0],
                          [500.0, -200.0, 0.0, 350.0]])
    rows = np.tile(row, (40, 1))
    held = run(make_adapter(0, row, **{"exc.amplitude": excitation}), rows)
    ramp = run(make_adapter(1, row, **{"exc.amplitude": excitation}), rows)
    assert np.array_equal(held, ramp)
    assert np.max(np.abs(held[:, OUTPUTS.index("pilot.az")])) > 0.0  # it moved


def test_actuator_forces_stay_held_with_the_ramp() -> None:
    """Varying actuator forces, constant hub loads: input_interpolation = 1 changes nothing
    (bitwise), i.e. act.u* stay held while the hub loads would ramp."""
    rows = random_inputs(40)
    rows[:, :N_HUB] = TRIM
    held = run(make_adapter(0), rows)
    ramp = run(make_adapter(1), rows)
    assert np.array_equal(held, ramp)
    hub_varies = random_inputs(40)
    assert not np.array_equal(run(make_adapter(0), hub_varies), run(make_adapter(1), hub_varies))


# ----------------------------------------------------------------------------- exactness
def test_ramp_integrates_the_piecewise_linear_load_exactly() -> None:
    """Random hub loads set at each communication point, linear in between, and random
    actuator forces held over each step: the adapter's outputs against scipy's lsim of the
    continuous model (linear interpolant for the hub loads and the trim term, zero-order hold
    for the actuator forces, superposed), 1e-9 of each output's largest excursion."""
    n = 60
    rows = random_inputs(n + 1)
    u0, rows = rows[0], rows[1:]
    slave = make_adapter(1, u0)
    got = run(slave, rows)
    ss = slave.ss
    nx = ss.n_states
    t = np.arange(n + 1) * H
    hub = np.vstack([u0[:N_HUB], rows[:, :N_HUB]])  # value at t_k
    ones = np.ones((n + 1, 1))
    lin = signal.StateSpace(ss.A, np.column_stack([ss.B[:, :N_HUB], ss.e]), np.zeros((1, nx)),
                            np.zeros((1, N_HUB + 1)))
    _, _, x_lin = signal.lsim(lin, np.hstack([hub, ones]), t, X0=ss.x0, interp=True)
    act = np.vstack([rows[:, N_HUB:], rows[-1:, N_HUB:]])  # held over [t_k, t_k+1]
    zoh = signal.StateSpace(ss.A, ss.B[:, N_HUB:], np.zeros((1, nx)), np.zeros((1, 4)))
    _, _, x_zoh = signal.lsim(zoh, act, t, X0=np.zeros(nx), interp=False)
    x = (x_lin + x_zoh)[1:]
    expected = x @ ss.C.T + rows @ ss.D.T + ss.y_offset  # step-end inputs in the feed-through
    rest = ss.C @ ss.x0 + ss.D @ ss.u_trim + ss.y_offset
    scale = np.max(np.abs(expected - rest), axis=0)
    assert np.min(scale) > 0.0
    error = np.max(np.abs(got - expected) / scale)
    assert error < 1e-9, error


# ----------------------------------------------------------------------------- order
def exact_sinusoid_response(ss, P: np.ndarray, w: float, h: float, n: int) -> np.ndarray:
    """Outputs at t_k = k h, k = 1..n, of the continuous model from rest at x0 driven by the
    hub loads ``trim + P [sin w t, cos w t]`` (actuators zero): the exosystem augmented with
    the model, one matrix exponential (exact to round-off)."""
    nx = ss.n_states
    G = np.zeros((nx + 3, nx + 3))
    G[:nx, :nx] = ss.A
    G[:nx, nx:nx + 2] = ss.B[:, :N_HUB] @ P
    G[:nx, nx + 2] = ss.B[:, :N_HUB] @ TRIM + ss.e
    G[nx, nx + 1] = w
    G[nx + 1, nx] = -w
    E = sla.expm(G * h)
    z = np.concatenate([ss.x0, [0.0, 1.0, 1.0]])
    y = []
    for _ in range(n):
        z = E @ z
        u = np.concatenate([TRIM + P @ z[nx:nx + 2], np.zeros(4)])
        y.append(ss.C @ z[:nx] + ss.D @ u + ss.y_offset)
    return np.array(y)


def coupling_error(mode: int, step_deg: float, P: np.ndarray, names: list[str],
                   revolutions: int = 2) -> float:
    """Largest error of the sampled outputs ``names`` against the exact continuous response,
    relative to each output's largest excursion, the hub loads set at the communication
    points from the smooth 4/rev signal (step-end values, as the iterative master)."""
    h = step_deg * DEG
    n = int(round(revolutions * 360 / step_deg))
    w = 4.0 * OMEGA
    t = np.arange(n + 1) * h
    u = np.zeros((n + 1, len(INPUTS)))
    u[:, :N_HUB] = TRIM + np.column_stack([np.sin(w * t), np.cos(w * t)]) @ P.T
    slave = make_adapter(mode, u[0])
    got = run(slave, u[1:], h)
    expected = exact_sinusoid_response(slave.ss, P, w, h, n)
    rest = slave.ss.C @ slave.ss.x0 + slave.ss.D @ slave.ss.u_trim + slave.ss.y_offset
    iy = [OUTPUTS.index(m) for m in names]
    scale = np.max(np.abs(expected[:, iy] - rest[iy]), axis=0)
    return float(np.max(np.max(np.abs(got[:, iy] - expected[:, iy]), axis=0) / scale))


#: the continuous outputs of the cabin stations and the hub, the strokes and the transmitted
#: loads (the accelerations of the light hub and of the platform are not yet asymptotic at
#: 4 deg: airframe modes up to 48/rev lie above the 45/rev Nyquist frequency of that step)
ORDER_OUTPUTS = ([f"{s}.{q}{a}" for s in STATIONS[:4] for q in ("", "v") for a in "xyz"]
                 + [f"hub.{q}" for q in ("x", "y", "z", "rx", "ry", "rz")]
                 + [f"act.d{i}" for i in range(1, 5)]
                 + [f"trans.{q}" for q in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")])


def test_ramp_makes_the_coupling_second_order() -> None:
    """A smooth 4/rev hub load (all six components) sampled at the communication points,
    steps of 4, 2 and 1 deg: the observed order of the outputs' error is about 1 held and
    about 2 ramped (it would stay 1 if the ramp were ignored)."""
    amplitudes = np.array([300.0, 200.0, 1000.0, 400.0, 600.0, 250.0])
    phases = 0.7 * np.arange(N_HUB)
    P = np.column_stack([amplitudes * np.cos(phases), amplitudes * np.sin(phases)])
    orders = {}
    errors = {}
    for mode in (0, 1):
        e = [coupling_error(mode, d, P, ORDER_OUTPUTS) for d in (4.0, 2.0, 1.0)]
        errors[mode] = e
        orders[mode] = (math.log2(e[0] / e[1]), math.log2(e[1] / e[2]))
    assert all(0.85 <= p <= 1.2 for p in orders[0]), (orders, errors)
    assert all(1.8 <= p <= 2.3 for p in orders[1]), (orders, errors)
    assert errors[1][1] < 0.1 * errors[0][1], errors  # at 2 deg the ramp is far closer


# ----------------------------------------------------------------------------- state
def test_ramp_start_is_restored_by_a_rollback() -> None:
    """Step, save, step with other inputs, restore, step again: identical outputs and modal
    state (the start of the ramp, the previous hub loads, is part of the FMU state vector)."""
    rows = random_inputs(12)
    slave = make_adapter(1, rows[0])
    # in the flat state vector (one copy per save), not deep-copied beside it
    assert np.shares_memory(slave.hub_prev, slave._flat_layout.vector)
    assert not slave._flat_layout.extra_names
    run(slave, rows[1:4])
    saved = slave._get_fmu_state()
    first = run(slave, rows[4:8], k0=4)
    x_first = slave.x.copy()
    run(slave, rows[8:12], k0=8)  # moves the ramp's start on
    slave._set_fmu_state(saved)
    assert np.array_equal(slave.hub_prev, rows[3, :N_HUB])
    again = run(slave, rows[4:8], k0=4)
    assert np.array_equal(first, again)
    assert np.array_equal(slave.x, x_first)


def test_ramp_starts_from_the_inputs_at_initialisation() -> None:
    """The first step ramps from the inputs set before the exit of initialisation."""
    rows = random_inputs(3)
    slave = make_adapter(1, rows[0])
    assert np.array_equal(slave.hub_prev, rows[0, :N_HUB])
    y_ramp = run(slave, rows[1:2])[0]
    y_held = run(make_adapter(0, rows[0]), rows[1:2])[0]
    assert not np.array_equal(y_ramp, y_held)
    # the same first step from a start at the step-end values is the hold's
    y_same = run(make_adapter(1, rows[1]), rows[1:2])[0]
    assert np.array_equal(y_same, y_held)


def test_input_interpolation_out_of_range_fails_initialisation() -> None:
    slave = FuselageAdapter(instance_name="bad")
    slave.set_integer([slave.variable("input_interpolation").value_reference], [2])
    slave.setup_experiment(0.0)
    slave.exit_initialization_mode()
    assert "input_interpolation = 2 is outside the valid range 0..1" in str(slave._failure)
    assert slave.do_step(0.0, H) is False
