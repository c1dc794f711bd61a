"""Nb/rev phasors of sampled periodic signals.

A signal sampled at ``n`` equal steps over one revolution is analysed with the discrete Fourier
sum at the blade-passage harmonic ``Nb``: with ``x_k`` at ``t_k = t_0 + k T/n``,
``X = (2/n) sum_k x_k exp(-j Nb 2 pi k/n)`` is exact for a signal made of harmonics below
``n/2`` per revolution, so that ``x(t) = Re(X exp(j Nb Omega (t - t_0)))`` + other harmonics.
Its modulus is the amplitude (half the peak-to-peak of a pure sine).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


def harmonic_phasors(samples: np.ndarray, harmonic: int) -> np.ndarray:
    """Complex phasors of harmonic ``harmonic`` per revolution, one per column.

    Parameters
    ----------
    samples : numpy.ndarray
        Shape ``(n, m)`` (or ``(n,)``): ``n`` equally spaced samples covering exactly one
        revolution (the sample at the revolution's end excluded), ``m`` signals, any unit.
    harmonic : int
        Harmonic number per revolution (``Nb`` for the blade-passage frequency), ``1 <= harmonic
        < n/2``.

    Returns
    -------
    numpy.ndarray
        Complex, shape ``(m,)`` (or scalar): amplitude and phase, in the signals' unit.
    """
    x = np.asarray(samples, dtype=float)
    n = x.shape[0]
    if not 1 <= harmonic < n / 2:
        raise ValueError(f"harmonic = {harmonic} is outside the valid range 1..{(n - 1) // 2} "
                         f"for {n} samples per revolution")
    kernel = np.exp(-2j * np.pi * harmonic * np.arange(n) / n) * (2.0 / n)
    return kernel @ x


@lru_cache(maxsize=16)
def _drift_free_kernel(n: int, harmonic: int) -> np.ndarray:
    """Row of the least-squares pseudo-inverse giving ``X`` of :func:`drift_free_phasors`."""
    theta = 2.0 * np.pi * np.arange(n) / n
    columns = [np.ones(n), theta / (2.0 * np.pi)]
    for m in range(1, int((n / 2 - 1) // harmonic) + 1):
        columns += [np.cos(m * harmonic * theta), np.sin(m * harmonic * theta)]
    pinv = np.linalg.pinv(np.array(columns).T)
    kernel = pinv[2] - 1j * pinv[3]
    kernel.flags.writeable = False
    return kernel


def drift_free_phasors(samples: np.ndarray, harmonic: int) -> np.ndarray:
    """Phasors of harmonic ``harmonic`` per revolution with a linear drift removed.

    The samples over one revolution are fitted by least squares with a constant, a linear
    drift and every multiple of ``harmonic`` below the Nyquist rate (``m harmonic < n/2``);
    the phasor is the fitted ``harmonic``/rev term.  For a signal made of those multiples
    (a periodic steady state, including the aliases of higher harmonics, which fall onto the
    same multiples) it equals :func:`harmonic_phasors` exactly; a slow transient (a rigid-body
    or suspension mode decaying over many revolutions, nearly linear over one) no longer
    leaks into the bin as a sawtooth would.  Same conventions as :func:`harmonic_phasors`;
    needs ``n >= 4 harmonic`` samples.
    """
    x = np.asarray(samples, dtype=float)
    n = x.shape[0]
    if not (1 <= harmonic and 4 * harmonic <= n):
        raise ValueError(f"harmonic = {harmonic} is outside the valid range 1..{n // 4} "
                         f"for {n} samples per revolution")
    return _drift_free_kernel(n, harmonic) @ x


def continuous_acceleration_phasors(samples: np.ndarray, harmonic: int, omega: float,
                                    kind: str = "velocity") -> np.ndarray:
    """Phasors of the continuous acceleration at ``harmonic`` per revolution from velocity or
    displacement samples: ``j h omega V`` or ``-(h omega)^2 X`` [the samples' unit per s or
    per s^2], ``h = harmonic``.

    A velocity and a displacement stay continuous when a held input jumps at a communication
    point, so the phasors of their samples are the continuous signals' up to aliasing; an
    acceleration sample carries the jump.  The aliasing of the held input's staircase
    (harmonics near ``n +- h`` per revolution at ``n`` samples per revolution) is ``n/h`` times
    smaller, relative to the ``h``/rev content, in displacement samples than in velocity
    samples, which is why the summaries prefer displacements.  A displacement, though,
    carries the slow transients (suspension, rigid body) ``(h omega / omega_slow)^2`` times
    more strongly than the acceleration, so its phasor is taken drift-free
    (:func:`drift_free_phasors`); the velocity's with the plain DFT.  Same array conventions
    as :func:`harmonic_phasors`; ``omega`` is the rotor speed [rad/s].

    Raises
    ------
    ValueError
        ``kind`` is not ``"velocity"`` or ``"displacement"``.
    """
    w = harmonic * omega
    if kind == "velocity":
        return 1j * w * harmonic_phasors(samples, harmonic)
    if kind == "displacement":
        return -(w * w) * drift_free_phasors(samples, harmonic)
    raise ValueError(f"kind = {kind!r} is not one of 'velocity', 'displacement'")
