"""``MasterOptions.explicit`` (the minimal master change the helicopter case needed): inside the
iterative scheme, the connections of an explicit component keep their step-start values.  With
every connection held, the iterative scheme is exactly Jacobi; with none, unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.errors import MasterError
from orchestrator.master import Master, MasterOptions, simulate


def test_orchestrator_case_explicit_component_couples_like_jacobi(motion_motion_ssp):
    h, stop = 2e-3, 0.2
    jacobi = simulate(motion_motion_ssp, stop, h, algorithm="jacobi", log=None)
    held = simulate(motion_motion_ssp, stop, h, algorithm="iterative", explicit=["Body"],
                    log=None)
    implicit = simulate(motion_motion_ssp, stop, h, algorithm="iterative", rtol=1e-12,
                        log=None)
    for name in ("Osc.x", "Body.x"):
        np.testing.assert_array_equal(held.column(name), jacobi.column(name))
        # the implicit scheme differs from Jacobi by the coupling error (first order)
        assert np.max(np.abs(implicit.column(name) - jacobi.column(name))) > 1e-6
    assert held.stats.iterations_max == 1


def test_orchestrator_case_explicit_names_a_component(motion_motion_ssp):
    with pytest.raises(MasterError, match="explicit = 'Ctrl' is not a component"):
        Master(motion_motion_ssp, MasterOptions(step=1e-3, algorithm="iterative",
                                                explicit=["Ctrl"]), log=None).close()
