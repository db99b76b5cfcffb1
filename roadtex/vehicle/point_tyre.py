"""The single-point tyre: a radial spring-damper under the wheel centre.

The reference tyre of the closed-form quarter car and of the IRI's golden car.
It has no contact patch, so it follows every road detail (no enveloping); the
study's multi-element tyre replaces it for the road-resolution runs. Here it
validates the pybullet vehicle against the analytic two-degree-of-freedom
response, where both use the same linear tyre.
"""

from __future__ import annotations

import numpy as np

from roadtex.vehicle.contact import ContactForces


class PointFollowerTyre:
    """Linear radial spring-damper at the road point under the wheel centre.

    Parameters
    ----------
    radius_m : float
        Unloaded radius.
    stiffness_N_per_m, damping_Ns_per_m : float
        Vertical stiffness and damping.
    road : object
        Anything with ``height(x, y)`` in metres (e.g. :class:`roadtex.vehicle.road_surface.RoadSurface`).
    """

    def __init__(self, radius_m: float, stiffness_N_per_m: float, damping_Ns_per_m: float, road):
        if radius_m <= 0 or stiffness_N_per_m <= 0 or damping_Ns_per_m < 0:
            raise ValueError("radius and stiffness must be positive, damping non-negative")
        self.radius_m, self.k, self.c, self.road = radius_m, stiffness_N_per_m, damping_Ns_per_m, road
        self._last_road_z: float | None = None

    def step(self, dt: float, position_m, rotation, velocity_m_s, angular_velocity_rad_s) -> ContactForces:
        p = np.asarray(position_m, dtype=np.float64)
        v = np.asarray(velocity_m_s, dtype=np.float64)
        if not (np.isfinite(p).all() and np.isfinite(v).all()):
            raise FloatingPointError(f"non-finite wheel state: position {p}, velocity {v}")
        z_road = float(np.asarray(self.road.height(np.array([p[0]]), np.array([p[1]])))[0])
        # The road's vertical speed under a moving wheel, by difference over the step.
        dz_road = 0.0 if self._last_road_z is None or dt <= 0 else (z_road - self._last_road_z) / dt
        self._last_road_z = z_road
        deflection = self.radius_m - (p[2] - z_road)
        if deflection <= 0:
            return ContactForces(np.zeros(3), np.zeros(3), 0.0, False)
        fz = max(self.k * deflection - self.c * (v[2] - dz_road), 0.0)
        return ContactForces(np.array([0.0, 0.0, fz]), np.zeros(3), fz, True)
