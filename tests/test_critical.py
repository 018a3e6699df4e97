"""Critical points on the nonlinear path (ancf_fem.solvers.critical) and linear buckling that agrees with it (ancf_fem.solvers.modal):
lateral-torsional buckling, the Euler column, a clamped shallow arch's limit point, branch switching, bad input."""
import warnings

import numpy as np
import pytest
import scipy.sparse as sp

import ancf_fem as af
from ancf_fem.solvers import critical
from ancf_fem.solvers.newton import NewtonSettings

STEEL = af.Material(E=2.1e11, nu=0.3, rho=7850.0)


# ---- lateral-torsional buckling of a fork-supported narrow beam under equal end moments -------------------------
NARROW = af.Rectangle(width=0.01, height=0.1)          # b/h = 1/10, bending about y (the strong axis)
LTB_L = 2.0
M_CR = np.pi / LTB_L * np.sqrt(STEEL.E * NARROW.Iz * STEEL.G * NARROW.torsion_constant)


def fork_beam(elastic="continuum", elements=16, factor=1.0, torsion="saint-venant"):
    """Simply supported (fork) beam: both ends hold the centre line laterally and vertically and the web vertical
    (r_z . e_y = 0: the fork's prongs hold the top and bottom of the end section at one lateral position), which
    restrains the twist; lateral bending and warping are free. Equal and opposite dead moments about the strong axis
    at the ends: uniform bending. (Holding r_y . e_z = 0 as well over-constrains a bent end: its lateral rotation psi
    and in-plane rotation theta then force a section shear r_y . r_z = -psi theta, carried by G A: measured 1.33 M_cr
    on the path at 16 elements, 1.18 at 32.)"""
    beam = af.Beam.straight((0, 0, 0), (LTB_L, 0, 0), elements, NARROW, STEEL, name="b")
    model = af.Model([beam], elastic=elastic, torsion=torsion)
    model.pin(beam, "start")
    start, end = model.dofs(beam, "start"), model.dofs(beam, "end")
    for i in (end["r"][1], end["r"][2], start["r_z"][1], end["r_z"][1]):
        model.constrain([i], [1.0], 0.0)
    model.moment(beam, "start", (0.0, -factor * M_CR, 0.0))
    model.moment(beam, "end", (0.0, factor * M_CR, 0.0))
    return model


@pytest.mark.filterwarnings("ignore:the .* is not symmetric")
@pytest.mark.parametrize("elastic", ["continuum", "structural"])
def test_lateral_torsional_buckling_from_linear_buckling_matches_the_classical_moment(elastic):
    # M_cr = (pi / L) sqrt(E I_z G J); measured 1.0031 (continuum, St. Venant torsion) and 1.0015 (structural) at 16
    # elements, flagged reliable (pre-buckling rotation 0.02 rad, no load on the mode, no softening of the path)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)       # no "unreliable" warning
        warnings.filterwarnings("ignore", "the .* is not symmetric")
        bk = af.solve_buckling(fork_beam(elastic), k=2)
    assert bk.load_factors[0] == pytest.approx(1.0, rel=0.02)
    assert bk.reliable[0] and bk.limit_estimate == np.inf
    # the mode is lateral and twisting: the centre line moves along y, not along z
    mode = bk.shapes[:, 0].reshape(-1, 4, 3)
    assert np.abs(mode[:, 0, 1]).max() > 100 * np.abs(mode[:, 0, 2]).max()


