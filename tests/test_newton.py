"""The shared machinery: one assembler (pattern, condensation map, banded or sparse factorization), one Newton loop
(settings, result, mixed-integration-point tangent, modified Newton) and the iteration counts it reaches."""
import math

import numpy as np
import pytest
import scipy.sparse as sp

import ancf_fem as af
from ancf_fem.app.cases import bent_spinning_state, soft_free_beam
from ancf_fem.fe.assembly import LinearSolver, Pattern, SolverChoice
from ancf_fem.solvers.newton import NewtonSettings

STEEL = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SECTION = af.Rectangle(width=0.01, height=0.01)
EI = STEEL.E * SECTION.Iy


def _cantilever(elastic="continuum", elements=16):
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), elements, SECTION, STEEL, name="arm")
    model = af.Model([beam], elastic=elastic)
    model.clamp(beam, "start")
    return beam, model


def test_reduction_equals_the_sparse_product_with_linear_constraints_at_an_angle():
    # two beams joined rigidly at 90 degrees: the condensation T has coupled (non-selection) rows
    a = af.Beam.straight((0, 0, 0), (1, 0, 0), 3, SECTION, STEEL, name="a")
    b = af.Beam.straight((1, 0, 0), (1, 1, 0), 3, SECTION, STEEL, name="b")
    model = af.Model([a, b])
    model.clamp(a, "start")
    model.connect(a, "end", b, "start")
    cond = model.condensation()
    red = model.reduction()
    assert not red.selection
    q = model.reference_state() + 1e-3 * np.random.default_rng(0).standard_normal(model.n)
    K = model.tangent_stiffness(q)
    exact = (cond.T.T @ K @ cond.T).toarray()
    got = red.csr(red.data(model.pattern().data_of(K))).toarray()
    assert np.abs(got - exact).max() <= 1e-12 * np.abs(exact).max()
    f = np.arange(model.n, dtype=float)
    assert np.allclose(red.vector(f), cond.T.T @ f)


@pytest.mark.parametrize("kind", ["banded", "sparse"])
def test_linear_solver_solves_and_reports_the_determinant_sign(kind):
    rng = np.random.default_rng(3)
    n = 40
    A = sp.diags([rng.standard_normal(n - abs(k)) for k in range(-4, 5)], list(range(-4, 5))).tocsr()
    solver = LinearSolver(A.indptr, A.indices, n, SolverChoice(band_fill=1e9 if kind == "banded" else 0.0))
    assert solver.kind == kind and (kind == "sparse" or solver.kl == solver.ku == 4)
    F = solver.factor(A.data.copy())
    b = rng.standard_normal(n)
    assert np.abs(A @ F.solve(b) - b).max() < 1e-10 * np.abs(b).max() * np.linalg.cond(A.toarray())
    assert F.det_sign() == np.sign(np.linalg.det(A.toarray()))


def test_a_chain_of_beams_is_factorized_banded_with_the_element_bandwidth():
    _, model = _cantilever(elements=8)
    solver = model.linear_solver()
    assert solver.kind == "banded" and solver.kl == solver.ku == 23      # 24 coordinates per element - 1


def test_pattern_scatters_blocks_like_a_dense_sum():
    dofs = [np.array([[0, 1, 2], [2, 3, 4]])]
    P = Pattern(dofs, 5)
    blocks = np.arange(18.0).reshape(2, 3, 3)
    dense = np.zeros((5, 5))
    for e in range(2):
        dense[np.ix_(dofs[0][e], dofs[0][e])] += blocks[e]
    assert np.array_equal(P.matrix(blocks).toarray(), dense)
    assert np.array_equal(P.vector(np.ones((2, 3))), [1, 1, 2, 1, 1])
    assert P.data_of(sp.csr_matrix(np.eye(5))) is not None and P.data_of(sp.csr_matrix(np.ones((5, 5)))) is None


