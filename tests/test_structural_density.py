"""Tests of the objective structural energy density of eq. 27 (forms/structural.py).

X = (r_x, r_y, r_z, r_yx, r_zx, r_xx) per point; the bending curvatures K2, K3 are measured on the
centre line (bending="centreline", the default) or from the section triad (bending="section").
"""
from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from forms.structural import (
    BENDING,
    StructuralStiffness,
    StructuralTerms,
    structural_density,
    structural_strains,
)

# Distinct O(1) stiffnesses, so that a term landing on the wrong measure is noticed.
STIFF = StructuralStiffness(EA=3.0, GAy=1.3, GAz=1.7, GJ=0.9, EIy=0.5, EIz=0.7, EA_sec=2.2, GA_sec=1.1)
SWITCHES = ("axial", "shear", "bending", "torsion", "section")
E1, E2, E3 = np.eye(3)
RX, RY, RZ, RYX, RZX, RXX = range(6)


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
    """All vectors of X (n, nvec, 3) turned by R (n, 3, 3)."""
    return np.einsum("nij,nvj->nvi", R, X)


def frame_state(A: np.ndarray, kappa: np.ndarray, gamma: np.ndarray) -> np.ndarray:
    """X at a point where the section frame is A (n, 3, 3), A' = A [kappa]× and r_x = A gamma with a
    constant gamma, so r_xx = A' gamma = A (kappa × gamma)."""
    kappa = np.broadcast_to(kappa, A.shape[:-1])
    dA = A @ skew(kappa)
    return np.stack([A @ gamma, A[..., :, 1], A[..., :, 2], dA[..., :, 1], dA[..., :, 2], dA @ gamma], axis=-2)


def straight(n: int) -> np.ndarray:
    return frame_state(np.broadcast_to(np.eye(3), (n, 3, 3)), np.zeros((n, 3)), E1)


HELIX_KAPPA = np.array([0.4, -0.9, 1.3])
HELIX_GAMMA = np.array([1.1, 0.05, -0.08])


def helix(n: int, gamma: np.ndarray = HELIX_GAMMA) -> np.ndarray:
    """Curved and twisted stress-free reference: A(x) = R0 exp(x [kappa]×) sampled at n values of x, with
    r_x = A gamma (by default with a reference shear)."""
    x = np.linspace(0.0, 2.0, n)
    kappa = HELIX_KAPPA
    A = rotation(np.array([1.0, 2.0, -0.5]), 0.8) @ rotation(np.broadcast_to(kappa, (n, 3)), np.linalg.norm(kappa) * x)
    return frame_state(A, kappa, gamma)


REFERENCES = {"straight": straight, "helix": helix}


def deformed(rng: np.random.Generator, X0: np.ndarray, size: float = 0.15) -> np.ndarray:
    return X0 + size * rng.standard_normal(X0.shape)


def central_differences(f, X: np.ndarray, h: float) -> np.ndarray:
    """d f(X)/dX per point by central differences, shape f(X).shape[1:] + (nvec, 3) per point."""
    out = None
    for v in range(X.shape[1]):
        for i in range(3):
            Xp, Xm = X.copy(), X.copy()
            Xp[:, v, i] += h
            Xm[:, v, i] -= h
            d = (f(Xp) - f(Xm)) / (2.0 * h)
            if out is None:
                out = np.zeros(d.shape + X.shape[1:])
            out[..., v, i] = d
    return out


def gram_schmidt(r_y: np.ndarray, r_z: np.ndarray) -> np.ndarray:
    """A = [t_s, n_s, b_s] by eqs. 5-7, written out independently of the module."""
    n = r_y / np.linalg.norm(r_y, axis=-1, keepdims=True)
    h = np.sum(r_z * r_y, -1, keepdims=True) / np.sum(r_y * r_y, -1, keepdims=True)
    b = r_z - h * r_y
    b /= np.linalg.norm(b, axis=-1, keepdims=True)
    return np.stack([np.cross(n, b), n, b], axis=-1)


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


