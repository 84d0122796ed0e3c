"""The papers' statements about their figures, checked against the recomputed figures."""

import csv
import json
import math

import numpy as np
import pytest

from cvt_fmu.figures import (
    FIGURES,
    LOAD_PARAMETERS,
    PLANETARY_RATIOS,
    carbone_sweep,
    fig_carbone_07,
    planetary_sweep,
    write_figures,
)
from cvt_fmu.steady import max_input_torque
from cvt_fmu.variators import FullToroidalVariator, HalfToroidalVariator, PlanetaryVariator

HT, FT = "half-toroidal", "full-toroidal"


def at(ops, x, quantity, along=lambda op: op.t_in):
    xs = np.array([along(op) for op in ops])
    assert xs[0] <= np.min(x) and np.max(x) <= xs[-1], "interpolation point outside the computed range"
    return np.interp(x, xs, [quantity(op) for op in ops])


def efficiency(op):
    return op.efficiency


def test_fig8_half_toroidal_above_90_percent_over_most_of_the_range():
    ops = carbone_sweep(HT)
    t = np.linspace(ops[0].t_in, ops[-1].t_in, 500)
    assert np.mean(at(ops, t, efficiency) > 0.9) > 0.5


def test_fig8_full_toroidal_several_points_lower():
    t = np.linspace(0.02, 0.09, 15)
    gap = at(carbone_sweep(HT), t, efficiency) - at(carbone_sweep(FT), t, efficiency)
    assert np.all(gap > 0.02) and np.all(gap < 0.07)  # paper: "about 4-5 % points"


def test_max_pressure_at_load_parameter_24():
    # section 5: R = 24 corresponds to a maximum pressure of 2.2-2.3 GPa
    assert 2.2e9 <= carbone_sweep(HT)[0].max_pressure_Pa <= 2.3e9
    assert 2.2e9 <= carbone_sweep(FT)[0].max_pressure_Pa <= 2.35e9  # FT: 2.32 GPa, see docs/model.md


def test_fig9_fig11_where_the_full_toroidal_loses():
    ht, ft = carbone_sweep(HT), carbone_sweep(FT)
    low, high = np.linspace(0.01, 0.03, 5), np.linspace(0.05, 0.09, 5)
    # low t_in: worse torque efficiency (Fig 9); mid and high t_in: worse speed efficiency (Fig 11)
    assert np.all(at(ft, low, lambda op: op.torque_efficiency) < at(ht, low, lambda op: op.torque_efficiency) - 0.02)
    assert np.all(at(ft, high, lambda op: op.speed_efficiency) < at(ht, high, lambda op: op.speed_efficiency) - 0.01)
    # the efficiency is best at high t_in
    for ops in (ht, ft):
        assert np.argmax([op.efficiency for op in ops]) > len(ops) // 2


def test_fig10_half_toroidal_has_the_larger_spin_moment():
    t = np.linspace(0.005, 0.05, 10)
    chi = lambda op: op.contact("input").spin_coefficient  # noqa: E731
    assert np.all(at(carbone_sweep(HT), t, chi) > 1.15 * at(carbone_sweep(FT), t, chi))
    assert 0.0 < at(carbone_sweep(HT), 0.005, chi) < 0.003  # the range of Fig 10


def test_fig12_full_toroidal_needs_more_creep():
    t = np.linspace(0.01, 0.08, 8)
    cr = lambda op: 1.0 - op.speed_efficiency  # noqa: E731
    tout = lambda op: op.t_out  # noqa: E731
    assert np.all(at(carbone_sweep(FT), t, cr, tout) > 2.0 * at(carbone_sweep(HT), t, cr, tout))


def test_half_toroidal_transmits_more_torque_at_a_practical_creep():
    # abstract: higher maximum transmissible torque for the HT; section 4: creeps are limited to 2-3 %
    w = 2000 * math.pi / 30
    t_max = {}
    for v in (HalfToroidalVariator(), FullToroidalVariator()):
        fn = v.normal_force_from_load_parameter(24.0)
        t_max[v.name] = max_input_torque(v, w, fn, ideal_ratio=1.0, max_creep=0.03) / v.torque_scales_Nm(fn, 0.0)[0]
    assert t_max[HT] > 1.1 * t_max[FT]


