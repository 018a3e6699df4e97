"""Hard cases: bad input through the Python API. Non-finite numbers anywhere, zero-length and duplicated nodes,
non-positive moduli, densities and sizes, Poisson ratios outside (-1, 0.5), loads on beams that are not in the model,
an unsupported (free-floating) static model, and a Newton failure at a load step. Each must be refused with a
ValueError that names the offending input, or fail with a SolverError that says what happened; never return NaN.
"""
import math
import re

import numpy as np
import pytest

import ancf_fem as af

NAN, INF = math.nan, math.inf
STEEL = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SECTION = af.Rectangle(width=0.02, height=0.01)
NON_POSITIVE = [NAN, INF, -INF, 0.0, -1.0]


def _straight(**kw):
    args = dict(start=(0, 0, 0), end=(1, 0, 0), elements=3, section=SECTION, material=STEEL, name="arm")
    args.update(kw)
    return af.Beam.straight(**args)


def _cantilever(elastic="continuum"):
    beam = _straight()
    model = af.Model([beam], elastic=elastic)
    model.clamp(beam, "start")
    return beam, model


# ---- material and section ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("value", NON_POSITIVE)
@pytest.mark.parametrize("field", ["E", "rho", "G"])
def test_material_refuses_non_finite_or_non_positive_moduli_and_density(field, value):
    kw = {"E": 2.1e11, "nu": 0.3, "rho": 7850.0}
    if field == "G":
        kw.pop("nu")
    kw[field] = value
    with pytest.raises(ValueError, match=rf"^{field} must be a finite positive number"):
        af.Material(**kw)


@pytest.mark.parametrize("nu", [NAN, INF, -INF, -1.0, -1.5, 0.5, 0.6])
def test_material_refuses_poisson_ratio_outside_minus_one_to_one_half(nu):
    with pytest.raises(ValueError, match=r"^nu must "):
        af.Material(E=2.1e11, nu=nu)


def test_material_accepts_poisson_ratio_just_inside_the_bounds():
    for nu in (-0.999, 0.4999):
        assert af.Material(E=1.0, nu=nu).G == pytest.approx(1.0 / (2 * (1 + nu)))


@pytest.mark.parametrize("value", NON_POSITIVE)
@pytest.mark.parametrize("make, field", [(lambda v: af.Rectangle(v, 0.01), "width"),
                                         (lambda v: af.Rectangle(0.01, v), "height"),
                                         (lambda v: af.Circle(v), "diameter")])
def test_sections_refuse_non_finite_or_non_positive_sizes(make, field, value):
    with pytest.raises(ValueError, match=rf"^{field} must be a finite positive number"):
        make(value)


# ---- geometry ------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("nodes", [[0, 0.5, 0.5, 1], [0, 0, 0.5, 1], [0, 0.5, 1, 1], [0, 0.6, 0.5, 1],
                                   [0, NAN, 0.5, 1], [0, 0.3, INF, 1], [0.1, 0.3, 0.5, 1], [0, 0.5, 1]])
def test_beam_refuses_duplicated_zero_length_reversed_or_non_finite_nodes(nodes):
    with pytest.raises(ValueError, match=r"^nodes must"):
        _straight(nodes=nodes)


@pytest.mark.parametrize("kw, name", [({"start": (NAN, 0, 0)}, "start"), ({"end": (0, INF, 0)}, "end"),
                                      ({"end": (0, 0, 0)}, "end"), ({"elements": 0}, "elements"),
                                      ({"y_axis": (1, 0, 0)}, "y_axis"), ({"y_axis": (NAN, 1, 0)}, "y_axis")])
def test_straight_beam_refuses_non_finite_or_zero_length_geometry(kw, name):
    with pytest.raises(ValueError, match=rf"^{name} must"):
        _straight(**kw)


@pytest.mark.parametrize("kw, name", [({"radius": NAN}, "radius"), ({"radius": 0.0}, "radius"),
                                      ({"angle": 0.0}, "angle"), ({"angle": INF}, "angle"),
                                      ({"center": (0, NAN, 0)}, "center"), ({"normal": (0, 0, 0)}, "normal")])
