"""Hard cases: Poisson locking of the continuum model (REFERENCE.md section 6, DESIGN.md "Physics decisions").

A linear section field cannot contract laterally in bending, so with the full isotropic law a beam bends as if its
modulus were E (1 - nu) / ((1 + nu)(1 - 2 nu)): 1.346 E at nu = 0.3, 17.1 E at nu = 0.49. The "enhanced continuum"
split (poisson_remedy=True) must remove that; without it the tip deflection must show exactly that factor.
"""
import pytest

import ancf_fem as af

L = 1.0
SECTION = af.Rectangle(width=0.01, height=0.01)         # L/h = 100: shear is 1e-4 of the bending deflection


def _tip_deflection(nu, elements, remedy):
    mat = af.Material(E=2.1e11, nu=nu, rho=7850.0)
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), elements, SECTION, mat, name="arm")
    model = af.Model([beam], elastic="continuum", poisson_remedy=remedy)
    model.clamp(beam, "start")
    EI = mat.E * SECTION.Iy
    P = 3e-3 * EI / L**2                                  # tip deflection 1e-3 L: linear regime
    model.force(beam, "end", (0, 0, -P))
    w = -af.solve_static(model, load_steps=1).displacement(beam, "end")[2]
    bending = P * L**3 / (3 * EI)
    shear = P * L / (SECTION.shear_factor(nu) * mat.G * SECTION.area)
    return w, bending, shear


def _locking_factor(nu):
    return (1 - nu) / ((1 + nu) * (1 - 2 * nu))


@pytest.mark.parametrize("elements", [16, 32])
@pytest.mark.parametrize("nu", [0.3, 0.49])
def test_poisson_remedy_gives_timoshenko_and_full_law_locks_by_the_reference_factor(nu, elements):
    w_remedy, bending, shear = _tip_deflection(nu, elements, True)
    w_locked, _, _ = _tip_deflection(nu, elements, False)
    factor = _locking_factor(nu)                         # 1.346 (0.3), 17.11 (0.49)

    # with the remedy: Timoshenko theory to 1 % (measured -0.10 % at 16 elements, -0.025 % at 32)
    assert w_remedy == pytest.approx(bending + shear, rel=1e-2)
    # without it: the bending part is stiffened by the factor, the shear part is not (measured within 0.1 %)
    assert w_locked == pytest.approx(bending / factor + shear, rel=1e-2)
    # The ratio of the two deflections is the factor to 2 %. It differs from the factor by the unlocked shear
    # share (0.15 % at nu = 0.49, L/h = 100) and by discretization error (0.1 % at 16 elements): 2 % holds that
    # with margin and is still far below the effect it proves (35 % and 1,600 %).
    ratio = w_remedy / w_locked
    print(f"\nnu={nu} elements={elements}: w/theory={w_remedy / (bending + shear):.5f} locked ratio={ratio:.4f}"
          f" factor={factor:.4f}")
    assert ratio == pytest.approx(factor, rel=2e-2)
    assert w_locked < 0.8 * (bending + shear)            # the remedy matters
