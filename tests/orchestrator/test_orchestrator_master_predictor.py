"""Iterative scheme: the first-pass predictor and the Newton hot path (issue 6 performance).

The predictor changes how many passes a step needs, never the converged answer; the held rows
of explicit components keep their step-start values whatever the predictor; the Newton
correction of the hot path is the accelerator's ``next``.
"""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.coupling import (
    InterfaceNewton,
    gather_rows,
    interface_defect,
    newton_update,
    push_history,
    start_step_rows,
)
from orchestrator.errors import MasterError
from orchestrator.master import InterfaceState, Master, MasterOptions, simulate


@pytest.mark.parametrize("accelerator,rtol", [("aitken", 1e-9), ("iqn-ils", 1e-9),
                                             ("newton", 1e-6)])
def test_orchestrator_master_predictor_same_answer_fewer_passes(force_motion_ssp,
                                                                accelerator, rtol):
    """A cubic predictor gives the converged answer of the plain hold (within the interface
    tolerance) in fewer passes; a linear one lies between.  (Newton solves this linear
    interface in one correction, two passes, from any guess: it saves the passes where the
    guess already meets the tolerance.)"""
    runs = {p: simulate(force_motion_ssp, 0.3, 1e-3, algorithm="iterative",
                        accelerator=accelerator, rtol=rtol, predictor=p, log=None)
            for p in (0, 1, 3)}
    passes = {p: r.stats.iterations_total for p, r in runs.items()}
    assert passes[3] < passes[1] <= passes[0], passes
    assert passes[3] < (0.9 if accelerator == "newton" else 0.7) * passes[0], passes
    ref = runs[0]
    for p in (1, 3):
        assert runs[p].names == ref.names
        scale = np.max(np.abs(ref.values), axis=0)
        scale[scale == 0.0] = 1.0
        diff = np.max(np.abs(runs[p].values - ref.values) / scale)
        assert diff < 100 * rtol, (p, diff)
        assert runs[p].stats.not_converged_steps == 0
        assert runs[p].stats.residual_max < 10 * rtol


def test_orchestrator_master_predictor_keeps_held_rows(force_motion_ssp):
    """With every connection held (one component explicit) the iterative scheme is Jacobi,
    bit for bit, whatever the predictor: held rows are not extrapolated."""
    jacobi = simulate(force_motion_ssp, 0.05, 1e-3, algorithm="jacobi", log=None)
    for p in (0, 3):
        held = simulate(force_motion_ssp, 0.05, 1e-3, algorithm="iterative", explicit=["Osc"],
                        predictor=p, estimate_loop_gain=False, log=None)
        assert held.stats.iterations_total == held.stats.steps  # nothing to iterate
        np.testing.assert_array_equal(held.values, jacobi.values)


def test_orchestrator_master_predictor_default_and_range():
    """None follows ``extrapolation`` when it is set, else cubic; outside 0..3 is refused."""
    with pytest.raises(MasterError, match="predictor = 4 is outside the valid range 0..3"):
        MasterOptions(step=1e-3, predictor=4).validate()
    with pytest.raises(MasterError, match="predictor = -1 is outside the valid range 0..3"):
        MasterOptions(step=1e-3, predictor=-1).validate()
    assert MasterOptions(step=1e-3).predictor is None


