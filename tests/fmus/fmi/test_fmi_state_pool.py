"""Flat FMU states (fmus.fmi.state.FlatStateMixin): exact round trips, bitwise continuation,
pooled states never aliased; the Rotor and Fuselage adapters and the rotor simulator on it."""

from __future__ import annotations

import math
import pickle
import sys

import numpy as np
import pytest

from fmus.fmi import state as flat
from fmus.fmi.slave import AcsrSlave
from fmus.fmi.state import FlatState

HUB = [("hub.x", "m", 0.0), ("hub.y", "m", 0.0), ("hub.z", "m", 0.0)]
LOADS = [("F.x", "N", 0.0), ("F.y", "N", 0.0), ("F.z", "N", 0.0)]


class Core:
    """Stand-in physics core with the flat-state protocol: a nonlinear map of its vector."""

    def __init__(self) -> None:
        self.state_vector = np.linspace(0.1, 0.5, 5)
        self.time = 0.0

    def advance(self, hub: np.ndarray, dt: float) -> np.ndarray:
        v = self.state_vector
        v[...] = np.sin(v + dt * hub.sum()) * 1.1 + 0.01 * v * v
        self.time += dt
        return v[:3] * 2.0

    def state_scalars(self) -> tuple[float]:
        return (self.time,)

    def restore_state_vector(self, vector: np.ndarray, scalars: tuple[float]) -> None:
        self.state_vector[...] = vector
        (self.time,) = scalars


class Packed(AcsrSlave):
    shared_attributes = ("core",)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.core = Core()
        self.declare_real("gain", causality="parameter", variability="tunable", start=1.0,
                          unit="1", min=0.0, max=10.0)
        self.declare_table("hub_in", HUB, causality="input")
        self.declare_table("out", LOADS, causality="output")
        self.declare_real("count", causality="output", unit="1", start=0.0, initial="exact")
        self.work = np.zeros((2, 2))
        self.pack_state_arrays(("hub_in", "out", "work"))

    def step(self, current_time, step_size):
        self.out[...] = self.core.advance(self.hub_in, step_size) * self.values["gain"]
        self.work += self.out[:2, None]
        self.values["count"] += 1.0

    def state_core(self):
        return self.core


def make() -> Packed:
    slave = Packed(instance_name="packed")
    slave.setup_experiment(0.0)
    slave.exit_initialization_mode()
    return slave


def refs(slave: AcsrSlave, *names: str) -> list[int]:
    return [slave.variable(n).value_reference for n in names]


def run(slave: Packed, n: int, t0: float = 0.0, h: float = 0.01, offset: float = 0.0):
    """n steps with a varying input; every output after each step."""
    rows = []
    outs = refs(slave, "F.x", "F.y", "F.z", "count")
    for k in range(n):
        slave.set_real(refs(slave, "hub.x", "hub.y", "hub.z"),
                       [math.sin(k + offset), 0.3 * k, -0.1])
        assert slave.do_step(t0 + k * h, h)
        rows.append(slave.get_real(outs) + slave.work.ravel().tolist()
                    + slave.core.state_vector.tolist() + [slave.time])
    return np.array(rows)


def test_fmi_state_pool_round_trip_is_exact_and_continues_bitwise() -> None:
    reference = make()
    run(reference, 5)
    tail = run(reference, 8, t0=0.05)
    slave = make()
    run(slave, 5)
    state = slave._get_fmu_state()
    assert type(state) is FlatState and state.core_scalars == (slave.core.time,)
    saved = (state.vector.copy(), state.core_vector.copy())
    for attempt in range(3):  # a state restores any number of times, unaltered
        run(slave, 4 + attempt, t0=0.05, offset=7.0)  # diverge, then roll back
        slave.set_real(refs(slave, "gain"), [2.0 + attempt])
        slave._set_fmu_state(state)
        assert slave.values["gain"] == 1.0 and slave.time == pytest.approx(0.05)
        assert np.array_equal(run(slave, 8, t0=0.05), tail)  # bit for bit
    assert np.array_equal(state.vector, saved[0]) and np.array_equal(state.core_vector,
                                                                      saved[1])


def test_fmi_state_pool_reuses_freed_states_and_never_aliases_held_ones() -> None:
    slave = make()
    held = [slave._get_fmu_state() for _ in range(3)]
    assert len({id(s) for s in held}) == 3
    assert len({id(s.vector) for s in held} | {id(s.core_vector) for s in held}) == 6
    snapshots = [s.vector.copy() for s in held]
    run(slave, 2)
    again = slave._get_fmu_state()  # the three held ones are busy: a fourth object
    assert all(again is not s for s in held)
    for s, before in zip(held, snapshots, strict=True):
        assert np.array_equal(s.vector, before)  # saving again altered no held state
    if not flat.POOLING:
        pytest.skip("reference counts cannot tell a freed state here: no pool")
    freed = id(held[1])
    del held[1]  # what fmi2FreeFMUstate does in pythonfmu: drop the last outside reference
    reused = slave._get_fmu_state()
    assert id(reused) == freed
    assert not np.shares_memory(reused.vector, again.vector)
    assert np.array_equal(reused.vector, again.vector)
    del again, reused
    assert len(slave._state_pool) <= flat.STATE_POOL_SIZE


