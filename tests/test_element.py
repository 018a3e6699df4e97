"""Tests of the 24-coordinate element in scikit-fem: DOF layout, interpolation, continuity, length scaling."""
import numpy as np
import pytest
import skfem
from skfem import BilinearForm, asm

import ancf_fem as af
from ancf_fem.fe.element import NODAL_VECTORS, ElementBeam3243, scalar_shape

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(width=0.02, height=0.01)
FRACTIONS = [0.0, 0.1, 0.45, 1.0]  # unequal element lengths 0.1, 0.35, 0.55 (times L)


def _cubic(s):
    """An analytic cubic centre line r(s) (m, 3), its first and second derivatives."""
    s = np.asarray(s, dtype=float)[:, None]
    a0, a1 = np.array([0.3, -1.2, 0.7]), np.array([1.1, 0.4, -0.6])
    a2, a3 = np.array([-0.8, 2.5, 0.9]), np.array([1.7, -0.9, 1.3])
    r = a0 + a1 * s + a2 * s**2 + a3 * s**3
    d1 = a1 + 2 * a2 * s + 3 * a3 * s**2
    d2 = 2 * a2 + 6 * a3 * s
    return r, d1, d2


def _linear(s, c0, c1):
    s = np.asarray(s, dtype=float)[:, None]
    return np.asarray(c0) + np.asarray(c1) * s


RY0, RY1 = np.array([0.1, 0.9, -0.2]), np.array([0.5, -0.3, 0.8])
RZ0, RZ1 = np.array([-0.4, 0.2, 1.1]), np.array([0.6, 0.7, -0.5])


def _polynomial_state(beam):
    """Nodal coordinates sampled from the cubic r(s) and the linear r_y(s), r_z(s)."""
    s = beam.s_nodes
    r, d1, _ = _cubic(s)
    return np.concatenate([r, d1, _linear(s, RY0, RY1), _linear(s, RZ0, RZ1)], axis=1).reshape(-1)


@pytest.fixture(params=[1.0, 2.7], ids=["L1", "L2.7"])
def unequal_beam(request):
    L = request.param
    return af.Beam.straight(start=(0, 0, 0), end=(L, 0, 0), elements=3, section=SEC, material=MAT,
                            name="arm", nodes=FRACTIONS)


def test_element_declares_twelve_nodal_dofs_on_a_line():
    e = ElementBeam3243()
    assert e.nodal_dofs == 12
    assert e.refdom is skfem.refdom.RefLine
    assert len(e.dofnames) == 12
    assert e.dofnames[:3] == ["r^1", "r^2", "r^3"] and e.dofnames[9:] == ["r_z^1", "r_z^2", "r_z^3"]


def test_global_dof_of_coordinate_k_of_node_n_is_12n_plus_k(unequal_beam):
    model = af.Model([unequal_beam])
    basis = model.discretization(unequal_beam).basis
    ed = basis.element_dofs                      # (24, nel)
    t = unequal_beam.mesh().t
    for e in range(unequal_beam.elements):
        for a in range(2):
            n = int(t[a, e])
            expect = 12 * n + np.arange(12)
            np.testing.assert_array_equal(ed[12 * a:12 * a + 12, e], expect)
            d = model.dofs(unequal_beam, n)
            np.testing.assert_array_equal(np.concatenate([d[v] for v in NODAL_VECTORS]), expect)


def test_model_dofs_of_second_beam_are_offset_by_the_first_beams_coordinates():
    a = af.Beam.straight((0, 0, 0), (1, 0, 0), 3, SEC, MAT, name="a")
    b = af.Beam.straight((0, 1, 0), (1, 1, 0), 2, SEC, MAT, name="b")
    model = af.Model([a, b])
    assert model.n == 12 * (4 + 3)
    for n in range(b.nodes):
        d = model.dofs(b, n)
        for k, v in enumerate(NODAL_VECTORS):
            np.testing.assert_array_equal(d[v], 48 + 12 * n + 3 * k + np.arange(3))
    # 'start', 'end' and arc lengths name the same nodes as indices
    np.testing.assert_array_equal(model.dofs(b, "end")["r_y"], model.dofs(b, 2)["r_y"])
    np.testing.assert_array_equal(model.dofs(b, 0.5)["r_x"], model.dofs(b, 1)["r_x"])
    np.testing.assert_array_equal(model.dofs("a", "start")["r"], [0, 1, 2])


def test_vector_index_is_12_node_plus_3_kind_plus_component():
    for node in (0, 1, 7):
        for k, v in enumerate(NODAL_VECTORS):
            np.testing.assert_array_equal(af.vector_index(node, v), [12 * node + 3 * k + c for c in range(3)])
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 4, SEC, MAT)
    model = af.Model([beam])
    for n in range(beam.nodes):
        for v in NODAL_VECTORS:
            np.testing.assert_array_equal(af.vector_index(n, v), model.dofs(beam, n)[v])