def test_arc_refuses_non_finite_or_degenerate_geometry(kw, name):
    args = dict(center=(0, 0, 0), radius=1.0, start_angle=0.0, angle=1.0, elements=2, section=SECTION,
                material=STEEL)
    args.update(kw)
    with pytest.raises(ValueError, match=rf"^{name} must"):
        af.Beam.arc(**args)


def _reference(n=3):
    ref = np.tile([0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1.0], (n, 1))
    ref[:, 0] = np.linspace(0, 1, n)
    return ref


def test_general_beam_refuses_duplicated_nodes_and_non_finite_reference():
    with pytest.raises(ValueError, match="nodes must be distinct"):
        af.Beam("b", [0, 0.5, 0.5], _reference(), SECTION, STEEL)
    ref = _reference()
    ref[1, 7] = NAN
    with pytest.raises(ValueError, match="reference coordinates of beam 'b' must be finite"):
        af.Beam("b", [0, 0.5, 1], ref, SECTION, STEEL)


def test_general_beam_refuses_non_finite_node_arc_lengths():
    with pytest.raises(ValueError, match="nodes"):
        af.Beam("b", [0, NAN, 1], _reference(), SECTION, STEEL)


@pytest.mark.parametrize("elastic", ["continuum", "structural"])
def test_model_refuses_a_reference_whose_section_vectors_are_parallel(elastic):
    ref = _reference()
    ref[:, 9:12] = ref[:, 6:9]                       # r_z = r_y: no section
    with pytest.raises(ValueError, match=r"inverted|degenerate"):
        af.Model([af.Beam("b", [0, 0.5, 1], ref, SECTION, STEEL)], elastic=elastic).internal(ref.reshape(-1))


# ---- loads and supports --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("bad", [(NAN, 0, 0), (0, INF, 0), (0, 0, -INF), (1, 2), "up"])
@pytest.mark.parametrize("apply, name", [
    (lambda m, b, v: m.force(b, "end", v), "F"), (lambda m, b, v: m.moment(b, "end", v), "M"),
    (lambda m, b, v: m.gravity(v), "g"), (lambda m, b, v: m.line_load(b, v), "q"),
    (lambda m, b, v: m.prescribe(b, "end", "r", v), "value")])
def test_loads_and_prescribed_values_refuse_non_finite_or_malformed_vectors(apply, name, bad):
    beam, model = _cantilever()
    with pytest.raises(ValueError, match=rf"^{name} must be a sequence of 3 finite numbers"):
        apply(model, beam, bad)


@pytest.mark.parametrize("where", [NAN, INF, -0.1, 1.5, "middle"])
def test_loads_refuse_points_off_the_beam(where):
    beam, model = _cantilever()
    with pytest.raises(ValueError, match=r"^where "):
        model.force(beam, where, (0, 0, 1))


def test_force_refuses_non_finite_section_offsets_and_constraints_non_finite_coefficients():
    beam, model = _cantilever()
    with pytest.raises(ValueError, match="y and z must be finite"):
        model.force(beam, "end", (0, 0, 1), y=NAN)
    with pytest.raises(ValueError, match="coefficients and rhs must be finite"):
        model.constrain([0], [1.0], INF)


@pytest.mark.parametrize("apply", [
    lambda m: m.force("missing", "end", (0, 0, 1)), lambda m: m.moment("missing", "end", (0, 0, 1)),
    lambda m: m.line_load("missing", (0, 0, 1)), lambda m: m.clamp("missing"), lambda m: m.pin("missing", "end"),
    lambda m: m.prescribe("missing", "end", "r", (0, 0, 0)), lambda m: m.fix_all(_straight(name="missing"))])
def test_loads_and_supports_on_a_beam_not_in_the_model_are_refused_by_name(apply):
    _, model = _cantilever()
    with pytest.raises(ValueError, match=r"beam 'missing' is not part of this model \(beams: \['arm'\]\)"):
        apply(model)


