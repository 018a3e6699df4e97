"""Section forces and fibre stresses (ancf_fem.post.resultants, ancf_fem.post.fibre_stress, the evaluators'
section_forces) against closed forms of small-load statics and exact statics of the deformed configuration.

Closed forms (small loads, reference geometry; the part beyond a cut carries the loads F_k at x_k, so the
section force is sum F_k and the moment about the centre-line point r(s) is sum (x_k - r(s)) x F_k):
- cantilever along +x with a tip force P along y: Q2 = P, M3 = P (L - s); along z: Q3 = P, M2 = -P (L - s);
- tip torque M_t about x: T = M_t; axial tip force P: N = P;
- quarter ring of radius R, clamped at phi = 0, free at phi = pi/2 (centre at the origin, in the xy plane,
  r(phi) = R (cos phi, sin phi, 0), t = (-sin phi, cos phi, 0), b = z): an end force H along +x gives about
  b the moment ((0, R) - r(phi)) x (H, 0) = -H R (1 - sin phi); a force V along -y gives -V R cos phi... with
  (x_end - x) = -R cos phi, (y_end - y) = R (1 - sin phi): M_b = -R cos phi F_y - R (1 - sin phi) F_x.
"""
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.post.fibre_stress import fibre_stresses, shear_stress
from ancf_fem.post.resultants import nodal_section_forces, section_forces

STEEL = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(0.02, 0.03)          # width along y, height along z: the two planes differ
L = 1.0
NE = 16
ELASTIC = ("continuum", "structural")


def stress_forces(model, q, beam, s):
    """Section forces by the evaluator (every model's evaluator has them: a missing one fails the test)."""
    return section_forces(model, q, beam, s)


def cantilever(elastic, load, value, ne=NE, steps=1):
    b = af.Beam.straight([0, 0, 0], [L, 0, 0], ne, SEC, STEEL)
    m = af.Model(b, elastic=elastic)
    m.clamp(b, "start")
    if load == "force":
        m.force(b, "end", value)
    else:
        m.moment(b, "end", value)
    return b, m, af.solve_static(m, steps)


def midpoints(b):
    return b.s_nodes[:-1] + 0.5 * np.diff(b.s_nodes)


@pytest.mark.parametrize("elastic", ELASTIC)
@pytest.mark.parametrize("plane", ("y", "z"))
def test_cantilever_tip_force_shear_and_moment(elastic, plane):
    # small load: tip rotation P L^2 / (2 E I) about 1e-6, so the frame turns by less than 1e-5
    P = 0.01
    F = np.array([0.0, P, 0.0]) if plane == "y" else np.array([0.0, 0.0, P])
    b, m, res = cantilever(elastic, "force", F)
    s = midpoints(b)
    sf = stress_forces(m, res.state, b, s)
    Q, M = (sf.Q2, sf.M3) if plane == "y" else (sf.Q3, -sf.M2)
    assert np.max(np.abs(Q - P)) < 1e-3 * P
    assert np.max(np.abs(M - P * (L - s))) < 1e-3 * P * L
    assert np.max(np.abs(sf.N)) < 1e-3 * P
    # the other plane and the torque carry nothing
    other = (sf.Q3, sf.M2) if plane == "y" else (sf.Q2, sf.M3)
    assert np.max(np.abs(other[0])) < 1e-6 * P and np.max(np.abs(other[1])) < 1e-6 * P * L
    assert np.max(np.abs(sf.T)) < 1e-6 * P * L
    # the nodal (equilibrium) values hold at every node, for any element energy
    nd = res.section_forces(b, method="nodal")
    Qn, Mn = (nd.Q2, nd.M3) if plane == "y" else (nd.Q3, -nd.M2)
    assert np.max(np.abs(Qn - P)) < 1e-6 * P
    assert np.max(np.abs(Mn - P * (L - nd.s))) < 1e-6 * P * L


@pytest.mark.parametrize("elastic", ELASTIC)
def test_tip_torque(elastic):
    Mt = 0.01
    b, m, res = cantilever(elastic, "moment", [Mt, 0.0, 0.0])
    sf = stress_forces(m, res.state, b, midpoints(b))
    # the continuum model's torque includes the flux of its St. Venant torsion correction (once it runs):
    # the section integral of the stress alone carries about k G I_p / G J = 1.18 times the torque
    assert np.max(np.abs(sf.T - Mt)) < 1e-3 * Mt, (
        "the torque must follow the energy that ran: with the St. Venant torsion correction on, Model._energy "
        "passes its coefficients A to ContinuumEvaluator(..., torsion_coefficients=A)")
    assert np.max(np.abs(sf.values[:, [1, 2, 4, 5]])) < 1e-6 * Mt / SEC.width
    assert np.max(np.abs(sf.N)) < 1e-4 * Mt / SEC.width          # second order in the twist
    nd = res.section_forces(b, method="nodal")
    assert np.max(np.abs(nd.T - Mt)) < 1e-9 * Mt


