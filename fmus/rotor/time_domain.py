"""Time-domain response of the Nb-bladed rotor with prescribed hub motion.

All blades are integrated independently (each with its own azimuth ``psi_k = psi + 2 pi (k-1)/Nb``
and its own modal state) with the equations of :class:`.blade_model.BladeModel`, by the
classical fourth-order Runge-Kutta method in the azimuth ``psi`` at a fixed step (default 2 deg,
which divides ``2 pi / Nb`` for Nb = 2, 3, 4, 5, 6 and 9).  The generalised mass is constant, so a
right-hand-side evaluation needs no solve.  RK4 is chosen because the blade equations are
explicit, non-stiff at this step (highest kept mode, torsion 2 at 9.1/rev: ``omega h = 0.32``,
well inside the RK4 stability limit 2.8) and the method is self-starting and single-step (its
state is just ``(t, psi, q, q')``, which keeps save/restore exact).

The hub kinematics are held constant over a call to :meth:`RotorSimulator.step`, or, with
``ramp=True``, vary linearly over it from the held kinematics of the previous call
(:attr:`RotorSimulator.held_hub`) to the new ones (every RK4 stage of every sub-step sees
``hub0 + s (hub1 - hub0)`` at its fraction ``s`` of the call; the input interpolation that
makes an iterated step-end coupling second order, docs/fmu_rotor.md "Input interpolation");
a call with a ``dt`` larger than the maximum azimuth step is divided into equal sub-steps.

With numba, one ``step`` is one compiled call (:func:`.kernels.pack_tables` packs the constant
tables into one array, so the call unboxes few arguments): hub finiteness check, RK4, end-state
loads and interface-mass term.  The end-state accelerations are the next call's first RK4 stage
when that call gets bitwise the same hub kinematics (hub held), and always with the ramp (its
first stage sees the held kinematics); they are then reused instead of evaluated again (same
function, same arguments: the same numbers).  ``set_state``, ``set_held_hub`` with other
values and, without the ramp, a changed hub vector switch the reuse off.  Without numba the
plain numpy path is used.

State storage: the complete state apart from ``time`` and ``psi`` lives in ONE contiguous float64
array, :attr:`RotorSimulator.state_vector` = ``[q, q', q'' (Nb x n_dof each, row-major), held hub
kinematics (18), blades' own hub loads (6), hub_loads (6)]``; ``q``, ``qd`` and the loads are
views of it, updated in place.  Saving a state is one copy of that vector and the two scalars
(:meth:`RotorSimulator.state_scalars`), restoring one copy back
(:meth:`RotorSimulator.restore_state_vector`): what the Rotor FMU's fmi2Get/SetFMUstate do.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernels
from .blade_model import BladeModel, FlightCondition, RotorInputError, check_hub

__all__ = ["RotorSimulator", "SimulatorState"]

_FLOAT64 = np.dtype(np.float64)
"""Native float64 (an identity test against it is the cheapest dtype check in ``step``; any
other dtype, also a byte-swapped float64, takes the checking and converting path)."""


@dataclass
class SimulatorState:
    """Complete state of a :class:`RotorSimulator` (a deep copy)."""

    time: float
    psi: float
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    blade_hub_loads: np.ndarray
    hub_loads: np.ndarray
    hub: np.ndarray


class RotorSimulator:
    """Fixed-step RK4 time integration of all blades with prescribed hub kinematics.

    Parameters
    ----------
    model : BladeModel
    flight : FlightCondition
    psi0 : float
        Initial azimuth of blade 1 [rad].
    q0, qd0 : np.ndarray
        (Nb, n_dof) initial modal coordinates and d/dpsi rates of blades 1..Nb [-].
    max_step_deg : float
        Largest azimuth step of the integrator [deg] (default 2).
    add_back : str or np.ndarray
        Interface mass added back to the blades' hub loads: ``"rigid"`` (default,
        ``BladeModel.interface_mass`` M_r, the original contract), ``"instantaneous"``
        (``BladeModel.instantaneous_interface_mass`` M_inst, the Rotor FMU's default: the
        one-step feedthrough ``dF_out/da_hub`` is then close to zero) or any (6, 6) symmetric
        matrix [kg, kg m, kg m^2] (the fuselage's hub node must carry the same).

    Attributes
    ----------
    time : float
        Simulated time [s] (0 at construction).
    psi : float
        Blade-1 azimuth [rad] (not wrapped).
    blade_hub_loads : np.ndarray
        (6,) blades' own hub loads at the current state [N, N m] (before the interface mass).
    hub_loads : np.ndarray
        (6,) contract output ``blade_hub_loads + add_back_mass @ a_hub`` [N, N m].
    add_back_mass : np.ndarray
        (6, 6) the interface mass selected by ``add_back`` [kg, kg m, kg m^2].
    """

    def __init__(self, model: BladeModel, flight: FlightCondition, psi0: float,
                 q0: np.ndarray, qd0: np.ndarray, max_step_deg: float = 2.0,
                 add_back: str = "rigid"):
        if not isinstance(model, BladeModel):
            raise RotorInputError("model must be a BladeModel")
        if not isinstance(flight, FlightCondition):
            raise RotorInputError("flight must be a FlightCondition")
        if not (math.isfinite(max_step_deg) and 0.01 <= max_step_deg <= 10.0):
            raise RotorInputError(
                f"max_step_deg = {max_step_deg} is outside the valid range [0.01, 10]")
        if not math.isfinite(float(psi0)):
            raise RotorInputError(f"psi0 = {psi0} is not finite; valid range (-inf, inf)")
        if isinstance(add_back, str) and add_back == "rigid":
            self.add_back_mass = np.array(model.interface_mass, dtype=float)
        elif isinstance(add_back, str) and add_back == "instantaneous":
            self.add_back_mass = np.array(model.instantaneous_interface_mass, dtype=float)
        elif not isinstance(add_back, str):
            mass = np.array(add_back, dtype=float)
            if mass.shape != (6, 6) or not np.all(np.isfinite(mass)) or not np.allclose(
                    mass, mass.T, rtol=0.0, atol=1e-9 * max(1.0, float(np.abs(mass).max()))):
                raise RotorInputError(f"add_back has shape {mass.shape}; valid: 'rigid', "
                                      "'instantaneous' or a finite symmetric (6, 6) matrix")
            self.add_back_mass = np.ascontiguousarray(mass)
            add_back = "matrix"
        else:
            raise RotorInputError(
                f"add_back = {add_back!r} is not one of 'rigid', 'instantaneous' or a (6, 6) "
                "matrix")
        self.add_back = add_back
        nb, n = model.params.Nb, model.n_dof
        self.model = model
        self.flight = flight
        self.max_step = math.radians(max_step_deg)
        self._consts = model.constants(flight)
        self._omega = model.params.Omega
        self._kernel_args = (self._consts, model.damping, model._minv, *model._tab_args)
        self._advance = (kernels.rk4_advance_numba if model.use_numba
                         else kernels.rk4_advance_numpy)
        arrays = []
        for name, a in (("q0", q0), ("qd0", qd0)):
            a = np.array(a, dtype=float)
            if a.shape != (nb, n):
                raise RotorInputError(f"{name} has shape {a.shape}; valid: ({nb}, {n})")
            if not np.all(np.isfinite(a)):
                raise RotorInputError(f"{name} contains non-finite values; valid range finite")
            arrays.append(np.ascontiguousarray(a))
        # one contiguous state vector; the state arrays are views of it, updated in place
        size = nb * n
        self._state_vector = np.zeros(3 * size + 30)
        vec = self._state_vector
        self._q = vec[0:size].reshape(nb, n)
        self._qd = vec[size:2 * size].reshape(nb, n)
        self._qdd = vec[2 * size:3 * size].reshape(nb, n)
        self._hub = vec[3 * size:3 * size + 18]
        self._loads12 = vec[3 * size + 18:3 * size + 30]
        self.blade_hub_loads = self._loads12[0:6]
        self.hub_loads = self._loads12[6:12]
        self._q[...] = arrays[0]
        self._qd[...] = arrays[1]
        # compiled fast path: all constant tables in one array (one argument to unbox per call)
        self._fast = bool(model.use_numba and kernels._rk4_packed is not None)
        if self._fast:
            self._pack = kernels.pack_tables(self._consts, model.damping, model._minv,
                                             *model._tab_args, self.add_back_mass)
        self._zero_hub = np.zeros(18)
        self._reuse_k1 = False  # True once _qdd is the compiled end evaluation at this state
        self.time = 0.0
        self.psi = float(psi0)
        self._update_outputs(self._hub)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_periodic(cls, model: BladeModel, flight: FlightCondition, periodic,
                      psi0: float = 0.0, **kwargs) -> RotorSimulator:
        """Start every blade on a periodic solution (``periodic.evaluate(psi)`` -> q, q', q'')."""
        nb = model.params.Nb
        psis = float(psi0) + 2.0 * np.pi * np.arange(nb) / nb
        q, qd, _ = periodic.evaluate(psis)
        return cls(model, flight, psi0, np.asarray(q), np.asarray(qd), **kwargs)

    # ------------------------------------------------------------------ stepping
    def _update_outputs(self, hub: np.ndarray) -> None:
        m = self.model
        nb = m.params.Nb
        psis = self.psi + 2.0 * np.pi * np.arange(nb) / nb
        hubs = np.ascontiguousarray(np.broadcast_to(hub, (nb, 18)))
        zero = np.zeros_like(self._q)
        _, loads, qdd = kernels.evaluate(psis, self._q, self._qd, zero, hubs, self._consts,
                                         m.damping, m._minv, *m._tab_args, True,
                                         use_numba=m.use_numba)
        self._qdd[...] = qdd
        self.blade_hub_loads[...] = loads.sum(axis=0)
        self.hub_loads[...] = self.blade_hub_loads + self.add_back_mass @ hub[12:18]

    def step(self, dt: float, hub=None, ramp: bool = False) -> np.ndarray:
        """Advance by ``dt`` seconds with the hub kinematics held (or ramped) over the step.

        Parameters
        ----------
        dt : float
            Time step [s], > 0.
        hub : array_like, optional
            (18,) hub kinematics in H [SI] (at the end of the step with ``ramp``); None: hub
            fixed (zero).
        ramp : bool
            False (default): ``hub`` held over the step.  True: the kinematics vary linearly
            from :attr:`held_hub` (the previous call's ``hub``, or :meth:`set_held_hub`) at
            the start to ``hub`` at the end; every RK4 stage, of every sub-step, uses
            ``hub0 + s (hub - hub0)`` at its fraction ``s`` of ``dt``.  With ``hub`` equal to
            :attr:`held_hub` the result is the hold's, bit for bit.  The end loads are those
            at ``hub`` in both cases.

        Returns
        -------
        np.ndarray
            (6,) contract hub loads ``F_blades + add_back_mass @ a_hub`` at the end of the
            step [N, N m].
        """
        try:
            dt = float(dt)
        except (TypeError, ValueError):
            raise RotorInputError(f"dt = {dt!r} is outside the valid range (0, inf) s") from None
        if not (dt > 0.0 and math.isfinite(dt)):
            raise RotorInputError(f"dt = {dt!r} is outside the valid range (0, inf) s")
        if hub is None:
            h18 = self._zero_hub
        elif (type(hub) is np.ndarray and hub.dtype is _FLOAT64 and hub.shape == (18,)
              and hub.flags.c_contiguous):
            h18 = hub  # fast path: finiteness is checked by the kernel / below
        else:
            h18 = check_hub(hub, 1)[0]
        dpsi = self._omega * dt
        nsteps = max(1, math.ceil(dpsi / self.max_step - 1e-9))
        h = dpsi / nsteps
        if self._fast:
            # one compiled call: finiteness check, RK4, end loads, interface-mass term; the
            # first RK4 stage reuses the previous end evaluation when the hub is unchanged
            # (with the ramp always: its first stage sees the held hub)
            out = kernels._rk4_packed(self.psi, h, nsteps, self._q, self._qd, h18, self._pack,
                                      self._hub, self._qdd, self._reuse_k1, bool(ramp))
            psi_end = out[12]
            if psi_end != psi_end:  # NaN: non-finite hub kinematics, state untouched
                check_hub(h18, 1)
                raise RotorInputError("hub kinematics are not finite; valid range (-inf, inf)")
            self.psi = float(psi_end)
            self.time += dt
            self._reuse_k1 = True
            self._loads12[...] = out[0:12]  # blade_hub_loads, hub_loads (views)
            return out[6:12].copy()
        if not math.isfinite(h18.sum()):
            check_hub(h18, 1)
        h18 = h18.copy()
        psi_end, loads, qdd = self._advance(
            self.psi, h, nsteps, self._q, self._qd, h18, *self._kernel_args,
            hub0=self._hub.copy() if ramp else None)
        self.psi = float(psi_end)
        self.time += dt
        self._qdd[...] = qdd
        self._hub[...] = h18
        self.blade_hub_loads[...] = loads
        self.hub_loads[...] = loads + self.add_back_mass @ h18[12:18]
        return self.hub_loads.copy()

    # ------------------------------------------------------------------ held hub kinematics
    @property
    def held_hub(self) -> np.ndarray:
        """(18,) hub kinematics held by the simulator [SI, frame H] (a copy): the ``hub`` of
        the last :meth:`step` (zero at construction), or the :meth:`set_held_hub` value; where
        the next ``step(..., ramp=True)`` starts from."""
        return self._hub.copy()

    def set_held_hub(self, hub) -> None:
        """Set the held hub kinematics without stepping.

        The modal state and the loads outputs (``hub_loads``, ``blade_hub_loads``) are not
        changed (they stay those of the last step or construction); the next
        ``step(..., ramp=True)`` ramps from ``hub``.  :attr:`rigid_hub_loads` reads the held
        acceleration, so it follows ``hub``.

        Parameters
        ----------
        hub : array_like
            (18,) hub kinematics in H [SI], finite.

        Raises
        ------
        RotorInputError
            ``hub`` has another shape or non-finite values.
        """
        h18 = check_hub(hub, 1)[0]
        if not np.array_equal(h18, self._hub):
            self._reuse_k1 = False  # the stored q'' belongs to the previous held hub
        self._hub[...] = h18

    # ------------------------------------------------------------------ outputs / state
    @property
    def rigid_hub_loads(self) -> np.ndarray:
        """(6,) ``blade_hub_loads + M_r @ a_hub`` with the blades' rigid-body mass
        ``model.interface_mass`` and the held hub acceleration [N, N m]: the contract hub loads
        of docs/interface.md whatever ``add_back`` (equal to ``hub_loads`` for ``"rigid"``)."""
        return self.blade_hub_loads + self.model.interface_mass @ self._hub[12:18]

    @property
    def q(self) -> np.ndarray:
        """(Nb, n_dof) modal coordinates of blades 1..Nb [-] (a copy)."""
        return self._q.copy()

    @property
    def qd(self) -> np.ndarray:
        """(Nb, n_dof) modal rates d/dpsi [-] (a copy)."""
        return self._qd.copy()

    def tip_response(self) -> np.ndarray:
        """Blade-1 tip flap ``w`` [m], lag ``v`` [m] and elastic twist ``phi`` [rad], (3,)."""
        tip = self.model.tip_response(self._q[0])[0]
        R = self.model.params.R
        return np.array([tip[0] * R, tip[1] * R, tip[2]])

    def get_state(self) -> SimulatorState:
        """A deep copy of the complete state (``set_state`` restores it exactly)."""
        return SimulatorState(self.time, self.psi, self._q.copy(), self._qd.copy(),
                              self._qdd.copy(), self.blade_hub_loads.copy(),
                              self.hub_loads.copy(), self._hub.copy())

    def set_state(self, state: SimulatorState) -> None:
        """Restore a state from :meth:`get_state` (copied again, so it can be reused)."""
        if not isinstance(state, SimulatorState):
            raise RotorInputError("state must come from RotorSimulator.get_state()")
        s = state  # every array is copied below, so the state can be restored again
        nb, n = self.model.params.Nb, self.model.n_dof
        if np.shape(s.q) != (nb, n) or np.shape(s.qd) != (nb, n):
            raise RotorInputError(f"state arrays have shape {np.shape(s.q)}; valid: "
                                  f"({nb}, {n})")
        if np.shape(s.qdd) != (nb, n) or np.shape(s.hub) != (18,):
            raise RotorInputError(f"state arrays qdd, hub have shapes {np.shape(s.qdd)}, "
                                  f"{np.shape(s.hub)}; valid: ({nb}, {n}), (18,)")
        if np.shape(s.blade_hub_loads) != (6,) or np.shape(s.hub_loads) != (6,):
            raise RotorInputError(f"state arrays blade_hub_loads, hub_loads have shapes "
                                  f"{np.shape(s.blade_hub_loads)}, {np.shape(s.hub_loads)}; "
                                  "valid: (6,), (6,)")
        self.time, self.psi = float(s.time), float(s.psi)
        self._q[...] = s.q
        self._qd[...] = s.qd
        self._qdd[...] = s.qdd
        self.blade_hub_loads[...] = s.blade_hub_loads
        self.hub_loads[...] = s.hub_loads
        self._hub[...] = s.hub
        self._reuse_k1 = False

    # ------------------------------------------------------------------ flat state
    @property
    def state_vector(self) -> np.ndarray:
        """The live state vector (module docstring): ``q, q', q''`` (Nb x n_dof each), held
        hub kinematics (18), blades' own hub loads (6), ``hub_loads`` (6).  A view: copy it
        to keep it; never write to it (use :meth:`restore_state_vector`)."""
        return self._state_vector

    def state_scalars(self) -> tuple[float, float]:
        """``(time [s], psi [rad])``: the rest of the state, beside :attr:`state_vector`."""
        return (self.time, self.psi)

    def restore_state_vector(self, vector: np.ndarray, scalars: tuple[float, float]) -> None:
        """Restore a state saved as ``state_vector.copy()`` and :meth:`state_scalars`.

        Bitwise the state it was saved from; the saved arrays are copied (reusable).

        Raises
        ------
        RotorInputError
            ``vector`` does not have the shape of :attr:`state_vector`.
        """
        target = self._state_vector
        if type(vector) is not np.ndarray or vector.shape != target.shape:
            raise RotorInputError(f"state vector has shape {np.shape(vector)}; valid: "
                                  f"{target.shape}")
        target[...] = vector
        self.time, self.psi = scalars
        self._reuse_k1 = False
