"""Split invariance of the fuselage: the interface mass the hub node carries is a modelling cut.

A fuselage whose hub node carries an interface mass ``M_a`` and receives the hub load
``F + M_a a_hub`` (what the Rotor's add-back does) is the same physical system for every
``M_a`` (mass and stiffness cancel exactly; the damping and the suspension are defined once on
the airframe with the full rotor mass, fmus/fuselage/damping.py).  Only the modal truncation of
each model's own basis (its elastic modes up to 12 x Nb/rev + 10 residual vectors) can differ.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fmus.fuselage import (
    INPUTS,
    OUTPUTS,
    STATIONS,
    FuselageOptions,
    FuselageSimulator,
    StateSpaceModel,
    build_reference_fuselage,
)
from fmus.fuselage.airframe import (
    reference_instantaneous_interface_mass,
    reference_interface_mass,
)
from fmus.fuselage.model import _state_space
from fmus.fuselage.verification import direct_frequency_response, full_modes, row_relative_error

ACCEL = [f"{s}.{a}" for s in STATIONS for a in ("ax", "ay", "az")]
HUB_ACC = ["hub.ax", "hub.ay", "hub.az", "hub.alx", "hub.aly", "hub.alz"]
IA = [OUTPUTS.index(n) for n in ACCEL]
IH = [OUTPUTS.index(n) for n in HUB_ACC]
M_R = reference_interface_mass()
M_INST = reference_instantaneous_interface_mass()


def closed_loop(ss: StateSpaceModel, mass: np.ndarray) -> StateSpaceModel:
    """Perturbation model with the hub load ``F + mass a_hub`` fed in (inputs: F, actuators).

    ``F_in = F + M a``, ``a = C_a x + D_aF F_in + D_au u``: ``F_in = S (F + M C_a x + M D_au u)``
    with ``S = (I - M D_aF)^-1`` (the algebraic loop solved exactly)."""
    bf, bu = ss.B[:, :6], ss.B[:, 6:]
    df, du = ss.D[:, :6], ss.D[:, 6:]
    s = np.linalg.inv(np.eye(6) - mass @ ss.D[IH, :6])
    fx = s @ mass @ ss.C[IH]  # F_in per state
    fu = s @ mass @ ss.D[IH, 6:]  # F_in per actuator force
    A = ss.A + bf @ fx
    B = np.hstack([bf @ s, bu + bf @ fu])
    C = ss.C + df @ fx
    D = np.hstack([df @ s, du + df @ fu])
    n, nu = A.shape[0], B.shape[1]
    return StateSpaceModel(A=A, B=B, C=C, D=D, inputs=ss.inputs, outputs=ss.outputs,
                           u_trim=np.zeros(nu), x0=np.zeros(n))


@pytest.fixture(scope="module")
def models():
    out = {}
    for name, mass in (("rigid", M_R), ("inst", M_INST), ("half", 0.5 * M_R)):
        fus = build_reference_fuselage(FuselageOptions(interface_mass=mass))
        out[name] = (fus, mass)
    return out


def _station_error(ha: np.ndarray, hb: np.ndarray) -> float:
    return float(row_relative_error(ha[IA], hb[IA]).max())


def test_damping_reference_is_the_airframe_with_the_full_rotor_mass(models):
    """Rigid split: the model is its own reference (diagonal damping, unchanged); other splits
    build the reference airframe, whose modes are those of the rigid-split model."""
    rigid, _ = models["rigid"]
    inst, _ = models["inst"]
    assert rigid.damping_reference.is_model
    assert not inst.damping_reference.is_model
    np.testing.assert_allclose(inst.damping_reference.basis.omega,
                               rigid.basis.omega, rtol=1e-6, atol=1e-6)
    # the projected damping matrix is symmetric PSD and vanishes on the rigid-body modes
    d = inst.damping_reference.modal_damping_matrix(0.02, inst.basis.shapes)
    assert np.abs(d - d.T).max() == 0.0
    assert np.linalg.eigvalsh(d).min() > -1e-9 * np.abs(d).max()
    assert np.abs(d[:6]).max() < 1e-9 * np.abs(d).max()


@pytest.mark.parametrize("split", ["inst", "half"])
def test_closed_loop_response_does_not_depend_on_the_interface_mass(models, split):
    """Frequency response from hub loads and actuator forces to every station acceleration,
    fuselage + add-back with M_inst (or 0.5 M_r) against M_r, reduced models (each its own 26
    modes + 10 residual vectors).  Measured (M_inst; 0.5 M_r), of a row's largest entry:
    1/rev 1.2e-5, 2/rev 1.8e-4, Nb/rev 0.15 % (2.3e-5), 2 Nb/rev 1.6 %; with the damping on
    each model's own modes (the previous definition) 14 % (4.7 %) at Nb/rev.  Tolerance 0.5 %
    up to Nb/rev: twice the reduced model's own truncation error there (0.24 % against the full
    FE model, test_fuselage_state_space), which is what two bases may differ by; at 2 Nb/rev
    3 %, its truncation error there (2.8 %)."""
    fus_r, mass_r = models["rigid"]
    fus_a, mass_a = models[split]
    omega = fus_r.options.Omega * np.array([1.0, 2.0, 4.0, 8.0])
    tol = [5e-3, 5e-3, 5e-3, 3e-2]
    ref = closed_loop(fus_r.state_space, mass_r).frequency_response(omega)
    got = closed_loop(fus_a.state_space, mass_a).frequency_response(omega)
    errors = [_station_error(g, r) for g, r in zip(got, ref, strict=True)]
    assert all(e < t for e, t in zip(errors, tol, strict=True)), errors
    # the test can fail: the damping defined on the split model's own modes is not invariant
    own = dataclasses.replace(fus_a, damping_reference=dataclasses.replace(
        fus_a.damping_reference, is_model=True))
    old = closed_loop(_state_space(own, True), mass_a).frequency_response(omega[2])
    assert _station_error(old, ref[2]) > 0.02


def _full_closed_loop(fus, mass, omega):
    h = direct_frequency_response(fus, omega, suspended=True, modes=full_modes(fus))
    s = np.linalg.inv(np.eye(6) - h[IH, :6] @ mass)  # a = S (H_aF F + H_au u)
    return h + h[:, :6] @ mass @ s @ h[IH]


def test_full_fe_closed_loop_is_exactly_split_invariant(models):
    """The complete FE model (no truncation) with the reference damping: the closed loop with
    M_inst equals that with M_r to round-off at Nb/rev and 3 x Nb/rev (the exact identity
    ``(M0 + M_a) x'' + C x' + K x = F + M_a x''``), measured 1.4e-13 and 2.8e-13."""
    fus_r, mass_r = models["rigid"]
    fus_a, mass_a = models["inst"]
    for k in (4.0, 12.0):
        w = k * fus_r.options.Omega
        ref = _full_closed_loop(fus_r, mass_r, w)
        got = _full_closed_loop(fus_a, mass_a, w)
        assert _station_error(got, ref) < 1e-8


def test_closed_loop_time_history_does_not_depend_on_the_interface_mass(models):
    """A hub-load history (1, 4 and 8 /rev forces and moments, 1 kN / 1 kN m, plus a 4/rev
    actuator force) from rest, two revolutions at 180 steps per revolution (exact FOH
    discretisation of each closed loop): station accelerations with M_inst against M_r agree to
    0.5 % of the largest station acceleration (13.5 m/s^2; measured 0.15 %)."""
    fus_r, mass_r = models["rigid"]
    fus_a, mass_a = models["inst"]
    omega = fus_r.options.Omega
    dt = 2.0 * np.pi / omega / 180.0
    t = dt * np.arange(361)
    u = np.zeros((t.size, len(INPUTS)))
    for j in range(6):
        scale = 1e3
        u[:, j] = scale * (np.sin(omega * t + j) + np.sin(4 * omega * t + 0.5 * j)
                           + 0.5 * np.cos(8 * omega * t - j))
    u[:, 6] = 1e3 * np.sin(4 * omega * t)
    out = []
    for fus, mass in ((fus_r, mass_r), (fus_a, mass_a)):
        sim = FuselageSimulator(closed_loop(fus.state_space, mass), dt, hold="foh")
        y = np.array([sim.step(u[k], u[k + 1]) for k in range(t.size - 1)])
        out.append(y[:, IA])
    scale = np.abs(out[0]).max()
    assert scale > 0.1  # m/s^2: the history really excites the stations
    assert np.abs(out[1] - out[0]).max() / scale < 5e-3


def test_instantaneous_split_model_against_the_full_fe_model(models):
    """The M_inst model's own truncation: reduced against the full FE model with the same
    (reference) damping and suspension at Nb/rev, station rows (measured 0.14 %; 0.24 % for
    the rigid split)."""
    fus, _ = models["inst"]
    w = fus.options.Nb * fus.options.Omega
    full = direct_frequency_response(fus, w, suspended=True, modes=full_modes(fus))
    assert _station_error(fus.state_space.frequency_response(w), full) < 0.01
