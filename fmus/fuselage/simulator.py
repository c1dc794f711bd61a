"""Time stepping of a :class:`.StateSpaceModel` by exact discretisation (matrix exponential).

With the input held over a step (zero-order hold), ``x_{k+1} = Ad x_k + Bd u_k + ed`` exactly,
where ``[[Ad, Bd, ed], [0, I, 0], [0, 0, 1]] = expm([[A, B, e], [0, 0, 0], [0, 0, 0]] dt)``.
With first-order hold (input linear from ``u_k`` to ``u_{k+1}`` over the step) a second input
matrix ``B1`` multiplies ``u_{k+1} - u_k``.  The state update and the outputs at the end of the
step are one dense matrix-vector product on preallocated arrays::

    [x_{k+1}; y_{k+1}] = W [x_k; u; 1]          (zero-order hold)
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .state_space import StateSpaceModel


class SimulatorError(ValueError):
    """Bad step size, input or state given to the simulator."""


class FuselageSimulator:
    """Exact-discretisation stepper of a continuous state-space model.

    Parameters
    ----------
    ss : StateSpaceModel
        The model (with its constant terms ``e`` and ``y_offset``).
    dt : float
        Step [s], > 0.
    hold : str
        ``"zoh"`` (default, input constant over a step) or ``"foh"`` (input linear over the
        step; :meth:`step` then needs ``u_end``).
    x0 : numpy.ndarray or None
        Initial state; default ``ss.x0`` (the trim equilibrium: a run starts at rest).

    Examples
    --------
    >>> from fmus.fuselage import build_reference_fuselage, FuselageSimulator
    >>> fus = build_reference_fuselage()                     # doctest: +SKIP
    >>> sim = FuselageSimulator(fus.state_space, dt=1e-3)   # doctest: +SKIP
    >>> y = sim.step(fus.state_space.u_trim)                  # doctest: +SKIP
    """

    def __init__(self, ss: StateSpaceModel, dt: float, hold: str = "zoh",
                 x0: np.ndarray | None = None) -> None:
        if not (np.isfinite(dt) and dt > 0.0):
            raise SimulatorError(f"dt = {dt} s is outside the valid range (0, inf)")
        if hold not in ("zoh", "foh"):
            raise SimulatorError(f"hold = {hold!r} is not one of 'zoh', 'foh'")
        self.ss = ss
        self.dt = float(dt)
        self.hold = hold
        nx, nu, ny = ss.A.shape[0], ss.B.shape[1], ss.C.shape[0]
        self._nx, self._nu, self._ny = nx, nu, ny
        # augmented exponential: inputs u (and their rate for FOH) and the constant 1
        n = nx + 2 * nu + 1
        G = np.zeros((n, n))
        G[:nx, :nx] = ss.A
        G[:nx, nx:nx + nu] = ss.B
        G[:nx, nx + 2 * nu] = ss.e
        G[nx:nx + nu, nx + nu:nx + 2 * nu] = np.eye(nu) / self.dt  # u' = (u_end - u) / dt
        E = sla.expm(G * self.dt)
        Ad = E[:nx, :nx]
        B0 = E[:nx, nx:nx + nu]
        B1 = E[:nx, nx + nu:nx + 2 * nu]
        ed = E[:nx, nx + 2 * nu]
        self.Ad, self.Bd, self.B1, self.ed = Ad, B0, B1, ed
        # one matrix for state update and outputs: z = [x; u; du; 1]
        W = np.zeros((nx + ny, nx + 2 * nu + 1))
        W[:nx, :nx] = Ad
        W[:nx, nx:nx + nu] = B0
        W[:nx, nx + nu:nx + 2 * nu] = B1
        W[:nx, -1] = ed
        W[nx:, :nx] = ss.C @ Ad
        W[nx:, nx:nx + nu] = ss.C @ B0 + ss.D
        W[nx:, nx + nu:nx + 2 * nu] = ss.C @ B1 + ss.D
        W[nx:, -1] = ss.C @ ed + ss.y_offset
        self._W_full = W
        self._W_zoh = np.ascontiguousarray(np.delete(W, np.s_[nx + nu:nx + 2 * nu], axis=1))
        self._z = np.zeros(nx + nu + 1)
        self._z[-1] = 1.0
        self._zf = np.zeros(nx + 2 * nu + 1)
        self._zf[-1] = 1.0
        self._out = np.zeros(nx + ny)
        self._x = self._z[:nx]  # the state (a view)
        self._time = 0.0
        self.set_state(ss.x0 if x0 is None else x0)

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self._time

    @property
    def state(self) -> np.ndarray:
        """Current state (a view; copy it to keep it)."""
        return self._z[: self._nx]

    def outputs(self, u: np.ndarray) -> np.ndarray:
        """Outputs ``C x + D u + y_offset`` at the current state for input ``u``."""
        return self.ss.C @ self._z[: self._nx] + self.ss.D @ u + self.ss.y_offset

    def step(self, u: np.ndarray, u_end: np.ndarray | None = None) -> np.ndarray:
        """Advance one step ``dt`` and return the outputs at the end of it.

        Parameters
        ----------
        u : numpy.ndarray
            (nu,) input at the start of the step (held over it for ``"zoh"``).
        u_end : numpy.ndarray or None
            (nu,) input at the end of the step (``"foh"`` only).

        Returns
        -------
        numpy.ndarray
            (ny,) outputs at the end of the step (a view of an internal buffer: copy it to keep).
        """
        nx, nu = self._nx, self._nu
        if self.hold == "zoh":
            z = self._z
            z[nx:nx + nu] = u
            np.dot(self._W_zoh, z, out=self._out)
        else:
            if u_end is None:
                raise SimulatorError("u_end is required with hold = 'foh'")
            z = self._zf
            z[:nx] = self._z[:nx]
            z[nx:nx + nu] = u
            z[nx + nu:nx + 2 * nu] = np.subtract(u_end, u)
            np.dot(self._W_full, z, out=self._out)
        self._z[:nx] = self._out[:nx]
        self._time += self.dt
        return self._out[nx:]

    def get_state(self) -> dict:
        """A copy of the complete stepping state (state vector and time)."""
        return {"x": self._z[: self._nx].copy(), "time": self._time}

    def set_state(self, state: dict | np.ndarray) -> None:
        """Restore a state from :meth:`get_state` (or set a bare state vector, time kept)."""
        if type(state) is np.ndarray and state.shape == self._x.shape:
            self._x[...] = state  # a bare state vector of the right shape: one copy
            return
        if isinstance(state, dict):
            x = np.asarray(state["x"], dtype=float)
            t = float(state["time"])
        else:
            x = np.asarray(state, dtype=float)
            t = self._time
        if x.shape != (self._nx,):
            raise SimulatorError(f"state has shape {x.shape}; the valid shape is ({self._nx},)")
        self._z[: self._nx] = x
        self._time = t
