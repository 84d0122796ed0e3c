"""Drive-cycle fuel study: the car with the CVT, with an ideal CVT and with a six-speed automatic.

Each variant is a system of FMUs (driver, engine, clutch, transmission, vehicle and, for the CVTs, the ratio
controller) run by :func:`vehicle.master.simulate`; the results are a summary (fuel, CO2, efficiency, energy
breakdown with its balance, speed-trace errors), time series and plots.
"""

from __future__ import annotations

import csv
import functools
import json
import math
import tomllib
from pathlib import Path

import numpy as np

from cvt_fmu.interface import cvt_design as _cvt_design
from cvt_fmu.interface import cvt_interface
from cvt_fmu.interface import cvt_model as _cvt_model

from .build import fmu_path
from .chassis import Chassis
from .clutch import Clutch
from .controller import RatioController, design_ratio_controller, largest_power
from .engine import RPM, Engine
from .master import Component, System, simulate
from .plots import plot_study
from .scenario import CONTROLLER_DESIGN_KEYS, Scenario, bundled, load_scenario

__all__ = ["build_system", "component_parameters", "controller_design", "cvt_design", "cvt_model", "followable",
           "ratio_control_errors",
           "run_study", "run_variant", "stop_time", "summarise", "tolerance_excess", "topology", "limit_warnings",
           "CO2_PER_FUEL", "VARIANTS"]

CO2_PER_FUEL = 3.17  # g CO2 per g gasoline (carbon mass fraction 0.866, complete combustion)
VARIANTS = ("cvt", "ideal_cvt", "stepped")

RECORD = {
    "common": ["driver.target_speed_kmh", "chassis.speed_kmh", "driver.accelerator_pedal", "driver.brake_command",
               "clutch.engine_speed_rad_s", "engine.engine_torque_Nm", "engine.fuel_rate_g_per_s", "clutch.engagement",
               "clutch.slip_speed_rad_s"],
    "cvt": ["transmission.actual_ratio", "transmission.ideal_ratio", "controller.ratio_command", "engine.throttle",
            "controller.speed_error",
            "controller.target_engine_speed_rad_s", "transmission.efficiency", "transmission.input_power_W",
            "transmission.output_power_W", "transmission.loss_slip_W", "transmission.loss_spin_W",
            "transmission.loss_bearing_W", "transmission.traction_safety_factor", "transmission.tilt_angle_rad",
            "transmission.contact_normal_force_N"],
    "ideal_cvt": ["transmission.actual_ratio", "controller.ratio_command", "engine.throttle", "controller.speed_error",
                  "controller.target_engine_speed_rad_s"],
    "stepped": ["transmission.actual_ratio", "transmission.gear"],
}
FINAL = ["engine.fuel_mass_g", "engine.fuel_energy_J", "engine.engine_work_J", "engine.engine_loss_J",
         "clutch.energy_input_J", "clutch.energy_output_J", "clutch.energy_slip_J", "clutch.energy_damping_J",
         "clutch.energy_kinetic_J", "clutch.energy_elastic_J", "chassis.distance_m", "chassis.energy_drive_J",
         "chassis.energy_final_drive_J", "chassis.energy_aero_J", "chassis.energy_rolling_J", "chassis.energy_brake_J",
         "chassis.energy_grade_J", "chassis.energy_kinetic_J", "chassis.energy_tractive_J",
         "chassis.energy_tractive_positive_J"]
STORED = ["clutch.energy_kinetic_J", "clutch.energy_elastic_J", "transmission.energy_kinetic_J",
          "transmission.energy_elastic_J", "chassis.energy_kinetic_J"]
