"""The master-overhead benchmark runs and measures plausible numbers (not a timed test: the
limits are loose sanity bounds; the figures go to the docs from `acsr bench master`)."""

from __future__ import annotations

import numpy as np

from orchestrator.benchmark import measure_noop_loop, measure_overhead


def test_orchestrator_benchmark_overhead(force_motion_ssp):
    """Master and bare FMI loop both measured; the bookkeeping is a small part of a step."""
    r = measure_overhead(force_motion_ssp, 1e-3, n_steps=300, repeats=3, algorithm="jacobi")
    assert r["fmus"] == 2
    assert np.isfinite(r["overhead_step_s"])
    assert 0.0 < r["fmi_calls_step_s"] < 3.0 * r["master_step_s"]  # loose: shared machine
    noop = measure_noop_loop(force_motion_ssp, 1e-3, "gauss-seidel", n_steps=500, repeats=3)
    assert 0.0 < noop < 1e-4
