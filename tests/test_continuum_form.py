"""Tests of the continuum elastic energy: scikit-fem forms against the kernel, tangent, rigid motion, objectivity."""
import numpy as np
import pytest
import skfem
from scipy.spatial.transform import Rotation

import ancf_fem as af
from forms.continuum import continuum_forms

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(width=0.02, height=0.01)


def _beams():
    return {
        "straight": af.Beam.straight(start=(0.2, -0.1, 0.3), end=(1.1, 0.4, -0.2), elements=3, section=SEC,
                                     material=MAT, name="straight", nodes=[0.0, 0.15, 0.5, 1.0]),
        "arc": af.Beam.arc(center=(0, 0, 0), radius=0.8, start_angle=0.4, angle=1.6, elements=3, section=SEC,
                           material=MAT, normal=(0.2, -0.3, 1.0), name="arc"),
        "helix": af.Beam.helix(center=(0, 0, 0), radius=0.5, pitch=0.5, turns=1, elements=4, section=SEC,
                               material=MAT, name="helix"),
    }


BEAMS = _beams()


def _deformed(q0, amplitude, seed):
    """A random deformed state: every nodal vector perturbed by amplitude (relative to its own scale)."""
    rng = np.random.default_rng(seed)
    return q0 + amplitude * rng.standard_normal(q0.size)


def _dilated(q0, factor):
    """Uniform dilation of the body by ``factor`` about the origin: a strain of factor - 1 in every direction."""
    return factor * q0


def _form_values(model, beam, q, remedy, tangent):
    basis = model.discretization(beam).basis
    energy, residual, stiffness = continuum_forms(MAT, SEC, poisson_remedy=remedy)
    kw = dict(q=basis.interpolate(q), q0=basis.interpolate(beam.reference_state()))
    U = skfem.asm(energy, basis, **kw)
    R = skfem.asm(residual, basis, **kw)
    K = skfem.asm(stiffness, basis, **kw) if tangent else None
    return U, R, K


@pytest.mark.parametrize("remedy", [True, False], ids=["poisson_remedy", "full_continuum"])
@pytest.mark.parametrize("kind", ["straight", "arc", "helix"])
def test_scikit_fem_energy_and_residual_forms_equal_the_kernel(kind, remedy):
    beam = BEAMS[kind]
    model = af.Model([beam], elastic="continuum", poisson_remedy=remedy)
    q = _deformed(model.reference_state(), 0.03, seed=11)
    U, R, _ = model.internal(q, 1)
    Uf, Rf, _ = _form_values(model, beam, q, remedy, tangent=False)
    assert Uf == pytest.approx(U, rel=1e-12)
    assert np.abs(Rf - R).max() <= 1e-12 * np.abs(R).max()


@pytest.mark.parametrize("kind, remedy", [("straight", True), ("arc", False), ("helix", True)])
def test_scikit_fem_tangent_form_equals_the_kernel(kind, remedy):
    beam = BEAMS[kind]
    model = af.Model([beam], elastic="continuum", poisson_remedy=remedy)
    q = _deformed(model.reference_state(), 0.03, seed=12)
    K = model.tangent_stiffness(q).toarray()
    _, _, Kf = _form_values(model, beam, q, remedy, tangent=True)
    assert np.abs(Kf.toarray() - K).max() <= 1e-12 * np.abs(K).max()


@pytest.mark.parametrize("remedy", [True, False], ids=["poisson_remedy", "full_continuum"])
@pytest.mark.parametrize("kind", ["straight", "arc", "helix"])
def test_tangent_equals_central_differences_of_the_residual(kind, remedy):
    beam = BEAMS[kind]
    model = af.Model([beam], poisson_remedy=remedy)
    q = _deformed(model.reference_state(), 0.05, seed=13)
    K = model.tangent_stiffness(q).toarray()
    h = 1e-6
    for j in range(model.n):
        dq = np.zeros(model.n)
        dq[j] = h
        fd = (model.internal(q + dq, 1)[1] - model.internal(q - dq, 1)[1]) / (2 * h)
        assert np.linalg.norm(fd - K[:, j]) <= 1e-6 * np.linalg.norm(K[:, j]), f"column {j}"


@pytest.mark.parametrize("kind", ["straight", "arc", "helix"])
def test_residual_equals_central_differences_of_the_energy(kind):
    beam = BEAMS[kind]
    model = af.Model([beam])
    q = _deformed(model.reference_state(), 0.05, seed=14)
    R = model.internal(q, 1)[1]
    h = 1e-6
    fd = np.array([(model.strain_energy(q + h * e) - model.strain_energy(q - h * e)) / (2 * h)
                   for e in np.eye(model.n)])
    assert np.linalg.norm(fd - R) <= 1e-6 * np.linalg.norm(R)
    np.testing.assert_allclose(model.elastic_force(q), -R, rtol=0, atol=0)


@pytest.mark.parametrize("kind", ["straight", "arc", "helix"])
def test_tangent_is_symmetric(kind):
    model = af.Model([BEAMS[kind]])
    K = model.tangent_stiffness(_deformed(model.reference_state(), 0.05, seed=15))
    assert abs(K - K.T).max() <= 1e-13 * abs(K).max()


