import math

import numpy as np
import pytest

from cvt_fmu.dynamics import OUTPUTS, Clamping, DynamicCVT, DynamicParameters
from cvt_fmu.steady import steady_state
from cvt_fmu.traction import Quadrature
from cvt_fmu.variators import FullToroidalVariator, HalfToroidalVariator, PlanetaryVariator

W = 2000 * math.pi / 30
CASES = {"planetary": [(1.0, 20.0), (0.7, 15.0), (1.8, 30.0), (1.0, -10.0)],
         "half-toroidal": [(1.0, 120.0), (0.7, 80.0), (1.6, 150.0), (1.0, -60.0)],
         "full-toroidal": [(1.0, 120.0), (1.6, 150.0), (0.7, -60.0)]}
VARIATORS = {"planetary": PlanetaryVariator(), "half-toroidal": HalfToroidalVariator(),
             "full-toroidal": FullToroidalVariator()}


@pytest.fixture(scope="module")
def models():
    return {name: DynamicCVT(v) for name, v in VARIATORS.items()}


def step(model, dt, torque, load_speed, ratio, normal_force=None):
    inputs = {"input_torque_Nm": torque, "load_speed_rad_s": load_speed, "ratio_command": ratio}
    if normal_force is not None:
        inputs["normal_force_command_N"] = normal_force
    return model.step(dt, inputs)


def run(model, seconds, dt, torque, load_speed, ratio, normal_force=None):
    for _ in range(int(round(seconds / dt))):
        step(model, dt, torque, load_speed, ratio, normal_force)


def audit_error(o):
    return abs(o["energy_balance_residual_J"]) / max(abs(o["energy_input_J"]), 1.0)


@pytest.mark.parametrize("name, ratio, torque", [(n, r, t) for n, cases in CASES.items() for r, t in cases])
def test_settles_to_the_steady_state_solution(models, name, ratio, torque):
    model = models[name]
    model.reset(W, ratio)
    run(model, 20.0, 0.02, torque, W * ratio, ratio)
    o = model.outputs
    op = steady_state(VARIATORS[name], o["input_speed_rad_s"], model.parameters.normal_force_N,
                      tilt_angle_rad=o["tilt_angle_rad"], input_torque_Nm=torque, quadrature=Quadrature(48, 48))
    assert o["efficiency"] == pytest.approx(op.efficiency, abs=1e-3)  # within 0.1 percentage points
    assert o["creep_input"] == pytest.approx(op.contact("input").creep, rel=0.01)
    assert o["creep_output"] == pytest.approx(op.contact("output").creep, rel=0.01)
    assert o["output_torque_Nm"] == pytest.approx(op.output_torque_Nm, rel=1e-3)
    assert o["loss_spin_W"] == pytest.approx(op.power_loss.spin, rel=1e-3)
    assert o["loss_bearing_W"] == pytest.approx(op.power_loss.bearing, rel=1e-4)  # same bearing law in C and Python
    assert o["actual_ratio"] == pytest.approx(op.actual_ratio, rel=1e-5)
    assert o["max_pressure_Pa"] == pytest.approx(op.max_pressure_Pa, rel=1e-3)
    assert audit_error(o) < 1e-6


def test_energy_audit_closes_through_torque_steps_shifts_and_reversal(models):
    model = models["half-toroidal"]
    model.reset(W, 1.0)
    schedule = [(0.3, 0.0, 1.0), (0.3, 200.0, 1.0), (0.5, 200.0, 1.8), (0.3, -80.0, 1.8), (0.5, 150.0, 0.6),
                (0.2, 0.0, 0.6)]
    rng = np.random.default_rng(0)
    for seconds, torque, ratio in schedule:
        t = 0.0
        while t < seconds:
            dt = rng.uniform(1e-4, 2e-2)
            step(model, dt, torque, W * ratio * 0.98, ratio)
            t += dt
        o = model.outputs
        assert audit_error(o) < 1e-6
        assert all(math.isfinite(x) for x in o.values())
    # losses are dissipative over the run, and the cumulative ones add up
    assert min(o["energy_slip_J"], o["energy_spin_J"], o["energy_bearing_J"], o["energy_shaft_damping_J"]) > 0.0


