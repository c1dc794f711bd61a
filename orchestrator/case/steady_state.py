"""Periodic steady state: when have the Nb/rev phasors of the monitored outputs converged?

Each revolution gives one complex phasor per monitored output (:mod:`.harmonics`).  A transient
mode seen once per revolution makes the phasor sequence ``X_k = X_inf + c lam^k`` with a
complex multiplier ``lam`` (modulus: its decay per revolution; angle: its frequency offset from
the harmonic, folded).  The revolution-to-revolution changes ``d_k = X_k - X_{k-1}`` then obey
``d_k = lam d_{k-1}`` and the error left in ``X_k`` is ``d_k lam / (lam - 1)`` (Aitken /
Richardson extrapolation of a geometric sequence, with a complex ratio).

Per channel, ``lam`` is the least-squares fit of ``d_j = lam d_{j-1}`` over the last ``window``
pairs of changes: a windowed rate, not the ratio of the last two changes, which jitters: in
the BO-105 baselines (mu = 0.1, 4 and 5 blades) some channel's two-point ratio was >= 1 on
every one of revolutions 12-41 while all of them decayed, so a two-point test read "not
decaying" throughout and every baseline ran to ``max_revs``.  The complex ratio matters:
an oscillating transient moves the phasor round a circle, its changes are large compared with
its error when ``|lam - 1| >> 1 - |lam|``; the modulus-only estimate ``d |lam| / (1 - |lam|)``
over-states such an error up to 10x (stopping late), the complex one is exact for one mode.

A channel's error estimate is ``max(|d_k|, max(|d_k|, |d_k-1|) |lam| / |1 - lam|)`` for
``|lam| < 1`` and infinite otherwise, relative to its scale; the run has converged when every
channel is within ``rtol`` on ``confirm`` consecutive revolutions.  A slow transient (``|lam|``
close to 1) thus gives a large extrapolated error even when ``d_k`` is small, and is not
mistaken for convergence.  The exception is the noise floor: a change below
``noise_fraction * rtol`` of the scale counts as converged whatever its ratio (round-off and
the interface tolerance do not contract).  The default ``noise_fraction`` 0.01 is the largest
floor that cannot hide an error above ``rtol`` unless the transient decays slower than 0.99 per
revolution (``d lam / (1 - lam) <= rtol`` for ``d = 0.01 rtol`` and ``lam = 0.99``).

A transient slower than a faster one of opposite sign can hide beneath it for some revolutions
(their changes cancel): no test on the data seen so far can tell.  The case runner's
``min_revs`` guards against that (docs/running.md).

The scale of a channel is its phasor's modulus, but at least ``floor_fraction`` times the largest
modulus in its group (a group: channels of one physical unit, e.g. all accelerations), so a
channel that is nearly zero is judged against the size of its group and not against zero.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np


@dataclass
class ConvergenceMonitor:
    """Revolution-to-revolution convergence test with an extrapolated error estimate.

    Parameters
    ----------
    groups : sequence of int
        Group index of each monitored channel (same length as the phasor vectors).
    rtol : float
        Relative tolerance on the change and on the extrapolated error [-], 0 < rtol < 1.
    floor_fraction : float
        A channel's scale is at least this fraction of its group's largest modulus [-], 0..1.
    confirm : int
        Consecutive revolutions that must pass, >= 1.
    noise_fraction : float
        A change below ``noise_fraction * rtol`` of the scale counts as converged whatever its
        contraction ratio [-], 0..1.
    window : int
        Pairs of successive changes in the least-squares fit of the multiplier, >= 1 (1: the
        two-point complex ratio).
    """

    groups: Sequence[int]
    rtol: float = 1e-3
    floor_fraction: float = 0.05
    confirm: int = 3
    noise_fraction: float = 1e-2
    window: int = 4
    history: list[np.ndarray] = field(default_factory=list)
    passed: int = 0
    last_error: float = float("inf")
    last_ratio: float = float("nan")
    errors: list[float] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not 0.0 < self.rtol < 1.0:
            raise ValueError(f"rtol = {self.rtol} is outside the valid range (0, 1)")
        if not 0.0 <= self.floor_fraction <= 1.0:
            raise ValueError(f"floor_fraction = {self.floor_fraction} is outside the valid "
                             "range 0..1")
        if not 0.0 <= self.noise_fraction <= 1.0:
            raise ValueError(f"noise_fraction = {self.noise_fraction} is outside the valid "
                             "range 0..1")
        if self.confirm < 1:
            raise ValueError(f"confirm = {self.confirm} is outside the valid range 1..")
        if self.window < 1:
            raise ValueError(f"window = {self.window} is outside the valid range 1..")
        self.groups = np.asarray(self.groups, dtype=int)

    def _scale(self, phasors: np.ndarray) -> np.ndarray:
        mod = np.abs(phasors)
        scale = mod.copy()
        for g in np.unique(self.groups):
            sel = self.groups == g
            scale[sel] = np.maximum(mod[sel], self.floor_fraction * mod[sel].max())
        return np.where(scale > 0.0, scale, np.finfo(float).tiny)

    def multipliers(self) -> np.ndarray:
        """Fitted complex multiplier per revolution of each channel (NaN before 3 revolutions).

        Least squares of ``d_j = lam d_{j-1}`` over the last ``window`` pairs of changes.
        """
        if len(self.history) < 3:
            return np.full(self.groups.shape, np.nan + 0j)
        recent = np.array(self.history[-(self.window + 2):])
        d = np.diff(recent, axis=0)
        later, earlier = d[1:], d[:-1]
        num = (later * np.conj(earlier)).sum(axis=0)
        den = (np.abs(earlier) ** 2).sum(axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(den > 0.0, num / np.where(den > 0.0, den, 1.0), 0.0)

    def update(self, phasors: np.ndarray) -> bool:
        """Add one revolution's phasors; True when the steady state is reached.

        Sets ``last_error`` (largest extrapolated relative error over the channels; inf until
        three revolutions are known or while a channel does not decay) and ``last_ratio`` (the
        modulus of the fitted multiplier of the channel with that error: its decay per
        revolution).
        """
        x = np.asarray(phasors, dtype=complex)
        if x.shape != self.groups.shape:
            raise ValueError(f"phasors has shape {x.shape}, expected {self.groups.shape}")
        self.history.append(x)
        if len(self.history) < 3:
            self.passed = 0
            return False
        lam = self.multipliers()
        d_last = np.abs(self.history[-1] - self.history[-2])
        d_prev = np.abs(self.history[-2] - self.history[-3])
        d_big = np.maximum(d_last, d_prev)
        scale = self._scale(x)
        modulus = np.abs(lam)
        with np.errstate(divide="ignore", invalid="ignore"):
            extrapolated = np.where(modulus < 1.0, d_big * modulus / np.abs(1.0 - lam), np.inf)
        error = np.maximum(d_last, extrapolated) / scale
        # changes at the noise floor have converged whatever their ratio
        error = np.where(d_big <= self.noise_fraction * self.rtol * scale, d_last / scale,
                         error)
        worst = int(np.argmax(error))
        self.last_error = float(error[worst])
        self.last_ratio = float(modulus[worst])
        self.errors.append(self.last_error)
        self.passed = self.passed + 1 if self.last_error <= self.rtol else 0
        return self.passed >= self.confirm
