"""Rotor.fmu (issue 5): built from fmus/rotor/fmu_adapter.py by orchestrator/build/rotor.py.

The FMU is built once per module into a temporary folder and driven through fmpy
(``fmus.fmi.runner.FmuInstance``, ``fmpy.simulate_fmu``), OSP libcosim and, where it runs,
the ``ecos`` command-line host.  References are independent of the FMU: the rotor core called
directly in this process (its own numba build), the core's harmonic-balance trim, and the
reference weight of DESIGN.md section 4.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import math
import os
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from fmus.fmi.builder import build_fmu, read_provenance
from fmus.fmi.hosts import libcosim_available, run_libcosim
from fmus.fmi.runner import FmuInstance
from fmus.rotor import RotorParameters
from fmus.rotor.fmu_adapter import (
    CONTRACT_LOAD_OUTPUTS,
    DEFAULT_STEP,
    HUB_INPUTS,
    HUB_OUTPUTS,
    IMASS_OUTPUTS,
    REAL_PARAMETERS,
    TRIM_LOAD_OUTPUTS,
)
from fmus.rotor.parameters import _FLOAT_RANGES, _INT_RANGES
from orchestrator.build.rotor import ROTOR_PACKAGE, fmu_specs

HUB_NAMES = [row[0] for row in HUB_INPUTS]
LOADS = [row[0] for row in HUB_OUTPUTS]
TIP = ["tip.w", "tip.v", "tip.phi"]
TRIM = ["trim.theta0", "trim.theta1c", "trim.theta1s", "trim.alphaR", "trim.phiS",
        "trim.lambda"]
WATCH = LOADS + TIP + ["psi"]
DEG = math.pi / 180.0
OMEGA = RotorParameters().Omega


# ----------------------------------------------------------------------------- fixtures
def _shared_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder shared by the xdist workers of this run (this session's folder otherwise)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@pytest.fixture(scope="module")
def rotor_fmu_and_extraction(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """Rotor.fmu built from the recipe, and one extraction shared by all instances here.

    Built and extracted once per test run, under a file lock, into a folder the xdist workers
    share; each worker then initialises and steps one instance from that extraction before
    its tests run.  Why: numba compiles the FMU's copy of the core once per process (about
    12 s of CPU) and caches it next to the extracted sources; with one shared extraction the
    second worker loads the first one's cache (about 4 s) instead of compiling again.
    """
    import fcntl

    (spec,) = fmu_specs()
    shared = _shared_folder(tmp_path_factory)
    with open(shared / "rotor_fmu.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            fmu = shared / "rotor_fmu" / "Rotor.fmu"
            unzip = shared / "rotor_fmu_extracted"
            if not unzip.is_dir():
                # the project's core sources as built (other work may edit them later)
                sources = {path.name: hashlib.sha256(path.read_bytes()).hexdigest()
                           for path in sorted(ROTOR_PACKAGE.glob("*.py"))}
                build_fmu(spec, fmu.parent)
                (shared / "rotor_fmu_sources.json").write_text(json.dumps(sources))
                extract(str(fmu), str(unzip))
            with FmuInstance(fmu, unzip_directory=unzip) as warm:  # compile or load the cache
                warm.initialize()
                warm.step(DEFAULT_STEP)
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    return fmu, str(unzip)


@pytest.fixture(scope="module")
def rotor_fmu(rotor_fmu_and_extraction: tuple[Path, str]) -> Path:
    """The built Rotor.fmu."""
    return rotor_fmu_and_extraction[0]


@pytest.fixture(scope="module")
def unzipped(rotor_fmu_and_extraction: tuple[Path, str]) -> str:
    """The shared extraction of Rotor.fmu."""
    return rotor_fmu_and_extraction[1]


@pytest.fixture(scope="module")
def core(rotor_fmu_and_extraction: tuple[Path, str]) -> SimpleNamespace:
    """The rotor core as the FMU carries it, imported in this process, called directly.

    The FMU's copy of ``fmus/rotor`` (byte-identical sources: checked by
    ``test_rotor_fmu_validates_and_declares_the_contract``), already compiled by numba in this
    process, so the reference costs no second compilation.  "The FMU reproduces the core"
    then isolates what the FMU adds: adapter, FMI transport, state handling.
    """
    package = read_provenance(rotor_fmu_and_extraction[0])["package"]
    rotor = importlib.import_module(f"{package}.rotor")
    trim = importlib.import_module(f"{package}.rotor.trim")
    return SimpleNamespace(RotorParameters=rotor.RotorParameters, BladeModel=rotor.BladeModel,
                           RotorSimulator=rotor.RotorSimulator, trim_rotor=trim.trim_rotor,
                           package=package)


@pytest.fixture(scope="module")
def default_trim(core: SimpleNamespace):
    """The core's own trim at the defaults (mu = 0.3), computed directly, not by the FMU."""
    params = core.RotorParameters()
    model = core.BladeModel(params)
    return params, model, core.trim_rotor(params, model)


