"""One baseline, every controller branched from its snapshot (issue 6 item 4).

Generic layer first (the two-DOF system): ``Master.replace_component`` with a replay continues
bit for bit as if the new component had been there from the start, and refuses a replay whose
outputs differ.  Then the helicopter case: a controller branched from the shared baseline gives
exactly the numbers of a run with that controller alone (the old way), although ACSR observes
the baseline while disabled (a fresh instance at the snapshot would differ).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from orchestrator.errors import MasterError
from orchestrator.master import Master, MasterOptions
from orchestrator.results import RunResult
from orchestrator.ssp import load_system, write_ssp


def _concat(results: list[RunResult]) -> RunResult:
    """Rows of consecutive runs, step starts only (each run's end row dropped)."""
    return RunResult(np.concatenate([r.time[:-1] for r in results]), results[0].names,
                     results[0].units, np.vstack([r.values[:-1] for r in results]),
                     results[0].stats)


@pytest.mark.parametrize("algorithm", ["jacobi", "iterative"])
def test_orchestrator_case_runner_replace_component_replays_exactly(force_motion_ssp, systems,
                                                                    fmus, tmp_path, algorithm):
    h = 1e-3
    options = MasterOptions(step=h, algorithm=algorithm, estimate_loop_gain=False)
    other = systems.force_motion(fmus, tmp_path / "copy.ssp")  # same FMU, separate system
    changed = systems.force_motion(fmus, tmp_path / "m_r.ssp", m_r=0.5)  # other parameter
    with Master(force_motion_ssp, options, log=None) as master:
        first = master.run(0.1)
        snap = master.snapshot()
        reference = master.run(0.2)
        # branch: back to the snapshot, the Osc swapped for a fresh instance replayed to 0.1 s
        master.restore(snap, keep=["Osc"])
        copy = load_system(other)
        master.replace_component("Osc", copy.components["Osc"], replay=_concat([first]))
        branch = master.run(0.2)
        assert branch.names == reference.names
        assert np.array_equal(branch.values, reference.values)  # bit for bit
        # a replaced component must be named in keep
        with pytest.raises(MasterError, match="'Osc' was replaced after the snapshot"):
            master.restore(snap)
        # without the replay the new instance starts over at the snapshot: not the same run
        master.restore(snap, keep=["Osc"])
        master.replace_component("Osc", copy.components["Osc"])
        fresh = master.run(0.2)
        assert not np.allclose(fresh.values, reference.values, rtol=1e-3)
        # a replacement that would have driven the others differently is refused
        master.restore(snap, keep=["Osc"])
        wrong = load_system(changed)
        with pytest.raises(MasterError, match="the replay of Osc is not exact: its output Osc.F"):
            master.replace_component("Osc", wrong.components["Osc"], replay=_concat([first]))
        master.free_snapshot(snap)
    copy.close()
    wrong.close()


def test_orchestrator_case_runner_replace_component_rejects_bad_wiring(force_motion_ssp,
                                                                       systems, fmus, tmp_path):
    """A replacement lacking a connector of the wiring is refused before it is instantiated."""
    lone = tmp_path / "body_only.ssp"
    write_ssp(lone, [systems.ComponentSpec("Osc", fmus["body"], dict(systems.BODY))], [])
    with Master(force_motion_ssp, MasterOptions(step=1e-3, algorithm="jacobi"), log=None) as m:
        m.run(0.01)
        body_as_osc = load_system(lone)
        with pytest.raises(ValueError, match="is not a variable of component 'Osc'"):
            m.replace_component("Osc", body_as_osc.components["Osc"])
        with pytest.raises(MasterError, match="'Rotor' is not a component"):
            m.replace_component("Rotor", body_as_osc.components["Osc"])
        body_as_osc.close()


def _rows(path: Path, phase: int) -> dict[str, list[float]]:
    with path.open() as handle:
        reader = csv.reader(handle)
        header = next(reader)
        rows = [list(map(float, r)) for r in reader if float(r[1]) == phase]
    return {name: [r[k] for r in rows] for k, name in enumerate(header)}


def test_orchestrator_case_runner_branch_equals_a_run_with_that_controller(dist, tmp_path):
    """ACSR branched from the baseline (run with the system's IMP disabled in the controller
    slot; ACSR replayed through the recorded baseline) equals `acsr run --controller acsr`
    bit for bit: every recorded signal of both phases, and the summary blocks."""
    from orchestrator.case.branching import run_branched_case
    from orchestrator.case.runner import CaseOptions, run_case

    system = dist / "acsr_bo105.ssp"
    spr = 24
    common = dict(mu=0.3, step=2 * math.pi / 44.4 / spr, max_revs=3, min_revs=3,
                  progress=False, plots=False, csv=True)
    result = run_branched_case(system, tmp_path / "branched", ["none", "acsr"],
                               CaseOptions(**common), log=None)
    assert result["failed"] == {} and set(result["controllers"]) == {"acsr"}
    old = run_case(system, tmp_path / "old", CaseOptions(controller="acsr", **common), log=None)
    br = tmp_path / "branched"
    summary = json.loads((br / "acsr" / "summary.json").read_text())
    base = json.loads((br / "baseline" / "summary.json").read_text())
    for phase in ("baseline", "controlled"):
        assert summary[phase] == old[phase]
    assert base["baseline"] == old["baseline"] and "controlled" not in base
    assert summary["case"]["controller"] == "acsr" and base["case"]["controller"] == "none"
    assert summary["branch"]["replayed_steps"] == 3 * spr
    # ACSR really acts in the branch (it needed the baseline it observed while disabled)
    assert min(summary["controlled"]["actuators"]["force_N"]) > 10.0
    old_rows = {p: _rows(tmp_path / "old" / "timeseries.csv", p) for p in (0, 1)}
    assert _rows(br / "baseline" / "timeseries.csv", 0) == old_rows[0]
    assert _rows(br / "acsr" / "timeseries.csv", 1) == old_rows[1]
    index = json.loads((br / "branches.json").read_text())
    assert set(index["controllers"]) == {"acsr"} and index["failed"] == {}


@pytest.mark.parametrize("controllers, message", [
    ("imp,imp", "--controller names 'imp' twice"),
    ("imp,pid", "unknown controller 'pid'"),
    ("imp,{broken}", "is not an FMU (not a zip archive)"),
])
def test_orchestrator_case_runner_branching_cli_mistakes(dist, tmp_path, capsys, controllers,
                                                         message):
    """`acsr run --controller A,B` checks every controller before any FMU is initialised: a
    mistake is one line and exit status 2 (the sweep instead reports it per case)."""
    from orchestrator.cli import main
    from orchestrator.unit import FmuUnit

    broken = tmp_path / "Broken.fmu"
    broken.write_bytes(b"junk")
    calls = []
    original = FmuUnit.instantiate
    FmuUnit.instantiate = lambda self, *a, **k: calls.append(self.name) or original(self, *a,
                                                                                    **k)
    try:
        status = main(["run", "--controller", controllers.format(broken=broken), "--system",
                       str(dist / "acsr_bo105.ssp"), "--out", str(tmp_path / "out"),
                       "--no-progress"])
    finally:
        FmuUnit.instantiate = original
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and message in err[0], err
    assert calls == []  # no FMU instantiated
