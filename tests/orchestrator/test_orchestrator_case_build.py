"""``acsr build``'s system file ``acsr_bo105.ssp`` (orchestrator/build/system.py), and the
shared build of the FMUs and the system that the other case tests use.

The build (five FMUs and the system, whose rotor trim compiles the rotor's numba kernels) is
made once per test run, shared by the pytest-xdist workers through a lock file.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from orchestrator.case.description import (
    CONTROLLER,
    FUSELAGE,
    HUB_KINEMATICS,
    HUB_LOADS,
    IMASS,
    ROTOR,
    TRIM_LOADS,
)
from orchestrator.ssp import load_system


def test_orchestrator_case_system_file_is_valid_and_wired(dist):
    """The SSP reads back through the schema-validating loader; components, connections and the
    rotor's trim outputs bound into the fuselage are as DESIGN.md section 3 asks."""
    path = dist / "acsr_bo105.ssp"
    system = load_system(path)  # schema + every check of orchestrator.ssp
    try:
        assert list(system.components) == [CONTROLLER, ROTOR, FUSELAGE]
        pairs = {(c.start_element, c.start_connector, c.end_element, c.end_connector)
                 for c in system.connections}
        for name in HUB_KINEMATICS:
            assert (FUSELAGE, name, ROTOR, name) in pairs
        for name in HUB_LOADS:
            assert (ROTOR, name, FUSELAGE, name) in pairs
        assert (ROTOR, "psi", CONTROLLER, "psi") in pairs
        for i in range(1, 5):
            assert (CONTROLLER, f"u[{i}]", FUSELAGE, f"act.u{i}") in pairs
        # the controller's recorded sensors feed y[1..9] in order
        sensors = [c.start_connector for c in system.connections
                   if c.end_element == CONTROLLER and c.end_connector.startswith("y[")]
        assert sensors == [f"{s}.a{a}" for s in ("pilot", "midcabin", "rearcabin")
                           for a in "xyz"]
        assert len(system.connections) == 18 + 6 + 9 + 1 + 4
        fus = system.components[FUSELAGE].parameters
        assert set(TRIM_LOADS + IMASS) <= set(fus)
        assert system.components[CONTROLLER].parameters["enabled"].value is False
        # bound trim: weight-dominated vertical hub force, symmetric positive interface mass
        assert 15e3 < fus["trim.F0z"].value < 25e3
        m = np.array([fus[n].value for n in IMASS]).reshape(6, 6)
        np.testing.assert_allclose(m, m.T, atol=1e-9 * np.abs(m).max())
        assert np.linalg.eigvalsh(m).min() > -1e-9 * np.abs(m).max()
        # the rigid blades' mass, four blades of about 27.3 kg (DESIGN.md section 4)
        assert m[2, 2] == pytest.approx(109.3, rel=0.01)
    finally:
        system.close()


def test_orchestrator_case_system_file_is_plain_ssp(dist):
    """Only standard SSP elements: inline parameter values (libcosim/ecos apply them), FMUs
    under resources/; the SSD validates against FMPy's copy of the SSP 1.0 schema."""
    import fmpy.ssp

    path = dist / "acsr_bo105.ssp"
    with zipfile.ZipFile(path) as archive:
        names = set(archive.namelist())
        ssd = etree.fromstring(archive.read("SystemStructure.ssd"))
    assert {"resources/Rotor.fmu", "resources/Fuselage.fmu",
            "resources/ImpController.fmu"} <= names
    schema_dir = Path(fmpy.ssp.__file__).parent / "schema"
    schema = etree.XMLSchema(etree.parse(str(schema_dir / "SystemStructureDescription.xsd")))
    assert schema.validate(ssd), schema.error_log
    assert not ssd.findall(".//{*}Annotation")


_LIBCOSIM_SCRIPT = """
import json, sys
import libcosimpy.CosimExecution as libcosim
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
log_output_level(CosimLogLevel.ERROR)
ex = libcosim.CosimExecution.from_ssp_file(sys.argv[1], step_size=786184)
index = {i.name.decode(): i.index for i in ex.slave_infos()}
obs = CosimObserver.create_time_series(buffer_size=20)
ex.add_observer(obs)
names = sys.argv[2].split(",")
refs = {}
for s in names:
    c, v = s.split(".", 1)
    vr = next(x.reference for x in ex.slave_variables(index[c]) if x.name.decode() == v)
    refs[s] = (index[c], vr)
    obs.start_time_series(index[c], vr, CosimVariableType.REAL)
ok = ex.step(step_count=5)
out = {s: list(obs.time_series_real_samples(sl, vr, from_step=0, sample_count=6)[2])
       for s, (sl, vr) in refs.items()}
print(json.dumps({"ok": bool(ok), "values": out}), flush=True)
"""


def test_orchestrator_case_system_runs_in_libcosim(dist):
    """libcosim (OSP, libcosimpy) reads the archive unchanged, applies its inline parameter
    sets (the Fuselage's trim loads and interface mass equal the values bound in the SSP) and
    steps the coupled system.  Run in a separate process: libcosim and fmpy hosting the same
    pythonfmu FMUs in one process can corrupt the heap at exit."""
    pytest.importorskip("libcosimpy.CosimExecution", reason="libcosimpy is not installed")
    import json
    import subprocess
    import sys

    ssp = dist / "acsr_bo105.ssp"
    names = ["Fuselage.trim.F0z", "Fuselage.trim.M0y", "Fuselage.imass.m33",
             "Fuselage.imass.m44", "Rotor.hub.Fz", "Fuselage.pilot.az"]
    proc = subprocess.run([sys.executable, "-c", _LIBCOSIM_SCRIPT, str(ssp), ",".join(names)],
                          capture_output=True, text=True, timeout=300)
    line = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    assert line, proc.stderr[-2000:]
    result = json.loads(line[-1])
    assert result["ok"]
    system = load_system(ssp)
    try:
        bound = system.components[FUSELAGE].parameters
        for name in names[:4]:
            value = result["values"][name]
            assert value[0] == pytest.approx(bound[name.split(".", 1)[1]].value, rel=1e-12)
    finally:
        system.close()
    for name in names[4:]:
        assert np.all(np.isfinite(result["values"][name]))
