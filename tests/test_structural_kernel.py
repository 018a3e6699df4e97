"""The compiled structural kernel (ancf_fem/energy/structural_kernel.py) against the numpy reference path
(forward jets, ancf_fem/energy/structural.py): energy, gradient, Hessian and initial-stress matrix to round-off
for every switch of the energy terms, on a curved, twisted element state; its refusals are the reference's."""
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.energy import structural_kernel

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)

pytestmark = pytest.mark.skipif(not structural_kernel.AVAILABLE, reason="numba is not installed (or ANCF_NO_NUMBA)")

TERMS = {"timoshenko": af.StructuralTerms(), "euler-bernoulli": af.StructuralTerms(shear=False),
         "green": af.StructuralTerms(axial_strain="green"),
         "no section, no torsion": af.StructuralTerms(section=False, torsion=False),
         "no axial, no bending": af.StructuralTerms(axial=False, bending=False)}


def _evaluator(terms, elements=3, axial_points=5):
    sec = af.Rectangle(width=0.02, height=0.01)
    beam = af.Beam.arc((0, 0, 0), 0.5, 0.0, 1.0, elements, sec, MAT, normal=(0, 1, 1), name="a")
    model = af.Model([beam], elastic="structural", structural_terms=terms, axial_points=axial_points)
    d = model.discretizations[0]
    return model, d, model.evaluator(d.beam)


def _both(ev, fn):
    ev.compiled = False
    ref = fn()
    ev.compiled = True
    return ref, fn()


@pytest.mark.parametrize("name", list(TERMS))
def test_compiled_energy_gradient_hessian_and_stress_matrix_equal_the_numpy_reference(name):
    model, d, ev = _evaluator(TERMS[name])
    rng = np.random.default_rng(3)
    qe = (model.reference_state() + 2e-2 * rng.standard_normal(model.n))[d.element_dofs]
    ue = rng.standard_normal(qe.shape)
    for order in (0, 1, 2):
        ref, new = _both(ev, lambda: ev(qe, order))
        for a, b in zip(ref, new):
            if a is None:
                assert b is None
            else:
                # measured 1e-16 to 7e-16 relative to the largest entry
                assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max()
    ref, new = _both(ev, lambda: ev.stress_matrix(qe, ue))
    assert np.abs(ref - new).max() <= 1e-12 * np.abs(ref).max()     # measured 5e-16


def test_compiled_path_at_other_rules_and_the_stress_free_reference():
    # 3 and 7 Gauss points; the reference state is stress-free to the bit on the compiled path too
    for nq in (3, 7):
        model, d, ev = _evaluator(TERMS["timoshenko"], elements=2, axial_points=nq)
        q0e = model.reference_state()[d.element_dofs]
        U, R, _ = ev(q0e, 1)
        assert np.all(U == 0.0) and np.all(R == 0.0)
        qe = q0e + 1e-3 * np.random.default_rng(nq).standard_normal(q0e.shape)
        ref, new = _both(ev, lambda: ev(qe, 2))
        assert np.abs(ref[2] - new[2]).max() <= 1e-12 * np.abs(ref[2]).max()


def test_compiled_path_refuses_a_degenerate_section_like_the_reference():
    model, d, ev = _evaluator(TERMS["timoshenko"])
    qe = model.reference_state()[d.element_dofs].copy()
    qe[1, 9:12] = qe[1, 6:9]                                  # r_z = r_y at the first node of element 1
    for compiled in (False, True):
        ev.compiled = compiled
        with pytest.raises(ValueError, match="degenerate section"):
            ev(qe, 2)


def test_compiled_path_gives_nan_past_ninety_degrees_of_shear():
    # nodal slopes 10 e_y on a straight element along x: the interpolated shear Γ2h = 10 exceeds |r_x| inside,
    # u = r_x.r_x - Γ2h² - Γ3h² < 0 has no energy: NaN on both paths (the solvers reject the step)
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 1, af.Rectangle(width=0.02, height=0.01), MAT)
    model = af.Model([beam], elastic="structural")
    d = model.discretizations[0]
    ev = model.evaluator(d.beam)
    qe = model.reference_state()[d.element_dofs].copy()
    qe[:, 3:6] = qe[:, 15:18] = (0.0, 10.0, 0.0)
    for compiled in (False, True):
        ev.compiled = compiled
        assert np.all(np.isnan(ev(qe, 0)[0]))


def test_elements_with_equal_reference_data_share_it_and_give_their_own_result_to_the_round_off():
    # a uniform arc: one kind (its element lengths, differences of rounded node positions, agree to the bound
    # of kernel.element_kinds), each element's result that of a copy of the data per element to O(eps X / l);
    # a graded mesh: one kind each
    from ancf_fem.energy.kernel import KEY_ULPS
    sec = af.Rectangle(width=0.02, height=0.01)
    beam = af.Beam.arc((0, 0, 0), 0.5, 0.0, 1.0, 12, sec, MAT, normal=(0, 1, 1), name="a")
    model = af.Model([beam], elastic="structural")
    d = model.discretizations[0]
    ev = model.evaluator(d.beam)
    assert ev.Ag_k.shape[0] == 1 and np.all(ev.kind == 0)
    bound = KEY_ULPS * np.finfo(float).eps * 1.0 * 12             # eps X / l: X <= 1 (radius 0.5), l = 1 / 12
    np.testing.assert_allclose(ev.Ag_k[ev.kind], ev.Ag, rtol=0, atol=bound * np.max(np.abs(ev.Ag)))
    np.testing.assert_allclose(ev.omega_k[ev.kind], ev.omega, rtol=bound)
    rng = np.random.default_rng(5)
    qe = (model.reference_state() + 1e-2 * rng.standard_normal(model.n))[d.element_dofs]
    ue = rng.standard_normal(qe.shape)
    shared = [structural_kernel.evaluate(ev, qe, 2), structural_kernel.evaluate(ev, qe, 2, ue)]
    ev.kind, ev.Ag_k, ev.An_k = np.arange(12), ev.Ag, ev.An                 # one copy per element
    ev.DF_k, ev.omega_k = ev.DF, ev.omega
    own = [structural_kernel.evaluate(ev, qe, 2), structural_kernel.evaluate(ev, qe, 2, ue)]
    for a, b, parts in zip(shared, own, ((0, 1, 2, 3), (0, 2, 3))):       # (stress mode computes no R)
        assert shared[1][1] is None
        for i in parts:
            np.testing.assert_allclose(a[i], b[i], rtol=0, atol=bound * np.max(np.abs(b[i])))
    graded = af.Beam.straight((0, 0, 0), (1, 0, 0), 5, sec, MAT, nodes=[0.0, 0.1, 0.3, 0.35, 0.7, 1.0])
    gm = af.Model([graded], elastic="structural")
    assert gm.evaluator(graded).Ag_k.shape[0] == 5
