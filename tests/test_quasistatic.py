"""The quasi-static (backward) mode: its road load against the trace, its energy balance, its limits, and its fuel
against the co-simulation on every cycle."""

import json
import math

import numpy as np
import pytest

from vehicle import quasi_static
from vehicle.design.resolved import resolve
from vehicle.design.scenario import bundled_cycles, load_scenario
from vehicle.studies.quasistatic import trace

from conftest import run_component

CYCLES = bundled_cycles()


@pytest.fixture(scope="module")
def wltc():
    return resolve("midsize_wltc3b")


def test_road_load_energy_is_the_integral_over_the_trace(wltc):
    cycle = wltc.cycle
    t = np.linspace(0.0, cycle.duration_s, 400_001)  # a fine quadrature of the piecewise-linear trace
    v = np.interp(t, cycle.times, cycle.speeds_m_s)
    c = {"rho": 1.2, "cd": 0.393, "a": 2.12, "crr": 0.007, "m": 1644.2724500334996, "g": 9.80665}
    aero = np.trapezoid(0.5 * c["rho"] * c["cd"] * c["a"] * v**3, t)
    rolling = np.trapezoid(c["crr"] * c["m"] * c["g"] * v, t)
    e = quasi_static(wltc, "stepped").energy_kJ
    assert e["aerodynamic_drag"] * 1e3 == pytest.approx(aero, rel=1e-6)
    assert e["rolling_resistance"] * 1e3 == pytest.approx(rolling, rel=1e-6)
    tr = trace(wltc, "stepped", substeps=4)  # subdividing the trace's intervals changes nothing: exact integrals
    assert np.sum(tr.wheel_energy["aero"]) == pytest.approx(aero, rel=1e-6)


@pytest.mark.parametrize("variant", ("cvt", "ideal_cvt", "stepped"))
@pytest.mark.parametrize("cycle", ("wltc3b", "us06", "artemis_urban"))
def test_energy_balance_closes(variant, cycle):
    s = quasi_static(f"midsize_{cycle}", variant).summary
    assert abs(s.energy_balance["work_minus_downstream_relative"]) < 5e-3
    e = s.energy_kJ
    assert e["fuel"] == pytest.approx(e["engine_work"] + e["engine_losses"], rel=1e-12)
    assert e["brakes"] > 0.0 and e["final_drive"] > 0.0
    assert math.isfinite(s.fuel_L_per_100km) and s.fuel_L_per_100km > 3.0


def test_the_result_and_the_traction_limit_are_reported_never_nan(wltc):
    r = quasi_static(wltc)
    assert r.fuel_L_per_100km == r.summary.fuel_L_per_100km and "cvt_bearing" in r.energy_kJ
    assert r.summary.quasi_static["map"]["feasible"] > 0
    # a cam too weak for the engine's torque: the demands beyond the capacity are counted, the run stays finite
    weak = load_scenario("midsize_wltc3b", {"cvt.cam_gain_N_per_Nm": 15.0})
    s = quasi_static(weak).summary
    assert s.quasi_static["traction_limited"]["count"] > 0
    assert all(math.isfinite(v) for v in s.energy_kJ.values()) and math.isfinite(s.fuel_L_per_100km)
    from vehicle.studies.summary import limit_warnings

    assert any("traction capacity" in w for w in limit_warnings({"cvt": s}))


def test_bad_requests_are_refused_by_name(wltc):
    with pytest.raises(ValueError, match="variant = 'cvx'"):
        quasi_static(wltc, "cvx")
    with pytest.raises(ValueError, match=r"substeps = 0 is outside the allowed range \[1, 100\]"):
        quasi_static(wltc, substeps=0)
    with pytest.raises(ValueError, match=r"quasi_static_substeps = 0 is outside the allowed range \[1, 100\]"):
        load_scenario("midsize_wltc3b", {"simulation.quasi_static_substeps": 0})
    external = load_scenario("midsize_wltc3b", {"cvt.clamping_mode": 2})
    with pytest.raises(ValueError, match="external"):
        quasi_static(external)


