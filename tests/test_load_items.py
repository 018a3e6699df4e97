"""The load items of ancf_fem.fe.loads: each kind's Jacobian against differences of its own force, dead loads
computed once and off the Newton path, the model's sum and the items' element blocks, the moment work the model
picks per elastic model and element."""
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.fe import loads
from forms.loads import section_moment, tangent_moment

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(width=0.02, height=0.01)
ROUND = af.Circle(0.01)


def _beam(element="cubic", elements=3):
    return af.Beam.straight((0.1, 0.2, -0.3), (0.8, -0.5, 0.4), elements, ROUND if element == "cable" else SEC, MAT,
                            name="b", element=element)


def _loaded(model, b):
    model.force(b, 0.3, (1.0, -2.0, 0.5), **({"y": 0.004, "z": -0.002} if b.family.has_section else {}))
    model.moment(b, 0.55, (0.8, -1.5, 2.2))
    model.moment(b, "end", (0.0, 2.0, -0.3))
    model.line_load(b, (0.5, 0.0, -2.0))
    model.gravity((0.3, -1.2, -9.81))
    return model


def _state(model, seed=3):
    return model.reference_state() + 0.03 * np.random.default_rng(seed).standard_normal(model.n)


@pytest.mark.parametrize("element,elastic,shear,kind", [
    ("cubic", "continuum", True, loads.SectionMoment),
    ("cubic", "structural", True, loads.SectionMoment),
    ("cubic", "structural", False, loads.TangentMoment),
    ("quintic", "continuum", True, loads.SectionMoment),
    ("cable", "continuum", True, loads.TangentMoment)])
def test_the_model_picks_the_moment_work_and_each_moment_jacobian_equals_differences_of_its_force(
        element, elastic, shear, kind):
    b = _beam(element)
    m = af.Model(b, elastic=elastic, structural_terms=af.StructuralTerms(shear=shear))
    m.moment(b, 0.55, (0.8, -1.5, 2.2))
    (ld,) = m.loads
    assert type(ld) is kind and ld.depends_on_state and ld.moment
    q = _state(m)
    e, J = ld.jacobian(q)
    e2, F = ld.force(q)
    assert e.tolist() == e2.tolist() == [1] and F.shape == (1, b.family.element_dofs)
    dofs = ld.disc.element_dofs[e[0]]
    h = 1e-7
    fd = np.zeros_like(J[0])
    for j, k in enumerate(dofs):
        dq = np.zeros(m.n)
        dq[k] = h
        fd[:, j] = (ld.force(q + dq)[1][0] - ld.force(q - dq)[1][0]) / (2 * h)
    np.testing.assert_allclose(J[0], fd, rtol=0, atol=1e-6 * np.abs(J[0]).max())


def test_moment_forms_without_the_jacobian_give_the_same_force():
    b = _beam()
    q = _state(af.Model(b))
    dofs, N = b.shape_at(0.55, 0)
    dN = b.shape_at(0.55, 1)[1][0]
    qe, cols, M = q[dofs[0]].reshape(8, 3), b.family.scalar_columns(), np.array([0.8, -1.5, 2.2])
    for full, bare in ((section_moment(M, N[0], cols, qe), section_moment(M, N[0], cols, qe, jacobian=False)),
                       (tangent_moment(M, N[0], dN, cols, qe), tangent_moment(M, N[0], dN, cols, qe, False))):
        assert bare[1] is None
        np.testing.assert_array_equal(bare[0], full[0])


@pytest.mark.parametrize("element", ["cubic", "quintic", "cable"])
def test_external_force_is_the_sum_of_the_items_and_the_dead_part_is_their_dead_sum(element):
    b = _beam(element)
    m = _loaded(af.Model(b), b)
    q = _state(m)
    total, dead = np.zeros(m.n), np.zeros(m.n)
    for ld in m.loads:
        ld.add_force(total, q)
        if not ld.depends_on_state:
            ld.add_force(dead)
    np.testing.assert_allclose(m.external_force(q), total, rtol=0, atol=1e-14 * np.abs(total).max())
    np.testing.assert_allclose(m.dead_load(), dead, rtol=0, atol=1e-14 * np.abs(dead).max())
    # the moments are state-dependent: the sum at another state differs by their part only
    q2 = _state(m, 4)
    live = sum(1 for ld in m.loads if ld.depends_on_state)
    assert live == 2 and not np.allclose(m.external_force(q2), m.external_force(q))


def test_dead_loads_are_computed_once_and_have_no_jacobian(monkeypatch):
    calls = []
    original = loads.PointForce._dead_blocks

    def counted(self):
        calls.append(self)
        return original(self)

    monkeypatch.setattr(loads.PointForce, "_dead_blocks", counted)
    b = _beam()
    m = af.Model(b)
    m.force(b, 0.3, (1.0, 2.0, 3.0))
    m.line_load(b, (0.0, 0.0, -1.0))
    assert not m.has_moments
    for seed in range(4):
        f, J = m.external_force(_state(m, seed), jacobian=True)
        assert J.nnz == 0
    assert len(calls) == 1
    np.testing.assert_array_equal(f, m.dead_load())
    for ld in m.loads:
        with pytest.raises(NotImplementedError, match="dead load"):
            ld.jacobian(m.reference_state())


def test_gravity_is_one_item_per_beam_and_a_second_call_replaces_it():
    a = af.Beam.straight((0, 0, 0), (1, 0, 0), 2, SEC, MAT, name="a")
    c = af.Beam.straight((1, 0, 0), (1, 1, 0), 2, ROUND, MAT, name="c", element="cable")
    m = af.Model([a, c])
    m.gravity((0, 0, -9.81))
    m.gravity((0, 0, -1.0))
    grav = [ld for ld in m.loads if isinstance(ld, loads.Gravity)]
    assert [ld.beam.name for ld in grav] == ["a", "c"]
    np.testing.assert_allclose(m.gravity_acceleration, (0, 0, -1.0))
    # the resultant on the positions is -rho A L per beam (cubic nodes hold 4 vectors, cable nodes 2)
    f = m.dead_load()
    fz = f[:a.ndofs].reshape(-1, 4, 3)[:, 0, 2].sum() + f[a.ndofs:].reshape(-1, 2, 3)[:, 0, 2].sum()
    assert fz == pytest.approx(-MAT.rho * (SEC.area * a.length + ROUND.area * c.length), rel=1e-13)


def test_a_section_moment_on_a_cable_is_refused():
    c = _beam("cable")
    m = af.Model(c)
    with pytest.raises(ValueError, match="cable"):
        loads.SectionMoment(m.discretization(c), 0.5, np.array([0.0, 1.0, 0.0]))
