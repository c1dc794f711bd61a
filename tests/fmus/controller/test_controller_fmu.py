"""Controller FMUs (issue 5): ImpController, AcsrController, HhcController, the leg-force
variant and a user state space, built once per module and run through fmpy and libcosim.

The default FMUs are designed on the coupled rotor + airframe transfer ``G_c`` at mu = 0.3
(computed once per test process by :func:`coupled_design`, shared with the build through its
cache).  The reference for "reproduces its core" is an independent design: the test builds its
own regulation problem from the case's fuselage plant and the same ``G_c`` with the core's
public functions (``regulation_problem(..., design_transfer=G_c)``, ``design_*``; default R, not
the recipe's R-scaling code) and steps that controller directly.  The loop with the fuselage
alone is checked with the rigid-mass designs (``design="rigid"``): a design on ``G_c`` is not
stable on the rigid-mass fuselage (docs/controller.md section 11).
"""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from fmus.controller import (
    CommonParameters,
    design_acsr,
    design_hhc,
    design_imp,
    from_statespace,
    regulation_problem,
)
from fmus.controller.closed_loop import DisturbedPlant, simulate
from fmus.controller.harmonic_analysis import fit_phasor
from fmus.controller.regulation import LEG_FORCES
from fmus.fmi.builder import build_all, read_provenance
from fmus.fmi.hosts import libcosim_available, run_libcosim
from fmus.fmi.runner import FmuInstance
from orchestrator.build.controllers import (
    DEFAULT_FORCE_LIMIT,
    DEFAULT_SENSORS,
    DISTURBANCE,
    FmuAsController,
    build_user_controller,
    controller_spec,
    coupled_design,
    design_plant,
    fmu_specs,
    transfer_hash,
)

OMEGA = 44.4
DT = 2.0 * math.pi / 180.0 / OMEGA
STEPS_PER_REV = 180
KINDS = ("Imp", "Acsr", "Hhc")
DESIGNS = {"Imp": design_imp, "Acsr": design_acsr, "Hhc": design_hhc}


@pytest.fixture(scope="module")
def dist(tmp_path_factory):
    out = tmp_path_factory.mktemp("controller_fmus")
    work = tmp_path_factory.mktemp("controller_work")
    specs = fmu_specs(work_dir=work)
    specs.append(controller_spec("imp", regulated="leg_forces", work_dir=work))
    build_all(specs, out)
    return out


@pytest.fixture(scope="module")
def coupled():
    return coupled_design()          # mu = 0.3, fixed trim: the build's default (cached)


@pytest.fixture(scope="module")
def plant(coupled):
    return coupled


@pytest.fixture(scope="module")
def dist_rigid(tmp_path_factory):
    out = tmp_path_factory.mktemp("controller_fmus_rigid")
    # target "sampled": the loop test below checks the optimum of the sampled loop
    build_all(fmu_specs(design="rigid", target="sampled",
                        work_dir=tmp_path_factory.mktemp("rigid_work")), out)
    return out


@pytest.fixture(scope="module")
def plant_rigid():
    return design_plant()


def _core(design, kind, sensors=DEFAULT_SENSORS, regulated="sensors", dt=DT,
          target="continuous", **options):
    """Independent core design: ``design`` is a ``CoupledDesign`` (plant and G_c rows of
    ``sensors``) or a rigid-mass ``DesignPlant``; ``target`` that of ``controller_spec``'s
    default."""
    common = CommonParameters(dt=dt, force_limit=DEFAULT_FORCE_LIMIT)
    if hasattr(design, "transfer"):
        pr = regulation_problem(design.plant, regulated=regulated, sensors=sensors,
                                common=common, design_transfer=design.matrix(sensors),
                                target=target)
    else:
        pr = regulation_problem(design, regulated=regulated, sensors=sensors, common=common,
                                target=target)
    ctrl = DESIGNS[kind](pr, **options)
    ctrl.enabled = True
    return ctrl


def _signals(n_steps, n_sensors, dt=DT, seed=3):
    """Sensor samples: a 4/rev sinusoid per sensor with random phasors [m/s^2], azimuth."""
    rng = np.random.default_rng(seed)
    Y = rng.normal(size=n_sensors) + 1j * rng.normal(size=n_sensors)
    t = np.arange(n_steps) * dt
    psi = np.mod(OMEGA * t, 2.0 * math.pi)
    y = np.real(Y[None, :] * np.exp(1j * 4.0 * OMEGA * t)[:, None]) + 0.2
    return y, psi


