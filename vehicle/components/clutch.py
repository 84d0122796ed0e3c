"""Flywheel, launch clutch and torsional damper: the engine's inertia and the stiff clutch solved in one FMU.

Bodies: flywheel (the engine's rotating inertia) and clutch disc; the disc drives the transmission through a
torsional damper (spring k, damper d; the torque the transmission receives). The friction clutch between
flywheel and disc carries T = T_cap tanh(slip / w_s), its capacity T_cap = T_max e rising with the engine speed
(centrifugal-style engagement: open at idle, fully engaged above ``engage_full_rpm``), so that the car stands
still with the engine idling, launches with slip and runs locked (a slip of w_s atanh(T/T_cap), a few
hundredths of a rad/s) above the engagement speed.

Integration per communication step: backward Euler for the two speeds with the damper (vehicle/components/shaft.py, its
spring at the mid-step twist) reduced to one monotonic equation in the slip (solved by safeguarded Newton); every
equation times its mid-step speed gives an exact energy balance: input = output + slip + damping + change of
stored energy.
"""

from __future__ import annotations

import math

from cvt_fmu.constants import RPM
from cvt_fmu.schema import Input, Interface, Output, Parameter

from .component import Component
from .laws import engagement
from .shaft import CompliantShaft

__all__ = ["Clutch"]


