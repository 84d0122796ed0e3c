"""Baseline transmissions with the CVT FMU's ports: an ideal (lossless) CVT and a stepped automatic.

Both are a lossless or constant-efficiency ratio r = omega_out / omega_in between an input inertia and a
compliant output shaft (the same ports and causality as the CVT FMU: input torque in, input speed out; load
speed in, output torque out):

    J w_in' = T_in - T_shaft r / eta^(+-1),   phi' = r w_in - w_load,   T_shaft = k phi + d phi'

mode 0, ideal CVT: r follows the ratio command through a first-order lag, efficiency 1.
mode 1, stepped automatic: six fixed ratios with a constant gear efficiency; a shift schedule in engine speed
and pedal (upshift above n_up = up0 + up1 pedal, downshift below n_down = down0 + down1 pedal, at least
``min_gear_time_s`` in a gear), the ratio changing linearly over ``shift_time_s``.
Each step is the implicit midpoint rule for the speed and the twist (the shaft of vehicle/components/shaft.py with its
damper at the mid-step speed) with the ratio at its mid-step value (one linear equation); every power is taken at
the mid-step speeds, which makes the energy balance exact: input = output + gear loss + shaft damping + change of
kinetic and elastic energy.
"""

from __future__ import annotations

import math

from cvt_fmu.schema import Input, Interface, Output, Parameter

from .component import Component
from .laws import GEARS, next_gear, through_stage
from .shaft import CompliantShaft

__all__ = ["Transmission", "SIX_SPEED_RATIOS"]

SIX_SPEED_RATIOS = (4.148, 2.370, 1.556, 1.155, 0.859, 0.686)  # Ford 6F35 (input over output speed)


def _gear(k):
    return Parameter(f"gear_{k}", SIX_SPEED_RATIOS[k - 1], "1", f"Gear {k} reduction (input over output speed)",
                     min=0.0, max=100.0, min_open=True)