@pytest.mark.parametrize("elastic", ELASTIC)
def test_axial_force(elastic):
    P = 1000.0
    b, m, res = cantilever(elastic, "force", [P, 0.0, 0.0])
    sf = stress_forces(m, res.state, b, None)      # the nodes and midpoints
    assert np.max(np.abs(sf.N - P)) < 1e-3 * P
    assert np.max(np.abs(sf.values[:, 1:])) < 1e-6 * P
    st = res.stress(b)
    # N / A everywhere on the surface, no shear
    assert np.max(np.abs(st.axial - P / SEC.area)) < 1e-3 * P / SEC.area
    assert np.max(st.shear) < 1e-6 * P / SEC.area
    assert np.allclose(st.von_mises, np.abs(st.axial))


def quarter_ring(elastic, F, ne):
    b = af.Beam.arc([0, 0, 0], 1.0, 0.0, np.pi / 2, ne, SEC, STEEL)
    m = af.Model(b, elastic=elastic)
    m.clamp(b, "start")
    m.force(b, "end", F)
    return b, m, af.solve_static(m, 1)


def ring_closed_form(F, s, R=1.0):
    """M_b, N, Q2 at arc lengths s of the quarter ring (module docstring), t = (-sin, cos, 0), n = (-cos, -sin, 0)."""
    phi = s / R
    Mb = -R * np.cos(phi) * F[1] - R * (1.0 - np.sin(phi)) * F[0]
    return Mb, -np.sin(phi) * F[0] + np.cos(phi) * F[1], -np.cos(phi) * F[0] - np.sin(phi) * F[1]


@pytest.mark.parametrize("elastic", ELASTIC)
@pytest.mark.parametrize("F", ([1.0, 0.0, 0.0], [0.0, -1.0, 0.0]), ids=("horizontal", "vertical"))
def test_quarter_ring_end_load_nodal(elastic, F):
    F = 0.01 * np.array(F)
    b, m, res = quarter_ring(elastic, F, NE)
    nd = res.section_forces(b, method="nodal")
    Mb, N, Q2 = ring_closed_form(F, nd.s)
    # exact statics at the nodes, to the solver tolerance (measured: 2.4e-5 at worst)
    assert np.max(np.abs(nd.M3 - Mb)) < 1e-4 * 0.01
    assert np.max(np.abs(nd.N - N)) < 1e-4 * 0.01
    assert np.max(np.abs(nd.Q2 - Q2)) < 1e-4 * 0.01


@pytest.mark.parametrize("elastic", ELASTIC)
def test_quarter_ring_end_load_stresses(elastic):
    """The constitutive resultants of the curved elements at their midpoints converge fast but from far:
    continuum, largest moment error / (F R) measured 1.5e-2 (16 elements), 1.3e-3 (32), 1.2e-4 (64); the
    first element, next to the continuum clamp (r_x free), carries a boundary layer (N: 2.5e-3 at 64)."""
    F = np.array([0.01, 0.0, 0.0])
    b, m, res = quarter_ring(elastic, F, 64)
    s = midpoints(b)
    sf = stress_forces(m, res.state, b, s)
    Mb, N, Q2 = ring_closed_form(F, s)
    for got, want in ((sf.M3, Mb), (sf.N, N), (sf.Q2, Q2)):
        assert np.max(np.abs(got - want)[1:]) < 1e-3 * 0.01
        assert abs(got[0] - want[0]) < 5e-3 * 0.01


def loads_beyond(model, q, b, s, loads, line=None):
    """Force and moment about r(s) of the loads on the part beyond s (s_k >= s), in the deformed state:
    loads (s_k, F_k, M_k, y_k, z_k); line = constant q on the whole beam (straight), integrated by Gauss."""
    r = model.position(q, b, s)
    f, mom = np.zeros(3), np.zeros(3)
    for sk, Fk, Mk, yk, zk in loads:
        if sk >= s - 1e-12:
            x = model.position(q, b, sk, yk, zk)
            f += Fk
            mom += np.cross(x - r, Fk) + Mk
    if line is not None and s < b.length:
        x, w = np.polynomial.legendre.leggauss(40)
        for xi, wi in zip(0.5 * (x + 1.0), 0.5 * w):
            si = s + (b.length - s) * xi
            f += wi * (b.length - s) * line
            mom += wi * (b.length - s) * np.cross(model.position(q, b, si) - r, line)
    return f, mom


