"""Split-independent structural damping and suspension of the airframe.

The hub node of the fuselage carries an *interface mass* ``M_a`` (6x6) that the rotor adds back
to its hub loads (``F_out = F_blades + M_a a_hub``); which ``M_a`` is a choice of where the
interface is cut (the blades' rigid-body mass ``M_r``, their instantaneous apparent mass
``M_inst``, ...), and the coupled physics must not depend on it.  Mass and stiffness cancel
exactly between the hub node and the add-back; damping defined as a *modal* ratio on the modes
of the fuselage alone would not, because those modes (and so the physical damping matrix) change
with ``M_a``.

Here the damping is therefore defined ONCE, on the **reference airframe**: the same structure
with the full rotor's rigid-body mass ``M_ref`` (default: the rigid M_r of the rotor mass in the
budget) at the hub, whatever the hub node of the model carries:

* structural damping ``C = M_ref Phi diag(2 zeta omega) Phi^T M_ref`` with ``Phi`` the
  mass-normalised elastic modes and residual vectors of the reference airframe (the basis the
  model itself would use with ``M_a = M_ref``), ``omega`` their (Ritz) frequencies;
* suspension on the reference rigid-body coordinates ``r = Phi_r^T M_ref x`` (``Phi_r`` the
  six ``M_ref``-orthonormal rigid-body modes about the CG), ``K_s = w_s^2`` and dashpot
  ``2 zeta_s w_s`` per unit of those coordinates (the whole helicopter's rigid-body mass).

A model with another interface mass uses its own modal basis ``Psi`` (mass-normalised with its
own mass matrix) and gets the projections: the full (non-diagonal) modal damping matrix
``Psi^T C Psi = G_e^T diag(2 zeta omega) G_e`` and the suspension map ``r = G_r q`` with
``G = Phi^T M_ref Psi``.  When ``M_a = M_ref`` the projection is the identity and the model is
exactly the diagonal one (``is_model``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import modal


@dataclass(frozen=True)
class DampingReference:
    """The reference airframe on which damping and suspension are defined.

    Attributes
    ----------
    hub_mass_matrix : numpy.ndarray
        (6, 6) mass at the hub node of the reference airframe (the full rotor's rigid-body
        mass) [kg, kg m, kg m^2].
    mass : numpy.ndarray
        (n_r, n_r) constraint-reduced mass matrix of the reference airframe [kg ...].
    basis : modal.ModalBasis
        Its modal basis (rigid, elastic, residual; ``shapes.T @ mass @ shapes = I``).
    is_model : bool
        True when the model's hub node carries exactly ``hub_mass_matrix`` (then ``basis`` is
        the model's own basis and the projections are the identity).
    """

    hub_mass_matrix: np.ndarray
    mass: np.ndarray
    basis: modal.ModalBasis
    is_model: bool

    @property
    def damped(self) -> np.ndarray:
        """(n_ref,) True for the damped basis vectors (elastic modes and residual vectors)."""
        return np.array([k != "rigid" for k in self.basis.kind])

    def projection(self, shapes: np.ndarray) -> np.ndarray:
        """``G = Phi^T M_ref Psi``: reference coordinates per unit coordinate of ``shapes``.

        Parameters
        ----------
        shapes : numpy.ndarray
            (n_r, m) basis vectors ``Psi`` in reduced coordinates.

        Returns
        -------
        numpy.ndarray
            (n_ref, m).
        """
        return self.basis.shapes.T @ (self.mass @ shapes)

    def modal_damping_matrix(self, zeta: float, shapes: np.ndarray) -> np.ndarray:
        """Structural damping projected on ``shapes``: ``Psi^T C Psi`` (m, m) [1/s].

        Parameters
        ----------
        zeta : float
            Modal damping ratio of the reference airframe's elastic modes and residual
            vectors [-].
        shapes : numpy.ndarray
            (n_r, m) basis vectors ``Psi`` (mass-normalised on the model's own mass for the
            result to be per unit modal mass).
        """
        g = self.projection(shapes)[self.damped]
        c = 2.0 * float(zeta) * self.basis.omega[self.damped]
        d = (g * c[:, None]).T @ g
        return 0.5 * (d + d.T)

    def suspension_map(self, shapes: np.ndarray) -> np.ndarray:
        """``G_r = Phi_r^T M_ref Psi`` (6, m): reference rigid-body coordinates per unit
        coordinate of ``shapes`` (the coordinates the suspension acts on)."""
        return self.projection(shapes)[~self.damped]


def build_damping_reference(K_r: np.ndarray, M_model: np.ndarray, hub_reduced: np.ndarray,
                            interface_mass: np.ndarray, reference_mass: np.ndarray,
                            model_basis: modal.ModalBasis, rigid_r: np.ndarray, *,
                            n_elastic: int | None, f_cut_hz: float,
                            residual_loads: np.ndarray | None) -> DampingReference:
    """The reference airframe of a model (module docstring).

    Parameters
    ----------
    K_r, M_model : numpy.ndarray
        (n_r, n_r) reduced stiffness and the model's reduced mass (with ``interface_mass``).
    hub_reduced : numpy.ndarray
        (n_r, 6) reduced-coordinate load vectors of the six hub DOFs (``T^T`` columns): the
        hub mass enters the reduced mass as ``hub_reduced @ M @ hub_reduced.T``.
    interface_mass, reference_mass : numpy.ndarray
        (6, 6) the mass the model's hub node carries and the full rotor's rigid-body mass.
    model_basis : modal.ModalBasis
        The model's own basis (reused when the two masses are equal).
    rigid_r : numpy.ndarray
        (n_r, 6) rigid-body motions in reduced coordinates.
    n_elastic, f_cut_hz, residual_loads
        As for :func:`.modal.build_basis` (the model's own settings).
    """
    ref = np.asarray(reference_mass, dtype=float)
    if np.array_equal(ref, np.asarray(interface_mass, dtype=float)):
        return DampingReference(ref, M_model, model_basis, True)
    delta = ref - interface_mass
    M_ref = M_model + hub_reduced @ delta @ hub_reduced.T
    M_ref = 0.5 * (M_ref + M_ref.T)
    basis = modal.build_basis(K_r, M_ref, rigid_r, n_elastic=n_elastic, f_cut_hz=f_cut_hz,
                              residual_loads=residual_loads)
    return DampingReference(ref, M_ref, basis, False)
