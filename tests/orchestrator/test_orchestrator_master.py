"""Master algorithms on the two-DOF test system: orders, iterative convergence, loop gain 2."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.errors import FmuCallError, MasterError
from orchestrator.master import Master, MasterOptions, simulate

STEPS = (4e-3, 2e-3, 1e-3)
STOP = 1.0


def _observed_orders(systems, ssp, **options):
    errors = []
    for h in STEPS:
        result = simulate(ssp, STOP, h, log=None, **options)
        errors.append(systems.relative_error(result, systems.exact_solution(result.time)))
    errors = np.array(errors)
    return errors, np.log2(errors[:-1] / errors[1:])


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel", "iterative"])
def test_orchestrator_force_motion_first_order(systems, force_motion_ssp, algorithm):
    """Inputs held over a step (FMI 2.0, no input derivatives): every scheme is first order."""
    errors, orders = _observed_orders(systems, force_motion_ssp, algorithm=algorithm)
    assert errors[-1] < 0.02
    assert np.all((orders > 0.9) & (orders < 1.15)), (errors, orders)


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_orchestrator_extrapolation_second_order(systems, motion_motion_ssp, algorithm):
    """Motion/motion partition (no direct feedthrough): plain hold is first order, the hold at
    the step midpoint from a linear extrapolation is second order."""
    _, plain = _observed_orders(systems, motion_motion_ssp, algorithm=algorithm)
    errors, linear = _observed_orders(systems, motion_motion_ssp, algorithm=algorithm,
                                      extrapolation=1)
    assert np.all((plain > 0.9) & (plain < 1.15)), plain
    assert np.all((linear > 1.85) & (linear < 2.15)), (errors, linear)
    assert errors[-1] < 1e-4


@pytest.mark.parametrize("accelerator,hold,sweep", [
    ("iqn-ils", "end", "gauss-seidel"), ("aitken", "end", "gauss-seidel"),
    ("iqn-ils", "mid", "gauss-seidel"), ("iqn-ils", "end", "jacobi"),
    ("newton", "end", "gauss-seidel"), ("newton", "end", "jacobi"), ("newton", "mid", "jacobi")])
@pytest.mark.parametrize("partition", ["force_motion", "motion_motion"])
def test_orchestrator_iterative_matches_monolithic(systems, force_motion_ssp, motion_motion_ssp,
                                                   partition, accelerator, hold, sweep):
    """The converged iterative scheme equals the monolithic solution of the same time-discrete
    coupled problem (interface equations of every step solved directly) to 1e-6 relative."""
    h, stop = 2e-3, 0.5
    ssp = force_motion_ssp if partition == "force_motion" else motion_motion_ssp
    connections = systems.FORCE_MOTION if partition == "force_motion" else systems.MOTION_MOTION
    result = simulate(ssp, stop, h, algorithm="iterative", accelerator=accelerator, rtol=1e-10,
                      hold=hold, sweep=sweep, log=None)
    reference = systems.discrete_coupled_solution(connections, h, round(stop / h),
                                                  body_coupling=partition == "motion_motion",
                                                  hold=hold)
    sim = systems.signals(result)
    rel = np.max(np.abs(sim - reference), axis=0) / np.max(np.abs(reference), axis=0)
    assert np.all(rel < 1e-6), rel
    stats = result.stats
    assert stats.not_converged_steps == 0
    assert stats.residual_max <= 1e-9
    assert stats.rollbacks == stats.iterations_total - stats.steps
    assert stats.fmu_steps == 2 * stats.iterations_total


def test_orchestrator_iterative_midpoint_hold_second_order(systems, motion_motion_ssp):
    """The trapezoidal hold makes the iterative scheme second order where no output feeds
    through from an input (the end hold is first order, like the explicit schemes)."""
    errors, orders = _observed_orders(systems, motion_motion_ssp, algorithm="iterative",
                                      hold="mid")
    assert np.all((orders > 1.85) & (orders < 2.15)), (errors, orders)


def test_orchestrator_loop_gain_estimate(systems, force_motion_ssp, gain2_ssp):
    """Finite-difference loop gain: the rigid hub mass m_r on a body of mass m gives m_r/m = 2
    for the acceleration-force loop (Gauss-Seidel), sqrt(2) for Jacobi; without it the loop is
    weak (spring and damper forces react to motion only through the step's dynamics)."""
    lines = []
    with Master(gain2_ssp, MasterOptions(step=1e-3, algorithm="auto"), log=lines.append) as m:
        m.initialize()
        gain = m.loop_gain
        assert m.algorithm == "iterative"
    assert gain.gauss_seidel == pytest.approx(2.0, rel=0.01)
    assert gain.jacobi == pytest.approx(np.sqrt(2.0), rel=0.01)
    assert any("loop gain" in line for line in lines)
    with Master(force_motion_ssp, MasterOptions(step=1e-3), log=None) as m:
        m.initialize()
        assert m.loop_gain.gauss_seidel < 0.05
        assert m.algorithm == "gauss-seidel"


def test_orchestrator_loop_gain_two_gauss_seidel_diverges(systems, gain2_ssp):
    """Loop gain 2: plain Gauss-Seidel (and Jacobi) diverge; the default scheme converges to the
    exact solution with the heavy hub (first-order error) and to the discrete monolithic one."""
    h, stop = 1e-3, 0.5
    m_r = 2.0 * systems.BODY["m"]
    warnings = []
    for algorithm in ("gauss-seidel", "jacobi"):
        result = simulate(gain2_ssp, 0.1, h, algorithm=algorithm, log=warnings.append)
        x = result.column("Body.x")
        assert not np.all(np.isfinite(x)) or np.max(np.abs(x)) > 1e3, algorithm
    assert sum("expected to diverge" in w for w in warnings) == 2
    reference = systems.discrete_coupled_solution(systems.FORCE_MOTION, h, round(stop / h),
                                                  m_r=m_r)
    exact = systems.exact_solution(np.arange(round(stop / h) + 1) * h, m_r=m_r)
    iterations = {}
    for options in ({}, {"accelerator": "aitken"}, {"accelerator": "newton"}):  # default: IQN-ILS
        result = simulate(gain2_ssp, stop, h, log=None, **options)
        stats = result.stats
        iterations[options.get("accelerator", "iqn-ils")] = stats.iterations_total / stats.steps
        assert result.stats.algorithm == "iterative"
        assert result.stats.not_converged_steps == 0
        assert systems.relative_error(result, exact) < 0.01
        sim = systems.signals(result)
        rel = np.max(np.abs(sim - reference), axis=0) / np.max(np.abs(reference), axis=0)
        assert np.all(rel < 1e-6), (options, rel)
    # the fixed-Jacobian Newton solves this linear interface in one correction (two passes per
    # step, a third only where the finite-difference Jacobian's 1e-6 error shows at rtol 1e-8)
    assert iterations["newton"] <= 3.0 < iterations["aitken"], iterations


def test_orchestrator_parameter_binding_applied(systems, fmus, tmp_path):
    """A bound start value is visible in the recorded outputs and the connectors start from the
    FMUs' initial outputs."""
    from orchestrator.ssp import ComponentSpec, write_ssp

    comps = [ComponentSpec("Osc", fmus["osc"], {"x0": 0.0, "F0": 0.0}),
             ComponentSpec("Body", fmus["body"], {"x0": 0.02, "v0": -0.5}, parameter_file=True)]
    ssp = write_ssp(tmp_path / "bound.ssp", comps, systems.FORCE_MOTION)
    result = simulate(ssp, 0.01, 1e-3, algorithm="jacobi", log=None)
    assert result.column("Body.x")[0] == 0.02
    assert result.column("Body.v")[0] == -0.5
    assert result.column("Osc.x_hub")[0] == 0.02  # connector started from the initial output
    assert result.column("Osc.v_hub")[0] == -0.5
    assert result.column("Osc.x")[0] == 0.0


def test_orchestrator_master_options_rejected(force_motion_ssp):
    """Bad run requests end in a ValueError naming the option and its range."""
    with pytest.raises(MasterError, match="step = -0.001 s is outside the valid range"):
        MasterOptions(step=-1e-3).validate()
    with pytest.raises(MasterError, match="algorithm = 'newton' is not one of"):
        MasterOptions(step=1e-3, algorithm="newton").validate()
    with pytest.raises(MasterError, match="extrapolation = 5 is outside the valid range 0..3"):
        MasterOptions(step=1e-3, extrapolation=5).validate()
    with pytest.raises(MasterError, match="order = Osc must name every component once"):
        Master(force_motion_ssp, MasterOptions(step=1e-3, order=["Osc"]), log=None)
    with Master(force_motion_ssp, MasterOptions(step=3e-3, algorithm="jacobi"), log=None) as m:
        with pytest.raises(MasterError, match="not a positive whole number of steps"):
            m.run(0.01)


def test_orchestrator_gauss_seidel_order_matters(systems, force_motion_ssp):
    """The order is honoured: Body first differs from Osc first (both first order)."""
    a = simulate(force_motion_ssp, 0.2, 2e-3, algorithm="gauss-seidel", log=None)
    b = simulate(force_motion_ssp, 0.2, 2e-3, algorithm="gauss-seidel", order=["Body", "Osc"],
                 log=None)
    diff = np.max(np.abs(a.column("Body.x") - b.column("Body.x")))
    assert diff > 1e-6
    exact = systems.exact_solution(b.time)
    assert systems.relative_error(b, exact) < 0.05


def test_orchestrator_fmu_failure_named(systems, fmus, tmp_path):
    """An FMU that discards a step ends the run with the component, the call and the time."""
    from orchestrator.ssp import ComponentSpec, write_ssp

    comps = [ComponentSpec("Osc", fmus["osc"], dict(systems.OSC)),
             ComponentSpec("Body", fmus["body"], {"fail_at": 0.005})]
    ssp = write_ssp(tmp_path / "fail.ssp", comps, systems.FORCE_MOTION)
    for algorithm in ("jacobi", "gauss-seidel", "iterative"):
        with pytest.raises(FmuCallError, match=r"component 'Body': fmi2DoStep returned Discard "
                           r"at t = 0.005 s"):
            simulate(ssp, 0.01, 1e-3, algorithm=algorithm, log=None)


def test_orchestrator_snapshot_branches(force_motion_ssp):
    """A run continued from a snapshot repeats the original continuation exactly."""
    with Master(force_motion_ssp, MasterOptions(step=1e-3, algorithm="gauss-seidel"),
                log=None) as m:
        m.run(0.1)
        snap = m.snapshot()
        first = m.run(0.2)
        m.restore(snap)
        assert m.time == pytest.approx(0.1)
        second = m.run(0.2)
        m.free_snapshot(snap)
    assert first.stats.fmu_steps == second.stats.fmu_steps == 200
    np.testing.assert_array_equal(first.values, second.values)
    np.testing.assert_array_equal(first.time, second.time)


@pytest.mark.parametrize("algorithm,extrapolation", [("jacobi", 0), ("gauss-seidel", 0),
                                                     ("gauss-seidel", 1), ("iterative", 0)])
def test_orchestrator_linear_transformation_applied(systems, fmus, tmp_path, algorithm,
                                                    extrapolation):
    """A connection's factor and offset reach the input: end = factor * start + offset."""
    from orchestrator.ssp import ComponentSpec, Connection, write_ssp

    comps = [ComponentSpec("Body", fmus["body"], dict(BODY_FREE)),
             ComponentSpec("Osc", fmus["osc"], dict(systems.OSC))]
    conns = [Connection("Body", "x", "Osc", "x_hub", factor=2.0, offset=1e-3),
             Connection("Body", "v", "Osc", "v_hub", factor=2.0)]
    ssp = write_ssp(tmp_path / "lin.ssp", comps, conns)
    result = simulate(ssp, 0.05, 1e-3, algorithm=algorithm, extrapolation=extrapolation,
                      log=None)
    # Body is not driven (its input F is unconnected): its outputs are known in advance, and
    # with the Body first in the order Osc sees them fresh.
    x_hub, body_x = result.column("Osc.x_hub"), result.column("Body.x")
    if algorithm == "jacobi" or (algorithm == "gauss-seidel" and extrapolation == 0):
        source = body_x if algorithm == "jacobi" else np.r_[body_x[1:], body_x[-1]]
        np.testing.assert_allclose(x_hub[:-1], 2.0 * source[:-1] + 1e-3, rtol=0, atol=1e-15)
    elif algorithm == "iterative":
        np.testing.assert_allclose(x_hub[:-1], 2.0 * body_x[1:] + 1e-3, rtol=0, atol=1e-12)
    else:  # midpoint interpolation of the fresh and the previous sample
        mid = 0.5 * (body_x[1:] + body_x[:-1])
        np.testing.assert_allclose(x_hub[1:-1], 2.0 * mid[1:] + 1e-3, rtol=0, atol=1e-15)


BODY_FREE = {"m": 4.0, "k": 900.0, "c": 20.0, "x0": 0.01, "v0": 0.0}


@pytest.mark.parametrize("algorithm", ["auto", "jacobi", "gauss-seidel", "iterative"])
def test_orchestrator_single_fmu_exact(fmus, tmp_path, algorithm):
    """A system of one unconnected FMU (a damped oscillator) equals its closed-form response:
    with nothing to couple every algorithm is exact."""
    from orchestrator.ssp import ComponentSpec, write_ssp

    m, k, c, x0 = 4.0, 900.0, 20.0, 0.01
    ssp = write_ssp(tmp_path / "one.ssp", [ComponentSpec("Body", fmus["body"], {"x0": x0})], [])
    result = simulate(ssp, 0.5, 1e-3, algorithm=algorithm, log=None)
    omega, zeta = np.sqrt(k / m), c / (2.0 * np.sqrt(k * m))
    omega_d = omega * np.sqrt(1.0 - zeta**2)
    t = result.time
    exact = np.exp(-zeta * omega * t) * x0 * (np.cos(omega_d * t)
                                              + zeta * omega / omega_d * np.sin(omega_d * t))
    np.testing.assert_allclose(result.column("Body.x"), exact, rtol=0, atol=1e-12 * x0)
