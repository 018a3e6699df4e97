"""Tests of the cable member of the element family (nodal r, r_x; Gerstmayr & Shabana 2006): the element, its
energy (rigid motion, zero eigenvalues, tangent, forms = kernel), mass, loads and supports, and the closed forms of
REFERENCE.md (small load, elastica, roll-up, Euler-Bernoulli frequencies, Euler buckling)."""
import numpy as np
import pytest
import skfem
from scipy.spatial.transform import Rotation

import ancf_fem as af
from ancf_fem.fe.element import CABLE, CUBIC, QUINTIC, ElementCable, family
from forms.cable import cable_forms, hermite_mass, point_moment

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(width=0.01, height=0.01)          # isotropic: I_y = I_z
EI = MAT.E * SEC.Iy
EA = MAT.E * SEC.area


def _cable(elements=2, start=(0, 0, 0), end=(1, 0, 0), **kw):
    return af.Beam.straight(start, end, elements, SEC, MAT, name="cable", element="cable", **kw)


def _clamped(elements):
    b = _cable(elements)
    m = af.Model(b)
    m.clamp(b, "start")
    return b, m


# ---- the element --------------------------------------------------------------------------------------------------
def test_family_member_sizes_selection_and_defaults():
    assert (CABLE.ns, CABLE.per_node, CABLE.element_dofs, CABLE.nodal_vectors) == (4, 6, 12, ("r", "r_x"))
    assert not CABLE.has_section and CUBIC.has_section and QUINTIC.has_section
    assert ElementCable.nodal_dofs == 6 and ElementCable.doflocs.shape == (12, 1)
    assert family("cable") is CABLE and family(3) is CUBIC and family(5) is QUINTIC
    b = _cable(3)
    assert (b.element, b.order, b.ndofs, b.family) == ("cable", 3, 24, CABLE)
    # the paper's element stays the default; order 3/5 keep working
    assert af.Beam.straight((0, 0, 0), (1, 0, 0), 2, SEC, MAT).element == "cubic"
    assert af.Beam.straight((0, 0, 0), (1, 0, 0), 2, SEC, MAT, order=5).element == "quintic"
    with pytest.raises(ValueError, match="element"):
        af.Beam.straight((0, 0, 0), (1, 0, 0), 2, SEC, MAT, element="wire")
    with pytest.raises(ValueError, match="contradicts"):
        af.Beam.straight((0, 0, 0), (1, 0, 0), 2, SEC, MAT, order=5, element="cable")


def test_cable_refuses_anisotropic_sections_curved_references_and_section_loads():
    with pytest.raises(ValueError, match="isotropic"):
        af.Beam.straight((0, 0, 0), (1, 0, 0), 2, af.Rectangle(width=0.02, height=0.01), MAT, element="cable")
    with pytest.raises(ValueError, match="straight"):
        af.Beam.arc((0, 0, 0), 1.0, 0.0, 1.0, 2, SEC, MAT, order="cable")
    b = _cable(2)
    m = af.Model(b)
    with pytest.raises(ValueError, match="centre line"):
        m.force(b, "end", (0, 0, 1.0), y=0.001)
    with pytest.raises(ValueError, match="vector"):
        m.prescribe(b, "end", "r_y", (0, 1, 0))


def test_field_reproduces_a_cubic_centre_line_exactly():
    rng = np.random.default_rng(3)
    c = rng.standard_normal((4, 3))
    poly = lambda s, d: np.polynomial.polynomial.polyval(s, np.polynomial.polynomial.polyder(c, d)).T
    b = _cable(3, nodes=[0, 0.2, 0.7, 1])
    q = np.stack([poly(b.s_nodes, 0), poly(b.s_nodes, 1)], axis=1).reshape(-1)
    x = np.linspace(0, 1, 13)
    for d in range(3):
        np.testing.assert_allclose(b.field(q, x, d)["r"], poly(x, d), atol=1e-12)


# ---- energy -----------------------------------------------------------------------------------------------------
def test_rigid_motion_gives_zero_strain_energy_and_zero_elastic_force(rigid_motion):
    b = _cable(3, start=(0.2, -0.1, 0.3), end=(1.1, 0.4, -0.2))
    model = af.Model(b)
    q0 = model.reference_state()
    scale = abs(model.tangent_stiffness(q0)).max()
    R = Rotation.from_rotvec([0.9, -1.7, 2.6]).as_matrix()          # 3.2 rad: a large rotation
    U, F, _ = model.internal(rigid_motion(q0, R, np.array([3.0, -2.0, 5.0]), 2), 1)
    assert abs(U) <= 1e-20 * EA
    assert np.abs(F).max() <= 1e-13 * scale


