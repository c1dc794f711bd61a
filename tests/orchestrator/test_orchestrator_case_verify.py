"""``acsr verify`` (issue 7, item 4): the comparison and report logic on small synthetic
summaries, the CSV contract, the family rule, the command line's user mistakes, the naming
agreement of the two paths (one real harmonic-balance solve, about 2 s), and one opt-in
end-to-end run (``ACSR_SLOW=1``)."""

from __future__ import annotations

import csv
import json
import math
import os

import numpy as np
import pytest

from orchestrator.case.description import STATIONS
from orchestrator.case.errors import CaseError
from orchestrator.case.summary import phase_block
from orchestrator.case.verify import (
    CSV_COLUMNS,
    FLOQUET_COLUMNS,
    HbResult,
    compare_amplitudes,
    flatten_phase_block,
    run_verify,
    summary_line,
    write_floquet_csv,
    write_verify_csv,
    write_verify_md,
)
from orchestrator.cli import main

NB, OMEGA, RADIUS = 4, 44.4, 4.91


def _synthetic_block(scale: float = 1.0) -> dict:
    """A phase block made by the case layer's own ``phase_block`` from pure Nb/rev cosines of
    known amplitude (one revolution, 180 samples)."""
    psi = np.arange(180) * 2 * np.pi / 180
    cols: dict[str, np.ndarray] = {}
    wave = np.cos(NB * psi + 0.3)
    for k, load in enumerate(("Fx", "Fy", "Fz", "Mx", "My", "Mz")):
        cols[f"Rotor.hub.{load}"] = 1000.0 + scale * (100.0 * (k + 1)) * wave
    for j, st in enumerate(STATIONS):
        for i, ax in enumerate(("x", "y", "z")):
            cols[f"Fuselage.{st}.a{ax}"] = scale * 0.1 * (1 + j + 3 * i) * wave
    for i in range(1, 5):
        cols[f"Fuselage.act.u{i}"] = scale * 50.0 * i * wave
        cols[f"Fuselage.act.d{i}"] = scale * 1e-4 * i * wave
    for name in ("tip.w", "tip.v", "tip.phi"):
        cols[f"Rotor.{name}"] = 0.01 * np.sin(psi)
    return phase_block(cols, NB, OMEGA, RADIUS)


def test_verify_flatten_reads_the_case_summary_block():
    flat = flatten_phase_block(_synthetic_block())
    assert len(flat) == 6 + 3 * len(STATIONS) + 4 + 4
    assert flat["hub_loads_nbrev.Fz_N"] == pytest.approx(300.0, rel=1e-12)
    assert flat["hub_loads_nbrev.Mz_Nm"] == pytest.approx(600.0, rel=1e-12)
    st = STATIONS[1]
    assert flat[f"accel_nbrev_g.{st}.z"] == pytest.approx(0.1 * (2 + 6) / 9.80665, rel=1e-12)
    assert flat["actuators.force_N.3"] == pytest.approx(150.0, rel=1e-12)
    assert flat["actuators.stroke_m.2"] == pytest.approx(2e-4, rel=1e-12)
    with pytest.raises(ValueError, match="hub_loads_nbrev"):
        flatten_phase_block({"accel_nbrev_g": {}})


