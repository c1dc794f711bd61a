"""Modal basis: orthogonality, rigid-body modes, static correction against a direct solve."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from fmus.fuselage import FuselageOptions, build_reference_fuselage
from fmus.fuselage.modal import ModalError, build_basis, solve_free_free


@pytest.fixture(scope="module")
def fus():
    return build_reference_fuselage()


def test_basis_is_mass_and_stiffness_orthogonal(fus):
    P = fus.basis.shapes
    K, M = fus.system.K_r, fus.system.M_r
    np.testing.assert_allclose(P.T @ (M @ P), np.eye(P.shape[1]), atol=1e-8)
    kk = P.T @ (K @ P)
    scale = np.abs(kk).max()
    np.testing.assert_allclose(kk, np.diag(fus.basis.omega**2), atol=1e-8 * scale)


def test_rigid_modes_are_stress_free(fus):
    R = fus.basis.shapes[:, :6]
    K = fus.system.K_r
    E = fus.basis.shapes[:, 6]
    # strain energy of a rigid mode is round-off compared with the first elastic mode's
    assert np.abs(R.T @ (K @ R)).max() < 1e-8 * (E @ (K @ E))


def _static_321(fus, f_r):
    """Independent static solution with inertia relief: clamp the cg node (a statically
    determinate support of the free body), solve, and remove the rigid-body part."""
    K, M = fus.system.K_r.tocsc(), fus.system.M_r
    R = fus.basis.shapes[:, :6]
    fe = f_r - M @ (R @ (R.T @ f_r))
    fixed = [fus.system.reduced_dof(fus.stations["cg"], c) for c in range(6)]
    free = np.setdiff1d(np.arange(K.shape[0]), fixed)
    u = np.zeros_like(fe)
    u[free] = spla.spsolve(K[free][:, free], fe[free])
    return u - R @ (R.T @ (M @ u))


def test_static_correction_reproduces_full_static_response(fus):
    """With the residual vectors the reduced model's elastic static response to every input
    load pattern equals the full model's (inertia relief); without them it does not."""
    T = fus.system.T
    P = fus.basis.shapes
    el = [k != "rigid" for k in fus.basis.kind]
    Pe, w2 = P[:, el], fus.basis.omega[el] ** 2
    trunc = [k == "elastic" for k in fus.basis.kind]
    Pt, wt2 = P[:, trunc], fus.basis.omega[trunc] ** 2
    for j in range(fus.load_patterns.shape[1]):
        f_r = np.asarray(T.T @ fus.load_patterns[:, j])
        u_ref = _static_321(fus, f_r)
        u_red = Pe @ ((Pe.T @ f_r) / w2)
        assert np.abs(u_red - u_ref).max() < 1e-6 * np.abs(u_ref).max()
        if j >= 6:  # actuator pairs load the roof locally: truncated modes miss much of it
            u_mode = Pt @ ((Pt.T @ f_r) / wt2)
            assert np.abs(u_mode - u_ref).max() > 0.1 * np.abs(u_ref).max()


def test_mode_count_beyond_model_is_refused(fus):
    K, M = fus.system.K_r.toarray(), fus.system.M_r.toarray()
    n = K.shape[0]
    with pytest.raises(ModalError, match="n_elastic_modes"):
        build_basis(K, M, fus.basis.shapes[:, :6], n_elastic=n, f_cut_hz=100.0,
                    residual_loads=None)
    with pytest.raises(ModalError, match="number of modes"):
        solve_free_free(K, M, n_max=0)
    with pytest.raises(ModalError, match="f_max_hz"):
        solve_free_free(K, M, f_max_hz=-1.0)


def test_explicit_mode_count(fus):
    f = build_reference_fuselage(FuselageOptions(n_elastic_modes=8, static_correction=False))
    assert f.basis.n_elastic == 8 and f.basis.n_residual == 0
    np.testing.assert_allclose(f.frequencies_hz[6:], fus.frequencies_hz[6:14], rtol=1e-7)
    assert f.state_space.n_states == 2 * (6 + 8) + 6


def test_default_cutoff_keeps_every_mode_up_to_12_nb_rev(fus):
    """The default basis keeps exactly the free-free modes up to DEFAULT_CUTOFF_NBREV x Nb/rev
    (an independent count with a fixed number of modes: the next one lies above the cut-off),
    whatever pass count the cut-off search needed."""
    from fmus.fuselage.model import DEFAULT_CUTOFF_NBREV

    assert DEFAULT_CUTOFF_NBREV == 12.0
    f_cut = DEFAULT_CUTOFF_NBREV * fus.options.nb_rev_hz
    n_el = fus.basis.n_elastic
    K, M = fus.system.K_r.toarray(), fus.system.M_r.toarray()
    w2, _ = solve_free_free(K, M, n_max=6 + n_el + 1)
    f = np.sqrt(np.abs(w2[6:])) / (2.0 * np.pi)
    assert f[n_el - 1] <= f_cut < f[n_el]
    np.testing.assert_allclose(fus.frequencies_hz[6:], f[:n_el], rtol=1e-8)
    assert fus.state_space.n_states == 2 * (6 + n_el + fus.basis.n_residual) + 6