def instance(fmu: Path, unzip: str, **parameters) -> FmuInstance:
    return FmuInstance(fmu, parameters, unzip_directory=unzip)


def hub_motion(t: float) -> np.ndarray:
    """A small multi-axis hub motion (18 kinematics, SI) that exercises every input class."""
    w = 4.0 * OMEGA
    s, c = math.sin(w * t), math.cos(w * t)
    hub = np.zeros(18)
    hub[3], hub[4] = 1e-4 * s, -2e-4 * c                 # rx, ry [rad]
    hub[6], hub[8] = 0.01 * c, 0.02 * s                  # vx, vz [m/s]
    hub[9], hub[10] = 3e-3 * s, 2e-3 * c                 # wx, wy [rad/s]
    hub[12], hub[14] = -0.01 * w * s, 0.02 * w * c       # ax, az [m/s2]
    hub[15], hub[17] = 3e-3 * w * c, 1e-3 * w * s        # alx, alz [rad/s2]
    return hub


def run_fmu(inst: FmuInstance, steps) -> np.ndarray:
    """Apply (dt, hub18) pairs; rows of WATCH after each step."""
    rows = []
    for dt, hub in steps:
        inst.set_values(dict(zip(HUB_NAMES, hub, strict=True)))
        inst.step(dt)
        rows.append(inst.get(*WATCH))
    return np.array(rows)


def mixed_steps(n_fixed: int = 45, n_moving: int = 60):
    """Hub fixed at 2 deg steps, then hub motion at 3 deg steps (sub-stepped 2 x 1.5 deg)."""
    steps, t = [], 0.0
    for _ in range(n_fixed):
        steps.append((2 * DEG / OMEGA, np.zeros(18)))
        t += 2 * DEG / OMEGA
    for _ in range(n_moving):
        steps.append((3 * DEG / OMEGA, hub_motion(t)))
        t += 3 * DEG / OMEGA
    return steps



