"""Leg-force control at mu = 0.1: the fuselage-mode (N_e) convergence of its smallest
significant amplitude (docs/reference_hb.md, "N_e, leg-force control at mu = 0.1").

acttip3.z (0.00145 g) is 3.7 % of the accelerations' largest (acttip2.z, 0.039 g): significant
under the 1 % rule.  Its truncation error is real and falls monotonically with N_e; at the
default 97 elastic modes it is 0.19 % against 250, from about 120 modes below 0.1 %.
"""

import pytest

from reference import ControlSpec, build_case, solve_coupled
from reference.compare import family

KEY = "accel_nbrev_g.acttip3.z"


def _leg_force(n_e):
    case = build_case(0.1, n_elastic_modes=n_e)
    base = solve_coupled(case=case)
    return solve_coupled(case=case, control=ControlSpec(), initial=base).amplitudes()


@pytest.fixture(scope="module")
def amps():
    return {n: _leg_force(n) for n in (None, 124, 250)}


def test_acttip3_z_is_significant_and_its_mode_truncation_real(amps):
    default, mid, ref = amps[None], amps[124], amps[250]
    peak = max(v for k, v in default.items() if family(k) == "accel")
    assert 0.03 < default[KEY] / peak < 0.05
    change = abs(default[KEY] - ref[KEY]) / ref[KEY]
    assert 1e-3 < change < 3e-3  # the default (97 modes): NOT within 0.1 % here
    assert default[KEY] > mid[KEY] > ref[KEY]  # monotone: truncation, not noise
    assert abs(mid[KEY] - ref[KEY]) / ref[KEY] < 1e-3
    assert abs(default[KEY] - ref[KEY]) < 5e-6  # g: far below the 0.002 g line
