"""The powertrain's physical laws, each written once: the forward models (the components, step by step) and the
backward one (the quasi-static mode, over arrays of intervals) use the same functions.

* :class:`RoadLoad`: aerodynamic drag rho Cd A v|v| / 2, rolling resistance Crr m g cos(grade) against the motion,
  grade m g sin(grade); its work over an interval of linear speed, exact.
* :func:`through_stage`, :func:`into_stage`: a constant efficiency applied on the power's way.
* :func:`engagement`, :func:`engagement_speed`: the launch clutch's capacity rising with the engine speed
  (smoothstep) and its inverse.
* :func:`next_gear`: the six-speed's shift schedule.

Every function takes floats (the components) or numpy arrays (the quasi-static mode) alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from cvt_fmu.constants import RPM

__all__ = ["RoadLoad", "through_stage", "into_stage", "engagement", "engagement_speed", "next_gear", "GEARS"]

GEARS = 6  # the stepped automatic's gears


def _where(condition: Any, a: Any, b: Any) -> Any:
    return np.where(condition, a, b) if isinstance(condition, np.ndarray) else (a if condition else b)


@dataclass(frozen=True)
class RoadLoad:
    """The road load of a car: mass [kg], drag area Cd A [m^2], air density [kg/m^3], rolling resistance
    coefficient, gravity [m/s^2], grade [rad] (positive uphill)."""

    mass_kg: float
    drag_area_m2: float
    air_density_kg_m3: float
    rolling_resistance: float
    gravity_m_s2: float
    grade_rad: float = 0.0

    def aero_N(self, v: Any) -> Any:
        """Aerodynamic drag [N] at speed v [m/s], against the motion."""
        return 0.5 * self.air_density_kg_m3 * self.drag_area_m2 * v * abs(v)

    @property
    def rolling_N(self) -> float:
        """Rolling resistance [N], against the motion (Coulomb: it also holds a car at rest)."""
        return self.rolling_resistance * self.mass_kg * self.gravity_m_s2 * math.cos(self.grade_rad)

    @property
    def grade_N(self) -> float:
        """Force of the grade [N], against the motion uphill."""
        return self.mass_kg * self.gravity_m_s2 * math.sin(self.grade_rad)

    def force_N(self, v: Any) -> Any:
        """The road load [N] at a steady speed v [m/s] (v >= 0): drag, grade and rolling resistance while moving."""
        return self.aero_N(v) + self.grade_N + self.rolling_N * (v > 0.0)

    def interval_energies_J(self, v0: np.ndarray, v1: np.ndarray, dt: np.ndarray) -> dict[str, np.ndarray]:
        """The work [J] of drag, rolling resistance and grade over intervals of ``dt`` [s] in which the speed
        runs linearly from v0 to v1 (>= 0): the exact integrals, drag rho Cd A dt (v0 + v1)(v0^2 + v1^2) / 8."""
        dist = 0.5 * (v0 + v1) * dt
        return {"aero": 0.5 * self.air_density_kg_m3 * self.drag_area_m2 * dt * (v0 + v1) * (v0**2 + v1**2) / 4.0,
                "rolling": self.rolling_N * dist, "grade": self.grade_N * dist}


def through_stage(x: Any, forward: Any, efficiency: float) -> Any:
    """What a stage of constant efficiency passes on of ``x`` (a torque or a power at its input): x times the
    efficiency where the power flows forward (``forward``), x divided by it where it flows back."""
    return _where(forward, x * efficiency, x / efficiency)


def into_stage(y: Any, forward: Any, efficiency: float) -> Any:
    """What a stage of constant efficiency takes in for ``y`` at its output: the inverse of
    :func:`through_stage`."""
    return _where(forward, y / efficiency, y * efficiency)


def engagement(speed_rad_s: float, start_rpm: float, full_rpm: float) -> float:
    """The launch clutch's engagement, 0 to 1, at the engine speed: smoothstep q^2 (3 - 2 q) of
    q = (w - w_start) / (w_full - w_start), limited to [0, 1]."""
    q = min(max((speed_rad_s - start_rpm * RPM) / ((full_rpm - start_rpm) * RPM), 0.0), 1.0)
    return q * q * (3.0 - 2.0 * q)


def engagement_speed(e: np.ndarray, start_rpm: float, full_rpm: float) -> np.ndarray:
    """The engine speed [rad/s] at which the engagement is ``e`` (array, limited to [0, 1]): the inverse of
    :func:`engagement`, q = 1/2 - sin(asin(1 - 2 e) / 3)."""
    q = 0.5 - np.sin(np.arcsin(1.0 - 2.0 * np.clip(e, 0.0, 1.0)) / 3.0)
    return (start_rpm + q * (full_rpm - start_rpm)) * RPM


def next_gear(gear: int, since_s: float, speed_rad_s: float, pedal: float, p: dict,
              upshift_speed_rad_s: float | None = None) -> int:
    """The gear (1 to :data:`GEARS`) the shift schedule selects from ``gear``, held ``since_s`` [s], at the input
    speed [rad/s] and the pedal (0 to 1): up above upshift_rpm + upshift_rpm_per_pedal pedal, down below
    downshift_rpm + downshift_rpm_per_pedal pedal, after at least ``min_gear_time_s`` in a gear (``p``: the
    transmission's parameters). ``upshift_speed_rad_s``: the speed the upshift's test reads, if not the input speed
    (the quasi-static mode's interval: its start's where that is higher than its mean)."""
    if since_s < p["min_gear_time_s"]:
        return gear
    up_speed = speed_rad_s if upshift_speed_rad_s is None else upshift_speed_rad_s
    if gear < GEARS and up_speed > (p["upshift_rpm"] + p["upshift_rpm_per_pedal"] * pedal) * RPM:
        return gear + 1
    if gear > 1 and speed_rad_s < (p["downshift_rpm"] + p["downshift_rpm_per_pedal"] * pedal) * RPM:
        return gear - 1
    return gear