def test_start_from_rest_and_standstill(models):
    model = models["planetary"]
    model.reset(0.0, 1.0)
    assert model.output("input_speed_rad_s") == 0.0 and model.output("efficiency") == 0.0
    run(model, 0.5, 0.01, 0.0, 0.0, 1.0)  # nothing moves
    assert model.output("input_speed_rad_s") == 0.0
    run(model, 1.0, 0.01, 5.0, 0.0, 1.0)  # torque against a held load: the shaft winds up, no NaN
    o = model.outputs
    assert all(math.isfinite(x) for x in o.values())
    assert o["output_torque_Nm"] > 0.0
    # the load starts to turn: the CVT follows and delivers power
    for k in range(300):
        step(model, 0.01, 20.0, 0.5 * k, 1.0)
    o = model.outputs
    assert o["output_power_W"] > 0.0 and o["input_speed_rad_s"] > 100.0
    assert audit_error(o) < 1e-6


@pytest.mark.parametrize("name", ["planetary", "half-toroidal"])
def test_communication_step_sizes_agree(models, name):
    """Torque step and shift, with steps of 1e-4, 1e-3 and 2e-2 s and variable ones: same trajectory."""
    model = models[name]
    t_max = 40.0 if name == "planetary" else 200.0  # up to about 80 % of the traction capacity
    results = {}
    for label in ("1e-4", "1e-3", "2e-2", "variable"):
        model.reset(W, 1.0)
        rng = np.random.default_rng(1)
        t, samples = 0.0, []
        for t_sample in (0.5, 1.5, 2.5):
            while t < t_sample - 1e-12:
                dt = {"1e-4": 1e-4, "1e-3": 1e-3, "2e-2": 2e-2}.get(label) or rng.uniform(1e-4, 2e-2)
                dt = min(dt, t_sample - t)
                torque = t_max if t >= 0.2 else 0.3 * t_max
                ratio = 1.0 + 0.5 * min(max(t - 1.0, 0.0), 1.0)
                step(model, dt, torque, W, ratio)
                t += dt
            samples.append([model.output(k) for k in ("input_speed_rad_s", "output_torque_Nm", "efficiency")])
        results[label] = np.array(samples)
    ref = results["1e-4"]
    for label, res in results.items():
        assert np.allclose(res[:, 0], ref[:, 0], rtol=5e-3), (label, res, ref)
        assert np.allclose(res[:, 1], ref[:, 1], rtol=0.02, atol=0.01 * t_max), (label, res, ref)
        assert np.allclose(res[:, 2], ref[:, 2], atol=5e-3), (label, res, ref)


def test_actuator_lag_rate_limit_and_saturation(models):
    model = models["half-toroidal"]
    model.reset(W, 1.0)
    p = model.parameters
    step(model, 0.01, 50.0, W, 2.0)
    tilt_target = model.variator.tilt_angle(2.0)
    moved = model.output("tilt_angle_rad")
    # first-order lag (tau = 0.05 s) limited to 1 rad/s
    assert moved == pytest.approx(min(tilt_target * (1 - math.exp(-0.01 / p.actuator_time_constant_s)),
                                      p.actuator_rate_limit_rad_s * 0.01), rel=1e-9)
    assert model.output("ratio_command_saturated") == 0.0
    run(model, 3.0, 0.01, 50.0, W * 2.0, 5.0)  # beyond the range: saturated to the largest ratio, and reported
    assert model.output("ratio_command_saturated") == 1.0
    assert model.output("ideal_ratio") == pytest.approx(2.0, rel=1e-9)


def test_clamping_laws():
    v = PlanetaryVariator()
    cam = DynamicCVT(v, DynamicParameters(clamping_mode=Clamping.CAM, cam_preload_N=500.0, cam_gain_N_per_Nm=60.0,
                                          normal_force_min_N=400.0, normal_force_max_N=5000.0))
    cam.reset(W, 1.0)
    step(cam, 0.01, 20.0, W, 1.0)
    assert cam.output("contact_normal_force_N") == pytest.approx(500.0 + 60.0 * 20.0)
    assert cam.output("clamping_force_N") == pytest.approx(4 * 1700.0 * math.sin(math.pi / 4))
    ext = DynamicCVT(v, DynamicParameters(clamping_mode=Clamping.EXTERNAL, normal_force_min_N=400.0, normal_force_max_N=5000.0))
    ext.reset(W, 1.0)
    step(ext, 0.01, 20.0, W, 1.0, normal_force=2500.0)
    assert ext.output("contact_normal_force_N") == pytest.approx(2500.0)
    # more clamping, more traction reserve at the same torque
    low = ext.output("traction_safety_factor")
    step(ext, 0.01, 20.0, W, 1.0, normal_force=4000.0)
    assert ext.output("traction_safety_factor") > low
    state = ext.state.copy()
    with pytest.raises(ValueError, match=r"normal_force_command_N = -5 is outside the allowed range"):
        step(ext, 0.01, 20.0, W, 1.0, normal_force=-5.0)
    ext.inputs[3] = 0.0  # the kernel's own check, for a caller that writes the inputs directly
    assert ext.advance(0.01) == 11 and "must be positive" in ext.message
    assert np.array_equal(ext.state, state)  # a rejected step leaves the state unchanged