@pytest.mark.filterwarnings("ignore:the .* is not symmetric")
@pytest.mark.parametrize("elastic", ["continuum", "structural"])
def test_lateral_torsional_buckling_on_the_nonlinear_path_matches_the_classical_moment(elastic):
    # the path's bifurcation includes the pre-buckling curvature, which raises M_cr by 1 / sqrt((1 - EI_z/EI_y)
    # (1 - GJ/EI_y)) = 1.0123 (Pi & Trahair); measured 1.0157 (continuum) and 1.0139 (structural) at 16 elements,
    # a bifurcation (no load on the mode)
    path = af.solve_buckling(fork_beam(elastic), k=1, method="path")
    cp = path.critical_points[0]
    assert cp.kind == "bifurcation" and cp.located
    assert cp.load_factor == pytest.approx(1.0, rel=0.02)
    prebuckling = 1.0 / np.sqrt((1 - NARROW.Iz / NARROW.Iy) * (1 - STEEL.G * NARROW.torsion_constant /
                                                               (STEEL.E * NARROW.Iy)))
    assert cp.load_factor == pytest.approx(prebuckling, rel=0.005)
    mode = cp.mode.reshape(-1, 4, 3)
    assert np.abs(mode[:, 0, 1]).max() > 100 * np.abs(mode[:, 0, 2]).max()


def test_old_torsion_model_overestimates_lateral_torsional_buckling():
    # the bare section field twists with k G I_p (22.7 G J for 10:1): M_cr is sqrt(22.7) = 4.8 times too high
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        f = af.solve_buckling(fork_beam(torsion="section-field"), k=1).load_factors[0]
    k = NARROW.shear_factor(STEEL.nu)
    assert f == pytest.approx(np.sqrt(k * NARROW.Ip / NARROW.torsion_constant), rel=0.03)


# ---- Euler column: the path's bifurcation and linear buckling agree --------------------------------------------
def column(elastic, factor, elements=8):
    sec = af.Rectangle(width=0.02, height=0.01)
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), elements, sec, STEEL, name="c")
    model = af.Model([beam], elastic=elastic)
    model.clamp(beam, "start")
    PE = np.pi**2 * STEEL.E * sec.Iy / 4.0
    model.force(beam, "end", (-factor * PE, 0.0, 0.0))
    return model, beam


@pytest.mark.parametrize("elastic", ["continuum", "structural"])
def test_column_bifurcation_on_the_path_equals_linear_buckling(elastic):
    # measured at 16 elements: continuum 1.0007999 (path) and 1.0008080 (linear) x 1/1.5, structural 1.0004075 and
    # 1.0004214; 8 elements here
    model, _ = column(elastic, 1.5)
    res = af.solve_static(model, load_steps=6, critical=True)
    assert len(res.critical_points) == 1
    cp = res.critical_points[0]
    assert cp.kind == "bifurcation" and cp.index == 0 and cp.located
    linear = af.solve_buckling(model, k=1)
    assert linear.reliable[0]
    assert cp.load_factor == pytest.approx(linear.load_factors[0], rel=1e-4)   # measured 8e-6 / 2e-5 (8 el.)
    # located to 1e-4 whatever the steps that bracket it
    other = af.solve_static(model, load_steps=2, critical=True).critical_points[0]
    assert other.load_factor == pytest.approx(cp.load_factor, rel=1e-4)
    # the mode bends about the weak axis (deflection along z)
    mode = cp.mode.reshape(-1, 4, 3)
    assert np.abs(mode[:, 0, 2]).max() > 100 * np.abs(mode[:, 0, 1]).max()
    # the state is in equilibrium at the reported factor (located, not interpolated)
    q = cp.state
    r = model.condensation().T.T @ (model.internal(q, 1)[1] - cp.load_factor * model.external_force(q))
    assert np.linalg.norm(r) <= 1e-6 * cp.load_factor * np.linalg.norm(model.condensation().T.T @ model.external_force(q))


def test_branch_switch_continues_on_the_buckled_branch():
    # perfect column under load control stays straight past the bifurcation; with branch_switch it bends
    model, beam = column("continuum", 1.2)
    straight = af.solve_static(model, load_steps=4, critical=True)
    assert abs(straight.displacement(beam, "end")[2]) < 1e-8
    bent = af.solve_static(model, load_steps=4, critical=True, branch_switch=0.01)
    assert len(bent.critical_points) == 1
    # the same branch as a path with a small lateral imperfection (measured tip 0.4345 L and 0.4360 L at 8 elements;
    # the elastica has 0.65 L: the coarse continuum mesh is stiff at large rotation, the known locking)
    imperfect = af.Model([beam])
    imperfect.clamp(beam, "start")
    imperfect.force(beam, "end", model.point_loads[0].vector + np.array([0.0, 0.0, 1e-3 * abs(model.point_loads[0].vector[0])]))
    w = af.solve_static(imperfect, load_steps=20, critical=False).displacement(beam, "end")[2]
    assert bent.displacement(beam, "end")[2] == pytest.approx(w, rel=0.01)


