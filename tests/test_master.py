"""The co-simulation master: connections, Jacobi exchange, recording, errors, repeated runs."""

import pytest

from vehicle.cosim.fmus import fmu_path
from vehicle.cosim.master import Component, CoSimulationError, System, simulate


def car(brake=0.0, speed=20.0):
    from vehicle.design.scenario import cycle_path

    return System({"chassis": Component(str(fmu_path("chassis")), {"initial_speed_m_s": speed}),
                   "driver": Component(str(fmu_path("driver", cycles=[str(cycle_path("hwfet"))])), {"cycle": "hwfet"})},
                  [(("driver", "vehicle_speed_m_s"), ("chassis", "speed_m_s"))])


def test_jacobi_exchange_passes_the_last_points_outputs():
    # the driver sees the chassis speed of the previous communication point: its error output lags one step
    r = simulate(car(), 1.0, 0.01, ["chassis.speed_m_s", "driver.speed_error_kmh", "driver.target_speed_m_s"])
    v, err, target = r["chassis.speed_m_s"], r["driver.speed_error_kmh"], r["driver.target_speed_m_s"]
    for k in range(1, 50):
        assert err[k] == pytest.approx((target[k] - v[k - 1]) * 3.6, abs=1e-12)
    assert len(r.time) == 101 and r.time[-1] == pytest.approx(1.0)


def test_recording_interval_and_final_values():
    r = simulate(car(), 2.0, 0.01, ["chassis.distance_m"], record_interval=0.5)
    assert list(r.time) == pytest.approx([0.0, 0.5, 1.0, 1.5, 2.0])
    assert r.final["chassis.distance_m"] == r["chassis.distance_m"][-1]


def test_unknown_component_or_variable_is_a_clear_error():
    bad = System(car().components, [(("driver", "vehicle_speed_m_s"), ("wheels", "speed_m_s"))])
    with pytest.raises(ValueError, match="no component 'wheels'"):
        simulate(bad, 1.0, 0.01)
    with pytest.raises(ValueError, match="has no variable 'speed_mph'"):
        simulate(car(), 1.0, 0.01, ["chassis.speed_mph"])


def test_a_failing_fmu_raises_with_its_log_and_the_process_goes_on():
    system = car()
    system.components["chassis"].start["mass_kg"] = 0.0
    with pytest.raises(CoSimulationError, match=r"chassis: setting mass_kg = 0.0 failed: .*mass_kg = 0 is outside the "
                                                r"allowed range \(0, 100000\]"):
        simulate(system, 1.0, 0.01)
    assert simulate(car(), 0.1, 0.01, ["chassis.speed_m_s"])["chassis.speed_m_s"][-1] > 0  # next run fine


def test_many_runs_in_one_process():
    for _ in range(12):
        assert simulate(car(), 0.05, 0.01, ["chassis.speed_m_s"])["chassis.speed_m_s"][-1] > 19.0


@pytest.mark.parametrize("stop", [pytest.param(120.0, id="120 s"), pytest.param(1800.0, id="WLTC 3b", marks=pytest.mark.slow)])
def test_the_fuel_does_not_depend_on_the_hosts_time_arithmetic(stop):
    # Ecos and OMSimulator keep their time as a running sum (t += h): they land a few 1e-13 s before a breakpoint of
    # the trace, which the driver takes as the breakpoint; the fuel is the project's to 1e-9
    from vehicle.cosim.system import build_system
    from vehicle.design.resolved import resolve

    system = build_system(resolve("midsize_wltc3b"), "cvt")
    fuel = [simulate(system, stop, 0.01, ["engine.fuel_mass_g"], time_arithmetic=how)["engine.fuel_mass_g"][-1]
            for how in ("product", "sum")]
    assert fuel[0] > 0.0 and fuel[1] == pytest.approx(fuel[0], rel=1e-9)


def test_a_bad_time_arithmetic_is_refused():
    with pytest.raises(ValueError, match="time_arithmetic = 'kahan' is not one of 'product', 'sum'"):
        simulate(car(), 1.0, 0.01, time_arithmetic="kahan")


def test_the_fmus_are_extracted_once_per_process_and_removed_at_its_exit(tmp_path):
    """Every run had extracted its FMUs into a folder of its own and never removed it (a cold CVT car left 242 MB
    per run in the temporary folder): now one folder per FMU file and process, gone when the process ends."""
    import os
    import subprocess
    import sys
    import textwrap

    car()  # the FMUs built here: the child only runs them
    temp = tmp_path / "tmp"
    temp.mkdir()
    script = textwrap.dedent(f"""
        import os, sys
        sys.path.insert(0, {os.path.dirname(__file__)!r})
        from test_master import car
        from vehicle.cosim.master import simulate
        for _ in range(3):
            simulate(car(), 0.05, 0.01, ["chassis.speed_m_s"])
        print(len(os.listdir({str(temp)!r})))
    """)
    env = {**os.environ, "TMPDIR": str(temp)}
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert int(out.stdout.split()[-1]) == 2  # the chassis's and the driver's, after three runs
    assert os.listdir(temp) == []