# ----------------------------------------------------------------------------- description
def test_rotor_fmu_validates_and_declares_the_contract(rotor_fmu: Path) -> None:
    assert validate_fmu(str(rotor_fmu)) == []
    md = read_model_description(str(rotor_fmu))
    by_name = {v.name: v for v in md.modelVariables}
    contract_parameters = ["Nb", "R", "Omega", "mu", "CW", "lock", "sigma", "lift_slope", "cd0",
                           "rho_air", "EIflap_nd", "EIlag_nd", "GJ_nd", "km_nd", "zeta_flap",
                           "zeta_lag", "zeta_torsion", "f_nd", "h_nd", "hub_mass",
                           "n_harmonics", "trim", "theta0", "theta1c", "theta1s", "alphaR",
                           "n_flap", "n_lag", "n_torsion"]
    for name in contract_parameters:
        assert by_name[name].causality == "parameter", name
    assert by_name["trim"].type == "Boolean" and by_name["Nb"].type == "Integer"
    assert [by_name[n].start for n in ("Nb", "n_flap", "n_lag", "n_torsion")] == [
        "4", "3", "2", "2"]
    # every range of RotorParameters' validation appears as min/max
    for name, (lo, hi, _, _) in _FLOAT_RANGES.items():
        var = by_name[name]
        assert float(var.min) == lo, name
        assert (var.max is None) if math.isinf(hi) else (float(var.max) == hi), name
    for name, (lo, hi) in _INT_RANGES.items():
        assert (int(by_name[name].min), int(by_name[name].max)) == (lo, hi), name
    for name in REAL_PARAMETERS:
        assert float(by_name[name].start) == getattr(RotorParameters(), name), name
    units = {"hub.x": "m", "hub.rx": "rad", "hub.vz": "m/s", "hub.wy": "rad/s",
             "hub.az": "m/s2", "hub.alz": "rad/s2", "hub.Fz": "N", "hub.Mz": "N.m",
             "psi": "rad", "tip.w": "m", "tip.v": "m", "tip.phi": "rad", "trim.theta0": "rad",
             "trim.lambda": "1", "trim.F0z": "N", "trim.M0x": "N.m", "imass.m11": "kg",
             "imass.m66": "kg.m2", "Omega": "rad/s", "R": "m", "rho_air": "kg/m3"}
    for name, unit in units.items():
        assert by_name[name].unit == unit, name
    assert [v.name for v in md.modelVariables if v.causality == "input"] == HUB_NAMES
    outputs = {v.name: v for v in md.modelVariables if v.causality == "output"}
    expected = LOADS + TIP + TRIM + ["psi"] + [r[0] for r in TRIM_LOAD_OUTPUTS] + [
        r[0] for r in IMASS_OUTPUTS] + [r[0] for r in CONTRACT_LOAD_OUTPUTS]
    assert sorted(outputs) == sorted(expected)
    assert len([n for n in outputs if n.startswith("imass.m")]) == 36
    assert all(outputs[n].initial == "calculated" for n in expected)
    # trim and interface-mass outputs are initial unknowns that depend on parameters
    unknowns = {u.variable.name: u for u in md.outputs}
    initial = {u.variable.name: [d.name for d in (u.dependencies or [])]
               for u in md.initialUnknowns}
    assert set(unknowns) == set(expected)
    assert "mu" in initial["trim.theta0"] and "Nb" in initial["imass.m11"]
    assert "interface_mass" in initial["imass.m11"] and "rho_air" in initial["imass.m11"]
    split = by_name["interface_mass"]
    assert split.type == "Integer" and split.causality == "parameter"
    assert (split.start, split.min, split.max) == ("2", "1", "2")
    assert "Omega" not in initial["imass.m11"]  # the blades' mass does not depend on Omega
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert float(md.defaultExperiment.stepSize) == pytest.approx(2 * DEG / OMEGA, rel=1e-15)
    assert float(md.defaultExperiment.stopTime) == pytest.approx(7 * 2 * math.pi / OMEGA)
    with zipfile.ZipFile(rotor_fmu) as archive:
        names = archive.namelist()
        root = ET.fromstring(archive.read("modelDescription.xml"))
    assert not any("plot_" in n or "trim_report" in n for n in names)  # design-time modules
    # the FMU carries the project's rotor core unchanged (what the "core" fixture relies on)
    package = read_provenance(rotor_fmu)["package"]
    prefix = f"resources/{package}/rotor/"
    copied = [n for n in names if n.startswith(prefix) and n.endswith(".py")]
    assert f"{prefix}time_domain.py" in copied and f"{prefix}fmu_adapter.py" in copied
    sources = json.loads((rotor_fmu.parent.parent / "rotor_fmu_sources.json").read_text())
    with zipfile.ZipFile(rotor_fmu) as archive:
        for name in copied:
            digest = hashlib.sha256(archive.read(name)).hexdigest()
            assert digest == sources[name[len(prefix):]], name
    assert root.find("UnitDefinitions") is not None


