"""The one grouping rule of the element evaluators (ancf_fem.energy.kernel.element_kinds): elements whose
reference inputs agree to the round-off of the mesh construction share one copy of the reference operators
(continuum and structural), others never do; sharing changes the results only at the order of that round-off,
and the reference state stays stress-free to the bit."""
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.energy import kernel, structural_kernel

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(width=0.02, height=0.01)
EPS = np.finfo(float).eps


def _kinds(model, beam):
    if model.elastic == "continuum":
        return model.reference_tensors(beam).kind
    return model.evaluator(beam).kind


def _beam(kind, n):
    if kind == "uniform":
        return af.Beam.straight((0.3, 0, 0), (1.3, 0, 0), n, SEC, MAT)        # linspace nodes, lengths differ by ulps
    if kind == "skew":
        return af.Beam.straight((0, 0, 0), (1, 0, 1), n, SEC, MAT)
    if kind == "arc":
        return af.Beam.arc((0, 0, 0), 0.5, 0.1, 1.0, n, SEC, MAT, normal=(0, 1, 1))
    nodes = np.sort(np.r_[0.0, np.random.default_rng(1).uniform(0, 1, n - 1), 1.0])
    return af.Beam.straight((0, 0, 0), (1, 0, 0), n, SEC, MAT, nodes=nodes)


def _uniform(elastic: str, n: int = 300):
    beam = _beam("uniform", n)
    model = af.Model([beam], elastic=elastic)
    return beam, model, model.discretizations[0], model.evaluator(beam)


def _within_round_off(grouped, ungrouped, n: int) -> None:
    """The bound of element_kinds: O(eps X / l) relative, X the coordinates' magnitude (1.3), l = 1 / n."""
    bound = kernel.KEY_ULPS * EPS * 1.3 * n
    for x, y in zip(grouped, ungrouped):
        rel = np.max(np.abs(x - y)) / np.max(np.abs(y))
        assert rel <= bound, rel


def test_the_rule_groups_within_the_bound_and_never_chains():
    # a run of values each within tol of the next spans 3 tol: the leader rule cuts it, no run spans > tol
    v = np.array([0.0, 0.8, 1.6, 2.4, 3.2, 10.0])[:, None]
    kind, first = kernel.element_kinds(v, np.array([1.0]))
    assert list(kind) == [0, 0, 1, 1, 2, 3] and list(first) == [0, 2, 4, 5]
    # exact rule (tol 0): equal to the bit only
    kind, _ = kernel.element_kinds(np.array([[1.0, 2.0], [1.0, 2.0], [1.0, np.nextafter(2.0, 3.0)]]), np.zeros(2))
    assert list(kind) == [0, 0, 1]


@pytest.mark.parametrize("elastic", ["continuum", "structural"])
@pytest.mark.parametrize("kind, n, expected", [("uniform", 10000, 1), ("skew", 5, 1), ("arc", 6, 1),
                                               ("graded", 200, 200)])
def test_uniform_meshes_are_one_kind_and_graded_ones_one_per_element(elastic, kind, n, expected):
    if elastic == "structural" and not structural_kernel.AVAILABLE:
        pytest.skip("the structural kinds are the compiled kernel's")
    beam = _beam(kind, n)
    model = af.Model([beam], elastic=elastic)
    assert np.unique(_kinds(model, beam)).size == expected


def test_continuum_results_equal_the_ungrouped_ones_to_the_mesh_round_off():
    n = 300
    beam, model, d, ev = _uniform("continuum", n)
    ref = model.reference_tensors(beam)
    assert np.unique(ref.kind).size == 1
    q0 = beam.reference_state()
    grads = () if ev.torsion_coefficients is None else (
        kernel.build_gradient_set(d.basis, q0, ev.torsion_coefficients, d.weights),)
    per = kernel.reference_tensors(kernel.build_point_sets(d.basis, q0, beam.section, ev.sets, d.weights,
                                                           model.section_degree),
                                   gradient_sets=grads, kinds=(np.arange(n), np.arange(n)))
    per.positions, per.Q0 = ref.positions, ref.Q0
    rng = np.random.default_rng(0)
    qe = (model.reference_state() + 1e-3 * rng.standard_normal(model.n))[d.element_dofs]
    _within_round_off(kernel.evaluate(qe, ref, 2), kernel.evaluate(qe, per, 2), n)
    # the reference state is stress-free to the bit: each element keeps its own reference coordinates
    U, R, _ = kernel.evaluate(model.reference_state()[d.element_dofs], ref, 1)
    assert np.all(U == 0.0) and np.all(R == 0.0)


@pytest.mark.skipif(not structural_kernel.AVAILABLE, reason="numba is not installed (or ANCF_NO_NUMBA)")
def test_structural_results_equal_the_ungrouped_ones_to_the_mesh_round_off():
    n = 300
    beam, model, d, ev = _uniform("structural", n)
    assert np.unique(ev.kind).size == 1
    rng = np.random.default_rng(0)
    q0e = model.reference_state()[d.element_dofs]
    qe = q0e + 1e-3 * rng.standard_normal(q0e.shape)
    # the reference state is stress-free to the bit (the reference strains as the shared operators round them)
    U, R, _ = ev(q0e, 1)
    assert np.all(U == 0.0) and np.all(R == 0.0)
    grouped = ev(qe, 2)
    ungrouped = af.Model([beam], elastic="structural").evaluator(beam)
    ungrouped.kind = np.arange(n, dtype=np.int64)
    ungrouped.Ag_k, ungrouped.An_k = ungrouped.Ag, ungrouped.An
    ungrouped.DF_k, ungrouped.omega_k = ungrouped.DF, ungrouped.omega
    ungrouped.eps0_c = structural_kernel.evaluate(ungrouped, q0e, 0)[3]
    _within_round_off(grouped, ungrouped(qe, 2), n)


def test_stress_mode_returns_no_residual():
    if not structural_kernel.AVAILABLE:
        pytest.skip("compiled kernel only")
    beam = _beam("skew", 3)
    model = af.Model([beam], elastic="structural")
    d = model.discretizations[0]
    qe = model.reference_state()[d.element_dofs]
    U, R, K, _, _ = structural_kernel.evaluate(model.evaluator(beam), qe, 2, np.ones_like(qe))
    assert R is None and K.shape == (3, 24, 24)
