"""Tests of the objective structural energy density of eq. 27 (forms/structural.py)."""
from __future__ import annotations

import numpy as np
import pytest

from forms.structural import (
    StructuralStiffness,
    StructuralTerms,
    structural_density,
    structural_strains,
)

# Distinct O(1) stiffnesses, so that a term landing on the wrong measure is noticed.
STIFF = StructuralStiffness(EA=3.0, GAy=1.3, GAz=1.7, GJ=0.9, EIy=0.5, EIz=0.7, EA_sec=2.2, GA_sec=1.1)
SWITCHES = ("axial", "shear", "bending", "torsion", "section")
E1, E2, E3 = np.eye(3)


def only(*names: str) -> StructuralTerms:
    return StructuralTerms(**{s: s in names for s in SWITCHES})


def skew(v: np.ndarray) -> np.ndarray:
    """[v]× (..., 3, 3)."""
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2], S[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    return S - np.swapaxes(S, -1, -2)


def rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues' formula, (..., 3, 3)."""
    axis = np.asarray(axis, dtype=float)
    K = skew(axis / np.linalg.norm(axis, axis=-1, keepdims=True))
    angle = np.asarray(angle, dtype=float)[..., None, None]
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def random_rotations(rng: np.random.Generator, n: int, angle: float | None = None) -> np.ndarray:
    angles = rng.uniform(0.0, np.pi, n) if angle is None else np.full(n, angle)
    return rotation(rng.standard_normal((n, 3)), angles)


def rotate(R: np.ndarray, X: np.ndarray) -> np.ndarray:
    """All five vectors of X (n, 5, 3) turned by R (n, 3, 3)."""
    return np.einsum("nij,nvj->nvi", R, X)


def frame_state(A: np.ndarray, kappa: np.ndarray, gamma: np.ndarray) -> np.ndarray:
    """X at a point where the section frame is A (n, 3, 3), A' = A [kappa]× and r_x = A gamma."""
    dA = A @ skew(kappa)
    return np.stack([A @ gamma, A[..., :, 1], A[..., :, 2], dA[..., :, 1], dA[..., :, 2]], axis=-2)


def straight(n: int) -> np.ndarray:
    return frame_state(np.broadcast_to(np.eye(3), (n, 3, 3)), np.zeros((n, 3)), E1)


def helix(n: int) -> np.ndarray:
    """Curved and twisted stress-free reference: A(x) = R0 exp(x [kappa]×) sampled at n values of x, with
    a reference shear in r_x."""
    x = np.linspace(0.0, 2.0, n)
    kappa = np.array([0.4, -0.9, 1.3])
    A = rotation(np.array([1.0, 2.0, -0.5]), 0.8) @ rotation(np.broadcast_to(kappa, (n, 3)), np.linalg.norm(kappa) * x)
    return frame_state(A, np.broadcast_to(kappa, (n, 3)), np.array([1.1, 0.05, -0.08]))


REFERENCES = {"straight": straight, "helix": helix}


def deformed(rng: np.random.Generator, X0: np.ndarray, size: float = 0.15) -> np.ndarray:
    return X0 + size * rng.standard_normal(X0.shape)


def central_differences(f, X: np.ndarray, h: float) -> np.ndarray:
    """d f(X)/dX per point by central differences, shape f(X).shape[1:] + (5, 3) per point."""
    out = None
    for v in range(5):
        for i in range(3):
            Xp, Xm = X.copy(), X.copy()
            Xp[:, v, i] += h
            Xm[:, v, i] -= h
            d = (f(Xp) - f(Xm)) / (2.0 * h)
            if out is None:
                out = np.zeros(d.shape + (5, 3))
            out[..., v, i] = d
    return out


def gram_schmidt(r_y: np.ndarray, r_z: np.ndarray) -> np.ndarray:
    """A = [t_s, n_s, b_s] by eqs. 5-7, written out independently of the module."""
    n = r_y / np.linalg.norm(r_y, axis=-1, keepdims=True)
    h = np.sum(r_z * r_y, -1, keepdims=True) / np.sum(r_y * r_y, -1, keepdims=True)
    b = r_z - h * r_y
    b /= np.linalg.norm(b, axis=-1, keepdims=True)
    return np.stack([np.cross(n, b), n, b], axis=-1)


# --- the measures -------------------------------------------------------------------------------------

def test_strains_equal_gram_schmidt_triad_and_axial_vector_of_AT_dA():
    rng = np.random.default_rng(1)
    X = deformed(rng, helix(12), 0.3)
    Gamma, K, s = structural_strains(X)
    A = gram_schmidt(X[:, 1], X[:, 2])
    h = 1e-6
    dA = (gram_schmidt(X[:, 1] + h * X[:, 3], X[:, 2] + h * X[:, 4])
          - gram_schmidt(X[:, 1] - h * X[:, 3], X[:, 2] - h * X[:, 4])) / (2 * h)
    Wm = np.swapaxes(A, -1, -2) @ dA
    np.testing.assert_allclose(Gamma, np.einsum("nji,nj->ni", A, X[:, 0]), atol=1e-13)
    np.testing.assert_allclose(K, np.stack([Wm[:, 2, 1], Wm[:, 0, 2], Wm[:, 1, 0]], -1), atol=1e-8)
    np.testing.assert_allclose(s, np.stack([np.sum(X[:, 1] ** 2, -1) / 2, np.sum(X[:, 2] ** 2, -1) / 2,
                                            np.sum(X[:, 1] * X[:, 2], -1)], -1), atol=1e-14)


def test_curvatures_agree_with_kinematics_curvature_vector():
    kinematics = pytest.importorskip("ancf_fem.kinematics")
    X = deformed(np.random.default_rng(2), helix(9), 0.3)
    K = structural_strains(X)[1]
    np.testing.assert_allclose(K, kinematics.curvature_vector(X[:, 1], X[:, 2], X[:, 3], X[:, 4]), atol=1e-12)


def test_frame_rotating_with_material_curvature_kappa_has_K_equal_kappa():
    # Sign convention: A' = A [K]×, K = (twist about t_s, bending about n_s, bending about b_s).
    Gamma, K, s = structural_strains(helix(7))
    np.testing.assert_allclose(K, np.broadcast_to([0.4, -0.9, 1.3], K.shape), atol=1e-13)
    np.testing.assert_allclose(Gamma, np.broadcast_to([1.1, 0.05, -0.08], Gamma.shape), atol=1e-13)
    np.testing.assert_allclose(s, np.broadcast_to([0.5, 0.5, 0.0], s.shape), atol=1e-14)


# --- exact derivatives --------------------------------------------------------------------------------

@pytest.mark.parametrize("reference", REFERENCES)
@pytest.mark.parametrize("terms", [StructuralTerms(), only("axial", "bending"), only("shear", "torsion", "section")],
                         ids=["all", "axial+bending", "shear+torsion+section"])
def test_gradient_equals_central_differences_of_energy(reference, terms):
    X0 = REFERENCES[reference](10)
    X = deformed(np.random.default_rng(3), X0)
    ref = structural_strains(X0)
    W, g = structural_density(X, ref, STIFF, terms, order=1)
    g_fd = central_differences(lambda Y: structural_density(Y, ref, STIFF, terms, order=0), X, 1e-5)
    np.testing.assert_allclose(g, g_fd, rtol=1e-6, atol=1e-6 * np.abs(g).max())


@pytest.mark.parametrize("reference", REFERENCES)
@pytest.mark.parametrize("terms", [StructuralTerms(), only("axial", "bending"), only("shear", "torsion", "section")],
                         ids=["all", "axial+bending", "shear+torsion+section"])
def test_hessian_equals_central_differences_of_gradient(reference, terms):
    X0 = REFERENCES[reference](10)
    X = deformed(np.random.default_rng(4), X0)
    ref = structural_strains(X0)
    H = structural_density(X, ref, STIFF, terms)[2]
    H_fd = central_differences(lambda Y: structural_density(Y, ref, STIFF, terms, order=1)[1], X, 1e-5)
    np.testing.assert_allclose(H, H_fd, rtol=1e-6, atol=1e-6 * np.abs(H).max())


def test_hessian_is_exactly_symmetric():
    X0 = helix(20)
    X = deformed(np.random.default_rng(5), X0, 0.3)
    H = structural_density(X, structural_strains(X0), STIFF)[2].reshape(20, 15, 15)
    assert np.array_equal(H, np.swapaxes(H, 1, 2))


def test_orders_agree_and_leading_dimensions_are_kept():
    X0 = helix(12).reshape(3, 4, 5, 3)
    X = deformed(np.random.default_rng(6), X0)
    ref = structural_strains(X0)
    W0 = structural_density(X, ref, STIFF, order=0)
    W1, g1 = structural_density(X, ref, STIFF, order=1)
    W2, g2, H2 = structural_density(X, ref, STIFF, order=2)
    assert W0.shape == (3, 4) and g2.shape == (3, 4, 5, 3) and H2.shape == (3, 4, 5, 3, 5, 3)
    np.testing.assert_allclose(W0, W2, rtol=1e-14)
    np.testing.assert_allclose(W1, W2, rtol=1e-14)
    np.testing.assert_allclose(g1, g2, rtol=1e-14)
    flat = structural_density(X.reshape(12, 5, 3), tuple(r.reshape(12, 3) for r in ref), STIFF)
    np.testing.assert_allclose(H2.reshape(12, 5, 3, 5, 3), flat[2], rtol=1e-14)


def test_per_point_stiffness_arrays_broadcast_over_points():
    X0 = straight(6)
    X = deformed(np.random.default_rng(7), X0)
    ref = structural_strains(X0)
    EA = np.linspace(1.0, 6.0, 6)
    W = structural_density(X, ref, StructuralStiffness(EA, 0, 0, 0, 0, 0, 0, 0), only("axial"), order=0)
    np.testing.assert_allclose(W, 0.5 * EA * (structural_strains(X)[0][:, 0] - 1.0) ** 2, rtol=1e-13)


# --- rigid motion and objectivity ---------------------------------------------------------------------

@pytest.mark.parametrize("reference", REFERENCES)
@pytest.mark.parametrize("angle", [None, np.radians(170.0)], ids=["random", "170deg"])
def test_reference_and_its_rigid_rotations_have_zero_energy_and_gradient(reference, angle):
    X0 = REFERENCES[reference](16)
    ref = structural_strains(X0)
    R = random_rotations(np.random.default_rng(8), 16, angle)
    for X in (X0, rotate(R, X0)):
        W, g, _ = structural_density(X, ref, STIFF)
        np.testing.assert_allclose(W, 0.0, atol=1e-26)
        np.testing.assert_allclose(g, 0.0, atol=1e-13)


@pytest.mark.parametrize("angle", [None, np.radians(170.0)], ids=["random", "170deg"])
def test_energy_is_objective_and_gradient_turns_with_the_rotation(angle):
    X0 = helix(16)
    X = deformed(np.random.default_rng(9), X0, 0.3)
    ref = structural_strains(X0)
    R = random_rotations(np.random.default_rng(10), 16, angle)
    W, g, H = structural_density(X, ref, STIFF)
    Wr, gr, Hr = structural_density(rotate(R, X), ref, STIFF)
    np.testing.assert_allclose(Wr, W, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(gr, rotate(R, g), atol=1e-12)
    np.testing.assert_allclose(Hr, np.einsum("nai,nviwk,nbk->nvawb", R, H, R), atol=1e-11)


# --- known values -------------------------------------------------------------------------------------

def test_pure_stretch_gives_EA_eps_squared_over_two():
    eps = np.array([-0.2, 0.01, 0.3])
    X = straight(3)
    X[:, 0] = (1.0 + eps)[:, None] * E1
    W = structural_density(X, structural_strains(straight(3)), STIFF, order=0)
    np.testing.assert_allclose(W, 0.5 * STIFF.EA * eps**2, rtol=1e-13)


def test_pure_twist_gives_K1_equal_omega_and_GJ_omega_squared_over_two():
    omega, x = 0.7, np.array([0.0, 0.4, 2.5])
    c, s, z = np.cos(omega * x), np.sin(omega * x), np.zeros_like(x)
    X = np.stack([np.broadcast_to(E1, (3, 3)),
                  np.stack([z, c, s], -1), np.stack([z, -s, c], -1),
                  omega * np.stack([z, -s, c], -1), omega * np.stack([z, -c, -s], -1)], axis=1)
    Gamma, K, _ = structural_strains(X)
    np.testing.assert_allclose(K, np.broadcast_to([omega, 0.0, 0.0], K.shape), atol=1e-15)
    W = structural_density(X, structural_strains(straight(3)), STIFF, order=0)
    np.testing.assert_allclose(W, 0.5 * STIFF.GJ * omega**2, rtol=1e-13)


def test_uniform_bending_about_b_s_gives_K3_and_EIz_term():
    kappa, x = 0.9, np.array([0.0, 0.3, 3.0])
    c, s, z = np.cos(kappa * x), np.sin(kappa * x), np.zeros_like(x)
    t, n = np.stack([c, s, z], -1), np.stack([-s, c, z], -1)
    X = np.stack([t, n, np.broadcast_to(E3, (3, 3)), -kappa * t, np.zeros((3, 3))], axis=1)
    np.testing.assert_allclose(structural_strains(X)[1], np.broadcast_to([0, 0, kappa], (3, 3)), atol=1e-15)
    W = structural_density(X, structural_strains(straight(3)), STIFF, order=0)
    np.testing.assert_allclose(W, 0.5 * STIFF.EIz * kappa**2, rtol=1e-13)


def test_uniform_bending_about_n_s_gives_K2_and_EIy_term():
    kappa, x = 0.9, np.array([0.0, 0.3, 3.0])
    c, s, z = np.cos(kappa * x), np.sin(kappa * x), np.zeros_like(x)
    t, b = np.stack([c, z, -s], -1), np.stack([s, z, c], -1)
    X = np.stack([t, np.broadcast_to(E2, (3, 3)), b, np.zeros((3, 3)), kappa * t], axis=1)
    np.testing.assert_allclose(structural_strains(X)[1], np.broadcast_to([0, kappa, 0], (3, 3)), atol=1e-15)
    W = structural_density(X, structural_strains(straight(3)), STIFF, order=0)
    np.testing.assert_allclose(W, 0.5 * STIFF.EIy * kappa**2, rtol=1e-13)


# --- switches -----------------------------------------------------------------------------------------

def term_energy(name: str, X: np.ndarray, ref) -> np.ndarray:
    """The energy of one switch, from the raw measures."""
    (G, K, s), (G0, K0, s0) = structural_strains(X), ref
    dG, dK, ds = G - G0, K - K0, s - s0
    return 0.5 * {
        "axial": STIFF.EA * dG[:, 0] ** 2,
        "shear": STIFF.GAy * dG[:, 1] ** 2 + STIFF.GAz * dG[:, 2] ** 2,
        "torsion": STIFF.GJ * dK[:, 0] ** 2,
        "bending": STIFF.EIy * dK[:, 1] ** 2 + STIFF.EIz * dK[:, 2] ** 2,
        "section": STIFF.EA_sec * (ds[:, 0] ** 2 + ds[:, 1] ** 2) + STIFF.GA_sec * ds[:, 2] ** 2,
    }[name]


@pytest.mark.parametrize("name", SWITCHES)
def test_each_switch_removes_exactly_its_term(name):
    X0 = helix(10)
    X = deformed(np.random.default_rng(11), X0, 0.3)
    ref = structural_strains(X0)
    full = structural_density(X, ref, STIFF)
    without = structural_density(X, ref, STIFF, StructuralTerms(**{name: False}))
    alone = structural_density(X, ref, STIFF, only(name))
    np.testing.assert_allclose(alone[0], term_energy(name, X, ref), rtol=1e-12)
    assert np.all(alone[0] > 0.0)
    for a, b, c in zip(full, without, alone):
        np.testing.assert_allclose(a - b, c, atol=1e-12 * np.abs(a).max())


def test_all_terms_off_give_zero_energy_gradient_and_hessian():
    X = deformed(np.random.default_rng(12), straight(4))
    W, g, H = structural_density(X, structural_strains(straight(4)), STIFF, only())
    assert W.shape == (4,) and g.shape == (4, 5, 3) and H.shape == (4, 5, 3, 5, 3)
    assert not W.any() and not g.any() and not H.any()


@pytest.mark.parametrize("reference", REFERENCES)
@pytest.mark.parametrize("terms, rank", [(StructuralTerms(), 9), (only("axial"), 1), (only("shear"), 2),
                                         (only("torsion"), 1), (only("bending"), 2), (only("section"), 3),
                                         (StructuralTerms(section=False), 6)],
                         ids=["all", "axial", "shear", "torsion", "bending", "section", "no-section"])
def test_hessian_rank_at_reference_equals_number_of_active_measures(reference, terms, rank):
    # W is a sum of squares of the active measures, so at the reference H = Σ k ∇m ∇mᵀ.
    X0 = REFERENCES[reference](6)
    X = rotate(random_rotations(np.random.default_rng(13), 6), X0)
    H = structural_density(X, structural_strains(X0), STIFF, terms)[2].reshape(6, 15, 15)
    eig = np.linalg.eigvalsh(H)
    scale = np.abs(eig).max(axis=1, keepdims=True)
    assert np.all(np.sum(np.abs(eig) > 1e-10 * scale, axis=1) == rank)
    assert np.all(eig > -1e-10 * scale)


def test_degenerate_section_raises():
    X = straight(2)
    X[1, 2] = X[1, 1]
    with pytest.raises(ValueError, match="degenerate section"):
        structural_density(X, structural_strains(straight(2)), STIFF)
