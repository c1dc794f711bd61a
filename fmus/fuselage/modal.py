"""Free-free modal analysis of the constrained airframe and the modal basis of the reduced model.

The eigenproblem ``K_r phi = omega^2 M_r phi`` of the constraint-reduced system (rigid platform
links eliminated, about 940 DOF) is solved by sparse shift-invert Lanczos (``eigsh`` with a
shift just below zero): about 0.1 s for 48 modes here, 0.16 s for the default 12 x Nb/rev set
(103 modes, two passes), faster than dense ``eigh`` and much more accurate on the rigid-body
modes (1e-5 Hz against dense LAPACK's 3e-3 Hz).

The basis of the reduced model is

* six rigid-body modes, built geometrically (translations along and small rotations about the
  body axes through the CG) and mass-orthonormalised, so that the suspension acts on exactly
  these coordinates;
* ``n`` elastic modes (mass-normalised eigenvectors);
* optional residual-flexibility (static-correction) vectors: the part of the static response to
  the model's input load patterns that the truncated modes would lose, computed with inertia
  relief and mass-orthonormalised within their own span (their Ritz frequencies diagonalise the
  stiffness in that span, so the whole basis stays mass- and stiffness-orthogonal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

#: spectral shift of the shift-invert eigen-solution [rad^2/s^2]
SHIFT = 10.0


class ModalError(ValueError):
    """Invalid modal-analysis request (the message names the parameter and its valid range)."""


@dataclass(frozen=True)
class ModalBasis:
    """Mass-orthonormal modal basis of the reduced system.

    Attributes
    ----------
    shapes : numpy.ndarray
        (n_r, n_modes) mode shapes in reduced coordinates, ``shapes.T M_r shapes = I``.
    omega : numpy.ndarray
        (n_modes,) circular frequencies [rad/s]; zero for the six rigid-body modes.
    kind : tuple[str, ...]
        ``"rigid"``, ``"elastic"`` or ``"residual"`` per column.
    raw_frequencies_hz : numpy.ndarray
        Lowest eigenfrequencies of the free-free eigenproblem as solved [Hz] (rigid ones as
        computed, i.e. numerically near zero).
    """

    shapes: np.ndarray
    omega: np.ndarray
    kind: tuple[str, ...]
    raw_frequencies_hz: np.ndarray

    @property
    def n_rigid(self) -> int:
        """Number of rigid-body modes (6)."""
        return self.kind.count("rigid")

    @property
    def n_elastic(self) -> int:
        """Number of elastic eigenmodes kept."""
        return self.kind.count("elastic")

    @property
    def n_residual(self) -> int:
        """Number of residual-flexibility vectors."""
        return self.kind.count("residual")


def solve_free_free(
    K_r: np.ndarray, M_r: np.ndarray, f_max_hz: float | None = None, n_max: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Lowest eigenpairs of ``K_r phi = omega^2 M_r phi`` (shift-invert Lanczos).

    Parameters
    ----------
    K_r, M_r : numpy.ndarray
        (n, n) reduced stiffness [N/m ...] and mass [kg ...]; ``M_r`` positive definite.
    f_max_hz : float or None
        Return every mode up to this frequency [Hz].
    n_max : int or None
        Or return the ``n_max`` lowest modes.

    Returns
    -------
    omega2 : numpy.ndarray
        Eigenvalues ``omega^2`` [rad^2/s^2], ascending (rigid ones near zero, possibly
        slightly negative from round-off).
    phi : numpy.ndarray
        (n, k) mass-normalised eigenvectors.
    """
    n = K_r.shape[0]
    if n_max is not None and not 1 <= n_max <= n:
        raise ModalError(f"number of modes = {n_max} is outside the valid range 1..{n}")
    if n_max is None and (f_max_hz is None or not f_max_hz > 0.0):
        raise ModalError(f"f_max_hz = {f_max_hz} is outside the valid range (0, inf)")
    Ks, Ms = sp.csc_matrix(K_r), sp.csc_matrix(M_r)
    # shift below zero: (K - sigma M) is then positive definite and the rigid modes come out
    # accurately (|f| ~ 1e-5 Hz), unlike the dense solvers' 1e-3 Hz round-off floor
    lu = spla.splu((Ks + SHIFT * Ms).tocsc())
    op = spla.LinearOperator(Ks.shape, matvec=lu.solve, dtype=float)
    k = n_max if n_max is not None else min(n - 2, 48)
    while True:
        if k >= n - 1:  # eigsh needs k < n: fall back to the dense solver
            w2, phi = sla.eigh(K_r, M_r)
            w2, phi = w2[:k], phi[:, :k]
            break
        # fixed start vector: eigsh's default is random, which makes two builds differ by
        # round-off (1e-5 rad/s); a seeded one makes every build of the model reproducible
        v0 = np.random.default_rng(20261213).standard_normal(n)
        w2, phi = spla.eigsh(Ks, k=k, M=Ms, sigma=-SHIFT, which="LM", OPinv=op, v0=v0)
        order = np.argsort(w2)
        w2, phi = w2[order], phi[:, order]
        if n_max is not None or w2[-1] > (2.0 * np.pi * f_max_hz) ** 2:
            break
        # not enough: extrapolate the mode count to f_max (about proportional to frequency
        # here), 15 % margin; one more pass instead of doubling k (eigsh's cost grows ~ k^2)
        f_last = np.sqrt(max(w2[-1], 0.0)) / (2.0 * np.pi)
        k_est = int(np.ceil(1.15 * k * f_max_hz / f_last)) if f_last > 0.0 else 2 * k
        k = min(n - 1, max(k + 16, k_est))
    if n_max is None:
        keep = w2 <= (2.0 * np.pi * f_max_hz) ** 2
        w2, phi = w2[keep], phi[:, keep]
    # mass-normalise (eigsh returns M-orthonormal vectors already; this guards round-off)
    phi = phi / np.sqrt(np.einsum("ij,ij->j", phi, M_r @ phi))
    return w2, phi


