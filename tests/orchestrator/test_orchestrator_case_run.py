"""``acsr run``: the real path end to end (fresh process, mu = 0.3, IMP, a few revolutions),
the summary schema, user mistakes in one line before any FMU is initialised, and the
controller swap as a change of one component."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from lxml import etree

from orchestrator.case.description import CONTROLLER, FUSELAGE, ROTOR, STATIONS
from orchestrator.case.summary import G0

ACSR = [sys.executable, "-m", "orchestrator.cli"]


def _acsr(*args, timeout=300):
    return subprocess.run([*ACSR, *args], capture_output=True, text=True, timeout=timeout)


def test_orchestrator_case_run_end_to_end(dist, tmp_path):
    """mu = 0.3 with IMP through the CLI in a fresh process, revolution counts reduced
    (3 per phase): exit 0, the table on stdout, every DESIGN.md section 6 field, the files;
    the summary's Nb/rev numbers equal an independent FFT of the written CSV's last revolution;
    the Fuselage ran with the Rotor's own trim outputs."""
    out = tmp_path / "run"
    proc = _acsr("run", "--mu", "0.3", "--controller", "imp", "--system",
                 str(dist / "acsr_bo105.ssp"), "--out", str(out), "--max-revs", "3",
                 "--min-revs", "3", "--no-progress")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Nb/rev accelerations [g]" in proc.stdout
    for st in STATIONS:
        assert any(line.startswith(st) for line in proc.stdout.splitlines())
    summary = json.loads((out / "summary.json").read_text())
    # schema (DESIGN.md section 6)
    case = summary["case"]
    assert case["mu"] == 0.3 and case["Nb"] == 4 and case["controller"] == "imp"
    assert case["revolutions"] == {"baseline": 3, "controlled": 3}
    assert case["step_s"] == pytest.approx(2 * np.pi / 44.4 / 180)
    assert set(summary["trim"]) == {"theta0_deg", "theta1c_deg", "theta1s_deg", "alphaR_deg",
                                    "phiS_deg", "lambda"}
    assert 2.0 < summary["trim"]["theta0_deg"] < 20.0
    assert summary["converged"] is False  # 3 revolutions cannot pass the test: reported so
    assert summary["wall_s"] > 0 and summary["simulated_s"] == pytest.approx(
        6 * 180 * case["step_s"])
    for phase in ("baseline", "controlled"):
        block = summary[phase]
        assert set(block["hub_loads_nbrev"]) == {"Fx_N", "Fy_N", "Fz_N", "Mx_Nm", "My_Nm",
                                                 "Mz_Nm"}
        assert set(block["accel_nbrev_g"]) == set(STATIONS)
        for st in STATIONS:
            assert set(block["accel_nbrev_g"][st]) == {"x", "y", "z"}
        act = block["actuators"]
        for key in ("force_N", "stroke_m", "power_W", "power_mean_W"):
            assert len(act[key]) == 4
        assert "power_total_W" in act
        for key in ("w_over_R", "v_over_R", "phi_rad"):
            assert set(block["tip"][key]) == {"mean", "peak_to_peak"}
    assert max(summary["baseline"]["actuators"]["force_N"]) == 0.0
    assert max(summary["controlled"]["actuators"]["force_N"]) > 10.0  # IMP engaged
    for name in ("time_histories.png", "loads_and_forces.png", "nbrev_amplitudes.png",
                 "timeseries.csv", "case.ssp"):
        assert (out / name).stat().st_size > 0
    # the CSV: units in the header, both phases; an independent FFT of its last revolution
    with open(out / "timeseries.csv", newline="") as handle:
        rows = list(csv.reader(handle))
    header = rows[0]
    assert header[0] == "time [s]" and "Fuselage.pilot.az [m/s2]" in header
    data = np.array(rows[1:], dtype=float)
    assert data.shape[0] == 6 * 180
    last = data[-180:]
    assert np.all(last[:, 1] == 1.0)
    # accelerations: continuous amplitudes (Nb Omega)^2 |X| from the station displacements,
    # and the DFT of the acceleration samples beside them (they differ with the held command)
    block = summary["controlled"]
    assert block["accel_basis"].startswith("continuous")
    for st, ax in (("pilot", "z"), ("rearcabin", "y"), ("acttip2", "x")):
        x = last[:, header.index(f"Fuselage.{st}.a{ax} [m/s2]")]
        spectrum = np.fft.rfft(x) / len(x) * 2
        assert block["accel_nbrev_samples_g"][st][ax] == pytest.approx(
            abs(spectrum[4]) / G0, rel=1e-9)
        # drift-free: a least-squares fit of a constant, a line and the 4/rev multiples
        x = last[:, header.index(f"Fuselage.{st}.{ax} [m]")]
        theta = 2 * np.pi * np.arange(len(x)) / len(x)
        basis = [np.ones_like(theta), theta] + [f(4 * m * theta) for m in range(1, 23)
                                                for f in (np.cos, np.sin)]
        coef = np.linalg.lstsq(np.array(basis).T, x, rcond=None)[0]
        assert block["accel_nbrev_g"][st][ax] == pytest.approx(
            (4 * 44.4) ** 2 * abs(coef[2] - 1j * coef[3]) / G0, rel=1e-6)
    # the Fuselage's bound trim loads are the Rotor FMU's own outputs of this run
    fz = data[0, header.index("Rotor.trim.F0z [N]")]
    with zipfile.ZipFile(out / "case.ssp") as archive:
        ssd = etree.fromstring(archive.read("SystemStructure.ssd"))
    bound = ssd.xpath("//*[local-name()='Component'][@name='Fuselage']//*[local-name()="
                      "'Parameter'][@name='trim.F0z']/*[local-name()='Real']/@value")
    assert float(bound[0]) == pytest.approx(fz, rel=1e-12)