def test_free_cable_element_has_exactly_five_zero_eigenvalues():
    """A free straight cable has 5 rigid motions, not 6: a rotation about its own axis leaves r and r_x (both on
    the axis) unchanged, so it is no motion of the coordinates at all. The other 3 translations + 2 rotations give
    zero eigenvalues; everything else (1 axial + 2 x 2 bending + ... = 7 of 12) is stiff."""
    b = _cable(1, start=(0.2, -0.1, 0.3), end=(1.1, 0.4, -0.2))
    model = af.Model(b)
    ev = np.linalg.eigvalsh(model.tangent_stiffness(model.reference_state()).toarray())
    small = np.sort(np.abs(ev)) / np.abs(ev).max()
    assert np.all(small[:5] < 1e-12)
    assert small[5] > 1e-8
    # and the model says so: five free rigid modes, none about the axis
    assert len(model.free_rigid_modes()) == 5


def test_tangent_equals_central_differences_of_the_residual_and_the_residual_those_of_the_energy():
    b = _cable(3, start=(0, 0, 0), end=(1.0, 0.3, 0.2), nodes=[0, 0.2, 0.7, 1])
    model = af.Model(b)
    q = model.reference_state() + 0.05 * np.random.default_rng(5).standard_normal(model.n)
    U, R, K = model.internal(q, 2)
    K = K.toarray()
    assert np.abs(K - K.T).max() <= 1e-14 * np.abs(K).max()
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(3):
        v = rng.standard_normal(q.size)
        fd = (model.internal(q + h * v, 1)[1] - model.internal(q - h * v, 1)[1]) / (2 * h)
        assert np.abs(fd - K @ v).max() <= 1e-7 * np.abs(K @ v).max()
        dU = (model.strain_energy(q + h * v) - model.strain_energy(q - h * v)) / (2 * h)
        assert dU == pytest.approx(R @ v, rel=1e-7)


def test_scikit_fem_forms_equal_the_kernel():
    """forms.cable (strain-measure derivatives, scikit-fem assembly) and ancf_fem.energy.cable (invariants, shared
    Hermite rows, matrix products) are two derivations of the same energy."""
    b = _cable(3, start=(0, 0, 0), end=(1.0, 0.3, 0.2), nodes=[0, 0.3, 0.6, 1])
    model = af.Model(b)
    q = model.reference_state() + 0.05 * np.random.default_rng(11).standard_normal(model.n)
    U, R, K = model.internal(q, 2)
    basis = model.discretization(b).basis
    energy, residual, stiffness = cable_forms(EA, EI)
    qi = basis.interpolate(q)
    assert skfem.asm(energy, basis, q=qi) == pytest.approx(U, rel=1e-13)
    assert np.abs(skfem.asm(residual, basis, q=qi) - R).max() <= 1e-13 * np.abs(R).max()
    assert np.abs(skfem.asm(stiffness, basis, q=qi).toarray() - K.toarray()).max() <= 1e-13 * abs(K).max()


def test_stress_matrix_of_an_axial_prestrain_is_the_column_geometric_stiffness():
    """A uniform stretch u = e x (r_x += e) carries N = EA; its initial-stress matrix is N int S'^T (I - t t^T) S' dx
    (the string stiffness), which the kernel's G(D B u) must reproduce."""
    b = _cable(2)
    model = af.Model(b)
    q0 = model.reference_state()
    u = np.zeros_like(q0)
    u.reshape(-1, 2, 3)[:, 0, 0] = b.s_nodes
    u.reshape(-1, 2, 3)[:, 1, 0] = 1.0
    KG = model.stress_stiffness(q0, u).toarray()
    # expected: EA times the geometric matrix of the transverse components
    l = b.s_nodes[1] - b.s_nodes[0]
    k1 = 1.0 / (30 * l) * np.array([[36, 3 * l, -36, 3 * l], [3 * l, 4 * l**2, -3 * l, -l**2],
                                    [-36, -3 * l, 36, -3 * l], [3 * l, -l**2, -3 * l, 4 * l**2]])
    Kg = np.zeros((b.nodes * 2, b.nodes * 2))
    for e in range(b.elements):
        Kg[2 * e:2 * e + 4, 2 * e:2 * e + 4] += k1
    expected = EA * np.kron(Kg, np.diag([0.0, 1.0, 1.0]))
    assert np.abs(KG - expected).max() <= 1e-12 * np.abs(expected).max()