@pytest.mark.parametrize("elastic", ELASTIC)
def test_cuts_balance_the_loads_beyond_in_large_deflection(elastic):
    """Exact statics of the part beyond every nodal cut, in the deformed configuration, with forces at the
    tip and inside (with an offset from the centre line), a dead tip moment and a line load; large rotation
    (tip load alpha = P L^2 / EI = 2 about y and a comparable out-of-plane part)."""
    b = af.Beam.straight([0, 0, 0], [L, 0, 0], 8, SEC, STEEL)
    m = af.Model(b, elastic=elastic)
    m.clamp(b, "start")
    EI = STEEL.E * SEC.Iz
    P = 2.0 * EI / L**2
    Ft, Mt, Fi, qline = np.array([0.0, P, 0.3 * P]), np.array([0.1 * P * L, 0.0, 0.0]), \
        np.array([0.2 * P, -0.2 * P, 0.1 * P]), np.array([0.0, 0.0, -0.5 * P / L])
    m.force(b, "end", Ft)
    m.moment(b, "end", Mt)
    m.force(b, 0.625, Fi, y=0.005, z=-0.01)     # a node: s = 5 L / 8
    m.line_load(b, qline)
    res = af.solve_static(m, 20)
    q = res.state
    assert np.linalg.norm(res.displacement(b, "end")) > 0.3 * L          # large deflection indeed
    loads = [(L, Ft, Mt, 0.0, 0.0), (0.625, Fi, np.zeros(3), 0.005, -0.01)]
    nd = nodal_section_forces(m, q, b)
    scale = np.linalg.norm(Ft)
    for i, s in enumerate(nd.s):
        f, mom = loads_beyond(m, q, b, s, loads, qline)
        assert np.linalg.norm(nd.force[i] - f) < 1e-6 * scale, i
        assert np.linalg.norm(nd.moment[i] - mom) < 1e-6 * scale * L, i
        # the components are those vectors on the section triad
        assert np.allclose(nd.frame[i].T @ f, nd.values[i, :3], atol=1e-6 * scale)


def test_continuum_stresses_balance_a_cut_to_the_discretization_error():
    """The constitutive resultants of the continuum model at the element midpoints balance the loads beyond,
    in the deformed configuration, to the discretization error: measured 4e-2 (force) at 16 elements for
    alpha = 2 near the clamp and 1.6e-2 at 32 -> this is what the nodal values are for; within 1e-3 with
    a small load."""
    P = 0.01
    b, m, res = cantilever("continuum", "force", [0.0, P, P])
    s = midpoints(b)
    sf = section_forces(m, res.state, b, s)
    for i, si in enumerate(s):
        f, mom = loads_beyond(m, res.state, b, si, [(L, np.array([0.0, P, P]), np.zeros(3), 0.0, 0.0)])
        assert np.linalg.norm(sf.force[i] - f) < 2e-4 * P               # measured 5.1e-5
        assert np.linalg.norm(sf.moment[i] - mom) < 1e-6 * P * L         # measured 6.8e-9


@pytest.mark.parametrize("elastic", ELASTIC)
def test_fibre_stresses_match_navier(elastic):
    P = 0.01
    b, m, res = cantilever(elastic, "force", [0.0, P, P])
    s = midpoints(b)
    st = res.stress(b, s, points=64)
    # sigma = M2 z / Iy - M3 y / Iz with M3 = P (L - s), M2 = -P (L - s): the corners carry the peak
    expected = P * (L - s) * (0.5 * SEC.height / SEC.Iy + 0.5 * SEC.width / SEC.Iz)
    assert np.max(np.abs(st.axial_max - expected)) < 1e-3 * expected.max()
    # every outline point: sigma = M2 z / Iy - M3 y / Iz
    navier = -P * (L - s)[:, None] * (st.z[None, :] / SEC.Iy + st.y[None, :] / SEC.Iz)
    assert np.max(np.abs(st.axial - navier)) < 1e-3 * expected.max()