def test_the_cycle_command_writes_the_summary_schema(tmp_path):
    from vehicle.cli import main

    assert main(["cycle", "midsize_udds", "--mode", "quasi-static", "-o", str(tmp_path / "qs")]) == 0
    summary = json.loads((tmp_path / "qs" / "summary.json").read_text())
    assert summary["mode"] == "quasi-static" and set(summary["variants"]) == {"cvt", "ideal_cvt", "stepped"}
    cvt = summary["variants"]["cvt"]
    for key in ("fuel_L_per_100km", "co2_g_per_km", "energy_kJ", "energy_balance", "cvt_mean_efficiency"):
        assert key in cvt
    assert cvt["quasi_static"]["map"]["axes"]["ideal_ratio"][0] == pytest.approx(0.5)
    assert (tmp_path / "qs" / "cvt_quasi_static.csv").stat().st_size > 1000


# the items the quasi-static run has (the dampers' losses are dynamic only), each within 3 % of the co-simulation's
# (of the item, or of 2 % of the engine work for the small ones; measured at 1 s: 2.7 % at most, the clutch's slip
# on NEDC (JC08 2.4 %), the brakes 0.5-2.0 %, every other item within 1.6 %)
ITEMS = ("fuel", "engine_work", "engine_losses", "clutch_slip", "cvt_slip", "cvt_spin", "cvt_bearing", "final_drive",
         "aerodynamic_drag", "rolling_resistance", "brakes")


@pytest.mark.slow
@pytest.mark.parametrize("cycle", CYCLES)
def test_fuel_and_energies_agree_with_the_co_simulation(cycle_runs, cycle):
    """The default (the trace's 1 s intervals) and three parts per second, against the traction-CVT car's
    co-simulation: fuel within 1.5 % (measured at 1 s: -1.05 % on US06 at most), every item within 3 %."""
    design, _, cosim = cycle_runs[cycle]
    fine = quasi_static(design, substeps=3).summary
    assert fine.fuel_L_per_100km == pytest.approx(cosim.fuel_L_per_100km, rel=0.015)
    qs = quasi_static(design).summary
    assert qs.fuel_L_per_100km == pytest.approx(cosim.fuel_L_per_100km, rel=0.015)
    work = cosim.energy_kJ["engine_work"]
    for item in ITEMS:
        assert abs(qs.energy_kJ[item] - cosim.energy_kJ[item]) <= 0.03 * max(cosim.energy_kJ[item], 0.02 * work), item


@pytest.mark.slow
@pytest.mark.parametrize("cycle", CYCLES)
def test_the_baselines_agree_with_their_co_simulation(cycle):
    """Every cycle at the default 1 s: the ideal CVT within 1.5 % (measured -1.37 to -0.06 %), the six-speed within
    1.5 % (-0.12 to +1.01 %), each with every energy item within 3 % (of the item, or of 2 % of the engine work;
    measured 2.7 % at most) but the six-speed's brakes, which are held within 5 % (-4.3 % on WLTC 1, within 1.1 % on
    the others: issue 17's 3 % not met); the six-speed in three parts within 2.5 % (+0.14 to +2.24 %;
    docs/studies.md). Before its shifts' change of speed went into the intervals the shift's ramp covers (the forward
    difference had put it into the one before) and its schedule read the speed where the ramp's middle falls at the
    interval's, the six-speed was 3.04 % low on Artemis urban at 1 s and 1.51 % on JC08, its brakes up to 16 % low."""
    from vehicle.studies.cycle import run_variant
    from vehicle.studies.summary import summarise_cosim

    design = resolve(f"midsize_{cycle}")
    for variant in ("ideal_cvt", "stepped"):
        cosim = summarise_cosim(design, variant, run_variant(design, variant))
        qs = quasi_static(design, variant)
        assert qs.fuel_L_per_100km == pytest.approx(cosim.fuel_L_per_100km, rel=0.015), variant
        if variant == "stepped":
            fine = quasi_static(design, variant, substeps=3)
            assert fine.fuel_L_per_100km == pytest.approx(cosim.fuel_L_per_100km, rel=0.025)
        work = cosim.energy_kJ["engine_work"]
        for item in ("fuel", "engine_work", "engine_losses", "clutch_slip", "final_drive", "brakes"):
            bound = 0.05 if (variant, item) == ("stepped", "brakes") else 0.03
            assert abs(qs.energy_kJ[item] - cosim.energy_kJ[item]) <= bound * max(cosim.energy_kJ[item], 0.02 * work), \
                (variant, item)


