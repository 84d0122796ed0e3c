"""The compliant shaft element: its work balance is exact, and the torque over a step is affine in the end speed."""

import numpy as np
import pytest

from vehicle.components.shaft import CompliantShaft


@pytest.mark.parametrize("theta", [1.0, 0.5])
def test_work_equals_elastic_energy_plus_damping(theta):
    shaft = CompliantShaft(150.0, 2.0, theta)
    rng = np.random.default_rng(0)
    work, w0 = 0.0, 0.0
    for _ in range(1000):
        dt, w = rng.uniform(1e-3, 2e-2), rng.normal(0.0, 5.0)
        torque = shaft.advance(dt, w0, w)
        work += torque * 0.5 * (w + w0) * dt
        w0 = w
    assert work == pytest.approx(shaft.energy_elastic_J + shaft.energy_damping_J, rel=1e-12)
    assert shaft.energy_damping_J > 0.0


def test_coefficients_give_the_step_torque():
    shaft = CompliantShaft(5000.0, 50.0, 0.5, twist=0.01)
    a, b = shaft.coefficients(0.01, 2.0)
    assert shaft.advance(0.01, 2.0, 3.0) == pytest.approx(a + b * 3.0)
    assert shaft.output_torque() == pytest.approx(5000.0 * shaft.twist + 50.0 * 2.5)  # theta 1/2: the mean speed


@pytest.mark.parametrize("theta", [1.0, 0.5])
def test_the_torque_handed_over_is_the_law_the_step_used(theta):
    """The other side's speed ramps at a and is held over each step: the relative speed runs from -a dt / 2 to
    +a dt / 2 and the twist holds still. The torque handed over is the step's: with the implicit midpoint rule
    (theta = 1/2) the spring's alone, where the damper at the step's end relative speed would add d a dt / 2
    (3.6 N m at the baselines' d = 50 N m s/rad and FTP-75's decelerations); with a backward-Euler body (theta = 1)
    the damper acts at the end speed over the step, and that is what is handed over."""
    k, d, a, dt = 5000.0, 50.0, -14.5, 0.01
    shaft = CompliantShaft(k, d, theta, twist=-0.002)
    for _ in range(100):
        used = shaft.advance(dt, -a * dt / 2.0, a * dt / 2.0)
    assert shaft.twist == pytest.approx(-0.002, abs=1e-15)
    assert shaft.output_torque() == pytest.approx(k * shaft.twist + (d * a * dt / 2.0 if theta == 1.0 else 0.0),
                                                  abs=1e-12)
    assert used == pytest.approx(shaft.output_torque(), abs=1e-12)  # the step's torque at the still twist
