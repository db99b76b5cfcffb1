"""The single-point tyre: a radial spring-damper under the wheel centre.

The reference tyre of the closed-form quarter car and of the IRI's golden car.
It has no contact patch, so it follows every road detail (no enveloping); the
study's multi-element tyre replaces it for the road-resolution runs. Here it
validates the pybullet vehicle against the analytic two-degree-of-freedom
response, where both use the same linear tyre.
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass
class ContactForces:
    """What a tyre model returns each step.

    Attributes
    ----------
    force_world_N, torque_world_Nm : ndarray, shape (3,)
        Force on the wheel at its centre and moment about the centre, world axes.
    fz_N : float
        Normal load (the wheel-force transducer's Fz).
    in_contact : bool
    """

    force_world_N: np.ndarray
    torque_world_Nm: np.ndarray
    fz_N: float
    in_contact: bool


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


class TyreOnRoad:
    """A road-reading tyre model bound to its road, with the vehicles' step interface.

    The vehicles call ``step(dt, position, rotation, velocity, angular_velocity)``
    and read ``radius_m``; :class:`roadtex.vehicle.tyre.Tyre` takes the road on
    every call instead. The last full result is kept in :attr:`last` for the
    wheel-force-transducer channels.
    """

    def __init__(self, tyre, road):
        self.tyre, self.road = tyre, tyre.prepare_road(road)
        self.radius_m = float(tyre.params.unloaded_radius_m)
        self.last = None

    def step(self, dt: float, position_m, rotation, velocity_m_s, angular_velocity_rad_s) -> ContactForces:
        f = self.tyre.step(dt, position_m, rotation, velocity_m_s, angular_velocity_rad_s, self.road)
        self.last = f
        return ContactForces(np.asarray(f.force_world_N), np.asarray(f.torque_world_N_m), float(f.fz_N),
                             bool(f.in_contact))
