"""The reference case: rotor parameters, blade model, isolated-rotor trim and bound fuselage.

The fuselage is built exactly as the co-simulation's system file binds it: the rotor's interface
mass at the hub node (default the blades' rigid-body mass ``M_r``, the Rotor FMU's default
``imass.*``; ``interface_mass="instantaneous"`` their instantaneous apparent mass ``M_inst``),
the isolated-rotor trim's mean hub loads as its trim-balance loads, the rotor's hub mass, Nb and
Omega.  The same matrix is added back to the blades' hub loads by the coupled solution
(``ReferenceCase.interface_mass``); the physics does not depend on the choice (the fuselage's
damping is defined on the airframe with the full rotor mass, docs/interface.md), only the modal
truncation does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fmus.fuselage import FuselageModel, FuselageOptions, build_reference_fuselage
from fmus.rotor import BladeModel, RotorParameters
from fmus.rotor.trim import TrimResult, trim_rotor

__all__ = ["INTERFACE_MASSES", "ReferenceCase", "build_case", "with_interface_mass"]

#: names of the interface-mass splits (``build_case(interface_mass=...)``)
INTERFACE_MASSES = ("instantaneous", "rigid")


@dataclass(frozen=True, eq=False)
class ReferenceCase:
    """Everything the coupled solve needs for one advance ratio.

    Attributes
    ----------
    params : RotorParameters
    model : BladeModel
    isolated : TrimResult
        Propulsive trim of the isolated rotor (hub fixed), as the Rotor FMU does at
        initialisation.
    fuselage : FuselageModel
        Built with the interface mass below at the hub and
        ``trim_loads = isolated.mean_hub_loads``.
    build_time_s : float
        Wall time of the trim and the fuselage build [s].
    interface_mass : numpy.ndarray or None
        (6, 6) interface mass the fuselage's hub node carries and the rotor adds back to its
        hub loads [kg, kg m, kg m^2]; None: the fuselage's own (``fuselage.airframe``), or the
        blades' rigid-body ``model.interface_mass`` for a fuselage stand-in without one.
    """

    params: RotorParameters
    model: BladeModel
    isolated: TrimResult
    fuselage: FuselageModel
    build_time_s: float
    interface_mass: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.interface_mass is None:
            af = getattr(self.fuselage, "airframe", None)
            mass = af.interface_mass if af is not None else self.model.interface_mass
            object.__setattr__(self, "interface_mass", np.asarray(mass, dtype=float))


def build_case(mu: float, n_blades: int = 4, n_harmonics: int = 12,
               n_elastic_modes: int | None = None, fuselage_options: dict | None = None,
               rotor_options: dict | None = None,
               interface_mass: str | np.ndarray = "rigid") -> ReferenceCase:
    """Build the reference case at advance ratio ``mu``.

    Parameters
    ----------
    mu : float
        Advance ratio [-] (valid range that of ``RotorParameters``).
    n_blades : int
        Nb [-].
    n_harmonics : int
        Blade harmonics N_H of the isolated trim [-].
    n_elastic_modes : int or None
        Fuselage elastic modes N_e (None: the fuselage default, all below 12 x Nb/rev).
    fuselage_options, rotor_options : dict, optional
        Extra keyword arguments of ``FuselageOptions`` / ``RotorParameters``.
    interface_mass : {"instantaneous", "rigid"} or numpy.ndarray
        Where the rotor/airframe interface is cut: the blades' rigid-body mass ``M_r``
        (default, as the Rotor FMU), their instantaneous apparent mass ``M_inst``, or any
        (6, 6) symmetric PSD matrix [kg, kg m, kg m^2].

    Raises
    ------
    ValueError
        An unknown split name (or, from the fuselage, a bad matrix).
    """
    if isinstance(interface_mass, str) and interface_mass not in INTERFACE_MASSES:
        raise ValueError(f"interface_mass = {interface_mass!r} is not one of "
                         f"{', '.join(INTERFACE_MASSES)} or a (6, 6) matrix")
    import time

    t0 = time.perf_counter()
    params = RotorParameters(mu=mu, Nb=n_blades, n_harmonics=n_harmonics,
                             **(rotor_options or {}))
    model = BladeModel(params)
    isolated = trim_rotor(params, model)
    if isinstance(interface_mass, str):
        mass = (model.instantaneous_interface_mass if interface_mass == "instantaneous"
                else model.interface_mass)
    else:
        mass = np.asarray(interface_mass, dtype=float)
    kw = {"Nb": params.Nb, "Omega": params.Omega, "hub_mass": params.hub_mass,
          "interface_mass": mass, "trim_loads": isolated.mean_hub_loads,
          "n_elastic_modes": n_elastic_modes}
    kw.update(fuselage_options or {})
    fuselage = build_reference_fuselage(FuselageOptions(**kw))
    return ReferenceCase(params, model, isolated, fuselage, time.perf_counter() - t0,
                         np.asarray(fuselage.airframe.interface_mass, dtype=float))


def with_interface_mass(case: ReferenceCase, interface_mass: str | np.ndarray) -> ReferenceCase:
    """The same case (rotor, isolated trim, fuselage options) cut at another interface mass.

    Parameters
    ----------
    case : ReferenceCase
        A case from :func:`build_case`.
    interface_mass : {"instantaneous", "rigid"} or numpy.ndarray
        As for :func:`build_case`.

    Returns
    -------
    ReferenceCase
        Only the fuselage is rebuilt (about 1 s).
    """
    import dataclasses
    import time

    if isinstance(interface_mass, str):
        if interface_mass not in INTERFACE_MASSES:
            raise ValueError(f"interface_mass = {interface_mass!r} is not one of "
                             f"{', '.join(INTERFACE_MASSES)} or a (6, 6) matrix")
        mass = (case.model.instantaneous_interface_mass if interface_mass == "instantaneous"
                else case.model.interface_mass)
    else:
        mass = np.asarray(interface_mass, dtype=float)
    t0 = time.perf_counter()
    fuselage = build_reference_fuselage(dataclasses.replace(
        case.fuselage.options, interface_mass=mass))
    return ReferenceCase(case.params, case.model, case.isolated, fuselage,
                         time.perf_counter() - t0,
                         np.asarray(fuselage.airframe.interface_mass, dtype=float))
