"""Fixed controls with a roll ``phiS``: a propulsive trim's controls and roll, held, give that
trim back (the co-simulation's re-trimmed verification, docs/verify_imp.md section 10)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fmus.rotor import RotorParameters
from fmus.rotor.parameters import RotorParameterError
from fmus.rotor.trim import trim_rotor


def test_fixed_controls_with_the_trims_roll_reproduce_the_trim():
    """mu = 0.3: the fixed-control solution at the propulsive trim's theta0, theta1c, theta1s,
    alphaR and phiS has the trim's inflow and mean hub loads (to 1e-7 relative); with
    phiS = 0 (the only choice before) the mean side force differs by far more."""
    params = RotorParameters(mu=0.3)
    trim = trim_rotor(params)
    assert abs(trim.phiS) > 1e-3
    held = dataclasses.replace(params, trim=False, theta0=trim.theta0, theta1c=trim.theta1c,
                               theta1s=trim.theta1s, alphaR=trim.alphaR, phiS=trim.phiS)
    fixed = trim_rotor(held)
    assert fixed.phiS == trim.phiS
    assert fixed.inflow == pytest.approx(trim.inflow, rel=1e-7)
    scale = float(np.max(np.abs(trim.mean_hub_loads)))
    np.testing.assert_allclose(fixed.mean_hub_loads, trim.mean_hub_loads, rtol=0,
                               atol=1e-7 * scale)
    level = trim_rotor(dataclasses.replace(held, phiS=0.0))
    assert np.max(np.abs(level.mean_hub_loads - trim.mean_hub_loads)) > 1e-4 * scale


def test_roll_outside_its_range_is_refused():
    with pytest.raises(RotorParameterError, match="phiS"):
        RotorParameters(trim=False, phiS=1.0)
