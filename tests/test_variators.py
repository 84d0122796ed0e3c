import math

import numpy as np
import pytest

from cvt_fmu.variators import VARIATORS, FullToroidalVariator, HalfToroidalVariator, PlanetaryVariator, make_variator

ALL = [PlanetaryVariator(), HalfToroidalVariator(), FullToroidalVariator()]


def _rot(axis, angle):
    """Rotation matrix about a unit axis (Rodrigues)."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


@pytest.mark.parametrize("v", ALL, ids=lambda v: v.name)
def test_ratio_and_tilt_are_inverse(v):
    for r in np.geomspace(*v.ratio_range, 9):
        assert v.ideal_ratio(v.tilt_angle(r)) == pytest.approx(r, rel=1e-12)


def test_planetary_ratio_eq_7_and_tilt_range_eq_9():
    v = PlanetaryVariator()
    # eq 8 for theta0 = theta2: tau = cos(theta - g) / cos(theta + g)
    for g in np.linspace(-0.5, 0.5, 7):
        assert v.ideal_ratio(g) == pytest.approx(math.cos(math.pi / 4 - g) / math.cos(math.pi / 4 + g))
    # eq 9 with the 0.8 safety factor: +-0.8 x 45 deg
    assert v.tilt_range_rad == pytest.approx((-0.8 * math.pi / 4, 0.8 * math.pi / 4))
    v2 = PlanetaryVariator(input_contact_angle_rad=math.radians(30), output_contact_angle_rad=math.radians(60))
    assert v2.tilt_range_rad == pytest.approx((0.8 * math.radians(-30), 0.8 * math.radians(60)))


def test_toroidal_ratio_eq_5():
    v = HalfToroidalVariator()
    for g in np.linspace(*v.tilt_range_rad, 5):
        k, t = 0.625, math.pi / 3
        assert v.ideal_ratio(g) == pytest.approx((1 + k - math.cos(t + g)) / (1 + k - math.cos(t - g)))
    assert v.ratio_range == (0.5, 2.0)


def _vector_kinematics(v, tilt):
    """Rolling speeds and spins from 3D angular velocity vectors, built independently of Contact.

    The roller axis and contact points are placed by rotating the untilted geometry about the tangential z
    axis through the roller centre; the discs turn about x. Returns, per contact, the surface velocities of
    body and roller at the contact and the relative spin (body - roller) about the outward roller normal.
    """
    z = np.array([0.0, 0.0, 1.0])
    ex = np.array([1.0, 0.0, 0.0])
    if isinstance(v, PlanetaryVariator):
        rb, k = v.ball_radius_m, v.aspect_ratio
        centre = np.array([0.0, rb * (1 + k), 0.0])
        t0, t2 = v.input_contact_angle_rad, v.output_contact_angle_rad
        normals = {"input": np.array([-math.sin(t0), math.cos(t0), 0]), "sun": np.array([0.0, -1.0, 0]),
                   "output": np.array([math.sin(t2), math.cos(t2), 0])}
        points = {n: centre + rb * c for n, c in normals.items()}
        axis = _rot(z, -tilt) @ ex  # the ball axis tilts by -gamma about z
    else:
        r0, k, t = v.cavity_radius_m, v.aspect_ratio, v.half_cone_angle_rad
        centre = np.array([0.0, r0 * (1 + k), 0.0])
        down = np.array([0.0, -1.0, 0.0])
        axis = _rot(z, -tilt) @ down  # roller axis at gamma from the radial line (sign: sr_ID rises with gamma)
        normals = {"input": _rot(z, -t) @ axis, "output": _rot(z, t) @ axis}
        points = {n: centre + r0 * c for n, c in normals.items()}
    return centre, axis, normals, points


@pytest.mark.parametrize("v", ALL, ids=lambda v: v.name)
@pytest.mark.parametrize("frac", [-0.9, -0.3, 0.0, 0.5, 1.0])
def test_contact_geometry_matches_vector_kinematics(v, frac):
    lo, hi = v.tilt_range_rad
    tilt = frac * (hi if frac > 0 else -lo)
    centre, axis, normals, points = _vector_kinematics(v, tilt)
    ex = np.array([1.0, 0.0, 0.0])
    for c in v.contacts(tilt):
        p, n = points[c.name], normals[c.name]
        assert c.body_radius_m == pytest.approx(p[1])
        # roller surface velocity for unit roller speed: axis x (P - C)
        assert c.roller_arm_m == pytest.approx(np.cross(axis, p - centre)[2], abs=1e-15)
        assert c.normal_axial == pytest.approx(n @ ex, abs=1e-15)
        assert c.normal_roller == pytest.approx(n @ axis, abs=1e-15)


def test_spin_ratios_reproduce_the_papers_closed_forms():
    # Carbone eq 9: (sigma21)no-slip = (cos g - (1 + k) cos t) / sin t = (sigma23)no-slip
    for v in (HalfToroidalVariator(), FullToroidalVariator()):
        k, t = v.aspect_ratio, v.half_cone_angle_rad
        for g in np.linspace(*v.tilt_range_rad, 7):
            s = v.no_slip_spin_ratios(g)
            expected = (math.cos(g) - (1 + k) * math.cos(t)) / math.sin(t)
            assert s["input"] == pytest.approx(expected, abs=1e-12)
            assert s["output"] == pytest.approx(expected, abs=1e-12)
    # planetary eqs 15-17 without creep
    v = PlanetaryVariator()
    r0, r2 = (r / v.ball_radius_m for r in v.disc_radii_m)
    t = math.pi / 4
    for g in np.linspace(*v.tilt_range_rad, 7):
        s = v.no_slip_spin_ratios(g)
        assert s["input"] == pytest.approx(r0 * math.tan(t + g) - math.sin(t), abs=1e-12)
        assert s["sun"] == pytest.approx(0.5 * math.tan(g), abs=1e-12)
        assert s["output"] == pytest.approx(r2 * math.tan(t - g) - math.sin(t), abs=1e-12)


def test_full_toroidal_spins_about_five_times_more():
    # Carbone Fig 5 and section 2.3: the FT spin ratio is about five times the HT one, worst at sr_ID = 1
    ht, ft = HalfToroidalVariator(), FullToroidalVariator()
    s_ht = ht.no_slip_spin_ratios(0.0)["input"]
    s_ft = ft.no_slip_spin_ratios(0.0)["input"]
    assert s_ft == pytest.approx(1.0)
    assert 4.0 < s_ft / s_ht < 6.0
    for v, s0 in ((ht, s_ht), (ft, s_ft)):
        assert all(v.no_slip_spin_ratios(g)["input"] <= s0 + 1e-12 for g in np.linspace(*v.tilt_range_rad, 21))


def test_no_tilt_nulls_every_planetary_spin():
    # planetary section 2.3: no tilt angle makes all three spin coefficients vanish
    v = PlanetaryVariator()
    for g in np.linspace(*v.tilt_range_rad, 201):
        assert max(abs(x) for x in v.no_slip_spin_ratios(g).values()) > 0.5


def test_normal_forces_balance_on_the_ball():
    # eq 20: the three normal forces of a ball sum to zero for any contact angles
    v = PlanetaryVariator(input_contact_angle_rad=0.6, output_contact_angle_rad=0.9)
    normals = _vector_kinematics(v, 0.1)[2]
    total = sum(c.load_share * normals[c.name] for c in v.contacts(0.1))
    assert np.allclose(total, 0.0, atol=1e-15)


def test_load_parameter_round_trip():
    v = HalfToroidalVariator()
    assert v.load_parameter(v.normal_force_from_load_parameter(24.0)) == pytest.approx(24.0)


@pytest.mark.parametrize("factory, kwargs, name", [
    (PlanetaryVariator, {"n_balls": 5}, "n_balls"),
    (PlanetaryVariator, {"aspect_ratio": -0.1}, "aspect_ratio"),
    (PlanetaryVariator, {"disc_profile_radius_m": 0.04}, "disc_profile_radius_m"),
    (HalfToroidalVariator, {"roller_curvature_radius_m": 0.05}, "roller_curvature_radius_m"),
    (HalfToroidalVariator, {"ratio_max": 5.0}, "ratio_max"),
    (FullToroidalVariator, {"cavities": 0}, "cavities"),
])
def test_bad_parameters(factory, kwargs, name):
    with pytest.raises(ValueError, match=name):
        factory(**kwargs)


def test_bad_ratio_tilt_and_name():
    v = HalfToroidalVariator()
    with pytest.raises(ValueError, match=r"ideal_ratio = 2\.5 is outside the allowed range \[0\.5, 2\]"):
        v.tilt_angle(2.5)
    with pytest.raises(ValueError, match="tilt_angle_rad"):
        v.contacts(1.0)
    with pytest.raises(ValueError, match="tilt_angle_rad"):
        v.contacts(float("nan"))
    with pytest.raises(ValueError, match="variator = 'cone'"):
        make_variator("cone")
    assert set(VARIATORS) == {"planetary", "half-toroidal", "full-toroidal"}