def _run_fmu(inst, y, psi, step=DT):
    names = [f"y[{i + 1}]" for i in range(y.shape[1])]
    out = []
    for k in range(len(psi)):
        inst.set_values({**dict(zip(names, y[k], strict=True)), "psi": psi[k]})
        inst.step(step)
        out.append(inst.get("u[1]", "u[2]", "u[3]", "u[4]"))
    return np.array(out)


def _run_core(ctrl, y, psi):
    return np.array([ctrl.step(y[k], psi[k]) for k in range(len(psi))])


def _fmu(dist, kind):
    return dist / f"{kind}Controller.fmu"


# ----------------------------------------------------------------------------- FMI checks
def test_controller_fmu_validate(dist, dist_rigid):
    fmus = sorted(dist.glob("*.fmu")) + sorted(dist_rigid.glob("*.fmu"))
    assert len(fmus) == 7
    for fmu in fmus:
        assert validate_fmu(str(fmu)) == [], fmu.name


def test_controller_fmu_provenance_records_sensors_and_plant_hash(dist, coupled):
    for name in ("ImpController", "AcsrController", "HhcController", "ImpControllerLegForces"):
        record = read_provenance(dist / f"{name}.fmu")["inputs"]
        expected = LEG_FORCES if name.endswith("LegForces") else DEFAULT_SENSORS
        assert record["sensors"] == list(expected)
        assert record["plant_hash"] == coupled.plant.model_hash()
        with zipfile.ZipFile(dist / f"{name}.fmu") as archive:
            info = json.loads(archive.read("resources/controller.json"))
            assert "resources/controller.npz" in archive.namelist()
        assert info["sensors"] == list(expected)
        assert info["plant_hash"] == coupled.plant.model_hash()
        units = {"N"} if name.endswith("LegForces") else {"m/s2"}
        assert set(info["sensor_units"]) == units


def test_controller_fmu_records_the_coupled_design(dist, coupled):
    """Default FMUs: design "coupled" at mu = 0.3, the stored design transfer is G_c of the
    regulated channels (hash recorded), and the plant hash is that of the model the Fuselage
    FMU builds from the parameters the system file binds (the rotor's interface mass; built
    here through the fuselage adapter's own parameter mapping and the rotor core at another
    mu: the model does not depend on mu or on the trim loads)."""
    from fmus.controller import DesignPlant, load_controller
    from fmus.fuselage import build_reference_fuselage
    from fmus.fuselage import fmu_adapter as fuselage_adapter
    from fmus.rotor import BladeModel, RotorParameters

    values = fuselage_adapter.default_parameter_values()
    imass = BladeModel(RotorParameters(mu=0.2)).interface_mass
    values.update(zip(fuselage_adapter.IMASS_NAMES, imass.ravel().tolist(), strict=True))
    fuselage = build_reference_fuselage(fuselage_adapter.model_options(values))
    fmu_plant_hash = DesignPlant.from_model(fuselage.state_space).model_hash()
    assert fmu_plant_hash != design_plant().model_hash()   # not the rigid design's default
    for name in ("ImpController", "AcsrController", "HhcController", "ImpControllerLegForces"):
        sensors = LEG_FORCES if name.endswith("LegForces") else DEFAULT_SENSORS
        G_c = coupled.matrix(sensors)
        with zipfile.ZipFile(dist / f"{name}.fmu") as archive:
            info = json.loads(archive.read("resources/controller.json"))
            stored = archive.read("resources/controller.npz")
        prov = read_provenance(dist / f"{name}.fmu")["inputs"]
        for record in (info, prov):
            assert record["design"] == "coupled" and record["plant_hash"] == fmu_plant_hash
            assert record["coupled"]["mu"] == 0.3 and record["coupled"]["trim"] == "fixed"
            assert record["coupled"]["transfer_sha256"] == transfer_hash(G_c, sensors, 4 * OMEGA)
        npz = dist.parent / f"{name}_stored.npz"
        npz.write_bytes(stored)
        problem = load_controller(npz).problem
        np.testing.assert_array_equal(problem.design_transfer, G_c)
        assert problem.design_omega == pytest.approx(4 * OMEGA, rel=1e-14)
    assert np.linalg.norm(coupled.transfer) > 0.0 and np.all(np.isfinite(coupled.transfer))


