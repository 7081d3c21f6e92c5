"""A drifting trajectory: the POS error of a drive as a smooth function of GPS time.

The vehicle's position error is a shift that wanders slowly (a mean offset plus two long
waves per axis), plus a ramp over an outage zone (GNSS lost under trees or between tall
buildings: the error changes faster there), plus a slow heading error that turns the scan
about the vehicle. A point scanned at time t moves as the vehicle's pose at t was wrong:
p' = c(t) + R(θ(t))·(p − c(t)) + s(t), with c(t) the vehicle's true position.
"""
import math

import numpy as np

from ..transform import Affine
from .lidar import SPEED, Track


class Drift:
    """The error of one drive, drawn from a seed; distances are metres driven (SPEED·t)."""

    def __init__(self, trajectory, seed, error_max=1.2, heading_max_deg=0.05,
                 outage=(0.6, 150.0, 0.3)):
        rng = np.random.default_rng([seed, 15])
        # the simulator's own track: a winding trajectory has thousands of vertices, which
        # shapely's interpolation would walk for every point
        self.track = Track(trajectory)
        heading = rng.uniform(0, 2 * math.pi)
        self.mean = 0.6 * error_max * np.array([math.cos(heading), math.sin(heading)])
        # two waves per axis, long against a segment, so the drift is smooth along the drive
        self.waves = [(0.15 * error_max * rng.uniform(0.7, 1.0), rng.uniform(500, 1200),
                       rng.uniform(0, 2 * math.pi)) for _ in range(4)]
        self.heading = (math.radians(heading_max_deg), rng.uniform(800, 1600),
                        rng.uniform(0, 2 * math.pi))
        start, self.outage_length, change = outage
        self.outage_start = start * trajectory.length
        turn = rng.uniform(0, 2 * math.pi)
        self.outage_change = change * np.array([math.cos(turn), math.sin(turn)])

    def shift(self, t):
        """The position error (n, 2) at GPS times t."""
        d = SPEED * np.asarray(t, float)
        s = np.tile(self.mean, (d.size, 1))
        for k, (amp, length, phase) in enumerate(self.waves):
            s[:, k % 2] += amp * np.sin(2 * math.pi * d / length + phase)
        u = np.clip((d - self.outage_start) / self.outage_length, 0.0, 1.0)
        s += (u * u * (3 - 2 * u))[:, None] * self.outage_change   # smoothstep ramp
        return s

    def angle(self, t):
        amp, length, phase = self.heading
        return amp * np.sin(2 * math.pi * SPEED * np.asarray(t, float) / length + phase)

    def vehicle(self, t):
        """The vehicle's true position (n, 2) at GPS times t."""
        d = np.clip(SPEED * np.asarray(t, float), 0.0, self.track.length)
        return self.track.at(d)[0]

    def error(self, x, y, t):
        """Point-cloud coordinates of true points (x, y) scanned at times t."""
        c, s, th = self.vehicle(t), self.shift(t), self.angle(t)
        dx, dy = np.asarray(x, float) - c[:, 0], np.asarray(y, float) - c[:, 1]
        cos, sin = np.cos(th), np.sin(th)
        return c[:, 0] + cos * dx - sin * dy + s[:, 0], c[:, 1] + sin * dx + cos * dy + s[:, 1]

    def correction(self, t):
        """The affine that maps point-cloud coordinates at GPS time t back to the truth."""
        c, s, th = self.vehicle([t])[0], self.shift([t])[0], float(self.angle([t])[0])
        err = Affine.similarity(1.0, math.degrees(th), s[0], s[1], about=c)
        return err.inverse()
