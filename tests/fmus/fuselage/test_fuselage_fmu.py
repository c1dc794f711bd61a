"""Fuselage.fmu (issue 5): validation, rest on defaults, excitation, core reproduction, state,
reset, independence, errors, and the same outputs in fmpy, libcosim and ecos.

The FMU is built once per module by the project recipe (``orchestrator.build.fuselage``).
"""

from __future__ import annotations

import csv
import math
import os
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from fmus.fmi.builder import build_fmu, read_provenance, verify_provenance
from fmus.fmi.hosts import libcosim_available, run_libcosim
from fmus.fmi.runner import FmuInstance
from fmus.fuselage import INPUTS, OUTPUTS, FuselageSimulator, build_reference_fuselage
from fmus.fuselage import fmu_adapter as adapter
from fmus.fuselage.model import DEFAULT_CUTOFF_NBREV
from orchestrator.build.fuselage import fmu_specs

G = 9.80665
OMEGA = 44.4
H = 2.0 * math.pi / OMEGA / 180.0  # the DefaultExperiment step: 2 deg of azimuth [s]
N_REV = 180  # steps per revolution
STATION_AZ = [f"{s}.{a}" for s in ("pilot", "midcabin", "rearcabin", "cg")
              for a in ("ax", "ay", "az")]


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("fuselage_fmu")
    (spec,) = fmu_specs(work_dir=root)
    return build_fmu(spec, root / "dist").path


@pytest.fixture(scope="module")
def shipped_model(fmu: Path, tmp_path_factory: pytest.TempPathFactory):
    """The state-space model the FMU carries in its resources (built at build time)."""
    folder = tmp_path_factory.mktemp("fuselage_fmu_resources")
    with zipfile.ZipFile(fmu) as archive:
        archive.extract(f"resources/{adapter.DEFAULT_MODEL_FILE}", folder)
    return adapter.load_state_space(folder / "resources" / adapter.DEFAULT_MODEL_FILE)


@pytest.fixture(scope="module")
def core_model():
    """An independent build of the default model with the core (not the shipped arrays)."""
    return build_reference_fuselage(adapter.model_options(adapter.default_parameter_values()))


def input_history(n_steps: int, h: float = H) -> np.ndarray:
    """(n_steps, 10) inputs: trim hub loads plus 4/rev and 1/rev parts, actuator forces."""
    t = np.arange(n_steps) * h
    trim = adapter.default_trim_loads()
    u = np.zeros((n_steps, len(INPUTS)))
    u[:, :6] = trim
    amplitude = np.array([300.0, 200.0, 1000.0, 400.0, 600.0, 250.0])
    for k in range(6):
        u[:, k] += amplitude[k] * np.sin(4 * OMEGA * t + 0.7 * k) + 50.0 * np.cos(OMEGA * t)
    for i in range(4):
        u[:, 6 + i] = 800.0 * np.sin(4 * OMEGA * t + 1.3 * i)
    return u


def run_fmu(instance: FmuInstance, u: np.ndarray, h: float = H,
            outputs: tuple[str, ...] = OUTPUTS) -> np.ndarray:
    rows = []
    for row in u:
        instance.set_values(dict(zip(INPUTS, row, strict=True)))
        instance.step(h)
        rows.append(instance.get(*outputs))
    return np.array(rows)


def run_core(ss, u: np.ndarray, h: float = H) -> np.ndarray:
    """The core stepped as the adapter steps it: first-order hold, inputs held over a step."""
    sim = FuselageSimulator(ss, dt=h, hold="foh")
    return np.array([sim.step(row, row).copy() for row in u])


def harmonic(t: np.ndarray, y: np.ndarray, omega: float) -> complex:
    """Least-squares complex amplitude c of y = Re(c exp(i omega t)) + mean."""
    basis = np.column_stack([np.cos(omega * t), -np.sin(omega * t), np.ones_like(t)])
    coef = np.linalg.lstsq(basis, y, rcond=None)[0]
    return complex(coef[0], coef[1])