def test_shear_stress_formulas():
    # torsion of a rectangle: the maximum T / (k2 b h^2), Timoshenko & Goodier's k2 (b/h = 1, 2, 3)
    for (w, h), k2 in (((1.0, 1.0), 0.208), ((2.0, 1.0), 0.246), ((1.0, 3.0), 0.267)):
        sec = af.Rectangle(w, h)
        yz = sec.outline(400)
        tau = np.linalg.norm(shear_stress(sec, [0.0], [0.0], [1.0], yz[:, 0], yz[:, 1]), axis=-1)
        assert abs(1.0 / (tau.max() * max(w, h) * min(w, h) ** 2) - k2) < 1e-3
        assert tau.min() < 1e-9                                 # the corners are free of shear
    # circle: T R / J on the rim; Jourawski 4 Q / 3 A at the neutral axis, 0 where the rim is normal to Q
    c = af.Circle(2.0)
    yz = c.outline(8)
    tau = np.linalg.norm(shear_stress(c, [0.0], [0.0], [1.0], yz[:, 0], yz[:, 1]), axis=-1)
    assert np.allclose(tau, 1.0 * c.radius / c.torsion_constant)
    tau = np.linalg.norm(shear_stress(c, [1.0], [0.0], [0.0], yz[:, 0], yz[:, 1]), axis=-1)
    assert np.isclose(tau.max(), 4.0 / (3.0 * c.area)) and tau[0, 0] < 1e-12
    # rectangle, transverse shear: 3 Q / 2 A at the middle of the faces parallel to Q
    tau = np.linalg.norm(shear_stress(SEC, [1.0], [0.0], [0.0], np.array([0.0]), np.array([0.5 * SEC.height])), axis=-1)
    assert np.isclose(tau[0, 0], 1.5 / SEC.area)


def test_continuum_evaluator_interface_and_energy_consistency():
    """Form-level checks of ContinuumEvaluator.section_forces: shapes and an orthonormal frame; zero in any
    rigid placement of the reference; and N = (1/L) dU/dlambda for a uniform stretch r_x -> lambda r_x0 (the
    traction integral is the derivative of the energy per length with respect to r_x)."""
    b = af.Beam.straight([0, 0, 0], [L, 0, 0], 3, SEC, STEEL)
    m = af.Model(b)
    d = m._disc[b.name]
    ev = m._energy(d)
    q0 = m.reference_state()
    xi = np.array([0.0, 0.3, 1.0])
    F, A = ev.section_forces(q0[d.element_dofs], xi)
    assert F.shape == (3, 3, 6) and A.shape == (3, 3, 3, 3)
    assert np.allclose(np.einsum("emki,emkj->emij", A, A), np.eye(3))
    # rigid placement: rotate every vector, translate the positions
    c, s_ = np.cos(0.7), np.sin(0.7)
    Rm = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]]) @ np.array([[1.0, 0.0, 0.0], [0.0, c, -s_], [0.0, s_, c]])
    qr = (q0.reshape(-1, 4, 3) @ Rm.T)
    qr[:, 0] += [0.3, -1.0, 2.0]
    Fr, Ar = ev.section_forces(qr.reshape(-1)[d.element_dofs], xi)
    assert np.max(np.abs(Fr)) < 1e-6 * STEEL.E * SEC.area * 1e-9
    assert np.allclose(Ar, np.einsum("ij,emjk->emik", Rm, A))

    def stretched(lam):
        q = q0.reshape(-1, 4, 3).copy()
        q[:, 0, 0] *= lam
        q[:, 1] *= lam
        return q.reshape(-1)

    lam, h = 1.01, 1e-6
    dU = (m.strain_energy(stretched(lam + h)) - m.strain_energy(stretched(lam - h))) / (2 * h)
    F, _ = ev.section_forces(stretched(lam)[d.element_dofs], xi)
    assert np.allclose(F[..., 0], dU / L, rtol=1e-6)


def test_result_api_vtk_and_units(tmp_path):
    import meshio

    from ancf_fem.io.output import write_state
    b, m, res = cantilever("continuum", "force", [0.0, 0.01, 0.0], ne=4)
    sf = res.section_forces(b)
    assert np.allclose(sf.s, np.linspace(0.0, L, 9))       # nodes and midpoints
    assert sf.units["M2"] == "force*length" and sf["N"] is sf.N
    files = write_state(m, res.state, tmp_path)
    line, tube = meshio.read(files["line"]), meshio.read(files["tube"])
    for name in ("axial_force", "shear_force", "torque", "bending_moment", "bending_moment_n", "bending_moment_b"):
        assert line.point_data[name].shape[0] == line.points.shape[0]
    for name in ("axial_stress", "shear_stress", "von_mises"):
        assert tube.point_data[name].shape == (tube.points.shape[0],)
    # the tube's stress varies around the section (bending): not a station value repeated
    assert np.ptp(tube.point_data["axial_stress"][:32]) > 0.0
    with pytest.raises(ValueError, match="method"):
        res.section_forces(b, method="bogus")
    with pytest.raises(ValueError, match="s=None"):
        res.section_forces(b, [0.5], method="nodal")