def test_a_beam_object_with_the_name_of_a_model_beam_but_not_in_the_model_is_refused():
    _, model = _cantilever()
    with pytest.raises(ValueError, match="this Beam object is not the one in the model"):
        model.force(_straight(), "end", (0, 0, 1))


# ---- states passed to the model ------------------------------------------------------------------------------------
@pytest.mark.parametrize("bad", [NAN, INF])
@pytest.mark.parametrize("elastic", [
    "continuum",
    "structural"])
def test_internal_refuses_a_non_finite_state(elastic, bad):
    beam, model = _cantilever(elastic)
    q = model.reference_state()
    q[model.dofs(beam, "end")["r"][2]] = bad
    with pytest.raises(ValueError, match=r"finite"):
        model.internal(q, 2)


def test_internal_refuses_a_state_of_the_wrong_shape():
    _, model = _cantilever()
    with pytest.raises(ValueError, match=rf"q must have shape \({model.n},\)"):
        model.internal(np.zeros(model.n - 1))


# ---- solver arguments ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kw, name", [({"load_steps": 0}, "load_steps"), ({"load_steps": 2.5}, "load_steps"),
                                      ({"tol": NAN}, "tol"), ({"tol": -1e-8}, "tol")])
def test_solve_static_refuses_bad_step_count_and_tolerance(kw, name):
    _, model = _cantilever()
    with pytest.raises(ValueError, match=rf"^{name} must"):
        af.solve_static(model, **kw)


@pytest.mark.parametrize("max_iter", [0, -1])
def test_solve_static_refuses_a_non_positive_iteration_limit(max_iter):
    beam, model = _cantilever()
    model.force(beam, "end", (0, 0, -1.0))
    with pytest.raises(ValueError, match="max_iter"):
        af.solve_static(model, 1, max_iter=max_iter)


@pytest.mark.parametrize("q_start", ["nan", "short"])
def test_solve_static_refuses_a_non_finite_or_misshapen_start_state(q_start):
    beam, model = _cantilever()
    model.force(beam, "end", (0, 0, -1.0))
    q = np.full(model.n, NAN) if q_start == "nan" else np.zeros(3)
    with pytest.raises(ValueError, match="q_start"):
        af.solve_static(model, 1, q_start=q)


@pytest.mark.parametrize("arc_length", [NAN, -1.0, 0.0])
def test_solve_arclength_refuses_a_non_positive_arc_length(arc_length):
    beam, model = _cantilever()
    model.force(beam, "end", (0, 0, -1.0))
    with pytest.raises(ValueError, match="arc_length must be a finite positive number"):
        af.solve_arclength(model, arc_length=arc_length)


def test_solve_arclength_without_loads_says_there_is_nothing_to_follow():
    _, model = _cantilever()
    with pytest.raises(ValueError, match=r"load"):
        af.solve_arclength(model)


# ---- unsupported (free-floating) model ------------------------------------------------------------------------------
def _free(elastic, load):
    beam = _straight(elements=4)
    model = af.Model([beam], elastic=elastic)
    if load == "unbalanced":
        model.force(beam, "end", (0, 0, 10.0))
    else:                                            # self-equilibrated: a rigid motion is still free
        model.force(beam, "end", (10.0, 0, 0))
        model.force(beam, "start", (-10.0, 0, 0))
    return model


@pytest.mark.parametrize("elastic", ["continuum", "structural"])
def test_free_floating_static_model_is_refused_before_any_solve_naming_all_six_modes(elastic):
    model = _free(elastic, "unbalanced")
    with pytest.raises(ValueError, match="6 free rigid-body mode") as info:
        af.solve_static(model, load_steps=1)
    for word in ("translation along x", "translation along z", "rotation about y"):
        assert word in str(info.value)
    model.pin(model.beams[0], "start")                 # a pin leaves exactly the three rotations free
    assert model.free_rigid_modes() == [f"rotation about {a} of beam '{model.beams[0].name}'" for a in "xyz"]


FREE_REASON = ("a free-floating model is not detected: solve_static reports only 'static solve failed at load factor "
               "1.5e-05 ... residual ...' after 17 cut-backs (continuum: a self-equilibrated load even 'converges' with "
               "an arbitrary rigid motion), and solve_linear returns NaN (structural) or 1e10 m (continuum)")


