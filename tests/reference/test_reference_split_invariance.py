"""Split invariance of the coupled harmonic balance: where the rotor/airframe interface is cut
(the interface mass M_a on the fuselage's hub node, added back to the blades' hub loads) must
not change the physics.  Compared: the blades' rigid-body mass M_r (the default case), their
instantaneous apparent mass M_inst and 0.5 M_r."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fmus.fuselage.model import _state_space
from reference import solve_coupled
from reference.case import ReferenceCase, with_interface_mass
from reference.compare import relative_differences


def _worst(ref: dict, other: dict, family: str) -> tuple[str, float]:
    d = relative_differences(ref, other)
    rows = [(k, v[0]) for k, v in d.items() if v[2] and k.startswith(family)]
    return max(rows, key=lambda kv: kv[1])


@pytest.fixture(scope="module")
def inst_split(case_03):
    return with_interface_mass(case_03, "instantaneous")


@pytest.fixture(scope="module")
def baseline_inst(inst_split):
    return solve_coupled(case=inst_split)


def test_case_binds_the_chosen_interface_mass(case_03, inst_split):
    """The default case cuts at M_r (as the Rotor FMU's default); ``with_interface_mass`` at
    M_inst: the fuselage's hub node carries it, the coupled solution adds it back; the budget
    keeps the full rotor mass."""
    m_inst = case_03.model.instantaneous_interface_mass
    np.testing.assert_array_equal(case_03.interface_mass, case_03.model.interface_mass)
    np.testing.assert_array_equal(inst_split.interface_mass, m_inst)
    np.testing.assert_array_equal(inst_split.fuselage.airframe.interface_mass, m_inst)
    assert case_03.fuselage.airframe.rotor_mass == pytest.approx(
        inst_split.fuselage.airframe.rotor_mass)
    with pytest.raises(ValueError, match="interface_mass"):
        with_interface_mass(case_03, "elastic")


@pytest.mark.parametrize("split", ["instantaneous", "half"])
def test_nbrev_response_does_not_depend_on_the_interface_mass(case_03, baseline_03,
                                                              baseline_inst, split):
    """Baseline at mu = 0.3: the Nb/rev contract hub loads (F_blades + M_r a_hub) and the 36
    station accelerations with M_inst against M_r (and 0.5 M_r).  Measured: hub loads 4.7e-6
    (2.2e-8), accelerations 0.091 % (2.2e-5), worst midcabin.y.  Before the damping was
    defined on the airframe with the full rotor mass: 24-31 % (lateral stations).  Tolerance
    0.5 %: twice the fuselage's own modal-truncation error at Nb/rev (0.24 %), the only thing
    two bases may differ by (each split model uses its own 26 modes + 10 residual vectors; the
    complete FE model is split-invariant to 1e-13, test_fuselage_split_invariance)."""
    sol = baseline_inst if split == "instantaneous" else solve_coupled(
        case=with_interface_mass(case_03, 0.5 * case_03.model.interface_mass))
    ref, got = baseline_03.amplitudes(), sol.amplitudes()
    key, rel = _worst(ref, got, "hub_loads_nbrev")
    assert rel < 5e-3, (key, rel)
    key, rel = _worst(ref, got, "accel_nbrev_g")
    assert rel < 5e-3, (key, rel)
    # the loads that cross the interface do depend on the cut (M_a a_hub): a real difference
    passed = np.hypot(*baseline_03.hub_load_coefficients[1:3])
    passed_other = np.hypot(*sol.hub_load_coefficients[1:3])
    assert np.abs(passed_other / passed - 1.0).max() > 0.1


def test_split_dependence_comes_back_with_damping_on_the_fuselage_alone(baseline_03,
                                                                         inst_split):
    """The test can fail: the M_inst model with its damping defined on its own modes (the
    previous definition) differs from the M_r solution by more than 5 % somewhere."""
    fus = inst_split.fuselage
    own = dataclasses.replace(fus, damping_reference=dataclasses.replace(
        fus.damping_reference, is_model=True))
    own.state_space = _state_space(own, True)
    case = ReferenceCase(inst_split.params, inst_split.model, inst_split.isolated, own, 0.0,
                         inst_split.interface_mass)
    key, rel = _worst(baseline_03.amplitudes(), solve_coupled(case=case).amplitudes(),
                      "accel_nbrev_g")
    assert rel > 0.05, (key, rel)
