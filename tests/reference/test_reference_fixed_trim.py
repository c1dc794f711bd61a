"""``CoupledOptions.fixed_trim``: the coupled harmonic balance with the controls held at a
given trim vector (the re-trimmed co-simulation's comparison, docs/verify_imp.md section 10)."""

from __future__ import annotations

import numpy as np
import pytest

from reference import CoupledOptions, build_case, solve_coupled
from reference.compare import relative_differences
from reference.coupled_hb import ReferenceInputError


@pytest.fixture(scope="module")
def case():
    return build_case(0.3)


def test_fixed_trim_at_the_isolated_trim_is_the_default_fixed_trim(case):
    default = solve_coupled(case=case, options=CoupledOptions(trim="fixed"))
    given = solve_coupled(case=case, options=CoupledOptions(
        trim="fixed", fixed_trim=tuple(case.isolated.trim_vector)))
    np.testing.assert_array_equal(given.unknowns, default.unknowns)


def test_held_coupled_trim_reproduces_the_coupled_solution(case):
    """The coupled trim's controls, attitude and inflow, held, with the fuselage balancing that
    trim's mean hub loads, give the coupled solution back (every Nb/rev amplitude to 1e-9, no
    mean fuselage response): what ``acsr verify --retrim`` flies.  With the isolated trim's
    balance the same controls leave a static deflection and amplitudes 1e-5 or more off."""
    coupled = solve_coupled(case=case, options=CoupledOptions(trim="coupled"))
    mean_loads = np.asarray(coupled.hub_load_coefficients)[0]
    balanced = build_case(0.3, fuselage_options={"trim_loads": mean_loads})
    options = CoupledOptions(trim="fixed", fixed_trim=tuple(coupled.trim_vector))
    held = solve_coupled(case=balanced, options=options)
    diffs = relative_differences(coupled.amplitudes(), held.amplitudes())
    assert max(v[0] for v in diffs.values() if v[2]) < 1e-9
    assert np.max(np.abs(held.output_mean)) < 1e-8
    unbalanced = solve_coupled(case=case, options=options)
    diffs = relative_differences(coupled.amplitudes(), unbalanced.amplitudes())
    assert max(v[0] for v in diffs.values() if v[2]) > 1e-5
    assert np.max(np.abs(unbalanced.output_mean)) > 0.1


@pytest.mark.parametrize("kwargs", [
    {"trim": "coupled", "fixed_trim": (0.04, 0.2, 0.0, 0.0, 0.1, 0.0)},
    {"trim": "fixed", "fixed_trim": (0.04, 0.2, 0.0)},
    {"trim": "fixed", "fixed_trim": (0.04, float("nan"), 0.0, 0.0, 0.1, 0.0)},
])
def test_bad_fixed_trim_names_the_option(kwargs):
    with pytest.raises(ReferenceInputError, match="fixed_trim"):
        CoupledOptions(**kwargs)
