"""Layout of the constants vector shared by the numpy and the numba kernels."""

from __future__ import annotations

CONST_NAMES: tuple[str, ...] = (
    "mu", "inflow", "theta0", "theta1c", "theta1s", "gx_nd", "gy_nd", "gz_nd",
    "aero_factor", "chord_nd", "cd0_over_a", "km2", "EIy", "EIz", "GJ",
    "inv_velocity", "inv_rate", "inv_acceleration", "inv_angular_acceleration",
    "force_scale", "moment_scale", "reverse_flow_cut",
)
"""Layout of ``consts``: flight condition (mu, lambda, controls [rad], gravity / (Omega^2 R) in
H), aerodynamic factor ``A = gamma_eff / 6`` [-], ``c/R``, ``cd0/a``, ``km^2``, stiffnesses
EI_flap, EI_lag, GJ over ``m_b Omega^2 R^4``, scales 1/(Omega R) [s/m], 1/Omega [s],
1/(Omega^2 R) [s^2/m], 1/Omega^2 [s^2], and load scales ``m_b Omega^2 R^2`` [N],
``m_b Omega^2 R^3`` [N m]; ``reverse_flow_cut`` 1.0: lift-type terms integrated over the
forward-flow part of the span with cut weights (default), 0.0: Gauss weights times the step
``U_T > 0`` at each point (the plain rule, kept for comparison)."""

N_CONSTS: int = len(CONST_NAMES)
"""Length of ``consts`` [-]."""
