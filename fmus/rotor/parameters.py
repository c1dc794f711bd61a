"""Rotor parameter set (BO-105-like hingeless rotor, DESIGN.md section 4, paper Table 1).

All blade properties are uniform along the span.  Non-dimensional stiffnesses are referred to
``m_b Omega^2 R^4`` (``m_b`` the blade mass per unit length), the torsional radius of gyration
to ``R``.

Five (or any other number of) blades: the solidity ``sigma`` and the Lock number ``lock`` are
held, so the chord ``c = sigma pi R / Nb`` changes and the blade mass per length
``m_b = 3 rho_lock a c R / lock`` scales with the chord.

The Lock number is defined at the air density ``lock_air_density`` (default 1.225 kg/m^3),
which fixes the blade mass; the aerodynamic loads use ``rho_air``.  The two are separate so that
an "in vacuo" run (``rho_air = 0``) keeps the blade mass of the reference rotor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

__all__ = ["RotorParameterError", "RotorParameters"]


class RotorParameterError(ValueError):
    """A rotor parameter is outside its valid range (message names parameter and range)."""


# (lower, upper, lower inclusive, upper inclusive) for every float field
_FLOAT_RANGES: dict[str, tuple[float, float, bool, bool]] = {
    "R": (0.0, math.inf, False, False),
    "Omega": (0.0, math.inf, False, False),
    "mu": (0.0, 0.5, True, True),
    "CW": (0.0, 0.05, False, True),
    "lock": (0.0, 50.0, False, True),
    "sigma": (0.0, 0.5, False, True),
    "lift_slope": (0.0, 10.0, False, True),
    "cd0": (0.0, 0.5, True, True),
    "rho_air": (0.0, 2.0, True, True),
    "lock_air_density": (0.0, 2.0, False, True),
    "EIflap_nd": (0.0, math.inf, False, False),
    "EIlag_nd": (0.0, math.inf, False, False),
    "GJ_nd": (0.0, math.inf, False, False),
    "km_nd": (0.0, 0.2, False, True),
    "zeta_flap": (0.0, 1.0, True, False),
    "zeta_lag": (0.0, 1.0, True, False),
    "zeta_torsion": (0.0, 1.0, True, False),
    "f_nd": (0.0, 1.0, True, True),
    "h_nd": (0.0, 2.0, True, True),
    "hub_mass": (0.0, math.inf, True, False),
    "theta0": (-0.6, 0.6, True, True),
    "theta1c": (-0.6, 0.6, True, True),
    "theta1s": (-0.6, 0.6, True, True),
    "alphaR": (-0.6, 0.6, True, True),
    "phiS": (-0.6, 0.6, True, True),
    "gravity": (0.0, 100.0, True, True),
}

_INT_RANGES: dict[str, tuple[int, int]] = {
    "Nb": (2, 8),
    "n_flap": (1, 6),
    "n_lag": (1, 6),
    "n_torsion": (1, 6),
    "n_harmonics": (1, 64),
}


def _format_range(lo: float, hi: float, lo_inc: bool, hi_inc: bool) -> str:
    left = "[" if lo_inc else "("
    right = "]" if hi_inc else ")"
    hi_txt = "inf" if math.isinf(hi) else f"{hi:g}"
    return f"{left}{lo:g}, {hi_txt}{right}"


@dataclass(frozen=True)
class RotorParameters:
    """Physical and numerical parameters of the rotor (SI unless marked ``_nd``).

    Parameters
    ----------
    Nb : int
        Number of blades [-], 2..8.
    R : float
        Rotor radius [m].
    Omega : float
        Rotor speed [rad/s].
    mu : float
        Advance ratio [-], 0..0.5.
    CW : float
        Weight coefficient ``W / (rho pi R^2 (Omega R)^2)`` [-].
    lock : float
        Lock number ``gamma = rho a c R^4 / I_b`` [-] at ``lock_air_density``.
    sigma : float
        Solidity ``Nb c / (pi R)`` [-].
    lift_slope : float
        Section lift-curve slope ``a`` [1/rad].
    cd0 : float
        Profile drag coefficient [-].
    rho_air : float
        Air density used by the aerodynamic loads [kg/m^3]; 0 gives the blade in vacuo.
    lock_air_density : float
        Air density at which ``lock`` is defined; fixes the blade mass [kg/m^3].
    EIflap_nd, EIlag_nd, GJ_nd : float
        Flap, lag bending and torsional stiffness over ``m_b Omega^2 R^4`` [-].
    km_nd : float
        Mass radius of gyration of the section about the elastic axis over ``R`` [-].
    zeta_flap, zeta_lag, zeta_torsion : float
        Structural damping ratio of each mode family [-].
    f_nd : float
        Fuselage equivalent flat-plate area over ``pi R^2`` [-].
    h_nd : float
        Hub height above the centre of gravity over ``R`` [-].
    hub_mass : float
        Mass of the hub (belongs to the airframe model) [kg].
    n_flap, n_lag, n_torsion : int
        Number of rotating modes used in the Galerkin reduction [-].
    n_harmonics : int
        Number of harmonics of the harmonic-balance solution [-].
    trim : bool
        Propulsive trim at initialisation (True) or fixed controls (False).
    theta0, theta1c, theta1s : float
        Collective and cyclic pitch used when ``trim`` is False [rad].
    alphaR : float
        Disk tilt used when ``trim`` is False [rad] (sign: see docs/rotor_trim.md).
    phiS : float
        Roll used when ``trim`` is False [rad], > 0 right side down (0: the fixed-control
        solution of earlier versions; a propulsive trim's ``phiS`` reproduces that trim).
    gravity : float
        Gravitational acceleration [m/s^2].
    """

    Nb: int = 4
    R: float = 4.91
    Omega: float = 44.4
    mu: float = 0.3
    CW: float = 0.005
    lock: float = 5.5
    sigma: float = 0.07
    lift_slope: float = 2.0 * math.pi
    cd0: float = 0.01
    rho_air: float = 1.225
    EIflap_nd: float = 0.0106
    EIlag_nd: float = 0.0301
    GJ_nd: float = 0.001473
    km_nd: float = 0.02
    zeta_flap: float = 0.005
    zeta_lag: float = 0.01
    zeta_torsion: float = 0.005
    f_nd: float = 0.01
    h_nd: float = 0.2851
    hub_mass: float = 60.0
    n_flap: int = 3
    n_lag: int = 2
    n_torsion: int = 2
    n_harmonics: int = 12
    trim: bool = True
    theta0: float = 0.0
    theta1c: float = 0.0
    theta1s: float = 0.0
    alphaR: float = 0.0
    phiS: float = 0.0
    gravity: float = 9.80665
    lock_air_density: float = 1.225

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _INT_RANGES:
                lo, hi = _INT_RANGES[f.name]
                if isinstance(value, bool) or not isinstance(value, int):
                    if isinstance(value, float) and value.is_integer():
                        object.__setattr__(self, f.name, int(value))
                        value = int(value)
                    else:
                        raise RotorParameterError(
                            f"{f.name} = {value!r} must be an integer in the valid range {lo}..{hi}"
                        )
                if not lo <= value <= hi:
                    raise RotorParameterError(
                        f"{f.name} = {value} is outside the valid range {lo}..{hi}"
                    )
            elif f.name in _FLOAT_RANGES:
                lo, hi, lo_inc, hi_inc = _FLOAT_RANGES[f.name]
                rng = _format_range(lo, hi, lo_inc, hi_inc)
                try:
                    x = float(value)
                except (TypeError, ValueError):
                    raise RotorParameterError(
                        f"{f.name} = {value!r} is not a number; valid range {rng}"
                    ) from None
                ok = math.isfinite(x)
                ok = ok and (x >= lo if lo_inc else x > lo)
                ok = ok and (x <= hi if hi_inc else x < hi)
                if not ok:
                    raise RotorParameterError(
                        f"{f.name} = {value!r} is outside the valid range {rng}"
                    )
                object.__setattr__(self, f.name, x)
            elif f.name == "trim":
                if not isinstance(value, bool | int):
                    raise RotorParameterError(f"trim = {value!r} must be a Boolean (True/False)")
                object.__setattr__(self, f.name, bool(value))
        c_over_r = self.chord / self.R
        if not 0.0 < c_over_r <= 0.5:
            raise RotorParameterError(
                f"chord/R = sigma*pi/Nb = {c_over_r:g} is outside the valid range (0, 0.5]"
            )

    # ------------------------------------------------------------------ derived quantities
    @property
    def chord(self) -> float:
        """Blade chord ``c = sigma pi R / Nb`` [m]."""
        return self.sigma * math.pi * self.R / self.Nb

    @property
    def chord_nd(self) -> float:
        """Chord over radius ``c / R`` [-]."""
        return self.chord / self.R

    @property
    def m_b(self) -> float:
        """Blade mass per unit length ``3 rho_lock a c R / lock`` [kg/m]."""
        return 3.0 * self.lock_air_density * self.lift_slope * self.chord * self.R / self.lock

    @property
    def blade_mass(self) -> float:
        """Mass of one blade ``m_b R`` [kg]."""
        return self.m_b * self.R

    @property
    def rotor_mass(self) -> float:
        """Mass of all blades ``Nb m_b R`` [kg] (hub excluded)."""
        return self.Nb * self.blade_mass

    @property
    def flap_inertia(self) -> float:
        """Blade flap inertia about the hub ``m_b R^3 / 3`` [kg m^2]."""
        return self.m_b * self.R**3 / 3.0

    @property
    def tip_speed(self) -> float:
        """``Omega R`` [m/s]."""
        return self.Omega * self.R

    @property
    def disk_area(self) -> float:
        """``pi R^2`` [m^2]."""
        return math.pi * self.R**2

    @property
    def weight(self) -> float:
        """Helicopter weight ``CW rho_air pi R^2 (Omega R)^2`` [N]."""
        return self.CW * self.rho_air * self.disk_area * self.tip_speed**2

    @property
    def hub_height(self) -> float:
        """Hub height above the centre of gravity ``h_nd R`` [m]."""
        return self.h_nd * self.R

    @property
    def flat_plate_area(self) -> float:
        """Fuselage equivalent flat-plate area ``f_nd pi R^2`` [m^2]."""
        return self.f_nd * self.disk_area

    @property
    def effective_lock(self) -> float:
        """Lock number at the operating air density ``lock rho_air / rho_lock`` [-]."""
        return self.lock * self.rho_air / self.lock_air_density

    @property
    def nbrev_frequency_hz(self) -> float:
        """Blade passage frequency ``Nb Omega / 2 pi`` [Hz]."""
        return self.Nb * self.Omega / (2.0 * math.pi)
