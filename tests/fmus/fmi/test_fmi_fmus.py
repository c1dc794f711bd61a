"""Built test FMUs: validation, simulation, isolation, state, reset, errors (fmus.fmi.builder).

The FMUs are small models written here (a damped oscillator with a closed-form response, a
gain "controller" with bracketed names), built once per test module by the project builder
and run through fmpy in this process.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from fmus.fmi.builder import FmuSpec, build_fmu, read_provenance, verify_provenance
from fmus.fmi.hosts import libcosim_available, run_libcosim
from fmus.fmi.model_description import Experiment
from fmus.fmi.runner import FmuInstance, run_steps

# ----------------------------------------------------------------------------- test models
OSCILLATOR_CORE = '''\
"""Damped oscillator m x'' + c x' + k x = u, exact zero-order-hold discretisation."""

import numpy as np
from scipy.linalg import expm


class Oscillator:
    def __init__(self, mass, stiffness, damping_ratio, x0, v0):
        if abs(x0) > 1.0:
            raise ValueError(f"x0 = {x0!r} is outside the valid range -1..1 m")
        self.mass = mass
        self.stiffness = stiffness
        self.damping = 2.0 * damping_ratio * np.sqrt(stiffness * mass)
        self.state = np.array([x0, v0], dtype=float)
        self._discrete_cache = {}

    @property
    def natural_frequency(self):
        return float(np.sqrt(self.stiffness / self.mass))

    def acceleration(self, force):
        x, v = self.state
        return (force - self.damping * v - self.stiffness * x) / self.mass

    def _discrete(self, dt):
        if dt not in self._discrete_cache:
            a = np.zeros((3, 3))
            a[0, 1] = 1.0
            a[1, 0] = -self.stiffness / self.mass
            a[1, 1] = -self.damping / self.mass
            a[1, 2] = 1.0 / self.mass
            e = expm(a * dt)
            self._discrete_cache[dt] = (e[:2, :2].copy(), e[:2, 2].copy())
        return self._discrete_cache[dt]

    def step(self, force, dt):
        ad, bd = self._discrete(dt)
        self.state = ad @ self.state + bd * force
'''

OSCILLATOR_ADAPTER = '''\
"""Oscillator adapter: parameters, a bracketed output table, a calculated parameter."""

from ..fmi import DefaultExperiment
from ..fmi.slave import AcsrSlave
from .core import Oscillator

OUTPUTS = [("y[1]", "m", 0.0, "position"), ("y[2]", "m/s", 0.0, "velocity")]


class OscillatorAdapter(AcsrSlave):
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.core = None
        self.declare_real("m", causality="parameter", start=2.0, unit="kg", min=1e-3,
                          max=1e3, description="mass")
        self.declare_real("k", causality="parameter", start=800.0, unit="N/m", min=0.0,
                          max=1e6, description="stiffness")
        self.declare_real("zeta", causality="parameter", start=0.02, unit="1", min=0.0,
                          max=0.99, description="damping ratio")
        self.declare_real("x0", causality="parameter", start=0.01, unit="m",
                          description="initial position (core accepts -1..1)")
        self.declare_integer("n_sub", causality="parameter", start=1, min=1, max=100,
                             description="substeps per communication step")
        self.declare_boolean("enabled", causality="parameter", variability="tunable",
                             start=True, description="apply the input force")
        self.declare_real("u", causality="input", start=0.0, unit="N", description="force")
        self.declare_table("y", OUTPUTS, causality="output", depends_on=["x0"],
                           feedthrough=())
        self.declare_real("a", causality="output", unit="m/s2", description="acceleration",
                          depends_on=["x0", "m", "k", "zeta", "u"], feedthrough=())
        self.declare_real("omega_n", causality="calculatedParameter", unit="rad/s",
                          description="natural frequency", depends_on=["m", "k"])

    def setup(self):
        v = self.values
        self.core = Oscillator(v["m"], v["k"], v["zeta"], v["x0"], 0.0)
        v["omega_n"] = self.core.natural_frequency
        self._publish()

    def _force(self):
        return self.values["u"] if self.values["enabled"] else 0.0

    def _publish(self):
        self.y[:] = self.core.state
        self.values["a"] = self.core.acceleration(self._force())

    def step(self, current_time, step_size):
        n = self.values["n_sub"]
        for _ in range(n):
            self.core.step(self._force(), step_size / n)
        self._publish()


