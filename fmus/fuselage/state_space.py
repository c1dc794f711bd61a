"""Continuous-time state-space model of the suspended, trimmed airframe (plain numpy).

State ``x = [eta, eta_dot, s]`` (modal coordinates of :mod:`.modal`, mass-normalised, their
rates, and the six dashpot ends of the suspension's Maxwell dampers), inputs the six hub loads
and the four actuator forces::

    x' = A x + B u + e          y = C x + D u + y_offset

``e`` is the constant modal load of the trim balance (gravity, fuselage aerodynamic force and
couples, see :mod:`.trim`), ``y_offset`` makes the kinematic outputs perturbations about the trim
equilibrium.  ``(A, B, C, D)`` alone is the linear model a controller design needs; the constant
terms only matter for the absolute values of a simulation, which :class:`.FuselageSimulator`
handles.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

#: input names (contract order)
INPUTS: tuple[str, ...] = (
    "hub.Fx", "hub.Fy", "hub.Fz", "hub.Mx", "hub.My", "hub.Mz",
    "act.u1", "act.u2", "act.u3", "act.u4",
)
#: hub kinematics outputs (DESIGN section 3 order)
HUB_OUTPUTS: tuple[str, ...] = tuple(
    f"hub.{q}" for q in (
        "x", "y", "z", "rx", "ry", "rz", "vx", "vy", "vz", "wx", "wy", "wz",
        "ax", "ay", "az", "alx", "aly", "alz",
    )
)
#: acceleration stations (contract order)
STATIONS: tuple[str, ...] = (
    "pilot", "midcabin", "rearcabin", "cg",
    "actbase1", "actbase2", "actbase3", "actbase4",
    "acttip1", "acttip2", "acttip3", "acttip4",
)
STATION_OUTPUTS: tuple[str, ...] = tuple(f"{s}.{a}" for s in STATIONS for a in ("ax", "ay", "az"))
ACTUATOR_OUTPUTS: tuple[str, ...] = tuple(f"act.d{i}" for i in range(1, 5)) + tuple(
    f"act.f{i}" for i in range(1, 5)
)
TRANS_OUTPUTS: tuple[str, ...] = tuple(f"trans.{q}" for q in ("Fx", "Fy", "Fz", "Mx", "My", "Mz"))
#: station velocities (after the contract's first 68 outputs, so their value references stay):
#: continuous even when the inputs are held over a step, so the Nb/rev phasor of their samples
#: times j omega is the continuous acceleration phasor, free of the held inputs' staircase
STATION_VELOCITY_OUTPUTS: tuple[str, ...] = tuple(
    f"{s}.v{a}" for s in STATIONS for a in ("x", "y", "z"))
#: station displacements (after the velocities, so every earlier value reference stays):
#: their samples alias a held input's staircase (harmonics near the sampling frequency) far
#: less than the velocities, relative to the Nb/rev content, so ``(Nb Omega)^2 |X|`` of their
#: Nb/rev phasor is the cleanest continuous acceleration amplitude
STATION_DISPLACEMENT_OUTPUTS: tuple[str, ...] = tuple(
    f"{s}.{a}" for s in STATIONS for a in ("x", "y", "z"))
OUTPUTS: tuple[str, ...] = (HUB_OUTPUTS + STATION_OUTPUTS + ACTUATOR_OUTPUTS + TRANS_OUTPUTS
                            + STATION_VELOCITY_OUTPUTS + STATION_DISPLACEMENT_OUTPUTS)


class StateSpaceError(ValueError):
    """Bad name or shape given to a state-space model."""


@dataclass(frozen=True)
class StateSpaceModel:
    """Continuous-time linear model ``x' = A x + B u + e``, ``y = C x + D u + y_offset``.

    Attributes
    ----------
    A, B, C, D : numpy.ndarray
        System matrices (SI units: states are modal coordinates [sqrt(kg) m] and their rates).
    inputs, outputs : tuple[str, ...]
        Names of the columns of B/D and of the rows of C/D (see module constants).
    u_trim : numpy.ndarray
        Trim input (trim-mean hub loads [N, N m], zero actuator forces [N]).
    x0 : numpy.ndarray
        Static equilibrium state with ``u = u_trim``: ``A x0 + B u_trim + e = 0``.
    e : numpy.ndarray
        Constant state-derivative term of the trim balance loads (zero if not given).
    y_offset : numpy.ndarray
        Constant output term (zero if not given).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    u_trim: np.ndarray
    x0: np.ndarray
    e: np.ndarray = field(default=None)  # type: ignore[assignment]
    y_offset: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        nx, nu, ny = self.A.shape[0], self.B.shape[1], self.C.shape[0]
        if self.A.shape != (nx, nx) or self.B.shape[0] != nx or self.C.shape[1] != nx:
            raise StateSpaceError("A, B, C shapes are inconsistent")
        if self.D.shape != (ny, nu) or len(self.inputs) != nu or len(self.outputs) != ny:
            raise StateSpaceError("D, inputs or outputs do not match B and C")
        if self.e is None:
            object.__setattr__(self, "e", np.zeros(nx))
        if self.y_offset is None:
            object.__setattr__(self, "y_offset", np.zeros(ny))

    @property
    def n_states(self) -> int:
        """Number of states."""
        return int(self.A.shape[0])

    def index(self, names: str | Sequence[str], kind: str = "auto") -> list[int]:
        """Indices of output (or input) names.

        Parameters
        ----------
        names : str or sequence of str
            Names; a single string is one name.
        kind : str
            ``"output"``, ``"input"`` or ``"auto"`` (outputs if all names are outputs, else
            inputs).
        """
        if isinstance(names, str):
            names = [names]
        names = list(names)
        if kind == "auto":
            kind = "output" if all(n in self.outputs for n in names) else "input"
        pool = {"output": self.outputs, "input": self.inputs}.get(kind)
        if pool is None:
            raise StateSpaceError(f"kind = {kind!r} is not one of 'output', 'input', 'auto'")
        missing = [n for n in names if n not in pool]
        if missing:
            raise StateSpaceError(f"unknown {kind} name(s) {missing}; valid: {', '.join(pool)}")
        return [pool.index(n) for n in names]

    def frequency_response(self, omega: float | np.ndarray, inputs: Sequence[str] | None = None,
                           outputs: Sequence[str] | None = None) -> np.ndarray:
        """Complex frequency response ``C (i w I - A)^-1 B + D``.

        Parameters
        ----------
        omega : float or array
            Circular frequency [rad/s] (scalar or 1-D array).
        inputs, outputs : sequence of str or None
            Columns and rows (default all).

        Returns
        -------
        numpy.ndarray
            (n_out, n_in) for scalar ``omega``, else (n_omega, n_out, n_in).
        """
        iu = self.index(inputs, "input") if inputs is not None else list(range(len(self.inputs)))
        iy = (self.index(outputs, "output") if outputs is not None
              else list(range(len(self.outputs))))
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        B, C, D = self.B[:, iu], self.C[iy], self.D[np.ix_(iy, iu)]
        eye = np.eye(self.n_states)
        H = np.empty((w.size, len(iy), len(iu)), dtype=complex)
        for k, wk in enumerate(w):
            H[k] = C @ np.linalg.solve(1j * wk * eye - self.A, B) + D
        return H[0] if np.ndim(omega) == 0 else H


