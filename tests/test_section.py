"""Tests for ancf_fem.fe.section: moments, torsion and shear constants, quadrature rules, validation."""

import math

import numpy as np
import pytest

from ancf_fem.fe.section import Circle, GeneralSection, Rectangle

RATIOS = [1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 10.0]
BETA = [0.140577, 0.195761, 0.228682, 0.263317, 0.280813, 0.291317, 0.312325]
J_OVER_IP = [0.843462, 0.722809, 0.548836, 0.315980, 0.198221, 0.134454, 0.037108]

# Sizes away from 1 so moments of different orders differ in scale.
SECTIONS = {
    "rectangle": Rectangle(2.0, 0.5),
    "circle": Circle(0.3),
    "general_aligned": GeneralSection(area=1.0, Iy=0.05, Iz=0.2),
    "general_rotated": GeneralSection(area=0.7, Iy=0.04, Iz=0.09, Iyz=0.03),
    "general_equal_principal": GeneralSection(area=1.2, Iy=0.1, Iz=0.1, Iyz=-0.04),
}


def assert_rule_exact(section, degree):
    y, z, w = section.rule(degree)
    assert y.ndim == z.ndim == w.ndim == 1 and y.shape == z.shape == w.shape
    pairs = [(m, k - m) for k in range(degree + 1) for m in range(k + 1)]
    exact = np.array([section.moment(m, n) for m, n in pairs])
    approx = np.array([np.sum(w * y**m * z**n) for m, n in pairs])
    scale = np.max(np.abs(exact))
    np.testing.assert_allclose(approx, exact, rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("ratio, beta", zip(RATIOS, BETA))
def test_rectangle_torsion_beta_matches_table(ratio, beta):
    h = 0.02
    # The table is rounded to 6 decimals, which at b/h = 1.5 is already 1.5e-6 relative,
    # so check that J rounds to the table value (and match the plain series at 1e-12 below).
    for sec in (Rectangle(ratio * h, h), Rectangle(h, ratio * h)):  # b is the larger side either way
        assert sec.torsion_constant / (ratio * h * h**3) == pytest.approx(beta, rel=2e-6, abs=5e-7)
        assert round(sec.torsion_constant / (ratio * h * h**3), 6) == beta


@pytest.mark.parametrize("ratio", RATIOS)
def test_rectangle_torsion_matches_directly_summed_st_venant_series(ratio):
    n = np.arange(1, 40001, 2, dtype=float)
    series = math.fsum(np.tanh(n * np.pi * ratio / 2) / n**5)
    beta = (1 - 192 / np.pi**5 / ratio * series) / 3
    assert Rectangle(1.0, ratio).torsion_constant / ratio == pytest.approx(beta, rel=1e-14)


@pytest.mark.parametrize("ratio, expected", zip(RATIOS, J_OVER_IP))
def test_rectangle_torsion_over_polar_matches_table(ratio, expected):
    sec = Rectangle(ratio, 1.0)
    assert round(sec.torsion_constant / sec.Ip, 6) == expected


def test_rectangle_torsion_series_tends_to_thin_strip_limit():
    # For b >> h, J -> b h^3 / 3 (1 - 0.630 h/b); check against the series' leading terms.
    b, h = 1000.0, 1.0
    expected = b * h**3 / 3 * (1 - 192 / np.pi**5 * (h / b) * (31 / 32) * 1.0369277551433699)
    assert Rectangle(b, h).torsion_constant == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("nu, k", [(0.0, 0.833333), (0.3, 0.849673), (0.33, 0.850928)])
def test_rectangle_cowper_shear_factor(nu, k):
    assert Rectangle(0.1, 0.3).shear_factor(nu) == pytest.approx(k, abs=5e-7)


def test_circle_cowper_shear_factor():
    assert Circle(1.0).shear_factor(0.3) == pytest.approx(6 * 1.3 / (7 + 1.8), rel=1e-15)
    assert Circle(1.0).shear_factor(0.0) == pytest.approx(6 / 7, rel=1e-15)


def test_shear_factor_rejects_unphysical_poisson_ratio():
    with pytest.raises(ValueError, match="nu"):
        Rectangle(1.0, 1.0).shear_factor(0.6)


def test_rectangle_moments_match_closed_forms():
    b, h = 0.3, 0.7
    sec = Rectangle(b, h)
    assert sec.area == pytest.approx(b * h, rel=1e-15)
    assert sec.moment(0, 0) == pytest.approx(b * h, rel=1e-15)
    assert sec.Iy == pytest.approx(b * h**3 / 12, rel=1e-15)
    assert sec.moment(0, 2) == pytest.approx(b * h**3 / 12, rel=1e-15)
    assert sec.Iz == pytest.approx(h * b**3 / 12, rel=1e-15)
    assert sec.moment(2, 0) == pytest.approx(h * b**3 / 12, rel=1e-15)
    assert sec.moment(4, 0) == pytest.approx(h * b**5 / 80, rel=1e-15)
    assert sec.Iyz == 0.0 and sec.moment(1, 1) == 0.0 and sec.moment(3, 2) == 0.0
    assert sec.Ip == pytest.approx(b * h * (b**2 + h**2) / 12, rel=1e-15)


def test_circle_moments_match_closed_forms():
    d = 0.4
    R = d / 2
    sec = Circle(d)
    assert sec.area == pytest.approx(np.pi * R**2, rel=1e-15)
    assert sec.moment(0, 0) == pytest.approx(np.pi * R**2, rel=1e-14)
    assert sec.Iy == sec.Iz == pytest.approx(np.pi * d**4 / 64, rel=1e-15)
    assert sec.moment(2, 0) == pytest.approx(np.pi * d**4 / 64, rel=1e-14)
    assert sec.moment(0, 2) == pytest.approx(np.pi * d**4 / 64, rel=1e-14)
    assert sec.moment(4, 0) == pytest.approx(np.pi * R**6 / 8, rel=1e-14)
    assert sec.moment(2, 2) == pytest.approx(np.pi * R**6 / 24, rel=1e-14)
    assert sec.moment(1, 0) == sec.moment(3, 4) == 0.0


def test_circle_torsion_equals_polar_moment():
    d = 0.05
    sec = Circle(d)
    assert sec.torsion_constant == pytest.approx(np.pi * d**4 / 32, rel=1e-15)
    assert sec.torsion_constant == pytest.approx(sec.Ip, rel=1e-15)


def test_rectangle_rule_integrates_degree_4_exactly():
    y, z, w = Rectangle(2.0, 0.5).rule()
    assert len(w) == 9  # 3 x 3 Gauss points by default
    assert_rule_exact(Rectangle(2.0, 0.5), 4)


@pytest.mark.parametrize("name", list(SECTIONS))
@pytest.mark.parametrize("degree", range(9))
def test_rule_integrates_all_monomials_up_to_degree_exactly(name, degree):
    assert_rule_exact(SECTIONS[name], degree)


@pytest.mark.parametrize("name", list(SECTIONS))
def test_rule_weights_are_positive_and_sum_to_area(name):
    sec = SECTIONS[name]
    for degree in range(9):
        w = sec.rule(degree)[2]
        assert np.all(w > 0)
        assert w.sum() == pytest.approx(sec.area, rel=1e-13)


def test_rectangle_rule_point_count_follows_degree():
    for degree, k in [(0, 1), (1, 1), (2, 2), (3, 2), (4, 3), (5, 3), (8, 5)]:
        assert len(Rectangle(1.0, 1.0).rule(degree)[2]) == k * k


def test_circle_rule_lies_inside_the_disk():
    y, z, _ = Circle(2.0).rule(8)
    assert np.all(y**2 + z**2 < 1.0)


def test_general_section_from_rectangle_reproduces_rectangle_rule_moments():
    rect = Rectangle(0.12, 0.4)
    gen = GeneralSection(rect.area, rect.Iy, rect.Iz, J=rect.torsion_constant)
    assert gen.equivalent_rectangle.width == pytest.approx(rect.width, rel=1e-14)
    assert gen.equivalent_rectangle.height == pytest.approx(rect.height, rel=1e-14)
    yr, zr, wr = rect.rule(4)
    yg, zg, wg = gen.rule(4)
    for k in range(5):
        for m in range(k + 1):
            n = k - m
            a = np.sum(wg * yg**m * zg**n)
            b = np.sum(wr * yr**m * zr**n)
            assert a == pytest.approx(b, rel=1e-12, abs=1e-12 * rect.area * rect.width**4)
            assert gen.moment(m, n) == pytest.approx(rect.moment(m, n), rel=1e-12, abs=1e-30)


def test_general_section_keeps_given_second_moments_with_product_term():
    gen = GeneralSection(area=0.7, Iy=0.04, Iz=0.09, Iyz=0.03)
    y, z, w = gen.rule()
    assert np.sum(w * z**2) == pytest.approx(0.04, rel=1e-13)
    assert np.sum(w * y**2) == pytest.approx(0.09, rel=1e-13)
    assert np.sum(w * y * z) == pytest.approx(0.03, rel=1e-13)
    assert np.sum(w * y) == pytest.approx(0.0, abs=1e-15)
    assert gen.Ip == pytest.approx(0.13, rel=1e-15)


def test_general_section_defaults_and_shear_options():
    gen = GeneralSection(area=1.0, Iy=2.0, Iz=3.0)
    assert gen.torsion_constant == gen.J == 5.0
    assert gen.shear_factor(0.3) == pytest.approx(5 / 6)
    assert GeneralSection(1.0, 2.0, 3.0, shear_factor=0.9).shear_factor(0.3) == 0.9
    cowper = Rectangle(1.0, 1.0).shear_factor
    assert GeneralSection(1.0, 2.0, 3.0, shear_factor=cowper).shear_factor(0.3) == pytest.approx(0.849673, abs=5e-7)


def _bad_values():
    return [math.nan, math.inf, -math.inf, 0.0, -0.1]


@pytest.mark.parametrize("bad", _bad_values())
@pytest.mark.parametrize(
    "field, build",
    [
        ("width", lambda v: Rectangle(v, 1.0)),
        ("height", lambda v: Rectangle(1.0, v)),
        ("diameter", lambda v: Circle(v)),
        ("area", lambda v: GeneralSection(v, 1.0, 1.0)),
        ("Iy", lambda v: GeneralSection(1.0, v, 1.0)),
        ("Iz", lambda v: GeneralSection(1.0, 1.0, v)),
        ("J", lambda v: GeneralSection(1.0, 1.0, 1.0, J=v)),
        ("shear_factor", lambda v: GeneralSection(1.0, 1.0, 1.0, shear_factor=v)),
    ],
)
def test_constructors_reject_non_finite_or_non_positive_sizes(field, build, bad):
    with pytest.raises(ValueError) as err:
        build(bad)
    msg = str(err.value)
    assert field in msg and repr(bad) in msg
    assert "must be a finite positive number" in msg


def test_validation_message_has_the_documented_form():
    with pytest.raises(ValueError, match=r"^width must be a finite positive number, got -0\.1$"):
        Rectangle(-0.1, 1.0)


def test_general_section_rejects_indefinite_second_moments():
    for Iyz in (1.0, -1.5, math.nan, math.inf):
        with pytest.raises(ValueError, match="Iyz") as err:
            GeneralSection(1.0, 1.0, 1.0, Iyz=Iyz)
        assert repr(Iyz) in str(err.value)


def test_sections_are_immutable_and_store_floats():
    sec = Rectangle(1, 2)
    assert isinstance(sec.width, float)
    with pytest.raises(AttributeError):
        sec.width = 3.0
    with pytest.raises(AttributeError):
        GeneralSection(1.0, 1.0, 1.0).area = 2.0


def _signed_area(pts):
    y, z = pts[:, 0], pts[:, 1]
    return 0.5 * np.sum(y * np.roll(z, -1) - np.roll(y, -1) * z)


@pytest.mark.parametrize("name", list(SECTIONS))
def test_outline_is_counter_clockwise_and_encloses_the_area(name):
    sec = SECTIONS[name]
    pts = sec.outline(64)
    assert pts.ndim == 2 and pts.shape[1] == 2
    if name == "circle":
        assert len(pts) == 64
        assert _signed_area(pts) == pytest.approx(sec.area, rel=2e-3)  # inscribed polygon
    elif name == "rectangle":
        assert _signed_area(pts) == pytest.approx(sec.area, rel=1e-12)
    else:
        assert _signed_area(pts) == pytest.approx(sec.equivalent_rectangle.area, rel=1e-12)


def test_rectangle_outline_contains_corners_and_requested_count():
    sec = Rectangle(2.0, 1.0)
    corners = np.array([[-1.0, -0.5], [1.0, -0.5], [1.0, 0.5], [-1.0, 0.5]])
    np.testing.assert_allclose(sec.outline(4), corners)
    for n in (4, 5, 7, 32):
        pts = sec.outline(n)
        assert len(pts) == n
        for c in corners:
            assert np.any(np.all(np.isclose(pts, c), axis=1))
        on_edge = np.isclose(np.abs(pts[:, 0]), 1.0) | np.isclose(np.abs(pts[:, 1]), 0.5)
        assert np.all(on_edge)


def test_repr_is_readable():
    assert repr(Rectangle(0.1, 0.2)) == "Rectangle(width=0.1, height=0.2)"
    assert repr(Circle(0.05)) == "Circle(diameter=0.05)"
    text = repr(GeneralSection(1.0, 2.0, 3.0, name="I-beam"))
    assert text.startswith("GeneralSection(name='I-beam'") and "Iy=2" in text and "J=5" in text
