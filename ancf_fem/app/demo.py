"""The built-in example of ``ancf demo``: a clamped steel cantilever under a large tip load and a tip moment."""
from __future__ import annotations

from ..fe.material import Material
from .scene import Analysis, Effects, Load, Output, Scene, Straight, Support
from ..fe.section import Rectangle

#: load parameters of the demo: alpha = P L^2 / EI (tip force), beta = M L / EI (tip moment)
ALPHA, BETA = 2.0, 1.0


def demo_scene(directory: str = "out/demo", elements: int = 16) -> Scene:
    """1 m of 30 x 30 mm steel along +x, clamped at x = 0; at the tip a dead force -P e_z and a dead
    moment +M e_y, both bending it down (alpha = 2, beta = 1: the tip turns by 83 degrees); 8 load
    steps of Newton, continuum energy with the Poisson-locking remedy."""
    steel = Material(E=2.1e11, nu=0.3, rho=7850.0)
    square = Rectangle(width=0.03, height=0.03)
    L = 1.0
    EI = steel.E * square.Iy
    return Scene(
        title="Steel cantilever: tip load PL^2/EI = 2 and tip moment ML/EI = 1",
        units="SI",
        materials={"steel": steel},
        sections={"square": square},
        beams=[Straight(name="arm", start=(0.0, 0.0, 0.0), end=(L, 0.0, 0.0), elements=elements,
                        section="square", material="steel")],
        supports=[Support(kind="clamp", beam="arm", at="start")],
        loads=[Load(kind="force", beam="arm", at="end", vector=(0.0, 0.0, -ALPHA * EI / L**2)),
               Load(kind="moment", beam="arm", at="end", vector=(0.0, BETA * EI / L, 0.0))],
        effects=Effects(elastic="continuum"),
        analysis=Analysis(kind="static", load_steps=8),
        output=Output(directory=directory, stem="cantilever"),
    )
