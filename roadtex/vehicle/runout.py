"""Radial run-out of a tyre: its radius at the contact varies with the wheel's angle.

A run-out is the tyre's radius change at the contact as a function of the
wheel angle ``theta`` (the angle the hub's encoder reads, ``<wheel>_angle_rad``
of a run series), by wheel order::

    dr(theta) = sum_k a_k cos(k theta) + b_k sin(k theta)

(order 1: an eccentric mounting or carcass; order 2: an oval tyre). Its
wavelengths (a circumference and a half, 2.4 and 1.2 m here) are much longer
than the contact patch (0.1 m), so the tyre with a run-out rides as the round
tyre whose centre is lowered by ``dr`` along the wheel's radial plane
(:class:`RunoutTyre`): the contact sees a larger radius as a road raised by as
much. What that leaves out: the rolling-radius change along the patch (a
longitudinal force variation of order ``dr / r`` of the slip stiffness times
the speed's share, small when free rolling) and, in the transducer's moments,
the arm change (the inner tyre reports them about the lowered centre: ``dr``
times Fx or Fy, under 0.1 N m per millimetre; the moment applied to the wheel
is moved back to its centre).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from roadtex.vehicle.contact import ContactForces

__all__ = ["MAX_RUNOUT_M", "RadialRunout", "RunoutTyre"]

#: A sanity limit on one order's coefficient (a tyre 5 mm out of round is not one a test trailer runs on).
MAX_RUNOUT_M = 0.005


@dataclasses.dataclass(frozen=True)
class RadialRunout:
    """``dr(theta) = sum_k a_k cos(k theta) + b_k sin(k theta)``, m; ``coefficients_m[k - 1] = (a_k, b_k)``."""

    coefficients_m: tuple

    def __post_init__(self):
        coeffs = tuple((float(a), float(b)) for a, b in self.coefficients_m)
        if not coeffs or not all(math.isfinite(v) and abs(v) < MAX_RUNOUT_M for pair in coeffs for v in pair):
            raise ValueError(f"run-out coefficients must be finite pairs (a_k, b_k) under {MAX_RUNOUT_M} m, got "
                             f"{self.coefficients_m!r}")
        object.__setattr__(self, "coefficients_m", coeffs)

    @classmethod
    def from_orders(cls, amplitudes_m: Sequence[float], phases_rad: Sequence[float]) -> RadialRunout:
        """From per-order amplitudes and phases: ``A_k cos(k theta - phi_k)``."""
        return cls(tuple((a * math.cos(p), a * math.sin(p)) for a, p in zip(amplitudes_m, phases_rad)))

    def radius_change_m(self, theta_rad):
        th = np.asarray(theta_rad, dtype=np.float64)
        return sum(a * np.cos(k * th) + b * np.sin(k * th) for k, (a, b) in enumerate(self.coefficients_m, 1))

    def rate_m_per_rad(self, theta_rad):
        th = np.asarray(theta_rad, dtype=np.float64)
        return sum(k * (b * np.cos(k * th) - a * np.sin(k * th)) for k, (a, b) in enumerate(self.coefficients_m, 1))

    def amplitudes_m(self) -> list[float]:
        return [math.hypot(a, b) for a, b in self.coefficients_m]


def _radial_up(rotation) -> np.ndarray:
    """The wheel plane's upward radial direction: world up less its part along the spin axis."""
    ey = np.asarray(rotation, dtype=np.float64)[:, 1]
    up = np.array([0.0, 0.0, 1.0]) - ey[2] * ey
    return up / np.linalg.norm(up)


class RunoutTyre:
    """A tyre (the vehicles' step interface, :mod:`roadtex.vehicle.contact`) with a radial run-out.

    The wheel angle is integrated from the spin rate the vehicle passes with
    pybullet's semi-implicit Euler step (the angle after a step is the angle
    before it plus the step times the new rate), from ``start_angle_rad``, the
    wheel joint's angle at the first step. The rate is the wheel's absolute
    spin, so the angle also carries the body's pitch (milliradians over a run:
    a negligible phase error against the joint angle the encoder logs). Each
    step the inner tyre gets the centre lowered by ``dr`` at the mid-step angle
    (the vehicles pass the mid-step position) and the centre's velocity less
    ``d(dr)/dt``; the moment it returns is moved back to the wheel centre.
    One wrapper serves one run: :meth:`settle` (the vehicles call it at the
    start of a run) restarts the angle.
    """

    def __init__(self, tyre, runout: RadialRunout, start_angle_rad: float = 0.0):
        self.tyre, self.runout = tyre, runout
        self.radius_m = tyre.radius_m
        self._start = self._theta = float(start_angle_rad)
        self._started = False

    def __getattr__(self, name):
        # settle only where the inner tyre has it: the vehicles test for it with hasattr.
        if name == "settle" and hasattr(self.tyre, "settle"):
            return self._settle
        raise AttributeError(name)

    @property
    def last(self):
        return getattr(self.tyre, "last", None)

    @property
    def road(self):
        """The inner tyre's prepared road (the run reports its lookups)."""
        return self.tyre.road

    def _shifted(self, position, rotation, theta):
        up = _radial_up(rotation)
        return np.asarray(position, dtype=np.float64) - float(self.runout.radius_change_m(theta)) * up, up

    def _back(self, f: ContactForces, shift: np.ndarray) -> ContactForces:
        # The force acts at the shifted centre: its moment about the wheel centre gains shift x F.
        torque = np.asarray(f.torque_world_Nm) + np.cross(shift, np.asarray(f.force_world_N))
        return ContactForces(np.asarray(f.force_world_N), torque, f.fz_N, f.in_contact)

    def _settle(self, position_m, rotation) -> ContactForces:
        self._theta, self._started = self._start, False
        pos, _ = self._shifted(position_m, rotation, self._theta)
        return self._back(self.tyre.settle(pos, rotation), pos - np.asarray(position_m, dtype=np.float64))

    def step(self, dt: float, position_m, rotation, velocity_m_s, angular_velocity_rad_s) -> ContactForces:
        spin = float(np.dot(np.asarray(angular_velocity_rad_s, dtype=np.float64),
                            np.asarray(rotation, dtype=np.float64)[:, 1]))
        if self._started:
            self._theta += dt * spin
        self._started = True
        theta = self._theta + 0.5 * dt * spin
        pos, up = self._shifted(position_m, rotation, theta)
        vel = np.asarray(velocity_m_s, dtype=np.float64) - float(self.runout.rate_m_per_rad(theta)) * spin * up
        f = self.tyre.step(dt, pos, rotation, vel, angular_velocity_rad_s)
        return self._back(f, pos - np.asarray(position_m, dtype=np.float64))