# ---- clamped shallow arch: a limit point the linear analysis cannot see ----------------------------------------
ARCH_SEC = af.Rectangle(width=0.01, height=0.03)       # width in the arch plane
RISE = 8.0 * ARCH_SEC.width / np.sqrt(12.0)
RADIUS = (0.25 + RISE**2) / (2 * RISE)
HALF = np.arcsin(0.5 / RADIUS)


def clamped_arch(elastic="continuum"):
    beam = af.Beam.arc((0.5, RISE - RADIUS, 0), RADIUS, np.pi / 2 + HALF, -2 * HALF, 16, ARCH_SEC, STEEL, name="arch")
    model = af.Model([beam], elastic=elastic)
    for end in ("start", "end"):
        model.clamp(beam, end)
    model.force(beam, beam.length / 2, (0.0, -100.0 * STEEL.E * ARCH_SEC.Iz * RISE, 0.0))
    return model, beam


@pytest.mark.parametrize("elastic", ["continuum", "structural"])
def test_arch_limit_point_from_solve_buckling_path_equals_the_arc_length_path(elastic):
    model, beam = clamped_arch(elastic)
    with pytest.warns(RuntimeWarning, match="unreliable"):
        linear = af.solve_buckling(model, k=2)
    # measured: linear factors 4.15 (antisymmetric) and 6.29 (symmetric), path limit 1.8235 (continuum; structural
    # 4.03, 6.03, 1.7813); the softening of the pre-buckling path flags them (second-order estimate of its limit
    # point: limit_estimate)
    assert not np.any(linear.reliable)
    assert linear.limit_estimate < linear.load_factors[0]
    path = af.solve_buckling(model, k=1, method="path")
    assert path.method == "path" and path.critical_points[0].kind == "limit" and path.critical_points[0].located
    # independent of the location machinery: the discrete maximum of a fine arc-length path, no monitoring
    res = af.solve_arclength(model, arc_length=1e-3, max_steps=200, lam_max=path.load_factors[0] * 1.2,
                             target_iter=2, critical=False)
    lam = np.array(res.load_factors)
    i = int(np.flatnonzero(np.diff(lam) < 0)[0])
    c = np.polyfit(np.arange(3), lam[i - 1:i + 2], 2)
    discrete_max = float(np.polyval(c, -c[1] / (2 * c[0])))
    assert path.load_factors[0] == pytest.approx(discrete_max, rel=2e-3)
    # the second-order estimate is rough (measured 2.71) but well below the linear factors: it is an alarm, not a value
    assert path.load_factors[0] < linear.limit_estimate < linear.load_factors[0]


# ---- the machinery -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [40, 400])
def test_negative_count_is_the_inertia(n):
    rng = np.random.default_rng(n)
    diag = np.concatenate([[-3.0, -1e-3, -2.0], rng.uniform(0.5, 2.0, n - 3)])
    A = sp.diags(diag) + sp.diags(0.05 * rng.standard_normal(n - 1), 1) + sp.diags(0.05 * rng.standard_normal(n - 1), -1)
    A = 0.5 * (A + A.T)
    assert critical.negative_count(sp.csc_matrix(A)) == int(np.sum(np.linalg.eigvalsh(A.toarray()) < 0.0)) == 3


def test_monitoring_off_builds_nothing(monkeypatch):
    model, _ = column("continuum", 0.9)

    def refuse(*args, **kwargs):
        raise AssertionError("PathMonitor built with critical=False")

    monkeypatch.setattr(critical, "PathMonitor", refuse)
    res = af.solve_static(model, load_steps=3, critical=False)
    assert res.critical_points == []