def test_cable_element():
    """The cable evaluator's constitutive resultants (N = EA eps, bending moment EI kappa; no shear or torsion
    in its energy) and the nodal equilibrium values (which do carry the shear force) under a tip force."""
    sec = af.Circle(0.02)
    b = af.Beam.straight([0, 0, 0], [L, 0, 0], NE, sec, STEEL, element="cable")
    m = af.Model(b)
    m.clamp(b, "start")
    P = 0.01
    m.force(b, "end", [0.0, 0.0, P])
    res = af.solve_static(m, 1)
    s = midpoints(b)
    sf = res.section_forces(b, s)
    Mb = np.linalg.norm(sf.moment, axis=1)
    assert np.max(np.abs(Mb - P * (L - s))) < 1e-8 * P * L                # measured 2.5e-12 (EI kappa is exact)
    assert np.max(np.abs(sf.N)) < 1e-3 * P
    nd = res.section_forces(b, method="nodal")
    assert np.allclose(nd.force, [0.0, 0.0, P], atol=1e-5 * P)          # the solver tolerance
    assert np.allclose(np.linalg.norm(nd.moment, axis=1), P * (L - nd.s), atol=1e-5 * P * L)
    # the nodal values in the section frame: the shear force P along the frame's own direction of the load
    assert np.allclose(np.abs(nd.values[:, :3]).sum(axis=1), P, atol=1e-5 * P)
    assert np.allclose(np.einsum("mki,mk->mi", nd.frame, nd.force), nd.values[:, :3], rtol=0, atol=1e-12 * P)


def _graded_cable(ne, alpha, steps=1, ratio=4.0):
    """A cable cantilever along +x on a graded mesh (element lengths in geometric progression, the last ``ratio``
    times the first), clamped at 0, with a dead tip force P = alpha EI / L^2 along +z."""
    sec = af.Circle(0.02)
    g = ratio ** (1.0 / (ne - 1))
    f = np.cumsum(np.r_[0.0, g ** np.arange(ne)])
    b = af.Beam.straight([0, 0, 0], [L, 0, 0], ne, sec, STEEL, element="cable", nodes=f / f[-1])
    m = af.Model(b)
    m.clamp(b, "start")
    P = np.array([0.0, 0.0, alpha * STEEL.E * sec.Iy / L**2])
    m.force(b, "end", P)
    return b, m, P, af.solve_static(m, steps)


