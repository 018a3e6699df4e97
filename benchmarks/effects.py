"""What each effect of a scene costs: residual + tangent assembly with each structural term on or off, the
continuum energy with and without the Poisson remedy, and the mass assembly with and without rotary inertia
(medians of repeats, a markdown table; run ``python benchmarks/effects.py [ELEMENTS] [REPEATS] [MASS_ELEMENTS]``)."""
import sys
import time

import numpy as np

from ancf_fem.fe.material import Material
from ancf_fem.app.scene import Effects, Scene, Straight, Support
from ancf_fem.fe.section import Rectangle
from timing import median_time

STRUCTURAL_TERMS = ("axial", "shear", "bending", "torsion", "section_deformation")




def scene(elements: int, effects: Effects) -> Scene:
    """A 1 m steel cantilever with the given effects (the supports do not enter the assembly)."""
    return Scene(materials={"steel": Material(E=2.1e11, nu=0.3, rho=7850.0)},
                 sections={"bar": Rectangle(0.02, 0.01)},
                 beams=[Straight(name="arm", start=(0, 0, 0), end=(1, 0, 0), elements=elements, section="bar",
                                 material="steel")],
                 supports=[Support(kind="clamp", beam="arm", at="start")], effects=effects)


def assembly_table(configs: list[tuple[str, Effects]], elements: int, repeats: int, q: np.ndarray) -> dict:
    """Setup (first call: reference data and sparsity pattern) and the median of residual + tangent per
    configuration; the repeats go round all configurations in turn, so that a change in the machine's
    load hits them alike."""
    models, setup = {}, {}
    for label, effects in configs:
        models[label] = scene(elements, effects).build_model()
        t0 = time.perf_counter()
        models[label].internal(q, 2)
        setup[label] = time.perf_counter() - t0
    times: dict[str, list[float]] = {label: [] for label, _ in configs}
    for _ in range(repeats):
        for label, _ in configs:
            t0 = time.perf_counter()
            models[label].internal(q, 2)
            times[label].append(time.perf_counter() - t0)
    med = {label: float(np.median(ts)) for label, ts in times.items()}
    base = med[configs[0][0]]
    print("| effects | setup [ms] | R + K [ms] | per element [us] | vs. first row |")
    print("| --- | --- | --- | --- | --- |")
    for label, _ in configs:
        t = med[label]
        print(f"| {label} | {setup[label] * 1e3:.1f} | {t * 1e3:.2f} | {t / elements * 1e6:.1f} | {t / base:.2f} |")
    return med


def main(elements: int = 200, repeats: int = 9, mass_elements: int = 200) -> None:
    rng = np.random.default_rng(0)
    q = scene(elements, Effects()).build_model().reference_state()
    q = q + 1e-3 * rng.standard_normal(q.size)     # a generic deformed state: no term is trivially zero
    configs = [("structural, all terms", Effects(elastic="structural"))]
    configs += [(f"structural, {t} off", Effects(elastic="structural", **{t: False})) for t in STRUCTURAL_TERMS]
    configs += [(f"structural, {t} only", Effects(elastic="structural", **{u: u == t for u in STRUCTURAL_TERMS}))
                for t in STRUCTURAL_TERMS]
    configs += [("continuum, Poisson remedy on", Effects(elastic="continuum", poisson=True)),
                ("continuum, Poisson remedy off", Effects(elastic="continuum", poisson=False)),
                ("continuum, no shear factor", Effects(elastic="continuum", shear=False))]
    print(f"Residual + exact tangent, {elements} elements, median of {repeats}\n")
    assembly_table(configs, elements, repeats, q)

    print(f"\nMass matrix assembly (scikit-fem forms, done once per model), {mass_elements} elements, median of "
          f"{repeats}\n")
    print("| mass | assembly [ms] | per element [us] | vs. with rotary inertia |")
    print("| --- | --- | --- | --- |")
    # the model caches its mass matrix: every repeat times the first assembly of a fresh model
    on, off = [], []
    for _ in range(repeats):
        for effects, times in ((Effects(rotary_inertia=True), on), (Effects(rotary_inertia=False), off)):
            model = scene(mass_elements, effects).build_model()
            times.append(median_time(model.mass_matrix, 1))
    t_on, t_off = float(np.median(on)), float(np.median(off))
    for label, t in (("with rotary inertia", t_on), ("without rotary inertia", t_off)):
        print(f"| {label} | {t * 1e3:.1f} | {t / mass_elements * 1e6:.0f} | {t / t_on:.2f} |")


if __name__ == "__main__":
    main(*[int(a) for a in sys.argv[1:]])
