"""The block-decoupled dense eigensolve (``modal._block_pencil`` over ``modal.coupling_components``) against the full
dense solve of the same pencil: the same eigenvalues and the same modes (up to sign, and up to rotation inside a
degenerate subspace), on a straight beam along x (which decouples) and an arc (which does not; for the cable, which
takes straight references only, a straight one along a skew axis), for the three element kinds."""
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.solvers import modal

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(width=0.05, height=0.08)          # stocky and not square: no degenerate bending pairs
SQUARE = af.Rectangle(width=0.05, height=0.05)       # the cable's (isotropic bending only): degenerate pairs
#: components of a straight beam along x: axial (with the section stretch of Poisson's coupling), bending in y and in
#: z (with the shear of the section vectors), torsion; the structural model's section stretch is a block of its own
COMPONENTS = {"continuum": 4, "structural": 5, "cable": 3}


def _model(kind: str, shape: str, section=None) -> af.Model:
    """A clamped beam of 6 elements: "straight" along x; "arc" a quarter-ish arc in the x-y plane; "skew" the arc in
    a plane with a skew normal (the cable, which takes straight references only: a straight cable along a skew axis)."""
    section = section or (SQUARE if kind == "cable" else SEC)
    elastic, order = {"continuum": ("continuum", 3), "structural": ("structural", 3),
                      "cable": ("continuum", "cable")}[kind]
    if shape == "straight" or order == "cable":
        end = (1.0, 0, 0) if shape == "straight" else (0.6, 0.48, 0.64)
        beam = af.Beam.straight((0, 0, 0), end, 6, section, MAT, name="b",
                                element="cable" if order == "cable" else None)
    else:
        normal = (0.0, 0.0, 1.0) if shape == "arc" else (0.36, 0.48, 0.8)
        beam = af.Beam.arc((0, 0, 0), 1.0, 0.0, 1.5, 6, section, MAT, normal=normal, name="b", order=order)
    m = af.Model([beam], elastic=elastic)
    m.clamp(beam, "start")
    return m


def _pencil(m: af.Model):
    _, K, M = modal._reduced_dense(m, m.reference_state(), 0.0, m.mass_matrix())
    return K, M, modal._default_shift(K, M)


def _same_modes(lam: np.ndarray, Va: np.ndarray, Vb: np.ndarray, M: np.ndarray) -> None:
    """Va and Vb (M-normalized here) span the same space per cluster of equal eigenvalues: the singular values of
    Va_c^T M Vb_c are all 1 (for a simple eigenvalue: |cos| of the M-angle between the two vectors)."""
    Va = Va / np.sqrt(np.einsum("ik,ik->k", Va, M @ Va))
    Vb = Vb / np.sqrt(np.einsum("ik,ik->k", Vb, M @ Vb))
    edges = np.flatnonzero(np.diff(lam) > 1e-8 * np.abs(lam[1:])) + 1
    for c in np.split(np.arange(lam.size), edges):
        if c[-1] == lam.size - 1:
            continue                 # the last cluster may be cut by k (its partner the (k+1)-th mode): not comparable
        sv = np.linalg.svd(Va[:, c].T @ M @ Vb[:, c], compute_uv=False)
        np.testing.assert_allclose(sv, 1.0, atol=1e-8)


