"""The actual coupled plant at Nb/rev: actuator phasors -> regulated channels, rotor included.

A controller is designed on a *design* plant (the fuselage model with the rotor as its rigid
interface mass, ``fmus.fuselage`` state space); in the coupled system the rotor's dynamic
response to hub motion changes the actuator-to-sensor transfer.  This module measures the
actual transfer ``G_c(i Nb Omega)`` with the coupled harmonic balance: the actuator
amplitudes are held at ``U`` (not regulated), all other equations solved, and ``G_c`` follows
from central differences in ``U`` about the baseline solution.  The eigenvalues of
``G_d^-1 G_c`` tell whether an internal-model loop designed on ``G_d`` converges (all in the
right half plane: a first-order averaged model of the loop decays at ``Re(lambda) / tau``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.optimize

from .coupled_hb import ControlSpec, CoupledOptions, CoupledSolution, make_problem

__all__ = ["coupled_actuator_transfer"]


def coupled_actuator_transfer(case, baseline: CoupledSolution, channels: Sequence[str],
                              amplitude_n: float = 200.0) -> np.ndarray:
    """Coupled transfer from the Nb/rev actuator phasors to ``channels`` (complex (p, 4)).

    Parameters
    ----------
    case : ReferenceCase
    baseline : CoupledSolution
        Baseline solution of the same case and options (warm start).
    channels : sequence of str
        Fuselage outputs (at least 4).
    amplitude_n : float
        Actuator amplitude of the central differences [N], > 0.
    """
    if not amplitude_n > 0:
        raise ValueError(f"amplitude_n = {amplitude_n!r} is outside the valid range (0, inf)")
    opt: CoupledOptions = baseline.options
    spec = ControlSpec("sensors", tuple(channels))
    prob = make_problem(case, opt, spec)
    n_free = prob.size - 8
    x_b = prob.pack(baseline.periodic.coefficients, baseline.trim_vector,
                    baseline.hub_load_coefficients, np.zeros((2, 4)))

    def channels_at(u: np.ndarray) -> np.ndarray:
        sol = scipy.optimize.root(
            lambda xr: prob.residual(np.concatenate([xr, u]))[:n_free], x_b[:n_free],
            jac=lambda xr: prob.jacobian(np.concatenate([xr, u]))[:n_free, :n_free],
            method="hybr", options={"xtol": 1e-13})
        if not np.linalg.norm(sol.fun) < 1e-9:
            raise RuntimeError("coupled solve with held actuators did not converge")
        return prob.evaluate(np.concatenate([sol.x, u]))["phasors"][0][prob.i_reg]

    g = np.zeros((len(channels), 4), dtype=complex)
    step = amplitude_n / prob.weight
    for j in range(4):
        up, um = np.zeros(8), np.zeros(8)
        up[j], um[j] = step, -step  # cosine amplitude of actuator j: phasor +amplitude
        g[:, j] = (channels_at(up) - channels_at(um)) / (2.0 * amplitude_n)
    return g