def test_verify_family_rule_significance_relative_and_absolute_tolerances():
    hb = {"hub_loads_nbrev.Fx_N": 1000.0, "hub_loads_nbrev.Fy_N": 5.0,
          "hub_loads_nbrev.Fz_N": 100.0, "hub_loads_nbrev.Mx_Nm": 10.0,
          "accel_nbrev_g.pilot.z": 0.10, "accel_nbrev_g.pilot.x": 0.0005,
          "accel_nbrev_g.cg.x": 0.0005, "accel_nbrev_g.cg.y": 0.0011,
          "actuators.force_N.1": 0.0, "actuators.force_N.2": 0.0}
    cosim = {"hub_loads_nbrev.Fx_N": 1009.0,   # 0.9 %: pass
             "hub_loads_nbrev.Fy_N": 9.0,      # 80 %, but 0.5 % of its family's peak: n/a
             "hub_loads_nbrev.Fz_N": 102.0,    # 2 %, significant: FAIL
             "hub_loads_nbrev.Mx_Nm": 10.05,   # alone in the moment family: significant, pass
             "accel_nbrev_g.pilot.z": 0.1012,  # 1.2 %: FAIL
             "accel_nbrev_g.pilot.x": 0.0019,  # small: 0.0014 g absolute: pass
             "accel_nbrev_g.cg.x": 0.0030,     # small: 0.0025 g absolute: FAIL
             "accel_nbrev_g.cg.y": 0.0011,     # 1.1 % of 0.1: significant, equal: pass
             "actuators.force_N.1": 0.0, "actuators.force_N.2": 3.0}  # baseline: n/a
    rows = {r.quantity: r for r in compare_amplitudes(0.3, "baseline", cosim, hb)}
    checks = {k: r.check for k, r in rows.items()}
    assert checks == {"hub_loads_nbrev.Fx_N": "pass", "hub_loads_nbrev.Fy_N": "n/a",
                      "hub_loads_nbrev.Fz_N": "FAIL", "hub_loads_nbrev.Mx_Nm": "pass",
                      "accel_nbrev_g.pilot.z": "FAIL", "accel_nbrev_g.pilot.x": "pass",
                      "accel_nbrev_g.cg.x": "FAIL", "accel_nbrev_g.cg.y": "pass",
                      "actuators.force_N.1": "n/a", "actuators.force_N.2": "n/a"}
    assert rows["hub_loads_nbrev.Fz_N"].rel_diff == pytest.approx(0.02)
    assert rows["hub_loads_nbrev.Fy_N"].rel_diff == pytest.approx(0.8)
    assert not rows["hub_loads_nbrev.Fy_N"].significant
    assert rows["accel_nbrev_g.cg.y"].significant
    assert rows["actuators.force_N.1"].rel_diff == 0.0
    assert math.isinf(rows["actuators.force_N.2"].rel_diff)
    # the family peak is that of the harmonic balance, not of the co-simulation
    swapped = compare_amplitudes(0.3, "baseline", {"hub_loads_nbrev.Fx_N": 1e6,
                                                   "hub_loads_nbrev.Fy_N": 5.0},
                                 {"hub_loads_nbrev.Fx_N": 0.01, "hub_loads_nbrev.Fy_N": 5.0})
    assert [r.significant for r in swapped] == [False, True]
    line = summary_line(list(rows.values()))
    assert line.startswith("FAIL: 4 of 10 rows pass, 3 fail, 3 not judged")
    assert "hub_loads_nbrev.Fz_N" in line
    with pytest.raises(ValueError, match="accel_nbrev_g.rear.z"):
        compare_amplitudes(0.3, "baseline", {"accel_nbrev_g.rear.z": 1.0}, {})


def test_verify_csv_has_exactly_the_issue_columns_and_round_trips(tmp_path):
    hb = flatten_phase_block(_synthetic_block())
    cosim = flatten_phase_block(_synthetic_block(1.004))
    rows = compare_amplitudes(0.25, "controlled", cosim, hb)
    path = write_verify_csv(rows, tmp_path / "verify.csv")
    with path.open() as handle:
        reader = csv.reader(handle)
        header = next(reader)
        body = list(reader)
    assert tuple(header) == CSV_COLUMNS == ("mu", "phase", "quantity", "cosim", "hb",
                                            "rel_diff")
    assert len(body) == len(rows)
    for line, row in zip(body, rows, strict=True):
        assert float(line[0]) == 0.25 and line[1] == "controlled" and line[2] == row.quantity
        assert float(line[3]) == row.cosim and float(line[4]) == row.hb
        assert float(line[5]) == pytest.approx(0.004, rel=1e-6)  # every amplitude scaled 1.004
    assert all(r.check == "pass" for r in rows)


def _floquet_rows(mu: float, phase: str) -> list[dict]:
    base = {"mu": mu, "phase": phase, "label": "v1", "blade_dof": "v1", "blade_phase": 3,
            "frequency_per_rev": 0.27, "frequency_hz": 1.93, "decay_rate_per_s": 0.65,
            "damping_ratio": 0.053, "blade_fraction": 0.56}
    return [{**base, "mode": "regressive_lag"},
            {**base, "mode": "mode0", "label": "fuselage", "frequency_per_rev": 0.0,
             "frequency_hz": 0.0, "decay_rate_per_s": 0.18, "damping_ratio": 1.0}]


