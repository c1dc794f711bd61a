"""Tests of the blades' instantaneous interface mass (BladeModel, RotorSimulator add-back).

The independent solution is the modal projection of the blades' rigid-body inertia: a hub
acceleration forces each elastic mode with the modal participation ``s_i = int m phi_i dx`` of
its direction (flap/lag: translation and the moment arm ``x``; torsion: the section polar
inertia), the modes take ``q'' = M^-1 s a`` at once and give back ``s^T M^-1 s a``.  So
``M_inst = M_r - s^T M^-1 s`` per direction, computed here from the modal tables alone,
without the kernel's force summation.
"""

import dataclasses
import math

import numpy as np
import pytest

from fmus.rotor.blade_model import BladeModel, FlightCondition, RotorInputError
from fmus.rotor.parameters import RotorParameters
from fmus.rotor.time_domain import RotorSimulator


@pytest.fixture(scope="module")
def model():
    return BladeModel(RotorParameters())


def _projection(model):
    """M_inst diagonal from the modal participations (in vacuo, Nb >= 3) [SI]."""
    p, t = model.params, model.tables
    w, x = t.weights, t.x
    nw, nv = model.n_flap, model.n_lag
    mww = model.mass_matrix[:nw, :nw]
    mvv = model.mass_matrix[nw:nw + nv, nw:nw + nv]
    mtt = model.mass_matrix[nw + nv:, nw + nv:]
    s_w, s_v = t.phi_w @ w, t.phi_v @ w
    a_w, a_v = t.phi_w @ (w * x), t.phi_v @ (w * x)
    km2 = p.km_nd**2
    s_t = km2 * (t.phi_t @ w)
    nb, mb, r = p.Nb, p.m_b, p.R
    vertical = nb * mb * r * (1.0 - s_w @ np.linalg.solve(mww, s_w))
    inplane = nb * mb * r * (1.0 - 0.5 * s_v @ np.linalg.solve(mvv, s_v))
    roll = 0.5 * nb * mb * r**3 * (1.0 / 3.0 - a_w @ np.linalg.solve(mww, a_w)
                                   + km2 - s_t @ np.linalg.solve(mtt, s_t))
    yaw = nb * mb * r**3 * (1.0 / 3.0 - a_v @ np.linalg.solve(mvv, a_v))
    return np.array([inplane, inplane, vertical, roll, roll, yaw])


@pytest.fixture(scope="module")
def vacuo(model):
    return BladeModel(dataclasses.replace(model.params, rho_air=0.0), modes=model.modes)


def test_instantaneous_mass_in_vacuo_equals_modal_projection(vacuo):
    m_inst = vacuo.instantaneous_interface_mass
    np.testing.assert_allclose(np.diag(m_inst), _projection(vacuo), rtol=1e-9)
    off = m_inst - np.diag(np.diag(m_inst))
    assert np.abs(off).max() < 1e-9 * np.abs(m_inst).max()
    assert np.all(np.diag(m_inst) < np.diag(vacuo.interface_mass))


def test_aerodynamic_apparent_mass_adds_a_little(model, vacuo):
    """In air the apparent-mass lift adds mass on the flap-type directions only."""
    ratio = np.diag(model.instantaneous_interface_mass) / np.diag(
        vacuo.instantaneous_interface_mass)
    print("M_inst(air) / M_inst(vacuo):", ratio)
    assert np.all(ratio > 1.0 - 1e-9)
    assert np.all(ratio < 1.03)


@pytest.mark.parametrize("nb", [2, 5])
def test_instantaneous_mass_is_symmetric_psd_for_other_blade_counts(nb):
    m = BladeModel(RotorParameters(Nb=nb))
    m_inst = m.instantaneous_interface_mass
    np.testing.assert_array_equal(m_inst, m_inst.T)
    assert np.linalg.eigvalsh(m_inst).min() > 0.0
    assert m.instantaneous_interface_mass_asymmetry < 1e-3
    vac = BladeModel(dataclasses.replace(m.params, rho_air=0.0), modes=m.modes)
    np.testing.assert_allclose(np.diag(vac.instantaneous_interface_mass), _projection(vac),
                               rtol=1e-9)


def test_instantaneous_mass_rejects_bad_azimuth_count(model):
    with pytest.raises(RotorInputError, match="n_azimuth"):
        model.compute_instantaneous_interface_mass(n_azimuth=0)


