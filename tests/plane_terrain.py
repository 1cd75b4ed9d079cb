"""A plane of constant slope as a terrain stack: the closed-form ground of the terrain tests.

``h(u) = R_MOON s (u . g0)`` with ``g0`` the horizontal unit vector of azimuth ``beta`` at
(lat, lon): in the tangent plane at the point ``h = s x`` (``x`` the distance towards ``beta``);
its gradient per metre on ``R_MOON`` is exactly ``s (g0 - (g0 . u) u)`` everywhere. It answers
what a :class:`lunarnav.terrain.stack.TerrainStack` answers (``evaluate``, ``finest_cell``,
``grids``, ``describe``), so a track can be draped on it and a DEM-height or tilt row read it
(tests/test_terrain_drape.py, tests/test_rover_dem.py, tests/test_rover_tilt.py).
"""

import math

import numpy as np

from lunarnav.core import frames
from lunarnav.core.constants import R_MOON


class Plane:
    """A plane of slope ``s`` rising towards azimuth ``beta`` through (lat, lon) at height 0."""

    finest_cell = 40.0
    grids = ()

    def __init__(self, lat, lon, slope, beta):
        C = frames.C_mn(lat, lon)
        self.g0 = math.sin(beta) * C[:, 0] + math.cos(beta) * C[:, 1]
        self.s = slope

    def evaluate(self, u):
        u = np.atleast_2d(u)
        dot = u @ self.g0
        grad = self.s * (self.g0[None, :] - dot[:, None] * u)
        return np.ones(len(u), bool), R_MOON * self.s * dot, grad

    def describe(self):
        return f"a plane of slope {math.degrees(math.atan(self.s)):.1f} deg"