@pytest.mark.parametrize("load", ["unbalanced", "balanced"])
@pytest.mark.parametrize("elastic", ["continuum", "structural"])
def test_free_floating_static_model_is_reported_as_singular_naming_the_free_rigid_modes(elastic, load):
    model = _free(elastic, load)
    with pytest.raises((af.SolverError, ValueError), match=r"(?i)singular|rigid|unsupported|support"):
        af.solve_static(model, load_steps=1)


@pytest.mark.parametrize("elastic", ["continuum", "structural"])
def test_linear_solve_of_a_free_floating_model_raises_instead_of_returning_nan_or_garbage(elastic):
    model = _free(elastic, "unbalanced")
    with pytest.raises((af.SolverError, ValueError)):
        af.solve_linear(model)


# ---- Newton failure at a load step ---------------------------------------------------------------------------------
def test_newton_failure_past_a_limit_point_reports_step_iterations_residuals_and_last_converged_state():
    # load control cannot pass the limit point of a shallow arch (limit at 0.667 of this load, see
    # test_limit_points.py): with 8 iterations per step the step to 0.7 fails, is cut to 0.65 (converges), fails
    # again at 0.7 and the cut-back limit 0.05 stops the solve. Past the limit the corrections grow: Newton's
    # monotonicity test hands the step back early (measured: after 1-3 corrections, Theta 1.4-5.6), and says so
    width = 0.01
    rise = 3.5 * width / math.sqrt(12)
    radius = (0.25 + rise**2) / (2 * rise)
    half = math.asin(0.5 / radius)
    beam = af.Beam.arc((0.5, rise - radius, 0), radius, math.pi / 2 + half, -2 * half, 8,
                       af.Rectangle(width=width, height=0.03), STEEL, name="arch")
    model = af.Model([beam], elastic="structural")
    for end in ("start", "end"):
        model.pin(beam, end)
        model.prescribe(beam, end, "r_z", (0, 0, 1))
    model.force(beam, beam.length / 2, (0, -1.5 * 442.4, 0))
    with pytest.raises(af.SolverError) as info:
        af.solve_static(model, load_steps=10, max_iter=8, min_step=0.05)
    err = info.value
    last = err.history[-1]
    assert not last["converged"] and last["load_factor"] == pytest.approx(0.7)
    assert last["iterations"] == len(last["residuals"]) - 1 < 8         # each correction evaluated; cut early
    assert "diverging" in last["reason"] and "monotonicity test" in last["reason"]
    # the message states the failed load factor, the step, the iterations, the residual and the reason of the history
    m = re.match(r"static solve failed at load factor ([0-9.e+-]+) \(step ([0-9.e+-]+) after cut-backs\): "
                 r"(\d+) iterations, residual ([0-9.e+-]+) \((.+)\)$", str(err))
    assert m, str(err)
    assert m.group(5) == last["reason"]
    assert float(m.group(1)) == pytest.approx(last["load_factor"], rel=1e-5)
    assert float(m.group(2)) == pytest.approx(0.05, rel=1e-2)
    assert int(m.group(3)) == last["iterations"]
    assert float(m.group(4)) == pytest.approx(last["residuals"][-1], rel=1e-3)
    # err.state is the last converged state (load factor 0.65), finite and in equilibrium there
    converged = [h["load_factor"] for h in err.history if h["converged"]]
    assert converged[-1] == pytest.approx(0.65)
    q = err.state
    assert np.all(np.isfinite(q))
    cond = model.condensation()
    f = model.external_force(q)
    r = cond.T.T @ (model.internal(q, 1)[1] - 0.65 * f)
    assert np.linalg.norm(r) <= 1e-6 * 0.65 * np.linalg.norm(cond.T.T @ f)
    crown = model.position(q, beam, beam.length / 2)[1]
    assert 0.0 < rise - crown < 0.6 * rise                       # still on the rising branch (limit at 0.59 rise)