INTERFACES = {  # connection: (energy the upstream side delivers, energy the downstream side receives)
    "engine_clutch": ("engine.engine_work_J", "clutch.energy_input_J"),
    "clutch_transmission": ("clutch.energy_output_J", "transmission.energy_input_J"),
    "transmission_chassis": ("transmission.energy_output_J", "chassis.energy_drive_J"),
}
DRIVING_POWER_W = 1000.0  # the traction safety factor is reported where the CVT carries more than this
SPEED_TOLERANCE_KMH, TIME_TOLERANCE_S = 2.0, 1.0  # the drive-cycle driver tolerance (tolerance_excess)
RECOVERY_S = 3.0  # speed errors within this time after a saturated pedal or brake count as not followable
FINAL_TRANSMISSION = {
    "cvt": ["energy_input_J", "energy_output_J", "energy_slip_J", "energy_spin_J", "energy_bearing_J",
            "energy_shaft_damping_J", "energy_kinetic_J", "energy_elastic_J"],
    "baseline": ["energy_input_J", "energy_output_J", "energy_loss_J", "energy_shaft_damping_J", "energy_kinetic_J",
                 "energy_elastic_J"],
}


def topology(variant: str) -> tuple[dict, list]:
    """(components: instance name -> kind, connections: (target, input) <- (source, output)) of a variant, from
    vehicle/topology.toml."""
    if variant not in VARIANTS:
        raise ValueError(f"variant = {variant!r} is not one of {', '.join(VARIANTS)}")
    data = tomllib.loads((Path(__file__).parent / "topology.toml").read_text())
    components = {**data["common"]["components"], **data[variant]["components"]}
    connections = [(tuple(t.split(".", 1)), tuple(s.split(".", 1)))
                   for t, s in data["common"]["connections"] + data[variant]["connections"]]
    return components, connections


def controller_design(scenario):
    """python-control design of the ratio controller for the scenario (see vehicle/controller.py)."""
    clutch = Clutch.interface.resolve(scenario.clutch)
    ctl = RatioController.interface.resolve({k: v for k, v in scenario.controller.items()
                                             if k not in CONTROLLER_DESIGN_KEYS})
    _, dynamic, _ = cvt_design(scenario)
    targets = {k: scenario.controller[k] for k in CONTROLLER_DESIGN_KEYS if k in scenario.controller}
    return design_ratio_controller(
        scenario.engine_map(), scenario.step_s, engine_inertia_kg_m2=clutch["engine_inertia_kg_m2"],
        damper_stiffness_Nm_per_rad=clutch["damper_stiffness_Nm_per_rad"],
        damper_damping_Nms_per_rad=clutch["damper_damping_Nms_per_rad"],
        actuator_time_constant_s=dynamic.actuator_time_constant_s,
        min_engine_speed_rpm=ctl["min_engine_speed_rpm"], max_engine_speed_rpm=ctl["max_engine_speed_rpm"], **targets)


def component_parameters(scenario, variant, gains=True):
    """Start values of every component of a variant (instance name -> dict): what its FMUs are given, and what the
    quasi-static mode uses. ``gains=False`` leaves the controller's designed gains out (they take python-control
    a tenth of a second)."""
    v = Chassis.interface.resolve(scenario.vehicle)
    driver = {key: v[key] for key in ("mass_kg", "wheel_inertia_kg_m2", "wheel_radius_m", "rolling_resistance",
                                      "air_density_kg_m3", "gravity_m_s2", "max_brake_force_N")}
    driver.update(cycle=scenario.cycle, drag_area_m2=v["drag_coefficient"] * v["frontal_area_m2"], **scenario.driver)
    vehicle = dict(scenario.vehicle)
    start = {"driver": driver, "engine": scenario.engine_parameters, "clutch": dict(scenario.clutch)}
    lo, hi = cvt_design(scenario)[0].ratio_range
    if variant == "stepped":
        params = dict(scenario.stepped)
        if "final_drive_ratio" in params:
            vehicle["final_drive_ratio"] = params.pop("final_drive_ratio")
        start["transmission"] = {"mode": 1, **params}
    elif variant == "cvt":  # the structural parameters are the FMU's build (fixed in a native FMU)
        structural = {v.name for v in cvt_interface(scenario.variator).parameters if v.structural}
        start["transmission"] = {"initial_ideal_ratio": lo, **{k: v for k, v in scenario.cvt_parameters.items()
                                                               if k not in structural}}
    else:
        start["transmission"] = {"mode": 0, "ratio_min": lo, "ratio_max": hi, "initial_ratio": lo,
                                 **scenario.ideal_cvt}
    if variant != "stepped":
        a, b, c, d = controller_design(scenario).discrete if gains else (None,) * 4
        start["controller"] = {"controller_a": a, "controller_b": b, "controller_c": c, "controller_d": d,
                               "displacement_L": scenario.engine_map().displacement_L,
                               **{k: v for k, v in scenario.controller.items() if k not in CONTROLLER_DESIGN_KEYS}}
        start["controller"]["ratio_min"], start["controller"]["ratio_max"] = _command_range(scenario)
        start["driver"] = {**_drive_by_wire_estimates(scenario, start["controller"]["ratio_min"], v), **driver}
    start["chassis"] = vehicle
    return start


