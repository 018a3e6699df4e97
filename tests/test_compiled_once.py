"""Each compiled kernel is compiled once: every call path hands it the same argument types (numba compiles a
new specialization, some 25 s for the structural kernel from a cold cache, for each new combination of types,
read-only flags and layouts included). The cases below reach the kernels through every analysis that uses them."""
from __future__ import annotations

import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.app.cases import steel_cantilever
from ancf_fem.energy import compiled

pytestmark = pytest.mark.skipif(not compiled.AVAILABLE, reason="numba not installed")


def _every_path() -> None:
    for law in ("stretch", "green"):
        beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 3, af.Rectangle(0.01, 0.01), af.Material(E=2.1e11, nu=0.3))
        model = af.Model([beam], elastic="structural", structural_terms=af.StructuralTerms(axial_strain=law))
        model.clamp(beam, "start")
        model.force(beam, "end", (-100.0, 0.0, -10.0))   # below the Euler load, 432 N
        res = af.solve_static(model, load_steps=2)
        af.solve_modes(model, k=4, state=res)
        af.solve_buckling(model, k=1)
    for elastic, element in (("structural", None), ("continuum", "cable")):
        for load in ("rollup", "elastica"):
            m, _ = steel_cantilever(3, elastic, element, load=load)
            af.solve_static(m, load_steps=2)
    m, _ = steel_cantilever(3, "continuum", "cable")
    af.solve_modes(m, k=4)


def test_every_compiled_kernel_has_one_signature():
    from ancf_fem.energy import cable_kernel, cable_mixed, moment_kernel, structural_kernel
    _every_path()
    kernels = {"structural_kernel._evaluate": structural_kernel._evaluate, "cable_kernel._evaluate":
               cable_kernel._evaluate, "cable_mixed._mixed": cable_mixed._mixed,
               "moment_kernel._compiled": moment_kernel._compiled}
    counts = {name: len(k.signatures) for name, k in kernels.items()}
    assert all(c >= 1 for c in counts.values()), counts          # each was reached
    assert all(c == 1 for c in counts.values()), counts