def test_controller_spec_refuses_bad_design_options(coupled):
    with pytest.raises(ValueError, match="design = 'flexible' is outside the valid set"):
        controller_spec("imp", design="flexible")
    with pytest.raises(ValueError, match="trim = 'free' is outside the valid set"):
        coupled_design(trim="free")
    with pytest.raises(ValueError, match="common.Omega = 40 rad/s differs"):
        controller_spec("imp", common=CommonParameters(Omega=40.0, dt=DT))
    with pytest.raises(ValueError, match="sensors: 'hub.ax' is not among the channels"):
        coupled.matrix(["pilot.az", "hub.ax"])


def test_controller_fmu_rigid_variant_records_the_rigid_design(dist_rigid, plant_rigid):
    for name in ("ImpController", "AcsrController", "HhcController"):
        info = read_provenance(dist_rigid / f"{name}.fmu")["inputs"]
        assert info["design"] == "rigid" and "coupled" not in info
        assert info["plant_hash"] == plant_rigid.model_hash()


@pytest.mark.parametrize("kind", KINDS)
def test_controller_fmu_simulate_zero_inputs_give_zero_outputs(dist, kind):
    result = simulate_fmu(str(_fmu(dist, kind)))          # the FMU's DefaultExperiment
    assert len(result) == 1001                              # every step accepted ...
    assert result["time"][-1] == 1000 * DT                  # ... up to the stop time
    for i in range(1, 5):
        assert np.all(result[f"u[{i}]"] == 0.0)
    # and the same FMU on defaults does answer a non-zero input (engaged by default)
    with FmuInstance(_fmu(dist, kind)) as inst:
        inst.initialize()
        y, psi = _signals(6 * STEPS_PER_REV, 9)
        assert np.abs(_run_fmu(inst, y, psi)).max() > 1.0


@pytest.mark.parametrize("kind", KINDS)
def test_controller_fmu_reproduces_its_core(dist, plant, kind):
    y, psi = _signals(7 * STEPS_PER_REV, 9)
    core = _core(plant, kind)
    expected = _run_core(core, y, psi)
    with FmuInstance(_fmu(dist, kind)) as inst:
        inst.initialize()
        got = _run_fmu(inst, y, psi)
    assert np.abs(expected).max() > 100.0          # the controllers did act [N]
    np.testing.assert_array_equal(got, expected)  # bitwise


def test_controller_fmu_design_parameters_reach_the_core(dist, plant):
    y, psi = _signals(9 * STEPS_PER_REV, 9)
    core = _core(plant, "Hhc", alpha=0.3, settle_revs=3)
    with FmuInstance(_fmu(dist, "Hhc"), parameters={"alpha": 0.3, "settle_revs": 3}) as inst:
        inst.initialize()
        np.testing.assert_array_equal(_run_fmu(inst, y, psi), _run_core(core, y, psi))
    core = _core(plant, "Imp", time_constant_revs=3.0)
    with FmuInstance(_fmu(dist, "Imp"), parameters={"time_constant_revs": 3.0}) as inst:
        inst.initialize()
        np.testing.assert_array_equal(_run_fmu(inst, y[:400], psi[:400]),
                                      _run_core(core, y[:400], psi[:400]))


def test_controller_fmu_leg_force_variant_reproduces_its_core(dist, plant):
    y, psi = _signals(300, 4)
    core = _core(plant, "Imp", sensors=LEG_FORCES, regulated="leg_forces")
    with FmuInstance(dist / "ImpControllerLegForces.fmu") as inst:
        inst.initialize()
        np.testing.assert_array_equal(_run_fmu(inst, y, psi), _run_core(core, y, psi))


def test_controller_fmu_other_step_is_rediscretised_then_held(dist, plant):
    step = DT / 2.0
    y, psi = _signals(200, 9, dt=step)
    expected = _run_core(_core(plant, "Imp").for_step(step), y, psi)
    with FmuInstance(_fmu(dist, "Imp")) as inst:
        inst.initialize()
        np.testing.assert_array_equal(_run_fmu(inst, y, psi, step), expected)
        before = inst.get("u[1]")
        with pytest.raises(FMICallException) as err:
            inst.step(DT)                           # a changed step is refused ...
        assert err.value.status == 2
        assert "differs from the step" in inst.log.text()
        assert inst.get("u[1]") == before           # ... without advancing the state
        inst.step(step)                             # and the instance is still usable