def speed_band(scenario):
    """The controller's target engine-speed band (lowest, highest) [rad/s]: the scenario's [controller] values or
    the controller's defaults."""
    band = RatioController.interface.resolve({k: v for k, v in scenario.controller.items()
                                              if k in ("min_engine_speed_rpm", "max_engine_speed_rpm")})
    return band["min_engine_speed_rpm"] * RPM, band["max_engine_speed_rpm"] * RPM


def _drive_by_wire_estimates(scenario, ratio_min, chassis):
    """What the driver of a CVT car knows of its pedal (the controller's power demand): the largest power P_max
    (in the controller's speed band) and, below the speed at which the engine reaches the band's lowest speed at
    the lowest ratio, the force P_max / v there (the scenario's [driver] overrides both)."""
    w_min, w_max = speed_band(scenario)
    power = largest_power(scenario.engine_map(), w_min, w_max)
    v_low = w_min * ratio_min / chassis["final_drive_ratio"] * chassis["wheel_radius_m"]
    return {"max_power_W": power, "launch_force_N": power / v_low}


def _command_range(scenario):
    """The controller's ratio-command range: the scenario's CVT's, unless [controller] sets it."""
    lo, hi = cvt_design(scenario)[0].ratio_range
    return scenario.controller.get("ratio_min", lo), scenario.controller.get("ratio_max", hi)


def _fmu(scenario, kind):
    if kind == "cvt":
        return fmu_path("cvt", variator=scenario.variator, values=scenario.cvt_parameters,
                        runtime=scenario.cvt_runtime)
    if kind in ("engine", "controller"):
        return fmu_path(kind, engine_map=scenario.engine_map_files)
    if kind == "driver":
        return fmu_path(kind, cycles=sorted({*map(str, (bundled() / "cycles").glob("*.csv")), scenario.cycle_file}))
    return fmu_path(kind)


def build_system(scenario, variant):
    """The System (FMUs, start values, connections) of one variant of the scenario (topology: vehicle/topology.toml)."""
    kinds, connections = topology(variant)
    start = component_parameters(scenario, variant)
    return System({name: Component(str(_fmu(scenario, kind)), start[name]) for name, kind in kinds.items()},
                  connections)


def cvt_model(scenario):
    """The scenario's DynamicCVT, as its FMU builds it; computing it here (on all CPUs) leaves its contact tables
    in the disk cache, where the FMU build finds them."""
    return _cvt_model(scenario.variator, scenario.cvt_parameters)


def cvt_design(scenario):
    """(Variator, DynamicParameters, initial state) of the scenario's CVT, without its contact tables (built once
    per design in a process: the variator and the parameters are immutable)."""
    return _design_of(scenario.variator, json.dumps(scenario.cvt_parameters, sort_keys=True))


@functools.lru_cache(maxsize=64)
def _design_of(variator, values_json):
    return _cvt_design(variator, json.loads(values_json))


def stop_time(scenario):
    """End of the simulation [s]: the cycle's duration, or the scenario's stop_time_s if shorter."""
    duration = scenario.load_cycle().duration_s
    return duration if scenario.stop_time_s is None else min(scenario.stop_time_s, duration)


