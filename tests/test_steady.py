import math

import pytest

from cvt_fmu.steady import TractionLimitError, max_input_torque, steady_state, torque_sweep
from cvt_fmu.traction import Quadrature
from cvt_fmu.variators import FullToroidalVariator, HalfToroidalVariator, PlanetaryVariator

W = 2000 * math.pi / 30
HT, FT, PL = HalfToroidalVariator(), FullToroidalVariator(), PlanetaryVariator()
FN = {HT.name: HT.normal_force_from_load_parameter(24.0), FT.name: FT.normal_force_from_load_parameter(24.0),
      PL.name: 1500.0}


def _capacity(v, ratio):
    return max_input_torque(v, W, FN[v.name], ideal_ratio=ratio)


def _cases():
    for v in (HT, FT, PL):
        lo, hi = v.ratio_range
        for ratio in (max(lo, 0.5), 1.0, min(hi, 2.0)):
            for frac in (0.05, 0.4, 0.9, -0.4):
                yield v, ratio, frac


CASES = list(_cases())


@pytest.fixture(scope="module")
def points():
    out = {}
    for v, ratio, frac in CASES:
        cap = _capacity(v, ratio) if frac > 0 else max_input_torque(v, W, FN[v.name], ideal_ratio=ratio, reverse=True)
        out[(v.name, ratio, frac)] = steady_state(v, W, FN[v.name], ideal_ratio=ratio, input_torque_Nm=frac * cap)
    return out


def _ids(case):
    v, r, f = case
    return f"{v.name}-{r:g}-{f:g}"


@pytest.mark.parametrize("case", CASES, ids=_ids)
def test_power_balance_closes(points, case):
    v, ratio, frac = case
    op = points[(v.name, ratio, frac)]
    n = v.n_rollers
    slip = n * sum(c.creep_velocity_m_s * c.traction_force_N for c in op.contacts)
    spin = n * sum(c.spin_rate_rad_s * c.spin_moment_Nm for c in op.contacts)
    bearing = n * v.roller_bearing_torque_Nm(op.roller_speed_rad_s, [c.normal_force_N for c in op.contacts],
                                             [c.traction_force_N for c in op.contacts], v.contacts(op.tilt_angle_rad))
    bearing *= op.roller_speed_rad_s
    if op.idler_speed_rad_s is not None:
        bearing += v.idler_bearing_torque_Nm(op.idler_speed_rad_s) * op.idler_speed_rad_s
    p_in = op.input_torque_Nm * op.input_speed_rad_s
    p_out = op.output_torque_Nm * op.output_speed_rad_s
    assert (slip, spin, bearing) == pytest.approx((op.power_loss.slip, op.power_loss.spin, op.power_loss.bearing), rel=1e-12)
    assert min(slip, spin, bearing) >= 0.0
    assert abs(p_in - p_out - slip - spin - bearing) < 1e-11 * abs(p_in)


@pytest.mark.parametrize("case", CASES, ids=_ids)
def test_efficiencies_are_bounded_and_consistent(points, case):
    v, ratio, frac = case
    op = points[(v.name, ratio, frac)]
    assert 0.0 < op.efficiency < 1.0
    assert 0.0 < op.speed_efficiency <= 1.0 and 0.0 < op.torque_efficiency <= 1.0
    assert op.efficiency == pytest.approx(op.speed_efficiency * op.torque_efficiency, rel=1e-12)
    delivered, absorbed = (op.output_power_W, op.input_power_W) if frac > 0 else (-op.input_power_W, -op.output_power_W)
    assert op.efficiency == pytest.approx(delivered / absorbed, rel=1e-12)
    assert op.input_torque_Nm == pytest.approx(frac * abs(op.input_torque_Nm) / abs(frac), rel=1e-12)
    # reverse power flow: the output drives, every creep (driven - driving) reverses
    assert all((c.creep > 0) == (frac > 0) for c in op.contacts if c.name != "sun")
    assert (op.output_torque_Nm > 0) == (frac > 0)
    assert op.traction_safety_factor > 1.0


TOROIDAL_CASES = [c for c in CASES if c[0] is not PL]


