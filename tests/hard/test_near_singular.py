"""Hard cases: near-singular states. Section vectors nearly parallel or nearly zero (a crushed section), an element
turned inside out, a collapsed element: ``Model.internal`` must raise a clear ValueError or return finite numbers,
never NaN; and a static solve under a load that crushes the section must converge or raise SolverError with its
history, never return NaN.
"""
import numpy as np
import pytest

import ancf_fem as af

STEEL = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SECTION = af.Rectangle(width=0.02, height=0.01)
EA = STEEL.E * SECTION.area
MODELS = ["continuum", "structural"]


def _one_element(elastic):
    beam = af.Beam.straight((0, 0, 0), (0.5, 0.1, 0), 1, SECTION, STEEL, name="e")
    return beam, af.Model([beam], elastic=elastic)


def _state(model, kind):
    """A near-singular state of a one-element model: (2 nodes, 4 vectors r, r_x, r_y, r_z, 3)."""
    Q = model.reference_state().reshape(2, 4, 3).copy()
    if kind == "r_z nearly parallel to r_y":
        Q[1, 3] = Q[1, 2] + 1e-9 * Q[1, 3]
    elif kind == "r_z equal to r_y":
        Q[1, 3] = Q[1, 2]
    elif kind == "section crushed to 1e-9":
        Q[:, 2:] *= 1e-9
    elif kind == "section crushed to zero at one node":
        Q[1, 2:] = 0.0
    elif kind == "section crushed to zero":
        Q[:, 2:] = 0.0
    elif kind == "inside out (r_z reversed)":
        Q[:, 3] *= -1.0
    elif kind == "inside out (element reversed)":
        Q[:, 1] *= -1.0
        Q[:, 0] = Q[::-1, 0]
    elif kind == "nodes coincide":
        Q[1, 0] = Q[0, 0]
    elif kind == "slope r_x zero":
        Q[:, 1] = 0.0
    return Q.reshape(-1)


KINDS = ["r_z nearly parallel to r_y", "r_z equal to r_y", "section crushed to 1e-9",
         "section crushed to zero at one node", "section crushed to zero", "inside out (r_z reversed)",
         "inside out (element reversed)", "nodes coincide", "slope r_x zero"]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("elastic", MODELS)
def test_internal_at_near_singular_state_raises_clear_error_or_is_finite(elastic, kind):
    beam, model = _one_element(elastic)
    q = _state(model, kind)
    try:
        U, R, K = model.internal(q, 2)
    except ValueError as err:
        msg = str(err)
        # a clear message names what is wrong with the state
        assert any(word in msg for word in ("r_y", "r_z", "r_x", "section", "degenerate")), msg
        return
    assert np.isfinite(U) and np.all(np.isfinite(R)) and np.all(np.isfinite(K.data))
    assert U >= 0.0                                      # both energies are sums of squares
    # a state this far from the reference stores energy of the order EA L (except the mirror image, below)
    if not kind.startswith("inside out") or elastic == "structural":
        assert U > 1e-3 * EA * beam.length


def test_mirror_image_element_has_zero_continuum_energy_but_positive_structural_energy():
    # St. Venant-Kirchhoff sees only C = F^T F, which a reflection leaves at I: the continuum model cannot tell a
    # mirror-image (inside-out) element from the reference. The structural model measures the axial strain along
    # r_y x r_z and so charges the inversion (Gamma_1 = -1 against +1).
    energies = {}
    for elastic in MODELS:
        beam, model = _one_element(elastic)
        energies[elastic] = model.strain_energy(_state(model, "inside out (r_z reversed)")) / (EA * beam.length)
    assert energies["continuum"] < 1e-20
    assert energies["structural"] > 0.5                   # measured 2.0 = EA (2)^2 / 2 per unit EA L


@pytest.mark.parametrize("factor", [1.0, 1000.0])
@pytest.mark.parametrize("elastic", MODELS)
def test_static_solve_under_a_section_crushing_load_converges_or_raises_solver_error_never_nan(elastic, factor):
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 4, SECTION, STEEL, name="arm")
    model = af.Model([beam], elastic=elastic)
    model.clamp(beam, "start")
    F = factor * EA                                       # a pair of forces squeezing the tip section across y
    model.force(beam, "end", (0, -F, 0), y=0.5 * SECTION.width)
    model.force(beam, "end", (0, F, 0), y=-0.5 * SECTION.width)
    try:
        res = af.solve_static(model, load_steps=4, max_iter=20)
    except af.SolverError as err:
        assert err.history and not err.history[-1]["converged"]
        assert err.state is not None and np.all(np.isfinite(err.state))
        return
    q = res.state
    assert np.all(np.isfinite(q))
    cond = model.condensation()
    r = cond.T.T @ (model.internal(q, 1)[1] - model.external_force(q))
    assert np.linalg.norm(r) <= 1e-6 * np.linalg.norm(cond.T.T @ model.external_force(q))
    # at 1000 EA the tip section is crushed through: r_y reversed (measured -9.47 continuum, -6.89 structural)
    ry = q[model.dofs(beam, "end")["r_y"]]
    print(f"\n{elastic} F = {factor:g} EA: converged in {res.iterations} iterations, tip r_y = {ry.round(4).tolist()}")
    assert factor < 10 or ry[1] < 0