def test_vector_index_rejects_unknown_vector_name():
    with pytest.raises(ValueError, match="r_w"):
        af.vector_index(0, "r_w")


def test_beam_field_reproduces_cubic_centre_line_and_its_gradient_on_unequal_elements(unequal_beam):
    q = _polynomial_state(unequal_beam)
    s = np.linspace(0.0, unequal_beam.length, 157)
    r, d1, d2 = _cubic(s)
    f0 = unequal_beam.field(q, s, order=0)
    f1 = unequal_beam.field(q, s, order=1)
    f2 = unequal_beam.field(q, s, order=2)
    np.testing.assert_allclose(f0["r"], r, rtol=0, atol=1e-12 * np.abs(r).max())
    np.testing.assert_allclose(f1["r"], d1, rtol=0, atol=1e-12 * np.abs(d1).max())
    np.testing.assert_allclose(f2["r"], d2, rtol=0, atol=1e-11 * np.abs(d2).max())
    np.testing.assert_allclose(f0["r_y"], _linear(s, RY0, RY1), rtol=0, atol=1e-12)
    np.testing.assert_allclose(f0["r_z"], _linear(s, RZ0, RZ1), rtol=0, atol=1e-12)
    np.testing.assert_allclose(f1["r_y"], np.broadcast_to(RY1, (s.size, 3)), rtol=0, atol=1e-11)
    np.testing.assert_allclose(f1["r_z"], np.broadcast_to(RZ1, (s.size, 3)), rtol=0, atol=1e-11)


def test_scikit_fem_basis_reproduces_cubic_field_value_gradient_and_hessian(unequal_beam):
    q = _polynomial_state(unequal_beam)
    xq = np.array([[0.03, 0.27, 0.5, 0.81, 0.99]])
    basis = skfem.CellBasis(unequal_beam.mesh(), ElementBeam3243(), quadrature=(xq, np.full(5, 0.2)),
                            disable_doflocs=True)
    u = basis.interpolate(q)
    s = np.asarray(basis.global_coordinates())[0]                    # (nel, nq) arc lengths
    r, d1, d2 = (a.reshape(s.shape + (3,)) for a in _cubic(s.ravel()))
    np.testing.assert_allclose(np.moveaxis(np.asarray(u)[:, 0], 0, -1), r, atol=1e-12 * np.abs(r).max())
    np.testing.assert_allclose(np.moveaxis(u.grad[:, 0, 0], 0, -1), d1, atol=1e-12 * np.abs(d1).max())
    np.testing.assert_allclose(np.moveaxis(u.hess[:, 0, 0, 0], 0, -1), d2, atol=1e-11 * np.abs(d2).max())
    ry = _linear(s.ravel(), RY0, RY1).reshape(s.shape + (3,))
    rz = _linear(s.ravel(), RZ0, RZ1).reshape(s.shape + (3,))
    np.testing.assert_allclose(np.moveaxis(np.asarray(u)[:, 1], 0, -1), ry, atol=1e-12)
    np.testing.assert_allclose(np.moveaxis(np.asarray(u)[:, 2], 0, -1), rz, atol=1e-12)
    np.testing.assert_allclose(np.moveaxis(u.grad[:, 1, 0], 0, -1), np.broadcast_to(RY1, ry.shape), atol=1e-11)


def test_nodal_values_are_interpolated_and_continuous_across_nodes(unequal_beam):
    """Evaluated at xi = 1 of element e and at xi = 0 of element e + 1, the field gives exactly the nodal
    r, r_x (the x-derivative), r_y and r_z, for arbitrary nodal values."""
    rng = np.random.default_rng(3)
    q = rng.standard_normal(unequal_beam.ndofs)
    basis = skfem.CellBasis(unequal_beam.mesh(), ElementBeam3243(),
                            quadrature=(np.array([[0.0, 1.0]]), np.array([0.5, 0.5])), disable_doflocs=True)
    u = basis.interpolate(q)
    nodal = q.reshape(unequal_beam.nodes, 4, 3)
    got = {"r": np.asarray(u)[:, 0], "r_x": u.grad[:, 0, 0], "r_y": np.asarray(u)[:, 1], "r_z": np.asarray(u)[:, 2]}
    for k, v in enumerate(NODAL_VECTORS):
        left = got[v][:, :, 0].T      # (nel, 3) at the start node of each element
        right = got[v][:, :, 1].T     # at the end node
        np.testing.assert_allclose(left, nodal[:-1, k], atol=1e-13, err_msg=v)
        np.testing.assert_allclose(right, nodal[1:, k], atol=1e-13, err_msg=v)
        # continuity: end of element e equals start of element e + 1
        np.testing.assert_allclose(right[:-1], left[1:], atol=1e-13, err_msg=v)
    # the second derivative is not continuous in general (a check that the comparison can fail)
    h = u.hess[:, 0, 0, 0]
    assert np.max(np.abs(h[:, :-1, 1] - h[:, 1:, 0])) > 1e-3


