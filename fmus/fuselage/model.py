"""The reference fuselage: airframe + ACSR platform, modal reduction, trim, suspension, outputs.

:func:`build_reference_fuselage` is the public entry point (see the package docstring for the
contract).  Pipeline: :func:`.airframe.build_airframe` -> sparse assembly -> interface mass at the
hub -> constraint elimination -> free-free modes (:mod:`.modal`) -> residual-flexibility vectors
of the input and trim-balance loads -> trim balance (:mod:`.trim`) -> suspension on the six
rigid-body coordinates -> :class:`.StateSpaceModel`.

Suspension: a six-degree-of-freedom spring and damper acting on the rigid-body coordinates
about the CG, ``K_s = w_s^2 M_rb``, ``C_s = 2 zeta_s w_s M_rb`` (``M_rb`` the 6x6 rigid-body mass
about the CG).  Because it is proportional to the rigid-body mass it gives all six rigid-body
modes the same frequency and damping and does not couple them with the elastic modes (it acts on
the mass-weighted mean motion, not on one node).  The dashpot acts through a series spring
(a Maxwell element, corner 2 Hz by default): a plain dashpot of 70 % damping at 0.7 Hz would
still change the Nb/rev response by 2 zeta f_s / f_Nb = 3.5 % of its rigid-body part.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from . import modal
from . import reference as ref
from .airframe import AirframeModel, build_airframe
from .assembly import FEModel
from .constraints import ConstrainedSystem
from .damping import DampingReference, build_damping_reference
from .mode_description import describe_mode
from .state_space import (
    HUB_OUTPUTS,
    INPUTS,
    OUTPUTS,
    STATIONS,
    StateSpaceModel,
    modal_state_space,
)
from .trim import balance_field, reference_trim_loads

#: default cut-off of the elastic modes kept, in multiples of Nb/rev.  The residual-flexibility
#: vectors carry the quasi-static part of every mode above it; what they miss of a mode at
#: ``f_j`` is its dynamic amplification, ``r^2 / (1 - r^2)`` with ``r = f_Nb / f_j``, i.e. under
#: ``1 / (k^2 - 1)`` (0.7 % for k = 12) of that mode's static share at Nb/rev.  The controlled
#: (vibration-cancelled) response needs this: at 4 x Nb/rev the IMP steady state of the nine cabin
#: sensors changes by 2.6 % (four blades) / 4.9 % (five) when modes are added, at 12 x Nb/rev by
#: under 0.04 % (docs/fuselage.md, "Reduced model").  A multiple of Nb/rev, not a mode count,
#: because the error depends on the frequency ratio: 97 modes for four blades, 122 for five.
DEFAULT_CUTOFF_NBREV = 12.0
#: default mast bending stiffness: steel tube D 0.16 m, wall 12 mm [N m^2]
DEFAULT_MAST_EI = 3.23e6


class FuselageError(ValueError):
    """Invalid fuselage option (the message names it and its valid range)."""


@dataclass(frozen=True)
class FuselageOptions:
    """Options of the reference fuselage (SI units).

    Attributes
    ----------
    n_elastic_modes : int or None
        Elastic modes kept; ``None``: all up to ``DEFAULT_CUTOFF_NBREV`` = 12 x Nb/rev (97 for
        the four-blade reference, 122 for five blades), plus the residual-flexibility vectors.
    modal_damping : float
        Modal damping ratio of the elastic modes [-], in (0, 1).
    Nb : int
        Number of blades (2..8), picks the default mode count.
    Omega : float
        Rotor speed [rad/s], > 0.
    leg_stiffness_axial : float
        Axial stiffness of each leg spring [N/m] (default 2e7: platform heave at 71 Hz, above
        2 x Nb/rev for four and five blades; see docs/fuselage.md).
    leg_stiffness_inplane : float
        Axial stiffness of each of the eight in-plane struts [N/m].
    actuator_axes : str
        ``"vertical"`` (the paper) or ``"inclined"`` (20 deg toward the rotor axis).
    mast_EI : float
        Mast bending stiffness [N m^2] (steel tube, GJ = EI / 1.3).
    hub_mass : float
        Hub mass [kg] at the hub node.
    interface_mass : numpy.ndarray or None
        (6, 6) rotor interface mass at the hub node [kg, kg m, kg m^2]; in the coupled case the
        Rotor's instantaneous apparent mass M_inst (``imass.*``, docs/interface.md); default
        four rigid 27.3 kg blades of R = 4.91 m (the rigid-body M_r).
    rotor_mass : float or None
        Full blade mass of the rotor in the mass budget (total weight W/g, CG 1.40 m below the
        hub) [kg], >= 0; default four 27.33 kg blades.  Independent of ``interface_mass``.
    trim_loads : numpy.ndarray or None
        (6,) trim-mean hub loads [N, N m]; default :func:`.trim.reference_trim_loads` (mu 0.3).
    suspension_frequency_hz : float
        Suspension frequency [Hz], in (0, 2].
    suspension_damping : float
        Suspension damping ratio [-], in (0, 1] (of the dashpot).
    suspension_corner_hz : float or None
        The suspension dashpot acts through a series spring (Maxwell element) with this corner
        frequency [Hz], in [2 x suspension frequency, Nb/rev / 4]: below it the suspension is a
        heavily damped spring, at Nb/rev it barely acts (the pilot's trim control has a low
        bandwidth).  ``None``: a plain viscous dashpot.
    static_correction : bool
        Add residual-flexibility vectors of the input and trim loads (default True).
    """

    n_elastic_modes: int | None = None
    modal_damping: float = 0.02
    Nb: int = 4
    Omega: float = ref.ROTOR_OMEGA
    leg_stiffness_axial: float = 2.0e7
    leg_stiffness_inplane: float = 1.0e7
    actuator_axes: str = "vertical"
    mast_EI: float = DEFAULT_MAST_EI
    hub_mass: float = ref.HUB_MASS
    interface_mass: np.ndarray | None = field(default=None, compare=False)
    rotor_mass: float | None = None
    trim_loads: np.ndarray | None = field(default=None, compare=False)
    suspension_frequency_hz: float = 0.7
    suspension_damping: float = 0.7
    suspension_corner_hz: float | None = 2.0
    static_correction: bool = True

    def validate(self) -> None:
        """Raise :class:`FuselageError` naming the first option out of range."""
        n = self.n_elastic_modes
        if n is not None and (not isinstance(n, int | np.integer) or n < 0):
            raise FuselageError(f"n_elastic_modes = {n!r} is outside the valid range 0..(model)")
        if not 0.0 < self.modal_damping < 1.0:
            raise FuselageError(
                f"modal_damping = {self.modal_damping} is outside the valid range (0, 1)"
            )
        if not (isinstance(self.Nb, int | np.integer) and 2 <= self.Nb <= 8):
            raise FuselageError(f"Nb = {self.Nb} is outside the valid range 2..8")
        if not (np.isfinite(self.Omega) and self.Omega > 0.0):
            raise FuselageError(f"Omega = {self.Omega} rad/s is outside the valid range (0, inf)")
        if not 0.0 < self.suspension_frequency_hz <= 2.0:
            raise FuselageError(f"suspension_frequency_hz = {self.suspension_frequency_hz} is "
                                "outside the valid range (0, 2]")
        if not 0.0 < self.suspension_damping <= 1.0:
            raise FuselageError(f"suspension_damping = {self.suspension_damping} is outside the "
                                "valid range (0, 1]")
        fc = self.suspension_corner_hz
        if fc is not None and not (2.0 * self.suspension_frequency_hz <= fc
                                   <= self.nb_rev_hz / 4.0):
            raise FuselageError(f"suspension_corner_hz = {fc} is outside the valid range "
                                f"[{2.0 * self.suspension_frequency_hz:g}, "
                                f"{self.nb_rev_hz / 4.0:g}] (or None)")
        if self.trim_loads is not None:
            t = np.asarray(self.trim_loads, dtype=float)
            if t.shape != (6,) or not np.all(np.isfinite(t)):
                raise FuselageError(f"trim_loads has shape {t.shape}; the valid shape is (6,), "
                                    "finite")

    @property
    def nb_rev_hz(self) -> float:
        """Blade-passage frequency Nb Omega / 2 pi [Hz]."""
        return self.Nb * self.Omega / (2.0 * np.pi)


@dataclass
class FuselageModel:
    """The reduced fuselage model and everything it was built from.

    Attributes
    ----------
    fe : FEModel
        The element model (without the rotor's interface mass, which is in ``M_full``).
    options : FuselageOptions
    airframe : AirframeModel
        Geometry/mass bookkeeping (stations, platform, budget).
    K_full, M_full : scipy.sparse.csr_matrix
        Full stiffness and mass (with the interface mass), n_full = 966.
    system : ConstrainedSystem
        Constraint-reduced system (``T``, ``K_r``, ``M_r``).
    basis : modal.ModalBasis
        Modal basis (rigid, elastic, residual).
    frequencies_hz : numpy.ndarray
        Free-free frequencies of the kept rigid and elastic modes [Hz] (rigid ones 0).
    mode_shapes : numpy.ndarray
        (n_full, 6 + n) full-DOF shapes of the kept rigid and elastic modes (mass-normalised).
    stations : dict[str, int]
        Station name -> node id.
    state_space : StateSpaceModel
        Suspended, trimmed model.
    load_patterns : numpy.ndarray
        (n_full, 10) load vectors of the inputs (INPUTS order).
    balance_load : numpy.ndarray
        (n_full,) trim balance load (gravity + aerodynamic force + couples).
    balance_alpha : numpy.ndarray
        (6,) its rigid-body field [m/s^2, rad/s^2] (gravity is (0, 0, -9.81, 0, 0, 0)).
    output_rows, output_direct : numpy.ndarray
        (ny, n_full) physical output per unit full-DOF displacement and (ny, nu) direct input
        terms (see :func:`.state_space.modal_state_space`).
    output_kinds : tuple[str, ...]
        ``"d"``, ``"v"``, ``"a"`` per output.
    output_perturbation : numpy.ndarray
        (ny,) True where the output is reported as a perturbation about the trim equilibrium.
    basis_shapes_full : numpy.ndarray
        (n_full, m) full-DOF shapes of the whole basis (with the residual vectors).
    u_trim : numpy.ndarray
        (10,) trim input.
    damping_reference : DampingReference or None
        The airframe with the full rotor's rigid-body mass at the hub, on which the structural
        damping and the suspension are defined (:mod:`.damping`); the same for every interface
        mass, so that the coupled physics does not depend on where the interface is cut.
    """

    fe: FEModel
    options: FuselageOptions
    airframe: AirframeModel
    K_full: sp.csr_matrix
    M_full: sp.csr_matrix
    system: ConstrainedSystem
    basis: modal.ModalBasis
    frequencies_hz: np.ndarray
    mode_shapes: np.ndarray
    stations: dict[str, int]
    state_space: StateSpaceModel
    load_patterns: np.ndarray
    balance_load: np.ndarray
    balance_alpha: np.ndarray
    output_rows: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    output_direct: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    output_kinds: tuple[str, ...] = ()
    output_perturbation: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    basis_shapes_full: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    u_trim: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    damping_reference: DampingReference | None = field(repr=False, default=None)

    def frequency_response(self, omega, inputs=None, outputs=None) -> np.ndarray:
        """Complex frequency response of the reduced model (see
        :meth:`.StateSpaceModel.frequency_response`); ``omega`` [rad/s]."""
        return self.state_space.frequency_response(omega, inputs, outputs)

    def build_state_space(self, suspended: bool = True) -> StateSpaceModel:
        """The state-space model, suspended (default) or free-free (rigid modes at 0 Hz)."""
        return _state_space(self, suspended)

    def mode_descriptions(self) -> list[str]:
        """One-line descriptions of the kept elastic modes."""
        names = [""] * self.fe.n_nodes
        for k, v in self.fe.node_names.items():
            names[v] = k
        return [describe_mode(self.mode_shapes[:, j], self.M_full, names, self.fe.node_coords)
                for j in range(6, self.mode_shapes.shape[1])]


def build_reference_fuselage(options: FuselageOptions | None = None) -> FuselageModel:
    """Build the BO-105-like fuselage with the ACSR platform and its reduced state-space model.

    Parameters
    ----------
    options : FuselageOptions or None
        Options (default ``FuselageOptions()``).

    Returns
    -------
    FuselageModel

    Raises
    ------
    ValueError
        (subclasses) an option out of range, e.g. a mode count beyond the model.
    """
    opt = FuselageOptions() if options is None else options
    opt.validate()
    af = build_airframe(
        leg_stiffness_axial=opt.leg_stiffness_axial,
        leg_stiffness_inplane=opt.leg_stiffness_inplane,
        actuator_axes=opt.actuator_axes,
        mast_EI=opt.mast_EI,
        hub_mass=opt.hub_mass,
        interface_mass=opt.interface_mass,
        rotor_mass=opt.rotor_mass,
    )
    fe = af.fe
    K, M_af = fe.assemble()
    n_full = fe.n_dof
    hub_dofs = np.arange(6 * af.hub, 6 * af.hub + 6)
    Mi = sp.coo_matrix((af.interface_mass.ravel(),
                        (np.repeat(hub_dofs, 6), np.tile(hub_dofs, 6))), shape=(n_full, n_full))
    M = (M_af + Mi).tocsr()
    system = ConstrainedSystem.from_matrices(K, M, fe.constraint_set())
    T = system.T
    K_r, M_r = system.K_r.toarray(), system.M_r.toarray()

    rigid_full = fe.rigid_body_modes()  # about the origin = CG
    rigid_r = modal.reduced_rigid_modes(T, rigid_full)

    # input load patterns and trim balance
    F = np.zeros((n_full, len(INPUTS)))
    F[hub_dofs, np.arange(6)] = 1.0
    for i, (lo, up) in enumerate(zip(af.leg_lower, af.leg_upper, strict=True)):
        e = af.actuator_axes[i]
        F[6 * up:6 * up + 3, 6 + i] += e
        F[6 * lo:6 * lo + 3, 6 + i] -= e
    u_trim = np.zeros(len(INPUTS))
    u_trim[:6] = (reference_trim_loads() if opt.trim_loads is None
                  else np.asarray(opt.trim_loads, dtype=float))
    f_bal, alpha = balance_field(M_af, rigid_full, F @ u_trim)
    MR_af = np.asarray(M_af @ rigid_full)

    res_loads = None
    if opt.static_correction:
        res_loads = np.asarray(T.T @ np.hstack([F, MR_af]))
    n_el = None if opt.n_elastic_modes is None else int(opt.n_elastic_modes)
    basis = modal.build_basis(K_r, M_r, rigid_r, n_elastic=n_el,
                              f_cut_hz=DEFAULT_CUTOFF_NBREV * opt.nb_rev_hz,
                              residual_loads=res_loads)
    phi_full = np.asarray(T @ basis.shapes)
    n_keep = basis.n_rigid + basis.n_elastic
    hub_unit = np.zeros((n_full, 6))
    hub_unit[hub_dofs, np.arange(6)] = 1.0
    damping_ref = build_damping_reference(
        K_r, M_r, np.asarray(T.T @ hub_unit), af.interface_mass, full_rotor_mass_matrix(af),
        basis, rigid_r, n_elastic=n_el, f_cut_hz=DEFAULT_CUTOFF_NBREV * opt.nb_rev_hz,
        residual_loads=res_loads)

    rows, direct, kinds, pert = _output_rows(af, n_full, len(INPUTS))
    model = FuselageModel(
        fe=fe, options=opt, airframe=af, K_full=K, M_full=M, system=system, basis=basis,
        frequencies_hz=basis.omega[:n_keep] / (2.0 * np.pi), mode_shapes=phi_full[:, :n_keep],
        stations=dict(af.stations), state_space=None,  # type: ignore[arg-type]
        load_patterns=F, balance_load=f_bal, balance_alpha=alpha,
        output_rows=rows, output_direct=direct, output_kinds=tuple(kinds),
        output_perturbation=pert, basis_shapes_full=phi_full, u_trim=u_trim,
        damping_reference=damping_ref,
    )
    model.state_space = _state_space(model, suspended=True)
    return model


def full_rotor_mass_matrix(af: AirframeModel) -> np.ndarray:
    """Rigid-body mass matrix of the full rotor at the hub, (6, 6) [kg, kg m^2].

    The reference rotor's rigid interface mass scaled to ``af.rotor_mass`` (translations and
    inertias alike: blades of the reference radius).  The structural damping and the suspension
    are defined on the airframe with this mass at the hub (:mod:`.damping`).
    """
    from .airframe import reference_interface_mass

    rigid = reference_interface_mass()
    return rigid * (af.rotor_mass / rigid[0, 0])


def _state_space(model: FuselageModel, suspended: bool) -> StateSpaceModel:
    opt, basis = model.options, model.basis
    phi_full = model.basis_shapes_full
    omega = basis.omega.copy()
    zeta = np.full(omega.size, opt.modal_damping)
    rigid = np.array([k == "rigid" for k in basis.kind])
    maxwell = None
    damping = suspension = None
    ref = model.damping_reference
    ws = 2.0 * np.pi * opt.suspension_frequency_hz
    wc = None if opt.suspension_corner_hz is None else 2.0 * np.pi * opt.suspension_corner_hz
    if ref is not None and not ref.is_model:
        # damping and suspension defined on the airframe with the full rotor mass at the hub,
        # projected on this model's basis (full matrices, docs/fuselage.md "Damping")
        damping = ref.modal_damping_matrix(opt.modal_damping, basis.shapes)
        omega[rigid] = 0.0
        zeta[:] = 0.0
        if suspended:
            suspension = (ref.suspension_map(basis.shapes), ws, opt.suspension_damping, wc)
    elif suspended:
        # the model IS the reference airframe: diagonal modal damping, the suspension on its
        # own (mass-orthonormal) rigid-body modes
        omega[rigid] = ws
        zeta[rigid] = opt.suspension_damping
        if wc is not None:
            maxwell = (rigid, wc)
    else:
        omega[rigid] = 0.0
        zeta[rigid] = 0.0
    gamma = phi_full.T @ model.load_patterns
    e_modal = phi_full.T @ model.balance_load
    disp_rows = model.output_rows @ phi_full
    return modal_state_space(
        omega, zeta, gamma, e_modal, disp_rows, model.output_direct, model.output_kinds,
        model.u_trim, INPUTS, OUTPUTS, model.output_perturbation, maxwell=maxwell,
        damping=damping, suspension=suspension,
    )


def _output_rows(af: AirframeModel, n_full: int, n_in: int):
    """Full-DOF output rows (ny, n_full), direct terms (ny, nu), kinds, perturbation flags."""
    rows: list[np.ndarray] = []
    direct: list[np.ndarray] = []
    kinds: list[str] = []
    pert: list[bool] = []

    def unit(dof: int) -> np.ndarray:
        r = np.zeros(n_full)
        r[dof] = 1.0
        return r

    for k, _name in enumerate(HUB_OUTPUTS):
        rows.append(unit(6 * af.hub + k % 6))
        direct.append(np.zeros(n_in))
        kinds.append("dva"[k // 6])
        pert.append(True)
    def station_rows(kind: str) -> None:
        for s in STATIONS:
            node = af.stations[s]
            for c in range(3):
                rows.append(unit(6 * node + c))
                direct.append(np.zeros(n_in))
                kinds.append(kind)
                pert.append(True)

    station_rows("a")  # STATION_OUTPUTS
    stroke = []
    for i, (lo, up) in enumerate(zip(af.leg_lower, af.leg_upper, strict=True)):
        r = np.zeros(n_full)
        r[6 * up:6 * up + 3] += af.actuator_axes[i]
        r[6 * lo:6 * lo + 3] -= af.actuator_axes[i]
        stroke.append(r)
    for r in stroke:
        rows.append(r)
        direct.append(np.zeros(n_in))
        kinds.append("d")
        pert.append(True)
    # leg force on the platform along the axis: f = u - k d (positive pushes the platform up)
    for i, r in enumerate(stroke):
        rows.append(-af.leg_stiffness * r)
        d = np.zeros(n_in)
        d[6 + i] = 1.0
        direct.append(d)
        kinds.append("d")
        pert.append(False)
    # transmitted loads: what the legs and struts exert on the airframe, about trans_reference
    coords = af.fe.node_coords
    r0 = af.trans_reference
    tr = np.zeros((6, n_full))
    td = np.zeros((6, n_in))
    for i, (lo, r) in enumerate(zip(af.leg_lower, stroke, strict=True)):
        e = af.actuator_axes[i]
        arm = coords[lo] - r0
        # force on the airframe = -f e = -e u + k e d
        tr[:3] += af.leg_stiffness * np.outer(e, r)
        td[:3, 6 + i] -= e
        mom = np.cross(arm, e)
        tr[3:] += af.leg_stiffness * np.outer(mom, r)
        td[3:, 6 + i] -= mom
    for up, a, k in af.struts:
        e = coords[up] - coords[a]
        e /= np.linalg.norm(e)
        r = np.zeros(n_full)
        r[6 * up:6 * up + 3] += e
        r[6 * a:6 * a + 3] -= e
        # tension k e.(u_up - u_a) pulls the roof node toward the platform: force +tension e
        tr[:3] += k * np.outer(e, r)
        tr[3:] += k * np.outer(np.cross(coords[a] - r0, e), r)
    for j in range(6):
        rows.append(tr[j])
        direct.append(td[j])
        kinds.append("d")
        pert.append(False)
    station_rows("v")  # STATION_VELOCITY_OUTPUTS
    station_rows("d")  # STATION_DISPLACEMENT_OUTPUTS
    return np.array(rows), np.array(direct), kinds, np.array(pert)