# ---- mass and loads --------------------------------------------------------------------------------------------
def test_constant_mass_matrix_is_the_hermite_closed_form():
    b = _cable(3, nodes=[0, 0.15, 0.7, 1])
    model = af.Model(b)
    M = model.mass_matrix().toarray()
    rhoA = MAT.rho * SEC.area
    Mhat = np.zeros((2 * b.nodes, 2 * b.nodes))
    for e, l in enumerate(np.diff(b.s_nodes)):
        Mhat[2 * e:2 * e + 4, 2 * e:2 * e + 4] += rhoA * hermite_mass(l)
    np.testing.assert_allclose(M, np.kron(Mhat, np.eye(3)), rtol=0, atol=1e-13 * M.max())
    # the closed form equals scikit-fem's assembly of the mass form with the model's Gauss rule
    from forms.cable import mass as mass_form
    Mf = skfem.asm(mass_form(rhoA), model.discretization(b).basis).toarray()
    np.testing.assert_allclose(Mf, M, rtol=0, atol=1e-14 * M.max())
    v = np.zeros((b.nodes, 2, 3))
    v[:, 0, 2] = 1.0                                            # rigid translation
    assert v.reshape(-1) @ M @ v.reshape(-1) == pytest.approx(rhoA * 1.0, rel=1e-14)
    np.linalg.cholesky(M)
    # no rotary inertia: the rotary switch changes nothing
    assert abs(model.mass_matrix(rotary=False) - model.mass_matrix()).max() == 0.0


def test_gravity_line_load_and_force_resultants():
    b = _cable(4)
    model = af.Model(b)
    model.gravity((0, 0, -9.81))
    model.line_load(b, (0.0, 2.0, 0.0))
    model.force(b, 0.3, (1.0, 0.0, 0.0))
    f = model.dead_load().reshape(-1, 2, 3)[:, 0].sum(axis=0)       # position rows: the resultant
    np.testing.assert_allclose(f, [1.0, 2.0, -9.81 * MAT.rho * SEC.area], rtol=1e-13)


def test_moment_generalized_force_is_the_work_of_the_tangent_spin_and_its_jacobian_is_exact():
    rng = np.random.default_rng(4)
    qe = rng.standard_normal((4, 3))
    dN = rng.standard_normal(4)
    Mv = np.array([0.3, -1.2, 0.8])
    Q, dQ = point_moment(Mv, dN, qe)
    a = dN @ qe
    da = rng.standard_normal(3)
    # virtual work M . (a x da) / |a|^2 for a variation of r_x alone
    assert np.sum(Q * np.outer(dN, da)) / (dN @ dN) == pytest.approx(Mv @ np.cross(a, da) / (a @ a), rel=1e-13)
    v = rng.standard_normal(12)
    h = 1e-6
    fd = (point_moment(Mv, dN, qe + h * v.reshape(4, 3))[0] - point_moment(Mv, dN, qe - h * v.reshape(4, 3))[0]) / (2 * h)
    assert np.abs(fd.reshape(-1) - dQ @ v).max() <= 1e-8 * np.abs(dQ @ v).max()


# ---- statics: closed forms (REFERENCE.md) ----------------------------------------------------------------------
def test_small_load_cantilever_is_exact_at_two_elements():
    """Cubic Hermite interpolates the Euler-Bernoulli cantilever's cubic (tip force) and quadratic (tip moment)
    deflection exactly; what is left is the nonlinearity, of order (PL^2/EI)^2 = 1e-10."""
    b, model = _clamped(2)
    P = 1e-5 * EI
    model.force(b, "end", (0, 0, -P))
    res = af.solve_static(model, load_steps=1)
    assert -res.position(b, "end")[2] == pytest.approx(P / (3 * EI), rel=1e-9)
    b, model = _clamped(2)
    M = 1e-5 * EI
    model.moment(b, "end", (0, -M, 0))
    res = af.solve_static(model, load_steps=1)
    assert res.position(b, "end")[2] == pytest.approx(M / (2 * EI), rel=1e-9)


