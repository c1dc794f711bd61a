"""Static-compliance continuation of the fixed-trim solve, and the fold at mu = 0.4.

With the controls held (``trim="fixed"``) the suspension's static deflection closes a static
loop (mean hub loads -> hub roll/pitch -> rotor mean loads) that approaches divergence at high
advance ratio.  These tests check that the continuation reproduces the direct solve where that
converges, and that at mu = 0.4 with the nine cabin sensors regulated the branch followed from
no static deflection has a saddle-node fold before the full deflection (docs/reference_hb.md,
"Existence of the fixed-trim IMP steady state at mu = 0.4").
"""

import numpy as np
import pytest

from reference import (
    ControlSpec,
    CoupledOptions,
    SteadyStateFoldError,
    build_case,
    continue_static_compliance,
    solve_coupled,
)
from reference.coupled_hb import make_problem

SENSORS = tuple(f"{s}.a{a}" for s in ("pilot", "midcabin", "rearcabin") for a in "xyz")
FIXED = CoupledOptions(trim="fixed")


@pytest.fixture(scope="module")
def case_04():
    return build_case(0.4)


@pytest.fixture(scope="module")
def baseline_04(case_04):
    return solve_coupled(case=case_04, options=FIXED)


def _start(prob, base):
    return prob.pack(base.periodic.coefficients, base.trim_vector, base.hub_load_coefficients,
                     np.zeros((2, 4)))


def _newton(prob, x, s, n=25):
    prob.static_scale = s
    try:
        for _ in range(n):
            r = prob.residual(x)
            if np.linalg.norm(r) < 1e-11:
                return x, np.linalg.slogdet(prob.jacobian(x))[0]
            x = x - np.linalg.solve(prob.jacobian(x), r)
        return None, 0.0
    finally:
        prob.static_scale = 1.0


def test_continuation_reproduces_the_direct_fixed_trim_solve(case_04, baseline_04):
    """Leg-force control converges directly at mu = 0.4; the continuation from no static
    deflection lands on the same solution (1e-9 in the scaled unknowns)."""
    direct = solve_coupled(case=case_04, options=FIXED, control=ControlSpec(),
                           initial=baseline_04)
    assert direct.continuation_steps == 0
    prob = make_problem(case_04, FIXED, ControlSpec())
    cont = continue_static_compliance(prob, _start(prob, baseline_04), FIXED.tol)
    assert cont.path_scale[0] == 0.0 and cont.path_scale[-1] >= 1.0
    assert np.max(np.abs(cont.x - direct.unknowns)) < 1e-9
    assert prob.static_scale == 1.0


def test_imp_fixed_trim_at_mu_04_folds_before_the_full_static_deflection(case_04, baseline_04):
    spec = ControlSpec("sensors", SENSORS)
    with pytest.raises(SteadyStateFoldError) as info:
        solve_coupled(case=case_04, options=FIXED, control=spec, initial=baseline_04)
    err = info.value
    assert "mu = 0.4" in str(err) and "folds" in str(err)
    assert 0.9 < err.fold_scale < 1.0
    s = err.branch[:, -1]
    k = int(np.argmax(s))
    assert 0 < k < len(s) - 1 and s[-1] < s[k] <= err.fold_scale  # s rises, turns back: a fold
    # saddle-node: just below the fold two distinct solutions, one from each side of it, with
    # Jacobian determinants of opposite sign
    prob = make_problem(case_04, FIXED, spec)
    s_star = min(s[k - 1], s[-1]) - 1e-3
    xa, sign_a = _newton(prob, err.branch[k - 1, :-1], s_star)
    xb, sign_b = _newton(prob, err.branch[-1, :-1], s_star)
    assert xa is not None and xb is not None
    assert np.max(np.abs(xa - xb)) > 1e-3
    assert sign_a * sign_b < 0


def test_imp_at_mu_04_converges_when_the_trim_follows(case_04):
    """The cause is the held-control static loop: with the propulsive trim solved (zero mean
    fuselage response) the same control converges directly."""
    base = solve_coupled(case=case_04)
    ctrl = solve_coupled(case=case_04, control=ControlSpec("sensors", SENSORS), initial=base)
    assert ctrl.residual_norm < 1e-9 and ctrl.continuation_steps == 0


@pytest.mark.parametrize("argv", [["--mu", "0.4:0.3:0.1"], ["--mu", "0.9"], ["--mu", "x"],
                                  ["--floquet"]])
def test_existence_cli_rejects_bad_input(argv, capsys):
    from reference.existence import main

    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert "error:" in capsys.readouterr().err
