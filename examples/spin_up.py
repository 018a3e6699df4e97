"""Spin-up of a flexible beam (Simo & Vu-Quoc 1986): the root is clamped to a hub whose angle is ramped to
omega_s = 6 rad/s over T_s = 15 s; prints the tip deflection in the rotating hub frame, which stays bounded and
small (a linear theory would predict it to grow without bound)."""
import math
import os

import numpy as np

import ancf_fem as af

SMALL = os.environ.get("ANCF_EXAMPLES_SMALL") == "1"     # the reduced run of tests/test_examples.py
L, EA, EI, rhoA = 10.0, 2.8e7, 1.4e4, 1.2
omega_s, T_s = 6.0, 15.0
E = 2.8e10                                    # any E with the given EA and EI: A = EA / E, I = EI / E
A, I = EA / E, EI / E
section = af.GeneralSection(area=A, Iy=I, Iz=I)
beam = af.Beam.straight((0, 0, 0), (L, 0, 0), 10, section, af.Material(E=E, nu=0.0, rho=rhoA / A), name="blade")
model = af.Model([beam])


def hub_angle(t: float) -> float:
    if t < T_s:
        return omega_s / T_s * (t * t / 2 + (T_s / (2 * math.pi)) ** 2 * (math.cos(2 * math.pi * t / T_s) - 1))
    return omega_s * (t - T_s / 2)


def hub(t: float):
    c, s = math.cos(hub_angle(t)), math.sin(hub_angle(t))
    return np.zeros(3), np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# the root's r, r_y, r_z follow the hub (a clamp to a moving frame); r_x stays free as in Model.clamp
sim = af.solve_dynamic(model, t_end=3.0 if SMALL else 30.0, dt=0.01, integrator="generalized-alpha", rho_inf=0.8,
                       prescribed=[af.DrivenNode("blade", "start", position=lambda t: hub(t)[0],
                                                 rotation=lambda t: hub(t)[1])], progress=not SMALL)

tip = sim.position("blade", "end")
angles = np.array([hub_angle(t) for t in sim.time])
c, s = np.cos(angles), np.sin(angles)
axial = c * tip[:, 0] + s * tip[:, 1] - L          # tip displacement in the rotating frame
transverse = -s * tip[:, 0] + c * tip[:, 1]
print(f"{'t [s]':>6} {'hub [rad/s]':>11} {'axial [m]':>11} {'transverse [m]':>15}")
for k in range(0, sim.steps + 1, 200):
    t = sim.time[k]
    rate = omega_s / T_s * (t - T_s / (2 * math.pi) * math.sin(2 * math.pi * t / T_s)) if t < T_s else omega_s
    print(f"{t:6.1f} {rate:11.3f} {axial[k]:11.5f} {transverse[k]:15.5f}")
print(f"max |transverse| = {np.abs(transverse).max():.4f} m ({np.abs(transverse).max() / L:.2e} L), "
      f"max |axial| = {np.abs(axial).max():.2e} m; {sim.steps} steps, "
      f"{np.mean([h['iterations'] for h in sim.history[1:]]):.2f} Newton iterations per step")
e = sim.energy
print(f"drive work {e['external_work'][-1]:.2f} J, kinetic {e['kinetic'][-1]:.2f} J, strain {e['strain'][-1]:.4f} J, "
      f"dissipated by the integrator {e['external_work'][-1] - e['kinetic'][-1] - e['strain'][-1]:.3f} J")