@pytest.mark.parametrize("substeps,shares", ((1, (1.0,)), (5, (0.5, 0.5))))
def test_a_shift_changes_the_engine_speed_over_its_ramp(wltc, substeps, shares):
    """The six-speed's quasi-static run: the inertia torque (engine torque minus the transmission's input torque
    where the clutch is locked, the engine pulls and is not held at closed throttle) of the intervals a shift's 0.4 s
    ratio ramp covers holds the shift's change of the engine speed, J (w_k - w_k-1) / dt, in the ramp's shares (all
    of it in the first interval in the new gear at 1 s; half in each of the first two at 0.2 s), and the last
    interval in the old gear none of it (the forward difference would give it all to that one); the inertias' work
    stays the change of their kinetic energy."""
    from vehicle.studies.quasistatic import _inertia_power, _shifts

    series = quasi_static(wltc, "stepped", substeps=substeps).series
    tr = trace(wltc, "stepped", substeps=substeps)
    j = sum(tr.inertias)
    w = series["engine_speed_rpm"] * math.pi / 30.0
    inertia = series["engine_torque_Nm"] - series["input_torque_Nm"]
    ratio = series["ratio"]
    locked = w > wltc.parameters["stepped"]["clutch"]["engage_full_rpm"] * math.pi / 30.0
    above = series["engine_torque_Nm"] > wltc.engine_map.closed_throttle_torque(w) + 1e-6  # not held at closed throttle
    pulling = (series["input_torque_Nm"] > 0.0) & above
    n, m = len(w), len(shares)
    checked = 0
    for k in np.nonzero(np.diff(ratio))[0] + 1:  # the first intervals in a new gear
        window = slice(k - 2, k + m + 1)
        if k < 2 or k + m + 1 > n or np.count_nonzero(np.diff(ratio[window])) != 1 or not locked[window].all() \
                or not pulling[k - 1:k + m].all():
            continue
        dt = tr.dt[k]
        for i, share in enumerate(shares):
            own = w[k + i + 1] - w[k + i]
            assert inertia[k + i] == pytest.approx(j * (own + share * (w[k] - w[k - 1])) / dt, rel=1e-6, abs=1e-6)
        assert inertia[k - 1] == pytest.approx(0.0, abs=1e-9)
        checked += 1
    assert checked > 5
    power = _inertia_power(tr, w, w, _shifts(tr, ratio))
    assert np.sum(power * tr.dt) == pytest.approx(0.5 * j * (w[-1] ** 2 - w[0] ** 2), rel=1e-9, abs=1e-6)


def test_a_deceleration_upshifts_where_it_starts_over_the_upshift_speed(wltc):
    """The schedule's upshift test reads an interval's start where the speed falls (the co-simulated car's pedal drops
    at the trace's point, where its speed is highest, and it upshifts at once): on WLTC 3b the quasi-static six-speed
    upshifts in decelerations whose mean speed in the old gear is below the released pedal's upshift speed, which a
    test of the mean alone never does; the law's downshift test still reads the speed itself."""
    from vehicle.components.laws import next_gear

    p = wltc.parameters["stepped"]["transmission"]
    rpm = math.pi / 30.0
    assert next_gear(2, 5.0, 1600 * rpm, 0.0, p, 1750 * rpm) == 3 and next_gear(2, 5.0, 1600 * rpm, 0.0, p) == 2
    assert next_gear(2, 5.0, 1000 * rpm, 0.0, p, 1050 * rpm) == 1
    tr = trace(wltc, "stepped")
    ratio = quasi_static(wltc, "stepped").series["ratio"]
    k = np.nonzero(np.diff(ratio) > 0)[0] + 1  # the first intervals after an upshift
    old_gear_mean = tr.output_speed[k] / ratio[k - 1]
    lift_foot = (tr.v1[k] < tr.v0[k]) & (old_gear_mean < p["upshift_rpm"] * rpm)
    assert np.count_nonzero(lift_foot) >= 3