class Clutch(Component):
    """Flywheel, launch clutch and damper: engine torque and transmission speed in; engine speed and damper torque
    out."""

    description = "Flywheel (engine inertia), automatic launch clutch and torsional damper"
    interface = Interface(
        parameters=(
            Parameter("engine_inertia_kg_m2", 0.1, "kg.m2", "Rotating inertia of the engine and flywheel (source: 0.1 "
                      "kg m^2)", min=0.0, max=100.0, min_open=True),
            Parameter("disc_inertia_kg_m2", 0.005, "kg.m2", "Inertia of the clutch disc and damper input", min=0.0,
                      max=100.0, min_open=True),
            Parameter("max_torque_Nm", 350.0, "N.m", "Torque capacity of the fully engaged clutch", min=0.0,
                      max=1e5, min_open=True),
            Parameter("engage_start_rpm", 1000.0, "rpm", "Engine speed at which the clutch starts to engage",
                      min=0.0, max=10000.0),
            Parameter("engage_full_rpm", 1500.0, "rpm", "Engine speed above which the clutch is fully engaged",
                      min=0.0, max=10000.0, min_open=True),
            Parameter("friction_smoothing_speed_rad_s", 0.05, "rad/s", "Slip speed w_s of the smoothed Coulomb "
                      "friction law", min=0.0, max=100.0, min_open=True),
            Parameter("damper_stiffness_Nm_per_rad", 150.0, "N.m/rad", "Stiffness of the torsional damper behind the clutch",
                      min=0.0,
                      max=1e7, min_open=True),
            Parameter("damper_damping_Nms_per_rad", 2.0, "N.m.s/rad", "Damping of the torsional damper behind the clutch",
                      min=0.0, max=1e5),
            Parameter("initial_engine_speed_rpm", 800.0, "rpm", "Speed of the engine and flywheel at the start", min=0.0,
                      max=20000.0),
        ),
        inputs=(
            Input("engine_torque_Nm", 0.0, "N.m", "Engine brake torque on the flywheel", min=-1e5, max=1e5),
            Input("transmission_speed_rad_s", 0.0, "rad/s", "Speed of the transmission input shaft", min=-1e4,
                  max=1e4),
        ),
        outputs=(
            Output("engine_speed_rad_s", "rad/s", "Speed of the engine and its flywheel"),
            Output("clutch_torque_Nm", "N.m", "Torque of the damper on the transmission input"),
            Output("slip_speed_rad_s", "rad/s", "Flywheel minus disc speed"),
            Output("engagement", "1", "Clutch engagement, 0 open to 1 fully engaged"),
            Output("energy_input_J", "J", "Cumulative work of the engine torque on the flywheel", "received"),
            Output("energy_output_J", "J", "Cumulative work delivered to the transmission", "delivered"),
            Output("energy_slip_J", "J", "Cumulative clutch slip loss", "loss:clutch_slip"),
            Output("energy_damping_J", "J", "Cumulative loss in the torsional damper", "loss:clutch_damper"),
            Output("energy_kinetic_J", "J", "Kinetic energy of flywheel and disc", "stored"),
            Output("energy_elastic_J", "J", "Elastic energy of the damper spring", "stored"),
        ),
    )

    def _start(self):
        p = self.p
        if not p["engage_full_rpm"] > p["engage_start_rpm"]:
            raise ValueError(f"engage_full_rpm = {p['engage_full_rpm']} must exceed engage_start_rpm = "
                             f"{p['engage_start_rpm']}")
        self.damper = CompliantShaft(p["damper_stiffness_Nm_per_rad"], p["damper_damping_Nms_per_rad"], 1.0)
        w = p["initial_engine_speed_rpm"] * RPM
        self.x = {"wf": w, "wd": w * self._engagement(w), "e_in": 0.0, "e_out": 0.0, "e_slip": 0.0, "friction": 0.0}
        self.x["stored0"] = self._stored()
        self.damper.damper_speed = self.x["wd"] - self.inputs["transmission_speed_rad_s"]
        self._outputs()

    def _engagement(self, w):
        return engagement(w, self.p["engage_start_rpm"], self.p["engage_full_rpm"])

    def _stored(self):
        x, p = self.x, self.p
        return (0.5 * (p["engine_inertia_kg_m2"] * x["wf"] ** 2 + p["disc_inertia_kg_m2"] * x["wd"] ** 2)
                + self.damper.energy_elastic_J)

    def _advance(self, dt):
        p, x = self.p, self.x
        te, wc = self.inputs["engine_torque_Nm"], self.inputs["transmission_speed_rad_s"]
        jf, jd = p["engine_inertia_kg_m2"], p["disc_inertia_kg_m2"]
        cap = p["max_torque_Nm"] * self._engagement(x["wf"])
        ws = p["friction_smoothing_speed_rad_s"]
        wrel0 = x["wd"] - wc
        # w_f+ = af - bf T, w_d+ = ad + bd T (T: friction torque), from the two backward-Euler equations with the
        # damper torque a + b (w_d+ - w_c)
        a, b = self.damper.coefficients(dt, wrel0)
        bf = dt / jf
        af = x["wf"] + bf * te
        g = jd / dt + b
        ad = (jd / dt * x["wd"] - a + b * wc) / g
        bd = 1.0 / g
        # slip s = w_f+ - w_d+ solves s + (bf + bd) cap tanh(s / ws) = af - ad (monotonic)
        target, gain = af - ad, (bf + bd) * cap
        lo, hi = min(0.0, target), max(0.0, target)
        s = min(max(x["wf"] - x["wd"], lo), hi)
        for _ in range(60):
            th = math.tanh(s / ws)
            r = s + gain * th - target
            if abs(r) <= 1e-13 * (abs(target) + 1.0):
                break
            if r > 0:
                hi = s
            else:
                lo = s
            s_new = s - r / (1.0 + gain * (1.0 - th * th) / ws)
            s = s_new if lo < s_new < hi else 0.5 * (lo + hi)
        friction = cap * math.tanh(s / ws)
        wf, wd = af - bf * friction, ad + bd * friction
        t_damper = self.damper.advance(dt, wrel0, wd - wc)
        x["e_in"] += te * 0.5 * (wf + x["wf"]) * dt
        x["e_slip"] += friction * 0.5 * ((wf - wd) + (x["wf"] - x["wd"])) * dt
        x["e_out"] += t_damper * wc * dt
        x.update(wf=wf, wd=wd, friction=friction)
        self._outputs()

    def _outputs(self):
        x = self.x
        stored = self._stored()
        elastic = self.damper.energy_elastic_J
        self.outputs.update(engine_speed_rad_s=x["wf"],
                            clutch_torque_Nm=self.damper.output_torque(),
                            slip_speed_rad_s=x["wf"] - x["wd"], engagement=self._engagement(x["wf"]),
                            energy_input_J=x["e_in"], energy_output_J=x["e_out"], energy_slip_J=x["e_slip"],
                            energy_damping_J=self.damper.energy_damping_J, energy_kinetic_J=stored - elastic,
                            energy_elastic_J=elastic)