# --- the measures -------------------------------------------------------------------------------------

def test_section_strains_equal_gram_schmidt_triad_and_axial_vector_of_AT_dA():
    rng = np.random.default_rng(1)
    X = deformed(rng, helix(12), 0.3)
    Gamma, K, s = structural_strains(X, bending="section")
    A = gram_schmidt(X[:, 1], X[:, 2])
    h = 1e-6
    dA = (gram_schmidt(X[:, 1] + h * X[:, 3], X[:, 2] + h * X[:, 4])
          - gram_schmidt(X[:, 1] - h * X[:, 3], X[:, 2] - h * X[:, 4])) / (2 * h)
    Wm = np.swapaxes(A, -1, -2) @ dA
    np.testing.assert_allclose(Gamma, np.einsum("nji,nj->ni", A, X[:, 0]), atol=1e-13)
    np.testing.assert_allclose(K, np.stack([Wm[:, 2, 1], Wm[:, 0, 2], Wm[:, 1, 0]], -1), atol=1e-8)
    np.testing.assert_allclose(s, np.stack([np.sum(X[:, 1] ** 2, -1) / 2, np.sum(X[:, 2] ** 2, -1) / 2,
                                            np.sum(X[:, 1] * X[:, 2], -1)], -1), atol=1e-14)


def test_centreline_curvatures_are_tangent_rotation_rate_on_the_section_vectors():
    # κ = t × t' with t' = d(r_x/|r_x|)/dx by differences along r_xx; K2 = κ·n_s, K3 = κ·b_s.
    X = deformed(np.random.default_rng(14), helix(12), 0.3)
    Gamma, K, s = structural_strains(X)
    h = 1e-6
    t = unit(X[:, RX])
    dt = (unit(X[:, RX] + h * X[:, RXX]) - unit(X[:, RX] - h * X[:, RXX])) / (2 * h)
    kappa = np.cross(t, dt)
    A = gram_schmidt(X[:, RY], X[:, RZ])
    np.testing.assert_allclose(K[:, 1], np.sum(kappa * A[..., 1], -1), atol=1e-8)
    np.testing.assert_allclose(K[:, 2], np.sum(kappa * A[..., 2], -1), atol=1e-8)
    # twist, strains and metric are those of the section measures
    sec = structural_strains(X, bending="section")
    np.testing.assert_allclose(K[:, 0], sec[1][:, 0], rtol=1e-14)
    np.testing.assert_allclose(Gamma, sec[0], rtol=1e-14)
    np.testing.assert_allclose(s, sec[2], rtol=1e-14)


def test_section_curvatures_agree_with_kinematics_curvature_vector():
    kinematics = pytest.importorskip("ancf_fem.kinematics")
    X = deformed(np.random.default_rng(2), helix(9), 0.3)
    K = structural_strains(X, bending="section")[1]
    np.testing.assert_allclose(K, kinematics.curvature_vector(X[:, 1], X[:, 2], X[:, 3], X[:, 4]), atol=1e-12)


def test_frame_rotating_with_material_curvature_kappa_has_K_equal_kappa():
    # Sign convention: A' = A [K]×, K = (twist about t_s, bending about n_s, bending about b_s).
    Gamma, K, s = structural_strains(helix(7), bending="section")
    np.testing.assert_allclose(K, np.broadcast_to(HELIX_KAPPA, K.shape), atol=1e-13)
    np.testing.assert_allclose(Gamma, np.broadcast_to(HELIX_GAMMA, Gamma.shape), atol=1e-13)
    np.testing.assert_allclose(s, np.broadcast_to([0.5, 0.5, 0.0], s.shape), atol=1e-14)


