"""Tests that bad input is refused early with a ValueError naming the parameter and the offending value."""
import math
import re

import numpy as np
import pytest

import ancf_fem as af

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(width=0.02, height=0.01)


def _refused(call, *words):
    """call() raises ValueError whose message contains every word (case-sensitive, literal)."""
    with pytest.raises(ValueError) as err:
        call()
    msg = str(err.value)
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"
    return msg


def _beam(name="arm", elements=4):
    return af.Beam.straight(start=(0, 0, 0), end=(1, 0, 0), elements=elements, section=SEC, material=MAT, name=name)


@pytest.mark.parametrize("E, shown", [(0.0, "0.0"), (-2.0, "-2.0"), (math.nan, "nan"), (math.inf, "inf"),
                                      (-math.inf, "-inf")])
def test_material_refuses_non_positive_or_non_finite_E(E, shown):
    _refused(lambda: af.Material(E=E, nu=0.3, rho=7850.0), "E", shown)


@pytest.mark.parametrize("rho, shown", [(0.0, "0.0"), (-1.0, "-1.0"), (math.nan, "nan"), (math.inf, "inf")])
def test_material_refuses_non_positive_or_non_finite_rho(rho, shown):
    _refused(lambda: af.Material(E=2.1e11, nu=0.3, rho=rho), "rho", shown)


@pytest.mark.parametrize("nu, shown", [(0.5, "0.5"), (-1.0, "-1.0"), (0.7, "0.7"), (math.nan, "nan"),
                                       (-1.5, "-1.5")])
def test_material_refuses_nu_outside_minus_one_to_one_half(nu, shown):
    _refused(lambda: af.Material(E=2.1e11, nu=nu, rho=7850.0), "nu", shown)


def test_material_accepts_nu_just_inside_its_range():
    assert af.Material(E=1.0, nu=0.4999).nu == 0.4999
    assert af.Material(E=1.0, nu=-0.999).nu == -0.999


def test_material_refuses_shear_modulus_that_implies_nu_out_of_range():
    _refused(lambda: af.Material(E=1.0, G=0.3, rho=1.0), "nu", "0.666")


def test_material_refuses_contradictory_nu_and_G():
    with pytest.raises(ValueError, match="G"):
        af.Material(E=2.1e11, nu=0.3, G=5.0e10, rho=7850.0)


def test_material_refuses_non_numeric_nu_naming_it():
    _refused(lambda: af.Material(E=2.1e11, nu="abc", rho=7850.0), "nu", "abc")


@pytest.mark.parametrize("field", ["width", "height"])
@pytest.mark.parametrize("value, shown", [(0.0, "0.0"), (-0.01, "-0.01"), (math.nan, "nan")])
def test_rectangle_refuses_non_positive_sizes(field, value, shown):
    kw = {"width": 0.02, "height": 0.01, field: value}
    msg = _refused(lambda: af.Rectangle(**kw), field, shown)
    other = "height" if field == "width" else "width"
    assert other not in msg


@pytest.mark.parametrize("elements, shown", [(0, "0"), (-1, "-1"), (2.5, "2.5"), (True, "True"), ("3", "'3'")])
def test_beam_refuses_elements_that_are_not_a_positive_integer(elements, shown):
    _refused(lambda: af.Beam.straight((0, 0, 0), (1, 0, 0), elements, SEC, MAT), "elements", shown)


@pytest.mark.parametrize("elements", [0, -1, 2.5])
def test_arc_and_helix_refuse_bad_elements(elements):
    _refused(lambda: af.Beam.arc((0, 0, 0), 1.0, 0.0, 1.0, elements, SEC, MAT), "elements", str(elements))
    _refused(lambda: af.Beam.helix((0, 0, 0), 1.0, 0.5, 1.0, elements, SEC, MAT), "elements", str(elements))


def test_zero_length_beam_is_refused_naming_end():
    _refused(lambda: af.Beam.straight((1.0, 2.0, 3.0), (1.0, 2.0, 3.0), 2, SEC, MAT), "end", "[1.0, 2.0, 3.0]")


def test_bad_node_fractions_are_refused():
    _refused(lambda: af.Beam.straight((0, 0, 0), (1, 0, 0), 3, SEC, MAT, nodes=[0.0, 0.5, 0.4, 1.0]), "nodes")
    _refused(lambda: af.Beam.straight((0, 0, 0), (1, 0, 0), 3, SEC, MAT, nodes=[0.0, 0.5, 1.0]), "nodes")
    _refused(lambda: af.Beam.straight((0, 0, 0), (1, 0, 0), 2, SEC, MAT, nodes=[0.1, 0.5, 1.0]), "nodes")