def test_settings_validate_and_name_the_field():
    with pytest.raises(ValueError, match="tol must be a finite positive number"):
        NewtonSettings(tol=0.0)
    with pytest.raises(ValueError, match="max_iter must be an integer >= 1"):
        NewtonSettings(max_iter=0)
    with pytest.raises(ValueError, match="xtol must be a positive number"):
        NewtonSettings(xtol=-1.0)


# ---- iterations per load step (issue 13): measured at 16 elements ---------------------------------------------------
# measured means (10 load steps; before: the displacement tangent and no predictor / the mixed tangent alone / both
# with the path predictor): continuum elastica 7.5 / 4.0 / 3.1, roll-up 11.6 / 6.0 / 4.2; structural 7.4 / 4.2 /
# 3.1 and 12.0 / 7.0 / 4.3; cable 5.9 / 4.0 / 3.1 and 6.0 / 6.0 / 4.2
@pytest.mark.parametrize("elastic, element", [("continuum", None), ("structural", None), ("continuum", "cable")])
@pytest.mark.parametrize("load", ["elastica", "rollup"])
def test_mean_iterations_per_load_step_at_most_5_on_the_elastica_and_the_roll_up(elastic, element, load):
    from ancf_fem.app.cases import ELASTICA_3, steel_cantilever
    model, beam = steel_cantilever(16, elastic, element, load=load)
    res = af.solve_static(model, load_steps=10)
    # every step converged from its predicted start (no retry, no cut) in at most 5 iterations on average
    assert len(res.history) == 10 and all(h["converged"] and h["predictor"] for h in res.history[1:])
    assert res.mean_iterations <= 5
    tip = res.position(beam, "end")
    if load == "elastica":       # REFERENCE.md section 2: 16 continuum elements are 5e-3 / 7e-3 L off (RESULTS.md),
        # the structural beam and the cable 4e-5
        tol = 1e-2 if elastic == "continuum" and element is None else 1e-4
        assert tip[0] == pytest.approx(1 - ELASTICA_3[0], abs=tol) and -tip[2] == pytest.approx(ELASTICA_3[1], abs=tol)
    else:                        # closing into a circle (16 continuum elements lock: 0.17 L, README)
        assert np.linalg.norm(tip) < (0.2 if elastic == "continuum" and element is None else 1e-3)


@pytest.mark.parametrize("elastic, element", [("continuum", None), ("structural", None), ("continuum", "cable")])
def test_mixed_tangent_and_predictor_reach_the_states_of_the_displacement_newton(elastic, element):
    # the same equilibrium path, step by step, as Newton from the converged state with the displacement tangent
    # (8 elements, the roll-up in 10 steps); measured differences 3e-13 (continuum), 8e-13 (structural), 7e-15
    # (cable). In 5 steps of 72 degrees the same holds (measured 5e-15, 7e-15, 5e-15); the first step from the
    # straight beam of the continuum and structural models is cut there, after 2 corrections by the monotonicity
    # test (30 before it): 29 / 37 / 28 iterations in all against 64 / 95 / 40 with the plain tangent
    from ancf_fem.app.cases import steel_cantilever
    from ancf_fem.solvers.static import LoadStepping
    model, beam = steel_cantilever(8, elastic, element, load="rollup")
    for steps in (10,):
        res = af.solve_static(model, load_steps=steps, critical=False)
        plain = af.solve_static(model, load_steps=steps, critical=False, settings=NewtonSettings(mixed=False),
                                stepping=LoadStepping(predictor=False))
        common = [lam for lam in res.load_factors if lam in plain.load_factors]
        assert len(common) == steps and common[-1] == res.load_factors[-1] == plain.load_factors[-1]
        assert max(np.abs(res.states[res.load_factors.index(lam)] - plain.states[plain.load_factors.index(lam)]).max()
                   for lam in common) < 1e-11
        # every attempt counted, the failed ones too
        assert sum(h["iterations"] for h in res.history) < 0.75 * sum(h["iterations"] for h in plain.history)