def test_simulator_rejects_unknown_add_back(model):
    q = np.zeros((model.params.Nb, model.n_dof))
    with pytest.raises(RotorInputError, match="add_back"):
        RotorSimulator(model, FlightCondition(mu=0.3, inflow=0.05), 0.0, q, q,
                       add_back="elastic")


def _feedthrough(model, add_back):
    """dF_out/da_hub of one 2 deg step from a forward-flight state (after 1/2 revolution)."""
    p = model.params
    flight = FlightCondition(mu=0.3, inflow=0.04, theta0=math.radians(8.0),
                             theta1s=math.radians(-5.0))
    q = np.zeros((p.Nb, model.n_dof))
    sim = RotorSimulator(model, flight, 0.0, q, q, add_back=add_back)
    dt = math.radians(2.0) / p.Omega
    for _ in range(90):
        sim.step(dt)
    state = sim.get_state()
    base = sim.step(dt)
    jac = np.zeros((6, 6))
    for j in range(6):
        sim.set_state(state)
        hub = np.zeros(18)
        hub[12 + j] = 1.0
        jac[:, j] = sim.step(dt, hub) - base
    return jac


def test_instantaneous_add_back_removes_the_one_step_feedthrough(model):
    mr = np.diag(model.interface_mass)
    rigid = np.diag(_feedthrough(model, "rigid")) / mr
    inst = np.diag(_feedthrough(model, "instantaneous")) / mr
    print("one-step feedthrough / M_r, rigid:", rigid, "instantaneous:", inst)
    assert rigid[2] > 0.5 and rigid[3] > 0.5  # the problem: most of M_r fed back
    assert np.all(np.abs(inst) < 0.03)


def test_fuselage_stored_value_is_the_reference_rotors_instantaneous_mass(model):
    """The Fuselage package stores the reference M_inst (it may not import the rotor)."""
    from fmus.fuselage.airframe import reference_instantaneous_interface_mass

    np.testing.assert_allclose(reference_instantaneous_interface_mass(),
                               model.instantaneous_interface_mass, rtol=1e-6, atol=1e-9)


def test_add_back_matrix_and_contract_loads(model):
    """``add_back`` as a (6, 6) matrix: M_r given as a matrix steps exactly like "rigid";
    ``rigid_hub_loads`` is F_blades + M_r a_hub whatever the add-back (equal to ``hub_loads``
    for the rigid one, ``hub_loads + (M_r - M_inst) a`` for the instantaneous one)."""
    p = model.params
    flight = FlightCondition(mu=0.3, inflow=0.04, theta0=math.radians(8.0))
    q = np.zeros((p.Nb, model.n_dof))
    dt = math.radians(2.0) / p.Omega
    hub = np.zeros(18)
    hub[12:18] = (0.3, -0.2, 1.0, 2.0, -1.5, 0.7)
    runs = {}
    for key, add_back in (("rigid", "rigid"), ("matrix", model.interface_mass),
                          ("inst", "instantaneous")):
        sim = RotorSimulator(model, flight, 0.0, q, q, add_back=add_back)
        loads = [sim.step(dt, hub) for _ in range(5)]
        runs[key] = (np.array(loads), sim.rigid_hub_loads, sim.hub_loads)
    np.testing.assert_allclose(runs["matrix"][0], runs["rigid"][0], rtol=1e-13, atol=1e-9)
    np.testing.assert_allclose(runs["rigid"][1], runs["rigid"][2], rtol=1e-13, atol=1e-9)
    delta = (model.interface_mass - model.instantaneous_interface_mass) @ hub[12:18]
    np.testing.assert_allclose(runs["inst"][1], runs["inst"][2] + delta, rtol=1e-12, atol=1e-8)
    # the physics is the same: the blades' own loads agree whatever is added back
    np.testing.assert_allclose(runs["inst"][1], runs["rigid"][1], rtol=1e-12, atol=1e-8)
    with pytest.raises(RotorInputError, match="add_back"):
        RotorSimulator(model, flight, 0.0, q, q, add_back=np.ones((3, 3)))
    asym = np.array(model.interface_mass)
    asym[0, 1] = 5.0
    with pytest.raises(RotorInputError, match="add_back"):
        RotorSimulator(model, flight, 0.0, q, q, add_back=asym)