def run_variant(scenario, variant, progress=False, timing=False, record=()):
    """Simulate one variant over the scenario's cycle; returns the SimulationResult (with the time spent per FMU
    when ``timing``, see :func:`vehicle.master.simulate`; ``record``: 'component.variable' names recorded besides
    the study's)."""
    kind = "cvt" if variant == "cvt" else "baseline"
    record = list(dict.fromkeys(RECORD["common"] + RECORD[variant] + FINAL
                                + [f"transmission.{v}" for v in FINAL_TRANSMISSION[kind]] + list(record)))
    return simulate(build_system(scenario, variant), stop_time(scenario), scenario.step_s, record,
                    scenario.record_interval_s, progress=f"{scenario.cycle}, {variant}" if progress else False,
                    timing=timing)


def summarise(scenario, variant, result):
    """Fuel, CO2, CVT efficiency, energy breakdown and balance, speed-trace errors of a run."""
    f = {k: result.values[k][-1] for k in result.values}
    e0 = {k: result.values[k][0] for k in result.values}
    dist_km = f["chassis.distance_m"] / 1e3
    density = Engine.interface.resolve(scenario.engine_parameters)["fuel_density_kg_per_L"]
    fuel_g = f["engine.fuel_mass_g"]
    per_km = fuel_g / dist_km if dist_km > 1e-3 else math.nan  # [g/km]; undefined before the car moves
    trans_losses = ({"cvt_slip": "energy_slip_J", "cvt_spin": "energy_spin_J", "cvt_bearing": "energy_bearing_J",
                     "transmission_shaft_damping": "energy_shaft_damping_J"} if variant == "cvt" else
                    {"gear_losses": "energy_loss_J", "transmission_shaft_damping": "energy_shaft_damping_J"})
    breakdown = {
        "fuel": f["engine.fuel_energy_J"],
        "engine_losses": f["engine.engine_loss_J"],
        "engine_work": f["engine.engine_work_J"],
        "clutch_slip": f["clutch.energy_slip_J"],
        "clutch_damper": f["clutch.energy_damping_J"],
        **{name: f[f"transmission.{key}"] for name, key in trans_losses.items()},
        "final_drive": f["chassis.energy_final_drive_J"],
        "aerodynamic_drag": f["chassis.energy_aero_J"],
        "rolling_resistance": f["chassis.energy_rolling_J"],
        "grade": f["chassis.energy_grade_J"],
        "brakes": f["chassis.energy_brake_J"],
        "kinetic_and_elastic_change": sum(f[k] - e0[k] for k in STORED),
    }
    work = breakdown["engine_work"]
    downstream = sum(v for k, v in breakdown.items() if k not in ("fuel", "engine_losses", "engine_work"))
    balance = {
        "fuel_minus_work_and_losses_J": breakdown["fuel"] - work - breakdown["engine_losses"],
        "work_minus_downstream_J": work - downstream,
        "work_minus_downstream_relative": (work - downstream) / work if work else 0.0,
        # what the two sides of each connection count differently: the co-simulation's coupling defect
        "coupling_defect_J": {name: f[a] - f[b] for name, (a, b) in INTERFACES.items()},
    }
    target, speed = result.values["driver.target_speed_kmh"], result.values["chassis.speed_kmh"]
    err = target - speed
    free = followable(result, scenario.record_interval_s)
    cycle = scenario.load_cycle()
    excess = tolerance_excess(result.time, speed, cycle.times, cycle.speeds_m_s)
    out = {
        "scenario": scenario.name, "variant": variant, "cycle": scenario.cycle, "distance_km": dist_km,
        "fuel_g": fuel_g, "fuel_L_per_100km": per_km / 1e3 / density * 100.0,
        "fuel_g_per_km": per_km, "co2_g_per_km": CO2_PER_FUEL * per_km,
        "energy_kJ": {k: v / 1e3 for k, v in breakdown.items()},
        "energy_balance": balance,
        "speed_error_kmh": {"rms": float(np.sqrt(np.mean(err**2))), "max": float(np.max(np.abs(err))),
                            "max_where_followable": float(np.max(np.abs(err[free]))) if free.any() else 0.0},
        "speed_tolerance": {"speed_kmh": SPEED_TOLERANCE_KMH, "time_s": TIME_TOLERANCE_S,
                            "time_outside_where_followable_s": float(np.sum(excess[free] > 0) * scenario.record_interval_s),
                            "max_excess_where_followable_kmh": float(np.max(excess[free])) if free.any() else 0.0,
                            "time_outside_s": float(np.sum(excess > 0) * scenario.record_interval_s)},
        "tractive_energy_positive_kJ": f["chassis.energy_tractive_positive_J"] / 1e3,
    }
    if variant != "stepped":
        out["ratio_control"] = ratio_control_errors(result, scenario)
    if variant == "cvt":
        p_in, p_out = result.values["transmission.input_power_W"], result.values["transmission.output_power_W"]
        absorbed = np.sum(np.maximum(p_in, 0.0) + np.maximum(-p_out, 0.0))
        losses = (result.values["transmission.loss_slip_W"] + result.values["transmission.loss_spin_W"]
                  + result.values["transmission.loss_bearing_W"])
        out["cvt_mean_efficiency"] = float(1.0 - np.sum(losses) / absorbed) if absorbed > 0 else math.nan
        driving = np.abs(p_in) > DRIVING_POWER_W
        sf = result.values["transmission.traction_safety_factor"][driving]
        out["cvt_min_traction_safety_factor"] = float(np.min(sf)) if sf.size else math.nan
    return out