def test_bad_options_are_refused():
    model, _ = column("continuum", 0.5)
    with pytest.raises(ValueError, match="critical must be"):
        af.solve_static(model, critical="yes")
    with pytest.raises(ValueError, match="branch_switch needs"):
        af.solve_static(model, critical=False, branch_switch=0.01)
    with pytest.raises(ValueError, match="method must be"):
        af.solve_buckling(model, method="exact")
    with pytest.raises(ValueError, match="method='path'"):
        af.solve_buckling(model, method="path", load_factor=0.5)


def test_a_roll_up_under_an_end_moment_reports_no_critical_point():
    # the moment's load stiffness is not symmetric: its symmetric part turns indefinite at about 0.59 of the
    # roll-up moment (measured) while no real eigenvalue of the tangent comes near zero; the monitor follows the
    # tangent's own real eigenvalues (determinant sign), so nothing is reported
    sec = af.Rectangle(width=0.02, height=0.01)
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 8, sec, STEEL, name="b")
    model = af.Model([beam])
    model.clamp(beam, "start")
    model.moment(beam, "end", (0.0, -2 * np.pi * STEEL.E * sec.Iy, 0.0))
    res = af.solve_static(model, load_steps=10, critical=True)
    assert res.critical_points == []


def test_det_parity_is_the_sign_of_the_determinant():
    rng = np.random.default_rng(7)
    for _ in range(5):
        A = rng.standard_normal((30, 30)) + 3.0 * np.eye(30)
        assert critical.det_parity(sp.csc_matrix(A)) == int(np.linalg.det(A) < 0.0)


def test_a_perfect_column_past_its_buckling_load_stays_on_the_fundamental_path_without_monitoring():
    # load control of a perfect column past P_cr: the determinant's sign flips at the bifurcation; with monitoring
    # off the step is checked once (a monitor for that step alone) and kept, as a plain Newton solve (Exudyn,
    # Chrono) converges on the straight, unstable branch; the note names the located bifurcation (0.66888 x 1.5).
    # Shortening P L / EA: structural exact (measured rel. 1e-9), continuum 0.93 % short (its linear section field
    # is 0.93 % stiffer axially at nu = 0.3, exact at nu = 0: measured with solve_linear)
    for elastic, rel in (("continuum", 0.012), ("structural", 1e-6)):
        model, beam = column(elastic, 1.5)
        res = af.solve_static(model, load_steps=6, critical=False)
        assert res.critical_points == [] and all(h["converged"] for h in res.history)
        u = res.displacement(beam, "end")
        assert abs(u[1]) < 1e-12 and abs(u[2]) < 1e-12
        P = abs(model.point_loads[0].vector[0])
        sec = beam.section
        assert u[0] == pytest.approx(-P * beam.length / (STEEL.E * sec.area), rel=rel)
        notes = [h["note"] for h in res.history if "note" in h]
        assert len(notes) == 1 and "passed a bifurcation" in notes[0]
        monitored = af.solve_static(model, load_steps=6, critical=True).critical_points[0].load_factor
        assert float(notes[0].split("load factor ")[1].split()[0]) == pytest.approx(monitored, rel=1e-5)