def test_fmi_state_pool_refcount_probe_matches_this_interpreter() -> None:
    probe = [FlatState()]
    assert [sys.getrefcount(s) for s in probe][0] == flat._FREE_REFCOUNT or not flat.POOLING


def test_fmi_state_pool_packed_accessors_and_checks() -> None:
    slave = make()
    vector = slave._flat_layout.vector
    assert all(np.shares_memory(getattr(slave, n), vector) for n in ("hub_in", "out", "work"))
    slave.set_real(refs(slave, "hub.z", "hub.x"), [3.0, 1.0])  # out of order, two runs
    assert slave.hub_in.tolist() == [1.0, 0.0, 3.0]
    slave.set_real(refs(slave, "hub.x", "hub.y", "hub.z"), [1.0, math.inf, 2.0])  # one run
    assert slave.do_step(0.0, 0.1) is False
    assert "non-finite input hub.y = inf" in slave.log_queue[-1].msg
    slave.set_real(refs(slave, "hub.y"), [0.5])
    assert slave.do_step(0.0, 0.1) is True
    names = ["F.z", "count", "F.x", "F.y", "gain"]
    assert slave.get_real(refs(slave, *names)) == [float(slave.variable(n).getter())
                                                   for n in names]
    slave.core.state_vector[:] = np.nan  # the next step publishes NaN outputs
    assert slave.do_step(0.1, 0.1) is False
    assert "produced non-finite output F.x = nan" in slave.log_queue[-1].msg


def test_fmi_state_pool_rebound_array_and_added_attribute_are_saved() -> None:
    slave = make()
    run(slave, 2)
    slave.work = np.full((2, 2), 7.0)  # breaks the contract: detected at the next save
    slave.extra_list = [1.0, 2.0]  # an attribute added after packing: deep-copied
    state = slave._get_fmu_state()
    assert np.shares_memory(slave.work, slave._flat_layout.vector)
    tail = run(slave, 3, t0=0.02)
    slave.extra_list.append(3.0)
    slave.work = np.zeros((2, 2))  # rebound again before a restore
    slave._set_fmu_state(state)
    assert slave.work.tolist() == [[7.0, 7.0], [7.0, 7.0]] and slave.extra_list == [1.0, 2.0]
    assert np.array_equal(run(slave, 3, t0=0.02), tail)


def test_fmi_state_pool_serialises_and_adopts_another_layout() -> None:
    slave = make()
    run(slave, 3)
    state = slave._get_fmu_state()
    tail = run(slave, 4, t0=0.03)
    data = Packed._fmu_state_to_bytes(state)
    restored = Packed._fmu_state_from_bytes(data)
    assert type(restored) is FlatState and len(data) < 2000
    other = make()
    other._set_fmu_state(restored)
    assert np.array_equal(run(other, 4, t0=0.03), tail)
    # a state saved with other array sizes (a fuselage before/after setup) is adopted
    other.work = np.zeros(3)
    other.pack_state_arrays(("hub_in", "out", "work"))
    assert other.work.shape == (3,)
    other._set_fmu_state(pickle.loads(data))
    assert other.work.shape == (2, 2) and np.array_equal(run(other, 4, t0=0.03), tail)


def test_fmi_state_pool_pack_rejects_bad_names() -> None:
    slave = make()
    with pytest.raises(ValueError, match="'values' is dict, not a numeric numpy array"):
        slave.pack_state_arrays(("hub_in", "values"))
    with pytest.raises(ValueError, match="duplicates"):
        slave.pack_state_arrays(("hub_in", "hub_in"))


# ---------------------------------------------------------------- the rotor and fuselage
@pytest.fixture(scope="module")
def rotor():
    from fmus.rotor.fmu_adapter import RotorAdapter

    slave = RotorAdapter(instance_name="rotor")
    slave.setup_experiment(0.0)
    slave.exit_initialization_mode()
    assert slave._failure is None
    return slave


def _hub(k: int) -> list[float]:
    h = np.zeros(18)
    h[2], h[8], h[14] = 1e-3 * math.sin(0.3 * k), 0.02 * math.cos(0.3 * k), 0.5 * math.sin(k)
    h[15] = 0.1 * math.cos(0.7 * k)
    return h.tolist()