# ----------------------------------------------------------------------------- physics
def _last_revolution_harmonics(result, nb: int) -> tuple[np.ndarray, float]:
    """|harmonic n| of hub.Fz, n = 0..N/2, over the last revolution of a simulate_fmu result."""
    t = result["time"]
    h = t[1] - t[0]
    per_rev = round(2 * math.pi / OMEGA / h)
    fz = result["hub.Fz"][-per_rev - 1:-1]  # one whole revolution, end point excluded
    spectrum = np.abs(np.fft.rfft(fz)) / per_rev
    spectrum[1:] *= 2.0
    return spectrum, h


@pytest.mark.parametrize("nb", [4, 5])
def test_rotor_fmu_simulate_defaults_trims_and_shows_nbrev(rotor_fmu: Path, nb: int,
                                                           default_trim, core) -> None:
    """``fmpy simulate`` on the defaults: trimmed at mu = 0.3, hub fixed, Nb/rev hub loads."""
    start = {} if nb == 4 else {"Nb": 5}
    result = simulate_fmu(str(rotor_fmu), start_values=start,
                          output=LOADS + TRIM + ["psi", "trim.F0z"])
    assert result["time"][-1] == pytest.approx(7 * 2 * math.pi / OMEGA)
    params = RotorParameters(Nb=nb)
    trimmed = default_trim[2] if nb == 4 else core.trim_rotor(core.RotorParameters(Nb=nb))
    # the FMU's trim is the core's trim (same code, same input): bitwise
    assert result["trim.theta0"][-1] == trimmed.theta0
    assert result["trim.lambda"][-1] == trimmed.inflow
    assert result["trim.F0z"][0] == trimmed.mean_hub_loads[2]
    assert math.degrees(result["trim.theta0"][-1]) == pytest.approx(
        9.152 if nb == 4 else 9.159, abs=0.05)  # docs/rotor_trim.md table, mu = 0.3 (the
    # core's reverse-flow treatment is still being refined: numbers move in the third decimal)
    spectrum, _ = _last_revolution_harmonics(result, nb)
    dominant = int(np.argmax(spectrum[1:])) + 1
    assert dominant == nb
    # only multiples of Nb/rev (identical blades): measured 1e-4 (Nb = 4), 3e-6 (Nb = 5)
    harmonic = np.arange(spectrum.size)
    assert spectrum[harmonic % nb != 0].max() < 1e-3 * spectrum[nb]
    # mean thrust balances the airframe's weight and drag at the trimmed attitude (trim
    # equations of docs/rotor_trim.md, closed form): Fz = W_a cos(aR) cos(phiS) + D sin(aR)
    alpha, phi = result["trim.alphaR"][-1], result["trim.phiS"][-1]
    speed = params.mu * params.tip_speed / math.cos(alpha)
    drag = 0.5 * params.rho_air * speed**2 * params.flat_plate_area
    w_airframe = params.weight - params.rotor_mass * params.gravity
    fz_balance = w_airframe * math.cos(alpha) * math.cos(phi) + drag * math.sin(alpha)
    assert spectrum[0] == pytest.approx(fz_balance, rel=1e-4)
    # the time-domain Nb/rev amplitude agrees with the harmonic-balance solution
    # (measured 4e-5 for Nb = 4, 3e-4 for Nb = 5)
    assert spectrum[nb] == pytest.approx(trimmed.nbrev_hub_loads[2], rel=0.01)