# ----------------------------------------------------------------------------- description
def test_fuselage_fmu_validates_and_declares_the_contract(fmu: Path) -> None:
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    by_causality: dict[str, list[str]] = {}
    for v in md.modelVariables:
        by_causality.setdefault(v.causality, []).append(v.name)
        assert v.description, v.name
    assert by_causality["input"] == list(INPUTS)
    assert by_causality["output"] == list(OUTPUTS)
    assert len(OUTPUTS) == 18 + 36 + 8 + 6 + 36 + 36
    by_name = {v.name: v for v in md.modelVariables}
    units = {"hub.Fz": "N", "hub.Mx": "N.m", "act.u1": "N", "hub.x": "m", "hub.rx": "rad",
             "hub.alz": "rad/s2", "pilot.az": "m/s2", "act.d3": "m", "act.f2": "N",
             "trans.My": "N.m", "trim.F0z": "N", "trim.M0z": "N.m", "imass.m11": "kg",
             "imass.m66": "kg.m2", "exc.frequency": "rad/s", "suspension_frequency": "Hz",
             "pilot.vx": "m/s", "pilot.x": "m", "acttip4.z": "m"}
    assert {n: by_name[n].unit for n in units} == units
    # hub-load inputs start at the trim loads; every parameter has a range
    trim = adapter.default_trim_loads()
    for k, name in enumerate(INPUTS[:6]):
        assert float(by_name[name].start) == trim[k]
        assert float(by_name[adapter.TRIM_NAMES[k]].start) == trim[k]
    for v in md.modelVariables:
        if v.causality == "parameter":
            assert v.min is not None and v.max is not None, v.name
    assert by_name["exc.amplitude"].variability == "tunable"
    assert by_name["actuator_axes"].type == "Integer"
    ramp = by_name["input_interpolation"]
    assert (ramp.type, ramp.causality, ramp.variability, ramp.start, ramp.min, ramp.max) == (
        "Integer", "parameter", "fixed", "0", "0", "1")
    assert "previous communication point" in ramp.description
    # outputs contiguous in OUTPUTS order (one slice), velocities and displacements after the
    # contract's 68; the parameter added last, so no earlier value reference moved
    refs = [by_name[n].valueReference for n in OUTPUTS]
    assert refs == list(range(refs[0], refs[0] + len(OUTPUTS)))
    assert ramp.valueReference == max(v.valueReference for v in md.modelVariables)
    assert (md.coSimulation.canGetAndSetFMUstate, md.coSimulation.canSerializeFMUstate) == (
        True, True)
    assert float(md.defaultExperiment.stepSize) == pytest.approx(H, rel=1e-15)
    assert {u.variable.name: u.dependencies for u in md.outputs} == {n: [] for n in OUTPUTS}
    with zipfile.ZipFile(fmu) as archive:
        names = archive.namelist()
    assert not [n for n in names if n.endswith(("plot.py", "report.py", "benchmark.py"))]
    assert any(n.endswith("fuselage/elements/beam.py") for n in names)


def test_fuselage_fmu_provenance_records_the_model(fmu: Path, shipped_model,
                                                  core_model) -> None:
    assert verify_provenance(fmu) == []
    record = read_provenance(fmu)["inputs"]["default_model"]
    ss, key = shipped_model
    assert record["state_space_sha256"] == adapter.state_space_sha256(ss)
    assert key == adapter.model_key(record["parameters"])
    assert record["parameters"] == adapter.default_parameter_values()
    # the model follows the core's default (12 x Nb/rev cut-off), not a constant
    model = core_model  # built from the same (default) parameters, asserted above
    n_el, n_res = model.basis.n_elastic, model.basis.n_residual
    assert (record["n_elastic_modes"], record["n_residual_vectors"]) == (n_el, n_res)
    assert record["n_states"] == ss.n_states == 2 * (6 + n_el + n_res) + 6
    assert record["elastic_frequencies_hz"] == pytest.approx(model.frequencies_hz[6:].tolist())
    nb_rev_hz = record["parameters"]["Nb"] * record["parameters"]["Omega"] / (2.0 * math.pi)
    assert record["elastic_frequencies_hz"][-1] <= DEFAULT_CUTOFF_NBREV * nb_rev_hz