def test_cable_section_forces_on_a_graded_mesh_against_equilibrium():
    """Graded mesh (last element 4 x the first): the constitutive values use each element's own length and the
    nodal values balance the tip load. Small load (alpha = 1e-6, linear theory): M = P (L - s), |Q| = P, N = 0;
    the cubic Hermite cable holds the cubic deflection exactly, so EI kappa is exact at nodes and midpoints
    (a wrong element length scales kappa by (l / l_wrong)^2). Large load (alpha = 1, REFERENCE.md section 2):
    at every cut of the deformed cantilever the force is P and the moment (r(L) - r(s)) x P."""
    b, m, P, res = _graded_cable(8, 1e-6)
    p = np.linalg.norm(P)
    s = np.r_[b.s_nodes, midpoints(b)]
    sf = res.section_forces(b, s)
    # measured 7.2e-14 and 5.3e-5 (N = EA eps: the residual tolerance times EA / (EI / L^2) = 1e4)
    assert np.max(np.abs(np.linalg.norm(sf.moment, axis=1) - p * (L - s))) < 1e-10 * p * L
    assert np.max(np.abs(sf.N)) < 1e-3 * p
    nd = res.section_forces(b, method="nodal")
    # measured 3.7e-5 (the solver's residual tolerance at this tiny load) and 7.0e-14
    assert np.max(np.abs(np.hypot(nd.Q2, nd.Q3) - p)) < 1e-4 * p
    assert np.max(np.abs(np.linalg.norm(nd.moment, axis=1) - p * (L - nd.s))) < 1e-10 * p * L

    b, m, P, res = _graded_cable(16, 1.0)
    p, q = np.linalg.norm(P), res.state
    tip = res.position(b, "end")
    assert abs(tip[2] / L - 0.3017208) < 1e-4 and abs(1.0 - tip[0] / L - 0.05643324) < 1e-4   # measured 4.5e-6, 6.3e-6
    nd = res.section_forces(b, method="nodal")
    r = q.reshape(-1, 2, 3)[:, 0]
    # exact statics of the discrete model: measured 5e-11 (force) and 5e-14 (moment)
    assert np.max(np.abs(nd.force - P)) < 1e-9 * p
    assert np.max(np.abs(nd.moment - np.cross(r[-1] - r, P))) < 1e-12 * p * L
    t = nd.frame[:, :, 0]
    assert np.max(np.abs(nd.N - t @ P)) < 1e-9 * p                 # N = P . t (measured 5e-11)
    assert np.max(np.abs(np.hypot(nd.Q2, nd.Q3) - np.linalg.norm(np.cross(t, P), axis=1))) < 1e-9 * p
    # the constitutive moment EI kappa at nodes and midpoints: the discretization error, measured 9.8e-5 on 16
    # elements (1.4e-3 on 8, 1.7e-5 on 32)
    sf = res.section_forces(b, s := np.r_[b.s_nodes, midpoints(b)])
    rs = np.stack([b.field(q, [v], 0)["r"][0] for v in s])
    assert np.max(np.abs(sf.moment - np.cross(tip - rs, P))) < 2e-4 * p * L
    # a subset of the elements has no lengths to take: refused by name
    d = m.discretization(b)
    with pytest.raises(ValueError, match="all 16 elements"):
        m.evaluator(d.beam).section_forces(q[d.element_dofs][3:5], [0.5])


SCENE = """
title = "cantilever, tip force"
units = "SI"
[materials.steel]
E = 2.1e11
nu = 0.3
rho = 7850.0
[sections.bar]
kind = "rectangle"
width = 0.02
height = 0.03
[[beams]]
name = "arm"
kind = "straight"
start = [0.0, 0.0, 0.0]
end = [1.0, 0.0, 0.0]
elements = 4
section = "bar"
material = "steel"
[[supports]]
kind = "clamp"
beam = "arm"
at = "start"
[[loads]]
kind = "force"
beam = "arm"
at = "end"
vector = [0.0, 0.01, 0.0]
[analysis]
kind = "static"
load_steps = 1
[output]
stem = "arm"
"""


def test_static_scene_writes_section_forces(tmp_path, monkeypatch):
    import json

    from ancf_fem.post import resultants

    calls = {"stress": 0, "nodal": 0}
    stress, nodal = resultants.evaluator_section_forces, resultants._nodal

    def count(key, fn):
        def counted(*args):
            calls[key] += 1
            return fn(*args)
        return counted
    monkeypatch.setattr(resultants, "evaluator_section_forces", count("stress", stress))
    monkeypatch.setattr(resultants, "_nodal", count("nodal", nodal))
    path = tmp_path / "scene.toml"
    path.write_text(SCENE.replace("load_steps = 1", "load_steps = 10"))     # ten steps sum to 1 - 1e-16
    run = af.Scene.from_toml(path).run(tmp_path / "out", quiet=True)
    # the shown state's section forces once for the tubes, the state PNG, the section-force PNG, the path's last
    # frame and result.json (the path's reference and nine other frames are the other evaluations), its nodal
    # values once (the PNG and result.json at the same load factor)
    assert calls == {"stress": 11, "nodal": 1}
    png = run.files["section_forces_png"]
    assert png.is_file() and png.stat().st_size > 1000
    data = json.loads((tmp_path / "out" / "result.json").read_text())["beams"]["arm"]
    sf, nd, st = data["section_forces"], data["section_forces_nodal"], data["stress"]
    assert sf["units"]["M3"] == "N m" and st["units"]["von_mises_max"] == "Pa"
    s = np.asarray(sf["s"])
    mid = np.arange(1, s.size, 2)                       # nodes and midpoints: the midpoints are exact here
    assert np.allclose(np.asarray(sf["M3"])[mid], 0.01 * (1.0 - s[mid]), rtol=1e-3)
    assert np.allclose(nd["Q2"], 0.01, rtol=1e-6)
    assert np.allclose(np.asarray(st["axial_max"])[mid], 0.01 * (1.0 - s[mid]) * 0.01 / SEC.Iz, rtol=1e-3)