@pytest.mark.parametrize("case", TOROIDAL_CASES, ids=_ids)
def test_carbone_dimensionless_balances(points, case):
    """Carbone eqs 6-8, 19-24 hold between the reported creeps, spin ratios, mu, chi and torques."""
    v, ratio, frac = case
    op = points[(v.name, ratio, frac)]
    g, t, k = op.tilt_angle_rad, v.half_cone_angle_rad, v.aspect_ratio
    cin, cout = op.contact("input"), op.contact("output")
    r1, r3 = 1 + k - math.cos(t + g), 1 + k - math.cos(t - g)
    assert op.speed_efficiency == pytest.approx((1 - cin.creep) * (1 - cout.creep) if frac > 0 else
                                                1 / ((1 - cin.creep) * (1 - cout.creep)), rel=1e-12)  # eq 6
    assert cin.spin_ratio == pytest.approx(math.sin(t + g) - r1 / math.tan(t) * (1 - cin.creep), abs=1e-12)  # eq 7
    assert cout.spin_ratio == pytest.approx(math.sin(t - g) - r3 / (math.tan(t) * (1 - cout.creep)), abs=1e-12)  # eq 8
    assert op.t_in == pytest.approx(cin.traction_coefficient + cin.spin_coefficient * math.sin(t + g), rel=1e-10)  # eq 23
    assert op.t_out == pytest.approx(cout.traction_coefficient - cout.spin_coefficient * math.sin(t - g), rel=1e-10)
    if frac > 0:
        assert op.torque_efficiency == pytest.approx(op.t_out / op.t_in, rel=1e-10)  # eq 24
    t_bl = v.thrust_bearing.torque_Nm(2 * op.normal_force_N * math.cos(t)) / (op.normal_force_N * v.cavity_radius_m)
    assert (cin.traction_coefficient - cout.traction_coefficient) * math.sin(t) + \
        (cin.spin_coefficient * r1 + cout.spin_coefficient * r3) * math.cos(t) \
        == pytest.approx(t_bl, rel=1e-8, abs=1e-14)  # eq 21


PLANETARY_CASES = [c for c in CASES if c[0] is PL]


@pytest.mark.parametrize("case", PLANETARY_CASES, ids=_ids)
def test_planetary_dimensionless_relations(points, case):
    """Planetary eqs 13-17 as printed; eqs 31 and 34 with the spin-torque signs re-derived (docs/model.md)."""
    v, ratio, frac = case
    op = points[(v.name, ratio, frac)]
    g, t = op.tilt_angle_rad, math.pi / 4
    r0 = v.disc_radii_m[0] / v.ball_radius_m
    c0, c1, c2 = op.contact("input"), op.contact("sun"), op.contact("output")
    if frac > 0:
        assert op.actual_ratio == pytest.approx(op.ideal_ratio * (1 - c0.creep) * (1 - c2.creep), rel=1e-12)  # eq 13
    assert c0.spin_ratio == pytest.approx(r0 * math.tan(t + g) * (1 - c0.creep) - math.sin(t), abs=1e-10)  # eq 15
    assert c1.spin_ratio == pytest.approx(0.5 * math.tan(g) / (1 - c1.creep), abs=1e-10)  # eq 16
    assert c2.spin_ratio == pytest.approx(r0 * math.tan(t - g) / (1 - c2.creep) - math.sin(t), abs=1e-10)  # eq 17
    # eq 31 re-derived: t0 = mu0 - chi0 sin(theta0), t2 = mu2 + chi2 sin(theta2)
    assert op.t_in == pytest.approx(c0.traction_coefficient - c0.spin_coefficient * math.sin(t), rel=1e-10)
    assert op.t_out == pytest.approx(c2.traction_coefficient + c2.spin_coefficient * math.sin(t), rel=1e-10)
    if frac > 0:  # eq 34 re-derived
        assert op.torque_efficiency == pytest.approx(op.ideal_ratio * op.t_out / op.t_in, rel=1e-10)


def test_output_torque_mode_inverts_input_torque_mode():
    for v in (HT, PL):
        for t_in in (0.3 * _capacity(v, 1.2), -0.2 * _capacity(v, 1.2)):
            op = steady_state(v, W, FN[v.name], ideal_ratio=1.2, input_torque_Nm=t_in)
            back = steady_state(v, W, FN[v.name], ideal_ratio=1.2, output_torque_Nm=op.output_torque_Nm)
            assert back.input_torque_Nm == pytest.approx(t_in, rel=1e-9)
            assert back.efficiency == pytest.approx(op.efficiency, rel=1e-9)


