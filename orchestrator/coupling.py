"""Convergence accelerators for the interface fixed point of one communication step.

Each communication step of the iterative scheme solves ``u = H(u)`` where ``u`` is the vector
of all connected inputs, held over the step, and ``H(u)`` the inputs implied by the outputs at
the end of the step after stepping every FMU from the same saved state with ``u``.  Residual
``r = H(u) - u``.  All quantities are dimensionless after division by a per-channel ``scale``
(the running magnitude of each channel), so channels of different units weigh alike.

- :class:`Aitken`: fixed-point iteration with Aitken's dynamic relaxation
  (Irons and Tuck; Kuettler and Wall 2008).
- :class:`IqnIls`: interface quasi-Newton with an inverse Jacobian from a least-squares model
  (Degroote, Bathe and Vierendeels 2009), optionally reusing the secant pairs of the last few
  communication steps.
- The master's hot path (:func:`start_step_rows`, :func:`gather_rows`,
  :func:`interface_defect`, :func:`newton_update`, :func:`push_history`): compiled loops over
  the rows of the input vector (numba, cached on disk; plain Python without numba), one call
  per task instead of a dozen numpy calls on vectors of a few dozen entries (each numpy call
  costs 0.5-2 us there, a kernel call 0.3-0.8 us).
- :class:`InterfaceNewton`: Newton's method on the interface with a fixed Jacobian of the
  fixed-point map, estimated once by finite differences through get/set state (the master's
  loop-gain Jacobian; interface-Jacobian-based co-simulation, Sicklinger et al. 2014).  For an
  interface that is close to linear over the run, such as an acceleration-force loop whose
  feed-through is an apparent mass, one correction per step converges it.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

try:
    from numba import njit
except ImportError:  # pragma: no cover - numba missing: the same loops in Python
    def njit(*args, **kwargs):
        """Stand-in for ``numba.njit``: the undecorated function."""
        return args[0] if args and callable(args[0]) else (lambda function: function)


class Aitken:
    """Aitken-relaxed fixed-point iteration.

    Parameters
    ----------
    omega0
        Relaxation of the first iteration of every step [-], in (0, 1].
    """

    name = "aitken"

    def __init__(self, omega0: float = 0.5) -> None:
        if not 0.0 < omega0 <= 1.0:
            raise ValueError(f"omega0 = {omega0} is outside the valid range (0, 1]")
        self.omega0 = omega0
        self._omega = omega0
        self._r_prev: np.ndarray | None = None

    def start_step(self) -> None:
        """Forget the previous step's iterates (the relaxation restarts at ``omega0``)."""
        self._omega = self.omega0
        self._r_prev = None

    def next(self, u: np.ndarray, h: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """Next iterate from the current one ``u`` and its image ``h = H(u)`` (same units)."""
        r = (h - u) / scale
        if self._r_prev is not None:
            dr = r - self._r_prev
            denom = float(dr @ dr)
            if denom > 0.0:
                self._omega = -self._omega * float(self._r_prev @ dr) / denom
        self._r_prev = r
        return u + self._omega * r * scale


class IqnIls:
    """Interface quasi-Newton, inverse Jacobian by least squares (IQN-ILS).

    Parameters
    ----------
    omega0
        Relaxation of the first iteration when no secant information exists [-], in (0, 1].
    reuse
        Number of previous communication steps whose secant pairs are kept (0: none).
    """

    name = "iqn-ils"

    def __init__(self, omega0: float = 0.5, reuse: int = 4) -> None:
        if not 0.0 < omega0 <= 1.0:
            raise ValueError(f"omega0 = {omega0} is outside the valid range (0, 1]")
        if reuse < 0:
            raise ValueError(f"reuse = {reuse} is outside the valid range 0..")
        self.omega0 = omega0
        self.reuse = reuse
        self._old: list[tuple[np.ndarray, np.ndarray]] = []  # (V, W) of previous steps
        self._v: list[np.ndarray] = []
        self._w: list[np.ndarray] = []
        self._r_prev: np.ndarray | None = None
        self._h_prev: np.ndarray | None = None

    def start_step(self) -> None:
        """Archive this step's secant pairs (for reuse) and start a new step."""
        if self.reuse and self._v:
            self._old.append((np.column_stack(self._v), np.column_stack(self._w)))
            del self._old[: max(0, len(self._old) - self.reuse)]
        self._v, self._w = [], []
        self._r_prev = self._h_prev = None

    def next(self, u: np.ndarray, h: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """Next iterate from the current one ``u`` and its image ``h = H(u)`` (same units)."""
        r = (h - u) / scale
        hs = h / scale
        if self._r_prev is not None:
            self._v.insert(0, r - self._r_prev)
            self._w.insert(0, hs - self._h_prev)
        self._r_prev, self._h_prev = r, hs
        blocks_v = [np.column_stack(self._v)] if self._v else []
        blocks_w = [np.column_stack(self._w)] if self._w else []
        for v_old, w_old in reversed(self._old):
            blocks_v.append(v_old)
            blocks_w.append(w_old)
        if not blocks_v:
            return u + self.omega0 * r * scale
        v = np.hstack(blocks_v)
        w = np.hstack(blocks_w)
        if v.shape[1] > v.shape[0]:  # keep the newest columns: at most one per unknown
            v, w = v[:, : v.shape[0]], w[:, : v.shape[0]]
        coef, *_ = np.linalg.lstsq(v, -r, rcond=1e-12)
        return (hs + w @ coef) * scale


class InterfaceNewton:
    """Newton's method on the interface fixed point with a fixed Jacobian.

    With ``J = dH/du`` (the Jacobian of the fixed-point map over the unknowns, in their units),
    every iteration solves ``(I - J) du = H(u) - u``.  ``J`` is set once per run by
    :meth:`set_jacobian`; the inverse of ``I - J`` is reused for every step.  Exact in one
    iteration for a linear interface; the contraction per iteration is the relative error of
    ``J``.
    """

    name = "newton"

    def __init__(self) -> None:
        self._inverse: np.ndarray | None = None
        self.size = 0

    def set_jacobian(self, jacobian: np.ndarray) -> None:
        """Invert ``I - J`` for the run (``J``: square, over the unknowns).

        Raises
        ------
        ValueError
            When ``I - J`` is singular or ``J`` not finite: the interface has no unique
            solution at the linearisation point.
        """
        jac = np.asarray(jacobian, dtype=float)
        if jac.ndim != 2 or jac.shape[0] != jac.shape[1]:
            raise ValueError(f"jacobian shape {jac.shape} is not square")
        if not np.all(np.isfinite(jac)):
            raise ValueError("jacobian has non-finite entries")
        self.size = len(jac)
        if self.size == 0:
            self._inverse = None
            return
        matrix = np.eye(self.size) - jac
        if np.linalg.cond(matrix) > 1e12:
            raise ValueError("I - J is singular (condition number > 1e12): the interface has "
                             "no unique solution; use the aitken or iqn-ils accelerator")
        # the explicit inverse (one small matrix-vector product per iteration, a few us;
        # an LU solve through scipy costs about 10 us of call overhead at this size)
        self._inverse = sla.inv(matrix)

    def start_step(self) -> None:
        """Nothing to forget: the Jacobian is kept for the run."""

    def next(self, u: np.ndarray, h: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """Newton update of ``u`` from its image ``h = H(u)`` (``scale`` is not needed)."""
        if self._inverse is None:
            if self.size == 0:
                return h
            raise RuntimeError("InterfaceNewton.set_jacobian was not called")
        return u + self._inverse @ (h - u)

    @property
    def inverse(self) -> np.ndarray | None:
        """``(I - J)^-1`` of the run (None before :meth:`set_jacobian` or without unknowns)."""
        return self._inverse


def make_accelerator(name: str, omega0: float = 0.5,
                     reuse: int = 4) -> Aitken | IqnIls | InterfaceNewton:
    """Accelerator by name: ``"aitken"``, ``"iqn-ils"`` or ``"newton"``."""
    if name == "aitken":
        return Aitken(omega0)
    if name == "iqn-ils":
        return IqnIls(omega0, reuse)
    if name == "newton":
        return InterfaceNewton()
    raise ValueError(f"accelerator = {name!r} is not one of 'aitken', 'iqn-ils', 'newton'")


# ------------------------------------------------------------------ hot-path kernels
# Rows are indices into the master's input vector ``u``; ``src``, ``factor``, ``offset`` are the
# master's per-row connection arrays (the input of row k is ``y[src[k]] * factor[k] +
# offset[k]``); ``start`` holds the inputs implied at the step start (midpoint hold).


@njit(cache=True)
def _implied_input(y: np.ndarray, src: np.ndarray, factor: np.ndarray, offset: np.ndarray,
                   start: np.ndarray, midpoint: bool, k: int) -> float:
    """The input of row ``k`` implied by the outputs ``y`` (midpoint hold: its mean with the
    step-start value ``start[k]``)."""
    value = y[src[k]] * factor[k] + offset[k]
    if midpoint:
        value = 0.5 * (value + start[k])
    return value


@njit(cache=True)
def gather_rows(y: np.ndarray, src: np.ndarray, factor: np.ndarray, offset: np.ndarray,
                rows: np.ndarray, start: np.ndarray, midpoint: bool, u: np.ndarray) -> None:
    """``u[k] = y[src[k]] * factor[k] + offset[k]`` for every ``k`` in ``rows`` (midpoint
    hold: the mean of that and ``start[k]``)."""
    for j in range(rows.shape[0]):
        k = rows[j]
        u[k] = _implied_input(y, src, factor, offset, start, midpoint, k)


@njit(cache=True)
def start_step_rows(y: np.ndarray, src: np.ndarray, factor: np.ndarray, offset: np.ndarray,
                    u: np.ndarray, start: np.ndarray, rows: np.ndarray, history: np.ndarray,
                    samples: int, weights: np.ndarray) -> None:
    """Step start of the iterative scheme: every input the value implied by the outputs ``y``
    (copied to ``start``), then the unknown ``rows`` their predictor, the polynomial through
    their last ``samples`` converged values (``history``, newest first) with
    ``weights[samples - 1]`` (none when ``samples`` is 0)."""
    for k in range(src.shape[0]):
        value = y[src[k]] * factor[k] + offset[k]
        u[k] = value
        start[k] = value
    if samples > 0:
        w = weights[samples - 1]
        for i in range(rows.shape[0]):
            value = 0.0
            for j in range(samples):
                value += w[j] * history[j, i]
            u[rows[i]] = value


@njit(cache=True)
def interface_defect(y: np.ndarray, src: np.ndarray, factor: np.ndarray, offset: np.ndarray,
                     start: np.ndarray, midpoint: bool, u: np.ndarray, rows: np.ndarray,
                     scale: np.ndarray, rtol: float, atol: float, residual: np.ndarray,
                     implied: np.ndarray) -> tuple[bool, float]:
    """Residual ``H(u) - u`` over the unknown ``rows`` (into ``residual``; ``H(u)`` into
    ``implied``), with the running magnitudes ``scale`` of the implied values updated first.

    Returns
    -------
    converged : bool
        Every ``|H(u) - u| <= rtol * scale + atol`` (False if any is NaN).
    worst : float
        ``max |H(u) - u| / scale`` (a zero scale counts as 1; NaN if any residual is) [-].
    """
    converged = True
    worst = 0.0
    invalid = False
    for i in range(rows.shape[0]):
        k = rows[i]
        value = _implied_input(y, src, factor, offset, start, midpoint, k)
        implied[i] = value
        magnitude = abs(value)
        if magnitude > scale[i]:
            scale[i] = magnitude
        d = value - u[k]
        residual[i] = d
        ad = abs(d)
        if not ad <= rtol * scale[i] + atol:
            converged = False
        ratio = ad / (scale[i] if scale[i] > 0.0 else 1.0)
        if ratio > worst:
            worst = ratio
        elif ratio != ratio:
            invalid = True
    if invalid:
        worst = np.nan
    return converged, worst


@njit(cache=True)
def newton_update(inverse: np.ndarray, residual: np.ndarray, u: np.ndarray,
                  rows: np.ndarray) -> None:
    """``u[rows] += inverse @ residual`` (the Newton step of :class:`InterfaceNewton`)."""
    n = rows.shape[0]
    for i in range(n):
        value = 0.0
        for j in range(n):
            value += inverse[i, j] * residual[j]
        u[rows[i]] += value


@njit(cache=True)
def push_history(history: np.ndarray, u: np.ndarray, rows: np.ndarray) -> None:
    """Shift the predictor's history one step older and store ``u[rows]`` as the newest."""
    for j in range(history.shape[0] - 1, 0, -1):
        for i in range(rows.shape[0]):
            history[j, i] = history[j - 1, i]
    for i in range(rows.shape[0]):
        history[0, i] = u[rows[i]]
