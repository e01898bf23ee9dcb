"""The ground motion of an earthquake as functions of simulated time: the displacement, velocity and
acceleration [m, m/s, m/s²] that the bridge supports and the approach track follow.

Pure numpy (no solver): the scenario builds its drives before any Exudyn system exists, and the
Exudyn joints and coordinate constraints of :mod:`bridges.seismic` read them in their user
functions.
"""
from __future__ import annotations

import copy

import numpy as np

from .ground_motion import GroundMotion


class GroundDrive:
    """Ground displacement, velocity and acceleration [m, m/s, m/s²] of a motion as functions of
    simulated time, the record starting at ``t_start`` [s].

    The record is first made to start and end at rest (:meth:`GroundMotion.processed`: cosine
    taper, polynomial baseline with v(end) = 0); between samples the acceleration is linear and
    velocity and displacement are its exact integrals, so the three agree at every time — before
    the record the ground is at rest at 0, after it at rest at the final displacement, with no
    step in velocity or acceleration at either end."""

    def __init__(self, motion: GroundMotion, t_start: float = 0.0) -> None:
        self.motion = motion.processed()   #: the processed record the drive follows
        self.vel, self.disp = self.motion.integrated()
        self.acc = self.motion.acc
        self.t = self.motion.t + t_start
        self.t_start = t_start
        self.pga = self.motion.pga     #: peak ground acceleration per component [m/s²]
        self.enabled = True            #: False holds the ground at rest (static solutions)

    @property
    def t_end(self) -> float:
        """Time [s] when the record ends (the ground stands still from then on)."""
        return float(self.t[-1])

    def delayed(self, delay: float) -> "GroundDrive":
        """The same motion arriving ``delay`` [s] later (wave passage to a farther support)."""
        out = copy.copy(self)
        out.t, out.t_start = self.t + delay, self.t_start + delay
        return out

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(displacement, velocity, acceleration), each (x, y, z) [m, m/s, m/s²], at time t [s]."""
        zero = np.zeros(3)
        if not self.enabled or t <= self.t[0]:
            return zero, zero, zero
        if t >= self.t[-1]:
            return self.disp[-1].copy(), zero, zero
        i = min(int(np.searchsorted(self.t, t, side="right")) - 1, len(self.t) - 2)
        tau, h = t - self.t[i], self.t[i + 1] - self.t[i]
        a0, jerk = self.acc[i], (self.acc[i + 1] - self.acc[i]) / h
        acc = a0 + jerk * tau
        vel = self.vel[i] + a0 * tau + jerk * tau**2 / 2
        disp = self.disp[i] + self.vel[i] * tau + a0 * tau**2 / 2 + jerk * tau**3 / 6
        return disp, vel, acc

    def displacement(self, t: float) -> np.ndarray:
        """(x, y, z) [m] at time t [s]."""
        return self.state(t)[0]

    def velocity(self, t: float) -> np.ndarray:
        """(vx, vy, vz) [m/s] at time t [s]."""
        return self.state(t)[1]

    def acceleration(self, t: float) -> np.ndarray:
        """(ax, ay, az) [m/s²] at time t [s]: the processed record, linear between samples."""
        return self.state(t)[2]