@pytest.mark.parametrize("where", [1.5, -0.1, 1.0 + 1e-6])
def test_loads_outside_the_beam_are_refused_naming_the_value(where):
    beam = _beam()
    model = af.Model([beam])
    shown = repr(where)
    _refused(lambda: model.force(beam, where, (0, 0, 1.0)), "where", shown)
    _refused(lambda: model.moment(beam, where, (0, 1.0, 0)), "where", shown)


def test_unknown_load_position_word_is_refused():
    beam = _beam()
    model = af.Model([beam])
    _refused(lambda: model.force(beam, "middle", (0, 0, 1.0)), "where", "'middle'")


@pytest.mark.parametrize("support", ["clamp", "pin", "fix_all"])
def test_support_outside_the_beam_is_refused_naming_the_value(support):
    beam = _beam()
    model = af.Model([beam])
    _refused(lambda: getattr(model, support)(beam, 1.5), "1.5")


@pytest.mark.parametrize("support", ["clamp", "pin", "fix_all"])
def test_support_at_a_point_that_is_not_a_node_is_refused(support):
    beam = _beam()
    model = af.Model([beam])
    msg = _refused(lambda: getattr(model, support)(beam, 0.3), "0.3", "not a node")
    assert not model._fixed, msg


def test_support_error_names_the_where_parameter():
    beam = _beam()
    model = af.Model([beam])
    _refused(lambda: model.clamp(beam, 0.3), "where", "0.3")


def test_dofs_refuses_node_index_out_of_range():
    beam = _beam()
    model = af.Model([beam])
    _refused(lambda: model.dofs(beam, 5), "node", "5")
    _refused(lambda: model.dofs(beam, -1), "node", "-1")


def test_unknown_elastic_model_is_refused():
    _refused(lambda: af.Model([_beam()], elastic="hyperelastic"), "elastic", "'hyperelastic'")


def test_duplicate_beam_names_are_refused():
    a, b = _beam("arm"), _beam("arm")
    _refused(lambda: af.Model([a, b]), "names", "arm")


def test_empty_model_is_refused():
    _refused(lambda: af.Model([]), "beams")


@pytest.mark.parametrize("action", ["force", "moment", "line_load", "clamp", "pin", "dofs"])
def test_load_or_support_on_a_beam_not_in_the_model_is_refused(action):
    beam, other = _beam("arm"), _beam("other")
    model = af.Model([beam])
    calls = {
        "force": lambda: model.force(other, "end", (0, 0, 1.0)),
        "moment": lambda: model.moment(other, "end", (0, 1.0, 0)),
        "line_load": lambda: model.line_load(other, (0, 0, 1.0)),
        "clamp": lambda: model.clamp(other, "start"),
        "pin": lambda: model.pin(other, "start"),
        "dofs": lambda: model.dofs("other", 0),
    }
    _refused(calls[action], "other", "not part of this model")


def test_a_different_beam_object_with_a_models_beam_name_is_refused():
    beam, twin = _beam("arm"), _beam("arm")
    model = af.Model([beam])
    _refused(lambda: model.force(twin, "end", (0, 0, 1.0)), "arm", "not the one in the model")


@pytest.mark.parametrize("F", [(0, 0), (0, 0, math.nan), (1, 2, 3, 4)])
def test_force_vector_must_have_three_finite_components(F):
    beam = _beam()
    model = af.Model([beam])
    _refused(lambda: model.force(beam, "end", F), "F")


def test_state_of_wrong_size_is_refused():
    model = af.Model([_beam()])
    _refused(lambda: model.strain_energy(np.zeros(model.n - 1)), "q", str(model.n))


@pytest.mark.parametrize("steps", [0, -2, 1.5])
def test_solve_static_refuses_bad_load_steps(steps):
    beam = _beam()
    model = af.Model([beam])
    model.clamp(beam)
    _refused(lambda: af.solve_static(model, load_steps=steps), "load_steps", str(steps))


def test_messages_show_the_value_not_a_placeholder():
    msg = _refused(lambda: af.Rectangle(width=-3.25, height=1.0), "width")
    assert re.search(r"-3\.25", msg)
