"""Input ramp of the rotor core and the Rotor FMU (``RotorSimulator.step(..., ramp=True)``,
parameter ``input_interpolation``): hub kinematics linear over a step.

References: the hold itself (a ramp between equal values is the hold, bit for bit), the numpy
path against the compiled one, and, for the accuracy claim, a fine-step solution of the same
prescribed hub motion: with the exact kinematics at the communication points, the step-end
hub loads converge at first order in the step with the hold and at second order with the ramp.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from fmpy import read_model_description

from fmus.rotor import BladeModel, RotorParameters, RotorSimulator
from fmus.rotor.blade_model import RotorInputError
from fmus.rotor.fmu_adapter import HUB_INPUTS, HUB_OUTPUTS
from fmus.rotor.trim import trim_rotor

# the Rotor FMU fixtures of test_rotor_fmu.py (one build and extraction per test run)
_spec = importlib.util.spec_from_file_location(
    "_rotor_fmu_fixtures", Path(__file__).with_name("test_rotor_fmu.py"))
_fmu_tests = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_fmu_tests)
rotor_fmu_and_extraction = _fmu_tests.rotor_fmu_and_extraction
rotor_fmu = _fmu_tests.rotor_fmu
unzipped = _fmu_tests.unzipped
core = _fmu_tests.core
default_trim = _fmu_tests.default_trim

HUB_NAMES = [row[0] for row in HUB_INPUTS]
LOADS = [row[0] for row in HUB_OUTPUTS]
DEG = math.pi / 180.0
PARAMS = RotorParameters()
OMEGA = PARAMS.Omega
W4 = 4.0 * OMEGA  # 4/rev [rad/s]


def hub_motion(t: float, z_amp: float = 1e-4, ry_amp: float = 4e-5) -> np.ndarray:
    """4/rev hub heave and pitch with consistent x, v, a [SI] (loads change of a few %)."""
    s, c = math.sin(W4 * t), math.cos(W4 * t)
    hub = np.zeros(18)
    hub[2], hub[8], hub[14] = z_amp * s, z_amp * W4 * c, -z_amp * W4 * W4 * s
    hub[4], hub[10], hub[16] = ry_amp * c, -ry_amp * W4 * s, -ry_amp * W4 * W4 * c
    return hub


@pytest.fixture(scope="module")
def trimmed():
    """Default rotor (mu = 0.3), its compiled and its numpy model, and the trim."""
    model = BladeModel(PARAMS)
    return SimpleNamespace(model=model, numpy_model=BladeModel(PARAMS, use_numba=False,
                                                               modes=model.modes),
                           trim=trim_rotor(PARAMS, model))


def simulator(trimmed, numpy_path: bool = False, **kwargs) -> RotorSimulator:
    model = trimmed.numpy_model if numpy_path else trimmed.model
    return RotorSimulator.from_periodic(model, trimmed.trim.flight, trimmed.trim.periodic, 0.0,
                                        **kwargs)


# ----------------------------------------------------------------------------- core
@pytest.mark.parametrize("numpy_path", [False, True])
def test_ramp_between_equal_values_is_the_hold_bitwise(trimmed, numpy_path: bool) -> None:
    """ramp=True with the held hub is the hold: outputs and state vectors bitwise."""
    h1, h2 = hub_motion(0.3 / OMEGA), hub_motion(1.1 / OMEGA)
    dt = 3.0 * DEG / OMEGA  # two RK4 sub-steps of 1.5 deg
    hold, ramp = simulator(trimmed, numpy_path), simulator(trimmed, numpy_path)
    # the hold changes the hub between calls; the ramp holds where the hub changes and ramps
    # between equal values elsewhere (the compiled path then reuses its first stage)
    plan = [(h1, False), (h1, True), (h2, False), (h2, True), (h2, True)]
    for hub, use_ramp in plan:
        a = hold.step(dt, hub)
        b = ramp.step(dt, hub, ramp=use_ramp)
        assert np.array_equal(a, b)
        assert np.array_equal(hold.state_vector, ramp.state_vector)
    # a constant hub from the start: set_held_hub, then ramps all along
    hold, ramp = simulator(trimmed, numpy_path), simulator(trimmed, numpy_path)
    ramp.set_held_hub(h1)
    for _ in range(3):
        assert np.array_equal(hold.step(dt, h1), ramp.step(dt, h1, ramp=True))
    assert np.array_equal(hold.state_vector, ramp.state_vector)
    assert hold.psi == ramp.psi


def test_ramp_numba_matches_numpy_and_reuse_is_exact(trimmed) -> None:
    """A moving ramp: compiled = numpy to 1e-12; the compiled first-stage reuse (always on
    with the ramp) gives bitwise the numbers of a run without it; the ramp is not the hold."""
    dt = 3.0 * DEG / OMEGA
    hubs = [hub_motion(k * dt) for k in range(1, 13)]
    fast, slow, fresh, hold = (simulator(trimmed), simulator(trimmed, True), simulator(trimmed),
                               simulator(trimmed))
    for sim in (fast, slow, fresh):
        sim.set_held_hub(hub_motion(0.0))
    rows = {"fast": [], "slow": [], "fresh": [], "hold": []}
    for hub in hubs:
        rows["fast"].append(fast.step(dt, hub, ramp=True))
        rows["slow"].append(slow.step(dt, hub, ramp=True))
        fresh.restore_state_vector(fresh.state_vector.copy(), fresh.state_scalars())  # no reuse
        rows["fresh"].append(fresh.step(dt, hub, ramp=True))
        rows["hold"].append(hold.step(dt, hub))
    fast_rows, slow_rows = np.array(rows["fast"]), np.array(rows["slow"])
    scale = np.abs(fast_rows).max(axis=0)
    assert np.all(np.abs(fast_rows - slow_rows) <= 1e-12 * scale)
    assert np.array_equal(fast_rows, np.array(rows["fresh"]))
    assert np.array_equal(fast.state_vector, fresh.state_vector)
    assert np.abs(fast_rows - np.array(rows["hold"]))[:, 2].max() > 2.0  # N: not the hold
    assert np.array_equal(fast.held_hub, hubs[-1])


def test_held_hub_is_read_and_set_without_stepping(trimmed) -> None:
    sim = simulator(trimmed)
    assert np.array_equal(sim.held_hub, np.zeros(18))
    loads, q, psi = sim.hub_loads.copy(), sim.q, sim.psi
    hub = hub_motion(0.2 / OMEGA)
    sim.set_held_hub(hub)
    assert np.array_equal(sim.held_hub, hub)
    assert np.array_equal(sim.hub_loads, loads) and np.array_equal(sim.q, q) and sim.psi == psi
    copy = sim.held_hub
    copy[0] = 1.0  # a copy: the simulator is not changed through it
    assert sim.held_hub[0] == hub[0]
    bad = hub.copy()
    bad[7] = math.nan
    with pytest.raises(RotorInputError, match="vy = nan is not finite"):
        sim.set_held_hub(bad)
    with pytest.raises(RotorInputError, match="valid: 18 entries"):
        sim.set_held_hub(np.zeros(17))
    assert np.array_equal(sim.held_hub, hub)
    sim.step(2.0 * DEG / OMEGA, hub_motion(0.4 / OMEGA), ramp=True)
    assert np.array_equal(sim.held_hub, hub_motion(0.4 / OMEGA))


def _run(trimmed, step_deg: float, ramp: bool, max_step_deg: float = 0.5) -> np.ndarray:
    """Step-end hub loads over one revolution, the exact kinematics at each point."""
    sim = simulator(trimmed, max_step_deg=max_step_deg)
    dt = step_deg * DEG / OMEGA
    sim.set_held_hub(hub_motion(0.0))
    return np.array([sim.step(dt, hub_motion((k + 1) * dt), ramp=ramp)
                     for k in range(round(360.0 / step_deg))])


def test_ramp_makes_the_step_end_loads_second_order(trimmed) -> None:
    """4/rev hub heave and pitch, exact kinematics at the communication points: errors of
    the step-end loads at 4, 2, 1 deg against a 0.125 deg ramp solution; observed order 1
    with the hold, 2 with the ramp (RK4 sub-steps of at most 0.5 deg: the integration error
    is negligible beside the input representation's)."""
    reference = _run(trimmed, 0.125, True, max_step_deg=0.125)[31::32]  # at every 4 deg
    orders = {}
    errors = {}
    for ramp in (False, True):
        err = []
        for step_deg in (4.0, 2.0, 1.0):
            k = round(4.0 / step_deg)
            loads = _run(trimmed, step_deg, ramp)[k - 1::k]
            err.append(np.abs(loads - reference).max(axis=0))  # per load component
        err = np.array(err)
        errors[ramp] = err
        orders[ramp] = np.log2(err[:-1] / err[1:])
    assert np.all((orders[False] > 0.85) & (orders[False] < 1.2)), orders[False]
    assert np.all((orders[True] > 1.8) & (orders[True] < 2.3)), orders[True]
    # and the ramp is the more accurate at every step (19 - 29 x at 4 deg, measured)
    assert np.all(errors[True] < 0.1 * errors[False])
    # the motion changes the loads by a few per cent (it is not lost in round-off)
    fixed = simulator(trimmed, max_step_deg=0.5)
    base = np.array([fixed.step(4.0 * DEG / OMEGA) for _ in range(90)])
    change = np.abs(reference[:, 2] - base[:, 2]).max() / np.abs(base[:, 2]).mean()
    assert 0.01 < change < 0.1


# ----------------------------------------------------------------------------- FMU
def test_rotor_fmu_declares_input_interpolation(rotor_fmu: Path) -> None:
    md = read_model_description(str(rotor_fmu))
    var = {v.name: v for v in md.modelVariables}["input_interpolation"]
    assert (var.type, var.causality, var.variability) == ("Integer", "parameter", "fixed")
    assert (var.start, var.min, var.max) == ("0", "0", "1")
    assert "step-end" in var.description and "delay of one step" in var.description


def test_rotor_fmu_bad_input_interpolation_is_refused(rotor_fmu: Path, unzipped: str) -> None:
    from fmpy.fmi1 import FMICallException

    inst = _fmu_tests.instance(rotor_fmu, unzipped, input_interpolation=2)
    inst.initialize()
    message = "input_interpolation = 2 is outside the valid range 0..1"
    assert message in inst.log.text()
    with pytest.raises(FMICallException) as failure:
        inst.step(_fmu_tests.DEFAULT_STEP)
    assert failure.value.status == 2  # fmi2Discard
    inst.close()
    # the ramp's start value must be finite: a NaN hub input at initialisation is reported
    inst = _fmu_tests.instance(rotor_fmu, unzipped, input_interpolation=1,
                               **{"hub.az": math.nan})
    inst.initialize()
    assert "hub.az = nan at the exit of initialisation is not finite" in inst.log.text()
    with pytest.raises(FMICallException) as failure:
        inst.step(_fmu_tests.DEFAULT_STEP)
    assert failure.value.status == 2
    inst.close()


def _fmu_rows(inst, dt: float, times) -> np.ndarray:
    rows = []
    for t in times:
        inst.set_values(dict(zip(HUB_NAMES, hub_motion(t), strict=True)))
        inst.step(dt)
        rows.append(inst.get(*LOADS, "psi"))
    return np.array(rows)


def test_rotor_fmu_input_interpolation_is_the_core_ramp(rotor_fmu: Path, unzipped: str,
                                                        default_trim, core) -> None:
    """input_interpolation = 1 through fmpy = the core's ramp from the inputs at the exit of
    initialisation, bitwise; 0 (default) = the hold; rollback restores the ramp's start."""
    _, model, trim = default_trim
    dt = 3.0 * DEG / OMEGA
    times = [(k + 1) * dt for k in range(30)]
    start = dict(zip(HUB_NAMES, hub_motion(0.0), strict=True))
    reference = {}
    for ramp in (False, True):
        sim = core.RotorSimulator.from_periodic(model, trim.flight, trim.periodic, 0.0)
        if ramp:
            sim.set_held_hub(hub_motion(0.0))
        reference[ramp] = np.array([np.append(sim.step(dt, hub_motion(t), ramp=ramp), sim.psi)
                                    for t in times])
    for flag in (0, 1):
        inst = _fmu_tests.instance(rotor_fmu, unzipped, input_interpolation=flag, **start)
        inst.initialize()
        rows = _fmu_rows(inst, dt, times)
        assert np.array_equal(rows, reference[bool(flag)]), flag
        if flag == 1:
            # rollback: save, ramp on, restore, the same steps again -> identical
            saved_time = inst.time
            state = inst.save_state()
            later = [saved_time + (k + 1) * dt for k in range(10)]
            first = _fmu_rows(inst, dt, later)
            inst.restore_state(state, saved_time)
            again = _fmu_rows(inst, dt, later)
            # a rejected iterate in between (other inputs), restored: still identical
            inst.restore_state(state, saved_time)
            _fmu_rows(inst, dt, [t + 0.37 * dt for t in later[:3]])
            inst.restore_state(state, saved_time)
            third = _fmu_rows(inst, dt, later)
            inst.free_state(state)
            assert np.array_equal(first, again) and np.array_equal(first, third)
        inst.close()
    assert np.abs(reference[True] - reference[False])[:, 2].max() > 2.0  # N