def test_verify_markdown_has_summary_checks_and_floquet_table(tmp_path):
    hb = flatten_phase_block(_synthetic_block())
    cosim = dict(hb, **{"hub_loads_nbrev.Fz_N": hb["hub_loads_nbrev.Fz_N"] * 1.05})
    rows = compare_amplitudes(0.3, "baseline", cosim, hb)
    floquet = _floquet_rows(0.3, "baseline")
    md = write_verify_md(rows, floquet, tmp_path / "verify.md", ["a note"]).read_text()
    assert f"**FAIL: {len(rows) - 1} of {len(rows)} rows pass, 1 fail" in md
    assert "| 0.3 | baseline | hub_loads_nbrev.Fz_N | 315 | 300 | 5.00e-02 | yes | FAIL |" in md
    assert md.count("| pass |") == len(rows) - 1
    assert "* a note" in md
    assert "| 0.3 | baseline | regressive_lag | v1 | 0.2700 | 1.930 | 0.6500 | 0.0530 |" in md
    assert "least damped (mode0) | fuselage" in md
    path = write_floquet_csv(floquet, tmp_path / "floquet.csv")
    with path.open() as handle:
        assert tuple(next(csv.reader(handle))) == FLOQUET_COLUMNS


def _finished_case(tmp_path, name: str, converged: bool):
    """A stand-in system file and controller FMU (never opened) and one finished case folder
    ``out/cases/<name>`` with synthetic baseline and controlled blocks; (system, case, block)."""
    system = tmp_path / "dist" / "acsr_bo105.ssp"
    system.parent.mkdir()
    system.write_bytes(b"not opened: every case is finished")
    (system.parent / "ImpController.fmu").write_bytes(b"not opened either")
    case = tmp_path / "out" / "cases" / name
    case.mkdir(parents=True)
    block = _synthetic_block()
    (case / "summary.json").write_text(json.dumps(
        {"converged": converged, "baseline": block, "controlled": _synthetic_block(0.5)}))
    return system, case, block