def test_rotor_fmu_reproduces_the_core(rotor_fmu: Path, unzipped: str, default_trim,
                                       core: SimpleNamespace) -> None:
    """fmpy-stepped FMU = core stepped directly, hub fixed and then moving: bitwise, for both
    interface masses (1: M_inst added back and output in imass.*; 2, the default: M_r); the
    contract loads loads.* = F_blades + M_r a_hub in both."""
    params, model, trimmed = default_trim
    contract = [r[0] for r in CONTRACT_LOAD_OUTPUTS]
    for flag, add_back in ((1, "instantaneous"), (2, "rigid")):
        sim = core.RotorSimulator.from_periodic(model, trimmed.flight, trimmed.periodic, 0.0,
                                                add_back=add_back)
        steps = mixed_steps()
        reference, rigid = [], []
        for dt, hub in steps:
            loads = sim.step(dt, hub)
            reference.append(np.concatenate([loads, sim.tip_response(), [sim.psi]]))
            rigid.append(sim.rigid_hub_loads)
        reference = np.array(reference)
        inst = instance(rotor_fmu, unzipped, **({} if flag == 2 else {"interface_mass": flag}))
        inst.initialize()
        initial = inst.get(*LOADS)
        imass = np.array(inst.get(*[r[0] for r in IMASS_OUTPUTS])).reshape(6, 6)
        rows, rows_contract = [], []
        for dt, hub in steps:
            inst.set_values(dict(zip(HUB_NAMES, hub, strict=True)))
            inst.step(dt)
            rows.append(inst.get(*WATCH))
            rows_contract.append(inst.get(*contract))
        rows = np.array(rows)
        inst.close()
        assert np.array_equal(initial, core.RotorSimulator.from_periodic(
            model, trimmed.flight, trimmed.periodic, 0.0).hub_loads)
        assert np.array_equal(rows, reference)
        np.testing.assert_array_equal(rows_contract, rigid)
        if flag == 1:
            assert np.array_equal(imass, model.instantaneous_interface_mass)
            assert np.all(np.diag(imass) < np.diag(model.interface_mass))
            # the contract loads differ from the interface loads once the hub moves
            assert np.abs(np.array(rows_contract)[-1] - rows[-1, :6]).max() > 1.0
        else:
            assert np.array_equal(imass, model.interface_mass)
            assert imass[0, 0] == pytest.approx(params.rotor_mass)  # 109.29 kg
            np.testing.assert_array_equal(rows_contract, rows[:, :6])
    # the hub motion really changes the loads (the inputs arrive in the core)
    fixed = core.RotorSimulator.from_periodic(model, trimmed.flight, trimmed.periodic, 0.0)
    still = np.array([fixed.step(dt, None) for dt, _ in steps])
    assert np.max(np.abs(still[45:, 2] - rows[45:, 2])) > 100.0  # N
    assert rows[-1, -1] == pytest.approx((45 * 2 + 60 * 3) * DEG, rel=1e-13)


def test_rotor_fmu_fixed_controls_and_numba_use(rotor_fmu: Path, unzipped: str,
                                                core: SimpleNamespace) -> None:
    """trim = false: the given controls; the FMU's core copy uses numba when it is present."""

    from fmus.rotor import kernels

    controls = {"theta0": 0.15, "theta1c": 0.02, "theta1s": -0.08, "alphaR": 0.05}
    inst = instance(rotor_fmu, unzipped, trim=False, Nb=5, mu=0.2, **controls)
    inst.initialize()
    values = dict(zip(TRIM, inst.get(*TRIM), strict=True))
    rows = run_fmu(inst, [(DEFAULT_STEP, np.zeros(18))] * 10)
    inst.close()
    reference = core.trim_rotor(core.RotorParameters(trim=False, Nb=5, mu=0.2, **controls))
    for name, value in controls.items():
        assert values[f"trim.{name}"] == value
    assert values["trim.phiS"] == 0.0
    assert values["trim.lambda"] == reference.inflow  # momentum inflow of the core
    assert np.all(np.isfinite(rows))
    fmu_kernels = sys.modules[f"{core.package}.rotor.kernels"]
    assert fmu_kernels is not kernels and fmu_kernels.HAVE_NUMBA == kernels.HAVE_NUMBA