# ----------------------------------------------------------------------------- defaults
def test_fuselage_fmu_stays_at_rest_on_its_defaults(fmu: Path, shipped_model) -> None:
    result = simulate_fmu(str(fmu))  # DefaultExperiment: 1 s
    assert result["time"][-1] == pytest.approx(1.0)
    accel = max(np.abs(result[n]).max() for n in OUTPUTS
                if n.endswith((".ax", ".ay", ".az")) or n.startswith("hub.al"))
    motion = max(np.abs(result[n]).max() for n in OUTPUTS[:12])
    assert accel < 1e-6 * G  # target: at rest to 1e-6 g
    assert motion < 1e-12
    ss, _ = shipped_model
    # leg forces and transmitted loads hold their trim values
    static = ss.C @ ss.x0 + ss.D @ ss.u_trim + ss.y_offset
    for name in ("act.f1", "act.f2", "trans.Fz", "trans.Mz"):
        k = OUTPUTS.index(name)
        assert np.allclose(result[name], static[k], rtol=1e-12, atol=1e-9), name
    assert -5000.0 < result["act.f2"][-1] < -2000.0  # legs in tension under the thrust


def sampled_response(model, omega: float, step: float, inputs: list[str], outputs: list[str],
                     n_alias: int = 100) -> np.ndarray:
    """Phasor of the step-end samples of a continuous model driven by the samples of
    ``exp(i omega t)`` interpolated linearly over each step (first-order hold).

    The interpolated signal has the lines ``omega + m omega_s`` (``omega_s = 2 pi / step``) with
    weights ``sinc^2(Omega_m step / 2)``; sampled, each of them aliases onto ``omega``:
    ``Y = sum_m sinc^2(Omega_m step / 2) H(i Omega_m)`` (a closed form independent of the
    FMU's discretisation; the weights sum to 1, so a pure feed-through is exact).
    """
    total = 0.0
    for m in range(-n_alias, n_alias + 1):
        w_m = omega + m * 2.0 * math.pi / step
        x = 0.5 * w_m * step
        weight = (math.sin(x) / x) ** 2
        h = model.frequency_response(abs(w_m), inputs, outputs)[:, 0]
        total = total + weight * (h if w_m > 0 else np.conj(h))
    return total


def test_fuselage_fmu_excitation_matches_the_frequency_response(fmu: Path, core_model) -> None:
    """1 kN 4/rev vertical hub force: steady state against C (iwI - A)^-1 B of the core, and
    exactly against the sampled-data closed form of the linearly interpolated input."""
    amplitude, stop = 1000.0, 6.0  # slowest elastic decay: 2 % at 9.3 Hz, 0.86 s
    names = ["pilot.az", "midcabin.az", "rearcabin.az", "cg.az", "acttip1.az", "act.f1",
             "trans.Fz", "hub.az"]
    result = simulate_fmu(str(fmu), stop_time=stop, output_interval=H, output=names,
                          start_values={"exc.amplitude": amplitude})
    omega = 4 * OMEGA
    t = result["time"]
    last = t > stop - 2.0 * math.pi / OMEGA + 1e-9
    H_fz = core_model.frequency_response(omega, ["hub.Fz"], names)[:, 0]
    S_fz = sampled_response(core_model, omega, H, ["hub.Fz"], names)
    ratio, sampled = {}, {}
    for k, name in enumerate(names):
        c = harmonic(t[last], result[name][last], omega)
        ratio[name] = abs(c) / (abs(H_fz[k]) * amplitude)
        sampled[name] = abs(c / (-1j * amplitude * S_fz[k]) - 1.0)  # sin: phasor -i
    # the samples are the closed form's (phase included) to the decay of the start transient
    assert max(sampled.values()) < 1e-3, sampled
    # the excitation is interpolated linearly over each step (180 per revolution); against the
    # continuous response the light hub's acceleration keeps a 5 % sampling error
    # (docs/fmu_fuselage.md), the stations 0.2 %
    assert all(abs(r - 1.0) < 5e-3 for n, r in ratio.items() if n != "hub.az"), ratio
    assert abs(ratio["hub.az"] - 1.0) < 0.06, ratio
    g_levels = {n: abs(H_fz[k]) * amplitude / G for k, n in enumerate(names[:4])}
    assert all(0.005 < v < 1.0 for v in g_levels.values()), g_levels  # 0.01 - 0.2 g per kN