def modal_state_space(
    omega: np.ndarray,
    zeta: np.ndarray,
    gamma: np.ndarray,
    e_modal: np.ndarray,
    disp_rows: np.ndarray,
    disp_direct: np.ndarray,
    kinds: Sequence[str],
    u_trim: np.ndarray,
    names_in: Sequence[str],
    names_out: Sequence[str],
    perturbation: np.ndarray,
    maxwell: tuple[np.ndarray, float] | None = None,
    *,
    damping: np.ndarray | None = None,
    suspension: tuple[np.ndarray, float, float, float | None] | None = None,
) -> StateSpaceModel:
    """Assemble the state-space model from modal data.

    Parameters
    ----------
    omega, zeta : numpy.ndarray
        (m,) modal circular frequencies [rad/s] and damping ratios [-] (for the suspended rigid
        modes: the suspension's).
    gamma : numpy.ndarray
        (m, nu) modal input matrix ``Phi^T F`` (F the load patterns of the inputs).
    e_modal : numpy.ndarray
        (m,) modal trim-balance load.
    disp_rows : numpy.ndarray
        (ny, m) physical quantity of each output per unit modal displacement (a displacement
        output reads ``disp_rows q``, a velocity ``disp_rows q'``, an acceleration
        ``disp_rows q''``).
    disp_direct : numpy.ndarray
        (ny, nu) direct input term of displacement-type outputs (e.g. actuator force in a leg
        force); ignored for velocity and acceleration outputs.
    kinds : sequence of str
        ``"d"``, ``"v"`` or ``"a"`` per output.
    u_trim : numpy.ndarray
        (nu,) trim input.
    names_in, names_out : sequence of str
        Input and output names.
    perturbation : numpy.ndarray
        (ny,) booleans: outputs reported as perturbations about the trim equilibrium.
    maxwell : tuple or None
        ``(mask, omega_c)``: the modes in ``mask`` (m,) get their viscous damping through a
        Maxwell element (dashpot ``2 zeta omega`` in series with a spring
        ``2 zeta omega omega_c``, corner ``omega_c`` [rad/s]); one extra state per such mode,
        the dashpot end ``s`` with ``s' = omega_c (q - s)``.  ``None``: plain viscous damping.
    damping : numpy.ndarray or None
        (m, m) full modal damping matrix [1/s] replacing ``diag(2 zeta omega)`` (a damping
        defined on another basis and projected on this one, :mod:`.damping`).
    suspension : tuple or None
        ``(G, w_s, zeta_s, omega_c)``: a suspension acting on the coordinates ``r = G q``
        (``G`` (k, m)), stiffness ``w_s^2`` [1/s^2] and dashpot ``2 zeta_s w_s`` [1/s] per
        unit of ``r``, the dashpot through a Maxwell spring of corner ``omega_c`` [rad/s]
        (one state per row of ``G``, ``s' = omega_c (G q - s)``) or plain (``None``).  The
        general form of the per-mode suspension (``omega``, ``zeta`` and ``maxwell`` of the
        suspended modes, equal to ``G = [I 0]``); with it, ``maxwell`` must be None and the
        rigid modes' ``omega`` zero.

    Notes
    -----
    State order ``[q (m), q' (m), s (k)]``.
    """
    m = omega.size
    nu = gamma.shape[1]
    cvis = 2.0 * zeta * omega
    if suspension is not None and maxwell is not None:
        raise StateSpaceError("give either maxwell or suspension, not both")
    mask = np.zeros(m, dtype=bool) if maxwell is None else np.asarray(maxwell[0], dtype=bool)
    k = int(mask.sum())
    idx = np.flatnonzero(mask)
    g_s = None
    if suspension is not None:
        g_s = np.asarray(suspension[0], dtype=float)
        ws, zs, wcs = float(suspension[1]), float(suspension[2]), suspension[3]
        k = g_s.shape[0] if wcs is not None else 0
    n = 2 * m + k
    A = np.zeros((n, n))
    A[:m, m:2 * m] = np.eye(m)
    A[m:2 * m, :m] = -np.diag(omega**2)
    if damping is not None:
        A[m:2 * m, m:2 * m] = -np.asarray(damping, dtype=float)
    else:
        A[m:2 * m, m:2 * m] = -np.diag(np.where(mask, 0.0, cvis))
    if g_s is not None:
        gtg = g_s.T @ g_s
        A[m:2 * m, :m] -= ws**2 * gtg
        if wcs is None:
            A[m:2 * m, m:2 * m] -= 2.0 * zs * ws * gtg
        else:
            wc = float(wcs)
            km = 2.0 * zs * ws * wc
            j = 2 * m + np.arange(k)
            A[m:2 * m, :m] -= km * gtg
            A[m:2 * m, j] += km * g_s.T
            A[j, :m] = wc * g_s
            A[j, j] = -wc
    elif k:
        wc = float(maxwell[1])  # type: ignore[index]
        km = cvis[idx] * wc  # series spring per unit modal mass
        A[m + idx, idx] -= km
        A[m + idx, 2 * m + np.arange(k)] += km
        A[2 * m + np.arange(k), idx] = wc
        A[2 * m + np.arange(k), 2 * m + np.arange(k)] = -wc
    B = np.zeros((n, nu))
    B[m:2 * m] = gamma
    e = np.zeros(n)
    e[m:2 * m] = e_modal
    ny = disp_rows.shape[0]
    C = np.zeros((ny, n))
    D = np.zeros((ny, nu))
    y_off = np.zeros(ny)
    kinds = np.asarray(kinds)
    d, v, a = kinds == "d", kinds == "v", kinds == "a"
    C[d, :m] = disp_rows[d]
    D[d] = disp_direct[d]
    C[v, m:2 * m] = disp_rows[v]
    C[a] = disp_rows[a] @ A[m:2 * m]
    D[a] = disp_rows[a] @ B[m:2 * m]
    y_off[a] = disp_rows[a] @ e[m:2 * m]
    # static equilibrium: omega^2 q0 = gamma u_trim + e (rigid modes without suspension: the
    # balance makes the right-hand side vanish, q0 = 0); dashpot ends rest at s0 = q0
    rhs = gamma @ u_trim + e_modal
    if g_s is not None:
        # coupled static equilibrium (the suspension map couples the modes): A x0 = -(B u + e)
        x0 = np.linalg.solve(A, -(B @ np.asarray(u_trim, dtype=float) + e))
    else:
        q0 = np.where(omega > 0.0, rhs / np.where(omega > 0.0, omega**2, 1.0), 0.0)
        x0 = np.concatenate([q0, np.zeros(m), q0[idx]])
    pert = np.asarray(perturbation, dtype=bool)
    y_eq = C @ x0 + D @ u_trim + y_off
    y_off[pert] -= y_eq[pert]
    return StateSpaceModel(A=A, B=B, C=C, D=D, inputs=tuple(names_in), outputs=tuple(names_out),
                           u_trim=np.asarray(u_trim, dtype=float), x0=x0, e=e, y_offset=y_off)