def test_a_scene_run_samples_the_shown_state_once(tmp_path, monkeypatch):
    """The tubes (.vtu), the state PNG and the path's last frame of a static scene share one StateSamples; the
    reference is sampled for the path's first frame and, without section forces, for the PNG's ghost."""
    from ancf_fem.io import output, pictures

    calls = []
    orig = output.sample

    def counted(model, q, beam, per_element=8, outline_points=32, resultants=True, forces=None):
        calls.append((np.asarray(q).copy(), resultants))
        return orig(model, q, beam, per_element, outline_points, resultants, forces)
    monkeypatch.setattr(output, "sample", counted)
    monkeypatch.setattr(pictures, "sample", counted)
    path = tmp_path / "scene.toml"
    path.write_text(SCENE.replace("load_steps = 1", "load_steps = 3"))
    run = af.Scene.from_toml(path).run(tmp_path / "out", quiet=True)
    assert {"tube", "line", "png", "path"} <= set(run.files)
    shown = run.result.state
    assert sum(np.array_equal(q, shown) for q, _ in calls) == 1
    assert len(calls) == 5           # the reference twice (path frame, ghost), steps 1 and 2, the shown state
    # a series (dynamics, modes) takes the shown state's samples for its frame of that state
    from ancf_fem.io.output import StateSamples, write_series
    m = run.model
    calls.clear()
    samples = StateSamples(m, shown)
    write_series(m, [m.reference_state(), shown], [0.0, 1.0], tmp_path / "series", shown=samples)
    output.write_state(m, shown, tmp_path / "series", shown=samples)
    assert sum(np.array_equal(q, shown) for q, _ in calls) == 1 and len(calls) == 2


def test_dynamic_result_section_forces():
    """A recorded step's resultants are those of its state (the elastic forces, without inertia)."""
    b = af.Beam.straight([0, 0, 0], [L, 0, 0], 2, SEC, STEEL)
    m = af.Model(b)
    m.clamp(b, "start")
    m.force(b, "end", [0.0, 1.0, 0.0])
    res = af.solve_dynamic(m, t_end=2e-4, dt=1e-4)
    sf = res.section_forces(b, [0.25, 0.75], step=1)
    ref = section_forces(m, np.asarray(res.states[1]), b, [0.25, 0.75])
    assert np.array_equal(sf.values, ref.values) and np.max(np.abs(sf.Q2)) > 0.0
    assert res.stress(b, [0.25]).von_mises.shape == (1, 32)


def test_quintic_continuum_is_exact_pointwise():
    """With cubic section vectors (quintic element) the continuum bending moment is linear in each element, so
    the tip-loaded cantilever's M = P (L - s) and Q = P hold at every point, nodes included, at 4 elements."""
    b = af.Beam.straight([0, 0, 0], [L, 0, 0], 4, SEC, STEEL, order=5)
    m = af.Model(b)
    m.clamp(b, "start")
    P = 0.01
    m.force(b, "end", [0.0, P, 0.0])
    sf = af.solve_static(m, 1).section_forces(b, np.linspace(0.0, L, 17))
    assert np.max(np.abs(sf.M3 - P * (L - sf.s))) < 1e-6 * P * L
    assert np.max(np.abs(sf.Q2 - P)) < 1e-6 * P


def test_nodal_values_at_the_path_load_factor():
    """An arc-length result ends at its last load factor: the nodal equilibrium values balance the loads times it."""
    b = af.Beam.straight([0, 0, 0], [L, 0, 0], 4, SEC, STEEL)
    m = af.Model(b)
    m.clamp(b, "start")
    P = 0.01
    m.force(b, "end", [0.0, P, 0.0])
    res = af.solve_arclength(m, lam_max=0.5)
    lam = res.load_factors[-1]
    assert abs(lam - 0.5) < 1e-12
    nd = res.section_forces(b, method="nodal")
    assert np.allclose(nd.Q2, lam * P, rtol=1e-6) and np.allclose(nd.M3, lam * P * (L - nd.s), atol=1e-6 * P * L)


