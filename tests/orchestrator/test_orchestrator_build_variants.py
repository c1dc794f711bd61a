"""Controller variants of the paper study (issue 8): 5-blade designs at 5/rev on the 5-blade
coupled transfer, single-station IMP designs (3 channels, 4 actuators, unique through R), the
5-blade system file, and the ``--controller`` name -> file lookup."""

from __future__ import annotations

import json
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from orchestrator.case.controllers import controller_file, system_file
from orchestrator.case.errors import CaseError


@pytest.fixture(scope="module")
def variants(tmp_path_factory, dist) -> Path:
    from orchestrator.build.system import build_variants

    shared = dist
    out = tmp_path_factory.mktemp("variants")
    for name in ("Rotor.fmu", "Fuselage.fmu", "ImpController.fmu"):
        shutil.copy(shared / name, out / name)
    build_variants(out, verbose=False)
    return out


def _record(fmu: Path) -> dict:
    with zipfile.ZipFile(fmu) as archive:
        return json.loads(archive.read("resources/controller.json"))


def test_orchestrator_build_variants_names_and_records(variants):
    """Five-blade designs carry Nb = 5 and the 5/rev design frequency of the 5-blade coupled
    transfer; the station variants regulate one station's three accelerations with the stated
    control weight, on the 4-blade plant of the reference controller."""
    ref = _record(variants / "ImpController.fmu")
    for kind in ("Imp", "Acsr", "Hhc"):
        rec = _record(variants / f"{kind}Controller_nb5.fmu")
        assert rec["common"]["Nb"] == 5
        assert rec["coupled"]["Nb"] == 5
        assert rec["common"]["omega_d"] == pytest.approx(5 * rec["common"]["Omega"], rel=1e-12)
        assert rec["coupled"]["omega"] == pytest.approx(5 * rec["coupled"]["Omega"], rel=1e-12)
        assert rec["sensors"] == ref["sensors"]
        assert rec["plant_hash"] != ref["plant_hash"]      # the 5-blade case's fuselage
    for station in ("midcabin", "rearcabin"):
        rec = _record(variants / f"ImpController{station.capitalize()}.fmu")
        assert rec["sensors"] == [f"{station}.{a}" for a in ("ax", "ay", "az")]
        assert rec["R_relative"] == 1e-3
        assert rec["common"]["Nb"] == 4
        assert rec["plant_hash"] == ref["plant_hash"]


def test_orchestrator_build_variants_station_design_is_the_weighted_optimum(variants):
    """Three channels, four actuators: the stored IMP problem's command for a baseline phasor
    satisfies the weighted normal equations G^H (y + G u) + R u = 0 with R = 1e-3 tr(G^H G)/4,
    and (four actuators for three channels) it cancels the station almost exactly."""
    from fmus.controller import load_controller

    with zipfile.ZipFile(variants / "ImpControllerMidcabin.fmu") as archive, \
            archive.open("resources/controller.npz") as handle:
        path = variants / "midcabin_controller.npz"
        path.write_bytes(handle.read())
    problem = load_controller(path).problem
    G = problem.effective_matrix()
    assert G.shape == (3, 4)
    scale = np.real(np.trace(G.conj().T @ G)) / 4
    assert np.allclose(problem.R, 1e-3 * scale * np.eye(4), rtol=1e-12)
    y = np.array([0.3 + 0.2j, -0.5j, 1.0])                      # m/s^2 phasors
    u = problem.optimum(y)
    normal = G.conj().T @ (y + G @ u) + problem.R @ u
    assert np.linalg.norm(normal) < 1e-9 * np.linalg.norm(G.conj().T @ y)
    assert np.linalg.norm(y + G @ u) < 1e-2 * np.linalg.norm(y)
    # R > 0 is what makes it unique: the minimum-norm exact solution is close to it
    u_min = -np.linalg.pinv(G) @ y
    assert np.linalg.norm(u - u_min) < 0.05 * np.linalg.norm(u_min)


def test_orchestrator_build_variants_five_blade_system(variants):
    """``acsr_bo105_nb5.ssp``: Nb = 5 bound into all three components, the 5-blade IMP as its
    Controller, the 5-blade rotor's trim bound into the Fuselage."""
    from orchestrator.ssp import load_system

    system = load_system(variants / system_file(5))
    try:
        comps = system.components
        assert comps["Controller"].fmu_path.name == "ImpController_nb5.fmu"
        for name in ("Controller", "Rotor", "Fuselage"):
            assert comps[name].parameters["Nb"].value == 5
        assert comps["Fuselage"].parameters["trim.F0z"].value != 0.0
        assert comps["Fuselage"].parameters["imass.m33"].value > 50.0   # kg
    finally:
        system.close()


def test_orchestrator_build_variants_lookup():
    assert controller_file("imp", 4) == "ImpController.fmu"
    assert controller_file("IMP", 5) == "ImpController_nb5.fmu"
    assert controller_file("hhc", 5) == "HhcController_nb5.fmu"
    assert controller_file("imp-rearcabin") == "ImpControllerRearcabin.fmu"
    assert system_file(4) == "acsr_bo105.ssp" and system_file(5) == "acsr_bo105_nb5.ssp"
    with pytest.raises(CaseError, match="blades = 3 is outside the valid set 4, 5"):
        controller_file("imp", 3)
    with pytest.raises(CaseError, match="4 blades only"):
        controller_file("imp-midcabin", 5)
    with pytest.raises(CaseError, match="unknown controller 'pid'"):
        controller_file("pid", 4)
    assert issubclass(CaseError, ValueError)