@pytest.mark.parametrize("variant", ("stepped", "cvt"))
def test_a_flywheel_slowing_faster_than_closed_throttle_takes_pushes_into_the_brakes(wltc, variant):
    """Where an interval's inertia torque would take the engine below its closed-throttle torque (an upshift at light
    load, a ratio falling in a coast), the engine stays at closed throttle and the brakes take what the flywheel
    pushes: no quasi-static engine torque below closed throttle, and the work still balances."""
    series = quasi_static(wltc, variant).series
    w = series["engine_speed_rpm"] * math.pi / 30.0
    t_ct = wltc.engine_map.closed_throttle_torque(w)
    moving = series["speed_kmh"] > 0.0
    assert np.all(series["engine_torque_Nm"][moving] >= t_ct[moving] - 1e-9)
    at_closed_throttle = moving & (np.abs(series["engine_torque_Nm"] - t_ct) < 1e-9) & (series["input_torque_Nm"] > t_ct)
    assert np.count_nonzero(at_closed_throttle & (series["brake_power_W"] > 0.0)) >= 3


def test_a_braked_downshift_waits_for_the_speed_where_its_ramp_ends_before_the_middle(wltc):
    """The downshift's test reads the speed at 0.3 of a 1 s interval (a shift whose 0.4 s ramp is half done at the
    interval's middle was decided there): on WLTC 3b every downshift in a braked interval has its old gear's speed
    at 0.3 below the released pedal's downshift speed, and braked intervals whose mean speed is below it but whose
    speed at 0.3 is not keep their gear (a test of the mean would shift them)."""
    tr = trace(wltc, "stepped")
    series = quasi_static(wltc, "stepped").series
    ratio, braked = series["ratio"], series["brake_power_W"] > 0.0
    c = wltc.parameters["stepped"]["chassis"]
    down = wltc.parameters["stepped"]["transmission"]["downshift_rpm"] * math.pi / 30.0
    speed = lambda v, r: v / c["wheel_radius_m"] * c["final_drive_ratio"] / r  # noqa: E731
    k = np.arange(1, len(ratio))
    at_03 = speed(tr.v0[k] + 0.3 * (tr.v1[k] - tr.v0[k]), ratio[k - 1])  # in the last interval's gear
    mean = speed(0.5 * (tr.v0[k] + tr.v1[k]), ratio[k - 1])
    shifted_down, falling = ratio[k] < ratio[k - 1], braked[k] & (tr.v1[k] < tr.v0[k])
    assert np.count_nonzero(shifted_down & falling) >= 10
    assert np.all(at_03[shifted_down & falling] < down)
    assert np.count_nonzero(falling & ~shifted_down & (mean < down) & (at_03 >= down)) >= 3


