"""Collocation count of the coupled harmonic balance and the reverse-flow kink (five blades).

The blade loads have a kink in azimuth where the reverse-flow region appears and leaves at the
root, so their harmonics decay as n^-2 and the collocation sums alias them onto Nb/rev with an
error falling as N^-2 whatever N_H is.  For Nb = 5 the rotor's 60 points leave 2.6 % on the
small Nb/rev amplitudes at mu = 0.1; the coupled default is at least 200 points, an odd multiple
of Nb (docs/reference_hb.md, "Collocation count and the reverse-flow kink").
"""

import numpy as np
import pytest

from reference import CoupledOptions, build_case, solve_coupled
from reference.compare import relative_differences
from reference.coupled_hb import default_collocation, make_problem


def _worst(ref: dict, other: dict) -> float:
    return max(rel for rel, _, sig in relative_differences(ref, other).values() if sig)


@pytest.mark.parametrize("nh, nb, n", [(12, 4, 56), (16, 4, 72), (12, 5, 205), (16, 5, 205),
                                       (12, 3, 201), (60, 5, 255), (12, 6, 60)])
def test_default_collocation_rule(nh, nb, n):
    assert default_collocation(nh, nb) == n


@pytest.fixture(scope="module")
def case_5_01():
    return build_case(0.1, n_blades=5)


def test_five_blades_converged_in_collocation_and_harmonics(case_5_01):
    ref = solve_coupled(case=case_5_01, options=CoupledOptions(n_harmonics=16, n_points=505))
    default = solve_coupled(case=case_5_01)
    assert default.periodic.n_points == 205
    assert _worst(ref.amplitudes(), default.amplitudes()) < 1e-3
    # raising N_H at the default collocation changes nothing measurable
    nh16 = solve_coupled(case=case_5_01, options=CoupledOptions(n_harmonics=16))
    assert _worst(default.amplitudes(), nh16.amplitudes()) < 1e-6
    # the rotor's own 60-point grid is 2.6 % off: the test can fail
    coarse = solve_coupled(case=case_5_01, options=CoupledOptions(n_points=60))
    assert _worst(ref.amplitudes(), coarse.amplitudes()) > 1e-2


def test_blade_root_loads_have_a_kink_in_azimuth(case_5_01):
    """Harmonics of blade 1's vertical root force over one revolution decay as n^-2."""
    base = solve_coupled(case=case_5_01)
    n_fine = 4000
    prob = make_problem(case_5_01, CoupledOptions(n_points=n_fine))
    ev = prob.evaluate(base.unknowns)
    loads = prob.model.root_loads(prob.basis.psi, *prob.states(ev["c"]), ev["flight"],
                                  ev["hub"])
    c = np.abs(np.fft.rfft(loads[:, 2])) * 2.0 / n_fine
    ns = np.array([80, 160, 320, 640])
    peaks = [c[n - 3:n + 4].max() for n in ns]
    slope = np.polyfit(np.log(ns), np.log(peaks), 1)[0]
    assert -2.3 < slope < -1.7