def test_elastica_PL2_over_EI_3_within_1e_3_at_8_elements():
    b, model = _clamped(8)
    model.force(b, "end", (0, 0, -3.0 * EI))
    tip = af.solve_static(model, load_steps=1).position(b, "end")
    u, w = 0.2544202, 0.6032534                                 # REFERENCE.md section 2, alpha = 3
    err = max(abs(tip[0] - (1 - u)), abs(-tip[2] - w))
    assert err < 1e-3                                           # measured 3.6e-4 (P/EA = 2.5e-5)
    assert err > 1e-5                                           # a discretization error, not an exact solution


def test_roll_up_k2_closes_the_circle_to_1e_3_L_at_16_elements():
    b, model = _clamped(16)
    model.moment(b, "end", (0, 0, 2 * np.pi * EI))
    res = af.solve_static(model, load_steps=1)
    assert np.linalg.norm(res.position(b, "end")) < 1e-3       # measured 9.8e-5 (Exudyn's cable: 1.0e-4)
    # every node on the circle of radius L / 2 pi about (0, L / 2 pi)
    r = res.state.reshape(-1, 2, 3)[:, 0]
    np.testing.assert_allclose(np.linalg.norm(r - [0, 1 / (2 * np.pi), 0], axis=1), 1 / (2 * np.pi), atol=1e-4)


def test_section_forces_of_a_small_end_moment_are_constant_and_the_frame_follows_the_tangent():
    b, model = _clamped(4)
    M = 1e-6 * EI
    model.moment(b, "end", (0, 0, M))
    res = af.solve_static(model, load_steps=1)
    d = model.discretization(b)
    F, A = model.evaluator(d.beam).section_forces(res.state[d.element_dofs], np.array([0.0, 0.3, 1.0]))
    assert F.shape == (4, 3, 6) and A.shape == (4, 3, 3, 3)
    np.testing.assert_allclose(F[..., 5], M, rtol=1e-6)      # constant curvature: M3 = M about b = z
    assert np.abs(F[..., [1, 2, 3]]).max() == 0.0              # no shear, no torsion in the cable
    assert np.abs(F[..., 4]).max() <= 1e-9 * M
    np.testing.assert_allclose(np.einsum("emji,emjk->emik", A, A), np.broadcast_to(np.eye(3), A.shape), atol=1e-12)
    rx = b.field(res.state, [0.3 * 0.25], 1)["r"][0]
    np.testing.assert_allclose(A[0, 1, :, 0], rx / np.linalg.norm(rx), atol=1e-12)


def test_supports_clamp_pin_and_fix_all():
    b = _cable(2)
    model = af.Model(b)
    model.pin(b, "start")
    assert len(model.free_rigid_modes()) == 2                  # two rotations about the pin (not about the axis)
    model.clamp(b, "start")
    assert model.free_rigid_modes() == []
    # the clamp holds r_x's direction, not its length: the root strains axially
    b, model = _clamped(1)
    model.force(b, "end", (1e-4 * EA, 0, 0))
    res = af.solve_static(model, load_steps=1)
    assert res.position(b, "end")[0] - 1.0 == pytest.approx(1e-4, rel=1e-6)


# ---- modes, buckling, dynamics ---------------------------------------------------------------------------------
def test_cantilever_frequencies_match_euler_bernoulli_at_16_elements():
    b, model = _clamped(16)
    modes = af.solve_modes(model, k=10)
    bl = np.array([1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349])   # REFERENCE.md
    exact = bl**2 * np.sqrt(EI / (MAT.rho * SEC.area))
    for kind in ("bending-y", "bending-z"):
        err = modes.omega[modes.select(kind)[:4]] / exact - 1.0
        assert np.all(np.abs(err) < [1e-6, 1e-5, 1e-4, 3e-4])   # measured 1.3e-7, 5.1e-6, 4.0e-5, 1.5e-4


def test_euler_buckling_of_a_cable_column():
    b, model = _clamped(8)
    model.force(b, "end", (-1.0, 0, 0))
    bk = af.solve_buckling(model, k=2)
    np.testing.assert_allclose(bk.load_factors, np.pi**2 * EI / 4, rtol=1e-5)   # both planes; measured 2.1e-6


