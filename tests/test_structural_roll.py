"""Roll invariance (issue 12): an isotropic section (circle, square) gives the same answers whatever the roll of its
section axes about the beam axis (``y_axis`` of Beam.straight), and the same answers in a rotated and shifted copy of
the whole problem: static tip load (large deflection) and natural frequencies, both elastic models."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import ancf_fem as af

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SECTIONS = {"circle": af.Circle(diameter=0.02), "square": af.Rectangle(width=0.02, height=0.02)}
ROLLS = (0.3, 0.9, 1.7, 2.9, -1.2)
TURN = Rotation.from_rotvec([0.4, -1.1, 0.7]).as_matrix()
SHIFT = np.array([3.0, -2.0, 1.0])


def _answers(elastic, section, roll, R=np.eye(3), c=np.zeros(3)):
    """Tip displacement under a tip load P L^2/EI = 1 (not in a symmetry plane) and the 6 lowest
    frequencies of the clamped beam, both expressed in the unrotated problem's axes."""
    y = R @ np.array([0.0, np.cos(roll), np.sin(roll)])
    beam = af.Beam.straight(c, c + R @ np.array([1.0, 0, 0]), 4, section, MAT, y_axis=y, name="b")
    EI = MAT.E * section.Iy
    model = af.Model([beam], elastic=elastic)
    model.clamp(beam, "start")
    model.force(beam, "end", R @ (1.0 * EI * np.array([0, 0.3, -1.0]) / np.sqrt(1.09)))
    d = R.T @ af.solve_static(model, load_steps=2, tol=1e-12).displacement(beam, "end")
    free = af.Model([beam], elastic=elastic)
    free.clamp(beam, "start")
    return d, af.solve_modes(free, k=6).omega


@pytest.mark.parametrize("name", sorted(SECTIONS))
@pytest.mark.parametrize("elastic", ["structural", "continuum"])
def test_rolled_section_and_moved_problem_give_the_same_tip_and_frequencies(elastic, name):
    section = SECTIONS[name]
    d0, w0 = _answers(elastic, section, 0.0)
    cases = [_answers(elastic, section, a) for a in ROLLS] + [_answers(elastic, section, 0.5, TURN, SHIFT)]
    tip = max(np.linalg.norm(d - d0) / np.linalg.norm(d0) for d, _ in cases)
    freq = max(np.max(np.abs(w / w0 - 1)) for _, w in cases)
    assert freq < 1e-10                                   # measured 4e-12 (structural), 1.4e-11 (continuum)
    if elastic == "continuum" and name == "square":
        # not a frame effect: the St. Venant-Kirchhoff energy of a square bar carries the section's fourth
        # moments, which are not isotropic (int y^4 dA = a^6/80 != 3 int y^2 z^2 dA = a^6/48), so in large
        # deflection the continuum square is (slightly) stiffer along its diagonals; measured 7e-6 here
        assert 1e-8 < tip < 1e-4
    else:
        assert tip < 1e-10                                # measured 1e-14 to 2e-14
