"""Independent reference solutions for checking the reduced model.

:func:`direct_frequency_response` solves the complete constraint-reduced finite-element model
(about 940 DOF, no modal truncation) directly at one frequency, with the same damping as the
reduced model: a modal damping matrix built from ALL free-free modes of the full reference
airframe (the full rotor's rigid-body mass at the hub, :mod:`.damping`),
``C = M_ref Phi diag(2 zeta omega_j) Phi^T M_ref`` (the exact full-model counterpart of modal
damping; rigid-body modes undamped, or suspended like the reduced model on the reference
rigid-body coordinates).  For a model whose hub carries the full rotor mass, ``M_ref`` is its
own mass matrix.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .model import FuselageModel
from .state_space import INPUTS, OUTPUTS


def _reference_mass(model: FuselageModel) -> np.ndarray:
    ref = model.damping_reference
    return model.system.M_r.toarray() if ref is None else np.asarray(ref.mass)


def full_modes(model: FuselageModel) -> tuple[np.ndarray, np.ndarray]:
    """All eigenpairs of the constraint-reduced reference airframe (dense), ``omega^2``
    ascending (the model itself when its hub carries the full rotor mass)."""
    K = model.system.K_r.toarray()
    return sla.eigh(K, _reference_mass(model))


def direct_frequency_response(
    model: FuselageModel,
    omega: float,
    inputs: list[str] | None = None,
    outputs: list[str] | None = None,
    suspended: bool = False,
    modes: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Complex response of the full FE model at circular frequency ``omega`` [rad/s].

    Parameters
    ----------
    model : FuselageModel
    omega : float
        Circular frequency [rad/s], > 0.
    inputs, outputs : list[str] or None
        Names (default all).
    suspended : bool
        Add the suspension on the rigid-body coordinates, as in the reduced model.
    modes : tuple or None
        Precomputed :func:`full_modes` (to reuse between calls).

    Returns
    -------
    numpy.ndarray
        (n_out, n_in) complex matrix.
    """
    if not omega > 0.0:
        raise ValueError(f"omega = {omega} rad/s is outside the valid range (0, inf)")
    opt = model.options
    K = model.system.K_r.toarray()
    M = model.system.M_r.toarray()
    M_ref = _reference_mass(model)
    T = model.system.T
    w2, phi = full_modes(model) if modes is None else modes
    w = np.sqrt(np.maximum(w2, 0.0))
    zeta = np.full(w.size, opt.modal_damping)
    ref = model.damping_reference
    rigid_shapes = (model.basis.shapes if ref is None else ref.basis.shapes)[:, :6]
    Keff = K.copy()
    if suspended:
        # same suspension law as the reduced model (Maxwell dashpot when a corner is given)
        ws = 2.0 * np.pi * opt.suspension_frequency_hz
        MR = M_ref @ rigid_shapes
        cs = 2.0 * opt.suspension_damping * ws
        if opt.suspension_corner_hz is not None:
            wc = 2.0 * np.pi * opt.suspension_corner_hz
            cs = cs * wc / (1j * omega + wc)
        Keff = Keff + ws**2 * (MR @ MR.T)
        C_rigid = cs * (MR @ MR.T)
    else:
        C_rigid = 0.0
    c = 2.0 * zeta * w
    c[:6] = 0.0  # the six rigid-body modes of the full solution
    Mphi = M_ref @ phi
    C = (Mphi * c) @ Mphi.T + C_rigid
    iu = [INPUTS.index(n) for n in inputs] if inputs is not None else list(range(len(INPUTS)))
    iy = [OUTPUTS.index(n) for n in outputs] if outputs is not None else list(range(len(OUTPUTS)))
    F = np.asarray(T.T @ model.load_patterns[:, iu])
    Z = Keff - omega**2 * M + 1j * omega * C
    U = np.asarray(T @ np.linalg.solve(Z, F))
    rows = model.output_rows[iy]
    kinds = np.asarray(model.output_kinds)[iy]
    factor = np.where(kinds == "d", 1.0, np.where(kinds == "v", 1j * omega, -(omega**2)))
    H = factor[:, None] * (rows @ U)
    direct = model.output_direct[np.ix_(iy, iu)]
    H = H + np.where(kinds == "d", 1.0, 0.0)[:, None] * direct
    return H


def row_relative_error(H_test: np.ndarray, H_ref: np.ndarray) -> np.ndarray:
    """Per row: ``max |H_test - H_ref|`` over the row's largest ``|H_ref|`` entry."""
    scale = np.abs(H_ref).max(axis=1)
    return np.abs(H_test - H_ref).max(axis=1) / np.where(scale > 0.0, scale, 1.0)