def _rotor_run(slave, k0: int, n: int, h: float, fixed: bool = False) -> np.ndarray:
    inputs = [v.value_reference for v in slave.vars.values() if v.causality_name == "input"]
    outputs = [v.value_reference for v in slave.vars.values()
               if v.causality_name == "output"]
    rows = []
    for k in range(k0, k0 + n):
        slave.set_real(inputs, _hub(0 if fixed else k))
        assert slave.do_step(k * h, h)
        sim = slave.sim
        # the adapter's output equations are the simulator's, bitwise
        assert np.array_equal(slave.tip, sim.tip_response())
        assert np.array_equal(slave.loads_out, sim.rigid_hub_loads)
        assert np.array_equal(slave.hub_out, sim.hub_loads) and slave.psi_out[0] == sim.psi
        rows.append(slave.get_real(outputs) + sim.state_vector.tolist())
    return np.array(rows)


# fixed hub: the simulator reuses its end evaluation as the next first RK4 stage, except
# after a restore (it evaluates it again: the same numbers)
@pytest.mark.parametrize("fixed", [False, True])
def test_fmi_state_pool_rotor_rollback_is_bitwise(rotor, fixed: bool) -> None:
    h = 2.0 * math.pi / rotor.params.Omega / 180.0
    start = rotor._get_fmu_state()
    _rotor_run(rotor, 0, 4, h, fixed)
    saved = rotor._get_fmu_state()
    straight = _rotor_run(rotor, 4, 6, h, fixed)
    for _ in range(2):
        rotor._set_fmu_state(saved)
        _rotor_run(rotor, 4, 3, h)  # a pass with other inputs, rolled back
        rotor._set_fmu_state(saved)
        assert np.array_equal(_rotor_run(rotor, 4, 6, h, fixed), straight)
    rotor._set_fmu_state(start)


def test_fmi_state_pool_rotor_simulator_vector_round_trip(rotor) -> None:
    sim = rotor.sim
    vector, scalars = sim.state_vector.copy(), sim.state_scalars()
    old = sim.get_state()
    sim.step(1e-3, np.asarray(_hub(3)))
    sim.restore_state_vector(vector, scalars)
    new = sim.get_state()
    assert new.time == old.time and new.psi == old.psi
    for name in ("q", "qd", "qdd", "blade_hub_loads", "hub_loads", "hub"):
        assert np.array_equal(getattr(new, name), getattr(old, name))
    assert np.shares_memory(sim.hub_loads, sim.state_vector)
    with pytest.raises(ValueError, match=r"state vector has shape \(3,\); valid"):
        sim.restore_state_vector(np.zeros(3), scalars)


@pytest.fixture(scope="module")
def fuselage():
    from fmus.fuselage.fmu_adapter import FuselageAdapter

    slave = FuselageAdapter(instance_name="fuselage")
    before = slave._get_fmu_state()  # before setup: x is empty
    slave.set_integer([slave.variable("n_elastic_modes").value_reference], [6])
    slave.setup_experiment(0.0)
    slave.exit_initialization_mode()
    assert slave._failure is None and slave.x.size > 0
    return slave, before


def _fuselage_run(slave, k0: int, n: int, h: float = 7.86e-4) -> np.ndarray:
    hub = [slave.variable(f"hub.{q}").value_reference for q in
           ("Fx", "Fy", "Fz", "Mx", "My", "Mz")]
    outputs = [v.value_reference for v in slave.vars.values()
               if v.causality_name == "output"]
    rows = []
    for k in range(k0, k0 + n):
        slave.set_real(hub, [100.0 * math.sin(0.2 * k), 0.0, 2e4 + 50.0 * k, 0.0, 10.0, 0.0])
        assert slave.do_step(k * h, h)
        rows.append(slave.get_real(outputs) + slave.x.tolist())
    return np.array(rows)


def test_fmi_state_pool_fuselage_rollback_and_layouts(fuselage) -> None:
    slave, before = fuselage
    excitation = slave.variable("exc.amplitude").value_reference
    _fuselage_run(slave, 0, 3)
    saved = slave._get_fmu_state()
    straight = _fuselage_run(slave, 3, 5)
    slave.set_real([excitation], [500.0])  # a tunable parameter is part of the state
    _fuselage_run(slave, 3, 2)
    slave._set_fmu_state(saved)
    assert slave.values["exc.amplitude"] == 0.0
    assert np.array_equal(_fuselage_run(slave, 3, 5), straight)
    # the state saved before setup has an empty x: restoring it adopts that layout, and the
    # post-setup state brings the full vector back
    slave._set_fmu_state(before)
    assert slave.x.shape == (0,)
    slave._set_fmu_state(saved)
    assert np.array_equal(_fuselage_run(slave, 3, 5), straight)


def test_fmi_state_pool_bench_times_the_rollback_calls(tmp_path) -> None:
    from fmus.fmi.bench import gain_fmus, time_fmu_state

    acsr, bare = gain_fmus(tmp_path, 2, 3)
    result = time_fmu_state(acsr, step_size=1e-3, repeats=50)
    assert all(result[k] > 0.0 for k in ("get_free_us", "set_us", "set_step_us"))
    assert result["step_us"] == result["set_step_us"] - result["set_us"]
    with pytest.raises(ValueError, match="canGetAndSetFMUstate is false"):
        time_fmu_state(bare)
