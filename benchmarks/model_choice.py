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
from ancf_fem.app.cases import ELASTICA_3, steel_cantilever  # noqa: E402
from timing import median_time  # noqa: E402

CHOICES = (("continuum", None), ("structural", None), ("continuum", "cable"))


def tip_error(elastic: str, element: str | None, elements: int, case: str) -> tuple[float, float]:
    """(error / L, median seconds of the static solve)."""
    with warnings.catch_warnings():
        # the critical-point notes (RuntimeWarning) of the roll-up's moment steps: expected, not news here
        warnings.simplefilter("ignore", RuntimeWarning)
        model, beam = steel_cantilever(elements, elastic, element, load=case)
        p = af.solve_static(model, load_steps=10).position(beam, "end")
        err = float(np.hypot(1.0 - p[0] - ELASTICA_3[0], -p[2] - ELASTICA_3[1])) if case == "elastica" \
            else float(np.linalg.norm(p))
        seconds = median_time(lambda: af.solve_static(steel_cantilever(elements, elastic, element, load=case)[0],
                                                      load_steps=10), repeats=3)
    return err, seconds


def main() -> None:
    print(f"{'model':<12}{'element':<8}{'n':>4}  {'elastica err/L':>15}{'time [s]':>10}  {'roll-up gap/L':>14}{'time [s]':>10}")
    for elastic, element in CHOICES:
        for n in (8, 16):
            e1, t1 = tip_error(elastic, element, n, "elastica")
            e2, t2 = tip_error(elastic, element, n, "rollup")
            print(f"{elastic:<12}{element or 'beam':<8}{n:>4}  {e1:>15.2e}{t1:>10.3f}  {e2:>14.2e}{t2:>10.3f}")


if __name__ == "__main__":
    main()