def test_mixed_tangent_equals_the_plain_tangent_plus_the_stress_change_structural_and_cable():
    # ev.mixed(q, dq): the tangent at q with the stresses of the linearized strain of dq at q - dq (Magisano et al.
    # 2017). Numpy path: the difference from the plain tangent is G_q(s_lin - s(q)), second order in dq, so halving
    # dq quarters it; the compiled paths agree with it exactly (the linearized strains from the kernel's own
    # gradients: measured 1e-15 of |K|, structural and cable)
    from ancf_fem.app.cases import steel_cantilever
    from ancf_fem.energy.compiled import AVAILABLE
    rng = np.random.default_rng(4)
    for elastic, element, agree in (("structural", None, 1e-12), ("continuum", "cable", 1e-13)):
        model, beam = steel_cantilever(3, elastic, element)
        d = model.discretizations[0]
        ev = model.evaluator(beam)
        q = model.reference_state() + 1e-2 * rng.standard_normal(model.n)
        qe = q[d.element_dofs]
        dq = 1e-2 * rng.standard_normal(qe.shape)
        compiled = [ev.mixed(qe, dq), ev.mixed(qe, dq, qe - 2.0 * dq)] if ev.compiled else []
        ev.compiled = False
        U, R, K = ev(qe, 2)
        Um, Rm, Km = ev.mixed(qe, dq)
        assert np.array_equal(U, Um) and np.abs(Rm - R).max() <= 1e-12 * np.abs(R).max()
        small = ev.mixed(qe, 0.5 * dq)[2] - K
        big = Km - K
        assert np.abs(big).max() > 1e-8 * np.abs(K).max()
        assert np.abs(small).max() / np.abs(big).max() == pytest.approx(0.25, abs=0.03)
        # the base: a state reached by dq from qe - dq is the default; another base (a predicted start) differs
        assert np.abs(ev.mixed(qe, dq, qe - dq)[2] - Km).max() <= 1e-12 * np.abs(Km).max()
        other = ev.mixed(qe, dq, qe - 2.0 * dq)[2]
        assert np.abs(other - Km).max() > 1e-6 * np.abs(Km).max()
        for (Uc, Rc, Kc), Kn in zip(compiled, (Km, other)):
            assert np.abs(Uc - U).max() <= 1e-12 * np.abs(U).max() and np.abs(Rc - R).max() <= 1e-10 * np.abs(R).max()
            assert np.abs(Kc - Kn).max() <= agree * np.abs(Kn).max()
        assert len(compiled) == (2 if AVAILABLE else 0)


# ---- modified Newton in dynamics -------------------------------------------------------------------------------------
def test_modified_newton_reaches_the_full_newton_states_with_fewer_factorizations():
    beam = af.Beam.straight((0, 0, 0), (1.2, 0, 0), 8, af.GeneralSection(area=0.0018, Iy=1.215e-8, Iz=1.215e-8),
                            af.Material(E=0.7e6, nu=0.0, rho=5540.0), name="rod")
    model = af.Model([beam])
    model.pin(beam, "start")
    model.gravity((0, 0, -9.81))
    kw = dict(t_end=0.05, dt=1e-3, integrator="generalized-alpha", tol=1e-10)
    full = af.solve_dynamic(model, reuse=False, **kw)
    kept = af.solve_dynamic(model, **kw)                      # modified Newton: the default with fixed steps
    assert kept.steps == full.steps == 50
    tip = np.abs(kept.position("rod", "end") - full.position("rod", "end")).max()
    assert tip < 1e-8 * 1.2
    assert kept.timing["factorizations"] < 0.5 * full.timing["factorizations"]