def test_controller_fmu_enabled_switches_mid_run(dist, plant):
    y, psi = _signals(6 * STEPS_PER_REV, 9)
    core = _core(plant, "Acsr")
    core.enabled = False
    half = 5 * STEPS_PER_REV
    expected = _run_core(core, y[:half], psi[:half])
    core.enabled = True
    expected = np.vstack([expected, _run_core(core, y[half:], psi[half:])])
    with FmuInstance(_fmu(dist, "Acsr"), parameters={"enabled": False}) as inst:
        inst.initialize()
        first = _run_fmu(inst, y[:half], psi[:half])
        inst.set_values({"enabled": True})
        got = np.vstack([first, _run_fmu(inst, y[half:], psi[half:])])
    assert np.all(first == 0.0) and np.abs(got[half:]).max() > 100.0
    np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("kind", KINDS)
def test_controller_fmu_closes_the_loop_on_the_fuselage(dist_rigid, plant_rigid, kind):
    """In the sampled loop with the reference fuselage and 4/rev hub loads, the rigid-mass
    design's FMU reaches the weighted optimum U* (G from python-control's c2d, independent of
    the package's sampling code) and reproduces its core in the loop bitwise."""
    import control

    revs_before, revs_after = 5, 45
    n = STEPS_PER_REV * (revs_before + revs_after)
    dp = DisturbedPlant(plant_rigid, DISTURBANCE, 4 * OMEGA, DT, outputs=DEFAULT_SENSORS)
    core = _core(plant_rigid, kind, target="sampled")
    ref = simulate(dp, core, n, sensors=DEFAULT_SENSORS, engage_step=STEPS_PER_REV * revs_before,
                   Omega=OMEGA)
    with FmuInstance(_fmu(dist_rigid, kind)) as inst:
        res = None
        inst.initialize()
        res = simulate(dp, FmuAsController(inst, 9, DT), n, sensors=DEFAULT_SENSORS,
                       engage_step=STEPS_PER_REV * revs_before, Omega=OMEGA)
    np.testing.assert_array_equal(res.u, ref.u)
    np.testing.assert_array_equal(res.y, ref.y)
    th = 4.0 * res.psi
    base = slice(STEPS_PER_REV * (revs_before - 1), STEPS_PER_REV * revs_before)
    Yb = fit_phasor(res.y[base], th[base])
    U = fit_phasor(res.u[-STEPS_PER_REV:], th[-STEPS_PER_REV:])
    pr = core.problem
    P = pr.plant
    sysd = control.c2d(control.ss(P.A, P.B, P.C, P.D), DT, method="zoh")
    z = np.exp(1j * 4 * OMEGA * DT)
    G = (sysd(z) - P.D + P.D / z) / z**pr.delay
    U_opt = -np.linalg.solve(G.conj().T @ pr.W @ G + pr.R, G.conj().T @ pr.W @ Yb)
    assert np.linalg.norm(U - U_opt) < 1e-2 * np.linalg.norm(U_opt)
    Y = fit_phasor(res.y[-STEPS_PER_REV:], th[-STEPS_PER_REV:])
    assert np.linalg.norm(Y) < 0.7 * np.linalg.norm(Yb)   # the station accelerations fall


# ----------------------------------------------------------------------------- state, reset
@pytest.mark.parametrize("kind", KINDS)
def test_controller_fmu_rollback_is_bitwise(dist, kind):
    y, psi = _signals(5 * STEPS_PER_REV + 300, 9)
    split = 5 * STEPS_PER_REV
    with FmuInstance(_fmu(dist, kind)) as inst:
        inst.initialize()
        _run_fmu(inst, y[:split], psi[:split])
        t_saved = inst.time
        state = inst.save_state()
        first = _run_fmu(inst, y[split:], psi[split:])
        inst.restore_state(state, t_saved)
        second = _run_fmu(inst, y[split:], psi[split:])
        data = inst.serialize_state(state)
        inst.free_state(state)
        restored = inst.deserialize_state(data)
        inst.restore_state(restored, t_saved)
        third = _run_fmu(inst, y[split:], psi[split:])
        inst.free_state(restored)
    assert np.abs(first).max() > 1.0
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(first, third)


