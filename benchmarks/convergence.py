"""The convergence studies that matter: small-load cantilever, elastica, roll-up, cantilever frequencies and the soft
pendulum, each for both elastic models of the 24-coordinate element and our gradient-deficient cable, beside Exudyn's
ANCF cable and ANCF beam at equal coordinates.

Every study is a scene (the TOML layout, as a dict), what to vary, and its reference. ``python
benchmarks/convergence.py NAME`` runs one and prints its table; ``benchmarks/run_all.py`` runs them all and writes
RESULTS.md."""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

from ancf_fem.app import study

E, NU, RHO = 2.1e11, 0.3, 7850.0
#: ours with n elements has 12 (n + 1) coordinates; n + 1 = 3 * 2^k also gives whole element counts for the cable
#: (6 per node: 2n + 1 elements) and the ANCF beam (9 per node: (4n + 1) / 3 elements): equal coordinates for all
ELEMENTS = "2,5,11,23,47,95"


def cantilever(b: float, elements: int = 2, loads=(), analysis=None, title: str = "") -> dict:
    """Steel cantilever, L = 1 m, b x b square section, clamped at x = 0, along +x."""
    return {"title": title,
            "materials": {"steel": {"E": E, "nu": NU, "rho": RHO}},
            "sections": {"bar": {"kind": "rectangle", "width": b, "height": b}},
            "beams": [{"name": "arm", "kind": "straight", "start": [0.0, 0.0, 0.0], "end": [1.0, 0.0, 0.0],
                       "elements": elements, "section": "bar", "material": "steel"}],
            "supports": [{"kind": "clamp", "beam": "arm", "at": "start"}],
            "loads": [dict(ld) for ld in loads],
            "analysis": analysis or {"kind": "static", "load_steps": 10}}


def soft_pendulum(elements: int = 8, t_end: float = 1.0, dt: float = 0.01) -> dict:
    """Berzeri and Shabana's soft pendulum: L = 1.2 m, A = 0.0018 m^2, I = 1.215e-8 m^4, rho = 5540 kg/m^3,
    E = 0.7 MPa, pinned at one end and released horizontally under gravity."""
    return {"title": "soft pendulum (Berzeri-Shabana), tip at t = 1 s",
            "materials": {"soft": {"E": 0.7e6, "nu": 0.0, "rho": 5540.0}},
            "sections": {"rod": {"kind": "general", "area": 0.0018, "Iy": 1.215e-8, "Iz": 1.215e-8}},
            "beams": [{"name": "rod", "kind": "straight", "start": [0.0, 0.0, 0.0], "end": [1.2, 0.0, 0.0],
                       "elements": elements, "section": "rod", "material": "soft"}],
            "supports": [{"kind": "pin", "beam": "rod", "at": "start"}],
            "effects": {"gravity": [0.0, 0.0, -9.81]},
            "analysis": {"kind": "dynamic", "t_end": t_end, "dt": dt, "integrator": "generalized-alpha",
                         "rho_inf": 0.8}}


@dataclass
class Definition:
    """One study: the scene, the variations, the reference ("auto" or a study.Reference) and why."""

    name: str
    title: str
    scene: dict
    varies: list
    reference: object = "auto"
    why: str = ""
    options: dict = field(default_factory=dict)