def test_orchestrator_coupling_hot_path_kernels_match_numpy():
    """The master's compiled kernels give what the numpy expressions of the accelerator and
    the convergence test give, over scattered rows (affine connections, midpoint hold)."""
    rng = np.random.default_rng(1)
    n_y, n_in = 9, 7
    y = rng.standard_normal(n_y)
    src = rng.integers(0, n_y, n_in).astype(np.intp)
    factor, offset = rng.standard_normal(n_in), rng.standard_normal(n_in)
    start = rng.standard_normal(n_in)
    rows = np.array([5, 1, 3], dtype=np.intp)
    implied_all = y[src] * factor + offset
    for midpoint in (False, True):
        target = 0.5 * (implied_all + start) if midpoint else implied_all
        u = rng.standard_normal(n_in)
        scale = np.array([0.0, 10.0, 0.5])
        residual, implied = np.empty(3), np.empty(3)
        converged, worst = interface_defect(y, src, factor, offset, start, midpoint, u, rows,
                                            scale, 1e-6, 0.0, residual, implied)
        np.testing.assert_allclose(implied, target[rows], rtol=1e-15)
        np.testing.assert_allclose(residual, target[rows] - u[rows], rtol=1e-15)
        expected_scale = np.maximum([0.0, 10.0, 0.5], np.abs(target[rows]))
        np.testing.assert_array_equal(scale, expected_scale)
        assert not converged
        assert worst == pytest.approx(np.max(np.abs(residual) / expected_scale))
        # at the fixed point it converges
        u[rows] = target[rows]
        assert interface_defect(y, src, factor, offset, start, midpoint, u, rows, scale, 1e-12,
                                0.0, residual, implied)[0]
        # NaN never passes
        u[rows[0]] = np.nan
        converged, worst = interface_defect(y, src, factor, offset, start, midpoint, u, rows,
                                            scale, 1e-6, 0.0, residual, implied)
        assert not converged and np.isnan(worst)
        # fresh rows
        v = np.zeros(n_in)
        gather_rows(y, src, factor, offset, rows, start, midpoint, v)
        np.testing.assert_array_equal(v[rows], target[rows])
    # Newton step: u[rows] += (I - J)^-1 r equals InterfaceNewton.next
    jac = 0.9 * rng.standard_normal((3, 3)) / np.sqrt(3)
    newton = InterfaceNewton()
    newton.set_jacobian(jac)
    u = rng.standard_normal(n_in)
    h = rng.standard_normal(3)
    expected = newton.next(u[rows], h, np.ones(3))
    newton_update(newton.inverse, h - u[rows], u, rows)
    np.testing.assert_allclose(u[rows], expected, rtol=1e-14)
    # predictor: the cubic through the last four converged values, the history shifted
    history = np.zeros((4, 3))
    for value in (1.0, 2.0, 4.0, 8.0):
        u[rows] = value
        push_history(history, u, rows)
    np.testing.assert_array_equal(history[:, 0], [8.0, 4.0, 2.0, 1.0])
    weights = np.zeros((4, 4))
    weights[3] = [4.0, -6.0, 4.0, -1.0]  # cubic extrapolation one step ahead
    start_step_rows(y, src, factor, offset, u, start, rows, history, 4, weights)
    np.testing.assert_array_equal(start, implied_all)
    np.testing.assert_allclose(u[rows], 4 * 8 - 6 * 4 + 4 * 2 - 1, rtol=1e-15)
    others = np.setdiff1d(np.arange(n_in), rows)
    np.testing.assert_array_equal(u[others], implied_all[others])


@pytest.mark.parametrize("accelerator", ["newton", "aitken"])
def test_orchestrator_master_iterative_split_run_is_one_run(force_motion_ssp, accelerator):
    """The interface scales and the predictor's history carry over from one ``run`` call to
    the next and into snapshots: a run in pieces steps as the single run, in as many passes
    (before, every call restarted the scales from the current inputs and the predictor from
    the plain hold, and the pieces took more passes); the pieces' values differ only by the
    rounding of the piece start times; a continuation from a snapshot is bit for bit."""
    options = MasterOptions(step=1e-3, algorithm="iterative", accelerator=accelerator,
                            rtol=1e-7)
    with Master(force_motion_ssp, options, log=None) as master:
        whole = master.run(0.2)
    with Master(force_motion_ssp, options, log=None) as master:
        pieces = [master.run(0.01 * k) for k in range(1, 21)]
        snap = master.snapshot()
        after = master.run(0.25)
        master.restore(snap)
        again = master.run(0.25)
        master.free_snapshot(snap)
    values = np.vstack([r.values[:-1] for r in pieces] + [pieces[-1].values[-1:]])
    np.testing.assert_allclose(values, whole.values, rtol=1e-12, atol=1e-14)
    assert sum(r.stats.iterations_total for r in pieces) == whole.stats.iterations_total
    np.testing.assert_array_equal(again.values, after.values)
    assert again.stats.iterations_total == after.stats.iterations_total


def test_orchestrator_master_interface_state_relaid_by_name():
    """A new input layout (``replace_component`` with other wiring) keeps each input's scale
    and history by name; a new input starts as a hold of its current value."""
    state = InterfaceState(np.array([1.0, 2.0, 3.0]), np.array([[1.0, 2.0, 3.0],
                                                               [4.0, 5.0, 6.0]]), 2)
    new = state.relaid(["a", "b", "c"], ["c", "x", "a"], np.array([7.0, -8.0, 9.0]))
    np.testing.assert_array_equal(new.scale, [3.0, 8.0, 1.0])
    np.testing.assert_array_equal(new.history, [[3.0, -8.0, 1.0], [6.0, -8.0, 4.0]])
    assert new.samples == 2
    same = state.relaid(["a", "b", "c"], ["a", "b", "c"], np.zeros(3))
    same.scale[0] = 99.0
    assert state.scale[0] == 1.0  # an independent copy


@pytest.mark.parametrize("accelerator,degree", [("newton", 3), ("aitken", 1), ("iqn-ils", 1)])
def test_orchestrator_master_default_predictor_per_accelerator(force_motion_ssp, accelerator,
                                                               degree):
    """The default predictor is cubic for Newton (one correction removes the guess error) and
    linear for the fixed-point accelerators, which iterate from the guess (a cubic through
    loosely converged values amplified their error and made Aitken at rtol 1e-4 diverge on the
    helicopter case); the history the master keeps has ``degree + 1`` rows."""
    options = MasterOptions(step=1e-3, algorithm="iterative", accelerator=accelerator,
                            rtol=1e-6)
    with Master(force_motion_ssp, options, log=None) as master:
        master.run(0.01)
        assert master._interface.history.shape[0] == degree + 1
