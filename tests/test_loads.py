"""Tests of the generalized external forces: gravity, line loads, point forces and point moments."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import ancf_fem as af
from ancf_fem.fe.element import scalar_columns
from forms.loads import point_moment

RHO = 7850.0
MAT = af.Material(E=2.1e11, nu=0.3, rho=RHO)
SEC = af.Rectangle(width=0.02, height=0.01)
G = np.array([0.3, -1.2, -9.81])


def _oblique_beam(elements=4, nodes=(0.0, 0.1, 0.45, 0.7, 1.0)):
    return af.Beam.straight(start=(0.1, 0.2, -0.3), end=(0.8, -0.5, 0.4), elements=elements, section=SEC,
                            material=MAT, name="arm", nodes=list(nodes))


def _r_sum(model, f):
    """Sum of a generalized force over the r coordinates of all nodes (its work in a unit translation)."""
    return f.reshape(-1, 4, 3)[:, 0].sum(axis=0)


def _polynomial_increment(beam, seed):
    """A virtual displacement field: cubic in s for the centre line, linear for r_y and r_z; returns the nodal
    increment and a function giving delta r(s, y, z) analytically."""
    c = np.random.default_rng(seed).standard_normal((8, 3))

    def d0(s):
        return c[0] + c[1] * s + c[2] * s**2 + c[3] * s**3

    def d0x(s):
        return c[1] + 2 * c[2] * s + 3 * c[3] * s**2

    def dy(s):
        return c[4] + c[5] * s

    def dz(s):
        return c[6] + c[7] * s

    s = beam.s_nodes
    dq = np.stack([np.array([d0(x), d0x(x), dy(x), dz(x)]) for x in s]).reshape(-1)
    return dq, lambda s, y, z: d0(s) + y * dy(s) + z * dz(s)


def test_gravity_total_force_is_rho_A_L_g_on_the_r_coordinates():
    beam = _oblique_beam()
    model = af.Model([beam])
    model.gravity(G)
    f = model.dead_load()
    np.testing.assert_allclose(_r_sum(model, f), RHO * SEC.area * beam.length * G, rtol=1e-13)


def test_gravity_on_one_element_gives_consistent_hermite_nodal_forces():
    """q = rho A g: r gets qL/2 at both nodes, r_x gets +qL^2/12 and -qL^2/12, r_y and r_z nothing."""
    L = 0.8
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), 1, SEC, MAT)
    model = af.Model([beam])
    model.gravity(G)
    f = model.dead_load().reshape(2, 4, 3)
    q = RHO * SEC.area * G
    np.testing.assert_allclose(f[:, 0], [q * L / 2, q * L / 2], rtol=1e-13)
    np.testing.assert_allclose(f[:, 1], [q * L**2 / 12, -q * L**2 / 12], rtol=1e-13)
    assert np.abs(f[:, 2:]).max() < 1e-15 * np.abs(f).max()


def test_gravity_force_equals_mass_matrix_times_uniform_acceleration_for_a_curved_beam():
    """int rho g . delta r dV = delta q^T M a_g, a_g the state with r = g at every node and zero gradients."""
    arc = af.Beam.arc(center=(0, 0, 0), radius=0.7, start_angle=0.2, angle=2.0, elements=5, section=SEC,
                      material=MAT, normal=(0.3, 0.1, 1.0))
    model = af.Model([arc])
    model.gravity(G)
    a = np.zeros(model.n)
    a.reshape(-1, 4, 3)[:, 0] = G
    f = model.dead_load()
    np.testing.assert_allclose(f, model.mass_matrix() @ a, rtol=0, atol=1e-13 * np.abs(f).max())


def test_line_load_total_force_is_q_L_on_the_r_coordinates():
    beam = _oblique_beam()
    model = af.Model([beam])
    q = np.array([1.5, -2.0, 0.25])
    model.line_load(beam, q)
    np.testing.assert_allclose(_r_sum(model, model.dead_load()), q * beam.length, rtol=1e-13)


@pytest.mark.parametrize("where, y, z", [(0.3, 0.007, -0.004), ("end", -0.01, 0.005), (0.45, 0.0, 0.0),
                                         (0.0, 0.01, 0.005)])
def test_point_force_does_virtual_work_F_dot_delta_r_at_its_material_point(where, y, z):
    beam = _oblique_beam()
    model = af.Model([beam])
    F = np.array([12.0, -3.0, 7.5])
    model.force(beam, where, F, y=y, z=z)
    f = model.dead_load()
    s = beam.arc_length(where)
    for seed in (1, 2, 3):
        dq, delta_r = _polynomial_increment(beam, seed)
        assert f @ dq == pytest.approx(F @ delta_r(s, y, z), rel=1e-12)


def test_point_forces_and_gravity_superpose():
    beam = _oblique_beam()
    parts = []
    for k in range(3):
        m = af.Model([beam])
        if k in (0, 2):
            m.force(beam, 0.3, (1.0, 2.0, 3.0), y=0.005)
        if k in (1, 2):
            m.gravity(G)
        parts.append(m.dead_load())
    np.testing.assert_allclose(parts[2], parts[0] + parts[1], rtol=0, atol=1e-14 * np.abs(parts[2]).max())


def _moment_inputs(beam, s, q_beam):
    dofs, N = beam.shape_at(s, 0)
    _, dN = beam.shape_at(s, 1)
    return N[0], dN[0], q_beam[dofs[0]].reshape(8, 3)


@pytest.mark.parametrize("s", [0.3, 0.45, 1.0])
def test_point_moment_jacobian_equals_finite_differences_of_its_force(s):
    beam = _oblique_beam()
    q = beam.reference_state() + 0.05 * np.random.default_rng(5).standard_normal(beam.ndofs)
    M = np.array([0.8, -1.5, 2.2])
    N, dN, qe = _moment_inputs(beam, s, q)
    cols = scalar_columns()
    _, J = point_moment(M, N, dN, cols, qe)
    h = 1e-7
    fd = np.zeros((24, 24))
    for j in range(24):
        e = np.zeros(24)
        e[j] = h
        Qp, _ = point_moment(M, N, dN, cols, qe + e.reshape(8, 3))
        Qm, _ = point_moment(M, N, dN, cols, qe - e.reshape(8, 3))
        fd[:, j] = (Qp - Qm).ravel() / (2 * h)
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-7 * np.abs(J).max())


def test_model_external_force_jacobian_equals_finite_differences(load_jacobian):
    beam = _oblique_beam()
    model = af.Model([beam])
    model.moment(beam, 0.3, (0.8, -1.5, 2.2))
    model.moment(beam, "end", (0.0, 2.0, 0.0))
    model.force(beam, 0.45, (1.0, 2.0, 3.0))
    q = model.reference_state() + 0.05 * np.random.default_rng(6).standard_normal(model.n)
    J, fd = load_jacobian(model, q)
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-7 * np.abs(J).max())


@pytest.mark.parametrize("where", [0.3, 0.45, "end"])
@pytest.mark.parametrize("deformed", [False, True], ids=["reference", "deformed"])
def test_moment_does_virtual_work_M_dot_delta_theta_in_a_rigid_rotation(where, deformed):
    beam = _oblique_beam()
    model = af.Model([beam])
    Mvec = np.array([0.8, -1.5, 2.2])
    model.moment(beam, where, Mvec)
    q = model.reference_state()
    if deformed:
        q = q + 0.05 * np.random.default_rng(7).standard_normal(model.n)
        q = (q.reshape(-1, 3) @ Rotation.from_rotvec([0.4, 1.0, -0.3]).as_matrix().T).reshape(-1)
    f = model.external_force(q)
    for dtheta in np.eye(3).tolist() + [[0.3, -0.7, 0.2]]:
        dtheta = np.asarray(dtheta)
        dq = np.cross(dtheta, q.reshape(-1, 3)).reshape(-1)     # spin of every nodal vector
        assert f @ dq == pytest.approx(Mvec @ dtheta, rel=1e-10, abs=1e-12 * np.linalg.norm(Mvec))
    # a moment does no work in a rigid translation
    for t in np.eye(3):
        dq = np.zeros(model.n)
        dq.reshape(-1, 4, 3)[:, 0] = t
        assert abs(f @ dq) < 1e-10 * np.linalg.norm(Mvec)


def test_moment_work_in_a_small_finite_rotation_approaches_M_dot_theta():
    beam = _oblique_beam()
    model = af.Model([beam])
    Mvec = np.array([0.0, 3.0, -1.0])
    model.moment(beam, "end", Mvec)
    q0 = model.reference_state()
    f = model.external_force(q0)
    theta = 1e-6 * np.array([0.2, 0.5, -0.9])
    R = Rotation.from_rotvec(theta).as_matrix()
    dq = (q0.reshape(-1, 3) @ R.T).reshape(-1) - q0
    assert f @ dq == pytest.approx(Mvec @ theta, rel=1e-5)