def test_controller_fmu_reset_and_independent_instances(dist):
    y, psi = _signals(400, 9)
    y2, _ = _signals(400, 9, seed=11)
    fmu = _fmu(dist, "Hhc")
    with FmuInstance(fmu) as solo:
        solo.initialize()
        ref = _run_fmu(solo, y, psi)
        solo.reset({"alpha": 0.9})
        solo.initialize()
        other = _run_fmu(solo, y, psi)
        solo.reset()                                 # back to the model-description defaults
        solo.initialize()
        again = _run_fmu(solo, y, psi)
    np.testing.assert_array_equal(again, ref)
    assert not np.array_equal(other, ref)
    with FmuInstance(fmu) as solo2:
        solo2.initialize()
        ref2 = _run_fmu(solo2, y2, psi)
    with FmuInstance(fmu) as a, FmuInstance(fmu) as b:
        a.initialize()
        b.initialize()
        out_a, out_b = [], []
        for k in range(len(psi)):                    # interleaved steps
            out_a.append(_run_fmu(a, y[k:k + 1], psi[k:k + 1])[0])
            out_b.append(_run_fmu(b, y2[k:k + 1], psi[k:k + 1])[0])
    np.testing.assert_array_equal(np.array(out_a), ref)
    np.testing.assert_array_equal(np.array(out_b), ref2)


def test_controller_fmus_side_by_side_in_one_process(dist):
    instances = [FmuInstance(_fmu(dist, kind)) for kind in KINDS]
    instances.append(FmuInstance(dist / "ImpControllerLegForces.fmu"))
    try:
        for inst in instances:
            inst.initialize()
            inst.set_values({"y[1]": 1.0, "psi": 0.1})
            inst.step(DT)
        assert instances[0].get("u[1]") != [0.0]     # IMP acts on the first sample
    finally:
        for inst in instances:
            inst.close()


# ----------------------------------------------------------------------------- errors
@pytest.mark.parametrize(("parameters", "message"), [
    ({"Nb": 9}, "Nb = 9 is outside the valid range 2..8"),
    ({"time_constant_revs": 0.0}, "time_constant_revs = 0.0 is outside the valid range"),
    ({"omega_d": 5000.0}, "but omega_d = 5000 rad/s"),
])
def test_controller_fmu_bad_parameter_fails_with_message_in_fmpy(dist, parameters, message):
    with FmuInstance(_fmu(dist, "Imp"), parameters=parameters) as inst:
        inst.initialize()
        with pytest.raises(FMICallException) as err:
            inst.step(DT)
        assert err.value.status == 2
        assert message in inst.log.text()


def test_controller_fmu_nonfinite_input_is_refused_then_recovers(dist, plant):
    y, psi = _signals(50, 9)
    with FmuInstance(_fmu(dist, "Imp")) as inst:
        inst.initialize()
        _run_fmu(inst, y[:20], psi[:20])
        before = inst.get("u[1]", "u[2]", "u[3]", "u[4]")
        inst.set_values({"y[3]": math.nan})
        with pytest.raises(FMICallException) as err:
            inst.step(DT)
        assert err.value.status == 2
        assert "non-finite input y[3] = nan" in inst.log.text()
        assert inst.get("u[1]", "u[2]", "u[3]", "u[4]") == before
        rest = _run_fmu(inst, y[20:], psi[20:])
    np.testing.assert_array_equal(rest[-1], _run_core(_core(plant, "Imp"), y, psi)[-1])


def test_controller_fmu_simulate_stops_at_a_bad_parameter(dist):
    # fmpy's simulate_fmu ends the run at the first refused step (fmi2Discard), no exception
    result = simulate_fmu(str(_fmu(dist, "Acsr")), start_values={"n_average_revs": 0})
    # (it asks fmi2Terminated and records the last successful time, 0 s, once more)
    assert np.all(result["time"] == 0.0) and len(result) == 2


# ----------------------------------------------------------------------------- other hosts
LIBCOSIM = pytest.mark.skipif(not libcosim_available(), reason="libcosimpy is not installed")
#: a step that is a whole number of nanoseconds (libcosim's time unit): no re-discretisation
NS_STEP = 786e-6


