"""The supports check's decision from the supports alone (``Model._held_by_a_node``: a node whose r and two
non-parallel vectors are fixed, or a clamped straight cable) agrees with the singular value decompositions of the
constraint rows on the rigid modes, on held models and on the ones it leaves to them."""
import numpy as np
import pytest

import ancf_fem as af

STEEL = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
BAR = af.Rectangle(0.01, 0.01)


def _straight(start, end, support, element=None, elastic="continuum"):
    b = af.Beam.straight(start, end, 4, BAR, STEEL, element=element)
    m = af.Model([b], elastic=elastic)
    if support:
        getattr(m, support)(b, "start")
    return m


def _arc(element=None, support="clamp"):
    b = af.Beam.arc((0.0, 0.0, 0.0), 1.0, 0.0, 1.0, 4, BAR, STEEL, **({"element": element} if element else {}))
    m = af.Model([b])
    getattr(m, support)(b, "start")
    return m


def _two_beams(connected: bool):
    a = af.Beam.straight((0, 0, 0), (1, 0, 0), 2, BAR, STEEL, name="a")
    b = af.Beam.straight((1, 0, 0), (2, 0, 0), 2, BAR, STEEL, name="b")
    m = af.Model([a, b])
    m.clamp(a, "start")
    if connected:
        m.connect(a, "end", b, "start")
    return m


HELD = [  # models the test decides: held, no free mode
    lambda: _straight((0, 0, 0), (1, 0, 0), "clamp"),
    lambda: _straight((0, 0, 0), (1, 0, 0), "clamp", elastic="structural"),
    lambda: _straight((0, 2, 1), (1, 3, -1), "fix_all"),
    lambda: _straight((0, 0, 0), (1, 0, 0), "clamp", element="cable"),
    lambda: _straight((0, 1, 0), (1, 1, 0), "clamp", element="cable"),        # off the origin's axes
    lambda: _straight((0, 1, 2), (1, 2, 3), "clamp", element="cable"),        # oblique
    lambda: _straight((0.3, -1, 2), (0.3, -1, 5), "fix_all", element="cable"),
    lambda: _arc(),
    lambda: _arc(support="fix_all"),
]
UNDECIDED = [  # models left to the decompositions (with the free modes they name)
    lambda: _straight((0, 0, 0), (1, 0, 0), None),
    lambda: _straight((0, 0, 0), (1, 0, 0), "pin"),
    lambda: _straight((0, 0, 0), (1, 0, 0), "pin", element="cable"),
    lambda: _two_beams(True),
    lambda: _two_beams(False),
]


@pytest.mark.parametrize("build", HELD)
def test_held_models_have_no_free_mode_by_either_test(build):
    m = build()
    assert m._held_by_a_node()
    assert m._free_rigid_modes_decomposed() == []
    assert m.free_rigid_modes() == []
    m.check_supported()


@pytest.mark.parametrize("build", UNDECIDED)
def test_undecided_models_go_to_the_decompositions(build):
    m = build()
    assert not m._held_by_a_node()
    assert m.free_rigid_modes() == m._free_rigid_modes_decomposed()


def test_the_counts_of_free_modes_left_to_the_decompositions():
    counts = [len(build().free_rigid_modes()) for build in UNDECIDED]
    # free: 6; pin: the 3 rotations; pinned cable: 2 (its spin moves nothing); connected: 0; unconnected: 6
    assert counts == [6, 3, 2, 0, 6]


def test_a_cable_whose_tangent_is_held_in_one_direction_only_is_left_to_the_decompositions():
    """r fixed and one constraint on r_x: w x t may still turn in the other direction, one free rotation."""
    b = af.Beam.straight((0, 1, 0), (1, 1, 0), 4, BAR, STEEL, element="cable")
    m = af.Model([b])
    m.pin(b, "start")
    m.constrain(m.dofs(b, "start")["r_x"], [0.0, 0.0, 1.0], 0.0)
    assert not m._held_by_a_node()
    assert len(m.free_rigid_modes()) == 1
