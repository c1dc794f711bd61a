"""Harmonic convergence of the controlled case at the defaults (issue 7): raising N_e, N_H, N_f
changes the Nb/rev results of the nine-cabin-sensor IMP steady state by under 0.1 %.

The controlled accelerations are a near-cancellation, so they converge slowly with the elastic
modes kept; the fuselage's default cut-off (12 x Nb/rev plus the residual-flexibility vectors)
was chosen for it, docs/fuselage.md ("Reduced model") and docs/reference_hb.md ("Harmonic
convergence") give the tables.  The controller is the one ``acsr build`` makes: designed on the
coupled transfer of the default model, held fixed while the plant's modes are raised (what a
user raising the Fuselage FMU's ``n_elastic_modes`` gets).  The five-blade check is opt-in
(``ACSR_SLOW=1``, about 7 s).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from reference import ControlSpec, CoupledOptions, build_case, solve_coupled
from reference.coupled_hb import default_collocation
from reference.coupled_plant import coupled_actuator_transfer
from reference.mode_convergence import CABIN_SENSORS as SENSORS
from reference.mode_convergence import worst_change

#: elastic modes of the converged comparison model (about 20 x Nb/rev for four blades)
N_E_CONVERGED = 160


def _worst_change(a: dict, ref: dict) -> float:
    """Largest relative change of the amplitudes >= 1 % of their family's largest (the
    regulated leg forces of the leg-force case, ~1e-13 N, excluded)."""
    return worst_change(a, ref)[0]


def _imp_changes(n_blades: int, base_case=None) -> dict[str, float]:
    """Worst relative changes of the IMP steady state at mu = 0.3 (see the module docstring)."""
    options = CoupledOptions(trim="fixed")
    default = base_case if base_case is not None else build_case(0.3, n_blades=n_blades)
    base = solve_coupled(case=default, options=options)
    design = coupled_actuator_transfer(default, base, SENSORS)  # the FMUs' design transfer
    spec = ControlSpec("sensors", sensors=SENSORS, design_transfer=design)
    at_default = solve_coupled(case=default, options=options, control=spec, initial=base)
    ref = at_default.amplitudes()
    out = {}
    big = build_case(0.3, n_blades=n_blades, n_elastic_modes=N_E_CONVERGED)
    big_base = solve_coupled(case=big, options=options)
    out["N_e baseline"] = _worst_change(big_base.amplitudes(), base.amplitudes())
    out["N_e"] = _worst_change(solve_coupled(case=big, options=options, control=spec,
                                             initial=big_base).amplitudes(), ref)
    small = build_case(0.3, n_blades=n_blades, n_elastic_modes=len(
        [f for f in default.fuselage.frequencies_hz[6:]
         if f <= 4.0 * n_blades * default.params.Omega / (2.0 * np.pi)]))
    out["4 x Nb/rev"] = _worst_change(solve_coupled(case=small, options=options,
                                                    control=spec).amplitudes(), ref)
    n_dense = n_blades * (2 * (default_collocation(12, n_blades) // n_blades) + 1)
    for name, opt in (("N_H", CoupledOptions(trim="fixed", n_harmonics=16)),
                      ("N_f", CoupledOptions(trim="fixed", n_fuselage_harmonics=3)),
                      ("collocation", CoupledOptions(trim="fixed", n_points=n_dense))):
        out[name] = _worst_change(solve_coupled(case=default, options=opt,
                                                control=spec).amplitudes(), ref)
    return out


@pytest.mark.slow
def test_reference_imp_sensors_converged_at_the_defaults(case_03):
    changes = _imp_changes(4, case_03)
    assert all(np.isfinite(v) for v in changes.values()), changes
    for name in ("N_e", "N_e baseline", "N_H", "N_f", "collocation"):
        assert changes[name] < 1e-3, (name, changes)  # the acceptance: under 0.1 %
    # the former 4 x Nb/rev default was not converged (2.7 %): the test can tell
    assert changes["4 x Nb/rev"] > 10.0 * changes["N_e"], changes


def test_reference_leg_force_control_converged_in_fuselage_modes(case_03, controlled_03):
    """The paper's square case (Nb/rev leg forces regulated to zero): raising N_e from the
    default changes the significant amplitudes by under 0.1 % (at 4 x Nb/rev: 0.75 %)."""
    big = build_case(0.3, n_elastic_modes=N_E_CONVERGED)
    other = solve_coupled(case=big, control=ControlSpec(), initial=None)
    assert _worst_change(other.amplitudes(), controlled_03.amplitudes()) < 1e-3


@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("ACSR_SLOW") != "1", reason="opt-in (ACSR_SLOW=1): about 7 s")
def test_reference_imp_sensors_converged_at_the_defaults_five_blades():
    changes = _imp_changes(5)
    # N_H 12 -> 16 converged since the coupled default collocation for odd Nb is >= 200
    # points (it was 1.8e-3 on the rotor's 60: docs/reference_hb.md, "Collocation count")
    for name in ("N_e", "N_e baseline", "N_H", "N_f", "collocation"):
        assert changes[name] < 1e-3, (name, changes)
    assert changes["4 x Nb/rev"] > 10.0 * changes["N_e"], changes