def test_a_jump_to_another_branch_is_still_refused_without_monitoring():
    # the imperfect column at 1.5 P_E in one load step: Newton from the straight state without the monotonicity
    # test converges first on the near-straight (unstable) equilibrium; the step is refused and cut, with or without
    # monitoring, and the solve ends on the bent branch (tip deflection measured 0.6126 L at 8 elements with 1, 2,
    # 4 or 8 load steps). With the test (the default) those corrections grow (Theta 3.1) and the step is cut as
    # diverging before it lands there; the solve ends on the same branch
    model, beam = column("continuum", 1.5)
    imperfect = af.Model([beam])
    imperfect.clamp(beam, "start")
    v = model.point_loads[0].vector
    imperfect.force(beam, "end", v + np.array([0.0, 0.0, 1e-3 * abs(v[0])]))
    plain = NewtonSettings(monotonicity=False)
    res = af.solve_static(imperfect, load_steps=1, critical=False, settings=plain)
    assert any("another branch" in h.get("note", "") for h in res.history)
    assert res.displacement(beam, "end")[2] / beam.length == pytest.approx(0.6126, rel=1e-3)
    default = af.solve_static(imperfect, load_steps=1, critical=False)
    assert "diverging" in default.history[0]["reason"]
    assert default.displacement(beam, "end")[2] / beam.length == pytest.approx(0.6126, rel=1e-3)
    # refused down to min_step: the error names the load step and why (not "failed" after a converged Newton)
    with pytest.raises(af.SolverError, match=r"stopped at load factor 0\.5: the load step to 1 .* converged .* on "
                                             r"another branch"):
        af.solve_static(imperfect, load_steps=1, critical=False, stepping=af.LoadStepping(min_step=0.3),
                        settings=plain)


def test_critical_settings_set_the_location_accuracy():
    # the bracket in the path parameter follows from rtol (sqrt(rtol): at a limit point lambda(t) is flat), and a
    # coarse rtol locates the same crossing to that accuracy
    assert af.CriticalSettings is critical.CriticalSettings
    assert critical.CriticalSettings().bracket_width == pytest.approx(1e-2)
    assert critical.CriticalSettings(rtol=1e-6).bracket_width == pytest.approx(1e-3)
    model, _ = column("continuum", 1.5)
    fine = af.solve_static(model, load_steps=2, critical=True).critical_points[0]
    coarse = af.solve_static(model, load_steps=2, critical=True,
                             critical_settings=critical.CriticalSettings(rtol=1e-2)).critical_points[0]
    assert coarse.located and coarse.load_factor == pytest.approx(fine.load_factor, rel=1e-2)
    for bad in (dict(rtol=0.0), dict(rtol=1.5), dict(jump=0.0), dict(inset=0.6), dict(max_trials=0),
                dict(switch_growth=1.0), dict(newton=1e-9)):
        with pytest.raises(ValueError):
            critical.CriticalSettings(**bad)


def test_displacement_control_locates_the_bifurcation_at_the_load_controlled_force():
    # the end of a clamped column moved along its axis (a prescribed coordinate ramping with the load factor: the
    # located states' d r / d lambda is the tangent along the ramp, CriticalPoint.load_factor the ramp's fraction);
    # the axial force at the crossing equals the bifurcation load of the same supports under load control
    # (clamped-pinned: (4.4934 / pi)^2 = 2.0457 P_E; measured 0.68174159 x 3 P_E = 2.0452 P_E both ways, to 4e-12)
    from ancf_fem.post.resultants import section_forces

    sec = af.Rectangle(width=0.02, height=0.01)
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 8, sec, STEEL, name="c")
    PE = np.pi**2 * STEEL.E * sec.Iy
    moved = af.Model([beam], elastic="structural")
    moved.clamp(beam, "start")
    moved.prescribe(beam, "end", "r", (1.0 - 3.0 * PE / (STEEL.E * sec.area), 0.0, 0.0))
    cp = af.solve_static(moved, load_steps=4, critical=True).critical_points
    assert len(cp) == 1 and cp[0].kind == "bifurcation" and cp[0].located
    N = section_forces(moved, cp[0].state, beam, [0.5]).N[0]
    loaded = af.Model([beam], elastic="structural")
    loaded.clamp(beam, "start")
    for i in loaded.dofs(beam, "end")["r"][1:]:
        loaded.constrain([i], [1.0], 0.0)
    loaded.force(beam, "end", (-3.0 * PE, 0.0, 0.0))
    lam = af.solve_static(loaded, load_steps=4, critical=True).critical_points[0].load_factor
    assert -N / (3.0 * PE) == pytest.approx(lam, rel=1e-9)                # measured 3.6e-13
    assert lam * 3.0 == pytest.approx((4.4934 / np.pi) ** 2, rel=1e-3)