@LIBCOSIM
@pytest.mark.parametrize("kind", KINDS)
def test_controller_fmu_libcosim_matches_fmpy_over_one_revolution(dist, kind):
    n = int(round(2 * math.pi / OMEGA / NS_STEP))
    y, psi = _signals(n, 9, dt=NS_STEP)
    inputs = {f"y[{i + 1}]": y[:, i] for i in range(9)}
    inputs["psi"] = psi
    params = {"dt": NS_STEP}
    if kind == "Acsr":
        params["n_average_revs"] = 1            # engages within the first revolution's end
    outputs = ["u[1]", "u[2]", "u[3]", "u[4]"]
    cosim = run_libcosim(_fmu(dist, kind), outputs, NS_STEP, n, parameters=params,
                         inputs=inputs)
    with FmuInstance(_fmu(dist, kind), parameters=params) as inst:
        inst.initialize()
        ref = _run_fmu(inst, y, psi, NS_STEP)
    assert np.abs(ref).max() > 1.0 or kind != "Imp"
    np.testing.assert_array_equal(cosim, ref)


@LIBCOSIM
def test_controller_fmu_libcosim_reports_bad_input_and_survives(dist, capfd):
    with pytest.raises(RuntimeError, match="failed"):
        run_libcosim(_fmu(dist, "Imp"), ["u[1]"], NS_STEP, 3, parameters={"Nb": 9})
    assert "Nb = 9 is outside the valid range 2..8" in capfd.readouterr().out
    with pytest.raises(RuntimeError, match="step 2 failed"):
        run_libcosim(_fmu(dist, "Imp"), ["u[1]"], NS_STEP, 3,
                     inputs={"y[1]": [0.0, math.inf, 0.0]})
    assert "non-finite input y[1] = inf" in capfd.readouterr().out
    ok = run_libcosim(_fmu(dist, "Imp"), ["u[1]"], NS_STEP, 2, parameters={"dt": NS_STEP})
    assert ok.shape == (2, 1)


def _ecos_command() -> list[str] | None:
    """``ecos`` of the ecospy package with its execute bit, or None where it cannot run."""
    try:
        import ecospy
    except ImportError:
        return None
    binary = Path(ecospy.__file__).parent / "binaries" / "ecos"
    libpython = Path(sysconfig.get_config_var("LIBDIR") or "") / (
        sysconfig.get_config_var("LDLIBRARY") or "")
    if not binary.is_file() or not libpython.is_file() or not os.access(binary, os.X_OK):
        return None
    return [str(binary)]


ECOS = _ecos_command()
ECOS_AVAILABLE = pytest.mark.skipif(
    ECOS is None, reason="the ecos CLI (ecospy, its binaries made executable, the Python shared "
    "library) is not available")


