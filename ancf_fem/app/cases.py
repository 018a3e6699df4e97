"""Standard benchmark models of the ANCF literature, built once here for tests, benchmarks and examples."""
from __future__ import annotations

import math

import numpy as np

from ..fe.geometry import Beam
from ..fe.material import Material
from ..model import Model
from ..solvers.dynamics import rigid_state
from ..fe.section import GeneralSection, Rectangle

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


#: u/L, w/L of the elastica at PL^2/EI = 3 (REFERENCE.md section 2)
ELASTICA_3 = (0.2544202, 0.6032534)


def steel_cantilever(elements: int, elastic: str = "continuum", element: str | None = None, *,
                     load: str | None = None, height: float = 0.01, name: str = "arm") -> tuple[Model, Beam]:
    """A clamped steel cantilever (L = 1 m, square section of side ``height``, E = 210 GPa, nu = 0.3) along x,
    with ``load`` None, "elastica" (a tip force PL^2/EI = 3 along -z) or "rollup" (a tip moment 2 pi EI/L
    about -y, bending in the x-z plane). ``element`` None is the beam element, "cable" the ANCF cable."""
    material = Material(E=2.1e11, nu=0.3, rho=7850.0)
    section = Rectangle(width=height, height=height)
    beam = Beam.straight((0, 0, 0), (1.0, 0, 0), elements, section, material, name=name, element=element)
    model = Model([beam], elastic=elastic)
    model.clamp(beam, "start")
    EI = material.E * section.Iy
    if load == "elastica":
        model.force(beam, "end", (0.0, 0.0, -3.0 * EI))
    elif load == "rollup":
        model.moment(beam, "end", (0.0, -2.0 * math.pi * EI, 0.0))
    elif load is not None:
        raise ValueError(f"load must be None, 'elastica' or 'rollup', got {load!r}")
    return model, beam


def soft_free_beam(elements: int = 4) -> Model:
    """A soft free beam (L = 1 m, 20 mm square, E = 1 MPa, nu = 0, rho = 1000 kg/m^3) along x, no supports: the
    conservation tests' body."""
    beam = Beam.straight((0, 0, 0), (1, 0, 0), elements, Rectangle(0.02, 0.02), Material(E=1e6, nu=0.0, rho=1000.0),
                         name="f")
    return Model([beam])


def bent_spinning_state(model: Model, curvature: float = 0.6, omega=(0.3, 0.5, 2.0)) -> tuple[np.ndarray, np.ndarray]:
    """Coordinates and velocities of ``model``'s first beam (straight, along x from the origin) bent into a
    circular arc of ``curvature`` in the x-z plane (sections turned with it: a large deformation), spinning with
    the rigid velocity field of angular velocity ``omega`` about its centre of mass."""
    beam = model.beams[0]
    q, v = rigid_state(model, angular_velocity=omega)
    th = curvature * (beam.s_nodes - 0.5)
    R = 1.0 / curvature
    nodes = q.reshape(-1, 4, 3).copy()
    nodes[:, 0] = np.stack([0.5 + R * np.sin(th), 0 * th, R * (1 - np.cos(th))], 1)
    nodes[:, 1] = np.stack([np.cos(th), 0 * th, np.sin(th)], 1)
    nodes[:, 3] = np.stack([-np.sin(th), 0 * th, np.cos(th)], 1)
    return nodes.ravel(), v