class _Cubic:
    """r(x) = x + x^3 - b (componentwise), J = I + 3 diag(x^2): a Newton problem of the shared loop."""

    def __init__(self, b):
        self.b, self.tangents = np.asarray(b, float), 0

    def evaluate(self, x, tangent, step):
        from ancf_fem.fe.assembly import Factorization
        from ancf_fem.solvers.newton import Evaluation
        r = x + x ** 3 - self.b
        F = None
        if tangent:
            self.tangents += 1
            d = 1.0 + 3.0 * x ** 2
            F = Factorization("dense", lambda rhs, d=d: rhs / d, None, lambda: 1.0)
        return Evaluation(r, float(np.linalg.norm(r)), float(np.linalg.norm(self.b)), F)

    def correction(self, x, ev, F):
        return F.solve(-ev.r)

    def residual_norm(self, x):
        return self.evaluate(x, False, None).norm

    def size(self, dx):
        return float(np.max(np.abs(dx)))


def test_rate_test_stops_on_the_contraction_estimate_and_a_diverging_kept_factorization_is_handed_back():
    from ancf_fem.solvers.newton import newton
    b = np.array([2.0, 10.0, 0.5])
    exact = np.array([1.0, 2.0, 0.4238537990])
    plain = newton(_Cubic(b), np.ones(3), NewtonSettings(tol=1e-12, xtol=1e-10), 1.0)
    rate = newton(_Cubic(b), np.ones(3), NewtonSettings(tol=1e-12, xtol=1e-10, rate_test=True), 1.0)
    assert plain.converged and rate.converged
    assert np.abs(rate.x - exact).max() < 1e-9 and np.abs(rate.x - plain.x).max() < 1e-12
    # the quadratic rate estimate Theta |dx| / (1 - Theta) <= xtol saves the last correction (measured 7 -> 6)
    assert rate.iterations == plain.iterations - 1 and rate.reason == "converged"
    # modified Newton on a factorization from far away (J at x = 0, started at x = 3): the first correction
    # overshoots, the residual grows, and the loop hands back at once instead of refreshing out there
    settings = NewtonSettings(tol=1e-12, xtol=1e-10, rate_test=True, reuse=True, line_search=False)
    far = _Cubic(b)
    kept = far.evaluate(np.zeros(3), True, None).factorization
    back = newton(far, np.full(3, 3.0), settings, 1.0, kept)
    assert not back.converged and back.reason == "diverging on the kept factorization" and back.iterations == 1
    assert back.factorization is None and back.factorizations == 0
    fresh = newton(_Cubic(b), np.full(3, 3.0), settings, 1.0)
    assert fresh.converged and np.abs(fresh.x - exact).max() < 1e-9


class _Offset(_Cubic):
    """The cubic with a residual offset the corrections cannot remove (round-off noise of size |c|), and an
    iteration matrix whose |A|_inf |q|_max is ``floor_scale``."""

    def __init__(self, b, c, floor_scale):
        super().__init__(b)
        self.c, self.floor_scale = np.asarray(c, float), floor_scale

    def evaluate(self, x, tangent, step):
        ev = super().evaluate(x, tangent, step)
        ev.r, ev.floor_scale = ev.r + self.c, self.floor_scale
        ev.norm = float(np.linalg.norm(ev.r))
        return ev

    def correction(self, x, ev, F):
        return F.solve(-(ev.r - self.c))


def test_a_residual_at_the_round_off_floor_is_converged_and_the_floor_is_one_formula():
    from ancf_fem.solvers.newton import newton
    settings = NewtonSettings(tol=1e-12, xtol=1e-10, stall_rtol=0.0)     # no stall test: the floor alone
    b, c = np.array([2.0, 10.0, 0.5]), np.array([3e-9, 0.0, 0.0])   # |c| = 3e-9 above tol |b| = 1.0e-11
    scale = 1e-8 / (10.0 * np.finfo(float).eps * math.sqrt(3))       # floor = 1e-8 for n = 3
    assert settings.round_off_floor(scale, 3) == pytest.approx(1e-8, rel=1e-15)
    assert settings.round_off_floor(scale, 0) == settings.round_off_floor(scale, 1)
    at = newton(_Offset(b, c, scale), np.ones(3), settings, 1.0)
    assert at.converged and at.reason == "converged" and abs(at.residuals[-1] - 3e-9) < 1e-12
    # ten times the offset is above the floor: the same iteration never converges
    above = newton(_Offset(b, 10 * c, scale), np.ones(3), settings, 1.0)
    assert not above.converged and above.reason.startswith("no convergence")