def tolerance_excess(time, speed_kmh, cycle_times, cycle_speeds_m_s, speed_tol_kmh=None, time_tol_s=None):
    """How far [km/h] the speed leaves the drive-cycle tolerance band at each sample (0 inside it).

    The band of the type-approval driver tolerance (UN GTR 15 2.6.8.3; NEDC and EPA use the same form): at time
    t the speed must lie between the lowest trace speed within t +- ``time_tol_s`` minus ``speed_tol_kmh`` and
    the highest plus ``speed_tol_kmh`` (defaults 1 s and 2 km/h).
    """
    speed_tol_kmh = SPEED_TOLERANCE_KMH if speed_tol_kmh is None else speed_tol_kmh
    time_tol_s = TIME_TOLERANCE_S if time_tol_s is None else time_tol_s
    offsets = np.linspace(-time_tol_s, time_tol_s, 21)  # includes the 1 Hz knots when the samples are on 0.1 s
    window = np.interp(np.asarray(time)[:, None] + offsets, cycle_times, np.asarray(cycle_speeds_m_s) * 3.6)
    low, high = window.min(axis=1) - speed_tol_kmh, window.max(axis=1) + speed_tol_kmh
    return np.maximum(0.0, np.maximum(low - speed_kmh, speed_kmh - high))


def ratio_control_errors(result, scenario):
    """The ratio controller's relative engine-speed error (target - actual) / target, RMS and largest magnitude,
    where it is in charge: clutch engaged and the ratio command within its range."""
    v = result.values
    lo, hi = _command_range(scenario)
    cmd = v["controller.ratio_command"]
    active = (v["clutch.engagement"] >= 1.0) & (cmd > lo * (1 + 1e-6)) & (cmd < hi * (1 - 1e-6))
    err = v["controller.speed_error"][active]
    return {"samples": int(active.sum()), "rms": float(np.sqrt(np.mean(err**2))) if err.size else 0.0,
            "max": float(np.max(np.abs(err))) if err.size else 0.0}


def followable(result, interval_s, recovery_s=RECOVERY_S):
    """Samples where the car can follow the trace: neither the pedal nor the brake has been at its limit within
    the last ``recovery_s`` seconds (after a saturation the error decays with the driver's PI)."""
    limit = (result.values["driver.accelerator_pedal"] >= 0.99) | (result.values["driver.brake_command"] >= 0.99)
    window = max(1, int(round(recovery_s / interval_s)))
    recent = np.convolve(limit.astype(float), np.ones(window + 1))[: len(limit)] > 0
    return ~recent