def test_centreline_curvature_of_sheared_helix():
    # r_x = A γ, r_xx = A (κ × γ): the tangent turns at A (κ − γ (γ·κ)/|γ|²), the part of the
    # frame's rate normal to r_x; its section components are K2, K3.
    Gamma, K, _ = structural_strains(helix(7))
    g = HELIX_GAMMA
    kt = HELIX_KAPPA - g * (g @ HELIX_KAPPA) / (g @ g)
    np.testing.assert_allclose(K, np.broadcast_to([HELIX_KAPPA[0], kt[1], kt[2]], K.shape), atol=1e-13)
    np.testing.assert_allclose(Gamma, np.broadcast_to(HELIX_GAMMA, Gamma.shape), atol=1e-13)


def test_centreline_and_section_agree_without_shear():
    # The section follows the tangent (r_x = λ t_s) and turns with the centre line (r_xx = (r_x)'):
    # both measures give the same K, for arbitrary frames, curvature vectors and stretches λ.
    rng = np.random.default_rng(15)
    n = 20
    A = random_rotations(rng, n)
    kappa = rng.standard_normal((n, 3))
    lam = rng.uniform(0.7, 1.4, n)
    X = np.stack([frame_state(A[i:i + 1], kappa[i], lam[i] * E1)[0] for i in range(n)])
    Kc, Ks = structural_strains(X)[1], structural_strains(X, bending="section")[1]
    np.testing.assert_allclose(Kc, Ks, atol=1e-13)
    np.testing.assert_allclose(Kc, kappa, atol=1e-13)
    W = {b: structural_density(X, structural_strains(straight(n), b), STIFF, order=0, bending=b) for b in BENDING}
    np.testing.assert_allclose(W["centreline"], W["section"], rtol=1e-12)


@pytest.mark.parametrize("bending", BENDING)
def test_bending_reads_only_its_own_vectors(bending):
    # centre-line bending depends on r_x, r_xx and the section vectors, not on r_yx, r_zx; section
    # bending not on r_xx.
    X0 = helix(8)
    X = deformed(np.random.default_rng(16), X0, 0.3)
    g = structural_density(X, structural_strains(X0, bending), STIFF, only("bending"), 1, bending)[1]
    unread = (RYX, RZX) if bending == "centreline" else (RXX,)
    read = (RX, RXX) if bending == "centreline" else (RYX, RZX)
    assert not g[:, list(unread)].any()
    assert np.all(np.abs(g[:, list(read)]).max(axis=(1, 2)) > 0.0)


# --- exact derivatives --------------------------------------------------------------------------------

TERM_SETS = [StructuralTerms(), only("axial", "bending"), only("shear", "torsion", "section"), only("bending")]
TERM_IDS = ["all", "axial+bending", "shear+torsion+section", "bending"]


@pytest.mark.parametrize("bending", BENDING)
@pytest.mark.parametrize("reference", REFERENCES)
@pytest.mark.parametrize("terms", TERM_SETS, ids=TERM_IDS)
def test_gradient_equals_central_differences_of_energy(reference, terms, bending):
    X0 = REFERENCES[reference](10)
    X = deformed(np.random.default_rng(3), X0)
    ref = structural_strains(X0, bending)
    W, g = structural_density(X, ref, STIFF, terms, order=1, bending=bending)
    g_fd = central_differences(lambda Y: structural_density(Y, ref, STIFF, terms, 0, bending), X, 1e-5)
    assert g.shape == X.shape
    np.testing.assert_allclose(g, g_fd, rtol=1e-6, atol=1e-6 * np.abs(g).max())
    np.testing.assert_allclose(structural_density(X, ref, STIFF, terms, 2, bending)[1], g, rtol=1e-12,
                               atol=1e-14 * np.abs(g).max())


@pytest.mark.parametrize("bending", BENDING)
@pytest.mark.parametrize("reference", REFERENCES)
@pytest.mark.parametrize("terms", TERM_SETS, ids=TERM_IDS)
def test_hessian_equals_central_differences_of_gradient(reference, terms, bending):
    X0 = REFERENCES[reference](10)
    X = deformed(np.random.default_rng(4), X0)
    ref = structural_strains(X0, bending)
    H = structural_density(X, ref, STIFF, terms, bending=bending)[2]
    H_fd = central_differences(lambda Y: structural_density(Y, ref, STIFF, terms, 1, bending)[1], X, 1e-5)
    assert H.shape == (10, 6, 3, 6, 3)
    np.testing.assert_allclose(H, H_fd, rtol=1e-6, atol=1e-6 * np.abs(H).max())


