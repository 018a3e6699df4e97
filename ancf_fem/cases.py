"""Standard benchmark models of the ANCF literature, built once here for tests, benchmarks and examples."""
from __future__ import annotations

from .geometry import Beam
from .material import Material
from .model import Model
from .section import GeneralSection

#: Berzeri & Shabana's soft pendulum: L [m], A [m^2], I [m^4], rho [kg/m^3], E [Pa]
SOFT_PENDULUM = {"L": 1.2, "A": 0.0018, "I": 1.215e-8, "rho": 5540.0, "E": 0.7e6}


def soft_pendulum(elements: int = 8, elastic: str = "continuum", gravity=(0.0, -9.81, 0.0), order: int = 3,
                  E: float | None = None) -> Model:
    """The soft pendulum of Berzeri & Shabana: a 1.2 m rod pinned at its start and released horizontally
    under ``gravity`` (E = 0.7 MPa unless given; nu = 0)."""
    p = SOFT_PENDULUM
    section = GeneralSection(area=p["A"], Iy=p["I"], Iz=p["I"])
    material = Material(E=p["E"] if E is None else E, nu=0.0, rho=p["rho"])
    beam = Beam.straight((0, 0, 0), (p["L"], 0, 0), elements, section, material, name="p", order=order)
    model = Model([beam], elastic=elastic)
    model.pin(beam, "start")
    model.gravity(gravity)
    return model
