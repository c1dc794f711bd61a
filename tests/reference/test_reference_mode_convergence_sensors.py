"""Fuselage-mode (N_e) convergence of the nine-cabin-sensor IMP steady state (issue 7).

The controlled accelerations are a near-cancellation, so they converge slowly with the elastic
modes kept; docs/reference_hb.md ("Harmonic convergence") gives the table.  This test pins the
measured behaviour: the change falls by an order of magnitude from the default to 86 modes, and
from 86 modes on raising N_e changes the significant amplitudes by under 0.1 %.
"""

from __future__ import annotations

import numpy as np
import pytest

from reference import ControlSpec, CoupledOptions, build_case, solve_coupled
from reference.compare import family
from reference.coupled_plant import coupled_actuator_transfer

SENSORS = tuple(f"{s}.a{a}" for s in ("pilot", "midcabin", "rearcabin") for a in "xyz")


def _worst_change(a: dict, ref: dict) -> float:
    """Largest relative change of the amplitudes >= 1 % of their family's largest."""
    big: dict[str, float] = {}
    for key, value in ref.items():
        big[family(key)] = max(big.get(family(key), 0.0), abs(value))
    worst = 0.0
    for key, value in ref.items():
        if "leg_force" in key or abs(value) < 0.01 * big[family(key)]:
            continue
        worst = max(worst, abs(a[key] - value) / abs(value))
    return worst


@pytest.mark.slow
def test_reference_imp_sensors_converge_with_fuselage_modes():
    options = CoupledOptions(trim="fixed")
    default = build_case(0.3)
    base = solve_coupled(case=default, options=options)
    design = coupled_actuator_transfer(default, base, SENSORS)  # the FMUs' design transfer
    spec = ControlSpec("sensors", sensors=SENSORS, design_transfer=design)
    amps = {}
    for n_e in (None, 86, 126):
        case = default if n_e is None else build_case(0.3, n_elastic_modes=n_e)
        amps[n_e] = solve_coupled(case=case, options=options, control=spec).amplitudes()
    at_default = _worst_change(amps[None], amps[126])
    at_86 = _worst_change(amps[86], amps[126])
    assert np.isfinite(at_default) and np.isfinite(at_86)
    assert at_86 < 1e-3, at_86  # converged to 0.1 % from 86 modes on
    assert at_default > 10.0 * at_86, (at_default, at_86)  # the default (26) is not