def test_verify_run_reuses_finished_cases_and_writes_the_reports(tmp_path, capsys):
    """The whole command logic with a finished case folder (reused, nothing simulated) and a
    stand-in for the harmonic balance."""
    system, case, block = _finished_case(tmp_path, "mu0.300_imp", converged=True)
    calls = []

    def reference(mu: float) -> HbResult:
        calls.append(mu)
        hb = flatten_phase_block(block)
        return HbResult({"baseline": hb, "controlled": {k: 0.5 * v for k, v in hb.items()}},
                        {}, {"baseline": 0.1})

    result = run_verify(system, tmp_path / "out", [0.3], jobs=2, reference=reference)
    assert calls == [0.3]
    assert result["failed_cases"] == []
    assert len(result["rows"]) == 2 * len(flatten_phase_block(block))
    assert all(r.check == "pass" and r.rel_diff < 1e-12 for r in result["rows"])
    for name in ("verify.csv", "verify.md", "floquet.csv", "verify.png"):
        assert (tmp_path / "out" / name).is_file()
    out = capsys.readouterr().out
    assert "mu0.300_imp: finished before, skipped" in out
    n = len(result["rows"])
    assert f"PASS: {n} of {n} rows pass, 0 fail, 0 not judged" in out
    # a finished case of another step is not reused silently
    summary = json.loads((case / "summary.json").read_text())
    summary["options"] = {"step": 3.9e-4, "blades": 4}
    (case / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(ValueError, match="was run with step = 0.00039, not None"):
        run_verify(system, tmp_path / "out", [0.3], reference=reference)


def test_verify_compares_the_baseline_when_the_controlled_solution_does_not_exist(tmp_path):
    """Beyond the fixed-trim fold (mu = 0.4, docs/reference_hb.md) the harmonic balance has
    no controlled solution: the baseline is still compared and the reason is a note."""
    system, _, block = _finished_case(tmp_path, "mu0.400_imp", converged=False)

    def reference(mu: float) -> HbResult:
        return HbResult({"baseline": flatten_phase_block(block)}, {}, {"baseline": 0.1},
                        {"controlled": "the fixed-trim solution branch folds at s = 0.98"})

    result = run_verify(system, tmp_path / "out", [0.4], reference=reference)
    assert {r.phase for r in result["rows"]} == {"baseline"}
    assert len(result["rows"]) == len(flatten_phase_block(block))
    md = (tmp_path / "out" / "verify.md").read_text()
    assert "no controlled solution (the fixed-trim solution branch folds" in md
    assert "did NOT reach the periodic steady state" in md


@pytest.mark.parametrize("argv, message", [
    (["--mu", "0.4:0.1:0.05"], "need START <= STOP and STEP > 0"),
    (["--mu", "0.1:0.4:0"], "need START <= STOP and STEP > 0"),
    (["--mu", "0.1:0.4"], "is not START:STOP:STEP"),
    (["--mu", "0.6"], "mu = 0.6 is outside the valid range"),
    (["--mu", "0.02"], "mu = 0.02 is outside the valid range 0.05..0.45"),
    (["--blades", "9"], "blades = 9 is outside the valid range 2..8"),
    (["--jobs", "0"], "--jobs 0 is outside the valid range"),
    (["--system", "nowhere/acsr_bo105.ssp"], "does not exist (run `acsr build` first)"),
    (["--controller", "acsr"], "controller 'acsr' is not supported by verify"),
    (["--max-revs", "2"], "max_revs = 2 is outside the valid range 3.."),
    (["--input-interpolation", "ramp", "--algorithm", "jacobi"],
     "input_interpolation = 'ramp' needs algorithm = 'iterative'"),
])
def test_verify_cli_user_mistakes_one_line_exit_2(tmp_path, capsys, argv, message):
    system = tmp_path / "acsr_bo105.ssp"
    system.write_bytes(b"")
    (tmp_path / "ImpController.fmu").write_bytes(b"")
    base = ["verify", "--system", str(system), "--out", str(tmp_path / "out"), "--mu", "0.3"]
    assert main(base + argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("acsr: error: ")
    assert message in err


def test_verify_cosim_summary_names_match_the_harmonic_balance():
    """The co-simulation block's names are the harmonic balance's ``amplitudes()`` names, and
    the flattening of the HB's own ``summary_block`` (a block of the same layout) gives back
    its amplitudes: the two paths are compared quantity by quantity (one real solve)."""
    from reference import CoupledOptions, build_case, solve_coupled

    sol = solve_coupled(case=build_case(0.2), options=CoupledOptions(trim="fixed"))
    amps = sol.amplitudes()
    flat_cosim = flatten_phase_block(_synthetic_block())
    assert set(flat_cosim) <= set(amps)
    flat_hb = flatten_phase_block(sol.summary_block())
    assert flat_hb == {k: amps[k] for k in flat_hb}
    assert set(flat_hb) == set(flat_cosim)


@pytest.mark.skipif(not os.environ.get("ACSR_SLOW"),
                    reason="opt-in (ACSR_SLOW=1): build plus a 3+3-revolution case, harmonic "
                    "balance and two Floquet analyses, about a minute")
def test_verify_end_to_end_tiny_run(tmp_path, capsys, dist):
    out = tmp_path / "verify"
    argv = ["verify", "--mu", "0.3", "--system", str(dist / "acsr_bo105.ssp"), "--out",
            str(out), "--max-revs", "3", "--min-revs", "3", "--no-plots", "--no-csv",
            "--no-progress"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "mu0.300_imp: finished" in text
    with (out / "verify.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert {r["phase"] for r in rows} == {"baseline", "controlled"}
    assert len(rows) == 2 * (6 + 3 * len(STATIONS) + 8)
    md = (out / "verify.md").read_text()
    assert "did NOT reach the periodic steady state" in md  # 3 revolutions are not enough
    with (out / "floquet.csv").open() as handle:
        modes = list(csv.DictReader(handle))
    lag = [m for m in modes if m["mode"] == "regressive_lag"]
    assert len(lag) == 2 and all(float(m["decay_rate_per_s"]) > 0 for m in lag)


def test_verify_records_a_failed_harmonic_balance_and_goes_on(tmp_path):
    from fmus.rotor.harmonic_balance import ConvergenceError

    system = tmp_path / "dist" / "acsr_bo105.ssp"
    system.parent.mkdir()
    system.write_bytes(b"")
    (system.parent / "ImpController.fmu").write_bytes(b"")
    block = _synthetic_block()
    for name in ("mu0.300_imp", "mu0.400_imp"):
        (tmp_path / "out" / "cases" / name).mkdir(parents=True)
        (tmp_path / "out" / "cases" / name / "summary.json").write_text(json.dumps(
            {"converged": True, "baseline": block}))

    def reference(mu: float) -> HbResult:
        if mu > 0.35:
            raise ConvergenceError("did not converge", np.array([1e-5]))
        return HbResult({"baseline": flatten_phase_block(block)}, {}, {})

    result = run_verify(system, tmp_path / "out", [0.3, 0.4], reference=reference, log=None)
    assert {r.mu for r in result["rows"]} == {0.3}
    md = (tmp_path / "out" / "verify.md").read_text()
    assert "mu = 0.4: the harmonic balance failed (did not converge" in md


# --------------------------------------------------------------- the IMP's sampled condition

SENSORS9 = tuple(f"{s}.{a}" for s in ("pilot", "midcabin", "rearcabin") for a in ("ax", "ay",
                                                                                  "az"))


@pytest.fixture(scope="module")
def fuselage_loop():
    """The reference fuselage (rotor as its interface mass), a 4/rev hub-load disturbance
    generated inside the sampled plant (exact), and its actuator -> output data."""
    from fmus.controller import CommonParameters, DesignPlant
    from fmus.controller.closed_loop import DisturbedPlant
    from fmus.fuselage import build_reference_fuselage

    model = build_reference_fuselage()
    plant = DesignPlant.from_model(model.state_space)
    common = CommonParameters()
    outputs = tuple(dict.fromkeys((*SENSORS9, "cg.ax", "acttip1.az", "act.d2")))
    dist = {"hub.Fz": 1500.0, "hub.Fx": 400.0 - 300.0j, "hub.My": 800.0j}
    dplant = DisturbedPlant(plant, dist, common.omega_d, common.dt, outputs=outputs)
    return model.state_space, plant, common, dplant, outputs


def _imp(plant, common, target, transfer=None):
    from fmus.controller import design_controller, regulation_problem

    problem = regulation_problem(plant, regulated="sensors", sensors=SENSORS9, common=common,
                                 target=target, design_transfer=transfer)
    return design_controller("imp", problem)


def _solve_continuous(spec, plant, dplant, outputs, omega):
    """Continuous-time steady state of the condition ``spec`` on the fuselage alone:
    ``Y_c = Y_c0 + G(j omega) U_c`` (exact), ``gd^H W Y_c + R U_c = 0`` on the sensors."""
    from fmus.controller.regulation import ACTUATORS

    G = plant.select(ACTUATORS, outputs).frequency_response(omega)
    y0 = dplant.baseline_phasors
    isens = [outputs.index(s) for s in spec.sensors]
    A = spec.design_transfer.conj().T @ spec.W
    U_c = -np.linalg.solve(A @ G[isens] + spec.R, A @ y0[isens])
    return y0 + G @ U_c, U_c


@pytest.mark.parametrize("target, perturbed", [("sampled", False), ("sampled", True),
                                               ("continuous", True)])
def test_verify_sampled_imp_condition_is_the_sampled_data_loops_steady_state(
        fuselage_loop, target, perturbed):
    """Independent path: the exact periodic steady state of the sampled-data loop (fuselage
    with a held, one-step-delayed command and an exact 4/rev disturbance, the IMP's linear
    model; ``closed_loop_matrix``) equals the continuous-time solution of the condition
    ``imp_control_spec(..., "sampled")`` mapped to samples by the ``SamplingModel`` (command
    samples U_c/H, output samples Y_c + Delta U_s), for both targets and with a design
    transfer that is not the plant's; the old continuous reading of the condition does not
    (target "sampled")."""
    from fmus.controller.closed_loop import closed_loop_matrix
    from orchestrator.case.verify import SamplingModel, imp_control_spec

    ss, plant, common, dplant, outputs = fuselage_loop
    transfer = None
    if perturbed:   # a design transfer 20 % and 15 deg off the plant's own
        from fmus.controller.regulation import ACTUATORS

        G = plant.select(ACTUATORS, SENSORS9).frequency_response(common.omega_d)
        transfer = 1.2 * np.exp(0.26j) * G
    ctrl = _imp(plant, common, target, transfer)
    _, Y_s, U_s = closed_loop_matrix(dplant, ctrl.linear_model(), SENSORS9)
    sampling = SamplingModel.of(ss, outputs, common.dt, common.omega_d)
    spec = imp_control_spec(ctrl, sampling, "sampled")
    Y_c, U_c = _solve_continuous(spec, plant, dplant, outputs, common.omega_d)
    U_pred = U_c / sampling.hold
    Y_pred = Y_c + sampling.delta @ U_pred
    assert np.abs(U_pred - U_s).max() < 1e-8 * np.abs(U_s).max()
    assert np.abs(Y_pred - Y_s).max() < 1e-8 * np.abs(Y_s).max()
    # the continuous reading G_d^H W Y_c + R U_c = 0: another steady state for the target
    # "sampled" (the co-simulation's controllers); for the target "continuous" the same one up
    # to the weight R (R U_c against R U_s = R U_c / H)
    spec_c = imp_control_spec(ctrl, sampling, "continuous")
    _, U_cc = _solve_continuous(spec_c, plant, dplant, outputs, common.omega_d)
    off = np.abs(U_cc / sampling.hold - U_s).max() / np.abs(U_s).max()
    assert off > 0.05 if target == "sampled" else off < 1e-4


def test_verify_sampled_amplitudes_use_the_sample_semantics():
    """``sampled_amplitudes``: station accelerations and strokes |Y_c + Delta U_c/H| [g, m],
    forces |U_c/H| [N], everything else unchanged."""
    from orchestrator.case.verify import SamplingModel, sampled_amplitudes

    class Stand:
        actuator_phasors = np.array([1000.0, 2000.0j, -500.0, 0.0])
        phasors = {"cg.ax": 0.5 + 0.5j, "act.d3": 1e-4}

        def output_phasor(self, name):
            return self.phasors[name]

        def amplitudes(self):
            return {"hub_loads_nbrev.Fz_N": 7.0, "accel_nbrev_g.cg.x": -1.0,
                    "actuators.stroke_m.3": -1.0, "actuators.force_N.1": -1.0}

    hold = 0.99 - 0.1j
    delta = np.array([[1e-4, 0, 0, 0], [0, 0, 2e-8j, 0]], dtype=complex)
    amps = sampled_amplitudes(Stand(), SamplingModel(("cg.ax", "act.d3"), delta, hold),
                              accelerations="samples")
    u_s = Stand.actuator_phasors / hold
    assert amps["accel_nbrev_g.cg.x"] == pytest.approx(abs(0.5 + 0.5j + 1e-4 * u_s[0]) /
                                                       9.80665, rel=1e-12)
    # continuous accelerations (the co-simulation's since the Fuselage outputs velocities)
    # keep the harmonic balance's own amplitude; the strokes still take the sample semantics
    cont = sampled_amplitudes(Stand(), SamplingModel(("cg.ax", "act.d3"), delta, hold))
    assert cont["accel_nbrev_g.cg.x"] == -1.0
    assert cont["actuators.stroke_m.3"] == amps["actuators.stroke_m.3"]
    with pytest.raises(CaseError, match="accelerations = 'both' is outside the valid set"):
        sampled_amplitudes(Stand(), SamplingModel(("cg.ax", "act.d3"), delta, hold), "both")
    assert amps["actuators.stroke_m.3"] == pytest.approx(abs(1e-4 + 2e-8j * u_s[2]), rel=1e-12)
    assert [amps[f"actuators.force_N.{i}"] for i in range(1, 5)] == pytest.approx(np.abs(u_s))
    assert amps["hub_loads_nbrev.Fz_N"] == 7.0
    # with the interface-mass aliasing of the hub loads: |F_c + M_r Delta_hub U_s|
    Stand.hub_load_coefficients = np.zeros((5, 6))
    Stand.hub_load_coefficients[1, 2], Stand.hub_load_coefficients[2, 2] = 30.0, 40.0
    hub_delta = np.zeros((6, 4), dtype=complex)
    hub_delta[2, 0] = 0.01j
    amps = sampled_amplitudes(Stand(), SamplingModel(("cg.ax", "act.d3"), delta, hold,
                                                     hub_delta))
    assert amps["hub_loads_nbrev.Fz_N"] == pytest.approx(abs(30.0 - 40.0j + 0.01j * u_s[0]),
                                                         rel=1e-12)
    assert amps["hub_loads_nbrev.Fx_N"] == 0.0


def test_verify_hub_aliasing_is_the_interface_mass_times_the_sampled_hub_acceleration(
        fuselage_loop):
    """``SamplingModel.of(..., interface_mass)``: ``hub_delta = M_r Delta`` of the hub
    accelerations, the same rows as asked directly."""
    from orchestrator.case.verify import HUB_ACCELERATIONS, SamplingModel

    ss, _, common, _, outputs = fuselage_loop
    mass = np.diag([100.0, 100.0, 100.0, 400.0, 400.0, 800.0])
    mass[0, 4] = mass[4, 0] = 30.0
    with_hub = SamplingModel.of(ss, outputs, common.dt, common.omega_d, interface_mass=mass)
    direct = SamplingModel.of(ss, HUB_ACCELERATIONS, common.dt, common.omega_d)
    assert np.allclose(with_hub.hub_delta, mass @ direct.delta, rtol=1e-12, atol=0.0)
    assert np.array_equal(with_hub.delta, SamplingModel.of(ss, outputs, common.dt,
                                                           common.omega_d).delta)


def test_verify_imp_condition_rejects_an_unknown_condition(fuselage_loop):
    from orchestrator.case.errors import CaseError
    from orchestrator.case.verify import SamplingModel, imp_control_spec

    ss, plant, common, _, outputs = fuselage_loop
    sampling = SamplingModel.of(ss, outputs, common.dt, common.omega_d)
    with pytest.raises(CaseError, match="condition = 'exact' is outside the valid set"):
        imp_control_spec(_imp(plant, common, "sampled"), sampling, "exact")


def test_verify_harmonic_balance_meets_the_imps_condition_on_samples():
    """One real coupled solve with the sampled-data condition (complex R in the ControlSpec):
    the HB's command and sensor phasors, mapped to samples (U_s = U_c/H, Y_s = Y_c + Delta
    U_s), satisfy the controller's own condition M Y_s + R U_s = 0 (target "sampled")."""
    from fmus.controller import CommonParameters, DesignPlant, design_controller, regulation_problem
    from orchestrator.case.verify import SAMPLED_OUTPUTS, SamplingModel, imp_control_spec
    from reference import CoupledOptions, build_case, solve_coupled

    case = build_case(0.3)
    plant = DesignPlant.from_model(case.fuselage.state_space)
    common = CommonParameters()
    ctrl = design_controller("imp", regulation_problem(plant, regulated="sensors",
                                                       sensors=SENSORS9, common=common))
    sampling = SamplingModel.of(case.fuselage.state_space, SAMPLED_OUTPUTS, common.dt,
                                common.omega_d, interface_mass=case.model.interface_mass)
    spec = imp_control_spec(ctrl, sampling)
    assert np.iscomplexobj(spec.R)
    options = CoupledOptions(trim="fixed")
    base = solve_coupled(case=case, options=options)
    sol = solve_coupled(case=case, options=options, control=spec, initial=base)
    assert np.iscomplexobj(sol.control.R)
    u_s = sol.actuator_phasors / sampling.hold
    y_s = (np.array([sol.output_phasor(s) for s in SENSORS9])
           + sampling.rows(SENSORS9) @ u_s)
    M, _ = ctrl.problem.gains()
    e = M @ y_s + ctrl.problem.R @ u_s
    assert np.abs(e).max() < 1e-8 * np.linalg.norm(M, 2) * np.abs(y_s).max()
    # a design on the rigid-mass airframe (this test's) reduces the coupled sensors less than
    # the coupled design of `acsr build` would (measured 0.62 of the baseline norm)
    y0 = np.array([base.output_phasor(s) for s in SENSORS9])
    assert np.linalg.norm(y_s) < 0.75 * np.linalg.norm(y0)