# ----------------------------------------------------------------------------- state, reset
def test_rotor_fmu_rollback_is_bitwise(rotor_fmu: Path, unzipped: str) -> None:
    steps = mixed_steps(10, 40)
    inst = instance(rotor_fmu, unzipped)
    inst.initialize()
    run_fmu(inst, steps[:20])
    saved_time = inst.time
    state = inst.save_state()
    first = run_fmu(inst, steps[20:])
    inst.restore_state(state, saved_time)
    again = run_fmu(inst, steps[20:])
    data = inst.serialize_state(state)
    restored = inst.deserialize_state(data)
    inst.restore_state(restored, saved_time)
    deserialized = run_fmu(inst, steps[20:])
    inst.restore_state(state, saved_time)  # the same state twice
    third = run_fmu(inst, steps[20:])
    inst.free_state(state)
    inst.free_state(restored)
    inst.close()
    assert not np.array_equal(first[0], first[-1])
    assert np.array_equal(first, again)
    assert np.array_equal(first, deserialized)
    assert np.array_equal(first, third)
    assert len(data) < 20_000  # the state holds the blade states, not the model (bytes)


def test_rotor_fmu_reset_and_two_independent_instances(rotor_fmu: Path, unzipped: str) -> None:
    steps = mixed_steps(5, 25)
    solo = instance(rotor_fmu, unzipped)
    solo.initialize()
    solo_rows = run_fmu(solo, steps)
    solo.reset()                           # fmi2Reset: defaults again, re-run bitwise
    solo.initialize()
    assert np.array_equal(run_fmu(solo, steps), solo_rows)
    solo.reset({"mu": 0.2})
    solo.initialize()
    mu02 = run_fmu(solo, steps)
    solo.close()
    assert not np.array_equal(mu02, solo_rows)
    a = instance(rotor_fmu, unzipped)
    b = instance(rotor_fmu, unzipped, mu=0.2)
    a.initialize()
    b.initialize()
    rows_a, rows_b = [], []
    for k in range(len(steps)):             # interleaved steps in one process
        rows_a.append(run_fmu(a, steps[k:k + 1])[0])
        rows_b.append(run_fmu(b, steps[k:k + 1])[0])
    a.close()
    b.close()
    assert np.array_equal(np.array(rows_a), solo_rows)
    assert np.array_equal(np.array(rows_b), mu02)


# ----------------------------------------------------------------------------- errors
@pytest.mark.parametrize(("parameters", "message"), [
    ({"Nb": 9}, "Nb = 9 is outside the valid range 2..8"),
    ({"mu": 0.6}, "mu = 0.6 is outside the valid range 0..0.5"),
    ({"R": 0.0}, "R = 0.0 is outside the valid range (0, inf)"),   # open bound: the core
    ({"CW": 0.05}, "theta0 = 0.92"),                                 # trim leaves the model
])
def test_rotor_fmu_bad_parameter_is_reported_and_the_host_survives(
        rotor_fmu: Path, unzipped: str, parameters: dict, message: str) -> None:
    inst = instance(rotor_fmu, unzipped, **parameters)
    inst.initialize()  # deferred policy: no fatal status during initialisation
    assert message in inst.log.text()
    with pytest.raises(FMICallException) as failure:
        inst.step(DEFAULT_STEP)
    assert failure.value.status == 2  # fmi2Discard
    assert message in inst.messages[-1][2]
    inst.close()


