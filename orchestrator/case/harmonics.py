"""Nb/rev phasors of sampled periodic signals.

A signal sampled at ``n`` equal steps over one revolution is analysed with the discrete Fourier
sum at the blade-passage harmonic ``Nb``: with ``x_k`` at ``t_k = t_0 + k T/n``,
``X = (2/n) sum_k x_k exp(-j Nb 2 pi k/n)`` is exact for a signal made of harmonics below
``n/2`` per revolution, so that ``x(t) = Re(X exp(j Nb Omega (t - t_0)))`` + other harmonics.
Its modulus is the amplitude (half the peak-to-peak of a pure sine).
"""

from __future__ import annotations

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


def continuous_acceleration_phasors(velocity_samples: np.ndarray, harmonic: int,
                                    omega: float) -> np.ndarray:
    """Phasors of the continuous acceleration at ``harmonic`` per revolution from velocity
    samples: ``j harmonic omega V`` [the velocities' unit per s].

    A velocity stays continuous when a held input jumps at a communication point (its slope
    jumps), so the phasor of its samples is the continuous signal's; an acceleration sample
    carries the jump.  Same array conventions as :func:`harmonic_phasors`; ``omega`` is the
    rotor speed [rad/s].
    """
    return 1j * harmonic * omega * harmonic_phasors(velocity_samples, harmonic)