@pytest.mark.parametrize("mistake", ["missing_system", "not_an_ssp", "missing_fmu",
                                     "unknown_controller", "mu_high", "mu_negative",
                                     "bad_step", "foreign_controller", "other_plant"])
def test_orchestrator_case_run_user_mistakes(dist, tmp_path, monkeypatch, capsys, mistake):
    """Each mistake: exit status 2, one line on stderr naming it, no traceback, and no FMU
    instantiated (FmuUnit.instantiate is replaced by a tripwire)."""
    from orchestrator import cli, unit

    def tripwire(self, *args, **kwargs):
        raise AssertionError("an FMU was instantiated")

    monkeypatch.setattr(unit.FmuUnit, "instantiate", tripwire)
    system = dist / "acsr_bo105.ssp"
    lonely = tmp_path / "lonely"
    lonely.mkdir()
    shutil.copy(system, lonely / "acsr_bo105.ssp")  # no AcsrController.fmu next to it
    other = tmp_path / "OtherPlant.fmu"
    with zipfile.ZipFile(dist / "ImpController.fmu") as src, \
            zipfile.ZipFile(other, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "resources/controller.json":
                record = json.loads(data)
                record["plant_hash"] = "0" * 64
                data = json.dumps(record).encode()
            dst.writestr(item, data)
    junk = tmp_path / "junk.ssp"
    junk.write_text("not a zip")
    args, expect = {
        "missing_system": (["--system", str(tmp_path / "nope.ssp")], "does not exist"),
        "not_an_ssp": (["--system", str(junk)], "neither an .ssp archive"),
        "missing_fmu": (["--system", str(lonely / "acsr_bo105.ssp"), "--controller", "acsr"],
                        "AcsrController.fmu' not found"),
        "unknown_controller": (["--controller", "pid"], "unknown controller 'pid'"),
        "mu_high": (["--mu", "0.7"], "mu = 0.7 is outside the valid range 0..0.5"),
        "mu_negative": (["--mu", "-0.1"], "mu = -0.1 is outside the valid range 0..0.5"),
        "bad_step": (["--step", "0.001"], "must divide the revolution"),
        "foreign_controller": (["--controller", str(dist / "Rotor.fmu")],
                               "is not a controller FMU of this project"),
        "other_plant": (["--controller", str(other)], "recorded plant hash differs"),
    }[mistake]
    if "--system" not in args:
        args = [*args, "--system", str(system)]
    status = cli.main(["run", *args, "--out", str(tmp_path / "out"), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1 and err[0].startswith("acsr: error: "), err
    assert expect in err[0]
    assert "Traceback" not in err[0]


def test_orchestrator_case_run_user_mistake_in_a_fresh_process(dist, tmp_path):
    """The installed entry point: one line, exit status 2, no traceback."""
    proc = _acsr("run", "--mu", "0.9", "--system", str(dist / "acsr_bo105.ssp"),
                 "--out", str(tmp_path / "x"), timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "acsr: error: mu = 0.9 is outside the valid range 0..0.5"
    assert not (tmp_path / "x").exists()


def test_orchestrator_case_controller_swap_is_one_component(dist, tmp_path):
    """--controller acsr versus imp: the two case systems differ only in the Controller
    component's FMU (same connections, same bound values), and the swapped FMU is the ACSR
    one.  (A controller recorded on another plant is refused: ``other_plant`` above.)"""
    from orchestrator.case.prepare import write_case_system
    from orchestrator.ssp import load_system

    step = 2 * np.pi / 44.4 / 180
    systems = {}
    for name in ("imp", "acsr"):
        path, resolved, _ = write_case_system(dist / "acsr_bo105.ssp", tmp_path / name, 0.25,
                                              4, name, step)
        systems[name] = load_system(path)
    try:
        a, b = systems["imp"], systems["acsr"]
        assert list(a.components) == list(b.components) == [CONTROLLER, ROTOR, FUSELAGE]
        assert a.connections == b.connections
        for comp in a.components:
            va = {k: v.value for k, v in a.components[comp].parameters.items()}
            vb = {k: v.value for k, v in b.components[comp].parameters.items()}
            assert va == vb, comp
        assert a.components[ROTOR].parameters["mu"].value == 0.25
        assert a.components[FUSELAGE].fmu_path.read_bytes() == \
            b.components[FUSELAGE].fmu_path.read_bytes()
        assert a.components[CONTROLLER].model_description.modelName == "ImpController"
        assert b.components[CONTROLLER].model_description.modelName == "AcsrController"
    finally:
        for system in systems.values():
            system.close()


def test_orchestrator_case_baseline_matches_the_harmonic_balance(dist, tmp_path):
    """The co-simulated periodic steady state (mu = 0.3, controller off, h = 2 deg) against the
    independent monolithic coupled harmonic balance of the same physics (reference/): Nb/rev
    station accelerations within 6 % and hub loads within 2.5 % (measured 5.3 % and 1.7 %,
    docs/running.md: the first-order error of inputs held over a 2 deg step).  The baseline
    passes the steady-state test in 24 revolutions (about 10 s in all)."""
    from orchestrator.case.runner import CaseOptions, run_case
    from reference import build_case, solve_coupled

    summary = run_case(dist / "acsr_bo105.ssp", tmp_path / "base",
                       CaseOptions(mu=0.3, controller="none", max_revs=120, plots=False,
                                   csv=False, progress=False), log=None)
    assert summary["converged"]
    hb = solve_coupled(case=build_case(0.3)).amplitudes()
    for st, axes in summary["baseline"]["accel_nbrev_g"].items():
        for ax, value in axes.items():
            assert value == pytest.approx(hb[f"accel_nbrev_g.{st}.{ax}"], rel=0.06), (st, ax)
    for key, value in summary["baseline"]["hub_loads_nbrev"].items():
        assert value == pytest.approx(hb[f"hub_loads_nbrev.{key}"], rel=0.025), key