def definitions() -> list[Definition]:
    b = 0.01
    EI = E * b ** 4 / 12
    small = 0.01                                     # N: PL^2/EI = 5.7e-5, deflection 19 um
    alpha = 3.0
    u, w = 0.2544202, 0.6032534                      # REFERENCE.md section 2, PL^2/EI = 3
    both = "elastic=continuum,structural"
    cable = "element=beam,cable"           # our cable beside the 24-coordinate element (one series: no shear)
    return [
        Definition(
            "cantilever", "Small-load cantilever: tip deflection vs PL^3/3EI + PL/(k_s G A)",
            cantilever(b, loads=[{"kind": "force", "beam": "arm", "at": "end", "vector": [0.0, 0.0, -small]}],
                       analysis={"kind": "static", "load_steps": 1}, title="small-load cantilever"),
            [f"elements={ELEMENTS}", both, cable],
            why="Steel, L = 1 m, 10 mm square, P = 0.01 N (PL^2/EI = 5.7e-5): the linear closed form with the "
                "Timoshenko shear term is exact to 1e-9; the cable, which has no shear, is compared with PL^3/3EI."),
        Definition(
            "elastica", "Elastica PL^2/EI = 3: tip vs REFERENCE.md section 2 (u/L = 0.2544202, w/L = 0.6032534)",
            cantilever(b, loads=[{"kind": "force", "beam": "arm", "at": "end",
                                  "vector": [0.0, 0.0, -alpha * EI]}],
                       analysis={"kind": "static", "load_steps": 10}, title="elastica PL^2/EI = 3"),
            [f"elements={ELEMENTS}", both, cable],
            reference=study.Reference([1.0 - u, 0.0, -w], "REFERENCE.md section 2 table (alpha = 3)"),
            why="Same beam, dead tip force PL^2/EI = 3 in 10 load steps. The table is inextensible and unshearable: "
                "the extension P/EA of this section leaves a floor near 2e-5."),
        Definition(
            "rollup", "Roll-up under M = 2 pi EI / L: tip gap / L",
            cantilever(b, loads=[{"kind": "moment", "beam": "arm", "at": "end",
                                  "vector": [0.0, -2.0 * math.pi * EI, 0.0]}],
                       analysis={"kind": "static", "load_steps": 4}, title="roll-up M = 2 pi EI / L"),
            [f"elements={ELEMENTS}", both, cable],
            why="Dead end moment about the fixed axis -y (bending in the x-z plane) in 4 load steps; the exact "
                "shape is a full circle, so the error is the gap between tip and clamp over L. Exudyn's cable has "
                "no rotation coordinates: its moment is the virtual work M . (r_x x dr_x) / |r_x|^2, a load user "
                "function on the slope."),
        Definition(
            "frequencies", "Cantilever frequencies, bending modes 1-4 vs Euler-Bernoulli",
            cantilever(0.002, analysis={"kind": "modal"}, title="cantilever frequencies (2 mm square, L/h = 500)"),
            [f"elements={ELEMENTS},191", both, cable],
            why="Steel, L = 1 m, 2 mm square (L/h = 500), both bending planes; error: the largest relative error over "
                "modes 1-4. The section is slender so that shear and rotary inertia, which Euler-Bernoulli leaves "
                "out, stay below 1e-4 for mode 4 (at L/h = 100 they would be 2e-3 and hide the discretization)."),
        Definition(
            "pendulum", "Soft pendulum (Berzeri-Shabana): time-step convergence of the tip at t = 1 s",
            soft_pendulum(8), ["dt=0.02,0.01,...,3.90625e-05", both, cable],
            why="8 elements (108 coordinates; the cable at 17 elements and the ANCF beam at 11 have as many), "
                "generalized-alpha with spectral radius 0.8 (the ANCF beam 0.6, which it needs). The error is the "
                "time-discretization error of each series against its own finest run, whose own error is bounded "
                "by Richardson's estimate from its three finest runs where they show the scheme's order 2 "
                "(study.richardson_reference: Roache's 1.25 x the last difference / (min(observed ratio, 4) - 1)); "
                "a row reaches an error only when its error plus that bound is below it. Each series halves dt "
                "until that bound is below 1e-5 (a tenth of the finest threshold) or until its next run would "
                "take more than 20 s (estimated from its fastest CPU time per step), the same rules for every "
                "series; its finest run is its reference and is not scored.",
            options={"max_case_time": 20.0, "until_reference": True}),
    ]


def run(defn: Definition, repeats: int = 3, max_repeat_time: float = 2.0, jobs: int = 1, peers=study.PEERS,
        progress=None) -> study.StudyResult:
    return study.run_study(defn.scene, defn.varies, repeats=repeats, max_repeat_time=max_repeat_time, jobs=jobs,
                           reference=defn.reference, peers=peers, progress=progress, **defn.options)


if __name__ == "__main__":
    names = sys.argv[1:] or [d.name for d in definitions()]
    for d in definitions():
        if d.name in names:
            print(run(d, progress=sys.stderr).markdown(d.title))