def _run_ecos(fmu, parameters, folder, n_steps):
    """``ecos simulate`` of one controller FMU alone; its ``u[1..4]`` rows after each step."""
    from orchestrator.ssp import ComponentSpec, write_ssp

    ssp = write_ssp(folder / "ctrl_alone.ssp",
                    [ComponentSpec(name="ctrl", fmu=fmu, parameters=parameters)], [])
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env["LD_PRELOAD"] = str(Path(sysconfig.get_config_var("LIBDIR"))
                            / sysconfig.get_config_var("LDLIBRARY"))
    done = subprocess.run(
        [*ECOS, "simulate", "--path", str(ssp), "--stepSize", repr(DT), "--stopTime",
         repr(n_steps * DT), "--noParallel", "--parameterSet", "ctrl_parameters", "-l", "warn"],
        cwd=folder, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    with open(folder / "ctrl_alone.csv", newline="") as handle:
        table = list(csv.reader(handle))
    header = [h.strip() for h in table[0]]
    data = np.array([[float(x) for x in row] for row in table[1:]])
    return data[1:, [header.index(f"ctrl::u[{i}][REAL]") for i in range(1, 5)]]


@ECOS_AVAILABLE
@pytest.mark.parametrize("kind", KINDS)
def test_controller_fmu_ecos_matches_fmpy_for_one_revolution(dist, kind, tmp_path):
    # the ecos CLI cannot drive inputs over time without a scenario file: constant inputs set
    # through the parameter set (ACSR and HHC then see no azimuth change and output zero)
    parameters = {f"y[{i + 1}]": 0.1 * (i + 1) for i in range(9)} | {"psi": 0.3}
    cosim = _run_ecos(_fmu(dist, kind), parameters, tmp_path, STEPS_PER_REV)
    with FmuInstance(_fmu(dist, kind), parameters=parameters) as inst:
        inst.initialize()
        ref = []
        for _ in range(cosim.shape[0]):
            inst.step(DT)
            ref.append(inst.get("u[1]", "u[2]", "u[3]", "u[4]"))
    ref = np.array(ref)
    assert cosim.shape[0] >= STEPS_PER_REV - 1
    if kind == "Imp":
        assert np.abs(ref).max() > 10.0
    # ecos writes its CSV with 6 decimals: agreement to half a unit of the last digit
    assert np.abs(cosim - ref).max() <= 5.0e-7 + 1e-12 * np.abs(ref).max()


@ECOS_AVAILABLE
def test_controller_fmu_ecos_survives_a_bad_parameter(dist, tmp_path):
    # in the declared range but rejected by the design (omega_d * dt > pi; write_ssp itself
    # refuses values outside min..max): the FMU refuses every doStep (fmi2Discard) and ecos
    # exits normally (it shows no message)
    rows = _run_ecos(_fmu(dist, "Imp"), {"omega_d": 5000.0}, tmp_path, 10)
    assert np.all(rows == 0.0)


@pytest.mark.skipif(os.environ.get("ACSR_SLOW") != "1",
                    reason="opt-in (ACSR_SLOW=1): creates a virtual environment from PyPI, ~20 s")
def test_controller_fmus_run_in_a_fresh_environment(dist, tmp_path):
    from fmus.fmi.fresh_env import check_fmus, create_env

    create_env(tmp_path / "env")
    paths = sorted(dist.glob("*.fmu"))
    report = check_fmus(tmp_path / "env", paths)
    assert not report["project_importable"] and not report["pythonfmu_importable"]
    for entry in report["fmus"].values():
        assert entry["problems"] == []
        assert entry["simulate"]["rows"] == 1001 and entry["simulate"]["last"][1:] == [0.0] * 4
    assert len(report["side_by_side"]) == len(paths)


# ----------------------------------------------------------------------------- user FMU
def test_user_statespace_becomes_a_controller_fmu(tmp_path, coupled):
    import control

    w = 4.0 * OMEGA                       # four decoupled resonant loops on the leg forces
    one = control.ss([[0.0, 1.0], [-w * w, -2.0]], [[0.0], [1.0]], [[-50.0, 0.0]], [[0.0]])
    sys = control.append(one, one, one, one)
    result = build_user_controller(sys, LEG_FORCES, tmp_path, model_name="MyResonant")
    fmu = result.path
    assert validate_fmu(str(fmu)) == []
    record = read_provenance(fmu)["inputs"]
    plant_hash = coupled.plant.model_hash()           # default: the built-in FMUs' plant
    assert record["sensors"] == list(LEG_FORCES) and record["plant_hash"] == plant_hash
    core = from_statespace(sys, LEG_FORCES, plant_hash=plant_hash,
                           common=CommonParameters(dt=DT, force_limit=DEFAULT_FORCE_LIMIT))
    y, psi = _signals(300, 4)
    with FmuInstance(fmu) as inst:
        inst.initialize()
        got = _run_fmu(inst, y, psi)
    assert np.abs(got).max() > 1e-3
    np.testing.assert_array_equal(got, _run_core(core, y, psi))
    sim = simulate_fmu(str(fmu), output_interval=DT)
    assert all(np.all(sim[f"u[{i}]"] == 0.0) for i in range(1, 5))


def test_user_discrete_statespace_refuses_another_step(tmp_path):
    import control

    sys = control.ss(np.zeros((0, 0)), np.zeros((0, 4)), np.zeros((4, 0)), -np.eye(4), DT)
    fmu = build_user_controller(sys, LEG_FORCES, tmp_path, model_name="MyGain").path
    with FmuInstance(fmu) as inst:
        inst.initialize()
        inst.set_values({"y[2]": 3.0})
        with pytest.raises(FMICallException):
            inst.step(DT / 2)
        assert "cannot be re-discretised" in inst.log.text()
        inst.step(DT)                                # the design step is accepted
        assert inst.get("u[2]") == [-3.0]
    with FmuInstance(fmu, parameters={"dt": DT / 2}) as inst:
        inst.initialize()
        with pytest.raises(FMICallException):
            inst.step(DT / 2)
        assert "discrete user controller has the fixed step" in inst.log.text()