@pytest.mark.parametrize("torque", [8.9, 24.0])
def test_between_load_nodes_the_losses_follow_the_steady_solver(torque):
    """Under a clamping law the contact tables hold 5 log-spaced normal forces; at the geometric middle between two
    the model settles to the steady solution at its normal force (measured: spin +5.2 % and +1.9 %, slip -3.2 % and
    -0.4 %; a combination of the corners' forces and moments themselves gave +52 % in spin)."""
    v = PlanetaryVariator()
    model = DynamicCVT(v, DynamicParameters(clamping_mode=Clamping.CAM, cam_preload_N=500.0, cam_gain_N_per_Nm=60.0,
                                            normal_force_min_N=400.0, normal_force_max_N=5000.0))
    nodes = model.parameters.table_forces_N
    model.reset(W, 1.0)
    run(model, 20.0, 0.02, torque, W, 1.0)
    o = model.outputs
    fn = o["contact_normal_force_N"]
    k = np.searchsorted(nodes, fn)
    assert math.log(fn / nodes[k - 1]) == pytest.approx(math.log(nodes[k] / fn), rel=0.02)  # in the middle
    op = steady_state(v, o["input_speed_rad_s"], fn, tilt_angle_rad=o["tilt_angle_rad"], input_torque_Nm=torque,
                      quadrature=Quadrature(48, 48))
    assert o["loss_spin_W"] == pytest.approx(op.power_loss.spin, rel=0.06)
    assert o["loss_slip_W"] == pytest.approx(op.power_loss.slip, rel=0.04)
    assert o["efficiency"] == pytest.approx(op.efficiency, abs=1e-3)
    assert o["max_pressure_Pa"] == pytest.approx(op.max_pressure_Pa, rel=1e-3)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_inputs_are_rejected(models, bad):
    model = models["planetary"]
    model.reset(W, 1.0)
    state = model.state.copy()
    with pytest.raises(ValueError, match="input_torque_Nm = .* is not a finite number"):
        step(model, 0.01, bad, W, 1.0)
    model.inputs[0] = bad  # the kernel's own check
    assert model.advance(0.01) == 10 and "input_torque_Nm" in model.message
    assert np.array_equal(model.state, state)


def test_state_round_trip_is_bit_identical(models):
    model = models["full-toroidal"]
    model.reset(W, 1.0)
    run(model, 0.2, 0.01, 100.0, W, 1.3)
    saved = model.get_state()
    run(model, 0.3, 0.01, 100.0, W, 1.3)
    first = model.out.copy()
    model.set_state(saved)
    run(model, 0.3, 0.01, 100.0, W, 1.3)
    assert np.array_equal(model.out, first)


def test_inertias_follow_the_geometry():
    v = PlanetaryVariator()
    j = DynamicCVT(v).inertias_kg_m2
    m_ball = v.solid.density_kg_m3 * 4 / 3 * math.pi * v.ball_radius_m**3
    assert j["roller"] == pytest.approx(0.4 * m_ball * v.ball_radius_m**2)
    bigger = DynamicCVT(PlanetaryVariator(ball_radius_m=0.06)).inertias_kg_m2
    assert bigger["roller"] == pytest.approx(j["roller"] * 1.2**5)
    own = DynamicCVT(v, DynamicParameters(roller_inertia_kg_m2=0.01, lumped_input_inertia_kg_m2=0.2)).inertias_kg_m2
    assert own["roller"] == 0.01 and own["input"] == pytest.approx(j["input"] + 0.2)


@pytest.mark.parametrize("kwargs, name", [({"shaft_stiffness_Nm_per_rad": 0.0}, "shaft_stiffness_Nm_per_rad"),
                                          ({"clamping_mode": 7}, "clamping_mode"),
                                          ({"roller_inertia_kg_m2": -1.0}, "roller_inertia_kg_m2"),
                                          ({"max_internal_step_s": 1.0}, "max_internal_step_s")])
def test_bad_parameters(kwargs, name):
    with pytest.raises(ValueError, match=name):
        DynamicParameters(**kwargs)


def test_outputs_are_named_and_unique():
    names = [v.name for v in OUTPUTS]
    assert len(set(names)) == len(names)
    assert all(v.unit and v.description for v in OUTPUTS)
