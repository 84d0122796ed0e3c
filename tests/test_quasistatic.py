"""The quasi-static (backward) mode: its road load against the trace, its energy balance, its limits, and its fuel
against the co-simulation on every cycle."""

import json
import math

import numpy as np
import pytest

from vehicle import quasi_static
from vehicle.quasistatic import trace
from vehicle.scenario import bundled_cycles, load_scenario

CYCLES = bundled_cycles()


@pytest.fixture(scope="module")
def wltc():
    return load_scenario("midsize_wltc3b")


def test_road_load_energy_is_the_integral_over_the_trace(wltc):
    cycle = wltc.load_cycle()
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
    s = quasi_static(load_scenario(f"midsize_{cycle}"), variant).summary
    assert abs(s["energy_balance"]["work_minus_downstream_relative"]) < 5e-3
    e = s["energy_kJ"]
    assert e["fuel"] == pytest.approx(e["engine_work"] + e["engine_losses"], rel=1e-12)
    assert e["brakes"] > 0.0 and e["final_drive"] > 0.0
    assert math.isfinite(s["fuel_L_per_100km"]) and s["fuel_L_per_100km"] > 3.0


def test_the_result_and_the_traction_limit_are_reported_never_nan(wltc):
    r = quasi_static(wltc)
    assert r.fuel_L_per_100km == r.summary["fuel_L_per_100km"] and "cvt_bearing" in r.energy_kJ
    assert r.summary["quasi_static"]["map"]["feasible"] > 0
    # a cam too weak for the engine's torque: the demands beyond the capacity are counted, the run stays finite
    weak = load_scenario("midsize_wltc3b", {"cvt.cam_gain_N_per_Nm": 15.0})
    s = quasi_static(weak).summary
    assert s["quasi_static"]["traction_limited"]["count"] > 0
    assert all(math.isfinite(v) for v in s["energy_kJ"].values()) and math.isfinite(s["fuel_L_per_100km"])
    from vehicle.study import limit_warnings

    assert any("traction capacity" in w for w in limit_warnings({"variants": {"cvt": s}}))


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


# within 1.5 % with each of the trace's seconds in three parts; at 1 s the co-simulated driver's sub-second power
# swings, which a backward model on the trace cannot see, cost the two most transient cycles' co-simulation 0.7 and
# 1.0 % of the fuel and put them 1.6 and 1.7 % above it (docs/studies.md, measured)
TOLERANCE_1S = {c: 0.015 for c in CYCLES} | {"artemis_urban": 0.02, "us06": 0.02}

# the final-drive loss is a fixed fraction of |power|, and the co-simulated driver's sub-second swings between
# traction and engine braking add |power| that a 1 Hz trace has not: summed at 0.1 s the wheel's |power| is 4.4 %
# (WLTC 1), 2.1 % (JC08), 1.2 % (WLTC 3b) above its sum over 1 s (measured); the loss differs by 1.0 to 6.7 %
ITEM_TOLERANCE = {"engine_work": 0.03, "aerodynamic_drag": 0.03, "rolling_resistance": 0.03, "cvt_bearing": 0.03,
                  "final_drive": 0.08}


@pytest.mark.slow
@pytest.mark.parametrize("cycle", CYCLES)
def test_fuel_and_energies_agree_with_the_co_simulation(cycle_runs, cycle):
    scenario, _, cosim = cycle_runs[cycle]
    fine = quasi_static(scenario, substeps=3).summary
    assert fine["fuel_L_per_100km"] == pytest.approx(cosim["fuel_L_per_100km"], rel=0.015)
    qs = quasi_static(scenario).summary
    assert qs["fuel_L_per_100km"] == pytest.approx(cosim["fuel_L_per_100km"], rel=TOLERANCE_1S[cycle])
    work = cosim["energy_kJ"]["engine_work"]
    for item, tolerance in ITEM_TOLERANCE.items():
        # within a fraction of the item (or of 2 % of the engine work, for the small ones)
        assert abs(qs["energy_kJ"][item] - cosim["energy_kJ"][item]) <= tolerance * max(cosim["energy_kJ"][item],
                                                                                        0.02 * work), item


def test_light_engine_braking_burns_the_fuel_of_a_modulated_pedal(wltc):
    """Between closed throttle and zero torque, above the cut-off speed, the fuel is at most the mix of cut-off
    and zero load (linear in the torque), and never more than the steady point; below the cut-off speed it is the
    steady point."""
    from vehicle.quasistatic import engine_fuel

    tr = trace(wltc, "stepped")
    m, rpm = tr.engine_map, np.pi / 30
    w = np.array([1500.0 * rpm, 1000.0 * rpm])  # above and below the 1100 rpm cut-off speed
    t_ct = m.closed_throttle_torque(w)
    share = np.array([0.0, 0.25, 0.5, 0.9, 1.0])
    torque = t_ct[:, None] * (1.0 - share[None, :])  # from closed throttle to zero
    fuel = engine_fuel(tr, w[:, None], torque)
    steady = m.fuel_rate_and_slope(np.broadcast_to(w[:, None], torque.shape), torque)[0]
    idle = m.fuel_rate_and_slope(w, np.zeros(2))[0]
    assert np.all(fuel[0] <= idle[0] * share + 1e-12) and np.all(fuel[0] <= steady[0] + 1e-12)
    assert fuel[0, 0] == 0.0 and fuel[0, -1] == pytest.approx(idle[0])  # cut off at closed throttle; zero load
    assert np.any(fuel[0] < steady[0] - 1e-3)  # the steady light throttle burns more somewhere
    assert np.allclose(fuel[1], steady[1])  # no cut-off below its speed


def test_the_engine_speed_of_an_interval_is_the_filtered_targets_mean():
    """The target filter's value over an interval is its mean (exact for a held input), not the end value."""
    from vehicle.quasistatic import _lag

    tau, dt = 0.5, np.array([1.0, 1.0])
    y = _lag(np.array([100.0, 100.0]), dt, tau, 0.0)
    t = np.linspace(0.0, 1.0, 200_001)
    exact = 100.0 * (1.0 - np.exp(-t / tau))
    assert y[0] == pytest.approx(np.trapezoid(exact, t), rel=1e-9)
    second = 100.0 * (1.0 - np.exp(-(1.0 + t) / tau))  # the lag goes on from the first interval's end
    assert y[1] == pytest.approx(np.trapezoid(second, t), rel=1e-9)