def test_a_step_modified_newton_fails_is_solved_by_full_newton_so_large_steps_run_as_before():
    # the soft pendulum on 17 cable elements at dt = 0.02 s (RESULTS.md's coarsest step): near the edge (up to 23
    # full-Newton iterations per step, one halved step); on modified Newton alone two steps fail elsewhere, the
    # step sizes part and the run ends in an energy blow-up at t = 0.76 s
    beam = af.Beam.straight((0, 0, 0), (1.2, 0, 0), 17, af.GeneralSection(area=0.0018, Iy=1.215e-8, Iz=1.215e-8),
                            af.Material(E=0.7e6, nu=0.0, rho=5540.0), name="rod", element="cable")
    model = af.Model([beam])
    model.pin(beam, "start")
    model.gravity((0, 0, -9.81))
    kw = dict(t_end=1.0, dt=0.02, integrator="generalized-alpha", rho_inf=0.8)
    full = af.solve_dynamic(model, reuse=False, **kw)
    kept = af.solve_dynamic(model, **kw)
    assert kept.complete and kept.steps == full.steps
    assert np.abs(kept.position("rod", "end")[-1] - full.position("rod", "end")[-1]).max() < 1e-6 * 1.2
    # a fast swing at a large step: the kept matrix goes stale within a step or two (measured 402 against 439)
    assert kept.timing["factorizations"] < full.timing["factorizations"]


def test_modified_newton_keeps_the_energy_momentum_scheme_exact_with_far_fewer_factorizations():
    # the spinning, bent free beam of tests/test_dynamics.py (tol = 1e-6 there too): what the scheme conserves
    # it conserves up to the residual left at the end of a step, so modified Newton iterates to its round-off
    model = soft_free_beam()
    q, v = bent_spinning_state(model)
    kw = dict(t_end=0.4, dt=2e-3, integrator="energy-momentum", q0=q, v0=v, tol=1e-6, xtol=1e-8)
    full = af.solve_dynamic(model, reuse=False, **kw)
    kept = af.solve_dynamic(model, **kw)
    assert kept.steps == full.steps == 200
    assert kept.timing["factorizations"] < 0.1 * full.timing["factorizations"]
    assert np.abs(np.asarray(kept.states) - np.asarray(full.states)).max() < 1e-8
    for run in (full, kept):
        e, L, p = run.energy["total"], run.momentum["angular"], run.momentum["linear"]
        assert np.abs(e - e[0]).max() <= 1e-10 * e[0]
        assert np.abs(L - L[0]).max() <= 1e-10 * np.linalg.norm(L[0])
        assert np.abs(p - p[0]).max() <= 1e-12


