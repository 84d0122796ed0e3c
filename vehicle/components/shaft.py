"""The compliant shaft: one torsional spring-damper element with its energy bookkeeping, used by every component
that has one (the clutch's damper, the baseline transmissions' output shaft; the CVT's is in its C kernel).

Over a step the twist follows the trapezoidal rule in the relative speed w_rel = w_drive - w_driven, the spring
acts at the mid-step twist and the damper at the speed w_d = theta w_rel + (1 - theta) w_rel0 (theta = 1 with a
backward-Euler body, 1/2 with the implicit midpoint rule), so that the torque over the step is affine in the end
speed, T = a + b w_rel, and the work balance is exact: T w_rel,mid dt = change of elastic energy + damping loss.

What the shaft hands the other side for its next step (:meth:`CompliantShaft.output_torque`) is the spring at the
step's end twist and the damper at the speed it acted at over the step (w_d), so that the other side receives the
torque law the step used. The other side's speed is an input held since the step began: in a steady ramp of
acceleration a the twist holds still while the relative speed runs from -a dt / 2 to +a dt / 2 over each step, so
with theta = 1/2 the damper acts at zero, and a damper evaluated at the end instead handed over d a dt / 2 that the
step had not used (the baselines' output shaft: 3.8 N m of engine braking too many in FTP-75's decelerations at 10 ms
with d = 50 N m s/rad; the brakes and the engine answered it, and the baselines' fuel was 0.2-1.4 % below the 2 ms
runs'). With theta = 1 (the clutch's damper, and the CVT kernel's shaft) the step's damper acts at the end speed.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["CompliantShaft"]


@dataclass
class CompliantShaft:
    """Spring (stiffness [N m/rad]) and damper (damping [N m s/rad]) in parallel; ``damper_weight`` is theta."""

    stiffness: float
    damping: float
    damper_weight: float = 1.0
    twist: float = 0.0
    energy_damping_J: float = 0.0
    damper_speed: float = 0.0  # [rad/s]: w_d of the last step; before a step, the relative speed at the start

    def coefficients(self, dt: float, w_rel0: float) -> tuple[float, float]:
        """(a, b) of the torque over a step of dt [s], T = a + b w_rel, from the relative speed w_rel0 at its start."""
        k, d, theta = self.stiffness, self.damping, self.damper_weight
        return k * self.twist + (k * dt / 4.0 + d * (1.0 - theta)) * w_rel0, k * dt / 4.0 + d * theta

    def advance(self, dt: float, w_rel0: float, w_rel: float) -> float:
        """Take the step that ends at the relative speed w_rel; returns the torque over the step [N m]."""
        a, b = self.coefficients(dt, w_rel0)
        torque = a + b * w_rel
        self.damper_speed = self.damper_weight * w_rel + (1.0 - self.damper_weight) * w_rel0
        self.energy_damping_J += self.damping * self.damper_speed * 0.5 * (w_rel + w_rel0) * dt
        self.twist += dt * 0.5 * (w_rel + w_rel0)
        return torque

    def output_torque(self) -> float:
        """The torque [N m] handed to the other side for its next step: the spring at the present twist, the damper
        at the speed it acted at over the last step (module docstring)."""
        return self.stiffness * self.twist + self.damping * self.damper_speed

    @property
    def energy_elastic_J(self) -> float:
        """Elastic energy of the spring [J]."""
        return 0.5 * self.stiffness * self.twist ** 2
