"""The methods behind ``acsr bench case`` (not timed tests: the figures come from the command).

* the call log sees exactly the FMI calls the master makes (counts against the run's own
  statistics), and their bare replay runs them again in the same number;
* the peak memory of a child process is its own ``ru_maxrss`` (a child that touches 160 MB
  reports at least that, and not the parent's).
"""

from __future__ import annotations

import sys

import pytest

from orchestrator.benchmark import run_child_json
from orchestrator.case.bench import _CallLog, _replay
from orchestrator.master import Master, MasterOptions


@pytest.mark.parametrize("algorithm", ["jacobi", "iterative"])
def test_orchestrator_bench_case_call_log_counts_every_fmi_call(gain2_ssp, algorithm):
    options = MasterOptions(step=1e-3, algorithm=algorithm, estimate_loop_gain=False)
    with Master(gain2_ssp, options, log=None) as master:
        master.run(0.02)
        snapshot = master.snapshot()
        log = _CallLog(master.units)
        log.install()
        try:
            result = master.run(0.07)
        finally:
            log.remove()
        assert "do_step" not in vars(master.units[0])  # the wrappers are gone
        stats = result.stats
        n_units = len(master.units)
        for unit in master.units:
            steps = log.counts[(unit.name, "do_step")]
            if algorithm == "jacobi":
                assert steps == stats.steps
                assert log.counts[(unit.name, "get_state")] == 0
            else:  # every iteration steps every unit; one rollback per extra iteration
                assert steps == stats.iterations_total
                assert log.counts[(unit.name, "set_state")] == stats.rollbacks
                assert log.counts[(unit.name, "get_state")] == stats.steps
                assert log.counts[(unit.name, "free_state")] == stats.steps
            assert log.counts[(unit.name, "set_inputs")] == steps
            assert log.counts[(unit.name, "get_outputs")] == steps
        assert len(log.calls) == sum(log.counts.values())
        if algorithm == "iterative":
            assert stats.iterations_total > stats.steps  # loop gain 2: it does iterate
        master.restore(snapshot)
        assert _replay(master.units, log.calls) > 0.0
        assert len([c for c in log.calls if c[0] == "do_step"]) == n_units * (
            stats.steps if algorithm == "jacobi" else stats.iterations_total)
        master.free_snapshot(snapshot)


def test_orchestrator_bench_case_peak_memory_is_the_childs():
    code = ("import numpy as np, json; from orchestrator.benchmark import own_peak_rss_kb; "
            "a = np.ones(20_000_000); "
            "print('RESULT ' + json.dumps({'sum': float(a.sum()), "
            "'peak_rss_kb': own_peak_rss_kb()}))")
    result, maxrss_kb = run_child_json([sys.executable, "-c", code], 120, "memory child")
    assert result == {"sum": 2e7}
    # 160 MB of float64 touched, plus the interpreter and numpy; the child's own high-water
    # mark, not ru_maxrss, which includes this (possibly large) test worker's size at the fork
    assert 160.0 <= maxrss_kb / 1024 < 400.0
    with pytest.raises(RuntimeError, match="failed .exit 3.: boom"):
        run_child_json([sys.executable, "-c", "import sys; sys.exit('boom') if 0 else "
                        "(print('boom', file=sys.stderr), sys.exit(3))"], 60, "failing child")