def test_rotor_fmu_nonfinite_input_and_bad_step_are_refused(rotor_fmu: Path,
                                                            unzipped: str) -> None:
    steps = mixed_steps(4, 6)
    inst = instance(rotor_fmu, unzipped)
    inst.initialize()
    run_fmu(inst, steps[:5])
    for value, text in ((math.nan, "nan"), (math.inf, "inf")):
        inst.set_values({"hub.az": value})
        with pytest.raises(FMICallException) as failure:
            inst.slave.doStep(inst.time, DEFAULT_STEP)
        assert failure.value.status == 2
        assert f"non-finite input hub.az = {text}" in inst.messages[-1][2]
    inst.set_values({"hub.az": 0.0})
    with pytest.raises(FMICallException):
        inst.slave.doStep(inst.time, 0.0)
    assert "step_size = 0.0 is outside the valid range (0, inf) s" in inst.messages[-1][2]
    after = run_fmu(inst, steps[5:])  # finite input again: stepping resumes, no half step
    inst.close()
    reference = instance(rotor_fmu, unzipped)
    reference.initialize()
    assert np.array_equal(run_fmu(reference, steps)[5:], after)
    reference.close()


# ----------------------------------------------------------------------------- libcosim
libcosim = pytest.mark.skipif(not libcosim_available(),
                              reason="libcosimpy is not installed in this environment")
STEP_NS = round(DEFAULT_STEP * 1e9)  # libcosim counts integer nanoseconds


@libcosim
def test_rotor_fmu_libcosim_matches_fmpy_over_one_revolution(rotor_fmu: Path,
                                                             unzipped: str) -> None:
    h = STEP_NS * 1e-9
    n = 180
    az = 0.5 * np.sin(4 * OMEGA * h * np.arange(n))
    inst = instance(rotor_fmu, unzipped)
    inst.initialize()
    reference = run_fmu(inst, [(h, np.eye(18)[14] * a) for a in az])
    inst.close()
    rows = run_libcosim(rotor_fmu, WATCH, h, n, inputs={"hub.az": az})
    # libcosim hands the FMU steps converted from integer nanoseconds (differences of
    # times): the azimuth differs by a few ulp per step, 3e-14 rad after a revolution; the
    # loads follow it (measured: largest difference 1e-12 of the largest value)
    scale = np.max(np.abs(reference), axis=0)
    assert np.all(np.abs(rows - reference) <= 1e-10 * scale)
    assert np.max(np.abs(rows[:, -1] - reference[:, -1])) < 1e-12  # psi [rad]


