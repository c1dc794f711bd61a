"""Cross-check with a third-party master: the writer's SSPs run unchanged in OSP's libcosim and
its fixed-step (Jacobi) results equal ours."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orchestrator.master import simulate

libcosim = pytest.importorskip(
    "libcosimpy.CosimExecution",
    reason="libcosimpy is not installed (pip install libcosimpy) - no libcosim cross-check",
)


def _libcosim_run(ssp: Path, step: float, n_steps: int, signals: list[str]) -> dict:
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = libcosim.CosimExecution.from_ssp_file(str(ssp), step_size=round(step * 1e9))
    index = {info.name.decode(): info.index for info in execution.slave_infos()}
    observer = CosimObserver.create_time_series(buffer_size=n_steps + 10)
    execution.add_observer(observer)
    refs = {}
    for signal in signals:
        comp, var = signal.split(".")
        vr = next(v.reference for v in execution.slave_variables(index[comp])
                  if v.name.decode() == var)
        refs[signal] = (index[comp], vr)
        observer.start_time_series(index[comp], vr, CosimVariableType.REAL)
    assert execution.step(step_count=n_steps)
    out = {}
    for signal, (slave, vr) in refs.items():
        times, _, values = observer.time_series_real_samples(slave, vr, from_step=0,
                                                             sample_count=n_steps + 1)
        out[signal] = (np.array(times) * 1e-9, np.array(values))
    return out


@pytest.mark.parametrize("partition", ["force_motion", "motion_motion"])
def test_orchestrator_libcosim_matches_jacobi(force_motion_ssp, motion_motion_ssp, partition):
    """Same SSP (inline and .ssv parameter sets), same step: libcosim's fixed-step algorithm and
    our Jacobi master agree to rounding."""
    ssp = force_motion_ssp if partition == "force_motion" else motion_motion_ssp
    h, n = 1e-3, 300
    signals = ["Osc.x", "Osc.v", "Body.x", "Body.v"]
    theirs = _libcosim_run(ssp, h, n, signals)
    ours = simulate(ssp, n * h, h, algorithm="jacobi", log=None)
    for signal in signals:
        times, values = theirs[signal]
        assert len(values) >= n - 1
        np.testing.assert_allclose(times, ours.time[: len(times)], atol=1e-12)
        mine = ours.column(signal)[: len(values)]
        scale = np.max(np.abs(mine))
        assert np.max(np.abs(values - mine)) <= 1e-12 * scale, signal
