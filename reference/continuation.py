"""Continuation in the suspension's static compliance: the fixed-trim solve's fallback.

With the controls held (``CoupledOptions(trim="fixed")``) the mean hub loads deflect the soft
suspension statically, the deflected hub (roll, pitch) changes the rotor's mean loads, and at
high advance ratio this static loop approaches divergence: the Jacobian becomes near singular
and a plain Newton / Powell-hybrid solve from the baseline stalls (docs/reference_hb.md,
"Existence at mu = 0.4").  This module follows the solution from ``s = 0`` (no static
deflection, the well-conditioned problem) to ``s = 1`` (the model) by pseudo-arclength
continuation in the scale ``s`` of the static deflection (``CoupledProblem.static_scale``),
which either reaches ``s = 1`` (the solution, connected to the well-conditioned one) or
detects the fold (saddle-node) where the branch turns back before ``s = 1``: then no periodic
steady state connected to the baseline exists and :class:`SteadyStateFoldError` says so.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fmus.rotor.harmonic_balance import ConvergenceError, solve_nonlinear

__all__ = ["ContinuationResult", "SteadyStateFoldError", "continue_static_compliance"]

_S_STEP = 1e-6  # central-difference step of dF/ds [-]
_PAST_FOLD = 2  # steps taken past a fold before reporting it (points on its far side) [-]


class SteadyStateFoldError(ConvergenceError):
    """The solution branch folds before the full static compliance: no steady state.

    Attributes
    ----------
    fold_scale : float
        Static-compliance scale ``s`` of the fold [-] (largest ``s`` of the cubic Hermite
        interpolant between the last two branch points); the model is ``s = 1``.
    branch : np.ndarray
        (n, size + 1) the accepted points ``[x, s]`` of the branch, the last two beyond the
        fold (``s`` falling again) [scaled, -].
    """

    def __init__(self, message: str, residual: np.ndarray, fold_scale: float,
                 branch: np.ndarray) -> None:
        super().__init__(message, residual)
        self.fold_scale = float(fold_scale)
        self.branch = np.asarray(branch, dtype=float)


@dataclass(frozen=True)
class ContinuationResult:
    """Outcome of :func:`continue_static_compliance`.

    Attributes
    ----------
    x : np.ndarray
        Unknowns at ``s = 1`` [scaled].
    steps : int
        Accepted continuation steps [-].
    jacobians : int
        Jacobian evaluations after the ``s = 0`` solve [-].
    path_scale : tuple of float
        ``s`` at the accepted points [-].
    """

    x: np.ndarray
    steps: int
    jacobians: int
    path_scale: tuple[float, ...]


def _newton(fun: Callable, jac: Callable, x: np.ndarray, tol: float, max_iter: int
            ) -> tuple[np.ndarray, np.ndarray, int]:
    """Plain Newton to ``|F| < tol``; returns the iterate, its residual and Jacobian count."""
    r = fun(x)
    n_jac = 0
    for _ in range(max_iter):
        if np.linalg.norm(r) < tol:
            break
        x = x - np.linalg.solve(jac(x), r)
        n_jac += 1
        r = fun(x)
    return x, r, n_jac


def _hermite_max(a: np.ndarray, b: np.ndarray, da: float, db: float) -> float:
    """Largest ``s`` of the cubic Hermite interpolant in arclength between the branch points
    ``a`` and ``b`` (``[x, s]``) with the slopes ``ds/dl`` ``da`` and ``db`` [-]."""
    length = float(np.linalg.norm(b - a))
    u = np.linspace(0.0, 1.0, 401)
    h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
    h01, h11 = -2 * u**3 + 3 * u**2, u**3 - u**2
    return float(np.max(h00 * a[-1] + h10 * length * da + h01 * b[-1] + h11 * length * db))


def continue_static_compliance(problem, x0: np.ndarray, tol: float, h0: float = 0.1,
                               h_max: float = 0.3, h_min: float = 1e-4,
                               max_steps: int = 80) -> ContinuationResult:
    """Follow the fixed-trim solution from no static deflection (``s = 0``) to ``s = 1``.

    Parameters
    ----------
    problem : CoupledProblem
        With a fixed trim; its ``static_scale`` is restored to 1 on return.
    x0 : np.ndarray
        Start of the ``s = 0`` solve [scaled].
    tol : float
        Required residual norm at ``s = 1`` [-] (the path itself to ``10 tol``).
    h0, h_max, h_min : float
        First, largest and smallest arclength step in ``(x, s)`` [-].
    max_steps : int
        Limit on continuation steps [-].

    Raises
    ------
    SteadyStateFoldError
        ``s`` turns back below 1 (a fold): no steady state connected to ``s = 0``.
    ConvergenceError
        The ``s = 0`` solve, a corrector below ``h_min`` or the final solve failed.
    """
    if problem.fixed_trim is None:
        raise ValueError("continue_static_compliance needs a fixed-trim problem "
                         "(CoupledOptions(trim='fixed'))")
    n_jac = 0

    def fun(x, s):
        problem.static_scale = s
        return problem.residual(x)

    def jac(x, s):
        problem.static_scale = s
        return problem.jacobian(x)

    def d_ds(x, s):
        return (fun(x, s + _S_STEP) - fun(x, s - _S_STEP)) / (2.0 * _S_STEP)

    try:
        x, r = solve_nonlinear(lambda v: fun(v, 0.0), lambda v: jac(v, 0.0),
                               np.asarray(x0, dtype=float), 200)
        if not np.linalg.norm(r) < tol:
            raise ConvergenceError("static-compliance continuation: the start (no static "
                                   "deflection) did not converge", r)
        X = np.concatenate([x, [0.0]])
        t = np.zeros(X.size)
        t[-1] = 1.0
        h = h0
        path = [X.copy()]
        s_max = 0.0
        s_fold, fold_step = None, 0
        for step in range(max_steps):
            j = jac(X[:-1], X[-1])
            n_jac += 1
            border = np.vstack([np.hstack([j, d_ds(X[:-1], X[-1])[:, None]]), t[None, :]])
            rhs = np.zeros(X.size)
            rhs[-1] = 1.0
            t_new = np.linalg.solve(border, rhs)
            t_prev, t = t, t_new / np.linalg.norm(t_new)
            if t[-1] <= 0.0 and step > 0 and s_fold is None:
                s_fold = max(s_max, _hermite_max(path[-2], path[-1], t_prev[-1], t[-1]))
                fold_step = step
            if s_fold is not None and step - fold_step >= _PAST_FOLD:
                raise SteadyStateFoldError(
                    f"the fixed-trim solution branch folds at static-compliance scale "
                    f"s = {s_fold:.4f} < 1 (saddle-node): no periodic steady state connected "
                    f"to the undeflected solution exists", fun(X[:-1], 1.0), s_fold,
                    np.array(path))
            while True:
                Xp = X + h * t
                a = np.vstack([np.hstack([j, d_ds(Xp[:-1], Xp[-1])[:, None]]), t[None, :]])
                Y = Xp.copy()
                ok = False
                for _ in range(8):
                    ry = np.concatenate([fun(Y[:-1], Y[-1]), [t @ (Y - Xp)]])
                    if np.linalg.norm(ry) < 10.0 * tol:
                        ok = True
                        break
                    Y = Y - np.linalg.solve(a, ry)
                if ok:
                    break
                h *= 0.5
                if h < h_min:
                    raise ConvergenceError("static-compliance continuation: the corrector "
                                           f"failed below step {h_min:g} at s = {X[-1]:.4f}",
                                           fun(X[:-1], X[-1]))
            X_old, X = X, Y
            path.append(X.copy())
            s_max = max(s_max, float(X[-1]))
            if X[-1] >= 1.0:
                frac = (1.0 - X_old[-1]) / (X[-1] - X_old[-1])
                xs = X_old[:-1] + frac * (X[:-1] - X_old[:-1])
                xs, r, k = _newton(lambda v: fun(v, 1.0), lambda v: jac(v, 1.0), xs, tol, 20)
                n_jac += k
                if not np.linalg.norm(r) < tol:
                    raise ConvergenceError("static-compliance continuation: the final solve "
                                           "at s = 1 did not converge", r)
                return ContinuationResult(xs, step + 1, n_jac,
                                          tuple(float(p[-1]) for p in path))
            h = min(2.0 * h, h_max)
        raise ConvergenceError(f"static-compliance continuation: s = {X[-1]:.4f} after "
                               f"{max_steps} steps", fun(X[:-1], 1.0))
    finally:
        problem.static_scale = 1.0
