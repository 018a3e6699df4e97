"""The paper's structural elastic model (eq. 27) in large deformation: element tests, the elastica,
the roll-up and St. Venant torsion, and the continuum model on the same cases for comparison."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import ancf_fem as af

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SLENDER = af.Rectangle(width=0.01, height=0.01)      # L/h = 100 for L = 1
EI = MAT.E * SLENDER.Iy
# REFERENCE.md section 2: alpha = P L^2 / EI -> (u/L, w/L)
ELASTICA = {1: (0.05643324, 0.3017208), 2: (0.1606417, 0.4934575), 5: (0.3876284, 0.7137915),
            10: (0.5549956, 0.8106090)}


def _beams():
    sec = af.Rectangle(width=0.02, height=0.01)
    return [af.Beam.straight((0, 0, 0), (1.0, 0.3, -0.2), 3, sec, MAT, nodes=[0, 0.2, 0.7, 1.0], name="s"),
            af.Beam.arc((0, 0, 0), 1.0, 0.2, 1.2, 3, sec, MAT, normal=(0, 1, 1), name="a"),
            af.Beam.helix((0, 0, 0), 0.5, 0.3, 0.6, 3, sec, MAT, name="h")]


@pytest.mark.parametrize("beam", _beams(), ids=lambda b: b.meta["kind"])
def test_structural_rigid_motion_has_zero_energy_and_force(beam, rigid_motion):
    model = af.Model([beam], elastic="structural")
    q0 = model.reference_state()
    rng = np.random.default_rng(3)
    Qdef = np.abs(model.elastic_force(q0 + 1e-2 * rng.standard_normal(model.n))).max()
    for R in Rotation.random(3, random_state=4).as_matrix():
        q = rigid_motion(q0, R, rng.standard_normal(3), 4)
        assert abs(model.strain_energy(q)) < 1e-12 * model.strain_energy(q0 + 1e-2 * rng.standard_normal(model.n))
        assert np.abs(model.elastic_force(q)).max() < 1e-9 * Qdef


@pytest.mark.parametrize("beam", _beams(), ids=lambda b: b.meta["kind"])
def test_structural_tangent_matches_finite_differences(beam, tangent_error):
    model = af.Model([beam], elastic="structural")
    rng = np.random.default_rng(5)
    q = model.reference_state() + 2e-2 * rng.standard_normal(model.n)
    K, error = tangent_error(model, q, rng.choice(model.n, 8, replace=False))
    assert np.abs(K - K.T).max() <= 1e-12 * np.abs(K).max()
    assert error <= 1e-6


@pytest.mark.parametrize("angle", [0.0, 2.5])
@pytest.mark.parametrize("kind", ["straight", "arc"])
def test_structural_element_has_exactly_six_zero_eigenvalues(kind, angle, rigid_motion):
    sec = af.Rectangle(width=0.02, height=0.01)
    beam = (af.Beam.straight((0, 0, 0), (0.3, 0.1, 0.0), 1, sec, MAT) if kind == "straight"
            else af.Beam.arc((0, 0, 0), 0.5, 0.0, 0.6, 1, sec, MAT))
    model = af.Model([beam], elastic="structural")
    R = Rotation.from_rotvec(angle * np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])).as_matrix()
    q = rigid_motion(model.reference_state(), R, np.array([1.0, 2.0, 3.0]), 4)
    ev = np.sort(np.abs(np.linalg.eigvalsh(model.tangent_stiffness(q).toarray())))
    assert np.all(ev[:6] < 1e-10 * ev[-1])
    assert ev[6] > 1e-7 * ev[-1]


def _cantilever(elastic, elements, section=SLENDER):
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), elements, section, MAT, name="arm")
    model = af.Model([beam], elastic=elastic)
    model.clamp(beam, "start")
    return beam, model


@pytest.mark.parametrize("alpha", sorted(ELASTICA))
@pytest.mark.parametrize("elastic, elements", [("structural", 16), ("continuum", 64)])
def test_elastica_tip_within_a_tenth_of_a_percent(elastic, elements, alpha):
    beam, model = _cantilever(elastic, elements)
    model.force(beam, "end", (0, 0, -alpha * EI))
    res = af.solve_static(model, load_steps=max(2, alpha))
    d = res.displacement(beam, "end")
    u, w = ELASTICA[alpha]
    assert abs(-d[0] - u) / u < 1e-3
    assert abs(-d[2] - w) / w < 1e-3


def test_continuum_model_converges_slowly_in_bending():
    # the known weakness that the structural model removes: 16 continuum elements miss by ~1 %
    beam, model = _cantilever("continuum", 16)
    model.force(beam, "end", (0, 0, -1.0 * EI))
    w = -af.solve_static(model, load_steps=2).displacement(beam, "end")[2]
    assert 3e-3 < (ELASTICA[1][1] - w) / ELASTICA[1][1] < 2e-2


def test_roll_up_closes_into_a_full_circle():
    beam, model = _cantilever("structural", 32)
    model.moment(beam, "end", (0, -2 * np.pi * EI, 0))       # dead moment about -y: planar bending in x-z
    res = af.solve_static(model, load_steps=8)
    assert np.linalg.norm(res.position(beam, "end")) < 1e-3
    assert len(res.history) <= 16


@pytest.mark.parametrize("k", [0.5, 1.0, 1.5])
def test_roll_up_intermediate_moments_give_circular_arcs(k):
    beam, model = _cantilever("structural", 32)
    model.moment(beam, "end", (0, -k * np.pi * EI, 0))
    p = af.solve_static(model, load_steps=int(np.ceil(4 * k))).position(beam, "end")
    exact = np.array([np.sin(k * np.pi), 0.0, 1 - np.cos(k * np.pi)]) / (k * np.pi)
    assert np.linalg.norm(p - exact) < 1e-3


def _tip_twist(elastic, section, T=10.0):
    beam, model = _cantilever(elastic, 8, section)
    model.moment(beam, "end", (T, 0, 0))
    q = af.solve_static(model, load_steps=1).state
    ry = q[model.dofs(beam, "end")["r_y"]]
    return np.arctan2(ry[2], ry[1])


def test_structural_torsion_of_flat_section_matches_st_venant():
    flat = af.Rectangle(width=0.04, height=0.01)               # 4:1, J / Ip = 0.198
    exact = 10.0 / (MAT.G * flat.torsion_constant)
    assert abs(_tip_twist("structural", flat) / exact - 1) < 1e-2


def test_continuum_torsion_of_flat_section_is_G_J_and_k_G_Ip_with_the_bare_section_field():
    # the default continuum model twists with St. Venant's G J (forms.continuum, eq. T1); the bare linear section
    # field (torsion="section-field", Chrono's 3243 physics) has no warping and twists as k_s G I_p, ~4.3x too stiff
    flat = af.Rectangle(width=0.04, height=0.01)
    assert abs(_tip_twist("continuum", flat) * MAT.G * flat.torsion_constant / 10.0 - 1) < 1e-2
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 8, flat, MAT, name="arm")
    model = af.Model([beam], torsion="section-field")
    model.clamp(beam, "start")
    model.moment(beam, "end", (10.0, 0, 0))
    ry = af.solve_static(model, load_steps=1).state[model.dofs(beam, "end")["r_y"]]
    phi = np.arctan2(ry[2], ry[1])
    assert abs(phi * flat.shear_factor(MAT.nu) * MAT.G * flat.Ip / 10.0 - 1) < 1e-2
    assert phi * MAT.G * flat.torsion_constant / 10.0 < 0.25


def test_structural_clamp_leaves_root_shear_and_euler_bernoulli_variant_holds_the_slope():
    # Timoshenko: the clamp holds r, r_y, r_z; r_x tilts by the root shear angle Q / (k G A)
    P = 0.5 * EI
    kGA = SLENDER.shear_factor(MAT.nu) * MAT.G * SLENDER.area
    beam, model = _cantilever("structural", 4)
    model.force(beam, "end", (0, 0, -P))
    q = af.solve_static(model, load_steps=2).state
    r_x = q[model.dofs(beam, "start")["r_x"]]
    assert abs(r_x[1]) < 1e-12 and abs(-r_x[2] / r_x[0] / (P / kGA) - 1) < 2e-2   # measured 1e-2 (large rotation)
    # Euler-Bernoulli variant: the direction of r_x is held at the clamp
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 4, SLENDER, MAT, name="arm")
    model = af.Model([beam], elastic="structural", structural_terms=af.StructuralTerms(shear=False))
    model.clamp(beam, "start")
    model.force(beam, "end", (0, 0, -P))
    r_x = af.solve_static(model, load_steps=2).state[model.dofs(beam, "start")["r_x"]]
    assert abs(r_x[1]) < 1e-12 and abs(r_x[2]) < 1e-12


@pytest.mark.parametrize("shear", [True, False])
def test_stocky_cantilever_has_timoshenko_deflection_and_euler_bernoulli_without_shear(shear):
    # L/h = 10: the shear term PL/(k G A) is 0.77 % of PL^3/3EI; 16 elements, small load
    stocky = af.Rectangle(width=0.1, height=0.1)
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 16, stocky, MAT, name="arm")
    model = af.Model([beam], elastic="structural", structural_terms=af.StructuralTerms(shear=shear))
    model.clamp(beam, "start")
    P = 1e-4 * MAT.E * stocky.Iy
    model.force(beam, "end", (0, 0, -P))
    w = -af.solve_linear(model).displacement(beam, "end")[2]
    bending = P / (3 * MAT.E * stocky.Iy)
    shear_part = P / (stocky.shear_factor(MAT.nu) * MAT.G * stocky.area)
    assert shear_part / bending > 7e-3
    assert abs(w / (bending + (shear_part if shear else 0.0)) - 1) < 1e-6     # measured < 1e-10 both