class Transmission(Component):
    """Ideal-CVT or six-speed automatic (``mode``)."""

    description = "Baseline transmission: ideal (lossless) CVT or six-speed stepped automatic"
    interface = Interface(
        parameters=(
            Parameter("mode", 0, "1", "0 ideal CVT (ratio from the command), 1 stepped automatic (shift schedule)",
                      choices=(0, 1)),
            Parameter("input_inertia_kg_m2", 0.1, "kg.m2", "Inertia of the transmission, referred to its input shaft",
                      min=0.0, max=100.0, min_open=True),
            Parameter("shaft_stiffness_Nm_per_rad", 5000.0, "N.m/rad", "Torsional stiffness of the output shaft", min=0.0,
                      max=1e8,
                      min_open=True),
            Parameter("shaft_damping_Nms_per_rad", 50.0, "N.m.s/rad", "Torsional damping of the output shaft", min=0.0, max=1e6),
            Parameter("ratio_min", 0.5, "1", "Ideal CVT: smallest speed ratio (output over input)", min=0.0,
                      max=100.0, min_open=True),
            Parameter("ratio_max", 2.0, "1", "Ideal CVT: largest speed ratio", min=0.0, max=100.0, min_open=True),
            Parameter("ratio_time_constant_s", 0.05, "s", "Ideal CVT: time constant of the ratio following its "
                      "command", min=0.0, max=10.0),
            *(_gear(k) for k in range(1, GEARS + 1)),
            Parameter("gear_efficiency", 0.97, "1", "Stepped automatic: efficiency of every gear", min=0.0, max=1.0,
                      min_open=True),
            Parameter("upshift_rpm", 1700.0, "rpm", "Upshift engine speed at released pedal", min=0.0, max=20000.0),
            Parameter("upshift_rpm_per_pedal", 2800.0, "rpm", "Added upshift speed at full pedal", min=0.0,
                      max=20000.0),
            Parameter("downshift_rpm", 1100.0, "rpm", "Downshift engine speed at released pedal", min=0.0,
                      max=20000.0),
            Parameter("downshift_rpm_per_pedal", 1300.0, "rpm", "Added downshift speed at full pedal", min=0.0,
                      max=20000.0),
            Parameter("min_gear_time_s", 1.0, "s", "Shortest time spent in a gear before the next shift", min=0.0, max=100.0),
            Parameter("shift_time_s", 0.4, "s", "Duration of a shift (ratio ramp)", min=0.0, max=10.0),
            Parameter("initial_ratio", 0.5, "1", "Ideal CVT: speed ratio at the start", min=0.0, max=100.0,
                      min_open=True),
        ),
        inputs=(
            Input("input_torque_Nm", 0.0, "N.m", "Torque on the input shaft", min=-1e5, max=1e5),
            Input("load_speed_rad_s", 0.0, "rad/s", "Speed of the load side of the output shaft", min=-1e4, max=1e4),
            Input("ratio_command", 0.5, "1", "Ideal CVT: commanded speed ratio (output over input)", min=0.0,
                  max=1e3),
            Input("accelerator_pedal", 0.0, "1", "Stepped automatic: pedal for the shift schedule (clipped)",
                  min=-1e3, max=1e3),
        ),
        outputs=(
            Output("input_speed_rad_s", "rad/s", "Speed of the input shaft"),
            Output("output_torque_Nm", "N.m", "Torque of the output shaft on the load"),
            Output("actual_ratio", "1", "Speed ratio, output over input"),
            Output("gear", "1", "Engaged gear (stepped automatic; 0 for the ideal CVT)"),
            Output("efficiency", "1", "Efficiency of the ratio stage"),
            Output("loss_W", "W", "Power lost in the gears"),
            Output("energy_input_J", "J", "Cumulative input work", "received"),
            Output("energy_output_J", "J", "Cumulative work delivered to the load", "delivered"),
            Output("energy_loss_J", "J", "Cumulative gear loss", "loss:gear_losses"),
            Output("energy_shaft_damping_J", "J", "Cumulative loss in the output shaft damper",
                   "loss:transmission_shaft_damping"),
            Output("energy_kinetic_J", "J", "Kinetic energy of the transmission inertia", "stored"),
            Output("energy_elastic_J", "J", "Elastic energy of the output shaft", "stored"),
        ),
    )

    def _start(self):
        p = self.p
        self.gears = [p[f"gear_{k}"] for k in range(1, GEARS + 1)]
        if not p["ratio_min"] < p["ratio_max"]:
            raise ValueError(f"ratio_min = {p['ratio_min']} must be below ratio_max = {p['ratio_max']}")
        stepped = p["mode"] == 1
        self.shaft = CompliantShaft(p["shaft_stiffness_Nm_per_rad"], p["shaft_damping_Nms_per_rad"], 0.5)
        self.x = {"w": 0.0, "gear": 1 if stepped else 0, "since": 1e9, "r_from": 0.0,
                  "ratio": 1.0 / self.gears[0] if stepped else p["initial_ratio"], "e_in": 0.0, "e_out": 0.0,
                  "e_loss": 0.0, "p_loss": 0.0, "power": 0.0}
        self.x["r_from"] = self.x["ratio"]
        self.shaft.damper_speed = self.x["ratio"] * self.x["w"] - self.inputs["load_speed_rad_s"]
        self._outputs()

    def _ratio(self, dt):
        p, x = self.p, self.x
        if p["mode"] == 0:
            target = min(max(self.inputs["ratio_command"], p["ratio_min"]), p["ratio_max"])
            tau = p["ratio_time_constant_s"]
            return target if tau <= 0 else target + (x["ratio"] - target) * math.exp(-dt / tau), 1.0
        # stepped: schedule on the engine (input) speed, then a linear ratio ramp
        pedal, w = min(max(self.inputs["accelerator_pedal"], 0.0), 1.0), x["w"]
        x["since"] += dt
        gear = next_gear(x["gear"], x["since"], w, pedal, p)
        if gear != x["gear"]:
            x.update(gear=gear, since=0.0, r_from=x["ratio"])
        target = 1.0 / self.gears[gear - 1]
        f = min(x["since"] / p["shift_time_s"], 1.0) if p["shift_time_s"] > 0 else 1.0
        return x["r_from"] + (target - x["r_from"]) * f, p["gear_efficiency"]

    def _advance(self, dt):
        p, x = self.p, self.x
        t_in, w_load = self.inputs["input_torque_Nm"], self.inputs["load_speed_rad_s"]
        r_end, eta = self._ratio(dt)
        r = 0.5 * (x["ratio"] + r_end)  # the ratio over the step
        w0, j = x["w"], p["input_inertia_kg_m2"]
        wrel0 = r * w0 - w_load
        a, b = self.shaft.coefficients(dt, wrel0)  # shaft torque over the step: a + b (r w - w_load)
        # the efficiency acts on the power's way (the stage passes e = eta^(+-1) of its input torque times r): try
        # the last step's direction first, then the other; lossless where neither holds (the power reverses)
        for forward in (x["power"] >= 0.0, x["power"] < 0.0, None):
            e = 1.0 if forward is None else through_stage(1.0, forward, eta)
            w = (j / dt * w0 + t_in - r / e * (a - b * w_load)) / (j / dt + b * r * r / e)
            w_mid = 0.5 * (w + w0)
            t_shaft = a + b * (r * w - w_load)
            p_stage = t_shaft * r * w_mid  # power the ratio stage passes to the shaft
            if forward is None or e == 1.0 or (p_stage >= 0.0) == forward:
                break
        loss = p_stage * (1.0 / e - 1.0)
        self.shaft.advance(dt, wrel0, r * w - w_load)
        x["e_in"] += t_in * w_mid * dt
        x["e_loss"] += loss * dt
        x["e_out"] += t_shaft * w_load * dt
        x.update(w=w, ratio=r_end, p_loss=loss, power=p_stage)
        self._outputs()

    def _outputs(self):
        x, p = self.x, self.p
        self.outputs.update(
            input_speed_rad_s=x["w"], output_torque_Nm=self.shaft.output_torque(),
            actual_ratio=x["ratio"], gear=float(x["gear"]), efficiency=p["gear_efficiency"] if p["mode"] == 1 else 1.0,
            loss_W=x["p_loss"], energy_input_J=x["e_in"], energy_output_J=x["e_out"], energy_loss_J=x["e_loss"],
            energy_shaft_damping_J=self.shaft.energy_damping_J,
            energy_kinetic_J=0.5 * p["input_inertia_kg_m2"] * x["w"] ** 2, energy_elastic_J=self.shaft.energy_elastic_J)
