"""``acsr simulate``: CSV with units, and user mistakes in one line without a traceback."""

from __future__ import annotations

import csv
import subprocess
import sys

import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.master import simulate


def test_orchestrator_cli_simulate_writes_csv(force_motion_ssp, tmp_path, capsys):
    """Every output and connected input, units in the header, values as the master computes."""
    out = tmp_path / "run" / "out.csv"
    status = main(["simulate", str(force_motion_ssp), "--stop-time", "0.05", "--step", "1e-3",
                   "--algorithm", "gauss-seidel", "--output", str(out)])
    assert status == 0
    err = capsys.readouterr().err
    assert "loop gain" in err and "gauss-seidel: 50 steps" in err
    with out.open() as handle:
        rows = list(csv.reader(handle))
    header = rows[0]
    assert header == ["time [s]", "Osc.F [N]", "Osc.x [m]", "Osc.v [m/s]", "Body.x [m]",
                      "Body.v [m/s]", "Body.a [m/s2]", "Osc.x_hub [m]", "Osc.v_hub [m/s]",
                      "Osc.a_hub [m/s2]", "Body.F [N]"]
    data = np.array(rows[1:], dtype=float)
    assert data.shape == (51, len(header))
    direct = simulate(force_motion_ssp, 0.05, 1e-3, algorithm="gauss-seidel", log=None)
    np.testing.assert_array_equal(data[:, 0], direct.time)
    np.testing.assert_array_equal(data[:, 1:], direct.values)


def test_orchestrator_cli_default_stop_time_and_stdout(force_motion_ssp, tmp_path, capsys):
    """Without --stop-time the SSP DefaultExperiment applies; without --output CSV goes to
    standard output."""
    status = main(["simulate", str(force_motion_ssp), "--step", "0.01", "--algorithm",
                   "jacobi"])
    assert status == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("time [s],")
    assert float(lines[-1].split(",")[0]) == pytest.approx(1.0)


@pytest.mark.parametrize("args,message", [
    (["missing.ssp", "--step", "1e-3"], "system file 'missing.ssp' does not exist"),
    (["{ssp}", "--step=-1e-3"], "step = -0.001 s is outside the valid range > 0"),
    (["{ssp}", "--step", "3e-3", "--stop-time", "0.01"], "not a positive whole number of steps"),
    (["{ssp}", "--step", "1e-3", "--algorithm", "newton"], "invalid choice: 'newton'"),
    (["{ssp}", "--step", "1e-3", "--order", "Osc,Osc"], "must name every component once"),
    (["{ssp}", "--step", "1e-3", "--extrapolation", "7"], "extrapolation = 7 is outside"),
    (["{ssp}"], "the following arguments are required: --step"),
])
def test_orchestrator_cli_user_errors(force_motion_ssp, tmp_path, args, message):
    """Exit status 2, one line on stderr, no traceback (in a fresh process, as a user runs it)."""
    argv = [a.replace("{ssp}", str(force_motion_ssp)) for a in args]
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "simulate", *argv],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert "Traceback" not in proc.stderr
    assert len(lines) == 1, lines
    assert lines[0].startswith("acsr: error: ")
    assert message in lines[0]


def test_orchestrator_cli_fmu_failure(systems, fmus, tmp_path):
    """A failing FMU ends `acsr simulate` in one line naming it, exit status 2."""
    from orchestrator.ssp import ComponentSpec, write_ssp

    comps = [ComponentSpec("Osc", fmus["osc"], dict(systems.OSC)),
             ComponentSpec("Body", fmus["body"], {"fail_at": 0.005})]
    ssp = write_ssp(tmp_path / "fail.ssp", comps, systems.FORCE_MOTION)
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "simulate", str(ssp),
                           "--step", "1e-3", "--stop-time", "0.01", "--algorithm", "jacobi"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last == ("acsr: error: simulation failed: component 'Body': fmi2DoStep returned "
                    "Discard at t = 0.005 s")
