"""Every script under examples/ runs (in-process, with the reduced sizes of ``ANCF_EXAMPLES_SMALL=1``) and one number
it prints is checked against the closed form or reference it states."""
from __future__ import annotations

import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run_example(name: str, tmp_path, monkeypatch) -> dict:
    """The example's globals after running it with its output in tmp_path."""
    monkeypatch.setenv("ANCF_EXAMPLES_SMALL", "1")
    monkeypatch.setattr(sys, "argv", [str(EXAMPLES / name), str(tmp_path / "out")])
    monkeypatch.chdir(tmp_path)
    return runpy.run_path(str(EXAMPLES / name), run_name="__main__")


def test_every_example_has_a_test():
    tested = {k[len("test_"):] for k in globals() if k.startswith("test_") and k != "test_every_example_has_a_test"}
    assert {p.stem for p in EXAMPLES.glob("*.py")} == tested


def test_cantilever(tmp_path, monkeypatch):
    g = run_example("cantilever.py", tmp_path, monkeypatch)
    # small load against Timoshenko theory (continuum, 20 elements: 0.07 % low)
    assert g["w"] / g["theory"] == pytest.approx(1.0, abs=2e-3)
    # PL^2/EI = 3 against the elastica w/L = 0.60325 (REFERENCE.md section 2; 0.5 % low at 20 elements)
    assert -g["d"][2] / g["L"] == pytest.approx(0.60325, rel=1e-2)


def test_elastica(tmp_path, monkeypatch):
    g = run_example("elastica.py", tmp_path, monkeypatch)
    # PL^2/EI = 10 against the elliptic-integral table: the structural model on 8 elements to 0.15 % (measured);
    # the continuum on 16 elements is 1.6 % low (its Poisson and thickness locking, docs/elastic_models.md)
    w_ref = g["ELASTICA"][10][1]
    assert g["rows"]["structural", 8, 10][1] == pytest.approx(w_ref, rel=3e-3)
    assert g["rows"]["continuum", 16, 10][1] == pytest.approx(w_ref, rel=2.5e-2)


def test_figure7(tmp_path, monkeypatch):
    g = run_example("figure7.py", tmp_path, monkeypatch)
    # coefficients -> nodal -> coefficients is exact up to round-off
    assert g["err"] < 1e-12


def test_frequencies(tmp_path, monkeypatch):
    g = run_example("frequencies.py", tmp_path, monkeypatch)
    modes, mat, sec = g["modes"], g["mat"], g["sec"]
    exact = g["beta_l"][0] ** 2 * np.sqrt(mat.E * sec.Iy / (mat.rho * sec.area * g["L"] ** 4)) / (2 * np.pi)
    # first bending frequency of 8 elements against Euler-Bernoulli: 0.3 % high (measured; the discretization)
    assert modes.frequency_hz[modes.select("bending-y")[0]] == pytest.approx(exact, rel=5e-3)


def test_pendulum(tmp_path, monkeypatch):
    g = run_example("pendulum.py", tmp_path, monkeypatch)
    # the energy-momentum scheme conserves energy up to the Newton tolerance
    assert g["drift"] / g["mgL"] < 1e-6


def test_rollup(tmp_path, monkeypatch):
    g = run_example("rollup.py", tmp_path, monkeypatch)
    # the last row, k = 2: the tip back at the root (the full circle), 16 structural elements
    assert np.linalg.norm(g["p"] - g["ex"]) < 1e-2


def test_run_scene(tmp_path, monkeypatch):
    g = run_example("run_scene.py", tmp_path, monkeypatch)
    run = g["run"]
    assert run.data["status"] == "converged"
    # the clamped vertical post at its root carries every vertical load (equilibrium, exact for the nodal method):
    # both beams' weight, the arm's line load over its length and the tip force
    post, arm = run.model.beam("post"), run.model.beam("arm")
    weight = 9.81 * sum(b.material.rho * b.section.area * b.length for b in (post, arm))
    total = weight + 200.0 * arm.length + 3000.0
    N = run.result.section_forces("post", method="nodal").N[0]
    assert abs(N) == pytest.approx(total, rel=1e-6)


def test_spin_up(tmp_path, monkeypatch):
    g = run_example("spin_up.py", tmp_path, monkeypatch)
    # during the first 3 s of the ramp the tip stays within a few centimetres of the rotating chord
    # (Simo & Vu-Quoc: a linear theory's deflection grows without bound, the nonlinear one stays small)
    assert np.abs(g["transverse"]).max() < 0.05 * g["L"]