@pytest.mark.parametrize("element", ("cubic", "cable"))
def test_element_loads_assemble_to_the_model_loads(element):
    """The element loads of the member end forces are the model's own external force, element by element."""
    from ancf_fem.post.resultants import element_loads

    sec = af.Circle(0.02)
    b = af.Beam.straight([0, 0, 0], [L, 0.2, 0.1], 3, sec, STEEL, element=element)
    m = af.Model(b)
    m.clamp(b, "start")
    m.force(b, "end", [1.0, 2.0, 3.0])
    m.force(b, 0.4, [0.0, -1.0, 0.5], **({"y": 0.005, "z": -0.003} if element == "cubic" else {}))
    m.moment(b, 0.7, [0.3, -0.2, 0.1])
    m.line_load(b, [0.0, 0.0, -2.0])
    m.gravity([0.0, 0.0, -9.81])
    q = m.reference_state() + 1e-3 * np.sin(np.arange(m.n))
    f, at_end = element_loads(m, b, q)
    d = m._disc[b.name]
    total = np.zeros(m.n)
    np.add.at(total, d.element_dofs, f)
    assert np.allclose(total, m.external_force(q), rtol=1e-12, atol=1e-12)
    assert np.allclose(at_end.reshape(2, -1)[1, :3], [1.0, 2.0, 3.0])


def test_navier_stress_reproduces_the_resultants_for_a_skew_section():
    """sigma = N/A + a z + b y integrates back to N, M2 = int z sigma and M3 = -int y sigma, also for a
    section with a product moment (Iyz != 0), on the section's own quadrature rule."""
    from ancf_fem.post.fibre_stress import normal_stress

    sec = af.GeneralSection(area=6e-4, Iy=4.5e-8, Iz=2.0e-8, Iyz=1.2e-8, J=3e-8)
    y, z, w = sec.rule(4)
    N, M2, M3 = np.array([10.0]), np.array([-3.0]), np.array([2.0])
    sigma = normal_stress(sec, N, M2, M3, y, z)[0]
    assert np.isclose(w @ sigma, N[0]) and np.isclose(w @ (z * sigma), M2[0]) and np.isclose(-w @ (y * sigma), M3[0])
    # a GeneralSection with a rectangle's properties has the rectangle's surface stresses
    rect = af.Rectangle(0.02, 0.03)
    gen = af.GeneralSection(area=rect.area, Iy=rect.Iy, Iz=rect.Iz, J=rect.torsion_constant)

    class Six:
        beam, s = "x", np.zeros(1)
        N, Q2, Q3, T, M2, M3 = (np.array([v]) for v in (1.0, 2.0, -1.0, 0.5, 0.3, -0.2))

    a, g = fibre_stresses(Six, rect, 40), fibre_stresses(Six, gen, 40)
    assert np.allclose(a.y, g.y) and np.allclose(a.von_mises, g.von_mises)


def test_one_state_s_section_forces_are_computed_once(tmp_path, monkeypatch):
    # a scene run writes the shown state's section forces four ways (VTK samples, the state PNG, the section-force
    # PNG, result.json with the nodal values): one Resultants computes each local coordinate once, and its values
    # are those of the one-off functions
    from ancf_fem.io.output import write_state
    from ancf_fem.io.pictures import section_forces_plot
    from ancf_fem.post import resultants

    b, m, res = cantilever("structural", "force", [0.0, 0.01, 0.0], ne=4)
    direct = section_forces(m, res.state, b, resultants.default_stations(b, 8))
    direct_nodal = nodal_section_forces(m, res.state, b, 1.0)
    calls = []
    orig = resultants.evaluator_section_forces
    monkeypatch.setattr(resultants, "evaluator_section_forces",
                        lambda model, beam, qe, xi: calls.append(np.asarray(xi).size) or orig(model, beam, qe, xi))
    forces = resultants.Resultants(m, res.state)
    write_state(m, res.state, tmp_path, per_element=8, forces=forces)
    section_forces_plot(m, res.state, tmp_path / "sf.png", per_element=8, forces=forces)
    entry = resultants.json_entry(m, res.state, b, load_factor=1.0, forces=forces)
    assert calls == [9]                       # 0, 1/8, ..., 7/8 and the end's 1: once, for all four writers
    sf = forces.section_forces(b, resultants.default_stations(b, 8))
    assert np.array_equal(sf.values, direct.values) and np.array_equal(sf.frame, direct.frame)
    assert np.array_equal(forces.nodal(b, 1.0).values, direct_nodal.values)
    assert np.array_equal(entry["section_forces_nodal"]["Q2"], direct_nodal.Q2)
    # the result object keeps one for its final state: section_forces then stress evaluate once
    calls.clear()
    res.section_forces(b)
    res.stress(b)
    assert calls == [3]