def reduced_rigid_modes(T: sp.spmatrix, rigid_full: np.ndarray) -> np.ndarray:
    """Reduced-coordinate vectors ``u_r`` with ``T u_r = rigid_full`` (exact for rigid motion).

    Parameters
    ----------
    T : scipy.sparse matrix
        (n_full, n_r) constraint transformation.
    rigid_full : numpy.ndarray
        (n_full, 6) rigid-body motions of all DOFs.
    """
    TtT = (T.T @ T).tocsc()
    u_r = spla.splu(TtT).solve(np.asarray(T.T @ rigid_full))
    resid = np.abs(T @ u_r - rigid_full).max()
    if resid > 1e-9 * max(1.0, np.abs(rigid_full).max()):
        raise ModalError(f"rigid-body motion is not compatible with the constraints ({resid:g})")
    return u_r


def mass_orthonormalise(V: np.ndarray, M: np.ndarray, tol: float = 1e-10) -> np.ndarray:
    """Mass-orthonormal basis of span(V) (columns dropped when numerically dependent)."""
    G = V.T @ M @ V
    G = 0.5 * (G + G.T)
    lam, Q = np.linalg.eigh(G)
    keep = lam > tol * lam.max()
    return V @ (Q[:, keep] / np.sqrt(lam[keep]))


def inertia_relieved(F: np.ndarray, M: np.ndarray, rigid: np.ndarray) -> np.ndarray:
    """Self-equilibrated part of loads ``F`` (rigid-body inertia relief).

    ``F - M R R^T F`` with ``R`` the mass-orthonormal rigid-body modes: the loads minus the
    d'Alembert loads of the rigid-body acceleration they cause.
    """
    return F - M @ (rigid @ (rigid.T @ F))