@pytest.mark.parametrize("integrator", ["newmark", "generalized-alpha", "energy-momentum"])
def test_dynamics_vibrate_at_the_modal_frequency_and_conserve_momentum(integrator):
    b, model = _clamped(4)
    modes = af.solve_modes(model, k=1)
    omega, phi = modes.omega[0], modes.shapes[:, 0]
    q0 = model.reference_state() - 1e-5 * phi / np.abs(phi).max()     # released from the first mode shape
    period = 2 * np.pi / omega
    sim = af.solve_dynamic(model, t_end=1.3 * period, dt=period / 100, integrator=integrator, q0=q0, rho_inf=1.0)
    d = phi[-6:-3] / np.linalg.norm(phi[-6:-3])         # the tip's direction in the mode (y, z or between)
    z, t = (sim.position(b, "end") - [1.0, 0, 0]) @ d, sim.time
    i = np.flatnonzero((z[:-1] < 0) & (z[1:] >= 0))
    up = t[i] - z[i] * (t[i + 1] - t[i]) / (z[i + 1] - z[i])           # interpolated upward zero crossings
    assert up.size == 2 and abs(np.diff(up)[0] / period - 1) < 1e-3     # period error of dt = T/100: 3.3e-4
    assert np.ptp(sim.energy["total"]) < 1e-6 * sim.energy["total"].max()
    # a free cable translating at 1 m/s carries rho A L
    free = af.Model(_cable(2))
    q, v = af.rigid_state(free, velocity=(1.0, 0, 0))
    run = af.solve_dynamic(free, t_end=2e-4, dt=1e-4, q0=q, v0=v, integrator=integrator)
    np.testing.assert_allclose(run.momentum["linear"][-1], [MAT.rho * SEC.area, 0, 0], rtol=1e-12)


def test_output_tubes_carry_a_rotation_minimizing_display_frame():
    from ancf_fem.io import output
    b, model = _clamped(8)
    model.moment(b, "end", (0, 0, np.pi * EI))
    res = af.solve_static(model, load_steps=1)
    s = output.sample(model, res.state, b)
    frame = s.point_data["section_triad"]
    t = frame[..., 0]
    assert np.abs(np.einsum("mi,mi->m", t, s.r_y)).max() < 1e-12       # normal to the centre line
    # planar bending about z: the transported normal stays in the plane, b stays +z (no spurious twist)
    np.testing.assert_allclose(s.r_z, np.broadcast_to([0, 0, 1.0], s.r_z.shape), atol=1e-9)
    assert np.all(s.point_data["twist_rate"] == 0.0)


# ---- scenes: which element ran, and why ---------------------------------------------------------------------------
def _scene(element="auto", order=None, width=0.01, effects=None, moment=(0, 0, 1.0)):
    beam = {"kind": "straight", "name": "b", "start": [0, 0, 0], "end": [1, 0, 0], "elements": 2,
            "section": "s", "material": "steel", "element": element}
    if order:
        beam["order"] = order
    return {"materials": {"steel": {"E": 2.1e11, "nu": 0.3, "rho": 7850.0}},
            "sections": {"s": {"kind": "rectangle", "width": width, "height": 0.01}},
            "beams": [beam], "supports": [{"kind": "clamp", "beam": "b", "at": "start"}],
            "loads": [{"kind": "moment", "beam": "b", "at": "end", "vector": list(moment)}],
            "effects": effects or {"elastic": "structural", "shear": False, "torsion": False,
                                   "section_deformation": False},
            "analysis": {"kind": "static", "load_steps": 1}, "output": {"vtk": False, "png": False}}


@pytest.mark.parametrize("element, order, width, moment, label, why", [
    ("auto", None, 0.01, (0, 0, 1.0), "ANCF cable", "calls for neither shear"),
    ("cable", None, 0.01, (0, 0, 1.0), "ANCF cable", "element = 'cable'"),
    ("auto", None, 0.02, (0, 0, 1.0), "ANCF3243", "not isotropic"),
    ("auto", None, 0.01, (1.0, 0, 1.0), "ANCF3243", "along the beam axis"),
    ("auto", 5, 0.01, (0, 0, 1.0), "ANCF quintic", "quintic"),
    ("beam", 5, 0.01, (0, 0, 1.0), "ANCF quintic", "default"),
    ("beam", None, 0.01, (0, 0, 1.0), "ANCF3243", "default"),
])
def test_result_json_names_the_element_that_ran_and_why(tmp_path, element, order, width, moment, label, why):
    import json
    d = _scene(element, order, width, moment=moment)
    if not label.startswith("ANCF cable"):
        # the beam element needs its shear, torsion and section terms (switched off, its tangent is singular)
        d["effects"] = {"elastic": "continuum"}
        if element == "auto":
            why = "continuum energy has shear"
    d["output"]["directory"] = str(tmp_path)
    run = af.Scene.from_dict(d).run(quiet=True)
    data = json.loads((tmp_path / "result.json").read_text())
    assert data["element"].startswith(label) and data["elements"][0]["element"] == data["element"]
    assert why in data["elements"][0]["reason"]
    assert run.model.beams[0].family.label == data["element"]


