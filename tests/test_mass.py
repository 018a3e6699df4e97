"""Tests of the constant mass matrix (eqs. 24-26): Hermite closed forms, rotary terms, rigid-body inertia."""
import numpy as np
import pytest

import ancf_fem as af

RHO = 7850.0
MAT = af.Material(E=2.1e11, nu=0.3, rho=RHO)


def _one_element(L, section):
    beam = af.Beam.straight(start=(0.3, -0.2, 0.5), end=(0.3 + L, -0.2, 0.5), elements=1, section=section,
                            material=MAT, name="e")
    return beam, af.Model([beam])


def _block(M, a, b):
    """The (3 x 3) block of nodal vector (node, kind) a against b."""
    i = 12 * a[0] + 3 * a[1] + np.arange(3)
    j = 12 * b[0] + 3 * b[1] + np.arange(3)
    return M[np.ix_(i, j)]


def _translation(model, t):
    """Rigid translation t as a state increment: t on every r, zero on every gradient."""
    v = np.zeros(model.n)
    v.reshape(-1, 4, 3)[:, 0] = t
    return v


def _rotation_rate(q, w):
    """Nodal velocities of a rigid rotation with rate w about the origin: w x (every nodal vector)."""
    return np.cross(w, q.reshape(-1, 3)).reshape(-1)


@pytest.mark.parametrize("L", [1.0, 0.7])
def test_centre_line_block_is_hermite_mass_times_identity(L):
    sec = af.Rectangle(width=0.1, height=0.1)
    _, model = _one_element(L, sec)
    M = model.mass_matrix().toarray()
    m = RHO * sec.area * L
    H = np.array([[13 * m / 35, 11 * m * L / 210, 9 * m / 70, -13 * m * L / 420],
                  [11 * m * L / 210, m * L**2 / 105, 13 * m * L / 420, -m * L**2 / 140],
                  [9 * m / 70, 13 * m * L / 420, 13 * m / 35, -11 * m * L / 210],
                  [-13 * m * L / 420, -m * L**2 / 140, -11 * m * L / 210, m * L**2 / 105]])
    idx = np.concatenate([np.arange(0, 6), np.arange(12, 18)])   # r_A, r_xA, r_B, r_xB
    np.testing.assert_allclose(M[np.ix_(idx, idx)], np.kron(H, np.eye(3)), rtol=1e-13, atol=1e-13 * m)


@pytest.mark.parametrize("width, height", [(0.1, 0.1), (0.1, 0.04)])
def test_section_blocks_carry_rotary_inertia_rho_I_L_over_3_and_6(width, height):
    L = 1.0
    sec = af.Rectangle(width=width, height=height)
    _, model = _one_element(L, sec)
    M = model.mass_matrix().toarray()
    Iyy_dA = width**3 * height / 12.0      # int y^2 dA (y along the width): sec.Iz
    Izz_dA = width * height**3 / 12.0      # int z^2 dA: sec.Iy
    assert Iyy_dA == pytest.approx(sec.Iz) and Izz_dA == pytest.approx(sec.Iy)
    I3 = np.eye(3)
    for kind, I in ((2, Iyy_dA), (3, Izz_dA)):
        np.testing.assert_allclose(_block(M, (0, kind), (0, kind)), RHO * I * L / 3 * I3, rtol=1e-13)
        np.testing.assert_allclose(_block(M, (1, kind), (1, kind)), RHO * I * L / 3 * I3, rtol=1e-13)
        np.testing.assert_allclose(_block(M, (0, kind), (1, kind)), RHO * I * L / 6 * I3, rtol=1e-13)
    # first moments and the product moment vanish: no coupling of r0 with r_y, r_z, nor r_y with r_z
    scale = np.abs(M).max()
    for a in (0, 1):
        for b in (0, 1):
            for k0 in (0, 1):
                for k1 in (2, 3):
                    assert np.abs(_block(M, (a, k0), (b, k1))).max() < 1e-14 * scale
            assert np.abs(_block(M, (a, 2), (b, 3))).max() < 1e-14 * scale


