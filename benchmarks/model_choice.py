"""Which model for what: the elastica (PL^2/EI = 3) and the roll-up (M = 2 pi EI/L) of a steel cantilever,
L/h = 100, on the continuum model, the structural model and the cable element, at 8 and 16 elements.

Prints the tip error against REFERENCE.md (sections 2 and 3) and the median solve time of three runs; the
README's "Which model for what" table quotes the errors. Run: ``python benchmarks/model_choice.py``."""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # small dense solves: BLAS threads only add overhead here

import warnings  # noqa: E402

import numpy as np  # noqa: E402

import ancf_fem as af  # noqa: E402
from timing import median_time  # noqa: E402

ELASTICA_3 = (0.2544202, 0.6032534)   # u/L, w/L at PL^2/EI = 3 (REFERENCE.md section 2)
CHOICES = (("continuum", "beam"), ("structural", "beam"), ("continuum", "cable"))


def cantilever(elastic: str, element: str, elements: int, *, alpha: float | None = None,
               moment: float | None = None, h: float = 0.01):
    """A clamped steel cantilever (L = 1 m, h x h) under a tip load alpha EI/L^2 or a tip moment m EI/L."""
    mat = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
    sec = af.Rectangle(width=h, height=h)
    extra = {} if element == "beam" else {"element": element}
    beam = af.Beam.straight(start=(0, 0, 0), end=(1, 0, 0), elements=elements, section=sec, material=mat,
                            name="b", **extra)
    model = af.Model([beam], elastic=elastic)
    model.clamp(beam, "start")
    EI = mat.E * sec.Iy
    if moment is None:
        model.force(beam, "end", (0.0, 0.0, -alpha * EI))
    else:
        model.moment(beam, "end", (0.0, -moment * EI, 0.0))
    return model, beam


def tip_error(elastic: str, element: str, elements: int, case: str) -> tuple[float, float]:
    """(error / L, median seconds of the static solve)."""
    kw = {"alpha": 3.0} if case == "elastica" else {"moment": 2.0 * np.pi}
    model, beam = cantilever(elastic, element, elements, **kw)
    res = af.solve_static(model, load_steps=10)
    p = res.position(beam, "end")
    err = float(np.hypot(1.0 - p[0] - ELASTICA_3[0], -p[2] - ELASTICA_3[1])) if case == "elastica" \
        else float(np.linalg.norm(p))
    seconds = median_time(lambda: af.solve_static(cantilever(elastic, element, elements, **kw)[0], load_steps=10),
                          repeats=3)
    return err, seconds


def main() -> None:
    warnings.simplefilter("ignore")   # critical-point notes of the roll-up's moment steps
    print(f"{'model':<12}{'element':<8}{'n':>4}  {'elastica err/L':>15}{'time [s]':>10}  {'roll-up gap/L':>14}{'time [s]':>10}")
    for elastic, element in CHOICES:
        for n in (8, 16):
            e1, t1 = tip_error(elastic, element, n, "elastica")
            e2, t2 = tip_error(elastic, element, n, "rollup")
            print(f"{elastic:<12}{element:<8}{n:>4}  {e1:>15.2e}{t1:>10.3f}  {e2:>14.2e}{t2:>10.3f}")


if __name__ == "__main__":
    main()
