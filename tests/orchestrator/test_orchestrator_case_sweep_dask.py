"""``acsr sweep --executor dask --scheduler ADDRESS`` (issue 6 item 6), on a ``LocalCluster``
of two worker processes with one thread each: the same semantics as the process pool (a failed
case loses no other, atomic folders, a rerun skips finished cases); a missing dask is one line
naming the extra."""

from __future__ import annotations

import json
import math
import sys

import pytest

from orchestrator.cli import main
from orchestrator.executors import ExecutorError, check_executor


def test_orchestrator_case_sweep_dask_missing_is_one_line(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails
    with pytest.raises(ExecutorError, match=r"needs the dask extra: pip install "
                                            r"'acsr-cosim\[dask\]'"):
        check_executor("dask", 2, "tcp://127.0.0.1:1")
    system = tmp_path / "s.ssp"
    system.write_bytes(b"")
    assert main(["sweep", "--executor", "dask", "--system", str(system), "--out",
                 str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("acsr: error: --executor dask needs the dask")
    assert main(["sweep", "--scheduler", "tcp://x:1", "--system", str(system)]) == 2
    assert "--scheduler is only used with --executor dask" in capsys.readouterr().err


def test_orchestrator_case_sweep_dask_local_cluster(dist, tmp_path):
    distributed = pytest.importorskip("dask.distributed", reason="dask[distributed] not "
                                      "installed (pip install 'acsr-cosim[dask]')")
    from orchestrator.case.runner import CaseOptions
    from orchestrator.case.sweep import run_sweep

    broken = tmp_path / "Broken.fmu"
    broken.write_bytes(b"this is not an FMU")
    out = tmp_path / "sweep"
    options = CaseOptions(step=2 * math.pi / 44.4 / 24, max_revs=3, min_revs=3, plots=False,
                          csv=False, progress=False)
    lines: list[str] = []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        # flat layout: each (mu, controller) its own job, so one job fails as a whole
        result = run_sweep(dist / "acsr_bo105.ssp", out, [0.2], ["none", str(broken)],
                           options=options, executor="dask", scheduler=address,
                           log=lines.append)
        assert result["executor"] == f"Dask scheduler {address}"
        status = {c["name"]: c["status"] for c in result["cases"]}
        assert status == {"mu0.200_none": "finished", "mu0.200_Broken": "failed"}
        assert "not an FMU" in (out / "mu0.200_Broken.failed.txt").read_text()
        summary = json.loads((out / "mu0.200_none" / "summary.json").read_text())
        assert summary["case"]["controller"] == "none" and summary["case"]["mu"] == 0.2
        assert not [p for p in out.iterdir() if p.name.startswith(".")]
        # rerun on the same cluster: the finished case is skipped
        again = run_sweep(dist / "acsr_bo105.ssp", out, [0.2], ["none", str(broken)],
                          options=options, executor="dask", scheduler=address, log=lines.append)
    status = {c["name"]: c["status"] for c in again["cases"]}
    assert status["mu0.200_none"].startswith("skipped") and status["mu0.200_Broken"] == "failed"
    assert "  mu0.200_none: finished before, skipped" in lines