@pytest.mark.parametrize("remedy", [True, False], ids=["poisson_remedy", "full_continuum"])
@pytest.mark.parametrize("kind", ["straight", "arc", "helix"])
def test_rigid_motion_gives_zero_strain_energy_and_zero_elastic_force(kind, remedy, rigid_motion):
    beam = BEAMS[kind]
    model = af.Model([beam], poisson_remedy=remedy)
    q0 = model.reference_state()
    U_def, R_def, _ = model.internal(_dilated(q0, 1.01), 1)
    assert U_def > 0.0
    # the kernel's quartic form cancels terms of order E V, so U = 0 holds to about 1e-16 E V
    assert abs(model.strain_energy(q0)) <= 1e-10 * U_def
    assert np.linalg.norm(model.elastic_force(q0)) <= 1e-9 * np.linalg.norm(R_def)
    rng = np.random.default_rng(16)
    for R in Rotation.random(4, random_state=17).as_matrix():
        q = rigid_motion(q0, R, rng.uniform(-5.0, 5.0, 3), 4)
        U, Q, _ = model.internal(q, 1)
        assert abs(U) <= 1e-9 * U_def
        assert np.linalg.norm(Q) <= 1e-9 * np.linalg.norm(R_def)


def test_a_deformation_is_not_mistaken_for_a_rigid_motion():
    """Bending a straight beam into a slight arc (rotating the gradients of the tip) costs energy."""
    beam = BEAMS["straight"]
    model = af.Model([beam])
    q = model.reference_state().copy()
    R = Rotation.from_rotvec([0.0, 0.0, 0.01]).as_matrix()
    tip = q.reshape(-1, 4, 3)[-1]
    tip[1:] = tip[1:] @ R.T
    assert model.strain_energy(q) > 1e-6 * model.strain_energy(_dilated(model.reference_state(), 1.01))


def _one_element_eigenvalues(beam_or_model, q):
    K = beam_or_model.tangent_stiffness(q).toarray()
    lam = np.linalg.eigvalsh(K)
    return np.sort(np.abs(lam)), np.abs(lam).max()


@pytest.mark.parametrize("remedy", [True, False], ids=["poisson_remedy", "full_continuum"])
@pytest.mark.parametrize("kind", ["straight", "arc"])
def test_free_element_tangent_has_exactly_six_zero_eigenvalues(kind, remedy, rigid_motion):
    """Paper section 7: six rigid-body modes, no zero-energy deformation mode, also after a large rotation."""
    if kind == "straight":
        beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 1, SEC, MAT)
    else:
        beam = af.Beam.arc((0, 0, 0), 1.0, 0.0, 0.5, 1, SEC, MAT)
    model = af.Model([beam], poisson_remedy=remedy)
    q0 = model.reference_state()
    R = Rotation.from_rotvec([1.1, -2.0, 0.7]).as_matrix()       # a rotation of about 2.4 rad
    for q in (q0, rigid_motion(q0, R, np.array([3.0, -1.0, 2.0]), 4)):
        lam, lam_max = _one_element_eigenvalues(model, q)
        assert np.all(lam[:6] < 1e-9 * lam_max), lam[:7] / lam_max
        assert lam[6] > 1e-7 * lam_max, lam[:7] / lam_max


def test_rigid_modes_of_the_tangent_are_translations_and_infinitesimal_rotations():
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 1, SEC, MAT)
    model = af.Model([beam])
    q0 = model.reference_state()
    K = model.tangent_stiffness(q0).toarray()
    scale = np.abs(K).max()
    for e in np.eye(3):
        t = np.zeros(model.n)
        t.reshape(-1, 4, 3)[:, 0] = e
        assert np.abs(K @ t).max() <= 1e-12 * scale
        w = np.cross(e, q0.reshape(-1, 3)).reshape(-1)
        assert np.abs(K @ w).max() <= 1e-12 * scale


@pytest.mark.parametrize("kind", ["straight", "arc", "helix"])
def test_elastic_force_is_objective_and_energy_invariant_under_rotation(kind, rigid_motion):
    model = af.Model([BEAMS[kind]])
    q = _deformed(model.reference_state(), 0.05, seed=18)
    U, Rq, K = model.internal(q, 2)
    for R in Rotation.random(3, random_state=19).as_matrix():
        qr = rigid_motion(q, R, np.array([0.7, -2.0, 1.5]), 4)
        Ur, Rr, Kr = model.internal(qr, 2)
        assert Ur == pytest.approx(U, rel=1e-11)
        np.testing.assert_allclose(Rr.reshape(-1, 3), Rq.reshape(-1, 3) @ R.T, rtol=0,
                                   atol=1e-11 * np.abs(Rq).max())
        # K(R q) = (I (x) R) K(q) (I (x) R)^T
        P = np.kron(np.eye(model.n // 3), R)
        assert np.abs(Kr.toarray() - P @ K.toarray() @ P.T).max() <= 1e-11 * abs(K).max()