def _write_series(path, time, values):
    keys = [k for k in values if k != "time_s"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time_s", *keys])
        for k, t in enumerate(time):
            w.writerow([f"{t:.4g}", *(f"{values[key][k]:.7g}" for key in keys)])


def limit_warnings(summary: dict) -> list[str]:
    """What a run's summary shows beyond the limits the study holds itself to: the speed tolerance where the car
    can follow, the CVT's traction safety factor (gross slip), the energy balance (0.5 %); for a quasi-static run
    the demands beyond the traction capacity or the engine's full load."""
    out = []
    for variant, s in summary["variants"].items():
        outside = s["speed_tolerance"]["time_outside_where_followable_s"]
        if outside > 0:
            out.append(f"{variant}: {outside:.1f} s outside the speed tolerance where the car can follow")
        balance = s["energy_balance"]["work_minus_downstream_relative"]
        if abs(balance) > 5e-3:
            out.append(f"{variant}: the energy balance misses by {100 * balance:+.2f} % (limit 0.5 %: shorten step_s)")
        if s.get("cvt_min_traction_safety_factor", math.inf) < 1.0:
            out.append(f"{variant}: gross slip, the CVT's traction safety factor fell to "
                       f"{s['cvt_min_traction_safety_factor']:.3f} while carrying power")
        for key, what in (("traction_limited", "the CVT's traction capacity"), ("engine_full_load", "full load")):
            n = s.get("quasi_static", {}).get(key, {"count": 0})
            if n["count"]:
                out.append(f"{variant}: {n['count']} intervals ({n['time_s']:g} s) ask for more than {what}")
    return out


MODES = ("cosim", "quasi-static")


def run_study(scenario, out_dir, baselines=True, progress=False, mode="cosim"):
    """Run the scenario (and its baselines), write series, summary and plots to ``out_dir``; return the summary.

    ``mode`` 'cosim' co-simulates the FMUs; 'quasi-static' runs the backward model (vehicle/quasistatic.py): the
    same summary (plus its ``quasi_static`` section and the CVT's map set-up) and interval series, no plots.
    Nothing is written unless every variant ran; the summary's ``warnings`` name the limits a run broke
    (:func:`limit_warnings`).
    """
    if mode not in MODES:
        raise ValueError(f"mode = {mode!r} is not one of {', '.join(MODES)}")
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    wanted = {"ideal_cvt": scenario.baselines.get("ideal_cvt", True), "stepped": scenario.baselines.get("stepped", True)}
    variants = ["cvt"] + ([v for v in ("ideal_cvt", "stepped") if wanted[v]] if baselines else [])
    results, summary = {}, {"scenario": scenario.name, "source": scenario.source, "mode": mode, "variants": {}}
    if mode == "quasi-static":
        from .quasistatic import quasi_static

        runs = {variant: quasi_static(scenario, variant) for variant in variants}
        summary["variants"] = {variant: run.summary for variant, run in runs.items()}
        return _finish(scenario, summary, variants, out_dir, {v: r.series for v, r in runs.items()}, None)
    for variant in variants:
        results[variant] = run_variant(scenario, variant, progress)
        summary["variants"][variant] = summarise(scenario, variant, results[variant])
    return _finish(scenario, summary, variants, out_dir, None, results)


def _finish(scenario, summary, variants, out_dir, series, results):
    """Fuel effects, the controller's design and the warnings into the summary; everything written."""
    cvt = summary["variants"]["cvt"]["fuel_L_per_100km"]
    summary["fuel_effect_percent"] = {f"cvt_vs_{v}": 100.0 * (cvt / summary["variants"][v]["fuel_L_per_100km"] - 1.0)
                                      for v in variants if v != "cvt"}
    summary["controller"] = controller_design(scenario).report()
    summary["warnings"] = limit_warnings(summary)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for variant in variants:
        if results is not None:
            _write_series(out / f"{variant}_timeseries.csv", results[variant].time, results[variant].values)
        else:
            _write_series(out / f"{variant}_quasi_static.csv", series[variant]["time_s"], series[variant])
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    if results is None:
        return summary
    engine = scenario.engine_map()
    min_speed = RatioController.interface.resolve({k: v for k, v in scenario.controller.items() if k not in
                                                   CONTROLLER_DESIGN_KEYS})["min_engine_speed_rpm"] * RPM
    plot_study(engine, engine.optimal_operating_line(speed_min=min_speed), results, summary, out)
    return summary