def test_mass_matrix_without_rotary_inertia_loses_exactly_the_section_terms():
    sec = af.Rectangle(width=0.1, height=0.04)
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 3, sec, MAT, nodes=[0.0, 0.2, 0.6, 1.0])
    model = af.Model([beam])
    M = model.mass_matrix().toarray()
    M0 = model.mass_matrix(rotary=False).toarray()
    kinds = np.tile(np.repeat(np.arange(4), 3), beam.nodes)
    centre = kinds < 2
    section = ~centre
    np.testing.assert_allclose(M0[np.ix_(centre, centre)], M[np.ix_(centre, centre)], rtol=1e-14, atol=0)
    assert np.all(M0[section] == 0.0) and np.all(M0[:, section] == 0.0)
    # what was lost is exactly the rotary part (with a y, z-independent J0 it has no coupling to r0)
    diff = M - M0
    assert np.abs(diff[np.ix_(centre, centre)]).max() == 0.0
    assert np.abs(diff[np.ix_(section, section)]).max() > 0.0
    # ... and the model switch gives the same as the keyword
    np.testing.assert_allclose(af.Model([beam], rotary_inertia=False).mass_matrix().toarray(), M0, rtol=0, atol=0)


def test_mass_matrix_is_symmetric_positive_definite():
    sec = af.Rectangle(width=0.02, height=0.01)
    beam = af.Beam.arc(center=(0, 0, 0), radius=2.0, start_angle=0.3, angle=1.2, elements=4, section=sec,
                       material=MAT)
    M = af.Model([beam]).mass_matrix().toarray()
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-15 * np.abs(M).max())
    lam = np.linalg.eigvalsh(M)
    assert lam.min() > 0.0
    np.linalg.cholesky(M)


@pytest.mark.parametrize("direction", [(1, 0, 0), (0, 0, 1), (0.3, -0.5, 0.8)])
def test_rigid_translation_gives_total_mass_rho_A_L(direction):
    sec = af.Rectangle(width=0.02, height=0.01)
    beam = af.Beam.straight((0.1, 0.2, 0.3), (0.9, -0.4, 0.8), 5, sec, MAT,
                            nodes=[0.0, 0.05, 0.3, 0.5, 0.85, 1.0])
    model = af.Model([beam])
    t = np.asarray(direction, float) / np.linalg.norm(direction)
    v = _translation(model, t)
    mass = v @ model.mass_matrix() @ v
    assert mass == pytest.approx(RHO * sec.area * beam.length, rel=1e-13)


def _discretized_volume(beam, section):
    """int det J0 dV of the interpolated reference geometry, by an independent Gauss rule."""
    x, w = np.polynomial.legendre.leggauss(8)
    ys, zs, ws = section.rule(4)
    q0 = beam.reference_state()
    vol = 0.0
    for e in range(beam.elements):
        a, b = beam.s_nodes[e], beam.s_nodes[e + 1]
        s = a + 0.5 * (b - a) * (x + 1)
        f0, f1 = beam.field(q0, s, 0), beam.field(q0, s, 1)
        for y, z, wa in zip(ys, zs, ws):
            J = np.stack([f1["r"] + y * f1["r_y"] + z * f1["r_z"], f0["r_y"], f0["r_z"]], axis=-1)
            vol += 0.5 * (b - a) * wa * np.sum(w * np.linalg.det(J))
    return vol


def test_arc_mass_is_rho_times_the_discretized_volume_and_converges_to_rho_A_arc_length():
    """The mass matrix takes no state; for a curved beam t^T M t is rho times the volume of the interpolated
    reference geometry (det J0), which converges to rho A L at second order (the section vectors r_y, r_z
    are interpolated linearly between unit nodal vectors, so they shrink between the nodes)."""
    sec = af.Rectangle(width=0.02, height=0.01)
    errors = []
    for n in (4, 8, 16):
        arc = af.Beam.arc(center=(0, 0, 0), radius=100.0, start_angle=0.0, angle=0.785398, elements=n,
                          section=sec, material=MAT, normal=(0, 0, 1))
        model = af.Model([arc])
        M = model.mass_matrix()
        for t in ((1.0, 0, 0), (0, 0.6, 0.8)):
            v = _translation(model, np.array(t))
            mass = v @ M @ v
            assert mass == pytest.approx(RHO * _discretized_volume(arc, sec), rel=1e-12)
        errors.append(abs(mass / (RHO * sec.area * arc.length) - 1.0))
    assert errors[-1] < 3e-4
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(rates, 2.0, atol=0.05)