def test_continuum_initial_stress_matrix_in_shared_and_gathered_chunks_is_the_per_element_formula():
    # kernel.stress_matrix (also the mixed tangent's change, S(dq, dq) / 2) in chunks of one kind (a uniform beam)
    # and of mixed kinds (a graded mesh, chunks of 2 and 256) against Kg = X:dg / 2 x I3 element by element
    from ancf_fem.energy import kernel
    graded = af.Beam.straight((0, 0, 0), (1, 0, 0), 5, SECTION, STEEL, name="g",
                              nodes=[0.0, 0.1, 0.3, 0.45, 0.8, 1.0])       # 4 lengths: 4 kinds
    rng = np.random.default_rng(2)
    for beam, kinds in ((af.Beam.straight((0, 0, 0), (1, 0, 0), 5, SECTION, STEEL, name="u"), 1), (graded, 4)):
        model = af.Model([beam])
        d = model.discretizations[0]
        ref = model.reference_tensors(beam)
        assert np.unique(ref.kind).size == kinds
        qe = (model.reference_state() + 1e-2 * rng.standard_normal(model.n))[d.element_dofs]
        ue = rng.standard_normal(qe.shape)
        Q, U = kernel.local_coordinates(qe), kernel.local_coordinates(ue)
        dg = np.einsum("esc,etc->est", U, Q)
        Kg = 0.5 * np.einsum("eab,eabcd->ecd", dg + dg.transpose(0, 2, 1), ref.X[ref.kind].reshape(5, 8, 8, 8, 8))
        exact = np.einsum("est,cd->esctd", Kg, np.eye(3)).reshape(5, 24, 24)
        for chunk in (256, 2):
            got = kernel.stress_matrix(qe, ue, ref, chunk)
            assert np.abs(got - exact).max() <= 1e-12 * np.abs(exact).max()


def test_solve_dynamic_keeps_the_former_tol_rtol_call():
    # tol is the residual tolerance now and xtol the increment one; the former call (tol = increment, rtol =
    # residual) still means what it meant
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 2, af.Rectangle(0.02, 0.02), af.Material(E=1e6, nu=0.0, rho=1e3))
    model = af.Model([beam])
    model.pin(beam, "start")
    model.gravity((0, 0, -9.81))
    new = af.solve_dynamic(model, t_end=5e-3, dt=1e-3, tol=1e-6, xtol=1e-9)
    old = af.solve_dynamic(model, t_end=5e-3, dt=1e-3, tol=1e-9, rtol=1e-6)
    assert np.array_equal(new.final_state, old.final_state)
    with pytest.raises(ValueError, match="not rtol together with xtol"):
        af.solve_dynamic(model, t_end=5e-3, dt=1e-3, rtol=1e-6, xtol=1e-9)


def test_banded_cholesky_tells_positive_definite_from_indefinite():
    rng = np.random.default_rng(11)
    n = 30
    off = [0.3 * rng.standard_normal(n - k) for k in (1, 2, 3)]
    for coupling, expect in ((0.0, True), (5.0, False)):
        main = rng.uniform(1.0, 3.0, n)                       # a positive diagonal either way
        up = [o.copy() for o in off]
        up[0][7] += coupling                                  # [[a, 5], [5, b]] with a b < 25: indefinite
        A = sp.diags([main] + up + up, [0, 1, 2, 3, -1, -2, -3]).tocsr()
        solver = LinearSolver(A.indptr, A.indices, n, SolverChoice(band_fill=1e9))
        lam = np.linalg.eigvalsh(A.toarray())
        assert (lam.min() > 0.0) == expect
        assert solver.positive_definite(A.data.copy()) is expect
    sparse = LinearSolver(A.indptr, A.indices, n, SolverChoice(band_fill=0.0))
    assert sparse.positive_definite(A.data.copy()) is None         # no banded Cholesky: the caller counts


def test_moment_load_stiffness_as_pattern_data_equals_the_sparse_jacobian():
    beam, model = _cantilever(elements=3)
    model.moment(beam, "end", (0.0, -2.0 * EI, 0.5 * EI))
    q = model.reference_state() + 1e-2 * np.random.default_rng(5).standard_normal(model.n)
    f, J = model.external_force(q, jacobian=True)
    f2, data = model.external_data(q)
    np.testing.assert_array_equal(f, f2)
    np.testing.assert_allclose(model.pattern().csr(data).toarray(), J.toarray(), rtol=0, atol=1e-12 * abs(J).max())
    assert np.abs(J).max() > 0.0
    assert af.Model([af.Beam.straight((0, 0, 0), (1, 0, 0), 2, SECTION, STEEL)]).external_data(
        np.zeros(36))[1] is None                                  # no state-dependent load: no Jacobian data