def test_bordered_system_is_scattered_into_its_pattern():
    # the monitor's hyperplane equilibrium factorizes [[K, r_lam], [n^T, 0]] on the reduced pattern plus a full
    # border: its solve satisfies the assembled dense matrix (a wrong scatter position leaves an O(1) residual)
    model, _ = column("structural", 1.2, elements=3)
    mon = critical.PathMonitor(model, model.condensation())
    eq = mon.equilibrium
    z = model.condensation().reduce(model.reference_state())
    _, _, fr, data = eq.residual(z, 0.5, True)
    rng = np.random.default_rng(3)
    normal, b = rng.standard_normal(z.size), rng.standard_normal(z.size + 1)
    x = mon.bordered().factor(data, -fr, normal).solve(b)
    K = eq.red.csr(data).toarray()
    A = np.block([[K, -fr[:, None]], [normal[None, :], np.zeros((1, 1))]])
    # componentwise backward error (Oettli-Prager) at round-off, measured 2e-16; a misplaced entry gives 0.1 - 1
    assert np.max(np.abs(A @ x - b) / (np.abs(A) @ np.abs(x) + np.abs(b))) <= 1e-12


def test_a_square_column_reports_its_double_bifurcation_with_two_modes():
    # two eigenvalues cross zero together (the two bending planes): both are counted, located at one state, and
    # their modes span the null space (from one eigensolve: orthogonal, measured cos 6e-14), at linear buckling's
    # factor (measured 0.66663983 on the path, structural, 8 elements)
    sec = af.Rectangle(width=0.01, height=0.01)
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 8, sec, STEEL, name="c")
    model = af.Model([beam], elastic="structural")
    model.clamp(beam, "start")
    model.force(beam, "end", (-1.5 * np.pi**2 * STEEL.E * sec.Iy / 4.0, 0.0, 0.0))
    cps = af.solve_static(model, load_steps=6, critical=True).critical_points
    assert [p.index for p in cps] == [0, 1] and all(p.located and p.kind == "bifurcation" for p in cps)
    assert cps[0].load_factor == cps[1].load_factor
    a, b = cps[0].mode, cps[1].mode
    assert abs(a @ b) <= 1e-6 * np.linalg.norm(a) * np.linalg.norm(b)
    assert cps[0].load_factor == pytest.approx(af.solve_buckling(model, k=1).load_factors[0], rel=1e-4)


def test_the_monitor_runs_its_trial_equilibria_without_the_monotonicity_test_unless_asked():
    # a trial equilibrium has no cut to fall back on (CriticalSettings.newton)
    assert af.CriticalSettings().newton.monotonicity is False
    assert af.CriticalSettings(newton=NewtonSettings(tol=1e-9)).newton.monotonicity is False
    assert af.CriticalSettings(newton=NewtonSettings(tol=1e-9, monotonicity=True)).newton.monotonicity is True


def test_a_spin_verdict_accounts_for_every_crossing_the_count_saw():
    # two eigenvalues crossed (the inertia rose by 2): the spin's pair is found, the bending mode's left the
    # eigenpairs nearest zero; "spin" would drop a real critical point, so the verdict is left open (None)
    n, E = 5, np.eye(5)

    class Ends:
        pairs = {0.0: (np.array([1.0, 2.0]), E[:, [0, 1]]), 1.0: (np.array([-1.0, 3.0]), E[:, [0, 2]])}

        def _near_zero_pairs(self, z, lam):
            return self.pairs[lam]

    S, z = E[:, [0]], np.zeros(n)
    spin_pairs = critical.PathMonitor._spin_pairs
    assert spin_pairs(Ends(), z, 0.0, S, z, 1.0, S, 2, 0) is None
    assert spin_pairs(Ends(), z, 0.0, S, z, 1.0, S, 1, 1) is True      # one crossing, the spin's