@pytest.mark.parametrize("bending", BENDING)
def test_hessian_is_exactly_symmetric(bending):
    X0 = helix(20)
    X = deformed(np.random.default_rng(5), X0, 0.3)
    H = structural_density(X, structural_strains(X0, bending), STIFF, bending=bending)[2].reshape(20, 18, 18)
    assert np.array_equal(H, np.swapaxes(H, 1, 2))


def test_section_bending_accepts_five_vectors_and_ignores_r_xx():
    # Backwards compatible layout (r_x, r_y, r_z, r_yx, r_zx): the same W, and g, H restricted to it.
    X0 = helix(8)
    X = deformed(np.random.default_rng(17), X0)
    ref6, ref5 = structural_strains(X0, "section"), structural_strains(X0[:, :5], "section")
    for a, b in zip(ref6, ref5):
        np.testing.assert_array_equal(a, b)
    W6, g6, H6 = structural_density(X, ref6, STIFF, bending="section")
    W5, g5, H5 = structural_density(X[:, :5], ref5, STIFF, bending="section")
    assert g5.shape == (8, 5, 3) and H5.shape == (8, 5, 3, 5, 3)
    np.testing.assert_allclose(W5, W6, rtol=1e-14)
    np.testing.assert_allclose(g5, g6[:, :5], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(H5, H6[:, :5, :, :5], rtol=1e-13, atol=1e-14)
    assert not g6[:, RXX].any() and not H6[:, RXX].any() and not H6[:, :, :, RXX].any()


def test_centreline_bending_requires_r_xx():
    with pytest.raises(ValueError, match=r"\(\.\.\., 6, 3\)"):
        structural_strains(straight(2)[:, :5])
    with pytest.raises(ValueError, match=r"\(\.\.\., 6, 3\)"):
        structural_density(straight(2)[:, :5], tuple(structural_strains(straight(2))), STIFF)
    with pytest.raises(ValueError, match="bending must be"):
        structural_strains(straight(2), bending="frenet")


def test_reference_of_the_other_bending_measure_is_refused():
    X = helix(4)
    with pytest.raises(ValueError, match="reference holds 'section'"):
        structural_density(X, structural_strains(X, "section"), STIFF)
    with pytest.raises(ValueError, match="reference holds 'centreline'"):
        structural_density(X, structural_strains(X), STIFF, bending="section")
    # a plain tuple carries no tag and is taken as given; copies keep the tag
    ref = structural_strains(X)
    assert structural_density(X, tuple(ref), STIFF, order=0).shape == (4,)
    for clone in (copy.deepcopy(ref), pickle.loads(pickle.dumps(ref))):
        assert clone.bending == "centreline" and len(clone) == 3
        np.testing.assert_array_equal(clone[1], ref[1])


@pytest.mark.parametrize("bending", BENDING)
def test_orders_agree_and_leading_dimensions_are_kept(bending):
    X0 = helix(12).reshape(3, 4, 6, 3)
    X = deformed(np.random.default_rng(6), X0)
    ref = structural_strains(X0, bending)
    W0 = structural_density(X, ref, STIFF, order=0, bending=bending)
    W1, g1 = structural_density(X, ref, STIFF, order=1, bending=bending)
    W2, g2, H2 = structural_density(X, ref, STIFF, order=2, bending=bending)
    assert W0.shape == (3, 4) and g2.shape == (3, 4, 6, 3) and H2.shape == (3, 4, 6, 3, 6, 3)
    np.testing.assert_allclose(W0, W2, rtol=1e-14)
    np.testing.assert_allclose(W1, W2, rtol=1e-14)
    np.testing.assert_allclose(g1, g2, rtol=1e-12, atol=1e-14 * np.abs(g2).max())
    flat = structural_density(X.reshape(12, 6, 3), tuple(r.reshape(12, 3) for r in ref), STIFF, bending=bending)
    np.testing.assert_allclose(H2.reshape(12, 6, 3, 6, 3), flat[2], rtol=1e-14)


def test_per_point_stiffness_arrays_broadcast_over_points():
    X0 = straight(6)
    X = deformed(np.random.default_rng(7), X0)
    ref = structural_strains(X0)
    EA = np.linspace(1.0, 6.0, 6)
    W = structural_density(X, ref, StructuralStiffness(EA, 0, 0, 0, 0, 0, 0, 0), only("axial"), order=0)
    np.testing.assert_allclose(W, 0.5 * EA * (structural_strains(X)[0][:, 0] - 1.0) ** 2, rtol=1e-13)


# --- rigid motion and objectivity ---------------------------------------------------------------------

@pytest.mark.parametrize("bending", BENDING)
@pytest.mark.parametrize("reference", REFERENCES)
@pytest.mark.parametrize("angle", [None, np.radians(170.0)], ids=["random", "170deg"])
def test_reference_and_its_rigid_rotations_have_zero_energy_and_gradient(reference, angle, bending):
    X0 = REFERENCES[reference](16)
    ref = structural_strains(X0, bending)
    R = random_rotations(np.random.default_rng(8), 16, angle)
    for X in (X0, rotate(R, X0)):
        W, g, _ = structural_density(X, ref, STIFF, bending=bending)
        np.testing.assert_allclose(W, 0.0, atol=1e-26)
        np.testing.assert_allclose(g, 0.0, atol=1e-13)


@pytest.mark.parametrize("bending", BENDING)
@pytest.mark.parametrize("angle", [None, np.radians(170.0)], ids=["random", "170deg"])
def test_energy_is_objective_and_gradient_turns_with_the_rotation(angle, bending):
    X0 = helix(16)
    X = deformed(np.random.default_rng(9), X0, 0.3)
    ref = structural_strains(X0, bending)
    R = random_rotations(np.random.default_rng(10), 16, angle)
    W, g, H = structural_density(X, ref, STIFF, bending=bending)
    Wr, gr, Hr = structural_density(rotate(R, X), ref, STIFF, bending=bending)
    np.testing.assert_allclose(Wr, W, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(gr, rotate(R, g), atol=1e-12)
    np.testing.assert_allclose(Hr, np.einsum("nai,nviwk,nbk->nvawb", R, H, R), atol=1e-11)
    for a, b in zip(structural_strains(rotate(R, X), bending), structural_strains(X, bending)):
        np.testing.assert_allclose(a, b, atol=1e-13)


# --- known values -------------------------------------------------------------------------------------

@pytest.mark.parametrize("bending", BENDING)
def test_pure_stretch_gives_EA_eps_squared_over_two(bending):
    eps = np.array([-0.2, 0.01, 0.3])
    X = straight(3)
    X[:, 0] = (1.0 + eps)[:, None] * E1
    W = structural_density(X, structural_strains(straight(3), bending), STIFF, order=0, bending=bending)
    np.testing.assert_allclose(W, 0.5 * STIFF.EA * eps**2, rtol=1e-13)


@pytest.mark.parametrize("bending", BENDING)
def test_pure_twist_gives_K1_equal_omega_and_GJ_omega_squared_over_two(bending):
    omega, x = 0.7, np.array([0.0, 0.4, 2.5])
    c, s, z = np.cos(omega * x), np.sin(omega * x), np.zeros_like(x)
    X = np.stack([np.broadcast_to(E1, (3, 3)),
                  np.stack([z, c, s], -1), np.stack([z, -s, c], -1),
                  omega * np.stack([z, -s, c], -1), omega * np.stack([z, -c, -s], -1), np.zeros((3, 3))], axis=1)
    Gamma, K, _ = structural_strains(X, bending)
    np.testing.assert_allclose(K, np.broadcast_to([omega, 0.0, 0.0], K.shape), atol=1e-15)
    W = structural_density(X, structural_strains(straight(3), bending), STIFF, order=0, bending=bending)
    np.testing.assert_allclose(W, 0.5 * STIFF.GJ * omega**2, rtol=1e-13)


@pytest.mark.parametrize("bending", BENDING)
@pytest.mark.parametrize("stretch", [1.0, 1.2])
def test_circular_arc_in_x_y_plane_gives_K3_and_EIz_term(bending, stretch):
    # r(x) = R (sin φ, 1 − cos φ, 0), φ = λ x/R: r_x = λ t, r_xx = λ²/R n with t = (cos φ, sin φ, 0) and
    # n = (−sin φ, cos φ, 0) pointing to the centre. Section r_y = n, r_z = e3 (no shear), r_yx = −λ/R t.
    # The tangent turns about +b_s = e3 at λ/R per unit reference length: K3 = +λ/R when the centre line
    # bends toward +n_s.
    R, lam, x = 1.0 / 0.9, stretch, np.array([0.0, 0.3, 3.0])
    phi = lam * x / R
    c, s, z = np.cos(phi), np.sin(phi), np.zeros_like(x)
    t, n = np.stack([c, s, z], -1), np.stack([-s, c, z], -1)
    X = np.stack([lam * t, n, np.broadcast_to(E3, (3, 3)), -lam / R * t, np.zeros((3, 3)), lam**2 / R * n], axis=1)
    np.testing.assert_allclose(structural_strains(X, bending)[1], np.broadcast_to([0, 0, lam / R], (3, 3)), atol=1e-15)
    W = structural_density(X, structural_strains(straight(3), bending), STIFF, only("bending"), 0, bending)
    np.testing.assert_allclose(W, 0.5 * STIFF.EIz * (lam / R) ** 2, rtol=1e-13)


@pytest.mark.parametrize("bending", BENDING)
def test_circular_arc_in_x_z_plane_gives_K2_and_EIy_term(bending):
    # t = (cos φ, 0, −sin φ), b_s = (sin φ, 0, cos φ), r_y = e2: the centre line bends toward −b_s,
    # r_xx = −κ b_s, the tangent turns about +n_s = e2 and K2 = +κ.
    kappa, x = 0.9, np.array([0.0, 0.3, 3.0])
    c, s, z = np.cos(kappa * x), np.sin(kappa * x), np.zeros_like(x)
    t, b = np.stack([c, z, -s], -1), np.stack([s, z, c], -1)
    X = np.stack([t, np.broadcast_to(E2, (3, 3)), b, np.zeros((3, 3)), kappa * t, -kappa * b], axis=1)
    np.testing.assert_allclose(structural_strains(X, bending)[1], np.broadcast_to([0, kappa, 0], (3, 3)), atol=1e-15)
    W = structural_density(X, structural_strains(straight(3), bending), STIFF, order=0, bending=bending)
    np.testing.assert_allclose(W, 0.5 * STIFF.EIy * kappa**2, rtol=1e-13)


def test_centreline_bending_sees_a_curved_centre_line_with_a_fixed_section():
    # Only r_xx bends: the section measure sees nothing, the centre-line measure κ = r_x × r_xx.
    X = straight(2)
    X[:, RXX] = [0.0, 0.3, -0.2]
    np.testing.assert_allclose(structural_strains(X)[1], [[0.0, 0.2, 0.3]] * 2, atol=1e-15)
    np.testing.assert_allclose(structural_strains(X, "section")[1], 0.0, atol=1e-15)


# --- switches -----------------------------------------------------------------------------------------

def term_energy(name: str, X: np.ndarray, ref, bending: str) -> np.ndarray:
    """The energy of one switch, from the raw measures."""
    (G, K, s), (G0, K0, s0) = structural_strains(X, bending), ref
    dG, dK, ds = G - G0, K - K0, s - s0
    return 0.5 * {
        "axial": STIFF.EA * dG[:, 0] ** 2,
        "shear": STIFF.GAy * dG[:, 1] ** 2 + STIFF.GAz * dG[:, 2] ** 2,
        "torsion": STIFF.GJ * dK[:, 0] ** 2,
        "bending": STIFF.EIy * dK[:, 1] ** 2 + STIFF.EIz * dK[:, 2] ** 2,
        "section": STIFF.EA_sec * (ds[:, 0] ** 2 + ds[:, 1] ** 2) + STIFF.GA_sec * ds[:, 2] ** 2,
    }[name]


@pytest.mark.parametrize("bending", BENDING)
@pytest.mark.parametrize("name", SWITCHES)
def test_each_switch_removes_exactly_its_term(name, bending):
    X0 = helix(10)
    X = deformed(np.random.default_rng(11), X0, 0.3)
    ref = structural_strains(X0, bending)
    full = structural_density(X, ref, STIFF, bending=bending)
    without = structural_density(X, ref, STIFF, StructuralTerms(**{name: False}), bending=bending)
    alone = structural_density(X, ref, STIFF, only(name), bending=bending)
    np.testing.assert_allclose(alone[0], term_energy(name, X, ref, bending), rtol=1e-12)
    assert np.all(alone[0] > 0.0)
    for a, b, c in zip(full, without, alone):
        np.testing.assert_allclose(a - b, c, atol=1e-12 * np.abs(a).max())


@pytest.mark.parametrize("bending", BENDING)
def test_all_terms_off_give_zero_energy_gradient_and_hessian(bending):
    X = deformed(np.random.default_rng(12), straight(4))
    W, g, H = structural_density(X, structural_strains(straight(4), bending), STIFF, only(), bending=bending)
    assert W.shape == (4,) and g.shape == (4, 6, 3) and H.shape == (4, 6, 3, 6, 3)
    assert not W.any() and not g.any() and not H.any()


@pytest.mark.parametrize("bending", BENDING)
@pytest.mark.parametrize("reference", REFERENCES)
@pytest.mark.parametrize("terms, rank", [(StructuralTerms(), 9), (only("axial"), 1), (only("shear"), 2),
                                         (only("torsion"), 1), (only("bending"), 2), (only("section"), 3),
                                         (StructuralTerms(section=False), 6)],
                         ids=["all", "axial", "shear", "torsion", "bending", "section", "no-section"])
def test_hessian_rank_at_reference_equals_number_of_active_measures(reference, terms, rank, bending):
    # W is a sum of squares of the active measures, so at the reference H = Σ k ∇m ∇mᵀ.
    X0 = REFERENCES[reference](6)
    X = rotate(random_rotations(np.random.default_rng(13), 6), X0)
    H = structural_density(X, structural_strains(X0, bending), STIFF, terms, bending=bending)[2].reshape(6, 18, 18)
    eig = np.linalg.eigvalsh(H)
    scale = np.abs(eig).max(axis=1, keepdims=True)
    assert np.all(np.sum(np.abs(eig) > 1e-10 * scale, axis=1) == rank)
    assert np.all(eig > -1e-10 * scale)


@pytest.mark.parametrize("bending", BENDING)
def test_degenerate_section_raises(bending):
    X = straight(2)
    X[1, 2] = X[1, 1]
    with pytest.raises(ValueError, match="degenerate section"):
        structural_density(X, structural_strains(straight(2), bending), STIFF, bending=bending)


def test_degenerate_centre_line_raises():
    X = straight(2)
    X[1, RX] = 0.0
    with pytest.raises(ValueError, match="degenerate centre line"):
        structural_density(X, structural_strains(straight(2)), STIFF)
    # without bending the tangent is never normalised
    structural_density(X, structural_strains(straight(2)), STIFF, StructuralTerms(bending=False))