class _Arctan(_Cubic):
    """r(x) = arctan(x) (componentwise), J = diag(1 / (1 + x^2)): Newton's method converges from |x0| < 1.39 and
    diverges, its corrections growing, from farther out (Deuflhard 2004, section 1.1, the classical example)."""

    def evaluate(self, x, tangent, step):
        from ancf_fem.fe.assembly import Factorization
        from ancf_fem.solvers.newton import Evaluation
        r = np.arctan(x)
        F = None
        if tangent:
            d = 1.0 / (1.0 + x ** 2)
            F = Factorization("dense", lambda rhs, d=d: rhs / d, None, lambda: 1.0)
        return Evaluation(r, float(np.linalg.norm(r)), 1.0, F)


def test_monotonicity_test_stops_a_diverging_newton_at_the_first_growing_correction():
    from ancf_fem.solvers.newton import newton
    on = NewtonSettings(line_search=False, monotonicity=True, max_iter=30)
    off = NewtonSettings(line_search=False, monotonicity=False, max_iter=30)
    # from x0 = 2 the corrections are dx0 = -5 arctan 2 = -5.54, dx1 = -(1 + x1^2) arctan x1 = +17.5 (x1 = -3.54):
    # stopped at the second (Theta = 3.16), not at max_iter
    x1 = 2.0 - 5.0 * math.atan(2.0)
    theta = (1.0 + x1 ** 2) * abs(math.atan(x1)) / (5.0 * math.atan(2.0))
    far = newton(_Arctan([0.0]), np.array([2.0]), on, 1.0)
    assert not far.converged and far.iterations == 1 and "diverging" in far.reason
    assert float(far.reason.split("Theta = ")[1].split()[0]) == pytest.approx(theta, abs=0.005)
    run = newton(_Arctan([0.0]), np.array([2.0]), off, 1.0)
    assert not run.converged and run.iterations > 1
    # from x0 = 1 the corrections contract: the test never fires and the iterates are the plain loop's
    near, plain = (newton(_Arctan([0.0]), np.array([1.0]), s, 1.0) for s in (on, off))
    assert near.converged and plain.converged and near.iterations == plain.iterations
    assert near.x[0] == plain.x[0] and abs(near.x[0]) < 1e-12
    with pytest.raises(ValueError, match="monotonicity must be None, True or False"):
        NewtonSettings(monotonicity="yes")


def test_a_diverging_load_step_is_cut_after_a_few_iterations_and_the_history_says_why():
    # issue 13: the structural roll-up in one load step. Without the test every step that fails runs to max_iter
    # (measured 200 iterations in all: 5 attempts of 30); with it each is handed back after 1-4 corrections (54 in
    # all), and the path and the final state are the same (measured 4e-15)
    from ancf_fem.app.cases import steel_cantilever
    model, beam = steel_cantilever(8, "structural", load="rollup")
    res = af.solve_static(model, load_steps=1, critical=False)
    slow = af.solve_static(model, load_steps=1, critical=False, settings=NewtonSettings(monotonicity=False))
    failed = [h for h in res.history if not h["converged"]]
    assert failed and all(h["iterations"] <= 5 for h in failed)                    # max_iter is 30
    assert all("diverging" in h["reason"] and "Theta" in h["reason"] for h in failed)
    slow_failed = [h for h in slow.history if not h["converged"]]
    assert slow_failed and all(h["reason"] == "no convergence in 30 iterations" for h in slow_failed)
    assert sum(h["iterations"] for h in res.history) < 0.4 * sum(h["iterations"] for h in slow.history)
    assert np.abs(res.state - slow.state).max() < 1e-10
    assert np.linalg.norm(res.position(beam, "end")) < 3e-3                          # measured 1.96e-3 at 8 elements