def test_auto_gives_the_first_reason_that_keeps_the_beam():
    from ancf_fem.app.element_choice import choose
    for kw, why in ((dict(width=0.02), "not isotropic"), (dict(moment=(1.0, 0, 1.0)), "along the beam axis"),
                    (dict(order=5), "quintic")):
        name, reason = choose(af.Scene.from_dict(_scene(**kw)), 0)
        assert name != "cable" and why in reason, reason


def test_auto_keeps_the_beam_where_the_continuum_energy_or_shear_is_asked_for():
    from ancf_fem.app.element_choice import choose
    assert choose(af.Scene.from_dict(_scene(effects={"elastic": "continuum"})), 0)[0] == "cubic"
    fx = {"elastic": "structural", "torsion": False, "section_deformation": False}
    name, why = choose(af.Scene.from_dict(_scene(effects=fx)), 0)
    assert name == "cubic" and "shear" in why
    with pytest.raises(af.SceneError, match="element"):
        af.Scene.from_dict(_scene(element="wire"))


def test_self_checks_know_the_cable_and_the_quintic_element():
    from ancf_fem.app import selfcheck
    for element, zeros in (("cable", 5), ("quintic", 6)):
        b = af.Beam.straight((0, 0, 0), (1.0, 0.2, 0.1), 3, SEC, MAT, element=element)
        model = af.Model(b)
        model.moment(b, "end", (0, 0, 10.0))
        checks = {c.name: c for c in selfcheck.run_checks(model)}
        assert all(c.status in ("pass", "skip") for c in checks.values()), checks
        assert checks[f"one element: {zeros} zero eigenvalues"].value == zeros


def test_elastica_reference_reads_the_section_axes_from_the_element_family():
    """The elastica reference of a static scene takes EI about the bending axis from the root's section vectors,
    wherever the family keeps them (quintic: after r_xx), and the cable's one isotropic EI."""
    refs = []
    for element, order in (("beam", None), ("beam", 5), ("cable", None)):
        d = _scene(element, order, effects={"elastic": "continuum"})
        d["loads"] = [{"kind": "force", "beam": "b", "at": "end", "vector": [0.0, 0.0, -3.0 * EI]}]
        refs.append(af.Scene.from_dict(d).elastica_reference())
    assert all(r is not None for r in refs)
    for r in refs:
        assert r["alpha"] == pytest.approx(3.0, rel=1e-12)
        np.testing.assert_allclose(r["tip"], refs[0]["tip"], rtol=1e-12)


def test_two_connected_cables_act_as_one():
    a = af.Beam.straight((0, 0, 0), (0.5, 0, 0), 1, SEC, MAT, name="a", element="cable")
    b = af.Beam.straight((0.5, 0, 0), (1.0, 0, 0), 1, SEC, MAT, name="b", element="cable")
    model = af.Model([a, b])
    model.clamp(a, "start")
    model.connect(a, "end", b, "start")                       # r and r_x: the cable's two nodal vectors
    P = 1e-5 * EI
    model.force(b, "end", (0, 0, -P))
    res = af.solve_static(model, load_steps=1)
    assert -res.position(b, "end")[2] == pytest.approx(P / (3 * EI), rel=1e-9)
    with pytest.raises(ValueError, match="only r and r_x"):
        model.connect(a, "end", b, "start", ("r", "r_y"))


def test_explicit_dynamics_and_arc_length_run_on_the_cable():
    b, model = _clamped(4)
    dt = af.critical_time_step(model)
    phi = af.solve_modes(model, k=1).shapes[:, 0]
    run = af.solve_dynamic(model, t_end=200 * 0.5 * dt, dt=0.5 * dt, integrator="explicit",
                           q0=model.reference_state() + 1e-4 * phi / np.abs(phi).max())
    assert run.steps == 200 and np.ptp(run.energy["total"]) < 1e-5 * run.energy["total"].max()   # measured 1.4e-6
    b, model = _clamped(4)
    model.force(b, "end", (0, 0, -3.0 * EI))
    arc = af.solve_arclength(model, arc_length=0.05, max_steps=100)
    np.testing.assert_allclose(arc.position(b, "end"), af.solve_static(model, load_steps=1).position(b, "end"),
                               atol=1e-9)
    assert arc.load_factors[-1] == pytest.approx(1.0)