# ----------------------------------------------------------------------------- the core
def test_fuselage_fmu_reproduces_the_core_bitwise(fmu: Path, shipped_model,
                                                  core_model) -> None:
    u = input_history(2 * N_REV)
    with FmuInstance(fmu) as instance:
        instance.initialize()
        initial = np.array(instance.get(*OUTPUTS))
        fmu_rows = run_fmu(instance, u)
    ss, _ = shipped_model
    core_rows = run_core(ss, u)
    assert np.array_equal(fmu_rows, core_rows)
    assert np.array_equal(initial, ss.C @ ss.x0 + ss.D @ ss.u_trim + ss.y_offset)  # starts
    # against an independent build of the same model: round-off of the eigen-solution
    fresh = run_core(core_model.state_space, u)
    scale = np.max(np.abs(fresh), axis=0) + 1e-300
    # (ARPACK starts from a random vector: measured 7e-8 of a column's largest value)
    assert np.max(np.abs(fmu_rows - fresh) / scale) < 1e-6


def test_fuselage_fmu_excitation_is_the_documented_signal(fmu: Path, shipped_model) -> None:
    """exc.* adds A sin(w t + phase) to one input, linear over each step: the core, bitwise."""
    amplitude, omega, phase = 1500.0, 3.0 * OMEGA, 0.4
    u = input_history(N_REV // 2)
    parameters = {"exc.amplitude": amplitude, "exc.component": 8, "exc.frequency": omega,
                  "exc.phase": phase}
    with FmuInstance(fmu, parameters) as instance:
        instance.initialize()
        fmu_rows = run_fmu(instance, u)
    ss, _ = shipped_model
    sim = FuselageSimulator(ss, dt=H, hold="foh")
    expected, t = [], 0.0
    for row in u:
        start, end = row.copy(), row.copy()
        start[7] += amplitude * math.sin(omega * t + phase)
        end[7] += amplitude * math.sin(omega * (t + H) + phase)
        expected.append(sim.step(start, end).copy())
        t += H
    assert np.array_equal(fmu_rows, np.array(expected))


def test_fuselage_fmu_input_interpolation_ramps_the_hub_loads(fmu: Path, shipped_model) -> None:
    """input_interpolation = 1 through fmpy: each step ramps the hub loads from the previous
    communication point's values (the start values at the first step) to the values set,
    the actuator forces held: the core's first-order hold with those ends, bitwise."""
    u = input_history(4)
    with FmuInstance(fmu, {"input_interpolation": 1}) as instance:
        instance.initialize()
        fmu_rows = run_fmu(instance, u)
    ss, _ = shipped_model
    sim = FuselageSimulator(ss, dt=H, hold="foh")
    hub_prev = adapter.default_trim_loads()  # the inputs' start values
    expected = []
    for row in u:
        start = np.concatenate([hub_prev, row[6:]])
        expected.append(sim.step(start, row).copy())
        hub_prev = row[:6]
    assert np.array_equal(fmu_rows, np.array(expected))
    assert not np.array_equal(fmu_rows, run_core(ss, u))  # not the hold


def test_fuselage_fmu_refuses_a_damaged_model_resource(shipped_model, tmp_path: Path) -> None:
    ss, key = shipped_model
    path = tmp_path / adapter.DEFAULT_MODEL_FILE
    sha = adapter.save_state_space(path, ss, key)
    assert adapter.load_state_space(path)[0].A.tobytes() == ss.A.tobytes()
    with np.load(path) as data:
        arrays = {name: np.array(data[name]) for name in data.files}
    worst = np.unravel_index(np.argmax(np.abs(arrays["A"])), arrays["A"].shape)
    arrays["A"][worst] = np.nextafter(arrays["A"][worst], np.inf)  # one ulp
    np.savez(path, **arrays)
    assert str(arrays["sha256"]) == sha
    with pytest.raises(ValueError, match="do not match their recorded SHA-256"):
        adapter.load_state_space(path)


def test_fuselage_fmu_builds_other_parameters_in_setup(fmu: Path) -> None:
    """Non-default parameters: the FMU builds the model from the copied core in setup()."""
    values = adapter.default_parameter_values()
    trim = adapter.default_trim_loads() * np.array([1.2, 1.0, 0.95, 1.0, 1.1, 1.3])
    trim[1], trim[3] = 150.0, -80.0
    changes = {"modal_damping": 0.03, "actuator_axes": 2, "suspension_frequency": 0.5,
               "imass.m44": 520.0, "imass.m55": 520.0, "imass.m13": 3.0, "imass.m31": 3.0,
               **dict(zip(adapter.TRIM_NAMES, trim.tolist(), strict=True))}
    values.update(changes)
    u = np.zeros((N_REV, len(INPUTS)))
    u[:, :6] = trim
    u[:, 6] = 2000.0 * np.sin(4 * OMEGA * np.arange(N_REV) * H)
    with FmuInstance(fmu, changes) as instance:
        instance.initialize()
        rest = run_fmu(instance, np.tile(np.r_[trim, 0, 0, 0, 0], (20, 1)))
        instance.reset(changes)
        instance.initialize()
        rows = run_fmu(instance, u)
    assert np.max(np.abs(rest[:, [OUTPUTS.index(n) for n in STATION_AZ]])) < 1e-6 * G
    model = build_reference_fuselage(adapter.model_options(values))
    assert model.airframe.actuator_axes[0][2] < 0.99  # inclined
    expected = run_core(model.state_space, u)
    scale = np.max(np.abs(expected), axis=0) + 1e-300
    # two eigen-solutions (ARPACK, random start vector) agree to about 1e-8 here
    assert np.max(np.abs(rows - expected) / scale) < 1e-6


def test_fuselage_fmu_rediscretises_when_the_step_changes(fmu: Path, shipped_model) -> None:
    ss, _ = shipped_model
    u = input_history(60)
    with FmuInstance(fmu) as instance:
        instance.initialize()
        first = run_fmu(instance, u[:30], H)
        second = run_fmu(instance, u[30:], H / 2)
        third = run_fmu(instance, u[:5], H)
    sim = FuselageSimulator(ss, dt=H, hold="foh")
    expected = [sim.step(row, row).copy() for row in u[:30]]
    half = FuselageSimulator(ss, dt=H / 2, hold="foh", x0=sim.state)
    expected += [half.step(row, row).copy() for row in u[30:]]
    sim.set_state(half.state)
    expected += [sim.step(row, row).copy() for row in u[:5]]
    assert np.array_equal(np.vstack([first, second, third]), np.array(expected))


# ----------------------------------------------------------------------------- state
def test_fuselage_fmu_rollback_is_bitwise(fmu: Path) -> None:
    u = input_history(120)
    with FmuInstance(fmu, {"exc.amplitude": 500.0}) as instance:
        instance.initialize()
        run_fmu(instance, u[:40])
        t_saved = instance.time
        state = instance.save_state()
        data = instance.serialize_state(state)
        reference = run_fmu(instance, u[40:])
        instance.restore_state(state, t_saved)
        again = run_fmu(instance, u[40:])
        instance.restore_state(state, t_saved)  # twice: the saved state is not overwritten
        twice = run_fmu(instance, u[40:])
        restored = instance.deserialize_state(data)
        instance.restore_state(restored, t_saved)
        serial = run_fmu(instance, u[40:])
        instance.free_state(restored)
        instance.free_state(state)
    assert np.array_equal(reference, again)
    assert np.array_equal(reference, twice)
    assert np.array_equal(reference, serial)


def test_fuselage_fmu_reset_and_two_instances(fmu: Path) -> None:
    u = input_history(60)
    with FmuInstance(fmu) as solo:
        solo.initialize()
        quiet = run_fmu(solo, u)
        solo.reset({"exc.amplitude": 700.0, "exc.component": 7})
        solo.initialize()
        excited = run_fmu(solo, u)
        solo.reset()  # back to the defaults
        solo.initialize()
        quiet_again = run_fmu(solo, u)
    assert np.array_equal(quiet, quiet_again)
    assert not np.array_equal(quiet, excited)
    with FmuInstance(fmu) as a, FmuInstance(fmu, {"exc.amplitude": 700.0,
                                                   "exc.component": 7}) as b:
        a.initialize()
        b.initialize()
        rows_a, rows_b = [], []
        for row in u:  # interleaved
            rows_a.append(run_fmu(a, row[None])[0])
            rows_b.append(run_fmu(b, row[None])[0])
    assert np.array_equal(np.array(rows_a), quiet)
    assert np.array_equal(np.array(rows_b), excited)


# ----------------------------------------------------------------------------- errors
@pytest.mark.parametrize(("parameters", "message"), [
    ({"modal_damping": 2.0}, "modal_damping = 2.0 is outside the valid range 0.0001..0.99"),
    ({"Nb": 9}, "Nb = 9 is outside the valid range 2..8"),
    ({"imass.m12": 5.0}, "interface_mass must be symmetric"),
    ({"input_interpolation": 2}, "input_interpolation = 2 is outside the valid range 0..1"),
])
def test_fuselage_fmu_bad_parameter_fails_the_step_with_a_message(fmu: Path, parameters,
                                                                  message: str) -> None:
    with FmuInstance(fmu, parameters) as instance:
        instance.initialize()
        with pytest.raises(FMICallException) as failure:
            instance.step(H)
        assert failure.value.status == 2  # fmi2Discard
        assert message in instance.log.text()


def test_fuselage_fmu_nan_input_discards_the_step_and_recovers(fmu: Path) -> None:
    with FmuInstance(fmu) as instance:
        instance.initialize()
        instance.step(H)
        before = instance.get(*OUTPUTS)
        instance.set_values({"act.u2": math.nan})
        with pytest.raises(FMICallException) as failure:
            instance.step(H)
        assert failure.value.status == 2
        assert "non-finite input act.u2 = nan" in instance.log.text()
        assert instance.get(*OUTPUTS) == before  # not advanced
        instance.set_values({"act.u2": 0.0})
        instance.step(H)


libcosim = pytest.mark.skipif(not libcosim_available(),
                              reason="libcosimpy is not installed in this environment")


@libcosim
def test_fuselage_fmu_libcosim_matches_fmpy_for_one_revolution(fmu: Path) -> None:
    # libcosim counts time in integer nanoseconds: both hosts step by H rounded to 1 ns
    h = round(H * 1e9) * 1e-9
    u = input_history(N_REV, h)
    with FmuInstance(fmu, {"exc.amplitude": 400.0}) as instance:
        instance.initialize()
        reference = run_fmu(instance, u, h)
    rows = run_libcosim(fmu, OUTPUTS, h, N_REV, parameters={"exc.amplitude": 400.0},
                        inputs={name: u[:, k] for k, name in enumerate(INPUTS)})
    scale = np.max(np.abs(reference), axis=0) + 1e-300
    assert np.max(np.abs(rows - reference) / scale) < 1e-12


@libcosim
def test_fuselage_fmu_libcosim_survives_bad_input(fmu: Path,
                                                  capfd: pytest.CaptureFixture[str]) -> None:
    u = input_history(4)
    u[2, 7] = math.inf
    with pytest.raises(RuntimeError, match="step 3 failed"):
        run_libcosim(fmu, ["pilot.az"], H, 4,
                     inputs={name: u[:, k] for k, name in enumerate(INPUTS)})
    assert "non-finite input act.u2 = inf" in "".join(capfd.readouterr())
    with pytest.raises(RuntimeError, match="step 1 failed"):
        run_libcosim(fmu, ["pilot.az"], H, 2, parameters={"suspension_frequency": 3.0})
    assert ("suspension_frequency = 3.0 is outside the valid range 0.05..1 Hz"
            in "".join(capfd.readouterr()))


# ----------------------------------------------------------------------------- ecos
def ecos_command() -> list[str] | None:
    """``ecos`` of the ecospy package with its execute bit, or None where it cannot run."""
    try:
        import ecospy
    except ImportError:
        return None
    binary = Path(ecospy.__file__).parent / "binaries" / "ecos"
    libpython = Path(sysconfig.get_config_var("LIBDIR") or "") / sysconfig.get_config_var(
        "LDLIBRARY")
    if not binary.is_file() or not libpython.is_file() or not os.access(binary, os.X_OK):
        return None
    return [str(binary)]


ECOS = ecos_command()
ecos = pytest.mark.skipif(ECOS is None, reason="the ecos CLI (ecospy, with its binaries made "
                          "executable, and the Python shared library) is not available")


@ecos
def test_fuselage_fmu_ecos_matches_fmpy_for_one_revolution(fmu: Path, tmp_path: Path) -> None:
    from orchestrator.ssp import ComponentSpec, write_ssp

    # large excitation: ecos writes its CSV with 6 decimals; the model is linear
    parameters = {"exc.amplitude": 1.0e5, "exc.component": 3, "exc.phase": 0.3}
    ssp = write_ssp(tmp_path / "fuselage_alone.ssp",
                    [ComponentSpec(name="fuselage", fmu=fmu, parameters=parameters)], [])
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env["LD_PRELOAD"] = str(Path(sysconfig.get_config_var("LIBDIR"))
                            / sysconfig.get_config_var("LDLIBRARY"))
    stop = N_REV * H
    done = subprocess.run(
        [*ECOS, "simulate", "--path", str(ssp), "--stepSize", repr(H), "--stopTime",
         repr(stop), "--noParallel", "--parameterSet", "fuselage_parameters", "-l", "warn"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    with open(tmp_path / "fuselage_alone.csv", newline="") as handle:
        table = list(csv.reader(handle))
    header = [h.strip() for h in table[0]]
    data = np.array([[float(x) for x in row] for row in table[1:]])
    columns = [header.index(f"fuselage::{n}[REAL]") for n in OUTPUTS]
    ecos_rows = data[1:, columns]  # row 0 is the initial state
    assert ecos_rows.shape[0] >= N_REV - 1
    n = ecos_rows.shape[0]
    with FmuInstance(fmu, parameters) as instance:
        instance.initialize()
        trim = np.r_[adapter.default_trim_loads(), np.zeros(4)]
        reference = run_fmu(instance, np.tile(trim, (n, 1)))
    assert np.max(np.abs(reference[:, OUTPUTS.index("rearcabin.az")])) > 10.0
    # the CSV has 6 decimals: agreement to half a unit of its last digit
    assert np.max(np.abs(ecos_rows - reference)) <= 5.0e-7 + 1e-12 * np.max(np.abs(reference))