def test_traction_limit_error_states_the_capacity():
    cap = _capacity(HT, 1.0)
    assert steady_state(HT, W, FN[HT.name], ideal_ratio=1.0, input_torque_Nm=0.999 * cap).traction_safety_factor > 1.0
    with pytest.raises(TractionLimitError, match="capacity") as err:
        steady_state(HT, W, FN[HT.name], ideal_ratio=1.0, input_torque_Nm=1.01 * cap)
    assert err.value.capacity_Nm == pytest.approx(cap, rel=1e-5)
    assert f"{cap:g}"[:5] in str(err.value)
    with pytest.raises(TractionLimitError, match="output_torque_Nm"):
        steady_state(HT, W, FN[HT.name], ideal_ratio=1.0, output_torque_Nm=1.2 * cap)
    # a tighter creep limit lowers the capacity; the capacity grows with the clamping force
    assert max_input_torque(HT, W, FN[HT.name], ideal_ratio=1.0, max_creep=0.02) < cap
    assert max_input_torque(HT, W, 1.5 * FN[HT.name], ideal_ratio=1.0) > 1.3 * cap


def test_safety_factor_is_one_at_the_creep_limit():
    cap = _capacity(PL, 1.0)
    op = steady_state(PL, W, 1500.0, ideal_ratio=1.0, input_torque_Nm=0.9999 * cap)
    assert op.traction_safety_factor == pytest.approx(1.0, abs=0.01)
    assert max(abs(c.creep) for c in op.contacts) == pytest.approx(0.1, rel=0.02)


@pytest.mark.parametrize("v", [HT, FT, PL], ids=lambda v: v.name)
def test_result_is_converged_in_the_quadrature(v):
    cap = _capacity(v, 1.3)
    for frac in (0.1, 0.6):
        a = steady_state(v, W, FN[v.name], ideal_ratio=1.3, input_torque_Nm=frac * cap)
        b = steady_state(v, W, FN[v.name], ideal_ratio=1.3, input_torque_Nm=frac * cap, quadrature=Quadrature(64, 64))
        assert abs(a.efficiency - b.efficiency) < 1e-4
        assert a.contact("input").creep == pytest.approx(b.contact("input").creep, rel=1e-3)


def test_sweep_matches_single_points():
    torques = [5.0, 20.0, -10.0, 1e4]
    ops = torque_sweep(PL, W, 1500.0, torques, ideal_ratio=0.8)
    assert ops[-1] is None
    for t, op in zip(torques[:3], ops):
        single = steady_state(PL, W, 1500.0, ideal_ratio=0.8, input_torque_Nm=t)
        assert op.efficiency == pytest.approx(single.efficiency, rel=1e-9)


def test_json_dict_has_the_documented_keys():
    d = steady_state(PL, W, 1500.0, ideal_ratio=1.0, input_torque_Nm=10.0).to_dict()
    for key in ("efficiency", "speed_efficiency", "torque_efficiency", "ideal_ratio", "actual_ratio", "tilt_angle_rad",
                "input_torque_Nm", "output_torque_Nm", "normal_force_N", "max_pressure_Pa", "t_in", "t_out"):
        assert isinstance(d[key], float)
    assert set(d["creep"]) == {"input", "sun", "output"}
    assert set(d["power_loss_W"]) >= {"slip", "spin", "bearing"}


@pytest.mark.parametrize("kwargs, name", [
    ({"input_speed_rad_s": 0.0}, "input_speed_rad_s"),
    ({"input_speed_rad_s": float("nan")}, "input_speed_rad_s"),
    ({"normal_force_N": -5.0}, "normal_force_N"),
    ({"input_torque_Nm": float("inf")}, "input_torque_Nm"),
    ({"ideal_ratio": 7.0}, "ideal_ratio"),
    ({"ideal_ratio": None, "tilt_angle_rad": 0.7}, "tilt_angle_rad"),
    ({"max_creep": 0.0}, "max_creep"),
])
def test_bad_input(kwargs, name):
    args = dict(input_speed_rad_s=W, normal_force_N=1500.0, ideal_ratio=1.0, input_torque_Nm=10.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        steady_state(PL, **args)


def test_ambiguous_demands_are_rejected():
    with pytest.raises(ValueError, match="exactly one of ideal_ratio and tilt_angle_rad"):
        steady_state(PL, W, 1500.0, ideal_ratio=1.0, tilt_angle_rad=0.0, input_torque_Nm=1.0)
    with pytest.raises(ValueError, match="exactly one of input_torque_Nm and output_torque_Nm"):
        steady_state(PL, W, 1500.0, ideal_ratio=1.0)