@pytest.mark.parametrize("kind", ["continuum", "structural", "cable"])
@pytest.mark.parametrize("shape", ["straight", "arc", "skew"])
def test_block_solve_equals_the_full_dense_solve(kind, shape):
    if kind == "cable" and shape == "arc":
        pytest.skip("the cable takes straight references only (its skew case is the coupled one)")
    m = _model(kind, shape)
    K, M, s = _pencil(m)
    labels = modal.coupling_components(K, M)
    # along x: axial (with the section stretch of Poisson's coupling), bending in y and in z, torsion; an arc in the
    # x-y plane: in-plane and out-of-plane motion (its plane of symmetry); a skew plane or axis: nothing decouples
    assert np.unique(labels).size == {"straight": COMPONENTS[kind], "arc": 2, "skew": 1}[shape]
    k = 12
    lam_f, V_f = modal._dense_pencil(K, M, k, s)
    lam_b, V_b = modal._block_pencil(K, M, k, s, labels)
    assert lam_b.size == lam_f.size == k
    # LAPACK solves for mu = 1/(lam - sigma); its backward stability bounds the error of every mu by about n eps
    # max(mu) (so the relative error of lam_j grows as lam_j / lam_1: 1e-12 at the 9th mode of the cable); both
    # solves agree to that, and the lowest eigenvalue to 1e-12 relative
    mu_f, mu_b = 1.0 / (lam_f - s), 1.0 / (lam_b - s)
    np.testing.assert_allclose(mu_b, mu_f, rtol=0.0, atol=1e-12 * mu_f[0])
    assert abs(lam_b[0] / lam_f[0] - 1.0) < 1e-12
    _same_modes(lam_f, V_f, V_b, M)
    # the block solve's modes are eigenvectors of the full pencil, not only of their block
    res = K @ V_b - (M @ V_b) * lam_b
    assert np.max(np.linalg.norm(res, axis=0) / np.linalg.norm(K @ V_b, axis=0)) < 1e-10


def test_square_section_solves_identical_blocks_once_and_keeps_degenerate_pairs(monkeypatch):
    """Square section: bending in y and z have identical blocks (one solve, equal eigenvalues), the axial block of the
    slender cable holds none of the lowest 8 (its K - tau M is positive definite: not solved), and the full solve's
    pairs span the same planes."""
    m = _model("cable", "straight", af.Rectangle(0.002, 0.002))
    K, M, s = _pencil(m)
    sizes = []
    solve = modal._dense_pencil
    monkeypatch.setattr(modal, "_dense_pencil", lambda K, M, k, sigma: sizes.append(K.shape[0]) or solve(K, M, k, sigma))
    lam_b, V_b = modal._block_pencil(K, M, 8, s)
    monkeypatch.undo()
    assert sizes == [12]           # one bending block: r.y and r_x.y of 7 nodes, the clamped root's two fixed
    lam_f, V_f = modal._dense_pencil(K, M, 8, s)
    np.testing.assert_allclose(1.0 / (lam_b - s), 1.0 / (lam_f - s), rtol=0.0, atol=1e-12 / (lam_f[0] - s))
    assert np.all(lam_b[0::2] == lam_b[1::2])               # exact pairs from one solve
    _same_modes(lam_b, V_f, V_b, M)
    res = modal.solve_modes(m, k=8)
    assert res.kind == ["bending-y", "bending-z"] * 4 or res.kind == ["bending-z", "bending-y"] * 4


def test_coupling_components_cut_round_off_and_keep_real_coupling():
    """Entries at or below eps max|A| are round-off (LAPACK's backward error is of that order); anything above
    couples."""
    eps = np.finfo(float).eps
    rng = np.random.default_rng(1)
    A = np.zeros((6, 6))
    for blk in ([0, 3, 4], [1, 5], [2]):
        B = rng.standard_normal((len(blk), len(blk)))
        A[np.ix_(blk, blk)] = B @ B.T + 3.0 * np.eye(len(blk))
    scale = np.max(np.abs(A))
    A[0, 1] = A[1, 0] = 0.5 * eps * scale                   # round-off level: no coupling
    lab = modal.coupling_components(A, np.eye(6))
    assert lab.tolist() == [0, 1, 2, 0, 0, 1]
    A[0, 1] = A[1, 0] = 4.0 * eps * scale                   # above: joins {0, 3, 4} and {1, 5}
    assert modal.coupling_components(A, np.eye(6)).tolist() == [0, 0, 2, 0, 0, 0]
    M = np.eye(6)
    M[2, 5] = M[5, 2] = 0.1                                 # the mass couples as well
    assert modal.coupling_components(A, M).tolist() == [0, 0, 0, 0, 0, 0]