@libcosim
def test_rotor_fmu_libcosim_survives_bad_parameter_and_nan(
        rotor_fmu: Path, capfd: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(RuntimeError, match="step 1 failed"):
        run_libcosim(rotor_fmu, ["hub.Fz"], STEP_NS * 1e-9, 2, parameters={"Nb": 9})
    captured = capfd.readouterr()
    assert "Nb = 9 is outside the valid range 2..8" in captured.out + captured.err
    with pytest.raises(RuntimeError, match="step 3 failed"):
        run_libcosim(rotor_fmu, ["hub.Fz"], STEP_NS * 1e-9, 4,
                     inputs={"hub.vz": [0.0, 0.0, math.nan, 0.0]})
    captured = capfd.readouterr()
    assert "non-finite input hub.vz = nan" in captured.out + captured.err


# ----------------------------------------------------------------------------- ecos
def _ecos_setup(folder: Path) -> tuple[list[str], dict[str, str]] | str:
    """(command, environment) to run the ``ecos`` CLI, or the reason it cannot run here."""
    import ctypes.util
    import importlib.util
    import shutil
    import sysconfig

    spec = importlib.util.find_spec("ecospy")
    if spec is None or spec.origin is None:
        return "ecospy (the ecos command-line host) is not installed"
    binaries = Path(spec.origin).parent / "binaries"
    if not (binaries / "ecos").is_file():
        return f"ecospy has no Linux ecos binary in {binaries}"
    if ctypes.util.find_library("tbb") is None:
        return "ecos needs Debian's libtbb12 (libtbb.so.12), which is not installed"
    libpython = Path(sysconfig.get_config_var("LIBDIR") or "") / sysconfig.get_config_var(
        "LDLIBRARY")
    if not libpython.is_file():
        return f"the Python shared library {libpython} is missing (ecos must preload it)"
    folder.mkdir(parents=True, exist_ok=True)
    for name in ("ecos", "proxyfmu", "libecosc.so"):  # the wheel drops the execute bit
        target = folder / name
        shutil.copy(binaries / name, target)
        target.chmod(0o755)
    env = dict(os.environ)
    env["LD_PRELOAD"] = str(libpython)
    env["LD_LIBRARY_PATH"] = str(folder)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    # the embedded interpreter pays numba's compilation (about 10 s) in a new process; the
    # numpy fallback runs the same formulas (round-off apart) in about 2 s
    env["ACSR_NO_NUMBA"] = "1"
    return [str(folder / "ecos")], env


def test_rotor_fmu_ecos_matches_fmpy_over_one_revolution(rotor_fmu: Path, unzipped: str,
                                                         tmp_path: Path) -> None:
    import csv
    import subprocess

    setup = _ecos_setup(tmp_path / "ecos")
    if isinstance(setup, str):
        pytest.skip(setup)
    command, env = setup
    n = 180
    h = DEFAULT_STEP
    done = subprocess.run(
        [*command, "simulate", "--path", str(rotor_fmu), "--stepSize", repr(h), "--stopTime",
         repr(n * h), "--logLevel", "warn"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    with open(tmp_path / "Rotor.csv", newline="") as stream:
        table = list(csv.reader(stream, skipinitialspace=True))
    header = [name.removeprefix("instance::").removesuffix("[REAL]") for name in table[0]]
    columns = [header.index(name) for name in WATCH]
    rows = np.array([[float(row[c]) for c in columns] for row in table[2:]])  # after steps
    inst = instance(rotor_fmu, unzipped)
    inst.initialize()
    reference = run_fmu(inst, [(h, np.zeros(18))] * n)
    inst.close()
    assert rows.shape == reference.shape
    # ecos writes its CSV with six decimals: agreement to the printed precision
    assert np.all(np.abs(rows - reference) <= 5.1e-7 + 1e-12 * np.abs(reference))


# ----------------------------------------------------------------------------- fresh venv
@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("ACSR_SLOW") != "1",
                    reason="creates a virtual environment from PyPI (about 30 s) and runs the "
                           "numpy fallback; set ACSR_SLOW=1 to run")
def test_rotor_fmu_runs_in_a_fresh_environment_without_numba(rotor_fmu: Path,
                                                             tmp_path: Path) -> None:
    from fmus.fmi.fresh_env import check_fmus, create_env

    timings = create_env(tmp_path / "env")
    report = check_fmus(tmp_path / "env", [rotor_fmu])
    entry = report["fmus"][str(rotor_fmu.resolve())]
    print(f"fresh environment: venv {timings['venv_s']:.1f} s, install "
          f"{timings['install_s']:.1f} s, checks {report['run_s']:.1f} s, simulate "
          f"{entry['simulate_s']:.1f} s (numpy fallback)")
    assert report["project_importable"] is False and report["pythonfmu_importable"] is False
    assert entry["problems"] == []
    assert "error" not in entry["simulate"], entry["simulate"]
    names = entry["simulate"]["names"]
    here = simulate_fmu(str(rotor_fmu))
    # fmpy's simulate_fmu stops quietly at a discarded step: check that both ran to the end
    assert here["time"][-1] == pytest.approx(7 * 2 * math.pi / OMEGA)
    assert entry["simulate"]["rows"] == len(here)
    last_here = [float(here[name][-1]) for name in names]
    # numpy fallback there, numba here: the same formulas, round-off apart
    assert np.allclose(entry["simulate"]["last"], last_here, rtol=1e-9, atol=1e-9)
