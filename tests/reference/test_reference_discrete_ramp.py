"""The ramped iterative coupling (inputs linear to the step-end value, the FMUs'
``input_interpolation = 1``) on the discrete co-simulation map: stable, and its exponents are
the continuous Floquet exponents to the second-order step error (docs/cosim_stability.md,
"Ramped inputs")."""

from __future__ import annotations

import pytest

from reference.discrete_cosim import (
    DiscreteInputError,
    build_discrete_case,
    continuous_floquet,
    discrete_stability,
)


def _nearest(modes, freq: float, decay: float):
    """The mode nearest (freq [1/rev], decay [1/s]) with a connector share below 0.5."""
    cands = [m for m in modes if getattr(m, "connector_share", 0.0) < 0.5]
    return min(cands, key=lambda m: abs(m.frequency_per_rev - freq) * 10
               + abs(m.decay_rate_per_s - decay) / max(decay, 0.1))


def test_ramped_iterative_map_is_stable_and_matches_floquet():
    """At 2.5 deg (the largest step ``acsr run`` ramps at) no multiplier lies outside the unit
    circle, and the collective and progressive lag modes decay within 1 % of Floquet's rates;
    with held inputs the same modes were 18 % and 29 % slow at 2 deg (first-order error,
    docs/cosim_stability.md), so the 1 % bound fails for the hold."""
    case = build_discrete_case(0.3, "rigid")
    floquet = continuous_floquet(case)[0]
    disc = discrete_stability(case, "iterative", 2.5, input_interpolation="ramp")
    assert not disc.unstable
    checked = 0
    for fm in floquet.modes:
        if fm.blade_dof != "v1" or fm.decay_rate_per_s > 1.2:
            continue
        if not (0.6 < fm.frequency_per_rev < 0.7 or 1.75 < fm.frequency_per_rev < 1.85):
            continue  # the collective (0.66/rev) and progressive (1.81/rev) lag modes
        dm = _nearest(disc.modes, fm.frequency_per_rev, fm.decay_rate_per_s)
        assert dm.decay_rate_per_s == pytest.approx(fm.decay_rate_per_s, rel=0.01)
        assert dm.frequency_per_rev == pytest.approx(fm.frequency_per_rev, abs=2e-3)
        checked += 1
    assert checked == 2


def test_ramp_needs_the_iterative_scheme():
    case = build_discrete_case(0.3, "rigid")
    with pytest.raises(DiscreteInputError, match="input_interpolation"):
        discrete_stability(case, "jacobi", 3.0, input_interpolation="ramp")
    with pytest.raises(DiscreteInputError, match="input_interpolation"):
        discrete_stability(case, "iterative", 3.0, input_interpolation="cubic")