def test_beam_field_is_continuous_at_interior_nodes():
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 3, SEC, MAT, nodes=FRACTIONS)
    q = np.random.default_rng(4).standard_normal(beam.ndofs)
    for sn in beam.s_nodes[1:-1]:
        eps = 1e-12
        for order in (0, 1):
            lo, hi = beam.field(q, [sn - eps], order), beam.field(q, [sn + eps], order)
            for key in ("r", "r_y", "r_z") if order == 0 else ("r",):
                np.testing.assert_allclose(lo[key], hi[key], atol=1e-8)
    # the curvature jumps at a node for general nodal values (so the comparison can fail)
    lo, hi = beam.field(q, [beam.s_nodes[1] - 1e-12], 2), beam.field(q, [beam.s_nodes[1] + 1e-12], 2)
    assert np.max(np.abs(lo["r"] - hi["r"])) > 1e-3


def test_shape_functions_form_partition_of_unity_for_position_and_section_vectors():
    xi = np.linspace(0.0, 1.0, 11)
    for l in (0.1, 1.0, 3.3):
        N = scalar_shape(xi, l, 0)
        # Hermite position functions (s = 0, 4) and the linear ones (s = 2, 6) each sum to 1
        np.testing.assert_allclose(N[0] + N[4], 1.0, atol=1e-15)
        np.testing.assert_allclose(N[2] + N[6], 1.0, atol=1e-15)
        np.testing.assert_allclose(N[3], N[2], atol=0)
        # the slope functions carry the length, so that r = x, r_x = 1 reproduces x exactly
        np.testing.assert_allclose(N[4] * l + N[1] + N[5], xi * l, atol=1e-14)


@pytest.mark.parametrize("L", [1.0, 0.37])
def test_element_hessian_gives_closed_form_hermite_bending_matrix(L):
    """int r0''(u) . r0''(v) dx on one element = (1/L^3)[[12, 6L, -12, 6L], [6L, 4L^2, -6L, 2L^2], ...] (x) I3."""
    beam = af.Beam.straight((0.4, -0.2, 0.1), (0.4 + L, -0.2, 0.1), 1, SEC, MAT)
    x, w = np.polynomial.legendre.leggauss(4)
    basis = skfem.CellBasis(beam.mesh(), ElementBeam3243(), quadrature=(0.5 * (x[None] + 1), 0.5 * w),
                            disable_doflocs=True)

    @BilinearForm
    def bend(u, v, w_):
        return np.sum(u.hess[:, 0, 0, 0] * v.hess[:, 0, 0, 0], axis=0)

    K = asm(bend, basis).toarray()
    H = np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                  [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L**2, -6 * L, 4 * L**2]]) / L**3
    idx = np.concatenate([np.arange(0, 6), np.arange(12, 18)])   # r, r_x of both nodes
    np.testing.assert_allclose(K[np.ix_(idx, idx)], np.kron(H, np.eye(3)), rtol=1e-12, atol=1e-12 * np.abs(H).max())
    rest = np.setdiff1d(np.arange(24), idx)
    assert np.abs(K[rest]).max() == 0.0


@pytest.mark.parametrize("name", ["cubic", "cable"])
def test_one_element_instance_serves_bases_on_different_meshes(name):
    # the element keeps the shape rows of the last (mapping, points) it evaluated (scikit-fem asks for the basis
    # functions one by one); a second mesh through the same instance must get its own, equal to a fresh element's
    from ancf_fem.fe.element import element_for
    X, W = np.array([[0.1, 0.5, 0.8]]), np.array([0.3, 0.4, 0.3])
    shared = element_for(name)
    for nodes in ([0.0, 0.4, 1.0], [0.0, 0.1, 0.45, 1.0]):
        mesh = skfem.MeshLine(np.array(nodes))
        a = skfem.CellBasis(mesh, shared, quadrature=(X, W), disable_doflocs=True)
        b = skfem.CellBasis(mesh, element_for(name), quadrature=(X, W), disable_doflocs=True)
        for fa, fb in zip(a.basis, b.basis):
            np.testing.assert_array_equal(np.asarray(fa[0]), np.asarray(fb[0]))          # the value
            np.testing.assert_array_equal(fa[0].grad, fb[0].grad)
            np.testing.assert_array_equal(fa[0].hess, fb[0].hess)
    # and the values are the scalar shape functions (position function of node 0, x component)
    l = 0.55
    value = np.asarray(a.basis[0][0])
    np.testing.assert_allclose(value[0, 0][-1] if name == "cubic" else value[0][-1],
                               scalar_shape(X[0], l, 0)[0], rtol=1e-13)