@pytest.mark.slow
def test_fig13_fig14_efficiency_rises_with_the_load_parameter():
    for variator in (HT, FT):
        for t in (0.02, 0.04, 0.06):
            eta = [at(carbone_sweep(variator, 1.0, r), t, efficiency) for r in LOAD_PARAMETERS]
            assert np.all(np.diff(eta) > 0), (variator, t, eta)
    # the full-toroidal variator is the more sensitive one, and overtakes the HT at R = 48
    span = {v: at(carbone_sweep(v, 1.0, 48.0), 0.03, efficiency) - at(carbone_sweep(v, 1.0, 18.0), 0.03, efficiency)
            for v in (HT, FT)}
    assert span[FT] > 2 * span[HT]
    assert at(carbone_sweep(FT, 1.0, 48.0), 0.03, efficiency) > at(carbone_sweep(HT, 1.0, 48.0), 0.03, efficiency)
    # too large R reduces the traction capability
    for v in (HT, FT):
        assert carbone_sweep(v, 1.0, 48.0)[-1].t_in < carbone_sweep(v, 1.0, 36.0)[-1].t_in


@pytest.mark.slow
def test_fig15_half_toroidal_depends_on_the_ratio_full_toroidal_does_not():
    for t in (0.01, 0.02, 0.05):
        spread = {v: np.ptp([at(carbone_sweep(v, r, 24.0), t, efficiency) for r in (2 / 3, 1.0, 1.5)]) for v in (HT, FT)}
        assert spread[HT] > 5 * spread[FT]
        assert spread[FT] < 0.003


def test_fig7_same_subsurface_shear_for_both_variators():
    fig = fig_carbone_07(n=31)
    ht, ft = np.array(fig.series(HT).y), np.array(fig.series(FT).y)
    k = int(np.argmin(abs(np.array(fig.series(HT).x) - 1.0)))
    assert ht[k] == pytest.approx(ft[k], rel=0.02)  # equal at sr_ID = 1 by the choice of r22 (eq 38)
    assert np.max(np.abs(ht / ft - 1)) < 0.03  # almost equal over the whole range


def test_planetary_fig8_above_90_percent_in_the_middle():
    for ratio in (0.63, 1.0, 1.6):
        ops = planetary_sweep(ratio)
        assert np.all(at(ops, np.linspace(20.0, 0.6 * ops[-1].input_torque_Nm, 6), efficiency,
                         lambda op: op.input_torque_Nm) > 0.9)


def test_planetary_fig6_speed_efficiency_falls_with_torque():
    for ratio in PLANETARY_RATIOS:
        speed = [op.speed_efficiency for op in planetary_sweep(ratio)]
        assert np.all(np.diff(speed) < 0) and speed[-1] < speed[0] - 0.02


def test_planetary_fig7_torque_efficiency_falls_away_from_ratio_1():
    torque = {r: float(at(planetary_sweep(r), 10.0, lambda op: op.torque_efficiency, lambda op: op.input_torque_Nm))
              for r in PLANETARY_RATIOS}
    assert torque[1.0] > torque[1.6] > torque[2.5]
    assert torque[1.0] > torque[0.63] > torque[0.4]


def test_planetary_fig3_fig4_larger_ratio_range_more_spin():
    ranges, spins = [], []
    for deg in (30, 45, 60):
        th = math.radians(deg)
        v = PlanetaryVariator(input_contact_angle_rad=th, output_contact_angle_rad=th)
        lo, hi = v.ratio_range
        ranges.append(hi / lo)
        g = np.linspace(*v.tilt_range_rad, 101)
        spins.append(np.mean([max(abs(s) for s in v.no_slip_spin_ratios(x).values()) for x in g]))
    assert np.all(np.diff(ranges) > 0) and np.all(np.diff(spins) > 0)


def test_write_figures_writes_plot_data_and_setup(tmp_path):
    (png,) = write_figures(tmp_path, ["carbone_05"])
    assert png.exists() and png.stat().st_size > 10_000
    rows = list(csv.DictReader(open(tmp_path / "carbone2004_fig05.csv")))
    assert {r["series"] for r in rows} == {HT, FT}
    assert json.loads((tmp_path / "carbone2004_fig05.json").read_text())["setup"]["input_speed_rpm"] == 2000
    assert len(FIGURES) == 15