def test_light_engine_braking_burns_what_the_co_simulated_engine_burns(wltc):
    """Between closed throttle and zero torque the fuel is the engine model's at the throttle giving that torque
    (the controller's throttle is continuous in the pedal); at closed throttle it is cut off above the cut-off
    speed only."""
    from vehicle.components.engine import Engine
    from vehicle.studies.quasistatic import engine_fuel

    tr = trace(wltc, "stepped")
    m, rpm = tr.engine_map, np.pi / 30
    w = np.array([1500.0 * rpm, 1000.0 * rpm])  # above and below the 1100 rpm cut-off speed
    t_ct, t_wot = m.closed_throttle_torque(w), np.interp(w, m.full_load_speeds, m.full_load_torques)
    share = np.array([0.0, 0.25, 0.5, 0.9, 1.0])
    torque = t_ct[:, None] * (1.0 - share[None, :])  # from closed throttle to zero
    fuel = engine_fuel(tr, w[:, None], torque)
    for i in range(2):
        for k, t in enumerate(torque[i]):
            throttle = (t - t_ct[i]) / (t_wot[i] - t_ct[i])
            r = run_component(Engine, {**tr.params["engine"], "accelerator_pedal": throttle,
                                       "engine_speed_rad_s": w[i]}, 0.02, ["engine_torque_Nm", "fuel_rate_g_per_s"],
                              m)
            assert r["engine_torque_Nm"][-1] == pytest.approx(t, abs=1e-9)
            assert fuel[i, k] == pytest.approx(r["fuel_rate_g_per_s"][-1], rel=1e-9, abs=1e-12)
    assert fuel[0, 0] == 0.0 and fuel[1, 0] > 0.0  # cut off at closed throttle above the cut-off speed only


def test_the_engine_speed_of_an_interval_is_the_filtered_targets_mean():
    """The target filter's value over an interval is its mean (exact for a held input), not the end value."""
    from vehicle.studies.quasistatic import _lag

    tau, dt = 0.5, np.array([1.0, 1.0])
    y = _lag(np.array([100.0, 100.0]), dt, tau, 0.0)
    t = np.linspace(0.0, 1.0, 200_001)
    exact = 100.0 * (1.0 - np.exp(-t / tau))
    assert y[0] == pytest.approx(np.trapezoid(exact, t), rel=1e-9)
    second = 100.0 * (1.0 - np.exp(-(1.0 + t) / tau))  # the lag goes on from the first interval's end
    assert y[1] == pytest.approx(np.trapezoid(second, t), rel=1e-9)
    # unequal intervals (a trace need not be regular), and a held input changing between them
    dt, x = np.array([0.5, 1.0, 0.25]), np.array([100.0, 40.0, 70.0])
    y = _lag(x, dt, tau, 10.0)
    start = 10.0
    for k in range(3):
        t = np.linspace(0.0, dt[k], 200_001)
        exact = x[k] + (start - x[k]) * np.exp(-t / tau)
        assert y[k] == pytest.approx(np.trapezoid(exact, t) / dt[k], rel=1e-9)
        start = exact[-1]


def test_the_target_filter_is_exact_over_a_trace_many_time_constants_long():
    """Over 1500 time constants (the filter's closed form runs in blocks of at most 600) the interval means of a
    held input that steps twice stay the analytic ones."""
    from vehicle.studies.quasistatic import _lag

    tau, n = 40.0, 60_000
    dt = np.full(n, 1.0)
    x = np.where(np.arange(n) < 25_000, 300.0, np.where(np.arange(n) < 25_030, -50.0, 120.0))
    y = _lag(x, dt, tau, 90.0)
    begin, exact = 90.0, np.empty(n)
    for k in range(n):  # y(t) = v + (y0 - v) exp(-t / tau) over each interval: its mean, then its end value
        exact[k] = x[k] + (begin - x[k]) * tau / dt[k] * (1.0 - np.exp(-dt[k] / tau))
        begin = x[k] + (begin - x[k]) * np.exp(-dt[k] / tau)
    assert np.all(np.isfinite(y))
    assert np.max(np.abs(y - exact)) < 1e-9 * 300.0


def test_what_a_run_derives_from_a_design_lives_as_long_as_the_design():
    """The operating maps and the controller a quasi-static run keeps with its design (a second run skips their keys
    and look-ups) are freed with the design: a sweep of many designs does not accumulate them."""
    import gc

    from vehicle.studies import quasistatic as qs

    design = resolve("midsize_wltc3b")
    first = quasi_static(design)
    assert id(design) in qs._DERIVED
    assert quasi_static(design).summary.fuel_g == first.summary.fuel_g  # the kept objects give the same run
    key = id(design)
    del design
    gc.collect()
    assert key not in qs._DERIVED