def test_kinetic_energy_of_spin_about_the_beam_axis_is_half_rho_Ip_L_omega_squared():
    sec = af.Rectangle(width=0.04, height=0.01)
    L, omega = 1.3, 2.5
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), 4, sec, MAT)
    model = af.Model([beam])
    qdot = _rotation_rate(model.reference_state(), np.array([omega, 0.0, 0.0]))
    T = 0.5 * qdot @ model.mass_matrix() @ qdot
    assert T == pytest.approx(0.5 * RHO * sec.Ip * L * omega**2, rel=1e-13)
    # without rotary inertia the spin carries no kinetic energy at all
    assert qdot @ model.mass_matrix(rotary=False) @ qdot == pytest.approx(0.0, abs=1e-12 * T)


def test_kinetic_energy_of_any_rigid_rotation_matches_the_inertia_tensor():
    """Beam along x from the origin: Theta = rho diag(Ip L, A L^3/3 + Iy L, A L^3/3 + Iz L)."""
    sec = af.Rectangle(width=0.04, height=0.01)
    L = 1.3
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), 3, sec, MAT, nodes=[0.0, 0.15, 0.7, 1.0])
    model = af.Model([beam])
    M = model.mass_matrix()
    A = sec.area
    Theta = RHO * np.diag([sec.Ip * L, A * L**3 / 3 + sec.Iy * L, A * L**3 / 3 + sec.Iz * L])
    for w in (np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]), np.array([0.4, -1.1, 0.7])):
        qdot = _rotation_rate(model.reference_state(), w)
        assert 0.5 * qdot @ M @ qdot == pytest.approx(0.5 * w @ Theta @ w, rel=1e-12)


def _skfem_mass(model, beam, translational=True, rotary=True):
    """The reference: the scikit-fem bilinear form ``forms.mass.mass`` assembled on the beam's basis."""
    from skfem import asm

    from forms.mass import mass, section_inertia
    d = model.discretization(beam)
    m = section_inertia(d.basis.interpolate(beam.reference_state()), beam.section, beam.material.rho)
    return asm(mass(translational=translational, rotary=rotary), d.basis, inertia=m).toarray()


@pytest.mark.parametrize("shape", ["straight", "arc", "quintic"])
def test_model_mass_equals_the_scikit_fem_mass_form(shape):
    """Model.mass_matrix (the contraction ``forms.mass.mass_blocks``) is the scikit-fem form to round-off, for
    every combination of the eq. 26 terms, on a straight beam with uneven elements, an arc (det J0 varies over the
    section) and the quintic element."""
    sec = af.Rectangle(width=0.03, height=0.01)
    if shape == "arc":
        beam = af.Beam.arc(center=(0, 0, 0), radius=0.8, start_angle=0.2, angle=1.4, elements=3, section=sec,
                           material=MAT, normal=(0.3, 0.1, 1.0))
    else:
        beam = af.Beam.straight((0.1, 0.2, 0.3), (0.9, -0.4, 0.8), 3, sec, MAT, nodes=[0.0, 0.2, 0.7, 1.0],
                                element="quintic" if shape == "quintic" else None)
    model = af.Model([beam])
    for translational, rotary in ((True, True), (True, False), (False, True)):
        ref = _skfem_mass(model, beam, translational, rotary)
        M = model.mass_matrix(rotary=rotary, translational=translational).toarray()
        assert np.abs(ref).max() > 0.0
        np.testing.assert_allclose(M, ref, rtol=0, atol=1e-14 * np.abs(ref).max())
        assert np.array_equal(M, M.T)          # exactly symmetric, as the form (stiff section modes see round-off)