def residual_vectors(
    K: np.ndarray,
    M: np.ndarray,
    rigid: np.ndarray,
    elastic: np.ndarray,
    omega2: np.ndarray,
    loads: np.ndarray,
) -> np.ndarray:
    """Residual-flexibility vectors of ``loads`` for the truncated modes.

    Static response with inertia relief ``u = K^+ (P F)`` (the elastic part, mass-orthogonal to
    the rigid modes), minus the part the kept modes carry, ``phi Lambda^-1 phi^T F``.

    Parameters
    ----------
    K, M : numpy.ndarray
        (n, n) reduced stiffness and mass.
    rigid : numpy.ndarray
        (n, 6) mass-orthonormal rigid modes.
    elastic : numpy.ndarray
        (n, k) mass-normalised kept elastic modes, eigenvalues ``omega2`` (k,).
    loads : numpy.ndarray
        (n, m) load patterns.

    Returns
    -------
    numpy.ndarray
        (n, m) residual vectors (mass- and stiffness-orthogonal to rigid and kept modes).
    """
    Fe = inertia_relieved(loads, M, rigid)
    MR = M @ rigid
    # K + M R R^T M is non-singular and equals K on the elastic subspace
    Ks = K + MR @ MR.T
    u = sla.solve(Ks, Fe, assume_a="pos")
    u -= rigid @ (MR.T @ u)
    u -= elastic @ ((elastic.T @ Fe) / omega2[:, None])
    return u


def build_basis(
    K_r: np.ndarray,
    M_r: np.ndarray,
    rigid_r: np.ndarray,
    *,
    n_elastic: int | None,
    f_cut_hz: float,
    residual_loads: np.ndarray | None,
) -> ModalBasis:
    """Modal basis: six rigid, ``n_elastic`` elastic modes, optional residual vectors.

    Parameters
    ----------
    K_r, M_r : numpy.ndarray
        (n, n) reduced stiffness and mass.
    rigid_r : numpy.ndarray
        (n, 6) rigid-body motions in reduced coordinates (any normalisation).
    n_elastic : int or None
        Elastic modes kept; ``None``: every mode up to ``f_cut_hz``.
    f_cut_hz : float
        Cut-off of the default mode count [Hz].
    residual_loads : numpy.ndarray or None
        (n, m) load patterns for the static correction; ``None`` for none.

    Raises
    ------
    ModalError
        ``n_elastic`` outside ``0 .. n - 6``, or a model whose free-free analysis does not give
        exactly six rigid-body modes.
    """
    n = K_r.shape[0]
    if n_elastic is not None and not 0 <= n_elastic <= n - 6:
        raise ModalError(
            f"n_elastic_modes = {n_elastic} is outside the valid range 0..{n - 6} "
            f"(the reduced model has {n} DOF, six of them rigid-body)"
        )
    if n_elastic is None:
        w2, phi = solve_free_free(K_r, M_r, f_max_hz=f_cut_hz)
        n_elastic = w2.size - 6
    else:
        w2, phi = solve_free_free(K_r, M_r, n_max=min(n, 6 + n_elastic + 1))
    raw_hz = np.sqrt(np.abs(w2)) / (2.0 * np.pi) * np.sign(w2)
    n_rigid_found = int(np.count_nonzero(np.abs(raw_hz) < 1e-3))
    if n_rigid_found != 6:
        raise ModalError(f"the free-free airframe has {n_rigid_found} modes below 1e-3 Hz; "
                         "the valid number is 6 (a mechanism or a grounded model?)")
    rigid = mass_orthonormalise(rigid_r, M_r)
    elastic = phi[:, 6 : 6 + n_elastic]
    # remove round-off rigid content from the elastic vectors
    elastic = elastic - rigid @ (rigid.T @ (M_r @ elastic))
    om2 = w2[6 : 6 + n_elastic]
    shapes = [rigid, elastic]
    omega = [np.zeros(6), np.sqrt(om2)]
    kind = ["rigid"] * 6 + ["elastic"] * n_elastic
    if residual_loads is not None and residual_loads.shape[1] > 0:
        res = residual_vectors(K_r, M_r, rigid, elastic, om2, residual_loads)
        kept = np.hstack([rigid, elastic])
        for _ in range(2):  # re-orthogonalise against the kept modes (round-off of the solves)
            res -= kept @ (kept.T @ (M_r @ res))
        res = mass_orthonormalise(res, M_r, tol=1e-12)
        if res.shape[1]:
            kr = res.T @ K_r @ res
            lam, Q = np.linalg.eigh(0.5 * (kr + kr.T))
            shapes.append(res @ Q)
            omega.append(np.sqrt(np.maximum(lam, 0.0)))
            kind += ["residual"] * res.shape[1]
    return ModalBasis(
        shapes=np.hstack(shapes),
        omega=np.concatenate(omega),
        kind=tuple(kind),
        raw_frequencies_hz=raw_hz,
    )
