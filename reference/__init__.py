"""Independent monolithic solution of the coupled rotor / flexible-fuselage model (issue 7).

The co-simulation runs the rotor and fuselage cores as separate FMUs in the time domain; this
package solves the same physics in one pass by harmonic balance (the paper's Eqs. 12-18) and
analyses its stability by Floquet theory.  It calls the same cores (``fmus.rotor``,
``fmus.fuselage``): no second copy of the equations.  It lives outside ``orchestrator/`` (which
must know nothing of helicopters) and outside ``fmus/*`` (each core stays self-contained).

Public API::

    solve_coupled, CoupledOptions, ControlSpec, CoupledSolution     (coupled_hb.py)
    SteadyStateFoldError, continue_static_compliance                (continuation.py)
    FuselageHarmonics                                               (fuselage_harmonics.py)
    floquet_analysis, isolated_blade_floquet, FloquetResult, FloquetMode   (floquet.py)
    coupled_actuator_transfer                                       (coupled_plant.py)
    max_family_differences, relative_differences                    (compare.py)
"""

from .compare import max_family_differences, relative_differences
from .continuation import SteadyStateFoldError, continue_static_compliance
from .coupled_hb import (
    ControlSpec,
    CoupledOptions,
    CoupledSolution,
    ReferenceInputError,
    build_case,
    solve_coupled,
)
from .coupled_plant import coupled_actuator_transfer
from .floquet import FloquetMode, FloquetResult, floquet_analysis, isolated_blade_floquet
from .fuselage_harmonics import FuselageHarmonics

__all__ = [
    "ControlSpec",
    "CoupledOptions",
    "CoupledSolution",
    "FloquetMode",
    "FloquetResult",
    "FuselageHarmonics",
    "ReferenceInputError",
    "SteadyStateFoldError",
    "build_case",
    "continue_static_compliance",
    "coupled_actuator_transfer",
    "floquet_analysis",
    "isolated_blade_floquet",
    "max_family_differences",
    "relative_differences",
    "solve_coupled",
]
