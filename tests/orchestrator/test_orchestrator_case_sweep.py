"""``acsr sweep``: one folder per (mu, blades), one baseline each, the controllers branched from
it.  Cases made to fail (a corrupt controller FMU; a 4-blade controller in a 5-blade case) are
reported one by one while the others finish; nothing half-written is left; a rerun skips the
finished cases and re-tries only the failed ones (without re-running a finished baseline)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from orchestrator.case.errors import CaseError
from orchestrator.case.sweep import (
    DEFAULT_BLADES,
    DEFAULT_CONTROLLERS,
    DEFAULT_MU,
    group_cases,
    parse_blades,
    parse_controllers,
    parse_mu_list,
    sweep_groups,
)
from orchestrator.cli import build_parser


def test_orchestrator_case_sweep_defaults_are_the_papers_study():
    args = build_parser().parse_args(["sweep"])
    assert (args.mu, args.controller, args.blades) == (DEFAULT_MU, DEFAULT_CONTROLLERS,
                                                       DEFAULT_BLADES)
    mus = parse_mu_list(args.mu)
    assert mus == [0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4]
    assert parse_controllers(args.controller) == ["none", "acsr", "imp", "hhc"]
    groups = sweep_groups(mus, parse_controllers(args.controller), parse_blades(args.blades))
    assert len(groups) == 14 and groups[0].name == "mu0.100_nb4"
    assert groups[-1].name == "mu0.400_nb5"
    assert [c.name for c in group_cases(groups[0])] == [
        "mu0.100_nb4/baseline", "mu0.100_nb4/acsr", "mu0.100_nb4/imp", "mu0.100_nb4/hhc"]
    with pytest.raises(CaseError, match="blades = 9 is outside the valid range 2..8"):
        parse_blades("4,9")
    with pytest.raises(CaseError, match="not a comma-separated list"):
        parse_blades("four")


def test_orchestrator_case_sweep_survives_failed_cases(dist, tmp_path):
    broken = tmp_path / "Broken.fmu"
    broken.write_bytes(b"this is not an FMU")
    out = tmp_path / "sweep"
    step = 2 * math.pi / 44.4 / 24
    args = [sys.executable, "-m", "orchestrator.cli", "sweep", "--mu", "0.2",
            "--controller", f"imp,{broken}", "--blades", "4,5", "--jobs", "1", "--system",
            str(dist / "acsr_bo105.ssp"), "--out", str(out), "--max-revs", "3", "--min-revs",
            "3", "--no-plots", "--no-csv", "--step", repr(step)]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=400)
    assert proc.returncode == 1, proc.stderr[-3000:]
    result = json.loads((out / "sweep.json").read_text())
    status = {c["name"]: c["status"] for c in result["cases"]}
    assert status == {"mu0.200_nb4/imp": "finished", "mu0.200_nb4/Broken": "failed",
                      "mu0.200_nb5/imp": "failed", "mu0.200_nb5/Broken": "failed"}
    assert sorted(result["failed"]) == ["mu0.200_nb4/Broken", "mu0.200_nb5/Broken",
                                        "mu0.200_nb5/imp"]
    assert "mu0.200_nb4/Broken: FAILED: CaseError: controller FMU" in proc.stdout
    assert "3 failed:" in proc.stdout
    nb5 = (out / "mu0.200_nb5" / "imp.failed.txt").read_text()
    assert "was designed for 4 blades (Nb/rev = 4/rev), the case has 5 blades" in nb5
    # the baseline ran once for the group (needed by the branch) and is kept beside it
    base = json.loads((out / "mu0.200_nb4" / "baseline" / "summary.json").read_text())
    imp = json.loads((out / "mu0.200_nb4" / "imp" / "summary.json").read_text())
    assert base["case"]["mu"] == 0.2 and base["case"]["controller"] == "none"
    assert "controlled" not in base and imp["baseline"] == base["baseline"]
    assert imp["case"]["controller"] == "imp" and "controlled" in imp
    assert imp["branch"]["baseline"] == str(out / "mu0.200_nb4" / "baseline")  # final paths
    assert not (out / "mu0.200_nb4" / "Broken").exists()
    assert not (out / "mu0.200_nb5" / "baseline").exists()  # nothing to branch: not run
    assert not [p for p in out.rglob(".*")]  # no temporary folders
    # rerun: finished cases skipped; the failed ones tried (and failing) again, no baseline rerun
    mtime = (out / "mu0.200_nb4" / "baseline" / "summary.json").stat().st_mtime_ns
    again = subprocess.run(args, capture_output=True, text=True, timeout=400)
    assert again.returncode == 1
    assert "mu0.200_nb4/imp: finished before, skipped" in again.stdout
    assert "mu0.200_nb5/imp: FAILED" in again.stdout
    result = json.loads((out / "sweep.json").read_text())
    status = {c["name"]: c["status"] for c in result["cases"]}
    assert status["mu0.200_nb4/imp"].startswith("skipped")
    assert status["mu0.200_nb4/Broken"] == "failed"
    assert (out / "mu0.200_nb4" / "baseline" / "summary.json").stat().st_mtime_ns == mtime


def test_orchestrator_case_sweep_disabled_controller_keeps_its_design_blades(dist, tmp_path):
    """A 5-blade baseline holds the controller slot with the system's 4-blade controller,
    disabled (zero commands), bound with its design's Nb (it refuses another at initialisation)."""
    import shutil

    from orchestrator.case.runner import designed_blades, disabled_controller_blades
    from orchestrator.ssp import load_system

    case = tmp_path / "case.ssp"
    shutil.copy(dist / "acsr_bo105.ssp", case)
    assert disabled_controller_blades(case, 4) is None
    assert disabled_controller_blades(case, 5) == 4
    system = load_system(case)
    try:
        ctrl = system.components["Controller"]
        assert ctrl.parameters["Nb"].value == 4 and ctrl.parameters["enabled"].value is False
        assert designed_blades(ctrl.fmu_path) == 4
    finally:
        system.close()