class OscillatorStrictAdapter(OscillatorAdapter):
    parameter_error_policy = "raise"
'''

TOY_ADAPTER = '''\
"""Gain 'controller': u[i] = GAIN * y[i] + offset (offset from a resource file, if any)."""

import json
from pathlib import Path

from ..fmi.slave import AcsrSlave

GAIN = {gain!r}


class ToyAdapter(AcsrSlave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare_boolean("enabled", causality="parameter", variability="tunable",
                             start=True, description="output the command")
        self.declare_table("y", [("y[1]", "m/s2", 0.0), ("y[2]", "m/s2", 0.0)],
                           causality="input")
        self.declare_real("psi", causality="input", start=0.0, unit="rad",
                          description="azimuth")
        self.declare_table("u", [("u[1]", "N", 0.0), ("u[2]", "N", 0.0)],
                           causality="output", initial="exact")
        self.offset = 0.0

    def setup(self):
        path = Path(self.resources or ".") / "offset.json"
        if path.is_file():
            self.offset = json.loads(path.read_text())["offset"]

    def step(self, current_time, step_size):
        if self.values["enabled"]:
            self.u[:] = GAIN * self.y + self.offset
        else:
            self.u[:] = 0.0
'''


def write_package(root: Path, name: str, files: dict[str, str]) -> Path:
    package = root / name
    package.mkdir(parents=True)
    (package / "__init__.py").write_text(f'"""Test package {name}."""\n')
    for filename, text in files.items():
        (package / filename).write_text(text)
    return package


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Build every test FMU once: name -> .fmu path (plus 'src' -> oscillator sources)."""
    root = tmp_path_factory.mktemp("fmi_build")
    osc = write_package(root / "src", "oscillator",
                        {"core.py": OSCILLATOR_CORE, "adapter.py": OSCILLATOR_ADAPTER,
                         "notes_design.txt": "not for the FMU\n"})
    toy_a = write_package(root / "src_a", "toy", {"adapter.py": TOY_ADAPTER.format(gain=1.0)})
    toy_b = write_package(root / "src_b", "toy", {"adapter.py": TOY_ADAPTER.format(gain=-3.0)})
    toy_c = write_package(root / "src_c", "toy", {"adapter.py": TOY_ADAPTER.format(gain=7.0)})
    offset = root / "offset.json"
    offset.write_text(json.dumps({"offset": 0.5}))
    out = root / "dist"
    built = {
        "Oscillator": build_fmu(
            FmuSpec("Oscillator", "oscillator.adapter:OscillatorAdapter", {"oscillator": osc},
                    provenance={"purpose": "test"}), out).path,
        "OscillatorStrict": build_fmu(
            FmuSpec("OscillatorStrict", "oscillator.adapter:OscillatorStrictAdapter",
                    {"oscillator": osc}, experiment=Experiment(0.0, 2.0, 0.005),
                    exclude=("notes_*",)), out).path,
        "ToyA": build_fmu(FmuSpec("ToyA", "toy.adapter:ToyAdapter", {"toy": toy_a}), out).path,
        "ToyB": build_fmu(FmuSpec("ToyB", "toy.adapter:ToyAdapter", {"toy": toy_b}), out).path,
        # same model name as ToyA, different code and a resource file, another folder
        "ToyA_other": build_fmu(
            FmuSpec("ToyA", "toy.adapter:ToyAdapter", {"toy": toy_c},
                    resource_files={"offset.json": offset}), root / "dist_other").path,
    }
    built["src"] = osc
    return built


class Instance(FmuInstance):
    """FmuInstance with keyword parameters and the short names these tests use."""

    def __init__(self, fmu: Path, **parameters: float) -> None:
        super().__init__(fmu, parameters)

    def set(self, **values: float) -> None:
        self.set_values(values)

    def set_named(self, values: dict[str, float]) -> None:
        self.set_values(values)

    def init(self) -> None:
        self.initialize()


def run(instance: Instance, forces: np.ndarray, h: float) -> np.ndarray:
    """Step with force u = forces[i]; rows of (y[1], y[2], a) after each step."""
    rows = []
    for force in forces:
        instance.set_named({"u": force})
        instance.step(h)
        rows.append(instance.get("y[1]", "y[2]", "a"))
    return np.array(rows)


# ----------------------------------------------------------------------------- tests
def test_fmi_validate_reports_no_problem(fmus: dict[str, Path]) -> None:
    for name, path in fmus.items():
        if name != "src":
            assert validate_fmu(str(path)) == [], name


def test_fmi_model_description_is_completed(fmus: dict[str, Path]) -> None:
    with zipfile.ZipFile(fmus["Oscillator"]) as archive:
        root = ET.fromstring(archive.read("modelDescription.xml"))
    tags = [child.tag for child in root]
    assert tags[tags.index("CoSimulation") + 1] == "UnitDefinitions"
    cosim = root.find("CoSimulation")
    assert cosim.get("needsExecutionTool") == "false"
    assert cosim.get("canGetAndSetFMUstate") == "true"
    assert cosim.get("canSerializeFMUstate") == "true"
    units = {u.get("name"): u.find("BaseUnit").attrib for u in root.iter("Unit")}
    assert units["N"] == {"kg": "1", "m": "1", "s": "-2"}
    assert set(units) == {"1", "N", "N/m", "kg", "m", "m/s", "m/s2", "rad/s"}
    experiment = root.find("DefaultExperiment").attrib
    assert experiment == {"startTime": "0.0", "stopTime": "1.0", "stepSize": "0.01"}

    description = read_model_description(str(fmus["Oscillator"]))
    index = {v.name: i + 1 for i, v in enumerate(description.modelVariables)}
    by_name = {v.name: v for v in description.modelVariables}
    assert (by_name["m"].min, by_name["m"].max, by_name["m"].unit) == ("0.001", "1000.0", "kg")
    assert (by_name["n_sub"].min, by_name["n_sub"].max) == ("1", "100")
    initial = {u.variable.name: sorted(index[d.name] for d in u.dependencies)
               for u in description.initialUnknowns}
    assert initial == {
        "y[1]": [index["x0"]], "y[2]": [index["x0"]],
        "a": sorted(index[n] for n in ("x0", "m", "k", "zeta", "u")),
        "omega_n": sorted([index["m"], index["k"]]),
    }
    assert {u.variable.name: u.dependencies for u in description.outputs} == {
        "y[1]": [], "y[2]": [], "a": []}

    strict = read_model_description(str(fmus["OscillatorStrict"]))
    assert (strict.defaultExperiment.stopTime, strict.defaultExperiment.stepSize) == ("2.0",
                                                                                       "0.005")


def closed_form_free_response(t: np.ndarray, x0: float, m: float, k: float,
                              zeta: float) -> np.ndarray:
    wn = math.sqrt(k / m)
    wd = wn * math.sqrt(1.0 - zeta**2)
    envelope = np.exp(-zeta * wn * t)
    return envelope * x0 * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))


def test_fmi_simulate_fmu_matches_closed_form(fmus: dict[str, Path]) -> None:
    result = simulate_fmu(str(fmus["Oscillator"]))  # defaults: 0..1 s, step 0.01 s
    assert result["time"][-1] == pytest.approx(1.0)
    assert len(result) == 101
    exact = closed_form_free_response(result["time"], 0.01, 2.0, 800.0, 0.02)
    assert np.max(np.abs(result["y[1]"] - exact)) < 1e-14


def load_core(source: Path):
    spec = importlib.util.spec_from_file_location("fmi_test_oscillator_core", source / "core.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_fmi_fmu_reproduces_core_bitwise(fmus: dict[str, Path]) -> None:
    h, forces = 1e-3, 3.0 * np.sin(np.arange(300) * 0.05)
    with FmuInstance(fmus["Oscillator"], {"m": 1.5, "k": 300.0, "n_sub": 2}) as instance:
        instance.initialize()
        fmu_rows = np.array(run_steps(instance, h, {"u": forces}, ["y[1]", "y[2]", "a"]))
    core = load_core(fmus["src"]).Oscillator(1.5, 300.0, 0.02, 0.01, 0.0)
    core_rows = []
    for force in forces:
        core.step(force, h / 2)
        core.step(force, h / 2)
        core_rows.append([*core.state, core.acceleration(force)])
    assert np.array_equal(fmu_rows, np.array(core_rows))


def test_fmi_same_named_sources_run_side_by_side(fmus: dict[str, Path]) -> None:
    # ToyA, ToyB and ToyA_other ship a package "toy" with a module "adapter" each
    instances = {name: Instance(fmus[name]) for name in ("ToyA", "ToyB", "ToyA_other")}
    for instance in instances.values():
        instance.init()
    for instance in instances.values():
        instance.set_named({"y[1]": 2.0, "y[2]": -1.0})
        instance.step(0.01)
    outputs = {name: inst.get("u[1]", "u[2]") for name, inst in instances.items()}
    for instance in instances.values():
        instance.close()
    assert outputs == {"ToyA": [2.0, -1.0], "ToyB": [-6.0, 3.0], "ToyA_other": [14.5, -6.5]}
    packages = {n for n in sys.modules if n.startswith("acsr_toya_") and n.endswith("_pkg")}
    assert len(packages) == 2  # one per ToyA build: names carry a code hash


NAIVE_SLAVE = textwrap.dedent("""\
    from pythonfmu import Fmi2Causality, Fmi2Slave, Real

    import toy


    class {model}(Fmi2Slave):
        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.u = 0.0
            self.register_variable(Real("u", causality=Fmi2Causality.output))

        def do_step(self, current_time, step_size):
            self.u = toy.GAIN
            return True
""")

NAIVE_RUN = textwrap.dedent("""\
    import sys
    from fmpy import simulate_fmu

    for path in sys.argv[1:]:
        try:
            result = simulate_fmu(path, stop_time=0.1, output_interval=0.1)
            print(float(result["u"][-1]))
        except Exception as exc:
            print("failed:", type(exc).__name__)
""")


def test_fmi_naive_same_named_fmus_collide(tmp_path: Path) -> None:
    """The pitfall the builder avoids: plain pythonfmu FMUs with same-named files collide."""
    paths = []
    for gain, model in ((1.0, "NaiveA"), (-3.0, "NaiveB")):
        source = tmp_path / model
        (source / "toy").mkdir(parents=True)
        (source / "toy" / "__init__.py").write_text(f"GAIN = {gain}\n")
        (source / "toy_slave.py").write_text(NAIVE_SLAVE.format(model=model))
        # one process per build: pythonfmu's builder itself caches "toy_slave"
        done = subprocess.run(
            [sys.executable, "-m", "pythonfmu", "build", "-f", str(source / "toy_slave.py"),
             "-d", str(tmp_path), str(source / "toy")],
            capture_output=True, text=True, timeout=120, cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        paths.append(str(tmp_path / f"{model}.fmu"))
    (tmp_path / "run.py").write_text(NAIVE_RUN)
    done = subprocess.run([sys.executable, str(tmp_path / "run.py"), *paths],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    first, second = done.stdout.split()[:2]
    assert first == "1.0"
    assert second != "-3.0"  # NaiveB silently runs NaiveA's cached "toy" (or fails)


def test_fmi_two_instances_are_independent(fmus: dict[str, Path]) -> None:
    h = 2e-3
    forces_1, forces_2 = np.full(100, 5.0), np.linspace(-2.0, 2.0, 100)
    first, second = Instance(fmus["Oscillator"]), Instance(fmus["Oscillator"], k=100.0)
    first.init()
    second.init()
    rows_1, rows_2 = [], []
    for f1, f2 in zip(forces_1, forces_2, strict=True):
        rows_1.append(run(first, [f1], h)[0])
        rows_2.append(run(second, [f2], h)[0])
    first.close()
    second.close()
    solo_1 = Instance(fmus["Oscillator"])
    solo_1.init()
    solo_2 = Instance(fmus["Oscillator"], k=100.0)
    solo_2.init()
    assert np.array_equal(np.array(rows_1), run(solo_1, forces_1, h))
    assert np.array_equal(np.array(rows_2), run(solo_2, forces_2, h))
    solo_1.close()
    solo_2.close()


def test_fmi_state_rollback_is_bitwise(fmus: dict[str, Path]) -> None:
    h, forces = 1e-3, np.cos(np.arange(200) * 0.1)
    instance = Instance(fmus["Oscillator"])
    instance.init()
    run(instance, forces[:50], h)
    saved_time = instance.time
    state = instance.save_state()
    first = run(instance, forces[50:], h)
    instance.restore_state(state, saved_time)
    again = run(instance, forces[50:], h)
    serialized = instance.serialize_state(state)
    restored = instance.deserialize_state(serialized)
    instance.restore_state(restored, saved_time)
    deserialized = run(instance, forces[50:], h)
    instance.restore_state(state, saved_time)  # a saved state can be restored more than once
    third = run(instance, forces[50:], h)
    instance.free_state(state)
    instance.free_state(restored)
    instance.close()
    assert len(serialized) > 0
    assert not np.array_equal(first[0], first[-1])
    assert np.array_equal(first, again)
    assert np.array_equal(first, deserialized)
    assert np.array_equal(first, third)


def test_fmi_reset_restarts_from_the_defaults(fmus: dict[str, Path]) -> None:
    h, forces = 1e-3, np.full(80, 2.0)
    instance = Instance(fmus["Oscillator"], k=500.0)
    instance.init()
    first = run(instance, forces, h)
    instance.reset({"k": 500.0})
    instance.init()
    second = run(instance, forces, h)
    instance.reset()  # back to the model description's start values
    instance.init()
    default = run(instance, forces, h)
    instance.close()
    assert np.array_equal(first, second)
    assert not np.array_equal(first, default)


def test_fmi_invalid_parameter_fails_in_do_step_with_message(fmus: dict[str, Path]) -> None:
    instance = Instance(fmus["Oscillator"], m=-1.0)
    instance.init()  # deferred policy: no fatal status during initialisation
    expected = "m = -1.0 is outside the valid range 0.001..1000 kg"
    assert expected in instance.log.text()
    with pytest.raises(FMICallException) as failure:
        instance.step(0.01)
    assert failure.value.status == 2  # fmi2Discard
    assert instance.log.messages[-1][0] == 3  # logged at status fmi2Error
    assert expected in instance.log.messages[-1][2]
    assert instance.get("y[1]") == [0.0]  # the host keeps talking to the instance
    instance.close()


def test_fmi_invalid_parameter_with_raise_policy_is_fatal(fmus: dict[str, Path]) -> None:
    instance = Instance(fmus["OscillatorStrict"], zeta=1.5)
    with pytest.raises(FMICallException) as failure:
        instance.init()
    assert failure.value.status == 4  # fmi2Fatal, fmpy raises and the process survives
    assert "zeta = 1.5 is outside the valid range 0..0.99" in instance.log.text()
    instance.slave.freeInstance()


FATAL_LOOP = textwrap.dedent("""\
    import gc
    import sys

    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    path = sys.argv[1]
    description = read_model_description(path)
    folder = extract(path)
    zeta = next(v.valueReference for v in description.modelVariables if v.name == "zeta")
    fatal = 0
    for k in range(40):
        slave = FMU2Slave(guid=description.guid, unzipDirectory=folder,
                          modelIdentifier=description.coSimulation.modelIdentifier,
                          instanceName=f"i{k}")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setReal([zeta], [1.5])
        try:
            slave.exitInitializationMode()
        except FMICallException:
            fatal += 1
        slave.fmi2FreeInstance(slave.component)
        gc.collect()
        garbage = [list(range(100)) for _ in range(1000)]
    print(fatal, flush=True)
    # pythonfmu 0.7's own interpreter teardown after fatal errors aborts a share of such
    # processes whatever the balancing (docs/fmi_tooling.md, "Process exit"); what this loop
    # checks is that 40 fatal errors with allocation churn between them leave the host running
    import os
    os._exit(0)
""")


def test_fmi_fatal_then_free_instance_keeps_the_host_heap_intact(fmus: dict[str, Path],
                                                                 tmp_path: Path) -> None:
    """pythonfmu 0.7 releases objects twice after fmi2Fatal; unbalanced, this segfaults within
    the loop (the allocations after each free).  The loop's process leaves with os._exit: the
    interpreter teardown after fatal errors is a separate pythonfmu defect (measured: 6 of 16
    processes abort there with a fresh extraction, 0 of 16 without fatal errors)."""
    script = tmp_path / "fatal_loop.py"
    script.write_text(FATAL_LOOP)
    done = subprocess.run([sys.executable, str(script), str(fmus["OscillatorStrict"])],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split() == ["40"]


def test_fmi_core_value_error_is_reported(fmus: dict[str, Path]) -> None:
    instance = Instance(fmus["Oscillator"], x0=5.0)
    instance.init()
    assert "x0 = 5.0 is outside the valid range -1..1 m" in instance.log.text()
    with pytest.raises(FMICallException):
        instance.step(0.01)
    instance.close()


def test_fmi_nan_input_discards_the_step_and_recovers(fmus: dict[str, Path]) -> None:
    h = 1e-3
    instance = Instance(fmus["Oscillator"])
    instance.init()
    run(instance, np.ones(10), h)
    instance.set_named({"u": math.nan})
    with pytest.raises(FMICallException) as failure:
        instance.slave.doStep(instance.time, h)
    assert failure.value.status == 2
    assert "non-finite input u = nan" in instance.log.messages[-1][2]
    instance.set_named({"u": math.inf})
    with pytest.raises(FMICallException):
        instance.slave.doStep(instance.time, h)
    assert "non-finite input u = inf" in instance.log.messages[-1][2]
    after = run(instance, np.ones(10), h)  # a finite input again: stepping resumes
    instance.close()
    reference = Instance(fmus["Oscillator"])
    reference.init()
    assert np.array_equal(run(reference, np.ones(20), h)[10:], after)  # no half-step taken
    reference.close()


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_fmi_nonfinite_output_fails_the_instance(fmus: dict[str, Path]) -> None:
    instance = Instance(fmus["ToyB"])
    instance.init()
    instance.set_named({"y[1]": 1e308})
    with pytest.raises(FMICallException):
        instance.step(0.01)  # u[1] = -3e308 overflows to -inf
    assert "non-finite output u[1] = -inf" in instance.log.text()
    instance.set_named({"y[1]": 1.0})
    with pytest.raises(FMICallException):
        instance.step(0.01)  # the instance stays failed
    assert "refused" in instance.log.messages[-1][2]
    instance.close()


def test_fmi_controller_like_fmu_with_zero_inputs_outputs_zero(fmus: dict[str, Path]) -> None:
    result = simulate_fmu(str(fmus["ToyB"]), stop_time=0.1, output_interval=0.01)
    assert result.dtype.names == ("time", "u[1]", "u[2]")
    assert np.all(result["u[1]"] == 0.0) and np.all(result["u[2]"] == 0.0)
    forced = simulate_fmu(str(fmus["ToyB"]), stop_time=0.1, output_interval=0.01,
                          start_values={"y[2]": 0.25})
    assert forced["u[2]"][-1] == -0.75


def test_fmi_provenance_records_every_file(fmus: dict[str, Path], tmp_path: Path) -> None:
    record = read_provenance(fmus["Oscillator"])
    assert record["inputs"] == {"purpose": "test"}
    assert record["model_name"] == "Oscillator"
    assert record["package"].startswith("acsr_oscillator_") and record["package"].endswith("_pkg")
    assert f"resources/{record['package']}/oscillator/core.py" in record["files"]
    assert f"resources/{record['package']}/fmi/slave.py" in record["files"]
    assert not any("/fmi/builder.py" in name or "/fmi/model_description.py" in name
                   for name in record["files"])  # design-time modules stay out
    assert verify_provenance(fmus["Oscillator"]) == []
    assert f"resources/{record['package']}/oscillator/notes_design.txt" in record["files"]
    strict = read_provenance(fmus["OscillatorStrict"])
    assert not any(name.endswith("notes_design.txt") for name in strict["files"])  # excluded
    other = read_provenance(fmus["ToyA_other"])
    assert "resources/offset.json" in other["files"]

    tampered = tmp_path / "tampered.fmu"
    with zipfile.ZipFile(fmus["Oscillator"]) as source, \
            zipfile.ZipFile(tampered, "w") as target:
        for info in source.infolist():
            data = source.read(info)
            if info.filename.endswith("oscillator/core.py"):
                data += b"# changed\n"
            target.writestr(info, data)
    assert verify_provenance(tampered) == [
        f"resources/{record['package']}/oscillator/core.py: SHA-256 differs"]


def test_fmi_many_instantiations_in_one_process(fmus: dict[str, Path]) -> None:
    """pythonfmu 0.7 over-releases the slave module's globals once per instantiation."""
    outputs = []
    for k in range(12):
        instance = Instance(fmus["ToyA"])
        instance.init()
        instance.set_named({"y[1]": float(k)})
        instance.step(0.01)
        outputs.append(instance.get("u[1]")[0])
        instance.close()
    assert outputs == [float(k) for k in range(12)]


@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("ACSR_SLOW") != "1",
                    reason="creates a virtual environment from PyPI (about 30 s); "
                           "set ACSR_SLOW=1 to run")
def test_fmi_fmus_run_in_a_fresh_environment(fmus: dict[str, Path],
                                             tmp_path: Path) -> None:
    from fmus.fmi.fresh_env import check_fmus, create_env

    timings = create_env(tmp_path / "env")
    paths = [fmus[name] for name in ("Oscillator", "ToyA", "ToyB", "ToyA_other")]
    report = check_fmus(tmp_path / "env", paths)
    print(f"fresh environment: venv {timings['venv_s']:.1f} s, install "
          f"{timings['install_s']:.1f} s, checks {report['run_s']:.1f} s")
    assert report["project_importable"] is False
    assert report["pythonfmu_importable"] is False
    for path in paths:
        entry = report["fmus"][str(path.resolve())]
        assert entry["problems"] == []
        assert "error" not in entry["simulate"], entry["simulate"]
    last = report["fmus"][str(fmus["Oscillator"].resolve())]["simulate"]["last"]
    assert last[1] == pytest.approx(
        closed_form_free_response(np.array([1.0]), 0.01, 2.0, 800.0, 0.02)[0], abs=1e-14)
    side = report["side_by_side"]
    assert [side[str(fmus[n].resolve())] for n in ("ToyA", "ToyB", "ToyA_other")] == [
        [0.0, 0.0], [0.0, 0.0], [0.5, 0.5]]


libcosim = pytest.mark.skipif(not libcosim_available(),
                              reason="libcosimpy is not installed in this environment")


@libcosim
def test_fmi_libcosim_reproduces_fmpy(fmus: dict[str, Path]) -> None:
    h, forces = 1e-3, 3.0 * np.sin(np.arange(100) * 0.05)
    instance = Instance(fmus["Oscillator"], k=300.0)
    instance.init()
    reference = run(instance, forces, h)
    instance.close()
    rows = run_libcosim(fmus["Oscillator"], ["y[1]", "y[2]", "a"], h, len(forces),
                        parameters={"k": 300.0}, inputs={"u": forces})
    # libcosim hands the FMU step sizes converted from integer nanoseconds: round-off only
    scale = np.max(np.abs(reference), axis=0)
    assert np.all(np.abs(rows - reference) <= 1e-14 * scale)


@libcosim
def test_fmi_libcosim_survives_a_nan_input(fmus: dict[str, Path],
                                           capfd: pytest.CaptureFixture[str]) -> None:
    forces = np.array([1.0, 1.0, math.nan, 1.0])
    with pytest.raises(RuntimeError, match="step 3 failed"):
        run_libcosim(fmus["Oscillator"], ["y[1]"], 1e-3, len(forces), inputs={"u": forces})
    captured = capfd.readouterr()  # libcosim logs to stdout
    assert "non-finite input u = nan" in captured.out + captured.err


@libcosim
def test_fmi_libcosim_survives_an_invalid_parameter(fmus: dict[str, Path],
                                                    capfd: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(RuntimeError, match="step 1 failed"):
        run_libcosim(fmus["Oscillator"], ["y[1]"], 1e-3, 2, parameters={"m": -1.0})
    captured = capfd.readouterr()
    assert "m = -1.0 is outside the valid range 0.001..1000 kg" in captured.out + captured.err


@libcosim
def test_fmi_libcosim_aborts_on_a_fatal_initialisation(fmus: dict[str, Path],
                                                       tmp_path: Path) -> None:
    """Why the deferred policy is the default: libcosim aborts its process on fmi2Fatal."""
    script = tmp_path / "strict.py"
    script.write_text(textwrap.dedent(f"""\
        from fmus.fmi.hosts import run_libcosim
        run_libcosim({str(fmus["OscillatorStrict"])!r}, ["y[1]"], 1e-3, 2,
                     parameters={{"zeta": 1.5}})
        print("survived")
    """))
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode != 0 and "survived" not in done.stdout
    assert "zeta = 1.5 is outside the valid range 0..0.99" in done.stdout + done.stderr
